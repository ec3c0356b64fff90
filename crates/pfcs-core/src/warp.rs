//! One-stage dynamic time warping: the demonstration explained as a chain of time-warped
//! sub-task demonstrations (Ney's one-pass connected-word algorithm).
//!
//! Why: recordings of the same sub-task differ mostly in the timing of their phases (idle,
//! approach, carry), which a rigid sliding window cannot align. Here every demonstration
//! sample pays exactly one squared distance to one template frame, so long and short
//! templates compete fairly without normalisation, and the chain covers every sample.
//!
//! Step pattern (per demonstration sample `k`, template frame `m`):
//! `D[k][m] = dist(x_k, y_m) + min(D[k-1][m], D[k-1][m-1], D[k-1][m-2], entry)`, where the
//! three moves are *stay* (demonstration slower, unbounded), *step* and *skip one frame*
//! (demonstration up to twice as fast), and `entry` (frame 0 only) is the best cost of a
//! chain ending at `k-1`. Ties go to the earlier of stay, step, skip, entry, and between
//! templates to the lower index, so the result is deterministic.
//!
//! [`Occurrence::Once`] adds the premise of the paper's gaps mode (the task is made of the
//! given sub-tasks): every class occurs exactly once. It is exact, by a dynamic programme
//! over the subsets of classes used so far (`2^C` chain states). [`Occurrence::Subset`] is
//! the same programme accepting every non-empty final subset: each class at most once, the
//! library may hold templates the task does not use (they take no samples).
//!
//! A known order ([`Warper::order`]) makes the chain states positions in that order (`C + 1`
//! states, linear in `C`): with `Once` every class of the order in turn, with `Subset` each
//! at most once in that order, a class entered from the best end of any earlier position
//! (a running minimum over the states, so still linear). Exact for any number of classes.
//!
//! Above [`MAX_ONCE_CLASSES`] classes with the order unknown, `2^C` states are out of reach
//! and the chain is found by Lagrangian relaxation (module `relax`): the repeat chain with a
//! per-class entry price, the prices moved by subgradient steps towards "each class once",
//! every relaxed chain repaired into a feasible one by the known-order programme along the
//! order it suggests. Polynomial (a fixed number of linear passes), a lower bound comes for
//! free, and it stops as soon as a feasible chain meets that bound (then it is optimal:
//! this is the common case of templates that match their sub-tasks, where the unconstrained
//! chain already uses every class once). See `relax.rs` for why not a beam.

use ndarray::{Array2, ArrayView2};

use crate::cancel::Cancel;
use crate::check::check_subtask_values;
use crate::columns::fold_columns;
use crate::error::{memory_limit, Error, Input, Result};
use crate::scale::{ldexp_exact, Scaler};

mod chain;
mod relax;

use chain::Chain;
pub(crate) use chain::{best_single, prefix_costs};
pub use chain::{Occurrence, DEFAULT_MAX_ADVANCE};

/// Most classes [`Occurrence::Once`] and [`Occurrence::Subset`] solve exactly with the order
/// unknown (their chain has `2^C` states); above, by Lagrangian relaxation.
pub const MAX_ONCE_CLASSES: usize = 12;

/// Frames a template is reduced to, at least, by the automatic stride (see [`auto_stride`]).
pub const FRAMES_PER_TEMPLATE: usize = 64;

/// One segment of a warped chain, in samples of the demonstration as given.
#[derive(Clone, Debug, PartialEq)]
pub struct WarpSegment {
    /// The class of the template explaining it.
    pub class: usize,
    /// The template (index into the templates given).
    pub template: usize,
    /// First sample.
    pub start: usize,
    /// One past the last sample.
    pub stop: usize,
    /// Sum of squared distances of the segment's (block-mean) samples to their frames.
    pub cost: f64,
    /// The same cost for the best template of any *other* class aligned to the same
    /// samples (`inf` if none can be).
    pub runner_up: f64,
}

impl WarpSegment {
    /// `1 - cost / runner_up`, in [0, 1]: 0 when another class explains the segment as well,
    /// near 1 when no other class comes close.
    pub fn confidence(&self) -> f64 {
        if self.runner_up.is_infinite() {
            1.0
        } else if self.runner_up <= 0.0 {
            0.0
        } else {
            (1.0 - self.cost / self.runner_up).max(0.0)
        }
    }
}

/// Warped segmentation of a demonstration by templates of known classes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warper {
    /// How often each class may occur.
    pub occurrence: Occurrence,
    /// Samples averaged into one before warping (demonstration and templates alike);
    /// `0` chooses [`auto_stride`].
    pub stride: usize,
    /// The order the classes are performed in, if known (class indices, each at most once;
    /// with [`Occurrence::Once`] every class). Not with [`Occurrence::Repeat`].
    pub order: Option<Vec<usize>>,
    /// Most classes solved by the exact `2^C` programme when the order is unknown (at most
    /// [`MAX_ONCE_CLASSES`], the default); above, Lagrangian relaxation. Lowered only to
    /// compare the two.
    pub exact_classes: usize,
    /// Whether the exact programme is tried first by the relaxation, for as many rounds as a
    /// quarter of its work buys: where a round's chain meets the lower bound it is the
    /// programme's optimum (to a relative `1e-9`; of equal chains it may give another), in
    /// a fraction of the time. Off only to compare with the programme alone.
    pub certify: bool,
    /// Whether each segment's [`WarpSegment::runner_up`] (its confidence) is computed: about
    /// as much work again as a repeat chain. Off (`runner_up` is NaN) where only the chain
    /// is wanted, as when the stream or a research script compares chains.
    pub runner_up: bool,
    /// Refuse ([`Error::WarpTooLarge`]) when the working arrays would need more bytes than
    /// this; `None`: only what cannot be addressed. Checked before the data is read.
    pub memory_limit: Option<u128>,
    /// Polled every millisecond or so of work: once cancelled, [`Warper::segment`] stops
    /// and returns [`Error::Interrupted`].
    pub cancel: Cancel,
    /// The most template frames one demonstration block may advance (the step pattern:
    /// a template advances `0..=max_advance` frames per block, so the demonstration may be
    /// at most `max_advance` times as fast as a template, and arbitrarily slower). The
    /// default, [`DEFAULT_MAX_ADVANCE`] (2), is the classic pattern; `usize::MAX` lets a
    /// block skip any number of frames (a running minimum); [`AUTO_ADVANCE`] chooses by the
    /// search (see [`Warper::advance`]; the default of [`crate::WarpSegmenter`]).
    pub max_advance: usize,
    /// Per template, its own most frames per block where the chain is solved exactly (a
    /// known order, `repeat`, or at most [`MAX_ONCE_CLASSES`] classes), in place of
    /// `max_advance` (empty: none; else one per template; the relaxation ignores them).
    /// [`crate::WarpSegmenter`] sets them from the templates' motion
    /// ([`crate::moving_advances`]) where `max_advance` is [`AUTO_ADVANCE`].
    pub advances: Vec<usize>,
}

/// [`Warper::max_advance`] chosen by the search ([`Warper::advance`]): any number of frames
/// where the chain is solved exactly (a known order, `repeat`, or at most
/// [`MAX_ONCE_CLASSES`] classes), or there each template's own [`Warper::advances`] where
/// they are set ([`crate::WarpSegmenter`] sets them from the templates' motion,
/// [`crate::moving_advances`]); [`DEFAULT_MAX_ADVANCE`] where the relaxation searches.
///
/// Why not 2 where solved exactly: a template recorded slower than its occurrence (idling)
/// cannot be fitted by a template that may advance at most 2 frames per block; one
/// demonstration per class on the table-setting task went 85.2 -> 93.6% unbounded, 93.8%
/// at each template's pace. Why not in the relaxation: its subgradient search settles far
/// later with unbounded advances (24 sub-tasks: 53-83x the paper's COS gaps and 0.968-0.987
/// of samples right, against 2.0x and 0.992-0.996 with 2).
pub const AUTO_ADVANCE: usize = 0;

impl Default for Warper {
    fn default() -> Self {
        Warper {
            occurrence: Occurrence::Once,
            stride: 0,
            order: None,
            exact_classes: MAX_ONCE_CLASSES,
            certify: true,
            runner_up: true,
            memory_limit: None,
            cancel: Cancel::never(),
            max_advance: DEFAULT_MAX_ADVANCE,
            advances: Vec::new(),
        }
    }
}

/// The stride that leaves the shortest template [`FRAMES_PER_TEMPLATE`] frames (at least 1).
///
/// Why this rule: warping costs `T/s x sum(t)/s` cells, and a sub-task of 64 frames still
/// keeps the shape of its phases; boundaries are then found to within `s` samples, which is
/// a fraction `s / t_min <= 1/64` of the shortest sub-task.
pub fn auto_stride(templates: &[ArrayView2<f64>]) -> usize {
    let shortest = templates.iter().map(|y| y.nrows()).min().unwrap_or(1);
    (shortest / FRAMES_PER_TEMPLATE).max(1)
}

/// Means of consecutive blocks of `s` rows (the last block may be shorter).
pub fn block_mean(x: ArrayView2<f64>, s: usize) -> Array2<f64> {
    block_mean_scaled(x, s, Scaler::new(0))
}

/// [`block_mean`] of `x` times a power of two (each value scaled before it is summed, so
/// that nothing overflows; exact, so the means are the unscaled ones times it).
///
/// Over the row-major values as flat slices: this runs on the whole demonstration once per
/// resolution (the chain's, a finer refinement's), and per-row views cost more than the sums.
pub(crate) fn block_mean_scaled(x: ArrayView2<f64>, s: usize, f: Scaler) -> Array2<f64> {
    let s = s.max(1);
    let (t, d) = x.dim();
    let rows = t.div_ceil(s);
    if d == 0 {
        return Array2::zeros((rows, 0));
    }
    let x = x.as_standard_layout();
    let xs = x.as_slice().expect("standard layout");
    let mut out = vec![0.0; rows * d];
    // each block's column sums in row order, then divided by its rows
    for (o, block) in out.chunks_exact_mut(d).zip(xs.chunks(s.saturating_mul(d))) {
        fold_columns(block, o, |_, a, v| a + f.apply(v));
    }
    for (o, block) in out.chunks_exact_mut(d).zip(xs.chunks(s.saturating_mul(d))) {
        let n = (block.len() / d) as f64;
        o.iter_mut().for_each(|o| *o /= n);
    }
    Array2::from_shape_vec((rows, d), out).expect("rows x d means")
}

impl Warper {
    /// The advance the search for `n_classes` classes runs with: [`Warper::max_advance`],
    /// or where that is [`AUTO_ADVANCE`], unbounded unless the relaxation searches.
    pub fn advance(&self, n_classes: usize) -> usize {
        if self.max_advance != AUTO_ADVANCE {
            return self.max_advance;
        }
        if self.relaxes(n_classes) {
            DEFAULT_MAX_ADVANCE
        } else {
            usize::MAX
        }
    }

    /// Per template (`n_templates` of them), the advance the search runs with:
    /// [`Warper::advances`] where they are set and the chain is solved exactly, else
    /// [`Warper::advance`] for every one.
    pub fn advances_for(&self, n_classes: usize, n_templates: usize) -> Vec<usize> {
        if !self.relaxes(n_classes) && self.advances.len() == n_templates {
            self.advances.clone()
        } else {
            vec![self.advance(n_classes); n_templates]
        }
    }

    /// Whether the chain for `n_classes` is searched by the relaxation (the order unknown,
    /// not `repeat`, more classes than the exact programme takes).
    fn relaxes(&self, n_classes: usize) -> bool {
        self.order.is_none() && self.occurrence != Occurrence::Repeat && !self.exact(n_classes)
    }

    /// [`Error::ShapeMismatch`] unless [`Warper::advances`] is empty or one per template.
    pub(crate) fn check_advances(&self, n_templates: usize) -> Result<()> {
        if self.advances.is_empty() || self.advances.len() == n_templates {
            return Ok(());
        }
        Err(Error::ShapeMismatch(format!(
            "Warper::advances holds {} values for {n_templates} templates; give one per \
             template, or none",
            self.advances.len()
        )))
    }

    /// Whether `n_classes` with the order unknown are solved by the exact `2^C` programme
    /// (else by the relaxation).
    fn exact(&self, n_classes: usize) -> bool {
        n_classes <= self.exact_classes.min(MAX_ONCE_CLASSES)
    }

    /// The bytes [`Warper::segment`] allocates for a demonstration of `dims` (`T x d`),
    /// from the shapes alone, before anything is read. With `n = ⌈T/s⌉` samples and
    /// `F = Σ⌈t_i/s⌉` template frames after the stride `s`, `S` chain states and `R` cells
    /// per sample:
    ///
    /// `8 (n + 2F) d` (block means, the frames' columns) `+ 8 F` (distances)
    /// `+ 16 R` (two cost columns) `+ 8 (3 + p) n S` (per sample and state the best cost,
    /// its row and the floor of the trace-back, and for a known order with `Subset` (`p =
    /// 1`) the running minimum).
    ///
    /// `S = 2^C`, `R = 2^(C-1) F` for `Once` / `Subset` with the order unknown (`C <= 12`);
    /// `S = C + 1`, `R <= F` for a known order and the relaxation's repairs; `S = 1`,
    /// `R = F` for `Repeat`. The segments and their confidences are `O(segments + t_max)`.
    pub fn working_bytes(
        &self,
        dims: (usize, usize),
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> u128 {
        self.bytes(dims, templates, classes, true)
    }

    /// [`Warper::working_bytes`] without the `2^C` programme: what a call needs whose chain
    /// the relaxation certifies (the same where no programme would run). Where only this
    /// fits the limit, the exact chain is returned where the relaxation certifies it, and
    /// [`Error::WarpTooLarge`] where it does not (never an uncertified chain: the answer
    /// does not depend on the machine's memory).
    pub fn certified_bytes(
        &self,
        dims: (usize, usize),
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> u128 {
        self.bytes(dims, templates, classes, !self.certify)
    }

    /// The bytes of the working arrays, with or without the `2^C` `programme`.
    fn bytes(
        &self,
        dims: (usize, usize),
        templates: &[ArrayView2<f64>],
        classes: &[usize],
        programme: bool,
    ) -> u128 {
        let (t, d) = (dims.0 as u128, dims.1 as u128);
        let s = if self.stride == 0 {
            auto_stride(templates)
        } else {
            self.stride
        }
        .max(1) as u128;
        let frames: u128 = templates
            .iter()
            .map(|y| (y.nrows() as u128).div_ceil(s))
            .sum();
        let n_classes = classes.iter().max().map_or(0, |c| c + 1);
        let subset = self.occurrence == Occurrence::Subset;
        // (states, whether the states take a running minimum, cells per template frame)
        let (states, prefix, per_frame): (u128, bool, u128) = match (&self.order, self.occurrence) {
            (_, Occurrence::Repeat) => (1, false, 1),
            (Some(o), _) => (o.len() as u128 + 1, subset, 1),
            (None, _) if programme && self.exact(n_classes) => (
                1u128 << n_classes,
                false,
                1u128 << n_classes.saturating_sub(1),
            ),
            (None, _) => (n_classes as u128 + 1, subset, 1),
        };
        let samples = t.div_ceil(s);
        8 * ((samples + 2 * frames) * d
            + frames
            + 2 * frames * per_frame
            + (3 + prefix as u128) * samples * states)
    }

    /// The cells (template frames times samples, after the stride) of the chain's forward
    /// pass for a demonstration of `dims`: the unit of its time, about a nanosecond each.
    /// The relaxation (many classes, no order) runs two such passes a round, for 40 rounds
    /// after its last better chain (`relax::ROUNDS`); this counts 40 rounds.
    pub fn cells(
        &self,
        dims: (usize, usize),
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> u128 {
        let s = if self.stride == 0 {
            auto_stride(templates)
        } else {
            self.stride
        }
        .max(1) as u128;
        let frames: u128 = templates
            .iter()
            .map(|y| (y.nrows() as u128).div_ceil(s))
            .sum();
        let n_classes = classes.iter().max().map_or(0, |c| c + 1);
        let passes: u128 = match (&self.order, self.occurrence) {
            (_, Occurrence::Repeat) | (Some(_), _) => 1,
            (None, _) if n_classes <= self.exact_classes.min(MAX_ONCE_CLASSES) => {
                1u128 << n_classes.saturating_sub(1)
            }
            (None, _) => 2 * relax::ROUNDS as u128,
        };
        (dims.0 as u128).div_ceil(s) * frames * passes * (dims.1 as u128).max(1)
    }

    /// Whether [`Warper::working_bytes`] fit the limit: `Ok(false)` where only
    /// [`Warper::certified_bytes`] do, [`Error::WarpTooLarge`] (with the former) where
    /// neither does.
    pub(crate) fn check_memory(
        &self,
        dims: (usize, usize),
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<bool> {
        let limit = memory_limit(self.memory_limit);
        let bytes = self.working_bytes(dims, templates, classes);
        if bytes <= limit {
            return Ok(true);
        }
        if self.certified_bytes(dims, templates, classes) <= limit {
            return Ok(false);
        }
        Err(Error::WarpTooLarge { bytes, limit })
    }

    /// Explains `demo` (`T x d`) as a chain of `templates` (each `t_i x d`, class
    /// `classes[i]`; classes are numbered `0..C` and each has at least one template).
    /// Returns the chain's segments in order, covering `0..T`.
    ///
    /// Computed on the data scaled by the power of two that brings its largest `|value|`
    /// into `[1, 2)` (exact: the same chain for the data times any power of two, see
    /// `scale.rs`); the costs are scaled back, and [`Error::WarpCostRange`] says so where
    /// one is not representable at the input's scale ([`Warper::segment_unscaled`] does
    /// not scale them back).
    pub fn segment(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<Vec<WarpSegment>> {
        Ok(self.segment_with_gap(demo, templates, classes)?.0)
    }

    /// [`Warper::segment`] and how far the chain's total cost may be above the optimum of
    /// its problem, relative to it: 0 where the chain is exact (a known order, `Repeat`, the
    /// `2^C` programme or its certified equal), else `(cost - bound) / cost` for the
    /// relaxation's best lower bound (above [`MAX_ONCE_CLASSES`] sub-tasks with the order
    /// unknown), 1 where it has none; the search ends once it is at most 0.01. The gap
    /// says whether the search found the optimum, not whether the optimum is the right
    /// segmentation.
    pub fn segment_with_gap(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<(Vec<WarpSegment>, f64)> {
        at_input_scale(self.chain(demo, templates, classes)?)
    }

    /// [`Warper::segment`] with `cost` and `runner_up` as computed, on the data scaled to
    /// `[1, 2)`: the same segments and confidences, and nothing to leave float64's range.
    pub fn segment_unscaled(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<Vec<WarpSegment>> {
        Ok(self.chain(demo, templates, classes)?.0)
    }

    /// The chain with its costs `2^-k` times those at the input's scale, and its gap to the
    /// optimum ([`Warper::segment_with_gap`]).
    pub(crate) fn chain(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<(Vec<WarpSegment>, i32, f64)> {
        self.check_memory(demo.dim(), templates, classes)?;
        let checked = check(demo, templates, classes)?;
        self.chain_checked(demo, templates, classes, checked)
    }

    /// [`Warper::chain`] of inputs that [`check`] has passed (`checked`, what it returned:
    /// the number of classes and the largest `|value|`), for a caller that runs several
    /// passes over the same inputs and reads them once.
    pub(crate) fn chain_checked(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
        (n_classes, largest): (usize, f64),
    ) -> Result<(Vec<WarpSegment>, i32, f64)> {
        let programme_fits = self.check_memory(demo.dim(), templates, classes)?;
        check_order(self.occurrence, self.order.as_deref(), n_classes)?;
        self.check_advances(templates.len())?;
        let s = if self.stride == 0 {
            auto_stride(templates)
        } else {
            self.stride
        };
        let unit = Scaler::to_unit(largest);
        let x = block_mean_scaled(demo, s, unit);
        let ys: Vec<Array2<f64>> = templates
            .iter()
            .map(|y| block_mean_scaled(*y, s, unit))
            .collect();
        let yv: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
        let exact = self.exact(n_classes);
        let cancel = &self.cancel;
        let each = self.advances_for(n_classes, yv.len());
        let search = relax::Search {
            occurrence: self.occurrence,
            x: x.view(),
            ys: &yv,
            classes,
            n_classes,
            cancel,
            advance: &each,
        };
        // the gap is 0 where the chain is exact (the exact programme's, or certified)
        let (found, gap) = match (&self.order, self.occurrence) {
            (Some(order), occurrence) => (
                Chain::ordered(occurrence, &yv, classes, order)
                    .polling(cancel)
                    .advancing_each(&each)
                    .run(x.view()),
                0.0,
            ),
            (None, Occurrence::Repeat) => (
                Chain::of(Occurrence::Repeat, &yv, classes, n_classes)
                    .polling(cancel)
                    .advancing_each(&each)
                    .run(x.view()),
                0.0,
            ),
            // the relaxation first, for the rounds a quarter of the exact programme's work
            // buys (all of it where the programme does not fit in memory): where it meets
            // its bound its chain is the programme's
            (None, _) if exact => {
                let rounds = if programme_fits {
                    relax::rounds_before_exact(n_classes)
                } else {
                    relax::rounds_instead_of_exact(n_classes)
                };
                let chain = match self.certify.then(|| search.certified(rounds)).flatten() {
                    Some(chain) => Some(chain),
                    None if programme_fits => Chain::of(self.occurrence, &yv, classes, n_classes)
                        .polling(cancel)
                        .advancing_each(&each)
                        .run(x.view()),
                    None => {
                        cancel.check()?;
                        return Err(Error::WarpUncertified {
                            bytes: self.working_bytes(demo.dim(), templates, classes),
                            limit: memory_limit(self.memory_limit),
                        });
                    }
                };
                (chain, 0.0)
            }
            (None, _) => search
                .best()
                .map_or((None, 0.0), |(chain, gap)| (Some(chain), gap)),
        };
        cancel.check()?;
        let found = found.ok_or_else(|| no_alignment(demo.nrows(), s, &each, self.occurrence))?;
        let t = demo.nrows();
        let segs: Vec<WarpSegment> = found
            .into_iter()
            .map(|(template, a, b, cost)| {
                let (others, paces): (Vec<_>, Vec<_>) = (0..yv.len())
                    .filter(|&j| classes[j] != classes[template])
                    .map(|j| (yv[j], each[j]))
                    .unzip();
                let runner_up = if self.runner_up {
                    best_single(x.slice(ndarray::s![a..b, ..]), &others, cancel, &paces)
                } else {
                    f64::NAN
                };
                WarpSegment {
                    class: classes[template],
                    template,
                    start: (a * s).min(t),
                    stop: (b * s).min(t),
                    cost,
                    runner_up,
                }
            })
            .collect();
        cancel.check()?;
        Ok((segs, -2 * unit.k(), gap))
    }
}

/// A chain (its segments, the exponent `k` of its costs' scale and its gap, as
/// [`Warper::chain`] gives it) with the costs times `2^k`, exactly, or
/// [`Error::WarpCostRange`].
pub(crate) fn at_input_scale(
    (segs, k, gap): (Vec<WarpSegment>, i32, f64),
) -> Result<(Vec<WarpSegment>, f64)> {
    if k == 0 {
        return Ok((segs, gap));
    }
    let back = |v: f64| {
        if v.is_finite() {
            ldexp_exact(v, k).ok_or(Error::WarpCostRange {
                too_large: k > 0,
                exponent: crate::scale::exponent(v) + k,
            })
        } else {
            Ok(v) // inf: no other class fits; NaN: not computed
        }
    };
    let segs = segs
        .into_iter()
        .map(|s| {
            Ok(WarpSegment {
                cost: back(s.cost)?,
                runner_up: back(s.runner_up)?,
                ..s
            })
        })
        .collect::<Result<_>>()?;
    Ok((segs, gap))
}

pub(crate) fn no_alignment(
    t: usize,
    s: usize,
    advances: &[usize],
    occurrence: Occurrence,
) -> Error {
    // an advance beyond any template (Python's `math.inf` is `isize::MAX`) is any speed
    let pace_of = |a: usize| {
        if a >= isize::MAX as usize {
            usize::MAX
        } else {
            a.max(1)
        }
    };
    let (lo, hi) = advances.iter().fold((usize::MAX, 1), |(lo, hi), &a| {
        (lo.min(pace_of(a)), hi.max(pace_of(a)))
    });
    let pace = match hi {
        _ if lo < hi && hi < usize::MAX => format!(
            "each sub-task at its own pace, at most {lo} to {hi} times as fast (a sub-task \
             may take half the time its motion took; max_advance sets one pace for all), so \
             it needs at least 1/{hi} of a sub-task's length"
        ),
        _ if lo < hi => format!(
            "each sub-task at its own pace, at most {lo} times as fast or, some, any faster \
             (a sub-task may take half the time its motion took; max_advance sets one pace \
             for all), but it needs a block (stride samples) for the first and one for the \
             last frame of each sub-task of more than one"
        ),
        1 => "no faster than a sub-task, so it needs at least each sub-task's length".to_string(),
        2 => "at most twice as fast as a sub-task, so it needs at least half of each \
              sub-task's length"
            .to_string(),
        a if a < usize::MAX => format!(
            "at most {a} times as fast as a sub-task (max_advance {a}), so it needs at least \
             1/{a} of each sub-task's length"
        ),
        _ => "any faster than a sub-task, but it needs a block (stride samples) for the \
              first and one for the last frame of each sub-task of more than one"
            .to_string(),
    };
    // what the occurrence asks of the demonstration, and what would let it through
    let (of, instead) = match occurrence {
        Occurrence::Once => (
            "with occurrence 'once', of every sub-task together",
            "fewer sub-tasks, or occurrence 'subset' or 'repeat'",
        ),
        Occurrence::Subset => (
            "with occurrence 'subset', of at least one sub-task",
            "shorter sub-task demonstrations",
        ),
        Occurrence::Repeat => (
            "with occurrence 'repeat', of at least one sub-task",
            "shorter sub-task demonstrations",
        ),
    };
    let samples = if t == 1 {
        "1 sample".to_string()
    } else {
        format!("{t} samples")
    };
    Error::ShapeMismatch(format!(
        "the demonstration ({samples}) is too short to be explained by the sub-tasks: \
         warping lets it run {pace} ({of}; stride {s}); pass a longer demonstration or \
         {instead}"
    ))
}

/// A known order: only with `Once` (every class) or `Subset`, each class at most once.
pub(crate) fn check_order(
    occurrence: Occurrence,
    order: Option<&[usize]>,
    n_classes: usize,
) -> Result<()> {
    let Some(order) = order else {
        return Ok(());
    };
    let fail = |msg: String| Err(Error::ShapeMismatch(msg));
    if occurrence == Occurrence::Repeat {
        return fail(
            "a known order applies to occurrence 'once' or 'subset'; with 'repeat' a class may \
             occur any number of times, so there is no order of classes to follow; drop the \
             order or use 'once' / 'subset'"
                .into(),
        );
    }
    if order.is_empty() {
        return fail("the order is empty; list the classes in the order they are performed".into());
    }
    let mut seen = vec![false; n_classes];
    for &c in order {
        if c >= n_classes {
            return fail(format!(
                "class {c} in the order does not exist (the classes are 0..{n_classes})"
            ));
        }
        if std::mem::replace(&mut seen[c], true) {
            return fail(format!(
                "class {c} appears twice in the order; each class occurs at most once"
            ));
        }
    }
    if occurrence == Occurrence::Once {
        let missing: Vec<String> = (0..n_classes)
            .filter(|&c| !seen[c])
            .map(|c| c.to_string())
            .collect();
        if !missing.is_empty() {
            return fail(format!(
                "occurrence 'once' uses every class exactly once, so the order must list all \
                 {n_classes} classes; missing: {}; use occurrence 'subset' to leave classes out",
                missing.join(", ")
            ));
        }
    }
    Ok(())
}

/// Shapes, classes and values; returns the number of classes and the largest `|value|`.
pub(crate) fn check(
    demo: ArrayView2<f64>,
    templates: &[ArrayView2<f64>],
    classes: &[usize],
) -> Result<(usize, f64)> {
    let (t, d) = demo.dim();
    if t == 0 {
        return Err(Error::EmptyDemo);
    }
    if d == 0 {
        return Err(Error::NoDimensions);
    }
    if templates.is_empty() {
        return Err(Error::NoSubtasks);
    }
    if classes.len() != templates.len() {
        return Err(Error::ShapeMismatch(format!(
            "{} templates but {} class labels; give one class per template",
            templates.len(),
            classes.len()
        )));
    }
    for (i, y) in templates.iter().enumerate() {
        if y.ncols() != d {
            return Err(Error::DimensionMismatch {
                subtask: i,
                expected: d,
                found: y.ncols(),
            });
        }
        if y.nrows() == 0 {
            return Err(Error::SubtaskTooShort {
                subtask: i,
                len: 0,
                min: 1,
                metric: "warp",
            });
        }
    }
    let n_classes = classes.iter().max().map_or(0, |c| c + 1);
    if let Some(c) = (0..n_classes).find(|c| !classes.contains(c)) {
        return Err(Error::ShapeMismatch(format!(
            "class {c} has no template; number the classes 0..{n_classes} without gaps"
        )));
    }
    // The finiteness scans also give the largest |value|: no second pass over the data.
    let demo_stats = crate::check::finite(demo, Input::Demo)?;
    let largest = check_subtask_values(templates)?
        .iter()
        .fold(demo_stats.max_abs, |m, s| m.max(s.max_abs));
    // Scaled to [1, 2), every chain cost is at most (samples) x d x 16: always finite.
    Ok((n_classes, largest))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{array, Axis};

    fn ramp(from: f64, to: f64, n: usize) -> Array2<f64> {
        Array2::from_shape_fn((n, 1), |(i, _)| {
            from + (to - from) * i as f64 / (n - 1) as f64
        })
    }

    fn concat(parts: &[&Array2<f64>]) -> Array2<f64> {
        let views: Vec<_> = parts.iter().map(|p| p.view()).collect();
        ndarray::concatenate(Axis(0), &views).unwrap()
    }

    #[test]
    fn finds_time_warped_templates_in_order() {
        let up = ramp(0.0, 1.0, 20);
        let down = ramp(1.0, 0.0, 20);
        // The demonstration runs `up` slowly (35 samples) and `down` fast (12 samples).
        let demo = concat(&[&ramp(0.0, 1.0, 35), &ramp(1.0, 0.0, 12)]);
        for occ in [Occurrence::Once, Occurrence::Repeat] {
            let w = Warper {
                occurrence: occ,
                stride: 1,
                ..Default::default()
            };
            let segs = w
                .segment(demo.view(), &[down.view(), up.view()], &[0, 1])
                .unwrap();
            let got: Vec<_> = segs.iter().map(|s| (s.class, s.start, s.stop)).collect();
            assert_eq!(got, vec![(1, 0, 35), (0, 35, 47)], "{occ:?}");
            assert!(segs.iter().all(|s| s.confidence() > 0.5));
        }
    }

    #[test]
    fn once_forbids_a_repeat_that_repeat_allows() {
        let a = ramp(0.0, 1.0, 10);
        let b = ramp(0.0, -1.0, 10);
        // `a` twice, then `b`: a chain with `a` once must explain the second `a` by `b`.
        let demo = concat(&[&a, &a, &b]);
        let rep = Warper {
            occurrence: Occurrence::Repeat,
            stride: 1,
            ..Default::default()
        };
        let once = Warper {
            occurrence: Occurrence::Once,
            stride: 1,
            ..Default::default()
        };
        let classes = |w: &Warper| -> Vec<usize> {
            w.segment(demo.view(), &[a.view(), b.view()], &[0, 1])
                .unwrap()
                .iter()
                .map(|s| s.class)
                .collect()
        };
        assert_eq!(classes(&rep), vec![0, 0, 1]);
        let c = classes(&once);
        assert_eq!(c.len(), 2);
        assert!(c.contains(&0) && c.contains(&1));
    }

    #[test]
    fn segment_costs_sum_to_the_chain_cost_and_match_align_cost() {
        let a = ramp(0.0, 1.0, 7);
        let b = ramp(1.0, 3.0, 9);
        let demo = concat(&[&ramp(0.1, 0.9, 11), &ramp(1.2, 2.7, 6)]);
        let w = Warper {
            occurrence: Occurrence::Once,
            stride: 1,
            ..Default::default()
        };
        let segs = w
            .segment(demo.view(), &[a.view(), b.view()], &[0, 1])
            .unwrap();
        for s in &segs {
            let y = if s.template == 0 { &a } else { &b };
            let direct = best_single(
                demo.slice(ndarray::s![s.start..s.stop, ..]),
                &[y.view()],
                &Cancel::never(),
                &[DEFAULT_MAX_ADVANCE],
            );
            assert!(
                (direct - s.cost).abs() <= 1e-12 * direct.max(1.0),
                "{direct} {}",
                s.cost
            );
        }
        assert_eq!(segs.first().unwrap().start, 0);
        assert_eq!(segs.last().unwrap().stop, demo.nrows());
    }

    #[test]
    fn stride_maps_back_to_demonstration_samples() {
        let up = ramp(0.0, 1.0, 200);
        let down = ramp(1.0, 0.0, 200);
        let demo = concat(&[&ramp(0.0, 1.0, 303), &ramp(1.0, 0.0, 150)]);
        let w = Warper {
            occurrence: Occurrence::Once,
            stride: 0,
            ..Default::default()
        };
        let segs = w
            .segment(demo.view(), &[up.view(), down.view()], &[0, 1])
            .unwrap();
        assert_eq!(auto_stride(&[up.view(), down.view()]), 3);
        assert_eq!(segs.len(), 2);
        assert_eq!(segs[0].start, 0);
        assert_eq!(segs[1].stop, 453);
        assert!((segs[0].stop as i64 - 303).abs() <= 3, "{:?}", segs);
    }

    #[test]
    fn vector_and_portable_code_agree_bit_for_bit() {
        // A random walk and cuts of it: the dispatch to AVX2 must not change any bit.
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut demo = Array2::zeros((300, 3));
        for k in 1..300 {
            for c in 0..3 {
                demo[[k, c]] = demo[[k - 1, c]] + next();
            }
        }
        let ys: Vec<Array2<f64>> = [(0, 70), (70, 171), (171, 300), (20, 57)]
            .iter()
            .map(|&(a, b)| demo.slice(ndarray::s![a..b, ..]).to_owned())
            .collect();
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        let xs = demo.as_slice().unwrap();
        let cls = [0, 1, 2, 0];
        let chains = [
            Chain::of(Occurrence::Once, &views, &cls, 3),
            Chain::of(Occurrence::Repeat, &views, &cls, 3),
            Chain::of(Occurrence::Subset, &views, &cls, 3),
            Chain::ordered(Occurrence::Subset, &views, &cls, &[2, 0, 1]),
            Chain::ordered(Occurrence::Once, &views, &cls, &[1, 2, 0]),
            Chain::priced(&views, &cls, &[0.5, 0.0, 2.0]),
        ];
        for chain in &chains {
            let (fast, fast_rows) = chain.forward(xs, 3);
            let (portable, portable_rows) = chain.forward_portable(xs, 3);
            assert_eq!(fast_rows, portable_rows);
            let bits = |v: &[f64]| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&portable));
        }
    }

    #[test]
    fn block_mean_averages_and_keeps_the_tail() {
        let x = array![[1.0], [3.0], [5.0], [7.0], [10.0]];
        assert_eq!(block_mean(x.view(), 2), array![[2.0], [6.0], [10.0]]);
        assert_eq!(block_mean(x.view(), 1), x);
    }

    #[test]
    fn block_means_of_every_width_are_the_row_order_sums() {
        // the fixed-width kernels (1..=8) and the loop the wider inputs take give the bits
        // of the definition: per column the block's values summed in row order, then / rows
        for d in 1..=11 {
            let x = Array2::from_shape_fn((37, d), |(k, c)| {
                ((k * 7 + c * 13) % 17) as f64 * 0.37 - 1e3 + (k as f64).sqrt()
            });
            for s in [1, 4, 7, 40] {
                let got = block_mean_scaled(x.view(), s, Scaler::new(-3));
                let rows = 37usize.div_ceil(s);
                assert_eq!(got.dim(), (rows, d));
                for b in 0..rows {
                    let block = x.slice(ndarray::s![b * s..(37).min((b + 1) * s), ..]);
                    for c in 0..d {
                        let sum = block.column(c).iter().fold(0.0, |a, &v| a + v / 8.0);
                        let want = sum / block.nrows() as f64;
                        assert_eq!(
                            got[[b, c]].to_bits(),
                            want.to_bits(),
                            "d={d} s={s} b={b} c={c}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let a = ramp(0.0, 1.0, 10);
        let w = Warper {
            occurrence: Occurrence::Once,
            stride: 1,
            ..Default::default()
        };
        let short = ramp(0.0, 1.0, 3);
        assert!(w.segment(short.view(), &[a.view()], &[0]).is_err());
        assert!(w.segment(a.view(), &[a.view()], &[1]).is_err());
        assert!(w.segment(a.view(), &[a.view()], &[0, 1]).is_err());
        let mut nan = a.clone();
        nan[[3, 0]] = f64::NAN;
        assert!(matches!(
            w.segment(nan.view(), &[a.view()], &[0]),
            Err(Error::NonFinite { .. })
        ));
        assert!(w.segment(a.view(), &[], &[]).is_err());
        assert_eq!(Occurrence::from_name("ONCE").unwrap(), Occurrence::Once);
        assert!(Occurrence::from_name("twice").is_err());
    }

    /// A deterministic random walk, `n x d`.
    /// A demonstration and a library of 4 to 7 one-template classes (by `seed`): for even
    /// seeds a clear case (the templates pieces of the demonstration, one class left out),
    /// for odd ones random templates, where the relaxation often does not certify.
    pub(super) fn library_case(seed: u64) -> (Array2<f64>, Vec<Array2<f64>>) {
        let c = 4 + (seed % 4) as usize;
        let demo = walk(seed, 30 * c, 2);
        let ys = (0..c)
            .map(|j| {
                if seed % 2 == 0 && j + 1 < c {
                    let a = 30 * j + (seed as usize % 5);
                    demo.slice(ndarray::s![a..a + 20, ..]).to_owned()
                } else {
                    walk(1000 + 17 * seed + j as u64, 8 + 5 * (j % 3), 2)
                }
            })
            .collect();
        (demo, ys)
    }

    pub(super) fn walk(seed: u64, n: usize, d: usize) -> Array2<f64> {
        let mut state = seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut out = Array2::zeros((n, d));
        for k in 0..n {
            for c in 0..d {
                out[[k, c]] = if k == 0 { 0.0 } else { out[[k - 1, c]] } + next();
            }
        }
        out
    }

    fn total(segs: &[WarpSegment]) -> f64 {
        segs.iter().map(|s| s.cost).sum()
    }

    fn warper(occurrence: Occurrence, order: Option<Vec<usize>>) -> Warper {
        Warper {
            occurrence,
            stride: 1,
            order,
            ..Default::default()
        }
    }

    /// Every permutation of `0..n`.
    fn permutations(n: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![vec![]];
        }
        let mut out = Vec::new();
        for p in permutations(n - 1) {
            for i in 0..=p.len() {
                let mut q = p.clone();
                q.insert(i, n - 1);
                out.push(q);
            }
        }
        out
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12)
    }

    #[test]
    fn subset_leaves_unused_templates_out() {
        let up = ramp(0.0, 1.0, 20);
        let down = ramp(1.0, 0.0, 20);
        let far = ramp(5.0, 6.0, 20);
        let demo = concat(&[&ramp(0.0, 1.0, 25), &ramp(1.0, 0.0, 18)]);
        let ys = [far.view(), up.view(), down.view()];
        for order in [None, Some(vec![0, 1, 2]), Some(vec![1, 2])] {
            let segs = warper(Occurrence::Subset, order.clone())
                .segment(demo.view(), &ys, &[0, 1, 2])
                .unwrap();
            let got: Vec<_> = segs.iter().map(|s| (s.class, s.start, s.stop)).collect();
            assert_eq!(got, vec![(1, 0, 25), (2, 25, 43)], "{order:?}");
        }
        // "once" has to fit the far template in somewhere: a worse chain.
        let once = warper(Occurrence::Once, None)
            .segment(demo.view(), &ys, &[0, 1, 2])
            .unwrap();
        assert_eq!(once.len(), 3);
    }

    #[test]
    fn subset_is_the_best_once_chain_over_the_subsets_of_classes() {
        for seed in 0..6 {
            let demo = walk(seed, 40, 2);
            let ys: Vec<Array2<f64>> = (0..4)
                .map(|j| walk(100 + seed * 7 + j, 6 + j as usize * 3, 2))
                .collect();
            let classes = [0, 1, 2, 1];
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let subset = total(
                &warper(Occurrence::Subset, None)
                    .segment(demo.view(), &views, &classes)
                    .unwrap(),
            );
            let mut best = f64::INFINITY;
            for mask in 1..8usize {
                let keep: Vec<usize> = (0..4).filter(|&j| mask & (1 << classes[j]) != 0).collect();
                let used: Vec<usize> = (0..3).filter(|c| mask & (1 << c) != 0).collect();
                let vs: Vec<_> = keep.iter().map(|&j| views[j]).collect();
                let cs: Vec<usize> = keep
                    .iter()
                    .map(|&j| used.iter().position(|&c| c == classes[j]).unwrap())
                    .collect();
                if let Ok(segs) = warper(Occurrence::Once, None).segment(demo.view(), &vs, &cs) {
                    best = best.min(total(&segs));
                }
            }
            assert!(close(subset, best), "seed {seed}: {subset} vs {best}");
        }
    }

    #[test]
    fn known_order_is_followed_and_the_best_order_is_the_unknown_optimum() {
        for seed in 0..5 {
            let demo = walk(seed, 45, 2);
            let ys: Vec<Array2<f64>> = (0..3)
                .map(|j| walk(50 + seed * 5 + j, 7 + 2 * j as usize, 2))
                .collect();
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let classes = [0, 1, 2];
            for occ in [Occurrence::Once, Occurrence::Subset] {
                let free = total(
                    &warper(occ, None)
                        .segment(demo.view(), &views, &classes)
                        .unwrap(),
                );
                let mut best = f64::INFINITY;
                for order in permutations(3) {
                    let segs = warper(occ, Some(order.clone()))
                        .segment(demo.view(), &views, &classes)
                        .unwrap();
                    let got: Vec<usize> = segs.iter().map(|s| s.class).collect();
                    // The chain's classes are the order (once) or a subsequence of it (subset).
                    let mut it = order.iter();
                    assert!(
                        got.iter().all(|c| it.any(|o| o == c)),
                        "{got:?} not in {order:?}"
                    );
                    if occ == Occurrence::Once {
                        assert_eq!(got, order);
                    }
                    assert!(total(&segs) >= free * (1.0 - 1e-12));
                    best = best.min(total(&segs));
                }
                assert!(close(best, free), "{occ:?} seed {seed}: {best} vs {free}");
                // A one-class order with subset: that class alone over everything.
                let one = warper(Occurrence::Subset, Some(vec![2]))
                    .segment(demo.view(), &views, &classes)
                    .unwrap();
                assert!(one.len() == 1 && one[0].class == 2);
                assert!(close(
                    one[0].cost,
                    best_single(demo.view(), &[views[2]], &Cancel::never(), &[2])
                ));
            }
        }
    }

    #[test]
    fn the_relaxation_is_feasible_and_exact_where_the_chain_is_clear() {
        // Clear: each template is a piece of the demonstration.
        let demo = walk(3, 240, 3);
        let cuts = [
            (0, 40),
            (40, 75),
            (75, 130),
            (130, 160),
            (160, 200),
            (200, 240),
        ];
        let mut ys: Vec<Array2<f64>> = cuts
            .iter()
            .map(|&(a, b)| demo.slice(ndarray::s![a..b, ..]).to_owned())
            .collect();
        ys.push(walk(99, 30, 3) + 10.0); // not in the demonstration
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        let classes: Vec<usize> = (0..7).collect();
        let exact = warper(Occurrence::Subset, None)
            .segment(demo.view(), &views, &classes)
            .unwrap();
        let relaxed = Warper {
            exact_classes: 0,
            ..warper(Occurrence::Subset, None)
        }
        .segment(demo.view(), &views, &classes)
        .unwrap();
        assert_eq!(exact, relaxed);
        let got: Vec<usize> = relaxed.iter().map(|s| s.class).collect();
        assert_eq!(got, vec![0, 1, 2, 3, 4, 5]);
        // Random (unclear) chains: feasible, never below the exact optimum.
        for seed in 0..8 {
            let demo = walk(seed, 60, 2);
            let ys: Vec<Array2<f64>> = (0..6)
                .map(|j| walk(1000 + 13 * seed + j, 5 + (j as usize % 3) * 3, 2))
                .collect();
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let classes = [0, 1, 2, 3, 4, 5];
            for occ in [Occurrence::Once, Occurrence::Subset] {
                let exact = total(
                    &warper(occ, None)
                        .segment(demo.view(), &views, &classes)
                        .unwrap(),
                );
                let approx = Warper {
                    exact_classes: 0,
                    ..warper(occ, None)
                }
                .segment(demo.view(), &views, &classes)
                .unwrap();
                let mut used: Vec<usize> = approx.iter().map(|s| s.class).collect();
                used.sort();
                let n = used.len();
                used.dedup();
                assert_eq!(used.len(), n, "a class twice");
                if occ == Occurrence::Once {
                    assert_eq!(n, 6);
                }
                assert!(total(&approx) >= exact * (1.0 - 1e-12), "{occ:?} {seed}");
                assert_eq!(approx[0].start, 0);
                assert_eq!(approx.last().unwrap().stop, 60);
            }
        }
    }

    #[test]
    fn fifty_classes_run_with_and_without_an_order() {
        let demo = walk(5, 600, 3);
        let ys: Vec<Array2<f64>> = (0..50)
            .map(|j| demo.slice(ndarray::s![12 * j..12 * j + 12, ..]).to_owned())
            .collect();
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        let classes: Vec<usize> = (0..50).collect();
        for occ in [Occurrence::Once, Occurrence::Subset] {
            for order in [None, Some(classes.clone())] {
                let segs = warper(occ, order)
                    .segment(demo.view(), &views, &classes)
                    .unwrap();
                let got: Vec<usize> = segs.iter().map(|s| s.class).collect();
                assert_eq!(got, classes, "{occ:?}");
                assert!(total(&segs) < 1e-9);
            }
        }
    }

    #[test]
    fn the_automatic_advance_is_unbounded_unless_the_relaxation_searches() {
        let auto = |occurrence, order: Option<Vec<usize>>, exact_classes| Warper {
            occurrence,
            order,
            exact_classes,
            max_advance: AUTO_ADVANCE,
            ..Warper::default()
        };
        let any = usize::MAX;
        for occurrence in [Occurrence::Once, Occurrence::Subset] {
            assert_eq!(auto(occurrence, None, MAX_ONCE_CLASSES).advance(12), any);
            assert_eq!(
                auto(occurrence, None, MAX_ONCE_CLASSES).advance(13),
                DEFAULT_MAX_ADVANCE
            );
            assert_eq!(auto(occurrence, None, 3).advance(4), DEFAULT_MAX_ADVANCE);
            assert_eq!(
                auto(occurrence, Some((0..30).collect()), MAX_ONCE_CLASSES).advance(30),
                any
            );
        }
        assert_eq!(
            auto(Occurrence::Repeat, None, MAX_ONCE_CLASSES).advance(30),
            any
        );
        // a value set is used as it is
        let set = Warper {
            max_advance: 5,
            ..auto(Occurrence::Subset, None, MAX_ONCE_CLASSES)
        };
        assert_eq!((set.advance(3), set.advance(30)), (5, 5));
        assert_eq!(Warper::default().advance(3), DEFAULT_MAX_ADVANCE);
        // the default method chooses each template's own pace: templates three times as
        // long as their occurrences because they idle (a ramp, then rest) are found, as with
        // unbounded advances, and where the classic pattern cannot skip the rest, elsewhere
        let idle = |from: f64, to: f64, n: usize| {
            let r = ramp(from, to, n);
            let rest = Array2::from_elem((2 * n, 1), to);
            concat(&[&r, &rest])
        };
        let x = concat(&[&ramp(0.0, 1.0, 40), &ramp(1.0, -1.0, 30)]);
        let ys = [idle(0.0, 1.0, 40), idle(1.0, -1.0, 30)];
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        let seg = |max_advance, views: &[ArrayView2<f64>]| {
            let mut s = crate::WarpSegmenter::default();
            s.warper.max_advance = max_advance;
            s.segment(x.view(), views, &[0, 1])
        };
        assert_eq!(
            crate::WarpSegmenter::default().warper.max_advance,
            AUTO_ADVANCE
        );
        let automatic = seg(AUTO_ADVANCE, &views).expect("the default fits");
        let found: Vec<_> = automatic
            .iter()
            .map(|s| (s.class, s.start, s.stop))
            .collect();
        assert_eq!(found.len(), 2, "{found:?}");
        assert_eq!(
            (found[0].0, found[1].0, found[1].2),
            (0, 1, 70),
            "{found:?}"
        );
        assert!(found[0].2.abs_diff(40) <= 3, "{found:?}");
        assert_ne!(
            seg(DEFAULT_MAX_ADVANCE, &views).ok(),
            Some(automatic.clone())
        );
        // the paces set by hand: one per template, else refused
        let own = Warper {
            occurrence: Occurrence::Subset,
            max_advance: AUTO_ADVANCE,
            advances: vec![2, 2],
            ..Warper::default()
        };
        let dx = |y: &Array2<f64>| crate::changes(y.view());
        let (xd, yd) = (dx(&x), [dx(&ys[0]), dx(&ys[1])]);
        let yv: Vec<_> = yd.iter().map(|y| y.view()).collect();
        assert!(own.segment(xd.view(), &yv, &[0, 1]).is_ok());
        let wrong = Warper {
            advances: vec![2],
            ..own
        };
        let err = wrong.segment(xd.view(), &yv, &[0, 1]).unwrap_err();
        assert!(
            err.to_string().contains("1 values for 2 templates"),
            "{err}"
        );
        // a template that moves throughout keeps the classic pace (at most twice as fast):
        // three times as long as its occurrence, only unbounded advances run through it
        let slow = [ramp(0.0, 1.0, 120), ramp(1.0, -1.0, 90)];
        let views: Vec<_> = slow.iter().map(|y| y.view()).collect();
        let unbounded = seg(any, &views).expect("unbounded fits");
        let classes: Vec<_> = unbounded.iter().map(|s| s.class).collect();
        assert_eq!(classes, vec![0, 1]);
        assert_eq!(
            seg(AUTO_ADVANCE, &views).ok(),
            seg(DEFAULT_MAX_ADVANCE, &views).ok()
        );
    }

    #[test]
    fn a_bad_order_is_an_error() {
        let a = ramp(0.0, 1.0, 10);
        let ys = [a.view(), a.view(), a.view()];
        let demo = concat(&[&a, &a, &a]);
        let run =
            |occ, order: Vec<usize>| warper(occ, Some(order)).segment(demo.view(), &ys, &[0, 1, 2]);
        let msg = |r: Result<Vec<WarpSegment>>| r.unwrap_err().to_string();
        assert!(msg(run(Occurrence::Repeat, vec![0, 1, 2])).contains("'repeat'"));
        assert!(msg(run(Occurrence::Once, vec![0, 1])).contains("missing: 2"));
        assert!(msg(run(Occurrence::Subset, vec![0, 0])).contains("twice"));
        assert!(msg(run(Occurrence::Subset, vec![3])).contains("does not exist"));
        assert!(msg(run(Occurrence::Subset, vec![])).contains("empty"));
        assert!(run(Occurrence::Subset, vec![2, 0]).is_ok());
        assert_eq!(Occurrence::from_name("Subset").unwrap(), Occurrence::Subset);
    }

    /// Where the `2^C` programme does not fit the memory limit but the relaxation does, the
    /// answer is the unlimited call's wherever the relaxation certifies it, and otherwise a
    /// `WarpUncertified` error: never another chain.
    #[test]
    fn a_programme_too_large_for_memory_gives_the_certified_chain_or_an_error() {
        let (mut answered, mut refused) = (0, 0);
        for seed in 0..40u64 {
            let (demo, ys) = library_case(seed);
            let c = ys.len();
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let classes: Vec<usize> = (0..c).collect();
            for occurrence in [Occurrence::Once, Occurrence::Subset] {
                let w = Warper {
                    occurrence,
                    stride: 1,
                    ..Warper::default()
                };
                let (programme, least) = (
                    w.working_bytes(demo.dim(), &views, &classes),
                    w.certified_bytes(demo.dim(), &views, &classes),
                );
                assert!(least < programme);
                let want = w.segment(demo.view(), &views, &classes).unwrap();
                let tight = Warper {
                    memory_limit: Some(least),
                    ..w.clone()
                };
                match tight.segment(demo.view(), &views, &classes) {
                    Ok(got) => {
                        answered += 1;
                        let shape = |s: &[WarpSegment]| {
                            s.iter()
                                .map(|g| (g.template, g.start, g.stop))
                                .collect::<Vec<_>>()
                        };
                        assert_eq!(shape(&got), shape(&want), "{occurrence:?} seed {seed}");
                        for (g, h) in got.iter().zip(&want) {
                            assert!((g.cost - h.cost).abs() <= 1e-9 * h.cost.abs().max(1e-300));
                        }
                    }
                    Err(Error::WarpUncertified { bytes, limit }) => {
                        refused += 1;
                        assert_eq!((bytes, limit), (programme, least));
                    }
                    Err(e) => panic!("{occurrence:?} seed {seed}: {e:?}"),
                }
                // below the relaxation's own arrays: refused before anything is computed
                let tighter = Warper {
                    memory_limit: Some(least - 1),
                    ..w
                };
                assert!(matches!(
                    tighter.segment(demo.view(), &views, &classes),
                    Err(Error::WarpTooLarge { bytes, limit }) if bytes == programme && limit == least - 1
                ));
            }
        }
        // both outcomes occur, so neither branch is vacuous
        assert!(
            answered > 0 && refused > 0,
            "{answered} answered, {refused} refused"
        );
    }

    /// The relaxation's gap is to a true lower bound: its chain's cost times `1 - gap` is
    /// never above the exact programme's optimum, a gap of 0 only comes with the optimum,
    /// and the exact programme reports none.
    #[test]
    fn the_relaxations_gap_bounds_the_optimum() {
        let (mut open, mut worse) = (0, 0);
        for seed in 0..40u64 {
            let (demo, ys) = library_case(seed);
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let classes: Vec<usize> = (0..ys.len()).collect();
            for occurrence in [Occurrence::Once, Occurrence::Subset] {
                let exact = Warper {
                    occurrence,
                    stride: 1,
                    max_advance: 2,
                    ..Warper::default()
                };
                let relaxed = Warper {
                    exact_classes: 0,
                    ..exact.clone()
                };
                let total = |s: &[WarpSegment]| s.iter().map(|g| g.cost).sum::<f64>();
                let (best, none) = exact
                    .segment_with_gap(demo.view(), &views, &classes)
                    .unwrap();
                assert_eq!(none, 0.0);
                let Ok((found, gap)) = relaxed.segment_with_gap(demo.view(), &views, &classes)
                else {
                    continue; // the relaxation's repairs may not fit where the programme does
                };
                let (opt, got) = (total(&best), total(&found));
                let tol = 1e-9 * opt.abs().max(1e-300);
                assert!(
                    (0.0..=1.0).contains(&gap),
                    "{occurrence:?} seed {seed}: {gap}"
                );
                assert!(got * (1.0 - gap) <= opt + tol, "{occurrence:?} seed {seed}");
                if gap == 0.0 {
                    assert!(
                        got <= opt + tol,
                        "{occurrence:?} seed {seed}: no gap, not optimal"
                    );
                }
                open += (gap > 0.0) as usize;
                worse += (got > opt + tol) as usize;
            }
        }
        // some chains are not optimal, so the gap's zero is tested, not assumed
        assert!(worse > 0 && open >= worse, "{worse} worse, {open} open");
    }
}
