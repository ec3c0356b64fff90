//! Input checks shared by the stages: sizes first (cheap), then every value finite.
//!
//! Used by the pipeline ([`crate::Segmenter`]), the correlation plan, the streaming
//! segmenter and the warp; they need only [`Error`] and the metric's statistics.

use ndarray::ArrayView2;

use crate::error::{Error, Input, Result};
use crate::metric::{Metric, Scan, Stats};

/// Sizes only: cheap, so they come before the size limit and the scan for NaN.
pub(crate) fn check_shapes(
    metric: Metric,
    demo: ArrayView2<f64>,
    subtasks: &[ArrayView2<f64>],
) -> Result<()> {
    let (t, d) = demo.dim();
    check_demo_size(t, d)?;
    check_subtasks(metric, d, subtasks, Some(t))
}

/// [`check_shapes`] of sizes alone: a `demo_len x d` demonstration and sub-tasks of
/// `subtask_lens` samples.
pub(crate) fn check_lengths(
    metric: Metric,
    demo_len: usize,
    d: usize,
    subtask_lens: &[usize],
) -> Result<()> {
    check_demo_size(demo_len, d)?;
    check_sizes(
        metric,
        d,
        subtask_lens.iter().map(|&l| (l, d)),
        Some(demo_len),
    )
}

fn check_demo_size(t: usize, d: usize) -> Result<()> {
    if t == 0 {
        return Err(Error::EmptyDemo);
    }
    if d == 0 {
        return Err(Error::NoDimensions);
    }
    Ok(())
}

/// Sub-task sizes against the dimensions `d` and, where known, the demonstration's length;
/// shared with the streaming segmenter, which has no demonstration up front.
pub(crate) fn check_subtasks(
    metric: Metric,
    d: usize,
    subtasks: &[ArrayView2<f64>],
    demo_len: Option<usize>,
) -> Result<()> {
    check_sizes(metric, d, subtasks.iter().map(|y| y.dim()), demo_len)
}

/// [`check_subtasks`] of the sub-tasks' `(rows, columns)`.
fn check_sizes(
    metric: Metric,
    d: usize,
    dims: impl ExactSizeIterator<Item = (usize, usize)>,
    demo_len: Option<usize>,
) -> Result<()> {
    if dims.len() == 0 {
        return Err(Error::NoSubtasks);
    }
    for (i, (len, dy)) in dims.enumerate() {
        if dy != d {
            return Err(Error::DimensionMismatch {
                subtask: i,
                expected: d,
                found: dy,
            });
        }
        if len < metric.min_len() {
            return Err(Error::SubtaskTooShort {
                subtask: i,
                len,
                min: metric.min_len(),
                metric: metric.name(),
            });
        }
        if let Some(t) = demo_len.filter(|&t| len > t) {
            return Err(Error::SubtaskTooLong {
                subtask: i,
                len,
                demo_len: t,
            });
        }
    }
    Ok(())
}

/// Every value finite; the statistics of the scan that checked it.
pub(crate) fn check_values(demo: ArrayView2<f64>, subtasks: &[ArrayView2<f64>]) -> Result<Scan> {
    Ok(Scan {
        demo: finite(demo, Input::Demo)?,
        subtasks: check_subtask_values(subtasks)?,
    })
}

/// Every sub-task value finite; their statistics.
pub(crate) fn check_subtask_values(subtasks: &[ArrayView2<f64>]) -> Result<Vec<Stats>> {
    subtasks
        .iter()
        .enumerate()
        .map(|(i, y)| finite(*y, Input::Subtask(i)))
        .collect()
}

/// Every value of `a` finite (else the first one that is not), and `a`'s statistics: one
/// pass, whose sums prove finiteness in all but rare cases (then the values are scanned).
pub(crate) fn finite(a: ArrayView2<f64>, input: Input) -> Result<Stats> {
    let stats = Stats::of(a);
    if !stats.maybe_non_finite() {
        return Ok(stats);
    }
    match a.indexed_iter().find(|(_, v)| !v.is_finite()) {
        None => Ok(stats), // huge finite values overflowed a sum
        Some(((row, col), &value)) => Err(Error::NonFinite {
            input,
            row,
            col,
            value,
        }),
    }
}
