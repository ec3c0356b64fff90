//! What the default warp compares: features that do not depend on where a sub-task was
//! performed, decided from the templates alone.
//!
//! Why: between recordings the objects a robot handles, and their places, move; handwriting
//! templates are drawn elsewhere on the page. Absolute positions then say more about *where*
//! a sub-task was recorded than *which* it is; their changes do not.
//!
//! The rule, per channel (a group of columns): a channel whose templates all start and end
//! in one state (a gripper, open before each grasp and after each release) keeps its
//! [`Kind::Level`]; any other (a position) is compared by its [`Kind::Change`] from one
//! sample to the next. "One state": the spread of the templates' first rows, the spread of
//! their last rows and the median distance of a template's last row to its first are each
//! at most [`SAME_STATE`] of the channel's median extent within a template (the norm of its
//! per-column range). On the table-setting templates the largest ratio is 0.0001 for the
//! log gripper aperture and 0.50 for the position; over the LASA handwriting shapes 0.53.
//! With fewer than two templates nothing can be compared and the channel is differenced.
//! With several channels each is then divided by its spread in the transformed templates,
//! so no weight is chosen. The demonstration being segmented enters no decision.

use std::ops::Range;

use ndarray::{s, Array2, ArrayView2};

use crate::error::{Error, Result};
use crate::scale::{largest_abs, scaled, Scaler};

/// A channel keeps its level when its templates start and end in one state to this
/// fraction of its extent within a template.
pub const SAME_STATE: f64 = 0.1;

/// How a channel is compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Its values as given (after scaling).
    Level,
    /// Its first differences, the first row zero.
    Change,
}

/// What the warp compares.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Features {
    /// Per channel the [`Kind`] the templates show (the default).
    #[default]
    Auto,
    /// The values as given.
    Raw,
}

impl Features {
    /// The names [`Features::from_name`] accepts.
    pub const NAMES: &'static [&'static str] = &["auto", "raw"];

    /// Parses "auto" or "raw" (any case).
    pub fn from_name(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "auto" => Ok(Features::Auto),
            "raw" => Ok(Features::Raw),
            _ => Err(Error::UnknownName {
                kind: "features",
                given: name.to_string(),
                valid: Self::NAMES,
            }),
        }
    }
}

impl std::str::FromStr for Features {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Features::from_name(s)
    }
}

/// Root mean square distance of the rows to their mean.
fn rms(rows: &[Vec<f64>]) -> f64 {
    let n = rows.len().max(1) as f64;
    let d = rows.first().map_or(0, |r| r.len());
    let mut total = 0.0;
    for c in 0..d {
        let mean = rows.iter().map(|r| r[c]).sum::<f64>() / n;
        total += rows
            .iter()
            .map(|r| (r[c] - mean) * (r[c] - mean))
            .sum::<f64>();
    }
    (total / n).sqrt()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The [`Kind`] of the channel in columns `cols`, from the templates alone.
pub fn kind(templates: &[ArrayView2<f64>], cols: Range<usize>) -> Kind {
    let ts: Vec<_> = templates.iter().filter(|y| y.nrows() > 0).collect();
    if ts.len() < 2 {
        return Kind::Change;
    }
    let row = |y: &ArrayView2<f64>, r: usize| y.slice(s![r, cols.clone()]).to_vec();
    let starts: Vec<Vec<f64>> = ts.iter().map(|y| row(y, 0)).collect();
    let ends: Vec<Vec<f64>> = ts.iter().map(|y| row(y, y.nrows() - 1)).collect();
    let extents = ts
        .iter()
        .map(|y| {
            let part = y.slice(s![.., cols.clone()]);
            part.columns()
                .into_iter()
                .map(|c| {
                    let (lo, hi) = c
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                            (lo.min(v), hi.max(v))
                        });
                    (hi - lo) * (hi - lo)
                })
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let returns = starts
        .iter()
        .zip(&ends)
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(p, q)| (q - p) * (q - p))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let same = rms(&starts).max(rms(&ends)).max(median(returns)) <= SAME_STATE * median(extents);
    if same {
        Kind::Level
    } else {
        Kind::Change
    }
}

/// First differences of the rows, the first row zero (NaN where `x_0` is not finite,
/// so a bad value's row stays bad).
pub fn changes(x: ArrayView2<f64>) -> Array2<f64> {
    let x = x.as_standard_layout();
    let (t, d) = x.dim();
    let xs = x.as_slice().expect("standard layout");
    let mut out = vec![0.0; t * d];
    if t > 0 {
        for (o, &v) in out[..d].iter_mut().zip(xs) {
            *o = first_change(v);
        }
        // row k minus row k-1, as one flat subtraction over the row-major data
        for (o, (&a, &b)) in out[d..]
            .iter_mut()
            .zip(xs[d..].iter().zip(&xs[..xs.len() - d]))
        {
            *o = a - b;
        }
    }
    Array2::from_shape_vec((t, d), out).expect("t x d values")
}

/// The change at row 0: zero, or NaN where the value is not finite (so the core's error
/// still names the row of a bad value).
#[inline(always)]
fn first_change(v: f64) -> f64 {
    if v.is_finite() {
        0.0
    } else {
        f64::NAN
    }
}

/// Row `k`, column `c` of the channel as compared, the values times `f`: the value, or its
/// change from row `k - 1` (row 0: zero, or NaN where the value is not finite).
#[inline(always)]
fn feature(x: &ArrayView2<f64>, k: usize, c: usize, change: bool, f: Scaler) -> f64 {
    let v = f.apply(x[[k, c]]);
    if !change {
        v
    } else if k == 0 {
        first_change(v)
    } else {
        v - f.apply(x[[k - 1, c]])
    }
}

/// Root mean square distance of the channel's pooled template rows (as compared) to their
/// mean; 1 where that is 0 or not finite (the data gives no unit to measure it in; the
/// inputs are then at the scale of `invariant_scaled`, so that 1 is a fixed power of two
/// times the largest input value, whatever the input's units).
pub(crate) fn spread(templates: &[ArrayView2<f64>], cols: &Range<usize>, change: bool) -> f64 {
    let n: usize = templates.iter().map(|y| y.nrows()).sum();
    if n == 0 {
        return 1.0;
    }
    let mut total = 0.0;
    for c in cols.clone() {
        let sum = |y: &ArrayView2<f64>, f: &dyn Fn(f64) -> f64| {
            (0..y.nrows())
                .map(|k| f(feature(y, k, c, change, Scaler::new(0))))
                .sum::<f64>()
        };
        let mean = templates.iter().map(|y| sum(y, &|v| v)).sum::<f64>() / n as f64;
        total += templates
            .iter()
            .map(|y| sum(y, &|v| (v - mean) * (v - mean)))
            .sum::<f64>();
    }
    let s = (total / n as f64).sqrt();
    if s > 0.0 && s.is_finite() {
        s
    } else {
        1.0
    }
}

/// The demonstration and templates as [`kind`] decides, channel by channel (`groups`: the
/// column ranges of the channels; empty means one channel of every column). With several
/// channels each is divided by its spread in the transformed templates (a channel whose
/// templates have none, by the power of two of the inputs' largest `|value|`), so the
/// result does not depend on the units. Returns the transformed demonstration, templates
/// and each channel's kind.
pub fn invariant(
    demo: ArrayView2<f64>,
    templates: &[ArrayView2<f64>],
    groups: &[Range<usize>],
) -> (Array2<f64>, Vec<Array2<f64>>, Vec<Kind>) {
    let largest = largest_abs(std::iter::once(demo).chain(templates.iter().copied()));
    let unit = Scaler::to_unit(largest);
    let (mut x, mut ys, kinds, unitless) = invariant_scaled(demo, templates, groups, unit);
    if !unitless {
        // one channel: back to the input's units (exact, as the scaling was)
        let back = Scaler::new(-unit.k());
        x.mapv_inplace(|v| back.apply(v));
        ys.iter_mut()
            .for_each(|y| y.mapv_inplace(|v| back.apply(v)));
    }
    (x, ys, kinds)
}

/// [`invariant`] of the inputs times `unit` (a power of two): each value is scaled before
/// anything is formed from it, so that a difference of values near `f64::MAX` cannot
/// overflow and no subnormal loses bits. The last value tells whether the result is
/// unitless (several channels, each divided by its spread) rather than in the scaled
/// input's units.
pub(crate) fn invariant_scaled(
    demo: ArrayView2<f64>,
    templates: &[ArrayView2<f64>],
    groups: &[Range<usize>],
    unit: Scaler,
) -> (Array2<f64>, Vec<Array2<f64>>, Vec<Kind>, bool) {
    let every = 0..demo.ncols();
    let groups = if groups.is_empty() {
        std::slice::from_ref(&every)
    } else {
        groups
    };
    // The templates are small: scaled copies. The demonstration is scaled value by value.
    let owned: Vec<Array2<f64>> = templates.iter().map(|y| scaled(*y, unit.k())).collect();
    let templates: Vec<ArrayView2<f64>> = owned.iter().map(|y| y.view()).collect();
    let kinds: Vec<Kind> = groups.iter().map(|g| kind(&templates, g.clone())).collect();
    let several = groups.len() > 1;
    // per output column: the input column, whether it is a change, and its scale
    let mut plan = Vec::new();
    for (g, &k) in groups.iter().zip(&kinds) {
        let change = k == Kind::Change;
        let scale = if several {
            spread(&templates, g, change)
        } else {
            1.0
        };
        plan.extend(g.clone().map(|c| (c, change, scale)));
    }
    // one pass over each input, writing the output row by row
    let transform = |x: &ArrayView2<f64>, f: Scaler| {
        let mut out = Vec::with_capacity(x.nrows() * plan.len());
        for k in 0..x.nrows() {
            out.extend(plan.iter().map(|&(c, change, scale)| {
                let v = feature(x, k, c, change, f);
                if several {
                    v / scale
                } else {
                    v
                }
            }));
        }
        Array2::from_shape_vec((x.nrows(), plan.len()), out).expect("rows x columns")
    };
    let ys = templates
        .iter()
        .map(|y| transform(y, Scaler::new(0)))
        .collect();
    (transform(&demo, unit), ys, kinds, several)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn a_gripper_keeps_its_level_and_a_position_changes() {
        let grip = |w: f64| array![[0.05], [w], [w], [0.05]];
        let g = [grip(0.001), grip(0.002), grip(0.0015)];
        let gv: Vec<_> = g.iter().map(|y| y.view()).collect();
        assert_eq!(kind(&gv, 0..1), Kind::Level);
        let p = [
            array![[0.0, 0.0], [1.0, 0.0]],
            array![[2.0, 1.0], [2.0, 3.0]],
        ];
        let pv: Vec<_> = p.iter().map(|y| y.view()).collect();
        assert_eq!(kind(&pv, 0..2), Kind::Change);
        assert_eq!(kind(&gv[..1], 0..1), Kind::Change); // one template: nothing to compare
    }

    #[test]
    fn changes_keep_the_length_and_the_bad_rows() {
        let x = array![[1.0, 2.0], [4.0, 2.0], [f64::NAN, 0.0]];
        let c = changes(x.view());
        assert_eq!(c.row(0).to_vec(), vec![0.0, 0.0]);
        assert_eq!(c.row(1).to_vec(), vec![3.0, 0.0]);
        assert!(c[[2, 0]].is_nan());
        let bad = array![[f64::INFINITY]];
        assert!(changes(bad.view())[[0, 0]].is_nan());
    }

    #[test]
    fn invariant_is_translation_free_and_scales_channels() {
        let demo = array![[0.0, 0.05], [1.0, 0.001], [3.0, 0.05]];
        let t1 = array![[5.0, 0.05], [6.0, 0.001], [6.5, 0.05]];
        let t2 = array![[-2.0, 0.05], [-1.0, 0.002], [0.0, 0.05]];
        let ts = [t1.view(), t2.view()];
        let (x, ys, kinds) = invariant(demo.view(), &ts, &[0..1, 1..2]);
        assert_eq!(kinds, vec![Kind::Change, Kind::Level]);
        let moved = &t1 + &array![[100.0, 0.0]];
        let (_, ys2, _) = invariant(demo.view(), &[moved.view(), t2.view()], &[0..1, 1..2]);
        assert_eq!(ys[0], ys2[0]); // where a template was recorded does not matter
        assert_eq!(x.ncols(), 2);
        assert_eq!(Features::from_name("RAW").unwrap(), Features::Raw);
        assert!(Features::from_name("velocity").is_err());
    }
}
