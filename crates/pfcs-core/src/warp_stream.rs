//! The warped chain online: push demonstration samples as they arrive, receive each
//! segment once it is final.
//!
//! # Algorithm
//!
//! The same dynamic programme as the offline [`Warper`] (the step pattern
//! `D[k][m] = dist(x_k, y_m) + min(D[k-1][m], D[k-1][m-1], D[k-1][m-2], entry)` over the
//! template rows of the chain states of an [`Occurrence`]), run one block mean of `stride`
//! samples at a time (Ney's one-pass algorithm). Instead of recovering the segment starts
//! afterwards, every cell carries where its segment started and a reference to the
//! *boundary record* of the chain before it (template, end, cost, previous record). A
//! record is created per chain state and block where a segment may end; records no cell or
//! later record refers to are collected after every block, so the memory is bounded by the
//! cells and the live chain hypotheses, not by the length of the recording.
//!
//! **Partial traceback**: the oldest record every live hypothesis descends from is the
//! *root*. While the root has exactly one live successor and no cell continues directly
//! from it, that successor's segment is on every hypothesis, so it is final: it is emitted
//! and becomes the root. [`WarpStream::finish`] emits the rest, traced back from the best
//! accepting state, as offline.
//!
//! # Equality with offline
//!
//! The costs are the same operations in the same order as the offline forward pass (the
//! same distances, the same minima, the same first row and first state of equals), so they
//! are bit-identical. Of equal costs a cell keeps the *later* segment start, which is what
//! the offline back-tracking chooses (it takes the latest start reaching the optimum). The
//! concatenation of everything emitted therefore equals
//! `Warper { runner_up: false, .. }.segment(..)` on the whole recording (class, template,
//! start, stop; costs to rounding), which the tests check on random cases for every
//! occurrence, with and without a known order, strides 1 to 4 and random chunk sizes.
//! Offline the start is found by a backward search accepting a start within `1e-12` of the
//! optimum; two starts that close but not equal are the only (theoretical) difference.
//!
//! Not online: the relaxation above [`MAX_ONCE_CLASSES`] classes with the order unknown
//! (refused), the [`WarpSegment::runner_up`] (NaN here), and the default
//! [`crate::WarpSegmenter`]'s boundary refinement at a stride finer than the automatic one,
//! which needs the whole recording (at the automatic stride the stream gives the default's
//! chain). The default *features* are online: [`WarpStream::with_features`]
//! decides them from the templates and transforms each sample as it arrives (first
//! differences are causal; the scales depend on the templates only).
//!
//! # Delay
//!
//! Exact, a segment is emitted once no live hypothesis disagrees about it: on clear data
//! well within the next segment, but with no bound, since a template may be slowed down
//! without bound and so the hypothesis "the earlier template is still going" may stay alive
//! to the end (on the table-setting recordings segments became final 2,800-6,200 samples
//! after their stop, median, with `repeat`, `subset` or a known order). [`WarpStream::with_max_delay`] bounds it by fixed-lag
//! decoding: every boundary older than the lag is decided by the current best hypothesis
//! and the hypotheses that disagree are dropped, so each segment comes at most
//! `max_delay + stride - 1` samples after its stop and the live boundary records are at most
//! `1 + S ⌈max_delay / stride⌉` (`S` chain states), at the price of optimality: the result
//! may differ from the offline one. Measured on the table-setting task in `docs/beyond.md`
//! (the example `stream_warp`, `--max-delay`).
//!
//! # Scale
//!
//! As offline, the programme runs on the inputs times the power of two that brings the
//! largest `|value|` into `[1, 2)`, here of the templates (the recording is not known in
//! advance; offline it is the largest of both, and another power of two changes no
//! comparison, see `scale.rs`), and the costs are scaled back. So the stream equals offline
//! for data times any power of two, except where a recording's values leave float64's range
//! at the templates' scale (more than about `2^500` times the templates' largest value) or
//! a channel whose templates have no spread is divided by a different power of two.

use std::ops::Range;

use ndarray::{Array2, ArrayView2};

use crate::error::{memory_limit, Error, Input, Result};
use crate::features::{online, Features, Online};
use crate::pace::{changed_columns, own_advances};
use crate::scale::{largest_abs, ldexp, scaled, Scaler};
use crate::warp::{
    auto_stride, block_mean_scaled, check, check_order, no_alignment, Occurrence, WarpSegment,
    Warper, MAX_ONCE_CLASSES,
};

const NONE: u32 = u32::MAX;

/// The chain before a segment: the segment that ended at `stop` (blocks) in some chain
/// state with total `cost`, and the record before it.
#[derive(Clone, Debug)]
struct Record {
    template: usize,
    stop: usize,
    cost: f64,
    parent: u32,
    /// Collection generation in which it was last found live (0: free slot).
    mark: u64,
    /// Live records whose parent it is (this generation), and the last of them.
    kids: u32,
    child: u32,
    /// Whether a cell continues directly from it (this generation).
    direct: bool,
    /// The least `stop` of its live children (this generation; `usize::MAX`: none).
    first: usize,
    /// For the fixed lag: the latest record at or before it that is decided (its `stop`
    /// at most the lag's limit), valid in pass `lag_mark`.
    lag: u32,
    lag_mark: u64,
}

/// One template's column in one chain state.
#[derive(Clone, Debug)]
struct Row {
    from: usize,
    to: usize,
    template: usize,
    offset: usize,
}

/// The warped chain online: samples in, final segments out (see the module docs).
///
/// ```
/// use ndarray::{concatenate, Array2, Axis};
/// use pfcs_core::{Occurrence, WarpStream, Warper};
///
/// let ramp = |n: usize, a: f64, b: f64| {
///     Array2::from_shape_fn((n, 1), |(i, _)| a + (b - a) * i as f64 / (n - 1) as f64)
/// };
/// let (up, down) = (ramp(20, 0.0, 1.0), ramp(20, 1.0, 0.0));
/// let warper = Warper { occurrence: Occurrence::Repeat, stride: 1, ..Default::default() };
/// let mut stream = WarpStream::new(&warper, &[up.view(), down.view()], &[0, 1])?;
/// let demo = concatenate![Axis(0), ramp(30, 0.0, 1.0), ramp(15, 1.0, 0.0), ramp(25, 0.0, 1.0)];
/// let mut found = Vec::new();
/// for row in demo.rows() {
///     found.extend(stream.push(row.as_slice().unwrap())?); // final segments, as they are
/// }
/// found.extend(stream.finish()?); // the rest
/// let runs: Vec<_> = found.iter().map(|s| (s.class, s.start, s.stop)).collect();
/// assert_eq!(runs, vec![(0, 0, 30), (1, 30, 45), (0, 45, 70)]);
/// # Ok::<(), pfcs_core::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct WarpStream {
    /// Columns of a pushed sample.
    d: usize,
    stride: usize,
    classes: Vec<usize>,
    features: Option<Online>,
    /// Template frames (block means), per compared column, templates concatenated.
    columns: Vec<Vec<f64>>,
    frame_at: Vec<usize>,
    lens: Vec<usize>,
    rows: Vec<Row>,
    states: usize,
    accept: Vec<usize>,
    /// A row leaving state `from` is entered from the best end in any state `<= from`.
    prefix: bool,
    /// Per template, the offline warp's advance ([`Warper::advances_for`], at least 1).
    advance: Vec<usize>,
    /// [`Warper::occurrence`], for messages.
    occurrence: Occurrence,
    // The programme's state: per cell cost, segment start (block) and record before it.
    cost: Vec<f64>,
    next: Vec<f64>,
    start: Vec<usize>,
    next_start: Vec<usize>,
    ptr: Vec<u32>,
    next_ptr: Vec<u32>,
    alive: Vec<bool>,
    dist: Vec<f64>,
    /// Per chain state, the best end at the last block and its record.
    end_cost: Vec<f64>,
    end_rec: Vec<u32>,
    new_cost: Vec<f64>,
    new_row: Vec<usize>,
    pre: Vec<(f64, u32)>,
    /// The cells within reach of a row's running minimum (unbounded advances).
    reach: Vec<Candidate>,
    records: Vec<Record>,
    free: Vec<u32>,
    generation: u64,
    root: u32,
    stack: Vec<u32>,
    // Input: the running block and counts.
    sum: Vec<f64>,
    filled: usize,
    blocks: usize,
    samples: usize,
    feature_row: Vec<f64>,
    /// A pushed sample times `pre_unit` (before the features).
    scaled_row: Vec<f64>,
    /// Powers of two: the input before the features, the compared values, and the costs
    /// back to the units [`Warper::segment`] returns them in (`2^cost_k`).
    pre_unit: Scaler,
    post: Scaler,
    cost_k: i32,
    /// Fixed-lag decoding (see [`WarpStream::with_max_delay`]), in samples; `None`: exact.
    max_delay: Option<usize>,
    lag_pass: u64,
    path: Vec<u32>,
    /// Blocks at which the fixed lag decided something, and the cells it dropped.
    forced: (usize, usize),
    /// Whether the last finish cut the chain short (see [`WarpStream::cut_short`]).
    cut: bool,
    block_row: Vec<f64>,
    peak_records: usize,
    /// Beam width (see [`WarpStream::with_beam`]); `None`: exact.
    beam: Option<f64>,
    /// The beam's unit: the longest template's frames times the frames' variance.
    unit: f64,
}

impl WarpStream {
    /// A stream for the chain `warper` describes (its occurrence, known order and stride;
    /// `stride: 0` is [`auto_stride`]) over `templates` (each `t_i x d`, class
    /// `classes[i]`), compared as given (raw features).
    ///
    /// Errors: as [`Warper::segment`] for the templates, classes and order; with the order
    /// unknown, `Once`/`Subset` over more than [`Warper::exact_classes`] classes (their
    /// relaxation needs the whole recording).
    pub fn new(warper: &Warper, templates: &[ArrayView2<f64>], classes: &[usize]) -> Result<Self> {
        WarpStream::build(warper, templates, classes, None)
    }

    /// As [`WarpStream::new`], with the features of [`crate::WarpSegmenter`]: with
    /// [`Features::Auto`] each channel (`channels`, column ranges; empty: one channel of all
    /// columns) is kept or differenced and scaled as [`crate::invariant`] decides from the templates,
    /// and every pushed sample is transformed on arrival. Equal to
    /// `WarpSegmenter { fixed_resolution: false, .. }` offline at the same stride (at the
    /// automatic stride: the default's chain).
    pub fn with_features(
        warper: &Warper,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
        features: Features,
        channels: &[Range<usize>],
    ) -> Result<Self> {
        if features == Features::Raw {
            return WarpStream::new(warper, templates, classes);
        }
        let d = templates.first().ok_or(Error::NoSubtasks)?.ncols();
        if d == 0 || templates.iter().any(|y| y.ncols() != d || y.nrows() == 0) {
            return WarpStream::new(warper, templates, classes); // its checks name the problem
        }
        if let Some(r) = channels.iter().find(|r| !(r.start < r.end && r.end <= d)) {
            return Err(Error::ShapeMismatch(format!(
                "channel {}..{} is empty or beyond the {d} columns",
                r.start, r.end
            )));
        }
        // The templates' side of the features does not depend on the demonstration. As
        // offline, the features are formed from the inputs times the power of two that
        // brings the largest `|value|` into [1, 2), here of the templates alone (the
        // recording is not known yet; another power of two changes no comparison).
        let unit = Scaler::to_unit(largest_abs(templates.iter().copied()));
        let owned: Vec<Array2<f64>> = templates.iter().map(|y| scaled(*y, unit.k())).collect();
        let templates: Vec<ArrayView2<f64>> = owned.iter().map(|y| y.view()).collect();
        let (transform, ys, kinds, unitless) = online(&templates, channels);
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        // each template's own pace, as offline
        let n_classes = classes.iter().max().map_or(0, |c| c + 1);
        let changed = changed_columns(channels, d, &kinds);
        let warper = Warper {
            advances: own_advances(warper, n_classes, &templates, &changed),
            ..warper.clone()
        };
        let mut stream = WarpStream::build(&warper, &views, classes, Some(transform))?;
        stream.d = d;
        stream.pre_unit = unit;
        // one channel: the features are in the scaled input's units (several: unitless)
        if !unitless {
            stream.cost_k -= 2 * unit.k();
        }
        Ok(stream)
    }

    fn build(
        warper: &Warper,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
        features: Option<Online>,
    ) -> Result<Self> {
        let d = templates.first().ok_or(Error::NoSubtasks)?.ncols();
        let dummy = Array2::zeros((1, d.max(1)));
        let (n_classes, largest) = check(
            if d == 0 { Array2::zeros((1, 0)) } else { dummy }.view(),
            templates,
            classes,
        )?;
        // computed at the scale that brings the templates' largest |value| into [1, 2)
        let post = Scaler::to_unit(largest);
        check_order(warper.occurrence, warper.order.as_deref(), n_classes)?;
        warper.check_advances(templates.len())?;
        let exact = n_classes <= warper.exact_classes.min(MAX_ONCE_CLASSES);
        if warper.order.is_none() && warper.occurrence != Occurrence::Repeat && !exact {
            return Err(Error::ShapeMismatch(format!(
                "{n_classes} classes with the order unknown are searched by relaxation, which \
                 needs the whole recording; the stream solves at most {} exactly: give the \
                 order, use occurrence 'repeat', or segment offline",
                warper.exact_classes.min(MAX_ONCE_CLASSES)
            )));
        }
        let stride = if warper.stride == 0 {
            auto_stride(templates)
        } else {
            warper.stride
        }
        .max(1);
        let ys: Vec<Array2<f64>> = templates
            .iter()
            .map(|y| block_mean_scaled(*y, stride, post))
            .collect();
        // The chain states and rows, in the order of the offline chain (ties go to the
        // first row).
        let mut moves = Vec::new();
        let (states, accept, prefix) = match (&warper.order, warper.occurrence) {
            (Some(order), occurrence) => {
                for (p, &c) in order.iter().enumerate() {
                    moves.extend(
                        (0..ys.len())
                            .filter(|&j| classes[j] == c)
                            .map(|j| (p, p + 1, j)),
                    );
                }
                let n = order.len();
                let subset = occurrence == Occurrence::Subset;
                let accept = if subset { (1..=n).collect() } else { vec![n] };
                (n + 1, accept, subset)
            }
            (None, Occurrence::Repeat) => {
                moves.extend((0..ys.len()).map(|j| (0, 0, j)));
                (1, vec![0], false)
            }
            (None, occurrence) => {
                for from in 0..1usize << n_classes {
                    for (j, &c) in classes.iter().enumerate() {
                        if from & (1 << c) == 0 {
                            moves.push((from, from | (1 << c), j));
                        }
                    }
                }
                let all = 1usize << n_classes;
                let accept = match occurrence {
                    Occurrence::Once => vec![all - 1],
                    _ => (1..all).collect(),
                };
                (all, accept, false)
            }
        };
        let lens: Vec<usize> = ys.iter().map(|y| y.nrows()).collect();
        let mut frame_at = Vec::new();
        let mut columns = vec![Vec::new(); ys[0].ncols()];
        for y in &ys {
            frame_at.push(columns[0].len());
            for (col, yc) in columns.iter_mut().zip(y.columns()) {
                col.extend(yc.iter().copied());
            }
        }
        let mut offset = 0;
        let rows: Vec<Row> = moves
            .iter()
            .map(|&(from, to, template)| {
                let row = Row {
                    from,
                    to,
                    template,
                    offset,
                };
                offset += lens[template];
                row
            })
            .collect();
        let cells = offset;
        // the cells' state (two rows each of costs, segment starts and record references),
        // checked against the warper's memory limit before any of it is allocated, as the
        // offline warp checks its working memory
        let per_cell = 2 * (size_of::<f64>() + size_of::<usize>() + size_of::<u32>());
        let bytes = cells as u128 * per_cell as u128;
        let limit = memory_limit(warper.memory_limit);
        if bytes > limit {
            return Err(Error::WarpTooLarge { bytes, limit });
        }
        let dc = columns.len();
        let mut stream = WarpStream {
            d,
            stride,
            classes: classes.to_vec(),
            features,
            dist: vec![0.0; columns[0].len()],
            columns,
            frame_at,
            lens,
            alive: vec![false; rows.len()],
            rows,
            states,
            accept,
            prefix,
            // the offline warp's advances (AUTO_ADVANCE resolved the same way)
            advance: warper
                .advances_for(n_classes, templates.len())
                .into_iter()
                .map(|a| a.max(1))
                .collect(),
            occurrence: warper.occurrence,
            cost: vec![f64::INFINITY; cells],
            next: vec![f64::INFINITY; cells],
            start: vec![0; cells],
            next_start: vec![0; cells],
            ptr: vec![NONE; cells],
            next_ptr: vec![NONE; cells],
            end_cost: vec![f64::INFINITY; states],
            end_rec: vec![NONE; states],
            new_cost: vec![f64::INFINITY; states],
            new_row: vec![usize::MAX; states],
            pre: vec![(f64::INFINITY, NONE); states],
            reach: Vec::new(),
            records: Vec::new(),
            free: Vec::new(),
            generation: 0,
            root: NONE,
            stack: Vec::new(),
            sum: vec![0.0; dc],
            filled: 0,
            blocks: 0,
            samples: 0,
            feature_row: Vec::with_capacity(dc),
            scaled_row: Vec::with_capacity(d),
            pre_unit: Scaler::new(0),
            post,
            cost_k: -2 * post.k(),
            max_delay: None,
            lag_pass: 0,
            path: Vec::new(),
            forced: (0, 0),
            cut: false,
            block_row: vec![0.0; dc],
            peak_records: 0,
            beam: None,
            unit: 0.0,
        };
        let max_frames = stream.lens.iter().copied().max().unwrap_or(1) as f64;
        let n = stream.columns[0].len() as f64;
        let variance: f64 = stream
            .columns
            .iter()
            .map(|col| {
                let mean = col.iter().sum::<f64>() / n;
                col.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n
            })
            .sum();
        stream.unit = max_frames * variance;
        stream.reset();
        Ok(stream)
    }

    /// Back to an empty stream (the templates kept).
    fn reset(&mut self) {
        self.cost.fill(f64::INFINITY);
        self.next.fill(f64::INFINITY);
        self.alive.fill(false);
        self.end_cost.fill(f64::INFINITY);
        self.end_rec.fill(NONE);
        self.records.clear();
        self.free.clear();
        self.generation = 1;
        self.root = self.alloc(usize::MAX, 0, 0.0, NONE);
        self.records[self.root as usize].mark = 1;
        self.sum.fill(0.0);
        self.filled = 0;
        self.blocks = 0;
        self.samples = 0;
        if let Some(f) = &mut self.features {
            f.reset();
        }
    }

    /// With a beam: after every block, hypotheses whose cost exceeds the best one's by more
    /// than `beam` times the longest template's frames times the variance of the template
    /// frames (what `beam` templates cost against a constant) are dropped. Without a beam (the default)
    /// the stream is exact (equal to offline), but a hypothesis may stay alive as long as
    /// the stream (a template may be slowed down without bound), so a segment may only be
    /// final at [`WarpStream::finish`]; the beam bounds the delay, and the result equals the
    /// offline one whenever the optimal chain never falls out of the beam.
    pub fn with_beam(mut self, beam: Option<f64>) -> Self {
        self.beam = beam.filter(|b| *b >= 0.0 && b.is_finite());
        self
    }

    /// Fixed-lag decoding: with `Some(d)`, after every block whose end is `t` (samples), the
    /// boundaries at or before `t - d` are decided: those of the current best hypothesis
    /// (the cell of least cost; the first of equals), and every hypothesis that disagrees
    /// with them there (another boundary, or none, at or before `t - d` after the last one
    /// emitted) is dropped. So every segment is emitted at the end of the first block at or
    /// after `stop + d`: at most `d + stride - 1` samples after its stop (`d = 0` acts as
    /// one block, as a boundary cannot be decided in the block that creates it).
    ///
    /// What it guarantees: that delay bound, for every segment; segments once emitted are
    /// never revised, and everything emitted, with [`WarpStream::finish`]'s rest, tiles the
    /// recording and is a chain the occurrence allows; at most `1 + S ⌈d / stride⌉`
    /// boundary records are live after each block (`S` chain states: at most one record per
    /// state and block, and only those after the last decided boundary stay), so the memory
    /// is constant per sample: the cells plus that. What it gives up: optimality. A
    /// decision is final even where the rest of the recording would have preferred another
    /// chain, so the result may differ from the offline one (and from `None`); where the
    /// decided prefix leaves no chain of the occurrence that ends with the last sample (too
    /// little left, or with `Once` classes not reached yet), [`WarpStream::finish`] ends the
    /// best hypothesis where it is ([`WarpStream::cut_short`]). With `d` at
    /// least the recording's length nothing is ever decided early and the result is the
    /// exact one. `None` (the default): exact decoding, equal to offline, no delay bound.
    pub fn with_max_delay(mut self, max_delay: Option<usize>) -> Self {
        self.max_delay = max_delay;
        self
    }

    /// Blocks at which the fixed lag (see [`WarpStream::with_max_delay`]) decided against a
    /// live hypothesis, and the cells it dropped, since creation.
    pub fn forced(&self) -> (usize, usize) {
        self.forced
    }

    /// The columns a pushed sample must have.
    pub fn dims(&self) -> usize {
        self.d
    }

    /// The stride in use (samples per block).
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Samples pushed since creation or the last [`WarpStream::finish`].
    pub fn samples_seen(&self) -> usize {
        self.samples
    }

    /// Cells of the programme (template frames over all chain states): the memory per
    /// block is proportional to it.
    pub fn cells(&self) -> usize {
        self.cost.len()
    }

    /// Boundary records held now, and the most held at once since creation.
    pub fn records(&self) -> (usize, usize) {
        (self.records.len() - self.free.len(), self.peak_records)
    }

    /// Pushes one sample (`dims()` values); returns the segments that became final.
    ///
    /// Errors: a wrong number of values or a non-finite one (the sample is then ignored).
    pub fn push(&mut self, sample: &[f64]) -> Result<Vec<WarpSegment>> {
        let mut out = Vec::new();
        self.push_into(sample, &mut out)?;
        Ok(out)
    }

    /// Pushes the rows of `samples` (`n x dims()`) in order; returns the segments that
    /// became final. On an error the rows before the bad one are pushed.
    pub fn push_many(&mut self, samples: ArrayView2<f64>) -> Result<Vec<WarpSegment>> {
        let mut out = Vec::new();
        let mut row = vec![0.0; samples.ncols()];
        for r in samples.rows() {
            for (v, &x) in row.iter_mut().zip(r) {
                *v = x;
            }
            self.push_into(&row, &mut out)?;
        }
        Ok(out)
    }

    fn push_into(&mut self, sample: &[f64], out: &mut Vec<WarpSegment>) -> Result<()> {
        if sample.len() != self.d {
            return Err(Error::ShapeMismatch(format!(
                "a sample has {} values, the templates {}",
                sample.len(),
                self.d
            )));
        }
        if let Some(col) = sample.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                input: Input::Demo,
                row: self.samples,
                col,
                value: sample[col],
            });
        }
        let mut row = std::mem::take(&mut self.feature_row);
        match &mut self.features {
            Some(f) => {
                let pre = self.pre_unit;
                self.scaled_row.clear();
                self.scaled_row.extend(sample.iter().map(|&v| pre.apply(v)));
                f.push(&self.scaled_row, &mut row)
            }
            None => {
                row.clear();
                row.extend_from_slice(sample);
            }
        }
        let post = self.post;
        for (s, &v) in self.sum.iter_mut().zip(&row) {
            *s += post.apply(v);
        }
        self.feature_row = row;
        self.filled += 1;
        self.samples += 1;
        if self.filled == self.stride {
            self.close_block(out);
        }
        Ok(())
    }

    /// Ends the stream: the last (possibly partial) block, then every segment not yet
    /// emitted, traced back from the best accepting chain state. The stream is then empty
    /// and can take a new recording.
    ///
    /// Errors: nothing pushed, or no chain of the occurrence fits what was pushed (too short
    /// for the templates); the stream is reset either way.
    pub fn finish(&mut self) -> Result<Vec<WarpSegment>> {
        let mut out = Vec::new();
        if self.filled > 0 {
            self.close_block(&mut out);
        }
        if self.samples == 0 {
            self.reset();
            return Err(Error::NothingPushed);
        }
        let (mut best, cost) = self
            .accept
            .iter()
            .fold((NONE, f64::INFINITY), |(br, bc), &s| {
                if self.end_cost[s] < bc {
                    (self.end_rec[s], self.end_cost[s])
                } else {
                    (br, bc)
                }
            });
        self.cut = false;
        if (best == NONE || !cost.is_finite()) && self.forced.0 > 0 {
            // The fixed lag decided a prefix no chain of the occurrence completes here: the
            // best hypothesis ends where it is, its last template partly traversed.
            if let Some(r) = self.cut_short_end() {
                best = r;
                self.cut = true;
            }
        }
        if best == NONE || (!cost.is_finite() && !self.cut) {
            let (t, s) = (self.samples, self.stride);
            self.reset();
            if let Some(b) = self.beam {
                return Err(Error::ShapeMismatch(format!(
                    "no chain of the occurrence survived the beam ({b}) to the end of the \
                     {t} samples; widen the beam or stream without one"
                )));
            }
            return Err(no_alignment(t, s, &self.advance, self.occurrence));
        }
        let mut chain = Vec::new();
        let mut r = best;
        while r != self.root {
            assert!(r != NONE, "every hypothesis descends from the root");
            chain.push(r);
            r = self.records[r as usize].parent;
        }
        let mut before = self.root;
        for &r in chain.iter().rev() {
            out.push(self.segment(before, r));
            before = r;
        }
        self.reset();
        Ok(out)
    }

    /// A record ending the best cell's hypothesis at the last block, wherever in its
    /// template it is (`None` if no cell is finite).
    fn cut_short_end(&mut self) -> Option<u32> {
        let (mut best, mut best_cost) = (usize::MAX, f64::INFINITY);
        for (i, &c) in self.cost.iter().enumerate() {
            if c < best_cost {
                (best, best_cost) = (i, c);
            }
        }
        if best == usize::MAX {
            return None;
        }
        let row = self.rows.partition_point(|r| r.offset <= best) - 1;
        let template = self.rows[row].template;
        Some(self.alloc(template, self.blocks, best_cost, self.ptr[best]))
    }

    /// Whether the last [`WarpStream::finish`] had to cut the chain short: with a maximum
    /// delay, when the segments decided leave no chain of the occurrence that ends with the
    /// last sample, the best hypothesis is ended where it is: its last segment's template
    /// is then only partly traversed (and with `Once` classes it had not reached yet are
    /// missing). Never without a maximum delay.
    pub fn cut_short(&self) -> bool {
        self.cut
    }

    fn segment(&self, before: u32, r: u32) -> WarpSegment {
        let (b, e) = (&self.records[before as usize], &self.records[r as usize]);
        let t = self.samples;
        WarpSegment {
            class: self.classes[e.template],
            template: e.template,
            start: (b.stop * self.stride).min(t),
            stop: (e.stop * self.stride).min(t),
            // as offline: a difference of rounded sums, never below zero
            cost: ldexp((e.cost - b.cost).max(0.0), self.cost_k),
            runner_up: f64::NAN,
        }
    }

    fn alloc(&mut self, template: usize, stop: usize, cost: f64, parent: u32) -> u32 {
        let rec = Record {
            template,
            stop,
            cost,
            parent,
            mark: self.generation,
            kids: 0,
            child: NONE,
            direct: false,
            first: usize::MAX,
            lag: NONE,
            lag_mark: 0,
        };
        let id = match self.free.pop() {
            Some(id) => {
                self.records[id as usize] = rec;
                id
            }
            None => {
                self.records.push(rec);
                (self.records.len() - 1) as u32
            }
        };
        let live = self.records.len() - self.free.len();
        self.peak_records = self.peak_records.max(live);
        id
    }

    /// The block mean of the samples gathered, one step of the programme, the collection
    /// of dead records and the emission of final segments.
    fn close_block(&mut self, out: &mut Vec<WarpSegment>) {
        let n = self.filled as f64;
        for (b, s) in self.block_row.iter_mut().zip(self.sum.iter_mut()) {
            *b = *s / n;
            *s = 0.0;
        }
        self.filled = 0;
        self.step();
        if let Some(d) = self.max_delay {
            self.fix_lag(d);
        }
        self.collect();
        self.commit(out);
    }

    /// Squared distances of the block to every frame (the offline operations and order).
    fn distances(&mut self) {
        for (c, (&xc, col)) in self.block_row.iter().zip(&self.columns).enumerate() {
            if c == 0 {
                for (v, &y) in self.dist.iter_mut().zip(col) {
                    *v = (xc - y) * (xc - y);
                }
            } else {
                for (v, &y) in self.dist.iter_mut().zip(col) {
                    *v += (xc - y) * (xc - y);
                }
            }
        }
    }

    fn step(&mut self) {
        let k = self.blocks;
        let inf = f64::INFINITY;
        self.distances();
        if self.prefix && k > 0 {
            // the running minimum of the previous ends, and the first state reaching it
            let mut m = (inf, NONE);
            for (p, (&e, &r)) in self
                .pre
                .iter_mut()
                .zip(self.end_cost.iter().zip(&self.end_rec))
            {
                if e < m.0 {
                    m = (e, r);
                }
                *p = m;
            }
        }
        self.new_cost.fill(inf);
        self.new_row.fill(usize::MAX);
        for (r, row) in self.rows.iter().enumerate() {
            let (entry, eptr) = match k {
                0 if row.from == 0 || self.prefix => (0.0, self.root),
                0 => (inf, NONE),
                _ if self.prefix => self.pre[row.from],
                _ => (self.end_cost[row.from], self.end_rec[row.from]),
            };
            if !self.alive[r] {
                if entry == inf {
                    continue;
                }
                self.alive[r] = true;
            }
            let (o, len) = (row.offset, self.lens[row.template]);
            let cells = o..o + len;
            relax(
                (
                    &self.cost[cells.clone()],
                    &self.start[cells.clone()],
                    &self.ptr[cells.clone()],
                ),
                (
                    &mut self.next[cells.clone()],
                    &mut self.next_start[cells.clone()],
                    &mut self.next_ptr[cells.clone()],
                ),
                &self.dist[self.frame_at[row.template]..][..len],
                (entry, k, eptr),
                self.advance[row.template],
                &mut self.reach,
            );
            let last = self.next[o + len - 1];
            if last < self.new_cost[row.to] {
                self.new_cost[row.to] = last;
                self.new_row[row.to] = r;
            }
        }
        std::mem::swap(&mut self.cost, &mut self.next);
        std::mem::swap(&mut self.start, &mut self.next_start);
        std::mem::swap(&mut self.ptr, &mut self.next_ptr);
        self.blocks += 1;
        if let Some(beam) = self.beam {
            self.prune(beam);
        }
        for s in 0..self.states {
            let r = self.new_row[s];
            self.end_cost[s] = self.new_cost[s];
            self.end_rec[s] = if r == usize::MAX {
                NONE
            } else {
                let row = &self.rows[r];
                let last = row.offset + self.lens[row.template] - 1;
                let (template, parent) = (row.template, self.ptr[last]);
                self.alloc(template, self.blocks, self.new_cost[s], parent)
            };
        }
    }

    /// Drops the cells beyond the beam (the ends of the block are kept: the chain may end
    /// here).
    fn prune(&mut self, beam: f64) {
        let best = self.cost.iter().fold(f64::INFINITY, |m, &c| m.min(c));
        if !best.is_finite() {
            return;
        }
        let limit = best + beam * self.unit;
        for c in self.cost.iter_mut() {
            if *c > limit {
                *c = f64::INFINITY;
            }
        }
    }

    /// Fixed lag `d` samples (see [`WarpStream::with_max_delay`]): decides the boundaries
    /// at or before `limit = blocks - ⌈d / stride⌉` (blocks), keeping only the hypotheses
    /// whose latest boundary up to there is the best cell's.
    fn fix_lag(&mut self, d: usize) {
        let lag = d.div_ceil(self.stride).max(1);
        let Some(limit) = self.blocks.checked_sub(lag) else {
            return;
        };
        let root = &self.records[self.root as usize];
        // The live hypotheses' boundaries after the root are its live children (as of the
        // last collection: since then only this block's records came, which are later)
        // and their descendants: nothing to decide unless the earliest is due.
        if root.first > limit || root.stop >= limit {
            return;
        }
        let inf = f64::INFINITY;
        let (mut best, mut best_cost) = (usize::MAX, inf);
        for (i, &c) in self.cost.iter().enumerate() {
            if c < best_cost {
                (best, best_cost) = (i, c);
            }
        }
        if best == usize::MAX {
            return;
        }
        self.lag_pass += 1;
        let keep = self.decided(self.ptr[best], limit);
        let mut dropped = 0;
        for i in 0..self.cost.len() {
            if self.cost[i] < inf && self.decided(self.ptr[i], limit) != keep {
                self.cost[i] = inf;
                dropped += 1;
            }
        }
        for s in 0..self.states {
            let e = self.end_rec[s];
            if e != NONE && self.decided(e, limit) != keep {
                self.end_cost[s] = inf;
                self.end_rec[s] = NONE;
                dropped += 1;
            }
        }
        if dropped > 0 {
            self.forced.0 += 1;
            self.forced.1 += dropped;
        }
    }

    /// The latest record on `r`'s chain (itself included) whose `stop <= limit`, memoised
    /// for this pass. The root is decided (`fix_lag` checks), so the walk ends there.
    fn decided(&mut self, r: u32, limit: usize) -> u32 {
        let pass = self.lag_pass;
        self.path.clear();
        let mut cur = r;
        let found = loop {
            let rec = &self.records[cur as usize];
            if rec.lag_mark == pass {
                break rec.lag;
            }
            if rec.stop <= limit {
                break cur;
            }
            self.path.push(cur);
            cur = rec.parent;
            debug_assert!(cur != NONE, "every hypothesis descends from the root");
        };
        for &p in &self.path {
            let rec = &mut self.records[p as usize];
            rec.lag = found;
            rec.lag_mark = pass;
        }
        found
    }

    /// Marks `r` live this generation, with its ancestors, counting each live record once
    /// as its parent's child.
    fn mark(&mut self, r: u32) {
        let g = self.generation;
        let fresh = |rec: &mut Record| {
            if rec.mark == g {
                false
            } else {
                rec.mark = g;
                rec.kids = 0;
                rec.child = NONE;
                rec.direct = false;
                rec.first = usize::MAX;
                true
            }
        };
        if !fresh(&mut self.records[r as usize]) {
            return;
        }
        let mut cur = r;
        loop {
            let p = self.records[cur as usize].parent;
            if p == NONE {
                return;
            }
            let newly = fresh(&mut self.records[p as usize]);
            let stop = self.records[cur as usize].stop;
            let parent = &mut self.records[p as usize];
            parent.kids += 1;
            parent.child = cur;
            parent.first = parent.first.min(stop);
            if !newly {
                return;
            }
            cur = p;
        }
    }

    /// Frees the records no live hypothesis refers to.
    fn collect(&mut self) {
        self.generation += 1;
        // new records were stamped with the previous generation: restamp by marking
        self.mark(self.root);
        for i in 0..self.cost.len() {
            if self.cost[i] < f64::INFINITY {
                let p = self.ptr[i];
                self.mark(p);
                self.records[p as usize].direct = true;
            }
        }
        for s in 0..self.states {
            let e = self.end_rec[s];
            if e != NONE {
                self.mark(e);
            }
        }
        let g = self.generation;
        self.stack.clear();
        for (i, rec) in self.records.iter_mut().enumerate() {
            if rec.mark != g && rec.mark != 0 {
                rec.mark = 0;
                self.stack.push(i as u32);
            }
        }
        self.free.extend_from_slice(&self.stack);
    }

    /// Emits the segments every live hypothesis shares.
    fn commit(&mut self, out: &mut Vec<WarpSegment>) {
        loop {
            let root = &self.records[self.root as usize];
            if root.direct || root.kids != 1 {
                return;
            }
            let c = root.child;
            out.push(self.segment(self.root, c));
            let old = self.root;
            self.records[old as usize].mark = 0;
            self.free.push(old);
            self.records[c as usize].parent = NONE;
            self.root = c;
        }
    }
}

/// One block of one row: `b[m] = dist[m] + min(a[m], a[m-1], a[m-2])`, frame 0 also from
/// `entry`, with the offline minima in the offline order (so bit-identical costs); the cell
/// keeps the *latest* segment start of the candidates within `1e-12` of that minimum (the
/// tolerance of the offline `start_of`, which takes the latest start reaching the optimum),
/// with its record.
#[inline(always)]
fn relax(
    a: (&[f64], &[usize], &[u32]),
    b: (&mut [f64], &mut [usize], &mut [u32]),
    dist: &[f64],
    entry: (f64, usize, u32),
    advance: usize,
    within: &mut Vec<Candidate>,
) {
    let (ac, ast, ap) = a;
    let (bc, bst, bp) = b;
    let len = ac.len();
    let min = |p: f64, q: f64| if p < q { p } else { q };
    if advance != 2 && advance >= len - 1 {
        running(ac, ast, ap, (bc, bst, bp), dist, entry, within);
        return;
    }
    if advance != 2 {
        // advances of up to `advance` frames (scalar: O(advance) per cell), the candidates
        // in the same order as below: frame i, i - 1, .., then the entry for frame 0
        for i in 0..len {
            let lo = i.saturating_sub(advance);
            let mut m = ac[i];
            for &c in ac[lo..i].iter().rev() {
                m = min(c, m);
            }
            if i == 0 {
                m = min(entry.0, m);
            }
            let r = reach(m);
            let mut best = (0usize, NONE);
            let mut any = false;
            for g in (lo..=i).rev() {
                if ac[g] <= r && (!any || ast[g] > best.0) {
                    best = (ast[g], ap[g]);
                    any = true;
                }
            }
            if i == 0 && entry.0 <= r && (!any || entry.1 > best.0) {
                best = (entry.1, entry.2);
            }
            (bc[i], bst[i], bp[i]) = (m + dist[i], best.0, best.1);
        }
        return;
    }
    // of the candidates within reach, the latest start
    let pick = |m: f64, cands: &[(f64, usize, u32)]| {
        let r = reach(m);
        let mut best = (0usize, NONE);
        let mut any = false;
        for &(c, s, p) in cands {
            if c <= r && (!any || s > best.0) {
                best = (s, p);
                any = true;
            }
        }
        best
    };
    let m = min(entry.0, ac[0]);
    let (s, p) = pick(m, &[(ac[0], ast[0], ap[0]), entry]);
    (bc[0], bst[0], bp[0]) = (m + dist[0], s, p);
    if len > 1 {
        let m = min(ac[0], ac[1]);
        let (s, p) = pick(m, &[(ac[1], ast[1], ap[1]), (ac[0], ast[0], ap[0])]);
        (bc[1], bst[1], bp[1]) = (m + dist[1], s, p);
    }
    for i in 2..len {
        let m = min(ac[i - 2], min(ac[i - 1], ac[i]));
        let (s, p) = pick(
            m,
            &[
                (ac[i], ast[i], ap[i]),
                (ac[i - 1], ast[i - 1], ap[i - 1]),
                (ac[i - 2], ast[i - 2], ap[i - 2]),
            ],
        );
        (bc[i], bst[i], bp[i]) = (m + dist[i], s, p);
    }
}

/// The largest cost within `1e-12` of `m` (the offline `start_of`'s tolerance): the cells
/// a start is taken from.
#[inline(always)]
fn reach(m: f64) -> f64 {
    m + 1e-12 * m.abs() + f64::MIN_POSITIVE
}

/// A cell of the previous block: (cost, segment start, record).
type Candidate = (f64, usize, u32);

/// [`relax`] where the advances reach every frame: frame `i` from the least of frames
/// `0..=i` (frame 0 also from `entry`), in one pass. The general loop took O(i) a cell,
/// O(len^2) a row. The running minimum is the one the general loop forms (a minimum is
/// exact in any order), and `within` holds the cells within reach of it, so the cell keeps
/// the same start and record: the latest start within reach, of equal starts the latest
/// frame (the general loop's scan from frame `i` down).
#[inline(always)]
fn running(
    ac: &[f64],
    ast: &[usize],
    ap: &[u32],
    (bc, bst, bp): (&mut [f64], &mut [usize], &mut [u32]),
    dist: &[f64],
    entry: (f64, usize, u32),
    within: &mut Vec<Candidate>,
) {
    let latest = |w: &[Candidate]| {
        let mut best: Option<(usize, u32)> = None;
        for &(_, s, p) in w {
            if best.is_none_or(|(b, _)| s >= b) {
                best = Some((s, p));
            }
        }
        best
    };
    // frame 0: itself, then the entry (which reaches frame 0 only)
    let m = if entry.0 < ac[0] { entry.0 } else { ac[0] };
    let r = reach(m);
    let mut best = (ac[0] <= r).then_some((ast[0], ap[0]));
    if entry.0 <= r && best.is_none_or(|(b, _)| entry.1 > b) {
        best = Some((entry.1, entry.2));
    }
    let (s0, p0) = best.unwrap_or((0, NONE));
    (bc[0], bst[0], bp[0]) = (m + dist[0], s0, p0);
    // frames 1..: the running minimum of the previous block's frames, without the entry
    within.clear();
    let mut low = ac[0];
    within.push((ac[0], ast[0], ap[0]));
    let mut best = latest(within);
    for i in 1..ac.len() {
        let c = ac[i];
        if c < low {
            low = c;
            let r = reach(low);
            within.retain(|w| w.0 <= r);
            best = latest(within);
        }
        if c <= reach(low) {
            within.push((c, ast[i], ap[i]));
            if best.is_none_or(|(b, _)| ast[i] >= b) {
                best = Some((ast[i], ap[i]));
            }
        }
        let (s, p) = best.unwrap_or((0, NONE));
        (bc[i], bst[i], bp[i]) = (low + dist[i], s, p);
    }
}
