//! Stopping a long computation from outside: a flag the core polls between blocks of work.
//!
//! A [`Cancel`] is shared between the computation (a field of [`crate::Segmenter`],
//! [`crate::Warper`], [`crate::WarpSegmenter`]) and whoever may want to stop it (another
//! thread, a signal handler's watcher). [`Cancel::cancel`] sets the flag; the computation
//! notices it within a few milliseconds of work (the warp's dynamic programmes every
//! `POLL_CELLS` cells, the correlation every FFT block or few direct outputs, the labels
//! every piece), drops what it holds and returns [`Error::Interrupted`]. Nothing is left
//! behind: a cancelled call frees its memory like a failed one, and the next call with a
//! fresh (or never cancelled) token is unaffected. The default token, [`Cancel::never`],
//! holds no flag and costs nothing to poll.
//!
//! The core itself stays free of threads and signals: the Python binding computes on a
//! worker while the calling thread checks for Ctrl-C every 50 ms and cancels.

use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::error::{Error, Result};

/// Work (cells of a dynamic programme, terms of a sum) between two polls of the flag: about
/// a millisecond at the warp's speed, and one relaxed load per poll, so polling is free.
pub(crate) const POLL_CELLS: usize = 1 << 20;

/// A cancellation flag: cloned tokens share it.
///
/// ```
/// use pfcs_core::{Cancel, Error, Warper};
/// use ndarray::Array2;
/// let cancel = Cancel::new();
/// let warper = Warper { cancel: cancel.clone(), stride: 1, ..Warper::default() };
/// cancel.cancel(); // e.g. from another thread while `segment` runs
/// let demo = Array2::<f64>::zeros((100, 1));
/// let err = warper.segment(demo.view(), &[demo.view()], &[0]).unwrap_err();
/// assert_eq!(err, Error::Interrupted);
/// ```
#[derive(Clone, Default)]
pub struct Cancel(Option<Arc<AtomicBool>>);

impl Cancel {
    /// A token that can be cancelled.
    pub fn new() -> Self {
        Cancel(Some(Arc::new(AtomicBool::new(false))))
    }

    /// A token that is never cancelled (the default): polling it is a branch on `None`.
    pub const fn never() -> Self {
        Cancel(None)
    }

    /// Asks every computation holding this token (or a clone) to stop.
    pub fn cancel(&self) {
        if let Some(flag) = &self.0 {
            flag.store(true, Ordering::Relaxed);
        }
    }

    /// Whether [`Cancel::cancel`] was called.
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        self.0.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// `Err(Error::Interrupted)` once cancelled.
    #[inline]
    pub fn check(&self) -> Result<()> {
        if self.is_cancelled() {
            Err(Error::Interrupted)
        } else {
            Ok(())
        }
    }

    /// Iterations between polls for a loop doing `cells` units of work per iteration.
    #[inline]
    pub(crate) fn every(cells: usize) -> usize {
        (POLL_CELLS / cells.max(1)).max(1)
    }
}

/// Tokens are equal when they share a flag (or both are [`Cancel::never`]).
impl PartialEq for Cancel {
    fn eq(&self, other: &Self) -> bool {
        match (&self.0, &other.0) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

impl Eq for Cancel {}

impl fmt::Debug for Cancel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            None => f.write_str("Cancel::never()"),
            Some(_) => write!(f, "Cancel {{ cancelled: {} }}", self.is_cancelled()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_the_flag_and_never_is_never() {
        let a = Cancel::new();
        let b = a.clone();
        assert!(!b.is_cancelled() && b.check().is_ok());
        a.cancel();
        assert!(b.is_cancelled());
        assert_eq!(b.check(), Err(Error::Interrupted));
        assert_eq!(a, b);
        assert_ne!(a, Cancel::new());
        let never = Cancel::never();
        never.cancel();
        assert!(!never.is_cancelled());
        assert_eq!(never, Cancel::default());
        assert_eq!(Cancel::every(0), POLL_CELLS);
        assert_eq!(Cancel::every(usize::MAX), 1);
    }
}
