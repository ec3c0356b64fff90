//! The score matrix `Q`: per sample, the best window of each sub-task that covers it.

use std::collections::VecDeque;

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
pub fn score_rows(curves: &[&[f64]], demo_len: usize, rows: std::ops::Range<usize>) -> Result<Array2<f64>> {
    check_curves(curves, demo_len)?;
    if rows.end > demo_len || rows.start > rows.end {
        return Err(Error::ShapeMismatch(format!(
            "rows {rows:?} are outside a demonstration of {demo_len} samples"
        )));
    }
    let mut q = zeros(rows.len(), curves.len())?;
    q.axis_iter_mut(Axis(1)).into_par_iter().zip(curves.par_iter()).for_each(|(mut col, curve)| {
        let width = demo_len - curve.len() + 1;
        col.axis_chunks_iter_mut(Axis(0), CHUNK).into_par_iter().enumerate().for_each(
            |(c, chunk)| covering_max(curve, width, rows.start + c * CHUNK, chunk),
        );
    });
    Ok(q)
}

/// A zeroed `rows x cols` matrix, or [`Error::TooLarge`] where it cannot be allocated.
pub(crate) fn zeros(rows: usize, cols: usize) -> Result<Array2<f64>> {
    let too_large = || Error::TooLarge { bytes: 8 * rows as u128 * cols as u128, limit: isize::MAX as u128 };
    let n = rows.checked_mul(cols).filter(|&n| n <= isize::MAX as usize / 8).ok_or_else(too_large)?;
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
pub(crate) fn covering_max(curve: &[f64], width: usize, first: usize, mut out: ArrayViewMut1<f64>) {
    let last_offset = curve.len() - 1;
    let mut deque: VecDeque<usize> = VecDeque::new(); // offsets, values decreasing
    let mut next = first.saturating_sub(width - 1); // next offset to push
    for (q, o) in out.iter_mut().enumerate() {
        let k = first + q;
        let (lo, hi) = (k.saturating_sub(width - 1), k.min(last_offset));
        while next <= hi {
            while deque.back().is_some_and(|&b| curve[b] <= curve[next]) {
                deque.pop_back();
            }
            deque.push_back(next);
            next += 1;
        }
        while deque.front().is_some_and(|&f| f < lo) {
            deque.pop_front();
        }
        *o = deque.front().map_or(f64::NEG_INFINITY, |&f| curve[f]);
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
        covering_max(curve, t - curve.len() + 1, 0, ArrayViewMut1::from(&mut out[..]));
        out
    }

    #[test]
    fn rejects_bad_lengths() {
        assert!(score_matrix(&[&[]], 3).is_err());
        assert!(score_matrix(&[&[1.0, 2.0]], 1).is_err());
    }
}
