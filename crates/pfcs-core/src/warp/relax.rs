//! "Each class once / at most once" with the order unknown and too many classes for the
//! `2^C` programme: Lagrangian relaxation of the repeat chain, repaired by the known-order
//! programme.
//!
//! The constraint "class `c` occurs `n_c = 1` times" (`Once`) or "`n_c <= 1`" (`Subset`) is
//! moved into the objective with a price `p_c` per entry of class `c`: the least
//! `cost + sum_c p_c (n_c - 1)` over *unconstrained* (repeat) chains is one linear pass and
//! a lower bound of the constrained optimum for any prices (`p_c >= 0` for `Subset`).
//! Each round
//! 1. runs the priced repeat chain (one pass, `T x sum(t)` cells, like `Repeat`);
//! 2. keeps the chain if it is feasible, else repairs it: the classes are put in the order
//!    the relaxed chain visits them (a class seen twice at its longest segment; a class not
//!    seen, where its templates fit best, just before that segment) and the known-order
//!    programme (exact for that order, linear in `C`) gives the best feasible chain along
//!    it (with `Subset` it may skip any class of the order);
//! 3. moves the prices by a subgradient step (`n_c - 1`, Polyak's step size towards the
//!    best feasible cost, halved when the bound stops rising).
//!
//! It stops when the best feasible chain meets the bound (it is then optimal) or is within
//! [`GAP_TOLERANCE`] of it, when the relaxed chain is feasible with nothing left to move,
//! after [`ROUNDS`] rounds without a better feasible chain, or after [`MOST_ROUNDS`] in
//! all; with
//! `Once` a chain still above the bound is then improved by swapping neighbours in its
//! order (each swap one known-order pass, at most `3 C`). Where
//! templates match their sub-tasks the unpriced repeat chain is already feasible and
//! meets the bound: one pass, the cost of `Repeat`.
//!
//! Why not a beam over subsets (keep the best `B` chain states per sample): every state
//! carries a copy of the template rows of the classes it has not used, so a beam of
//! `B ~ 2C` states costs `~B x C/2` template rows per sample against `C` for the repeat
//! chain, 25-50x its time at 24 classes; the relaxation costs one or two repeat passes per
//! round and needs no width to tune. Its gap to the exact programme is measured by
//! `benches/warp_gap.py` (the figures are in its docstring).

use ndarray::ArrayView2;

use super::chain::{Chain, Occurrence, Segments};
use crate::cancel::Cancel;

/// Rounds of pricing and repair [`Search::best`] goes on for without a better feasible
/// chain: the search ends this long after its last improvement, so a chain still being
/// improved is not cut off at a fixed count (the rounds that found a better chain came as
/// late as round 64 of 20 table-setting sub-tasks), and one that stopped improving costs
/// this many rounds more.
pub(super) const ROUNDS: usize = 40;

/// Most rounds of [`Search::best`] in all, so a search that keeps finding slightly better
/// chains still ends: twice [`ROUNDS`], so a search that fits nothing (every round a
/// little better, none close) costs at most twice a fixed count. Chosen with the late
/// improvement above in view (round 64 < 80); ten times cost 3-4x on 50 random templates.
pub(super) const MOST_ROUNDS: usize = 2 * ROUNDS;

/// [`Search::best`] ends once its chain is within this [`gap`] of the lower bound, i.e.
/// costs at most 1% more than the optimum. Why: the objective itself does not separate
/// chains that finely (where the default's chain was wrong on handwriting words, it cost
/// 0.3-3.5% less than the true order's), while the rounds that close the last 1% of a gap
/// were most of the search's time (on 24-shape words, 40-80 rounds against 2-18). Chosen
/// on traces of those words and the 20-sub-task `chained` case, whose chains it keeps.
pub(super) const GAP_TOLERANCE: f64 = 0.01;

/// The rounds [`Search::certified`] may take before the exact `2^C` programme for `n_classes`
/// classes: a round costs about two passes over the templates' rows (the priced repeat
/// chain and its repair in a known order), the exact programme `2^(C-1)` of them, so these
/// rounds take at most a quarter of its work (none below 4 classes, at most [`ROUNDS`]).
/// Only the time depends on it: a certified chain is the programme's.
pub(super) fn rounds_before_exact(n_classes: usize) -> usize {
    ((1usize << n_classes.saturating_sub(1).min(16)) / 8).min(ROUNDS)
}

/// The rounds [`Search::certified`] may take where the exact programme does not fit in
/// memory (the call is refused if none certifies): the programme's whole work (as in
/// [`rounds_before_exact`]), at most [`ROUNDS`], so a refusal never takes longer than the
/// programme would have.
pub(super) fn rounds_instead_of_exact(n_classes: usize) -> usize {
    ((1usize << n_classes.saturating_sub(1).min(16)) / 2).min(ROUNDS)
}

/// How far a chain of `cost` may be from the optimum, given a lower `bound` on it: `(cost -
/// bound) / cost`, 0 where it meets the bound (to the relative `1e-9` of a certificate, or
/// where both are 0), 1 where nothing is known (no bound, or one below 0).
pub(super) fn gap(cost: f64, bound: f64) -> f64 {
    if cost - bound <= 1e-9 * cost.abs() {
        0.0
    } else if bound > 0.0 {
        ((cost - bound) / cost).min(1.0)
    } else {
        1.0
    }
}

/// Most sweeps of neighbour swaps after the rounds (`Once`), in passes per class.
const SWAP_PASSES: usize = 3;

/// One search for a chain with every class once (`Once`) or at most once (`Subset`): the
/// demonstration's blocks, the templates with their classes, and each template's advance.
pub(super) struct Search<'a> {
    pub(super) occurrence: Occurrence,
    pub(super) x: ArrayView2<'a, f64>,
    pub(super) ys: &'a [ArrayView2<'a, f64>],
    pub(super) classes: &'a [usize],
    pub(super) n_classes: usize,
    pub(super) cancel: &'a Cancel,
    pub(super) advance: &'a [usize],
}

impl Search<'_> {
    /// The best chain found and its [`gap`] to the relaxation's lower bound; `None` if no
    /// chain fits.
    pub(super) fn best(&self) -> Option<(Segments, f64)> {
        let Rounds {
            mut best, bound, ..
        } = self.rounds(MOST_ROUNDS, ROUNDS, GAP_TOLERANCE);
        if self.occurrence == Occurrence::Once {
            if let Some(found) = best.take() {
                best = Some(self.swap_search(found, bound));
            }
        }
        best.map(|(cost, s)| (s, gap(cost, bound)))
    }

    /// The chain [`Search::best`] finds within `max_rounds` rounds where it meets the lower
    /// bound, i.e. is the optimum of the exact `2^C` programme (to a relative `1e-9`):
    /// `None` where no round certifies its chain (or the search was cancelled).
    ///
    /// Why: where templates match their sub-tasks the first round (the unpriced repeat
    /// chain) is already feasible and meets the bound, so one pass over `C` template rows
    /// stands in for the `2^(C-1) C` rows of the exact programme; where it is not, the
    /// caller runs that.
    pub(super) fn certified(&self, max_rounds: usize) -> Option<Segments> {
        match self.rounds(max_rounds, max_rounds, 0.0) {
            Rounds {
                best: Some((_, segs)),
                optimal: true,
                ..
            } => Some(segs),
            _ => None,
        }
    }

    /// Up to `max_rounds` rounds of pricing and repair, ending after `patience` rounds in a
    /// row without a better feasible chain, or once the best chain's [`gap`] is at most
    /// `tolerance` (0: only where it meets the bound, [`Rounds::optimal`]).
    fn rounds(&self, max_rounds: usize, patience: usize, tolerance: f64) -> Rounds {
        let Search {
            occurrence,
            x,
            ys,
            classes,
            n_classes,
            cancel,
            advance,
        } = *self;
        let subset = occurrence == Occurrence::Subset;
        let mut price = vec![0.0; n_classes];
        let mut best: Option<(f64, Segments)> = None;
        let mut repaired = std::collections::HashSet::new();
        let (mut bound, mut theta, mut stall) = (f64::NEG_INFINITY, 1.0, 0);
        let (mut since_better, mut run, mut last_better) = (0, 0, 0);
        for _ in 0..max_rounds {
            if since_better >= patience {
                break;
            }
            if cancel.is_cancelled() {
                return Rounds {
                    best: None,
                    bound,
                    optimal: false,
                    run,
                    last_better,
                };
            }
            run += 1;
            let Some(relaxed) = Chain::priced(ys, classes, &price)
                .polling(cancel)
                .advancing_each(advance)
                .run(x)
            else {
                break; // not even a free chain fits: neither does a constrained one
            };
            let mut count = vec![0usize; n_classes];
            for &(j, ..) in &relaxed {
                count[classes[j]] += 1;
            }
            let cost = chain_cost(&relaxed);
            let lower = cost
                + price
                    .iter()
                    .zip(&count)
                    .map(|(p, &n)| p * (n as f64 - 1.0))
                    .sum::<f64>();
            if lower > bound {
                (bound, stall) = (lower, 0);
            } else {
                stall += 1;
                if stall >= 2 {
                    (theta, stall) = (theta / 2.0, 0);
                }
            }
            let feasible = count.iter().all(|&n| n == 1 || (subset && n == 0));
            let candidate = if feasible {
                Some(relaxed.clone())
            } else {
                // an order repaired in an earlier round gives the chain it gave then
                let order = self.order_of(&relaxed);
                if repaired.insert(order.clone()) {
                    Chain::ordered(occurrence, ys, classes, &order)
                        .polling(cancel)
                        .advancing_each(advance)
                        .run(x)
                } else {
                    None
                }
            };
            since_better += 1;
            if let Some(c) = candidate {
                let u = chain_cost(&c);
                if best.as_ref().is_none_or(|(b, _)| u < *b) {
                    (best, since_better, last_better) = (Some((u, c)), 0, run);
                }
            }
            let upper = best.as_ref().map_or(f64::INFINITY, |(b, _)| *b);
            let optimal = upper - bound <= 1e-9 * upper.abs();
            if optimal || gap(upper, bound) <= tolerance {
                // the feasible chain meets the lower bound (optimal), or is close enough
                return Rounds {
                    best,
                    bound,
                    optimal,
                    run,
                    last_better,
                };
            }
            // Subgradient n_c - 1, projected onto p_c >= 0 for Subset.
            let grad: Vec<f64> = count
                .iter()
                .zip(&price)
                .map(|(&n, &p)| {
                    let g = n as f64 - 1.0;
                    if subset && p <= 0.0 && g < 0.0 {
                        0.0
                    } else {
                        g
                    }
                })
                .collect();
            let norm: f64 = grad.iter().map(|g| g * g).sum();
            if norm == 0.0 {
                break;
            }
            // Polyak's step towards the best feasible cost (the relaxed cost's scale until one
            // is known).
            let target = if upper.is_finite() {
                upper
            } else {
                lower + cost.abs().max(1e-300)
            };
            let step = theta * (target - lower).max(0.0) / norm;
            if step <= 0.0 {
                break;
            }
            for (p, g) in price.iter_mut().zip(&grad) {
                *p += step * g;
                if subset {
                    *p = p.max(0.0);
                }
            }
        }
        Rounds {
            best,
            bound,
            optimal: false,
            run,
            last_better,
        }
    }

    /// A local search on the best `Once` chain's order (its cost and segments) while it
    /// is above the bound: swaps of neighbours, each tried by the known-order programme
    /// (one linear pass), a better chain kept; at most [`SWAP_PASSES`] `x C` passes.
    fn swap_search(&self, (mut upper, mut segs): (f64, Segments), bound: f64) -> (f64, Segments) {
        let Search {
            x,
            ys,
            classes,
            cancel,
            advance,
            ..
        } = *self;
        let mut order: Vec<usize> = segs.iter().map(|s| classes[s.0]).collect();
        let optimal = |u: f64| u - bound <= 1e-9 * u.abs();
        let mut passes = SWAP_PASSES * order.len();
        let mut improved = true;
        while improved && passes > 0 && !optimal(upper) && !cancel.is_cancelled() {
            improved = false;
            for i in 0..order.len().saturating_sub(1) {
                if passes == 0 || optimal(upper) {
                    break;
                }
                passes -= 1;
                order.swap(i, i + 1);
                let chain = Chain::ordered(Occurrence::Once, ys, classes, &order)
                    .polling(cancel)
                    .advancing_each(advance);
                match chain.run(x) {
                    Some(c) if chain_cost(&c) < upper * (1.0 - 1e-12) => {
                        (upper, segs, improved) = (chain_cost(&c), c, true);
                    }
                    _ => order.swap(i, i + 1),
                }
            }
        }
        (upper, segs)
    }

    /// The order a relaxed chain suggests: classes by the position of their longest
    /// segment; a class it does not use just before the segment its templates fit best
    /// (least extra cost over the segment's own). With `Subset` the known-order programme
    /// may skip any.
    fn order_of(&self, relaxed: &Segments) -> Vec<usize> {
        let Search {
            x,
            ys,
            classes,
            n_classes,
            cancel,
            advance,
            ..
        } = *self;
        // (position key, tie-break, class)
        let mut keys: Vec<(f64, f64, usize)> = Vec::with_capacity(n_classes);
        let mut longest = vec![None::<(usize, usize)>; n_classes]; // (length, position)
        for (i, &(j, a, b, _)) in relaxed.iter().enumerate() {
            let c = classes[j];
            if longest[c].is_none_or(|(len, _)| b - a > len) {
                longest[c] = Some((b - a, i));
            }
        }
        for (c, seen) in longest.iter().enumerate() {
            if let Some((_, i)) = *seen {
                keys.push((i as f64, 0.0, c));
                continue;
            }
            let (mine, paces): (Vec<ArrayView2<f64>>, Vec<usize>) = (0..ys.len())
                .filter(|&j| classes[j] == c)
                .map(|j| (ys[j], advance[j]))
                .unzip();
            let chain = Chain::single(&mine).polling(cancel).advancing_each(&paces);
            let (mut at, mut extra) = (0, f64::INFINITY);
            for (i, &(_, a, b, cost)) in relaxed.iter().enumerate() {
                let e = chain.cost(x.slice(ndarray::s![a..b, ..])) - cost;
                if e < extra {
                    (at, extra) = (i, e);
                }
            }
            keys.push((at as f64 - 0.5, extra, c));
        }
        keys.sort_by(|p, q| {
            p.0.total_cmp(&q.0)
                .then(p.1.total_cmp(&q.1))
                .then(p.2.cmp(&q.2))
        });
        keys.into_iter().map(|k| k.2).collect()
    }
}

/// What [`Search::rounds`] found: the best feasible chain (its cost and segments), the best
/// lower bound, whether the chain meets it, the rounds run and the last (counted from 1)
/// that found a better chain (0 for none; these two for the tests of the stopping rule).
struct Rounds {
    best: Option<(f64, Segments)>,
    bound: f64,
    optimal: bool,
    #[cfg_attr(not(test), allow(dead_code))]
    run: usize,
    #[cfg_attr(not(test), allow(dead_code))]
    last_better: usize,
}

fn chain_cost(segs: &Segments) -> f64 {
    segs.iter().map(|s| s.3).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::warp::tests::{library_case, walk};
    use ndarray::Array2;

    /// The search over `demo` by `ys` (class `j` each) at the advances `each`.
    fn search<'a>(
        occurrence: Occurrence,
        demo: &'a Array2<f64>,
        ys: &'a [ArrayView2<'a, f64>],
        classes: &'a [usize],
        cancel: &'a Cancel,
        each: &'a [usize],
    ) -> Search<'a> {
        Search {
            occurrence,
            x: demo.view(),
            ys,
            classes,
            n_classes: classes.len(),
            cancel,
            advance: each,
        }
    }

    #[test]
    fn a_certified_chain_is_the_exact_programmes() {
        let cancel = Cancel::never();
        let (mut certified_some, mut tried) = (0, 0);
        for seed in 0..40u64 {
            let (demo, ys) = library_case(seed);
            let c = ys.len();
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let classes: Vec<usize> = (0..c).collect();
            // per-template paces, the classic pattern and any speed among them
            let each: Vec<usize> = (0..c).map(|j| [2, 3, usize::MAX][j % 3]).collect();
            for occ in [Occurrence::Once, Occurrence::Subset] {
                tried += 1;
                let want = Chain::of(occ, &views, &classes, c)
                    .advancing_each(&each)
                    .run(demo.view())
                    .unwrap();
                let found = search(occ, &demo, &views, &classes, &cancel, &each);
                let Some(got) = found.certified(ROUNDS) else {
                    continue;
                };
                certified_some += 1;
                let shape =
                    |s: &Segments| s.iter().map(|&(j, a, b, _)| (j, a, b)).collect::<Vec<_>>();
                assert_eq!(shape(&got), shape(&want), "{occ:?} seed {seed}");
                for (g, w) in got.iter().zip(&want) {
                    assert!(
                        (g.3 - w.3).abs() <= 1e-9 * w.3.abs().max(1e-300),
                        "{occ:?} seed {seed}"
                    );
                }
            }
        }
        // the property is checked where the relaxation certifies, which must be often
        assert!(
            certified_some * 2 >= tried,
            "{certified_some} of {tried} certified"
        );
    }

    #[test]
    fn no_round_certifies_nothing_and_the_budget_grows_with_the_programme() {
        let demo = walk(1, 60, 2);
        let ys: Vec<Array2<f64>> = (0..3)
            .map(|j| demo.slice(ndarray::s![20 * j..20 * j + 20, ..]).to_owned())
            .collect();
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        let cancel = Cancel::never();
        let found = search(
            Occurrence::Subset,
            &demo,
            &views,
            &[0, 1, 2],
            &cancel,
            &[2, 2, 2],
        );
        assert!(found.certified(0).is_none());
        let got = found.certified(1).unwrap();
        assert_eq!(
            got.iter().map(|s| (s.0, s.1, s.2)).collect::<Vec<_>>(),
            vec![(0, 0, 20), (1, 20, 40), (2, 40, 60)]
        );
        let budget: Vec<usize> = (1..=13).map(rounds_before_exact).collect();
        assert_eq!(budget, vec![0, 0, 0, 1, 2, 4, 8, 16, 32, 40, 40, 40, 40]);
        // where the programme does not fit: its whole work, four times the quarter
        let instead: Vec<usize> = (1..=13).map(rounds_instead_of_exact).collect();
        assert_eq!(instead, vec![0, 1, 2, 4, 8, 16, 32, 40, 40, 40, 40, 40, 40]);
    }

    /// `c` random-walk pieces performed in order, each with noise of 0.8 its step, and
    /// their clean versions plus three walks that occur nowhere as the templates: a case
    /// the relaxation does not close at once.
    fn noisy_library(seed: u64, c: usize) -> (Array2<f64>, Vec<Array2<f64>>) {
        let pieces: Vec<Array2<f64>> = (0..c)
            .map(|j| walk(100 * seed + j as u64, 12 + (j % 4) * 3, 2))
            .collect();
        let noisy: Vec<Array2<f64>> = pieces
            .iter()
            .enumerate()
            .map(|(j, p)| p + &(walk(7000 + 31 * seed + j as u64, p.nrows(), 2) * 0.8))
            .collect();
        let views: Vec<_> = noisy.iter().map(|p| p.view()).collect();
        let demo = ndarray::concatenate(ndarray::Axis(0), &views).unwrap();
        let mut ys = pieces;
        ys.extend((0..3).map(|u| walk(9000 + 13 * seed + u, 14, 2)));
        (demo, ys)
    }

    /// `f` on the `Once` and the `Subset` search of each of 30 [`noisy_library`] cases
    /// (10-14 performed pieces, seeds 0-29).
    fn noisy_searches(mut f: impl FnMut(Occurrence, u64, &Search)) {
        let cancel = Cancel::never();
        for seed in 0..30u64 {
            let (demo, ys) = noisy_library(seed, 10 + (seed % 5) as usize);
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let classes: Vec<usize> = (0..views.len()).collect();
            let each = vec![2; views.len()];
            for occ in [Occurrence::Once, Occurrence::Subset] {
                f(
                    occ,
                    seed,
                    &search(occ, &demo, &views, &classes, &cancel, &each),
                );
            }
        }
    }

    #[test]
    fn the_search_goes_on_while_it_finds_better_chains() {
        let (mut later, mut open) = (0, 0);
        noisy_searches(|occ, seed, s| {
            let full = s.rounds(MOST_ROUNDS, ROUNDS, 0.0);
            let fixed = s.rounds(ROUNDS, ROUNDS, 0.0);
            let cost = |r: &Rounds| r.best.as_ref().unwrap().0;
            // the same rounds first, so never worse than a fixed budget
            assert!(cost(&full) <= cost(&fixed), "{occ:?} seed {seed}");
            // it ends `ROUNDS` after its last better chain (or earlier: optimal, no step)
            assert!(full.run <= (full.last_better + ROUNDS).min(MOST_ROUNDS));
            if !full.optimal {
                open += 1;
                let end = (full.last_better + ROUNDS).min(MOST_ROUNDS);
                assert_eq!(full.run, end, "{occ:?} seed {seed}");
            }
            later += (cost(&full) < cost(&fixed)) as usize;
        });
        // some searches find their best chain after round ROUNDS, and some stay open
        assert!(later > 0 && open > later, "{later} later, {open} open");
    }

    #[test]
    fn the_search_ends_once_its_chain_is_within_the_tolerance_of_its_bound() {
        let mut sooner = 0;
        noisy_searches(|occ, seed, s| {
            let full = s.rounds(MOST_ROUNDS, ROUNDS, 0.0);
            let near = s.rounds(MOST_ROUNDS, ROUNDS, GAP_TOLERANCE);
            let cost = |r: &Rounds| r.best.as_ref().unwrap().0;
            // the same rounds, cut short: never longer, never cheaper
            assert!(
                near.run <= full.run && cost(&near) >= cost(&full),
                "{occ:?} {seed}"
            );
            if near.run < full.run {
                // it stopped at the tolerance: within 1% of the bound, and so of the
                // full search's chain (the bound is below the optimum)
                sooner += 1;
                assert!(
                    gap(cost(&near), near.bound) <= GAP_TOLERANCE,
                    "{occ:?} {seed}"
                );
                assert!(cost(&near) <= cost(&full) / (1.0 - GAP_TOLERANCE));
                assert!(near.run < (near.last_better + ROUNDS).min(MOST_ROUNDS));
            } else {
                assert_eq!(cost(&near), cost(&full));
            }
        });
        assert!(sooner > 0, "no search ended at the tolerance");
    }
}
