//! pfcs's default method: the [`Warper`] on the features of [`crate::features`], the chain
//! at the automatic stride whatever stride is asked, a finer one refining its boundaries.
//!
//! Why the automatic stride: where two chains explain the demonstration almost equally
//! well, which one is cheapest flips with the discretisation (on a table-setting task with
//! all demonstrations, single warps at strides 4, 21, 31, 34 and 39 swapped two sub-tasks,
//! 35-58% against 97% at the automatic stride), and boundaries inside a continuous motion
//! (a release, then the approach to the next object) are near ties too (a single warp at
//! strides 5 and 28 moved them by up to 450 samples on 1730997735: 96.1 and 93.6% against
//! 98.5%). So the chain, order and boundaries, is the one of the automatic resolution
//! (which leaves the shortest template 64 frames), and a finer stride only refines each
//! boundary within one automatic block (see [`WarpSegmenter::segment`]); the answer is not
//! a choice of resolution.
//!
//! Why no vote over resolutions: until 2026-12-24 the order was the majority of the exact
//! chains at 1.5, 2 and 2.5 times the automatic stride (at any speed). Those resolutions
//! were chosen on one recording, 1730997119, and there the vote helps (one demonstration
//! per class: 92.5% against 86.0%). On what played no part in choosing it the exact chain
//! alone is as good or better: the three other recordings (94.5% against 94.2%),
//! handwriting with an unused template on fresh seeds (0.927 / 0.989 against 0.920 / 0.988,
//! templates on any path / on the word's path), a library of look-alike sub-tasks (97.7% /
//! 91.1% against 88.1% / 76.8%); the one loss measured is a library cut (88.5% against
//! 89.7% over 20 cuts). The stream computes the same chain, so offline and online agree
//! (docs/beyond.md, "The vote, held out").
//!
//! Why that costs less than the vote did: the exact programme's optimum is first sought by
//! the relaxation ([`Warper::certify`]), whose chain is the optimum where it meets its lower
//! bound; on the table-setting task that takes one or two linear passes in most calls, and
//! a default call 1.7x the paper's COS gaps against 3.4x for the programme alone.

use std::ops::Range;

use ndarray::{s, Array2, ArrayView2};

use crate::cancel::Cancel;
use crate::error::{memory_limit, Error, Result};
use crate::features::{invariant_scaled, max_columns, Features};
use crate::pace::{changed_columns, own_advances};
use crate::scale::{largest_abs, Scaler};
use crate::warp::{
    at_input_scale, auto_stride, best_single, block_mean_scaled, check, prefix_costs, Occurrence,
    WarpSegment, Warper, AUTO_ADVANCE, MAX_ONCE_CLASSES,
};

/// The default segmentation by warping.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WarpSegmenter {
    /// The engine: occurrence, stride, a known order.
    pub warper: Warper,
    /// With the order not given (and at most [`MAX_ONCE_CLASSES`] classes, not
    /// [`Occurrence::Repeat`]): the optimal chain at the automatic stride, a finer
    /// [`Warper::stride`] refining its boundaries within one automatic block (a coarser one
    /// changes nothing); `false` takes the optimal chain at the one stride asked for.
    pub fixed_resolution: bool,
    /// What is compared.
    pub features: Features,
    /// The column ranges of the channels; empty: one channel of every column.
    pub channels: Vec<Range<usize>>,
}

impl Default for WarpSegmenter {
    fn default() -> Self {
        WarpSegmenter {
            warper: Warper {
                occurrence: Occurrence::Subset,
                max_advance: AUTO_ADVANCE,
                ..Warper::default()
            },
            fixed_resolution: true,
            features: Features::Auto,
            channels: Vec::new(),
        }
    }
}

/// Moves each boundary of `segs` (a chain at stride `s0`) to where the two segments beside
/// it are explained best at the finer stride `s`, within `s0` samples either way, left to
/// right; the templates are those of the segments' classes, the costs (and, with
/// `runner_up`, the other classes' best) are recomputed at `s`.
///
/// Why a window of one automatic block: beyond it the chain at the finer resolution is the
/// near tie that moved whole boundaries (module docs); within it the finer stride is what
/// it was asked for, the boundary's place to a few samples.
struct Fine<'a> {
    x: ArrayView2<'a, f64>,
    ys: &'a [ArrayView2<'a, f64>],
    classes: &'a [usize],
    /// The finer stride.
    s: usize,
    /// The scale the chain was computed at (so the costs are comparable with its own).
    unit: Scaler,
    cancel: &'a Cancel,
    /// Per template, its advance ([`Warper::advances_for`]).
    advance: Vec<usize>,
}

impl Fine<'_> {
    fn refine(&self, segs: &mut [WarpSegment], s0: usize, runner_up: bool) {
        let (x, classes, s, cancel) = (self.x, self.classes, self.s, self.cancel);
        let advance = &self.advance;
        let fine: Vec<Array2<f64>> = self
            .ys
            .iter()
            .map(|y| block_mean_scaled(*y, s, self.unit))
            .collect();
        let of_class = |class: usize, reversed: bool| -> (Vec<ArrayView2<f64>>, Vec<usize>) {
            (0..fine.len())
                .filter(|&j| classes[j] == class)
                .map(|j| match reversed {
                    false => (fine[j].view(), advance[j]),
                    true => (fine[j].slice(s![..;-1, ..]), advance[j]),
                })
                .unzip()
        };
        for k in 1..segs.len() {
            let (a, b, z) = (segs[k - 1].start, segs[k].start, segs[k].stop);
            // frames of x[a..z] at stride s; the boundary after frame i - 1 is sample a + i s,
            // and the steps run the same backwards, so one pass each way prices every i
            let frames = block_mean_scaled(x.slice(s![a..z, ..]), s, self.unit);
            let n = frames.nrows();
            let first = (b.saturating_sub(s0).max(a) - a).div_ceil(s).max(1);
            let last = (((b + s0).min(z) - a) / s).min(n - 1);
            if first > last || cancel.is_cancelled() {
                continue;
            }
            let (before, paces) = of_class(segs[k - 1].class, false);
            let left = prefix_costs(frames.slice(s![..last, ..]), &before, cancel, &paces);
            let (after, paces) = of_class(segs[k].class, true);
            let right = prefix_costs(frames.slice(s![first..;-1, ..]), &after, cancel, &paces);
            // of equal costs the boundary nearest the automatic one
            let best = (first..=last)
                .map(|i| {
                    (
                        left[i - 1] + right[n - 1 - i],
                        (a + i * s).abs_diff(b),
                        a + i * s,
                    )
                })
                .filter(|c| c.0.is_finite())
                .min_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
            if let Some((_, _, cand)) = best {
                segs[k - 1].stop = cand;
                segs[k].start = cand;
            }
        }
        for seg in segs.iter_mut() {
            let xb = block_mean_scaled(x.slice(s![seg.start..seg.stop, ..]), s, self.unit);
            let (template, cost) = (0..fine.len())
                .filter(|&j| classes[j] == seg.class)
                .map(|j| {
                    (
                        j,
                        best_single(xb.view(), &[fine[j].view()], cancel, &advance[j..=j]),
                    )
                })
                .fold(
                    (seg.template, f64::INFINITY),
                    |m, c| if c.1 < m.1 { c } else { m },
                );
            if cost.is_finite() {
                (seg.template, seg.cost) = (template, cost);
            }
            seg.runner_up = if !runner_up {
                f64::NAN
            } else {
                let (others, paces): (Vec<_>, Vec<_>) = (0..fine.len())
                    .filter(|&j| classes[j] != seg.class)
                    .map(|j| (fine[j].view(), advance[j]))
                    .unzip();
                best_single(xb.view(), &others, cancel, &paces)
            };
        }
    }
}

impl WarpSegmenter {
    /// Explains `demo` as a chain of `templates` (class `classes[i]`), as [`Warper::segment`]
    /// does, on the default features and at the automatic stride (a finer one refines).
    ///
    /// The same segments for the inputs times any power of two (the features are formed
    /// from the inputs scaled to `[1, 2)`); the costs are those of the features as compared
    /// (with several channels unitless, else in the input's units squared), and
    /// [`crate::Error::WarpCostRange`] where one cannot be represented
    /// ([`WarpSegmenter::segment_unscaled`] does not scale them back).
    pub fn segment(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<Vec<WarpSegment>> {
        Ok(self.segment_with_gap(demo, templates, classes)?.0)
    }

    /// [`WarpSegmenter::segment`] and the chain's gap to the optimum, as
    /// [`Warper::segment_with_gap`] gives it (0 where the chain is exact).
    pub fn segment_with_gap(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<(Vec<WarpSegment>, f64)> {
        at_input_scale(self.chain(demo, templates, classes)?)
    }

    /// [`WarpSegmenter::segment_unscaled`] and the chain's gap to the optimum.
    pub fn segment_unscaled_with_gap(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<(Vec<WarpSegment>, f64)> {
        let (segs, _, gap) = self.chain(demo, templates, classes)?;
        Ok((segs, gap))
    }

    /// [`WarpSegmenter::segment`] with `cost` and `runner_up` as computed (at the scale the
    /// computation chose): the same segments and confidences, and nothing that can leave
    /// float64's range.
    pub fn segment_unscaled(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<Vec<WarpSegment>> {
        Ok(self.segment_unscaled_with_gap(demo, templates, classes)?.0)
    }

    /// The chain with its costs `2^-k` times those [`WarpSegmenter::segment`] returns, and
    /// its gap to the optimum.
    fn chain(
        &self,
        demo: ArrayView2<f64>,
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> Result<(Vec<WarpSegment>, i32, f64)> {
        // before anything is read; the chain's own check then decides, within what the
        // features leave, whether the 2^C programme may run
        let limit = memory_limit(self.warper.memory_limit);
        let (features, programme, certified) = self.bytes(demo.dim(), templates, classes);
        if features + certified > limit {
            let bytes = features + programme;
            return Err(Error::WarpTooLarge { bytes, limit });
        }
        let transformed = (self.features == Features::Auto && self.shapes_agree(demo, templates))
            .then(|| {
                let largest = largest_abs(std::iter::once(demo).chain(templates.iter().copied()));
                let unit = Scaler::to_unit(largest);
                let (x, ys, kinds, unitless) =
                    invariant_scaled(demo, templates, &self.channels, unit);
                let changed = changed_columns(&self.channels, demo.ncols(), &kinds);
                // the costs of one channel's features are in the scaled input's units
                (x, ys, if unitless { 0 } else { -2 * unit.k() }, changed)
            });
        let (x, ys, k): (ArrayView2<f64>, Vec<ArrayView2<f64>>, i32) = match &transformed {
            Some((x, ys, k, _)) => (x.view(), ys.iter().map(|y| y.view()).collect(), *k),
            None => (demo, templates.to_vec(), 0),
        };
        let n_classes = classes.iter().max().map_or(0, |c| c + 1);
        let mut warper = self.warper.clone();
        warper.memory_limit = Some(limit - features);
        // the chain's refusal in the caller's terms: the features' bytes on both sides
        let with_features = |e| match e {
            Error::WarpUncertified { bytes, limit } => Error::WarpUncertified {
                bytes: bytes + features,
                limit: limit + features,
            },
            e => e,
        };
        // where the advance is automatic and the search exact, each template's own pace,
        // from where its changed channels move
        if let Some((_, _, _, changed)) = &transformed {
            warper.advances = own_advances(&warper, n_classes, templates, changed);
        }
        // one advance for every pass (the chain's, the refinement's)
        warper.max_advance = warper.advance(n_classes);
        let each = warper.advances_for(n_classes, ys.len());
        let fixed = self.fixes_resolution(n_classes) && !ys.is_empty();
        if !fixed {
            let (segs, k_chain, gap) = warper.chain(x, &ys, classes).map_err(with_features)?;
            return Ok((segs, k + k_chain, gap));
        }
        let checked = check(x, &ys, classes)?;
        let s0 = auto_stride(&ys);
        let asked = if warper.stride == 0 {
            s0
        } else {
            warper.stride
        };
        warper.stride = s0;
        let (mut segs, k_chain, gap) = warper
            .chain_checked(x, &ys, classes, checked)
            .map_err(with_features)?;
        if asked < s0 {
            let fine = Fine {
                x,
                ys: &ys,
                classes,
                s: asked,
                unit: Scaler::to_unit(checked.1), // the chain's scale, from the one check
                cancel: &warper.cancel,
                advance: each,
            };
            fine.refine(&mut segs, s0, warper.runner_up);
            warper.cancel.check()?;
        }
        Ok((segs, k + k_chain, gap))
    }

    /// The bytes [`WarpSegmenter::segment`] allocates for a demonstration of `dims`, from
    /// the shapes alone: the features (`8 (T + Σt_i) (d' + h)` with [`Features::Auto`], `d'`
    /// the [`max_columns`] of the channels, `h` 1 where that adds columns) and the chain's
    /// [`Warper::working_bytes`] (at the automatic stride where the resolution is fixed).
    pub fn working_bytes(
        &self,
        dims: (usize, usize),
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> u128 {
        let (features, programme, _) = self.bytes(dims, templates, classes);
        features + programme
    }

    /// [`WarpSegmenter::working_bytes`] with the chain's [`Warper::certified_bytes`]: the
    /// least limit a call is tried under (between the two, it is answered where the
    /// relaxation certifies its chain and refused with [`Error::WarpUncertified`] where not).
    pub fn certified_bytes(
        &self,
        dims: (usize, usize),
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> u128 {
        let (features, _, certified) = self.bytes(dims, templates, classes);
        features + certified
    }

    /// The features' bytes, and the chain's [`Warper::working_bytes`] and
    /// [`Warper::certified_bytes`] (at the automatic stride where the resolution is fixed).
    fn bytes(
        &self,
        dims: (usize, usize),
        templates: &[ArrayView2<f64>],
        classes: &[usize],
    ) -> (u128, u128, u128) {
        let rows = dims.0 as u128 + templates.iter().map(|y| y.nrows() as u128).sum::<u128>();
        let (features, dims) = match self.features {
            Features::Auto => {
                // the columns, and where the distance held is formed, each row's hold start
                let width = max_columns(dims.1, self.channels.len());
                let held = (width > dims.1) as usize;
                (8 * rows * (width + held) as u128, (dims.0, width))
            }
            Features::Raw => (0, dims),
        };
        let n_classes = classes.iter().max().map_or(0, |c| c + 1);
        let mut w = self.warper.clone();
        if self.fixes_resolution(n_classes) {
            w.stride = auto_stride(templates);
        }
        (
            features,
            w.working_bytes(dims, templates, classes),
            w.certified_bytes(dims, templates, classes),
        )
    }

    /// Whether the chain is the automatic stride's (the order not given, not `Repeat`, at
    /// most [`MAX_ONCE_CLASSES`] classes).
    pub fn fixes_resolution(&self, n_classes: usize) -> bool {
        self.warper.order.is_none()
            && self.fixed_resolution
            && self.warper.occurrence != Occurrence::Repeat
            && (1..=MAX_ONCE_CLASSES).contains(&n_classes)
    }

    /// Whether the features can be formed; otherwise the engine's checks name the problem.
    fn shapes_agree(&self, demo: ArrayView2<f64>, templates: &[ArrayView2<f64>]) -> bool {
        let d = demo.ncols();
        d > 0
            && demo.nrows() > 0
            && templates.iter().all(|y| y.ncols() == d && y.nrows() > 0)
            && self.channels.iter().all(|r| r.start < r.end && r.end <= d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::warp::block_mean;
    use crate::warp::DEFAULT_MAX_ADVANCE;
    use ndarray::{concatenate, Array2, Axis};

    fn ramp(from: [f64; 2], to: [f64; 2], n: usize) -> Array2<f64> {
        Array2::from_shape_fn((n, 2), |(i, c)| {
            from[c] + (to[c] - from[c]) * i as f64 / (n - 1) as f64
        })
    }

    #[test]
    fn templates_recorded_elsewhere_are_found() {
        // right then up, templates drawn 50 units away and at another speed
        let demo = concatenate(
            Axis(0),
            &[
                ramp([0.0, 0.0], [1.0, 0.0], 90).view(),
                ramp([1.0, 0.0], [1.0, 1.0], 60).view(),
            ],
        )
        .unwrap();
        let right = ramp([50.0, 50.0], [51.0, 50.0], 60);
        let up = ramp([50.0, 50.0], [50.0, 51.0], 80);
        let unused = ramp([50.0, 50.0], [49.0, 49.0], 70);
        let ts = [right.view(), up.view(), unused.view()];
        let segs = WarpSegmenter::default()
            .segment(demo.view(), &ts, &[0, 1, 2])
            .unwrap();
        let got: Vec<_> = segs.iter().map(|s| s.class).collect();
        assert_eq!(got, vec![0, 1]); // the unused template takes no samples
        assert!((segs[0].stop as i64 - 90).abs() <= 2, "{segs:?}");
        let raw = WarpSegmenter {
            features: Features::Raw,
            ..WarpSegmenter::default()
        };
        let raw_segs = raw.segment(demo.view(), &ts, &[0, 1, 2]).unwrap();
        assert_ne!(
            raw_segs.iter().map(|s| s.stop).collect::<Vec<_>>(),
            segs.iter().map(|s| s.stop).collect::<Vec<_>>()
        );
    }

    #[test]
    fn a_finer_stride_refines_each_boundary_within_one_automatic_block() {
        let wiggle = |mut a: Array2<f64>, k: f64| {
            for (i, mut r) in a.outer_iter_mut().enumerate() {
                r[0] += 0.01 * (i as f64 * k).sin();
            }
            a
        };
        let parts = [
            wiggle(ramp([0.0, 0.0], [1.0, 0.0], 300), 0.31),
            wiggle(ramp([1.0, 0.0], [1.0, 1.0], 250), 0.17),
            wiggle(ramp([1.0, 1.0], [0.0, 1.0], 280), 0.23),
        ];
        let views: Vec<_> = parts.iter().map(|p| p.view()).collect();
        let demo = concatenate(Axis(0), &views).unwrap();
        let ts = [
            ramp([0.0, 0.0], [1.0, 0.0], 256),
            ramp([1.0, 0.0], [1.0, 1.0], 270),
            ramp([1.0, 1.0], [0.0, 1.0], 260),
        ];
        let tv: Vec<_> = ts.iter().map(|t| t.view()).collect();
        let classes = [0, 1, 2];
        let at = |stride: usize| {
            let w = WarpSegmenter {
                warper: Warper {
                    stride,
                    occurrence: Occurrence::Subset,
                    ..Warper::default()
                },
                features: Features::Raw,
                ..WarpSegmenter::default()
            };
            w.segment(demo.view(), &tv, &classes).unwrap()
        };
        let s0 = auto_stride(&tv);
        assert_eq!(s0, 4);
        let auto = at(0);
        assert_eq!(
            auto.iter().map(|g| g.class).collect::<Vec<_>>(),
            vec![0, 1, 2]
        );
        for s in [s0, 5, 9, 30] {
            assert_eq!(at(s), auto, "stride {s}: a coarser stride changes nothing");
        }
        let cost = |class: usize, a: usize, b: usize, s: usize| {
            let y = block_mean(tv[class], s);
            best_single(
                block_mean(demo.slice(s![a..b, ..]), s).view(),
                &[y.view()],
                &Cancel::never(),
                &[DEFAULT_MAX_ADVANCE],
            )
        };
        for s in [1, 2, 3] {
            let fine = at(s);
            for k in 1..fine.len() {
                let (a, b, z) = (fine[k - 1].start, fine[k].start, auto[k].stop);
                assert!(b.abs_diff(auto[k].start) <= s0, "stride {s}: {fine:?}");
                assert_eq!((b - a) % s, 0);
                let here = cost(k - 1, a, b, s) + cost(k, b, z, s);
                let mut c = a + s;
                while c < z {
                    if c.abs_diff(auto[k].start) <= s0 {
                        let there = cost(k - 1, a, c, s) + cost(k, c, z, s);
                        assert!(
                            here <= there * (1.0 + 1e-12),
                            "stride {s}, boundary {k}: {c}"
                        );
                    }
                    c += s;
                }
            }
            let total: f64 = fine.iter().map(|g| g.cost).sum();
            let parts: f64 = fine.iter().map(|g| cost(g.class, g.start, g.stop, s)).sum();
            assert!((total - parts).abs() <= 1e-9 * parts.max(1.0));
        }
    }
}
