//! The whole pipeline: validate, correlate, score, assign.

use ndarray::{Array1, Array2, ArrayView1, ArrayView2};

use crate::assign::{fill, gaps, Mode, UNLABELLED};
use crate::correlate::{curves, Method};
use crate::error::{Error, Input, Result};
use crate::metric::Metric;
use crate::score::score_matrix;

/// The choices of a segmentation: the metric and the assignment mode are the method's only
/// ones; `method` picks how curves are computed and changes nothing but rounding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Segmenter {
    /// The similarity metric (default COS).
    pub metric: Metric,
    /// The assignment (default fill).
    pub mode: Mode,
    /// How curves are computed (default Auto).
    pub method: Method,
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

/// The result of [`Segmenter::segment`].
#[derive(Clone, Debug)]
pub struct Segmentation {
    /// Per sample the sub-task index, or [`UNLABELLED`] (-1).
    pub labels: Array1<i64>,
    /// `Q`, `T x M`: per sample and sub-task the best covering window's similarity.
    pub scores: Array2<f64>,
    /// Per sub-task the similarity curve `s`, of length `T - t_i + 1`.
    pub curves: Vec<Array1<f64>>,
}

impl Segmentation {
    /// The labels as runs, in time order, covering every sample.
    pub fn segments(&self) -> Vec<Segment> {
        segments(self.labels.view(), self.scores.view())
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
    pub fn segment(&self, demo: ArrayView2<f64>, subtasks: &[ArrayView2<f64>]) -> Result<Segmentation> {
        let curves = self.curves(demo, subtasks)?;
        let views: Vec<&[f64]> = curves.iter().map(|c| c.as_slice().unwrap_or(&[])).collect();
        let scores = score_matrix(&views, demo.nrows())?;
        let labels = match self.mode {
            Mode::Fill => fill(scores.view()),
            Mode::Gaps => {
                let lengths: Vec<usize> = subtasks.iter().map(|y| y.nrows()).collect();
                gaps(scores.view(), &lengths)?
            }
        };
        Ok(Segmentation { labels, scores, curves })
    }

    /// The similarity curve of every sub-task, validated like [`Segmenter::segment`].
    pub fn curves(&self, demo: ArrayView2<f64>, subtasks: &[ArrayView2<f64>]) -> Result<Vec<Array1<f64>>> {
        validate(self.metric, demo, subtasks)?;
        let out = curves(self.metric, demo, subtasks, self.method);
        out.into_iter()
            .enumerate()
            .map(|(i, c)| {
                if c.iter().all(|v| v.is_finite()) {
                    Ok(Array1::from(c))
                } else {
                    Err(Error::Overflow { subtask: i })
                }
            })
            .collect()
    }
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
    let seg = Segmenter { metric, method, ..Default::default() };
    let mut out = seg.curves(demo, &[subtask])?;
    Ok(out.pop().unwrap_or_default())
}

/// Checks everything the computation relies on; nothing after this can fail.
pub fn validate(metric: Metric, demo: ArrayView2<f64>, subtasks: &[ArrayView2<f64>]) -> Result<()> {
    let (t, d) = demo.dim();
    if t == 0 {
        return Err(Error::EmptyDemo);
    }
    if d == 0 {
        return Err(Error::NoDimensions);
    }
    if subtasks.is_empty() {
        return Err(Error::NoSubtasks);
    }
    for (i, y) in subtasks.iter().enumerate() {
        let (len, dy) = y.dim();
        if dy != d {
            return Err(Error::DimensionMismatch { subtask: i, expected: d, found: dy });
        }
        if len < metric.min_len() {
            return Err(Error::SubtaskTooShort { subtask: i, len, min: metric.min_len(), metric: metric.name() });
        }
        if len > t {
            return Err(Error::SubtaskTooLong { subtask: i, len, demo_len: t });
        }
    }
    let bytes = result_bytes(t, subtasks);
    if bytes > isize::MAX as u128 {
        return Err(Error::TooLarge { bytes });
    }
    finite(demo, Input::Demo)?;
    for (i, y) in subtasks.iter().enumerate() {
        finite(*y, Input::Subtask(i))?;
    }
    Ok(())
}

/// The bytes of the score matrix and the curves of a segmentation.
pub fn result_bytes(demo_len: usize, subtasks: &[ArrayView2<f64>]) -> u128 {
    let (t, m) = (demo_len as u128, subtasks.len() as u128);
    let curves: u128 = subtasks.iter().map(|y| t + 1 - (y.nrows() as u128).min(t)).sum();
    8 * (t * m + curves)
}

fn finite(a: ArrayView2<f64>, input: Input) -> Result<()> {
    if a.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    let ((row, col), &value) = a.indexed_iter().find(|(_, v)| !v.is_finite()).unwrap_or(((0, 0), &f64::NAN));
    Err(Error::NonFinite { input, row, col, value })
}

/// Runs of equal labels, in time order, with each run's score from `scores` (`Q`).
///
/// ```
/// use ndarray::array;
/// let runs = pfcs_core::segments(array![0, 0, -1, 1].view(), array![[1.0, 0.0], [2.0, 0.0], [0.0, 0.0], [0.0, 5.0]].view());
/// assert_eq!(runs.iter().map(|s| (s.label, s.start, s.stop)).collect::<Vec<_>>(),
///            vec![(Some(0), 0, 2), (None, 2, 3), (Some(1), 3, 4)]);
/// assert_eq!(runs[0].score, 2.0);
/// ```
pub fn segments(labels: ArrayView1<i64>, scores: ArrayView2<f64>) -> Vec<Segment> {
    let mut out = Vec::new();
    let mut start = 0;
    for k in 1..=labels.len() {
        if k == labels.len() || labels[k] != labels[start] {
            let label = usize::try_from(labels[start]).ok().filter(|&l| l < scores.ncols());
            let score = match label {
                Some(l) if k <= scores.nrows() => {
                    scores.column(l).slice(ndarray::s![start..k]).fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                }
                _ => f64::NAN,
            };
            debug_assert!(labels[start] == UNLABELLED || label.is_some());
            out.push(Segment { label, start, stop: k, score });
            start = k;
        }
    }
    out
}
