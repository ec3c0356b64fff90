//! The thread-pool hand-off every parallel stage starts from.

/// Runs `f` on a rayon worker thread (directly if this is one).
///
/// A parallel loop started from outside the pool hands its work to a worker and sleeps
/// until it is done: a wake-up and a sleep, tens of microseconds on a busy machine, paid
/// once per loop. Inside `f` the loops start on a worker and pay nothing, so a small input
/// with a dozen loops costs one hand-off instead of a dozen.
pub(crate) fn in_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| f())
}
