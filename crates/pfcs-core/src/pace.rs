//! How fast each template may be run through: its own advance, from where it moves.
//!
//! Why: a template recorded slower than its occurrence (a robot idling before a grasp)
//! must be allowed to skip frames, or it cannot be fitted (one demonstration per class on
//! the table-setting task: 85.2% with the classic advance of 2, 93.6% unbounded). Where it
//! moves, though, an unbounded advance lets a template be run through in a block or two:
//! a template of a sub-task that is not there then explains a joint between two that are
//! (handwriting with an unused template). So each template gets, on average, the classic
//! pattern's speed over its moving frames and any speed over its idle ones:
//! `J = 2 x frames / moving frames`, rounded, at least 2. Measured (docs/beyond.md, "Each
//! template at its own pace"): one demonstration per class 93.8%, all demonstrations
//! 98.3-99.0% on each recording; handwriting with templates on the word's paths 0.980
//! against 0.971 unbounded (seeds 11-20, which played no part in the choice).

// Its own floor above `warp` (it reads templates as `warp` blocks them); `warp_segmenter`
// and `warp_stream` ask it for the paces.

use std::ops::Range;

use ndarray::ArrayView2;

use crate::features::Kind;
use crate::scale::{largest_abs, Scaler};
use crate::warp::{auto_stride, block_mean_scaled, Warper, AUTO_ADVANCE};

/// A template frame moves where the change of its changed channels from the previous frame
/// is above this fraction of the template's largest such change.
pub const MOVING: f64 = 0.1;

/// Per template, the most frames it may advance per block of `stride` samples:
/// `max(2, round(2 x frames / moving frames))`, the frames (block means of `stride` rows)
/// moving by [`MOVING`] over the columns `changed` (the channels compared by their change:
/// positions; a gripper's level does not count). A template that never moves gets twice
/// its frames (any speed). Empty where `changed` is. Each template is compared at the
/// power of two that brings its largest `|value|` into `[1, 2)` (exact), so the same
/// advances for the inputs times any power of two, and no square overflows.
pub fn moving_advances(
    templates: &[ArrayView2<f64>],
    changed: &[Range<usize>],
    stride: usize,
) -> Vec<usize> {
    if changed.iter().all(|r| r.is_empty()) {
        return Vec::new();
    }
    templates
        .iter()
        .map(|y| {
            let unit = Scaler::to_unit(largest_abs(std::iter::once(*y)));
            let b = block_mean_scaled(*y, stride.max(1), unit);
            let step: Vec<f64> = (0..b.nrows())
                .map(|i| {
                    if i == 0 {
                        return 0.0;
                    }
                    changed
                        .iter()
                        .flat_map(|r| r.clone())
                        .map(|c| (b[[i, c]] - b[[i - 1, c]]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .collect();
            let top = step.iter().copied().fold(0.0, f64::max);
            let moving = step.iter().filter(|&&v| v > MOVING * top).count();
            let j = (2.0 * b.nrows() as f64 / moving.max(1) as f64).round_ties_even();
            (j as usize).max(2)
        })
        .collect()
}

/// The column ranges of the channels compared by their change (`channels` empty: one
/// channel of all `d` columns).
pub(crate) fn changed_columns(
    channels: &[Range<usize>],
    d: usize,
    kinds: &[Kind],
) -> Vec<Range<usize>> {
    let every = 0..d;
    let groups = if channels.is_empty() {
        std::slice::from_ref(&every)
    } else {
        channels
    };
    groups
        .iter()
        .zip(kinds)
        .filter(|(_, &k)| k == Kind::Change)
        .map(|(g, _)| g.clone())
        .collect()
}

/// The advances `warper` should run `templates` with where it leaves them to the search:
/// each template's own ([`moving_advances`] at the automatic stride) if the advance is
/// automatic and the search exact and none were given, else those given.
pub(crate) fn own_advances(
    warper: &Warper,
    n_classes: usize,
    templates: &[ArrayView2<f64>],
    changed: &[Range<usize>],
) -> Vec<usize> {
    let auto = warper.max_advance == AUTO_ADVANCE && warper.advance(n_classes) == usize::MAX;
    if !auto || !warper.advances.is_empty() {
        return warper.advances.clone();
    }
    moving_advances(templates, changed, auto_stride(templates))
}

#[cfg(test)]
#[allow(clippy::single_range_in_vec_init)] // column ranges of one channel
mod tests {
    use super::*;
    use ndarray::Array2;

    /// A path of `moving` samples along x, then `idle` samples at rest, in (x, gripper).
    fn idling(moving: usize, idle: usize) -> Array2<f64> {
        Array2::from_shape_fn((moving + idle, 2), |(i, c)| match c {
            0 => i.min(moving) as f64,
            _ => (i % 7) as f64, // a level channel that changes: not motion
        })
    }

    #[test]
    fn the_pace_is_twice_the_frames_over_the_moving_frames() {
        let ys = [
            idling(64, 0),
            idling(32, 32),
            idling(16, 48),
            Array2::zeros((64, 2)),
        ];
        let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
        // frame 0 has no change before it: 63 of 64 moving frames, then 32 and 16 of 64
        assert_eq!(moving_advances(&views, &[0..1], 1), vec![2, 4, 8, 128]);
        // in blocks of 4 rows the same fractions
        assert_eq!(moving_advances(&views, &[0..1], 4), vec![2, 4, 8, 32]);
        // only the changed channels count: the level channel alone moves everywhere
        assert_eq!(moving_advances(&views, &[1..2], 1)[1], 2);
        assert!(moving_advances(&views, &[], 1).is_empty());
        assert!(moving_advances(&views, &[0..0], 1).is_empty());
        // a change below MOVING of the largest is rest
        let mut y = idling(32, 32);
        for i in 32..64 {
            y[[i, 0]] = 32.0 + 0.09 * (i - 31) as f64;
        }
        assert_eq!(moving_advances(&[y.view()], &[0..1], 1), vec![4]);
        y[[40, 0]] += 0.5; // two frames more move (steps of 0.59 and 0.41): 34 of 64
        assert_eq!(moving_advances(&[y.view()], &[0..1], 1), vec![4]);
        y[[50, 0]] += 3.0; // and two more (3.09, 2.91), the largest now 3.09: the ramp's 1 moves
        assert_eq!(moving_advances(&[y.view()], &[0..1], 1), vec![4]);
    }
}
