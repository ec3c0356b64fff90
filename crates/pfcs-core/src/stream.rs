//! Online (streaming) segmentation: samples are pushed as they arrive, completed sub-task
//! detections come out with bounded latency and memory.
//!
//! # Scores
//!
//! Every pushed sample `k` completes one window per sub-task `i` (once `k >= t_i - 1`): the
//! window of offset `n = k - t_i + 1`, samples `n ..= k`. Its similarity is computed by the
//! definition over the window (`O(t_i · d)` per sample and sub-task), with the same
//! transformed rows (COS: the same unit tangents) and the same eight-lane summation as
//! [`Method::Direct`](crate::Method::Direct), so it equals `similarity(demo, y_i, metric,
//! Method::Direct)[n]` bit for bit, and the FFT curve to rounding.
//!
//! # The detection rule
//!
//! Windows are *decided* in order of their last sample `e` (ties: sub-task index). With
//! `T_max = max_i t_i`, every window that overlaps a window ending at `e` ends at most at
//! `e + T_max - 1`, so window `(i, e)` is decided when sample `e + T_max - 1` is pushed
//! (or at [`StreamSegmenter::finish`]). A window is *blocked* when it shares a sample with a
//! detection already emitted. A decided window `W` becomes a [`Detection`] if and only if
//!
//! 1. `W` is not blocked, and
//! 2. every other window `V` of **any** sub-task that shares a sample with `W` and is not
//!    blocked has a lower score — or an equal score and comes later in the decision order.
//!
//! So a detection is a local maximum of the whole score field (over all sub-tasks and all
//! overlapping offsets), after windows that collide with earlier detections are discarded.
//! Detections never overlap, come out in time order, and each one is exactly one full
//! window `start .. start + t_i`.
//!
//! **Latency**: a detection `start .. stop` is returned by the push of sample
//! `stop - 1 + (T_max - 1)`, i.e. at most `T_max - 1` samples after its last sample
//! ([`StreamSegmenter::latency`]). No rule can do better for a detection whose window can
//! still be beaten by a longer sub-task's window that has not ended yet.
//!
//! **Memory**: the transformed sub-tasks (`Σ t_i · d`), a mirrored ring of the last
//! `T_max + 1` samples or tangents (`2 (T_max + 1) d`), per sub-task a ring of the last
//! `2 T_max` window scores (`2 M T_max`), and the detections that can still block an
//! undecided window (those ending within the last `3 T_max` samples) — all independent of
//! the recording's length ([`StreamSegmenter::buffered`]).
//!
//! # How it differs from offline [`Mode::Gaps`](crate::Mode::Gaps)
//!
//! Offline gaps (Algorithm 1) sees the whole recording: it takes the globally best window
//! first, places **each sub-task at most once**, and lets a later sub-task label only the
//! *free* samples of its best window (a window is truncated at the first sample taken
//! earlier, and may start inside a taken region, labelling from its first free sample). No
//! rule with bounded latency can know the global maximum, so the stream differs in exactly
//! these ways:
//!
//! - a sub-task may be detected **any number of times** (once per local maximum), or never;
//! - the competition is **local**: a window only has to beat the windows that overlap it,
//!   not every window of the recording;
//! - detections are **whole windows** (`t_i` samples), never truncated; a window that
//!   collides with an earlier detection is discarded instead of being shortened, so
//!   samples between detections stay unlabelled;
//! - the ordering is by time of decision, not by score: a window that beats an overlapping
//!   *earlier* detection cannot displace it (it is blocked). Because a detection had to beat
//!   every unblocked window overlapping it, this only happens when the earlier detection's
//!   competitor was itself blocked.
//!
//! The globally best window (if unique) is always detected, as in gaps.
//!
//! ## Comparison on a whole recording
//!
//! Table-setting full task `fetch_recorded_demo_1730997119` (7338 samples, raw, sub-tasks
//! plate 1730996323, napkin 1730996415, cup 1730996653, fork 1730996760, spoon 1730996917),
//! every sample pushed, then `finish`; "agreement" is the share of samples with the same
//! label (unlabelled counts as a label), "accuracy" is against the published ground truth.
//! Produced by `examples/segment_csv.rs --metric M --compare --truth 0,1125,2591,3986,5666`:
//!
//! | metric | offline gaps (start..stop) | stream detections (start..stop, reported at) | label agreement | IoU plate / napkin / cup / fork / spoon | accuracy gaps → stream |
//! |---|---|---|---|---|---|
//! | COS | plate 40..848, napkin 848..4017, cup 4017..4073, fork 4073..5739, spoon 5739..7338 | napkin 848..4017 (sample 7184), fork 4073..5739 (finish), cup 5957..7338 (finish) | 66.43% | 0 / 1.000 / 0 / 1.000 / 0 | 74.49% → 41.69% |
//! | SSE | plate 46..1053, napkin 1053..1511, spoon 1511..2877, cup 2877..4258, fork 4258..5924 | plate 46..1053 (sample 4220), cup 2877..4258 (finish), cup 5957..7338 (finish) | 33.62% | 1.000 / 0 / 0.500 / 0 / 0 | 53.28% → 28.84% |
//! | CCS | plate 1282..1283, spoon 1283..1284, napkin 1284..4453, fork 4453..6119, cup 6119..7338 | napkin 1284..4453, fork 5672..7338 (both at finish) | 66.75% | 0 / 1.000 / 0 / 0.155 / 0 | 34.34% → 17.81% |
//!
//! Where the stream detects a window, it is the one gaps placed first or a window gaps placed
//! whole (COS napkin and fork, SSE plate and cup, CCS napkin: identical samples). The
//! difference is the rest: gaps fits plate and spoon (COS) or napkin, spoon and fork (SSE)
//! into the space the first placements leave, **truncated** (COS plate keeps 808 of its 1007
//! samples, spoon 1599 of 1629); the stream keeps whole windows only, and every window of
//! those sub-tasks overlaps a higher-scoring window of another sub-task, so none is a local
//! maximum (COS, CCS: the napkin template has 3169 samples, more than twice its true
//! segment, and these scores grow with length; SSE: the shorter plate and cup templates,
//! whose errors are summed over fewer samples). The end of the recording has no room for a
//! whole spoon window after fork (COS), and the stream detects cup there instead (COS), or a
//! second cup (SSE: a repeat, which gaps cannot make). Latency on this task: at most 3168
//! samples (70 s at 45 Hz); most detections come at `finish` because the recording ends
//! less than `T_max` samples after them.
//!
//! The stream's score curves equal the offline ones, so all differences come from the
//! assignment rule above.

use std::collections::VecDeque;

use ndarray::Array2;

use crate::check::{check_subtask_values, check_subtasks};
use crate::correlate::window_sum;
use crate::error::{Error, Input, Result};
use crate::metric::{unit_tangent, unit_tangents, Metric};

/// A sub-task found in the stream: samples `start .. stop` (exclusive, counted from the
/// first sample pushed since creation or the last [`StreamSegmenter::finish`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// The sub-task's index, in the order given to [`StreamSegmenter::new`].
    pub subtask: usize,
    /// The window's first sample.
    pub start: usize,
    /// One past its last sample; `stop - start` is the sub-task's length `t_i`.
    pub stop: usize,
    /// The window's similarity (the offline curve value `s_start`).
    pub score: f64,
}

/// An online segmenter: push samples one by one, receive [`Detection`]s.
///
/// ```
/// use ndarray::array;
/// use pfcs_core::{Metric, StreamSegmenter};
///
/// let right = array![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
/// let up = array![[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]];
/// let mut stream = StreamSegmenter::new(vec![right, up], Metric::Cos)?;
/// let mut found = Vec::new();
/// for sample in [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0], [2.0, 3.0]] {
///     found.extend(stream.push(&sample)?); // detections as soon as they are final
/// }
/// found.extend(stream.finish()); // the rest, at the end of the recording
/// let runs: Vec<_> = found.iter().map(|d| (d.subtask, d.start, d.stop)).collect();
/// assert_eq!(runs, vec![(0, 0, 3), (1, 3, 6)]);
/// # Ok::<(), pfcs_core::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct StreamSegmenter {
    metric: Metric,
    d: usize,
    /// `t_i`, in samples.
    lens: Vec<usize>,
    /// Per sub-task its transformed rows, row-major (COS: `t_i - 1` unit tangents).
    templates: Vec<Vec<f64>>,
    t_max: usize,
    /// Rows of the ring (`T_max + 1`: one spare, so a rejected sample overwrites nothing
    /// still needed).
    cap: usize,
    /// The transformed rows of the stream (samples, or COS tangents), each written at slot
    /// `r % cap` and `r % cap + cap`, so any `<= cap` consecutive rows are contiguous.
    ring: Vec<f64>,
    /// COS: the previous sample, for the next tangent.
    prev: Vec<f64>,
    /// Scratch for one transformed row.
    row: Vec<f64>,
    /// Per sub-task the scores of the windows ending at the last `2 T_max` samples, at
    /// `e % (2 T_max)`.
    scores: Vec<Vec<f64>>,
    /// Scores of the windows ending at the current sample (scratch, then committed).
    fresh: Vec<f64>,
    /// Samples accepted so far.
    seen: usize,
    /// The next window end `e` to decide.
    decided: usize,
    /// Emitted detections that may still block an undecided window, in time order.
    recent: VecDeque<Detection>,
}

impl StreamSegmenter {
    /// A segmenter for `subtasks` (each `t_i x d`, the same `d`) under `metric`.
    ///
    /// Errors: no sub-tasks, zero dimensions, differing dimensions, a sub-task shorter than
    /// the metric needs (COS: 2 samples), or a non-finite value.
    pub fn new(subtasks: Vec<Array2<f64>>, metric: Metric) -> Result<Self> {
        let first = subtasks.first().ok_or(Error::NoSubtasks)?;
        let d = first.ncols();
        if d == 0 {
            return Err(Error::NoDimensions);
        }
        let views: Vec<_> = subtasks.iter().map(|y| y.view()).collect();
        check_subtasks(metric, d, &views, None)?;
        check_subtask_values(&views)?;
        let lens: Vec<usize> = subtasks.iter().map(|y| y.nrows()).collect();
        let templates = subtasks
            .iter()
            .map(|y| match metric {
                Metric::Cos => unit_tangents(y.view()).iter().copied().collect(),
                _ => y.iter().copied().collect(),
            })
            .collect();
        let t_max = lens.iter().copied().max().unwrap_or(1);
        let cap = t_max + 1;
        let m = lens.len();
        Ok(StreamSegmenter {
            metric,
            d,
            lens,
            templates,
            t_max,
            cap,
            ring: vec![0.0; 2 * cap * d],
            prev: vec![0.0; d],
            row: vec![0.0; d],
            scores: vec![vec![f64::NAN; 2 * t_max]; m],
            fresh: vec![f64::NAN; m],
            seen: 0,
            decided: 0,
            recent: VecDeque::new(),
        })
    }

    /// The metric.
    pub fn metric(&self) -> Metric {
        self.metric
    }

    /// The number of dimensions a sample must have.
    pub fn dims(&self) -> usize {
        self.d
    }

    /// The sub-tasks' lengths `t_i`.
    pub fn lengths(&self) -> &[usize] {
        &self.lens
    }

    /// Samples accepted since creation or the last [`StreamSegmenter::finish`].
    pub fn samples_seen(&self) -> usize {
        self.seen
    }

    /// `T_max - 1`: a detection is returned at most this many samples after its last sample.
    pub fn latency(&self) -> usize {
        self.t_max - 1
    }

    /// The number of `f64` (and detections) held: a constant `Σ t_i d + 2 (T_max + 1) d +
    /// 2 M T_max + 3 d + M` plus the few detections that can still block an undecided window;
    /// it does not grow with the recording.
    pub fn buffered(&self) -> usize {
        self.templates.iter().map(Vec::capacity).sum::<usize>()
            + self.ring.capacity()
            + self.prev.capacity()
            + self.row.capacity()
            + self.scores.iter().map(Vec::capacity).sum::<usize>()
            + self.fresh.capacity()
            + self.recent.capacity()
    }

    /// Per sub-task the score of the window ending at the latest sample (`None` while fewer
    /// than `t_i` samples have been pushed).
    pub fn latest_scores(&self) -> Vec<Option<f64>> {
        let Some(k) = self.seen.checked_sub(1) else {
            return vec![None; self.lens.len()];
        };
        (0..self.lens.len())
            .map(|i| (k + 1 >= self.lens[i]).then(|| self.score(i, k)))
            .collect()
    }

    /// Pushes the next sample (`d` values) and returns the detections that became final.
    ///
    /// Errors (the sample is then ignored and the stream stays as it was): a sample of the
    /// wrong length ([`Error::ShapeMismatch`]), a non-finite value ([`Error::NonFinite`] with
    /// the sample's index as its row), or a similarity that overflows `f64`
    /// ([`Error::Overflow`]).
    pub fn push(&mut self, sample: &[f64]) -> Result<Vec<Detection>> {
        let d = self.d;
        if sample.len() != d {
            return Err(Error::ShapeMismatch(format!(
                "the sample has {} values but the sub-tasks have {d} dimensions",
                sample.len()
            )));
        }
        if let Some((col, &value)) = sample.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFinite {
                input: Input::Demo,
                row: self.seen,
                col,
                value,
            });
        }
        let k = self.seen;
        // The transformed row this sample adds: itself, or (COS) the tangent from the previous
        // sample, which is row k - 1.
        let row_index = match self.metric {
            Metric::Cos if k == 0 => None,
            Metric::Cos => {
                unit_tangent(&self.prev, sample, &mut self.row);
                Some(k - 1)
            }
            _ => {
                self.row.copy_from_slice(sample);
                Some(k)
            }
        };
        if let Some(r) = row_index {
            // Slot r % cap held row r - cap, which no window ending at k or later reads.
            let slot = r % self.cap;
            self.ring[slot * d..(slot + 1) * d].copy_from_slice(&self.row);
            self.ring[(slot + self.cap) * d..(slot + self.cap + 1) * d].copy_from_slice(&self.row);
        }
        for i in 0..self.lens.len() {
            self.fresh[i] = f64::NAN;
            if k + 1 >= self.lens[i] {
                let rows = self.metric.transformed_len(self.lens[i]);
                let last = row_index.unwrap_or(0);
                let start = (last + 1 - rows) % self.cap;
                let window = &self.ring[start * d..(start + rows) * d];
                let s = window_sum(self.metric, &self.templates[i], window);
                if !s.is_finite() {
                    return Err(Error::Overflow { subtask: i });
                }
                self.fresh[i] = s;
            }
        }
        // Commit.
        let slots = 2 * self.t_max;
        for i in 0..self.lens.len() {
            self.scores[i][k % slots] = self.fresh[i];
        }
        self.prev.copy_from_slice(sample);
        self.seen = k + 1;
        let mut out = Vec::new();
        while self.decided + self.t_max - 1 <= k {
            self.decide_end(&mut out);
        }
        Ok(out)
    }

    /// Decides every window still pending, as if the recording ended here, returns those
    /// detections, and resets the segmenter for a new recording (sample indices restart at
    /// 0; the sub-tasks are kept).
    pub fn finish(&mut self) -> Vec<Detection> {
        let mut out = Vec::new();
        while self.decided < self.seen {
            self.decide_end(&mut out);
        }
        self.seen = 0;
        self.decided = 0;
        self.recent.clear();
        self.scores.iter_mut().for_each(|s| s.fill(f64::NAN));
        out
    }

    /// The score of sub-task `i`'s window ending at `e` (must be in the ring).
    fn score(&self, i: usize, e: usize) -> f64 {
        self.scores[i][e % (2 * self.t_max)]
    }

    /// Decides the windows ending at `self.decided`, in sub-task order.
    fn decide_end(&mut self, out: &mut Vec<Detection>) {
        let e = self.decided;
        // Detections that can no longer block anything still undecided: windows decided from
        // now on start at >= e - T_max + 1 and are compared with windows starting at
        // >= e - 2 T_max + 2.
        while self
            .recent
            .front()
            .is_some_and(|d| d.stop + 2 * self.t_max <= e)
        {
            self.recent.pop_front();
        }
        for i in 0..self.lens.len() {
            if e + 1 >= self.lens[i] && self.wins(i, e) {
                let t = self.lens[i];
                let det = Detection {
                    subtask: i,
                    start: e + 1 - t,
                    stop: e + 1,
                    score: self.score(i, e),
                };
                self.recent.push_back(det);
                out.push(det);
            }
        }
        self.decided = e + 1;
    }

    /// Whether window `(i, e)` is unblocked and beats every unblocked window overlapping it.
    fn wins(&self, i: usize, e: usize) -> bool {
        let n = e + 1 - self.lens[i];
        if self.recent.iter().any(|d| d.start <= e && n < d.stop) {
            return false;
        }
        let s = self.score(i, e);
        let last = self.seen - 1;
        for (j, &tj) in self.lens.iter().enumerate() {
            // Windows of j ending at f overlap n..=e iff n <= f <= e + tj - 1.
            let lo = n.max(tj - 1);
            let hi = (e + tj - 1).min(last);
            if lo > hi {
                continue;
            }
            // Window (j, f) is blocked iff some detection D has D.start <= f <= D.stop + tj - 2;
            // detections are in time order, so these intervals are too.
            let mut blocks = self
                .recent
                .iter()
                .map(|d| (d.start, d.stop + tj - 2))
                .filter(|&(_, b)| b >= lo)
                .peekable();
            for f in lo..=hi {
                if f == e && j == i {
                    continue;
                }
                while blocks.peek().is_some_and(|&(_, b)| b < f) {
                    blocks.next();
                }
                if blocks.peek().is_some_and(|&(a, _)| a <= f) {
                    continue;
                }
                let v = self.score(j, f);
                // Ties go to the earlier window in decision order (end, then sub-task).
                if v > s || (v == s && (f, j) < (e, i)) {
                    return false;
                }
            }
        }
        true
    }
}
