//! The whole pipeline: validate, correlate, score, assign.

use ndarray::{Array1, Array2, ArrayView1, ArrayView2};
use rayon::prelude::*;

use crate::assign::{fill_curves, fill_rows, gaps_curves_polling, Mode, UNLABELLED};
use crate::cancel::Cancel;
use crate::check::{check_shapes, check_values};
use crate::correlate::{curves, Correlator, Method};
use crate::error::{memory_limit, Error, Result};
use crate::metric::{Metric, Scan};
use crate::pool::in_pool;
use crate::scale::{ldexp_exact, paper_shift, scaled};
use crate::score::score_matrix;

/// Rows per piece of [`Segmenter::labels`].
const PIECE_ROWS: usize = 1 << 18;

/// The choices of a segmentation: the metric and the assignment mode are the method's only
/// ones; `method` picks how curves are computed and changes nothing but rounding.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Segmenter {
    /// The similarity metric (default COS).
    pub metric: Metric,
    /// The assignment (default fill).
    pub mode: Mode,
    /// How curves are computed (default Auto).
    pub method: Method,
    /// Refuse, before allocating, a request whose scores and curves need more bytes than
    /// this ([`Error::TooLarge`]); `None`: only what cannot be addressed. The Python package
    /// sets it to the machine's memory.
    pub memory_limit: Option<u128>,
    /// Polled between blocks of work (FFT blocks, a few direct outputs, pieces of
    /// [`Segmenter::labels`]): once cancelled the call returns [`Error::Interrupted`].
    pub cancel: Cancel,
}

/// A run of equally labelled samples, `start..stop`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The sub-task, or `None` for unlabelled samples.
    pub label: Option<usize>,
    /// The first sample.
    pub start: usize,
    /// Exclusive.
    pub stop: usize,
    /// The best similarity of a window of that sub-task covering the run
    /// (`max Q[start..stop, label]`); NaN for unlabelled runs.
    pub score: f64,
}

/// The result of [`Segmenter::segment`]: the labels and the curves they came from.
///
/// The score matrix `Q` is as large as the curves and follows from them in `O(T M)`, so it
/// is not kept: [`Segmentation::scores`] computes it when asked.
#[derive(Clone, Debug)]
pub struct Segmentation {
    /// Per sample the sub-task index, or [`UNLABELLED`] (-1).
    pub labels: Array1<i64>,
    /// Per sub-task the similarity curve `s`, of length `T - t_i + 1`.
    pub curves: Vec<Array1<f64>>,
}

impl Segmentation {
    /// `Q`, `T x M`: per sample and sub-task the best covering window's similarity
    /// ([`Error::TooLarge`] if it cannot be allocated).
    pub fn scores(&self) -> Result<Array2<f64>> {
        score_matrix(&self.curve_slices(), self.labels.len())
    }

    /// The labels as runs, in time order, covering every sample.
    pub fn segments(&self) -> Vec<Segment> {
        runs(self.labels.view(), &self.curve_slices())
    }

    fn curve_slices(&self) -> Vec<&[f64]> {
        self.curves
            .iter()
            .map(|c| c.as_slice().unwrap_or(&[]))
            .collect()
    }
}

impl Segmenter {
    /// Segments `demo` (`T x d`) by `subtasks` (each `t_i x d`).
    ///
    /// ```
    /// use ndarray::array;
    /// use pfcs_core::{Metric, Mode, Segmenter};
    /// let demo = array![[0.0], [1.0], [2.0], [1.0], [0.0], [0.0]];
    /// let up = array![[0.0], [1.0], [2.0]];
    /// let down = array![[2.0], [1.0], [0.0]];
    /// let seg = Segmenter { metric: Metric::Cos, mode: Mode::Fill, ..Default::default() }
    ///     .segment(demo.view(), &[up.view(), down.view()])
    ///     .unwrap();
    /// assert_eq!(seg.labels.to_vec(), vec![0, 0, 0, 1, 1, 1]);
    /// ```
    pub fn segment(
        &self,
        demo: ArrayView2<f64>,
        subtasks: &[ArrayView2<f64>],
    ) -> Result<Segmentation> {
        // One hand-off to the pool for the whole call, not one per parallel loop.
        in_pool(|| {
            let curves = self.curves(demo, subtasks)?;
            self.cancel.check()?;
            let views: Vec<&[f64]> = curves.iter().map(|c| c.as_slice().unwrap_or(&[])).collect();
            let labels = match self.mode {
                Mode::Fill => fill_curves(&views, demo.nrows())?,
                Mode::Gaps => gaps_curves_polling(&views, demo.nrows(), &self.cancel)?,
            };
            Ok(Segmentation { labels, curves })
        })
    }

    /// The labels alone, for demonstrations too long to keep curves or scores for.
    ///
    /// With [`Mode::Fill`] the curves are computed piece by piece, aligned so the numbers
    /// are those of [`Segmenter::segment`] (the labels are identical), and memory beyond
    /// the input is `O(T + M · piece)`. [`Mode::Gaps`] places sub-tasks anywhere in the
    /// recording, so it needs every curve at once: it runs [`Segmenter::segment`].
    pub fn labels(
        &self,
        demo: ArrayView2<f64>,
        subtasks: &[ArrayView2<f64>],
    ) -> Result<Array1<i64>> {
        check_shapes(self.metric, demo, subtasks)?;
        if self.mode == Mode::Gaps {
            // every curve at once, as `segment`, but not scaled back: nothing to overflow
            let bytes = result_bytes(demo, subtasks);
            self.check_limit(bytes)?;
            let scan = check_values(demo, subtasks)?;
            return in_pool(|| {
                self.at_scale(demo, subtasks, scan, bytes, |demo, subtasks, scan, _| {
                    let curves = self.scaled_curves(demo, subtasks, scan)?;
                    let views: Vec<&[f64]> = curves.iter().map(|c| c.as_slice()).collect();
                    gaps_curves_polling(&views, demo.nrows(), &self.cancel)
                })
            });
        }
        // Before anything is read: the labels, and per sub-task a piece of its curve and of
        // the rows it reads (or the FFT's spectra, of the same order).
        let w_max = subtasks.iter().map(|y| y.nrows()).max().unwrap_or(1) as u128;
        let (t, m) = (demo.nrows() as u128, subtasks.len() as u128);
        let piece = (PIECE_ROWS as u128).max(4 * w_max) + 2 * w_max;
        let bytes = 8 * (t + m * piece * (1 + demo.ncols() as u128));
        let limit = memory_limit(self.memory_limit);
        if bytes > limit {
            return Err(Error::LabelsTooLarge { bytes, limit });
        }
        let scan = check_values(demo, subtasks)?;
        self.at_scale(demo, subtasks, scan, 8 * t, |demo, subtasks, scan, _| {
            self.labels_of(demo, subtasks, scan)
        })
    }

    /// [`Segmenter::labels`] of checked input.
    fn labels_of(
        &self,
        demo: ArrayView2<f64>,
        subtasks: &[ArrayView2<f64>],
        scan: &Scan,
    ) -> Result<Array1<i64>> {
        let t = demo.nrows();
        let corr =
            Correlator::new(self.metric, demo, subtasks, self.method, scan).polling(&self.cancel);
        let widths: Vec<usize> = subtasks.iter().map(|y| y.nrows()).collect();
        let w_max = widths.iter().copied().max().unwrap_or(1);
        let bounded = scan.curves_bounded(w_max, demo.ncols());
        let unit = corr.unit();
        // Rows per piece: a multiple of the block step, large against the sub-tasks.
        let rows = (PIECE_ROWS.max(4 * w_max)).div_ceil(unit) * unit;
        let mut labels = Vec::with_capacity(t);
        let out = &mut labels.spare_capacity_mut()[..t];
        for a in (0..t).step_by(rows) {
            let b = (a + rows).min(t);
            let n0 = (a + 1).saturating_sub(w_max) / unit * unit;
            let pieces = corr.compute(n0..b);
            self.cancel.check()?;
            for (i, p) in pieces.iter().enumerate() {
                if !bounded && !p.iter().fold(true, |ok, v| ok & v.is_finite()) {
                    return Err(Error::Overflow { subtask: i });
                }
            }
            let views: Vec<&[f64]> = pieces.iter().map(|p| p.as_slice()).collect();
            fill_rows(&views, &widths, a - n0, &mut out[a..b]);
        }
        // SAFETY: the pieces cover rows 0 .. t, and `fill_rows` wrote every label of each.
        unsafe { labels.set_len(t) };
        Ok(Array1::from(labels))
    }

    /// The similarity curve of every sub-task, validated like [`Segmenter::segment`].
    pub fn curves(
        &self,
        demo: ArrayView2<f64>,
        subtasks: &[ArrayView2<f64>],
    ) -> Result<Vec<Array1<f64>>> {
        check_shapes(self.metric, demo, subtasks)?;
        let bytes = result_bytes(demo, subtasks);
        self.check_limit(bytes)?;
        let scan = check_values(demo, subtasks)?;
        self.at_scale(demo, subtasks, scan, bytes, |demo, subtasks, scan, k| {
            let out = self.scaled_curves(demo, subtasks, scan)?;
            // The data was scaled by 2^k: SSE and CCS curves by 2^2k (COS: k = 0).
            let back = -2 * k;
            out.into_iter()
                .enumerate()
                .map(|(i, mut c)| {
                    if back != 0 && !c.par_chunks_mut(1 << 16).all(|ch| scale_back(ch, back)) {
                        return Err(if back > 0 {
                            Error::Overflow { subtask: i }
                        } else {
                            Error::Underflow { subtask: i }
                        });
                    }
                    Ok(Array1::from(c))
                })
                .collect()
        })
    }

    /// The curves of checked input as computed (at the scale [`Segmenter::at_scale`]
    /// chose), [`Error::Overflow`] if one is not finite.
    fn scaled_curves(
        &self,
        demo: ArrayView2<f64>,
        subtasks: &[ArrayView2<f64>],
        scan: &Scan,
    ) -> Result<Vec<Vec<f64>>> {
        let out = curves(self.metric, demo, subtasks, self.method, scan, &self.cancel);
        self.cancel.check()?;
        let t_max = subtasks.iter().map(|y| y.nrows()).max().unwrap_or(1);
        if !scan.curves_bounded(t_max, demo.ncols()) {
            for (i, c) in out.iter().enumerate() {
                let finite = c
                    .par_chunks(1 << 16)
                    .all(|ch| ch.iter().fold(true, |ok, v| ok & v.is_finite()));
                if !finite {
                    return Err(Error::Overflow { subtask: i });
                }
            }
        }
        Ok(out)
    }

    /// [`Error::TooLarge`] if `bytes` exceed [`Segmenter::memory_limit`] (or what can be
    /// addressed).
    fn check_limit(&self, bytes: u128) -> Result<()> {
        let limit = memory_limit(self.memory_limit);
        if bytes > limit {
            return Err(Error::TooLarge { bytes, limit });
        }
        Ok(())
    }

    /// Runs `f` on the inputs at the scale the metric computes at (see `scale.rs`): SSE and
    /// CCS on scaled copies where the largest `|value|` is outside `2^±WINDOW` (`k`, the
    /// shift applied, is then nonzero: `x · 2^k`), else, and for COS always, on the inputs
    /// as given (`k = 0`). `result` is what the call allocates besides the copies, for the
    /// memory limit.
    fn at_scale<R>(
        &self,
        demo: ArrayView2<f64>,
        subtasks: &[ArrayView2<f64>],
        scan: Scan,
        result: u128,
        f: impl FnOnce(ArrayView2<f64>, &[ArrayView2<f64>], &Scan, i32) -> Result<R>,
    ) -> Result<R> {
        let k = match self.metric {
            Metric::Cos => 0, // unit tangents: scale-free already
            _ => paper_shift(scan.largest()),
        };
        if k == 0 {
            return f(demo, subtasks, &scan, 0);
        }
        let rows = demo.nrows() + subtasks.iter().map(|y| y.nrows()).sum::<usize>();
        self.check_limit(result.saturating_add(8 * rows as u128 * demo.ncols() as u128))?;
        let x = scaled(demo, k);
        let ys: Vec<Array2<f64>> = subtasks.iter().map(|y| scaled(*y, k)).collect();
        let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
        let scan = check_values(x.view(), &views)?; // finite: the scaling is exact
        f(x.view(), &views, &scan, k)
    }
}

/// Every value of `values` times `2^k`, if each is exactly representable.
fn scale_back(values: &mut [f64], k: i32) -> bool {
    values.iter_mut().all(|v| match ldexp_exact(*v, k) {
        Some(r) => {
            *v = r;
            true
        }
        None => false,
    })
}

/// The similarity curve of one sub-task over `demo`.
///
/// ```
/// use ndarray::array;
/// let s = pfcs_core::similarity(
///     array![[1.0], [2.0], [3.0]].view(), array![[1.0], [1.0]].view(),
///     pfcs_core::Metric::Ccs, pfcs_core::Method::Direct,
/// ).unwrap();
/// assert_eq!(s.to_vec(), vec![3.0, 5.0]);
/// ```
pub fn similarity(
    demo: ArrayView2<f64>,
    subtask: ArrayView2<f64>,
    metric: Metric,
    method: Method,
) -> Result<Array1<f64>> {
    let seg = Segmenter {
        metric,
        method,
        ..Default::default()
    };
    let mut out = seg.curves(demo, &[subtask])?;
    Ok(out.pop().unwrap_or_default())
}

/// Checks everything the computation relies on; nothing after this can fail.
pub fn validate(metric: Metric, demo: ArrayView2<f64>, subtasks: &[ArrayView2<f64>]) -> Result<()> {
    check_shapes(metric, demo, subtasks)?;
    let bytes = result_bytes(demo, subtasks);
    if bytes > isize::MAX as u128 {
        return Err(Error::TooLarge {
            bytes,
            limit: isize::MAX as u128,
        });
    }
    check_values(demo, subtasks).map(|_| ())
}

/// The bytes a segmentation allocates: its curves and score matrix, plus a row-major copy
/// of the demonstration where it is not one already.
pub fn result_bytes(demo: ArrayView2<f64>, subtasks: &[ArrayView2<f64>]) -> u128 {
    let (t, m) = (demo.nrows() as u128, subtasks.len() as u128);
    let curves: u128 = subtasks
        .iter()
        .map(|y| t + 1 - (y.nrows() as u128).min(t))
        .sum();
    let copy = if demo.is_standard_layout() {
        0
    } else {
        t * demo.ncols() as u128
    };
    8 * (t * m + curves + copy)
}

/// Runs of equal labels, in time order, with each run's score from `scores` (`Q`).
///
/// ```
/// use ndarray::array;
/// let runs = pfcs_core::segments(array![0, 0, -1, 1].view(), array![[1.0, 0.0], [2.0, 0.0], [0.0, 0.0], [0.0, 5.0]].view()).unwrap();
/// assert_eq!(runs.iter().map(|s| (s.label, s.start, s.stop)).collect::<Vec<_>>(),
///            vec![(Some(0), 0, 2), (None, 2, 3), (Some(1), 3, 4)]);
/// assert_eq!(runs[0].score, 2.0);
/// ```
///
/// Labels must be [`UNLABELLED`] or a column of `scores`, one per row.
pub fn segments(labels: ArrayView1<i64>, scores: ArrayView2<f64>) -> Result<Vec<Segment>> {
    if labels.len() != scores.nrows() {
        return Err(Error::ShapeMismatch(format!(
            "{} labels for a score matrix of {} rows",
            labels.len(),
            scores.nrows()
        )));
    }
    let m = scores.ncols() as i64;
    if let Some(bad) = labels
        .iter()
        .find(|&&l| l != UNLABELLED && !(0..m).contains(&l))
    {
        return Err(Error::ShapeMismatch(format!(
            "label {bad} is neither -1 (unlabelled) nor a sub-task index 0..{m}"
        )));
    }
    Ok(split(labels, scores.ncols(), |l, start, stop| {
        scores
            .column(l)
            .slice(ndarray::s![start..stop])
            .fold(f64::NEG_INFINITY, |a, &b| a.max(b))
    }))
}

/// [`segments`] scored from the curves: a run's score is the best window covering any of
/// its samples.
fn runs(labels: ArrayView1<i64>, curves: &[&[f64]]) -> Vec<Segment> {
    let t = labels.len();
    split(labels, curves.len(), |l, start, stop| {
        let curve = curves[l];
        let width = (t + 1).saturating_sub(curve.len());
        let (lo, hi) = ((start + 1).saturating_sub(width), stop.min(curve.len()));
        curve.get(lo..hi).map_or(f64::NAN, largest)
    })
}

/// The largest value (NaNs skipped; `-inf` if there is none), in eight independent lanes:
/// `f64::max` in one chain waits on every comparison, and a run's windows can span a
/// whole curve. A maximum does not depend on the order it is taken in.
fn largest(values: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { largest_avx2(values) };
    }
    largest_portable(values)
}

fn largest_portable(values: &[f64]) -> f64 {
    let mut lanes = [f64::NEG_INFINITY; 8];
    let chunks = values.chunks_exact(8);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (m, &v) in lanes.iter_mut().zip(chunk) {
            *m = if v > *m { v } else { *m };
        }
    }
    fold_lanes(rest, &lanes)
}

/// The rest of the values, then the lanes, in order: ties (signed zeros) go to the first.
fn fold_lanes(rest: &[f64], lanes: &[f64; 8]) -> f64 {
    rest.iter()
        .chain(lanes)
        .fold(f64::NEG_INFINITY, |a, &b| if b > a { b } else { a })
}

/// [`largest_portable`]'s lanes in two AVX registers (`_mm256_max_pd(v, m)` is `if v > m
/// { v } else { m }`), then the same fold: the same value, bits included.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn largest_avx2(values: &[f64]) -> f64 {
    use std::arch::x86_64::*;
    let chunks = values.chunks_exact(8);
    let rest = chunks.remainder();
    let mut lanes = [f64::NEG_INFINITY; 8];
    // SAFETY: each chunk holds 8 values, two loads of 4; `lanes` holds two stores of 4.
    unsafe {
        let (mut lo, mut hi) = (
            _mm256_set1_pd(f64::NEG_INFINITY),
            _mm256_set1_pd(f64::NEG_INFINITY),
        );
        for chunk in chunks {
            lo = _mm256_max_pd(_mm256_loadu_pd(chunk.as_ptr()), lo);
            hi = _mm256_max_pd(_mm256_loadu_pd(chunk.as_ptr().add(4)), hi);
        }
        _mm256_storeu_pd(lanes.as_mut_ptr(), lo);
        _mm256_storeu_pd(lanes.as_mut_ptr().add(4), hi);
    }
    fold_lanes(rest, &lanes)
}

/// The rows `k` in `lo..hi` (`lo >= 1`) where `z[k] != z[k - 1]`, ascending. Runs are
/// long, so eight rows at a time are first tested together (a branch-free test the
/// compiler vectorises), and only a group with a change is looked at row by row.
fn changes(z: &[i64], lo: usize, hi: usize) -> Vec<usize> {
    const GROUP: usize = 8;
    let mut out = Vec::new();
    let mut k = lo;
    while k + GROUP <= hi {
        let (now, before) = (&z[k..k + GROUP], &z[k - 1..k - 1 + GROUP]);
        let any = now
            .iter()
            .zip(before)
            .fold(false, |any, (a, b)| any | (a != b));
        if any {
            out.extend((k..k + GROUP).filter(|&i| z[i] != z[i - 1]));
        }
        k += GROUP;
    }
    out.extend((k..hi).filter(|&i| z[i] != z[i - 1]));
    out
}

/// Splits labels into runs; `score(label, start, stop)` scores a labelled run. Long label
/// arrays are split and scored in parallel (the runs do not depend on how).
fn split(
    labels: ArrayView1<i64>,
    m: usize,
    score: impl Fn(usize, usize, usize) -> f64 + Sync,
) -> Vec<Segment> {
    let t = labels.len();
    if t == 0 {
        return Vec::new();
    }
    let starts: Vec<usize> = match labels.as_slice() {
        Some(z) if t >= PARALLEL_RUNS => in_pool(|| {
            let parts: Vec<Vec<usize>> = (0..t.div_ceil(PARALLEL_RUNS))
                .into_par_iter()
                .map(|c| {
                    let lo = (c * PARALLEL_RUNS).max(1);
                    let hi = ((c + 1) * PARALLEL_RUNS).min(t);
                    changes(z, lo, hi)
                })
                .collect();
            std::iter::once(0)
                .chain(parts.into_iter().flatten())
                .collect()
        }),
        Some(z) => std::iter::once(0).chain(changes(z, 1, t)).collect(),
        None => std::iter::once(0)
            .chain((1..t).filter(|&k| labels[k] != labels[k - 1]))
            .collect(),
    };
    let run = |(n, &start): (usize, &usize)| {
        let stop = starts.get(n + 1).copied().unwrap_or(t);
        let label = usize::try_from(labels[start]).ok().filter(|&l| l < m);
        Segment {
            label,
            start,
            stop,
            score: label.map_or(f64::NAN, |l| score(l, start, stop)),
        }
    };
    if t >= PARALLEL_RUNS {
        in_pool(|| starts.par_iter().enumerate().map(run).collect())
    } else {
        starts.iter().enumerate().map(run).collect()
    }
}

/// Labels from which [`split`] runs in parallel.
const PARALLEL_RUNS: usize = 1 << 16;

#[cfg(test)]
mod tests {
    use super::{changes, largest, largest_portable};

    #[test]
    fn changes_are_the_rows_that_differ_from_the_previous_one() {
        let mut s = 1u64;
        for (len, run) in [
            (1usize, 1u64),
            (2, 1),
            (9, 2),
            (17, 1),
            (100, 3),
            (1000, 40),
            (4099, 700),
        ] {
            let z: Vec<i64> = (0..len)
                .scan(0i64, |l, _| {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                    if (s >> 33) % run == 0 {
                        *l = ((s >> 40) % 4) as i64 - 1;
                    }
                    Some(*l)
                })
                .collect();
            let want: Vec<usize> = (1..len).filter(|&k| z[k] != z[k - 1]).collect();
            assert_eq!(changes(&z, 1.min(len), len), want, "len {len}");
            for lo in [1, 3, 8, 9].into_iter().filter(|&lo| lo < len) {
                let part: Vec<usize> = want.iter().copied().filter(|&k| k >= lo).collect();
                assert_eq!(changes(&z, lo, len), part, "len {len} lo {lo}");
            }
        }
    }

    /// The lanes give the one-chain maximum for every length and position of the maximum,
    /// skipping NaNs, and `-inf` for no value.
    #[test]
    fn largest_is_the_plain_maximum() {
        for len in 0..40 {
            for at in 0..len.max(1) {
                let mut v: Vec<f64> = (0..len).map(|k| ((k * 7919) % 13) as f64 - 6.0).collect();
                if len > 0 {
                    v[at] = 100.0 + at as f64;
                    v[(at + 3) % len] = f64::NAN;
                }
                let plain = v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
                assert_eq!(
                    largest(&v).to_bits(),
                    plain.to_bits(),
                    "len {len}, max at {at}"
                );
            }
        }
        assert_eq!(largest(&[f64::NAN; 9]), f64::NEG_INFINITY);
        // The dispatched (AVX2) lanes keep the portable bits: signed-zero ties, NaNs.
        let specials = [0.0, -0.0, f64::NAN, -1.0, f64::NEG_INFINITY];
        let mut s = 3u64;
        for len in 0..70 {
            let v: Vec<f64> = (0..len)
                .map(|_| {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                    specials[(s >> 33) as usize % specials.len()]
                })
                .collect();
            assert_eq!(
                largest(&v).to_bits(),
                largest_portable(&v).to_bits(),
                "len {len}"
            );
        }
    }
}
