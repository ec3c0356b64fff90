//! The score matrix `Q`: per sample, the best window of each sub-task that covers it.

use ndarray::{Array2, ArrayViewMut1, Axis};
use rayon::prelude::*;

use crate::error::{Error, Result};

/// Outputs per parallel chunk of one column; each chunk restarts its own window.
const CHUNK: usize = 1 << 16;

/// `Q[k, i] = max { curves[i][n] : n <= k <= n + t_i - 1 }`, a `T x M` matrix, where
/// `t_i = T - curves[i].len() + 1` is the sub-task's length.
///
/// A sliding-window maximum (monotonic deque), `O(T)` per sub-task; columns, and long
/// columns in chunks, are filled in parallel. Maxima are exact, so the result does not
/// depend on the number of threads.
///
/// ```
/// let q = pfcs_core::score_matrix(&[&[1.0, 3.0, 2.0][..]], 4).unwrap();
/// assert_eq!(q.column(0).to_vec(), vec![1.0, 3.0, 3.0, 2.0]);
/// ```
pub fn score_matrix(curves: &[&[f64]], demo_len: usize) -> Result<Array2<f64>> {
    score_rows(curves, demo_len, 0..demo_len)
}

/// Rows `rows` of [`score_matrix`], without computing the others.
pub fn score_rows(
    curves: &[&[f64]],
    demo_len: usize,
    rows: std::ops::Range<usize>,
) -> Result<Array2<f64>> {
    check_curves(curves, demo_len)?;
    if rows.end > demo_len || rows.start > rows.end {
        return Err(Error::ShapeMismatch(format!(
            "rows {rows:?} are outside a demonstration of {demo_len} samples"
        )));
    }
    let mut q = zeros(rows.len(), curves.len())?;
    q.axis_iter_mut(Axis(1))
        .into_par_iter()
        .zip(curves.par_iter())
        .for_each(|(mut col, curve)| {
            let width = demo_len - curve.len() + 1;
            col.axis_chunks_iter_mut(Axis(0), CHUNK)
                .into_par_iter()
                .enumerate()
                .for_each(|(c, chunk)| covering_max(curve, width, rows.start + c * CHUNK, chunk));
        });
    Ok(q)
}

/// A zeroed `rows x cols` matrix, or [`Error::TooLarge`] where it cannot be allocated.
pub(crate) fn zeros(rows: usize, cols: usize) -> Result<Array2<f64>> {
    let too_large = || Error::TooLarge {
        bytes: 8 * rows as u128 * cols as u128,
        limit: isize::MAX as u128,
    };
    let n = rows
        .checked_mul(cols)
        .filter(|&n| n <= isize::MAX as usize / 8)
        .ok_or_else(too_large)?;
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| too_large())?;
    v.resize(n, 0.0);
    Array2::from_shape_vec((rows, cols), v).map_err(|_| too_large())
}

/// Checks that every curve fits a demonstration of `demo_len` samples.
pub(crate) fn check_curves(curves: &[&[f64]], demo_len: usize) -> Result<()> {
    for (i, c) in curves.iter().enumerate() {
        if c.is_empty() || c.len() > demo_len {
            return Err(Error::ShapeMismatch(format!(
                "curve {i} has {} offsets; a demonstration of {demo_len} samples needs 1 to {demo_len}",
                c.len()
            )));
        }
    }
    Ok(())
}

/// Fills `out[k - first]` with the maximum of `curve[n]` over the windows `n` of `width`
/// samples that cover sample `k`.
///
/// Van Herk / Gil-Werman: with `a[j] = curve[j - width + 1]` (−∞ outside the curve), the
/// answer is `max a[k ..= k + width - 1]`, the larger of a suffix maximum of one block of
/// `width` and a prefix maximum of the next. Branch-free, three passes, any data.
pub(crate) fn covering_max(curve: &[f64], width: usize, first: usize, mut out: ArrayViewMut1<f64>) {
    let len = out.len();
    if len == 0 {
        return;
    }
    let w = width;
    let span = len + w - 1;
    // a[first .. first + span], padded with -inf where it falls outside the curve.
    let mut a = vec![f64::NEG_INFINITY; span];
    let lo = first.saturating_sub(w - 1); // first curve offset inside the span
    let skip = (w - 1).saturating_sub(first); // span positions before it
    if lo < curve.len() {
        let n = (curve.len() - lo).min(span - skip);
        a[skip..skip + n].copy_from_slice(&curve[lo..lo + n]);
    }
    // Blocks of w over the global index j = first + i: the first whole one starts at head.
    let head = (w - first % w) % w;
    // Suffix maxima within blocks, backwards; then prefix maxima forwards, emitting each
    // window as soon as its last block's prefix is known.
    let mut suffix = vec![f64::NEG_INFINITY; span];
    let mut stop = span;
    while stop > 0 {
        // The piece [start, stop) ends at a block end or at the span's end.
        let start = if stop > head {
            head + (stop - 1 - head) / w * w
        } else {
            0
        };
        let mut run = f64::NEG_INFINITY;
        for i in (start..stop).rev() {
            run = run.max(a[i]);
            suffix[i] = run;
        }
        stop = start;
    }
    let mut prefix = f64::NEG_INFINITY;
    let mut next_block = head;
    for i in 0..span {
        if i == next_block {
            prefix = f64::NEG_INFINITY;
            next_block += w;
        }
        prefix = prefix.max(a[i]);
        if i + 1 >= w {
            // Window a[q ..= q + w - 1] with q = i + 1 - w: the suffix of its first block and
            // the prefix of its last (the same block when aligned: then the prefix is all).
            out[i + 1 - w] = suffix[i + 1 - w].max(prefix);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(curve: &[f64], t: usize) -> Vec<f64> {
        let width = t - curve.len() + 1;
        (0..t)
            .map(|k| {
                (0..curve.len())
                    .filter(|&n| n <= k && k < n + width)
                    .map(|n| curve[n])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect()
    }

    #[test]
    fn matches_the_definition() {
        let mut s = 7u64;
        for t in 1..40 {
            for len in 1..=t {
                let curve: Vec<f64> = (0..len)
                    .map(|_| {
                        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                        ((s >> 40) % 7) as f64 // small range: many ties
                    })
                    .collect();
                let q = score_matrix(&[&curve], t).unwrap();
                assert_eq!(q.column(0).to_vec(), naive(&curve, t), "t={t} len={len}");
            }
        }
    }

    #[test]
    fn chunk_boundaries_do_not_matter() {
        let t = 3 * CHUNK + 17;
        let curve: Vec<f64> = (0..t - 999).map(|n| ((n * 7919) % 1013) as f64).collect();
        let q = score_matrix(&[&curve], t).unwrap();
        let want = naive_fast(&curve, t);
        assert_eq!(q.column(0).to_vec(), want);
    }

    fn naive_fast(curve: &[f64], t: usize) -> Vec<f64> {
        let mut out = vec![0.0; t];
        covering_max(
            curve,
            t - curve.len() + 1,
            0,
            ArrayViewMut1::from(&mut out[..]),
        );
        out
    }

    #[test]
    fn rejects_bad_lengths() {
        assert!(score_matrix(&[&[]], 3).is_err());
        assert!(score_matrix(&[&[1.0, 2.0]], 1).is_err());
    }
}
