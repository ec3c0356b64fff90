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
//! Where a level channel leaves its rest within the templates (a gripper holding an
//! object), each changed channel gains its distance from where it was when that began
//! (how far the object has been carried; changes alone do not say how far).
//! With several channels each is then divided by its spread in the transformed templates,
//! so no weight is chosen. The demonstration being segmented enters no decision.

use std::ops::Range;

use ndarray::{s, Array2, ArrayView2};

use crate::buffer::unwritten;
use crate::columns::fold_columns;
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
    let ranges: Vec<Vec<f64>> = templates.iter().map(ranges).collect();
    kind_of(templates, &ranges, cols)
}

/// [`kind`] with each template's column [`ranges`] already known.
fn kind_of(templates: &[ArrayView2<f64>], ranges: &[Vec<f64>], cols: Range<usize>) -> Kind {
    let ts: Vec<_> = templates
        .iter()
        .zip(ranges)
        .filter(|(y, _)| y.nrows() > 0)
        .collect();
    if ts.len() < 2 {
        return Kind::Change;
    }
    let row = |y: &ArrayView2<f64>, r: usize| y.slice(s![r, cols.clone()]).to_vec();
    let starts: Vec<Vec<f64>> = ts.iter().map(|(y, _)| row(y, 0)).collect();
    let ends: Vec<Vec<f64>> = ts.iter().map(|(y, _)| row(y, y.nrows() - 1)).collect();
    let extents = ts.iter().map(|(_, r)| extent(r, &cols)).collect();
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
    let mut out = unwritten(t * d);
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

/// Per column of the pooled rows of `templates` (row-major, `width` columns) the sum of
/// squared distances to the column's mean, and the number of rows: what [`spread`] needs,
/// from two passes over the rows (per column in row order, then template by template).
fn sums_of_squares(templates: &[Array2<f64>], width: usize) -> (Vec<f64>, usize) {
    let n: usize = templates.iter().map(|y| y.nrows()).sum();
    fn per_template(
        templates: &[Array2<f64>],
        width: usize,
        f: impl Fn(usize, f64) -> f64,
    ) -> Vec<Vec<f64>> {
        templates
            .iter()
            .map(|y| {
                // each column's sum in row order
                let mut acc = vec![0.0; width];
                fold_columns(
                    y.as_slice().expect("standard layout"),
                    &mut acc,
                    |c, a, v| a + f(c, v),
                );
                acc
            })
            .collect()
    }
    let across = |acc: &[Vec<f64>], c: usize| acc.iter().map(|a| a[c]).sum::<f64>();
    let sums = per_template(templates, width, |_, v| v);
    let mean: Vec<f64> = (0..width).map(|c| across(&sums, c) / n as f64).collect();
    let squares = per_template(templates, width, |c, v| (v - mean[c]) * (v - mean[c]));
    ((0..width).map(|c| across(&squares, c)).collect(), n)
}

/// Root mean square distance of the pooled template rows of `columns` (column `c` times
/// `factor[c]`) to their mean, from [`sums_of_squares`]; 1 where that is 0 or not finite
/// (the data gives no unit to measure it in; the inputs are then at the scale of
/// `invariant_scaled`, so that 1 is a fixed power of two times the largest input value,
/// whatever the input's units).
fn spread((squares, n): &(Vec<f64>, usize), columns: Range<usize>, factor: &[f64]) -> f64 {
    if *n == 0 {
        return 1.0;
    }
    let mut total = 0.0;
    for c in columns {
        let f = factor[c];
        total += squares[c] * (f * f);
    }
    let s = (total / *n as f64).sqrt();
    if s > 0.0 && s.is_finite() {
        s
    } else {
        1.0
    }
}

/// Where a [`Kind::Level`] channel rests (the mean of the templates' first and last rows)
/// and how far from it counts as away: [`SAME_STATE`] of its median extent within a
/// template, the tolerance that made it one state. A gripper is away from rest while it
/// holds an object.
#[derive(Clone, Debug)]
struct Rest {
    cols: Range<usize>,
    at: Vec<f64>,
    tolerance: f64,
}

impl Rest {
    fn of(templates: &[ArrayView2<f64>], ranges: &[Vec<f64>], cols: Range<usize>) -> Self {
        let ends: Vec<Vec<f64>> = templates
            .iter()
            .filter(|y| y.nrows() > 0)
            .flat_map(|y| [0, y.nrows() - 1].map(|r| y.slice(s![r, cols.clone()]).to_vec()))
            .collect();
        let n = ends.len().max(1) as f64;
        let at = (0..cols.len())
            .map(|c| ends.iter().map(|r| r[c]).sum::<f64>() / n)
            .collect();
        Rest {
            tolerance: SAME_STATE * median(ranges.iter().map(|r| extent(r, &cols)).collect()),
            cols,
            at,
        }
    }

    /// Whether a row (its values already scaled) is away from rest.
    #[inline(always)]
    fn away(&self, row: &[f64]) -> bool {
        let d2: f64 = row[self.cols.clone()]
            .iter()
            .zip(&self.at)
            .map(|(v, a)| (v - a) * (v - a))
            .sum();
        d2 > self.tolerance * self.tolerance
    }

    /// [`Rest::away`] of a row of unscaled values, each scaled by `sc` as it is read.
    #[inline(always)]
    fn away_scaled(&self, row: &[f64], sc: impl Fn(f64) -> f64) -> bool {
        let d2: f64 = row[self.cols.clone()]
            .iter()
            .zip(&self.at)
            .map(|(&v, a)| (sc(v) - a) * (sc(v) - a))
            .sum();
        d2 > self.tolerance * self.tolerance
    }
}

/// Each column's range (largest minus smallest value) within one template, from one pass
/// over its rows.
fn ranges(y: &ArrayView2<f64>) -> Vec<f64> {
    let d = y.ncols();
    let (mut lo, mut hi) = (vec![f64::INFINITY; d], vec![f64::NEG_INFINITY; d]);
    let y = y.as_standard_layout();
    let ys = y.as_slice().expect("standard layout");
    fold_columns(ys, &mut lo, |_, l, v| l.min(v));
    fold_columns(ys, &mut hi, |_, h, v| h.max(v));
    hi.iter().zip(&lo).map(|(h, l)| h - l).collect()
}

/// The norm of a channel's per-column range within one template (its [`ranges`]).
fn extent(ranges: &[f64], cols: &Range<usize>) -> f64 {
    ranges[cols.clone()]
        .iter()
        .map(|r| r * r)
        .sum::<f64>()
        .sqrt()
}

/// One output column: a value, a change, or a channel's distance travelled while held.
#[derive(Clone, Debug)]
enum Column {
    Value(usize),
    Change(usize),
    /// `|x_g(k) - x_g(onset)|` times the factor while some level channel is away from rest
    /// (onset: where that stretch began), else 0: how far a held object has been carried.
    Held(Range<usize>, f64),
}

/// The columns of every channel, the rests that define "held", and the divisor of each
/// column.
#[derive(Clone, Debug)]
struct Plan {
    columns: Vec<Column>,
    rests: Vec<Rest>,
    divide: Vec<f64>,
}

impl Plan {
    /// Whether a sample (its values scaled) is away from every rest: an object held.
    #[inline(always)]
    fn away(&self, x: &[f64]) -> bool {
        self.rests.iter().any(|r| r.away(x))
    }

    /// The features of one sample `x` (its values scaled) into `out`: `prev` is the sample
    /// before it (none at the first), `onset` the sample where the current hold began (none
    /// at rest), for [`Online::push`]. [`Plan::apply`] forms each value with the same
    /// element functions ([`change`], [`carried`], [`divided`]), so the same bits.
    #[inline(always)]
    fn row(&self, x: &[f64], prev: Option<&[f64]>, onset: Option<&[f64]>, out: &mut [f64]) {
        for ((o, col), &div) in out.iter_mut().zip(&self.columns).zip(&self.divide) {
            let v = match col {
                Column::Value(c) => x[*c],
                Column::Change(c) => change(x[*c], prev.map(|p| p[*c])),
                Column::Held(g, factor) => match onset {
                    None => 0.0,
                    Some(b) => carried(g.clone().map(|c| (x[c], b[c])), *factor),
                },
            };
            *o = divided(v, div);
        }
    }

    /// Input `x` (times `f`) as the plan's columns.
    fn apply(&self, x: &ArrayView2<f64>, f: Scaler) -> Array2<f64> {
        let (t, d) = x.dim();
        let width = self.columns.len();
        let mut out = unwritten(t * width);
        if t > 0 && d > 0 && width > 0 {
            let x = x.as_standard_layout();
            let xs = x.as_slice().expect("standard layout");
            // the scaling as a plain product where it is one (a loop the compiler can see)
            match f.factor() {
                Some(m) => self.columns_into(xs, d, move |v| v * m, &mut out),
                None => self.columns_into(xs, d, move |v| f.apply(v), &mut out),
            }
        }
        Array2::from_shape_vec((t, width), out).expect("rows x columns")
    }

    /// [`Plan::apply`] over the flat row-major `xs` (`d` columns, each value as `sc` scales
    /// it) into `out`, one output column at a time (a tight strided loop over the samples
    /// each), then every column divided by its scale in one pass (every value as
    /// [`Plan::row`] forms it).
    #[inline(always)]
    fn columns_into(&self, xs: &[f64], d: usize, sc: impl Fn(f64) -> f64 + Copy, out: &mut [f64]) {
        let width = self.columns.len();
        let any_held = self.columns.iter().any(|c| matches!(c, Column::Held(..)));
        let onsets = if any_held {
            self.onsets(xs, d, sc)
        } else {
            Vec::new()
        };
        for (j, col) in self.columns.iter().enumerate() {
            let column = out[j..].iter_mut().step_by(width);
            match col {
                Column::Value(c) => {
                    let values = xs[*c..].iter().step_by(d);
                    column.zip(values).for_each(|(o, &v)| *o = sc(v));
                }
                Column::Change(c) => {
                    let mut values = xs[*c..].iter().step_by(d).map(|&v| sc(v));
                    let Some(first) = values.next() else { continue };
                    let mut before = first;
                    let changes = std::iter::once(change(first, None)).chain(values.map(|v| {
                        let dv = change(v, Some(before));
                        before = v;
                        dv
                    }));
                    column.zip(changes).for_each(|(o, v)| *o = v);
                }
                Column::Held(g, factor) => {
                    let rows = xs.chunks_exact(d).zip(&onsets);
                    let held = rows.map(|(r, &b)| match b {
                        AT_REST => 0.0,
                        b => {
                            let at = &xs[b * d..(b + 1) * d];
                            carried(g.clone().map(|c| (sc(r[c]), sc(at[c]))), *factor)
                        }
                    });
                    column.zip(held).for_each(|(o, v)| *o = v);
                }
            }
        }
        divide_columns(out, &self.divide);
    }

    /// Per sample of the flat row-major `xs` (`d` columns, scaled by `sc`) the sample where
    /// the hold it is in began ([`AT_REST`] where no level channel is away from rest).
    fn onsets(&self, xs: &[f64], d: usize, sc: impl Fn(f64) -> f64 + Copy) -> Vec<usize> {
        let mut start = AT_REST;
        xs.chunks_exact(d)
            .enumerate()
            .map(|(k, r)| {
                let away = self.rests.iter().any(|rest| rest.away_scaled(r, sc));
                start = match (away, start) {
                    (false, _) => AT_REST,
                    (true, AT_REST) => k,
                    (true, b) => b,
                };
                start
            })
            .collect()
    }
}

/// Each row of the flat row-major `out` (`divide.len()` columns) divided by `divide`,
/// column by column (untouched where every divisor is 1): one contiguous pass over runs
/// of four rows, so the divisions fill vector lanes (a division per value, one column at a
/// time, was the features' slowest step). The same quotients as [`divided`].
fn divide_columns(out: &mut [f64], divide: &[f64]) {
    if divide.iter().all(|&d| d == 1.0) {
        return;
    }
    // four rows' divisors in a row: every run of `4 * width` values takes the same pattern
    let pattern: Vec<f64> = divide
        .iter()
        .copied()
        .cycle()
        .take(4 * divide.len())
        .collect();
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { divide_runs_avx2(out, &pattern) };
    }
    divide_runs(out, &pattern)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn divide_runs_avx2(out: &mut [f64], pattern: &[f64]) {
    divide_runs(out, pattern)
}

/// `out` in runs of `pattern.len()` values, each divided by its place in `pattern` (`v / 1`
/// is `v`: a column that keeps its scale is divided by one).
#[inline(always)]
fn divide_runs(out: &mut [f64], pattern: &[f64]) {
    let mut runs = out.chunks_exact_mut(pattern.len());
    for run in &mut runs {
        for (v, &d) in run.iter_mut().zip(pattern) {
            *v /= d;
        }
    }
    for (v, &d) in runs.into_remainder().iter_mut().zip(pattern) {
        *v /= d;
    }
}

/// The onset of a sample at rest (no hold).
const AT_REST: usize = usize::MAX;

/// A change: from the sample before, or at the first sample [`first_change`].
#[inline(always)]
fn change(x: f64, before: Option<f64>) -> f64 {
    match before {
        None => first_change(x),
        Some(p) => x - p,
    }
}

/// The distance held: the norm of a channel's `(value, value at the hold's onset)` pairs'
/// differences, times `factor`.
#[inline(always)]
fn carried(pairs: impl Iterator<Item = (f64, f64)>, factor: f64) -> f64 {
    let d2: f64 = pairs.map(|(v, b)| (v - b) * (v - b)).sum();
    d2.sqrt() * factor
}

/// `v` divided by a column's scale (untouched where that is 1).
#[inline(always)]
fn divided(v: f64, div: f64) -> f64 {
    if div == 1.0 {
        v
    } else {
        v / div
    }
}

/// The number of columns [`invariant`] returns at most for `d` input columns in `groups`
/// channels (a changed channel may gain its distance held, when another keeps its level).
pub fn max_columns(d: usize, groups: usize) -> usize {
    if groups > 1 {
        d + groups - 1
    } else {
        d
    }
}

/// The demonstration and templates as [`kind`] decides, channel by channel (`groups`: the
/// column ranges of the channels; empty means one channel of every column). With several
/// channels each is divided by its spread in the transformed templates (a channel whose
/// templates have none, by the power of two of the inputs' largest `|value|`), so the
/// result does not depend on the units.
///
/// Where a level channel leaves its rest within the templates (a gripper closing on an
/// object), each changed channel gains one column: its distance from where it was when
/// that began, while it lasts (how far the held object has been carried; 0 at rest),
/// scaled to the channel's typical change per column. Changes alone say how fast a sub-task
/// moves but not how far: a warp may stay on a moving stretch as long as it likes, so a
/// short carry's template explains a long one. Returns the transformed demonstration,
/// templates and each channel's kind.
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
    let (plan, ys, kinds, several) = plan_scaled(demo, templates, groups, unit);
    (plan.apply(&demo, unit), ys, kinds, several)
}

/// The [`Plan`] of [`invariant_scaled`] and the templates' features.
fn plan_scaled(
    demo: ArrayView2<f64>,
    templates: &[ArrayView2<f64>],
    groups: &[Range<usize>],
    unit: Scaler,
) -> (Plan, Vec<Array2<f64>>, Vec<Kind>, bool) {
    let every = 0..demo.ncols();
    let groups = if groups.is_empty() {
        std::slice::from_ref(&every)
    } else {
        groups
    };
    // The templates are small: scaled copies. The demonstration is scaled value by value.
    let owned: Vec<Array2<f64>> = templates.iter().map(|y| scaled(*y, unit.k())).collect();
    let templates: Vec<ArrayView2<f64>> = owned.iter().map(|y| y.view()).collect();
    let ranges: Vec<Vec<f64>> = templates.iter().map(ranges).collect();
    let kinds: Vec<Kind> = groups
        .iter()
        .map(|g| kind_of(&templates, &ranges, g.clone()))
        .collect();
    let several = groups.len() > 1;
    let one = Scaler::new(0);
    let rests: Vec<Rest> = groups
        .iter()
        .zip(&kinds)
        .filter(|(_, &k)| k == Kind::Level)
        .map(|(g, _)| Rest::of(&templates, &ranges, g.clone()))
        .filter(|r| r.tolerance > 0.0 && r.tolerance.is_finite())
        .collect();
    let held_in_templates = !rests.is_empty()
        && owned.iter().any(|y| {
            let ys = y.as_slice().expect("standard layout");
            ys.chunks_exact(y.ncols().max(1))
                .any(|r| rests.iter().any(|rest| rest.away(r)))
        });
    // the columns of each channel, unscaled
    let mut columns = Vec::new();
    let mut channel_of = Vec::new();
    for (i, (g, &k)) in groups.iter().zip(&kinds).enumerate() {
        for c in g.clone() {
            columns.push(if k == Kind::Change {
                Column::Change(c)
            } else {
                Column::Value(c)
            });
            channel_of.push(i);
        }
        if k == Kind::Change && several && held_in_templates {
            columns.push(Column::Held(g.clone(), 1.0));
            channel_of.push(i);
        }
    }
    let mut plan = Plan {
        divide: vec![1.0; columns.len()],
        columns,
        rests,
    };
    // the templates once as the plan's columns, unscaled; the scales from them
    let mut ys: Vec<Array2<f64>> = templates.iter().map(|y| plan.apply(y, one)).collect();
    let width = plan.columns.len();
    let squares = sums_of_squares(&ys, width);
    let mut factor = vec![1.0; width];
    // the distance held weighs as one more column of its channel: its spread in the
    // templates is made the mean spread of the channel's changes
    for j in 0..plan.columns.len() {
        if let Column::Held(g, _) = &plan.columns[j] {
            let changes = (j - g.len()..j)
                .map(|c| spread(&squares, c..c + 1, &factor))
                .sum::<f64>()
                / g.len() as f64;
            factor[j] = changes / spread(&squares, j..j + 1, &factor);
            plan.columns[j] = Column::Held(g.clone(), factor[j]);
        }
    }
    if several {
        for i in 0..groups.len() {
            let cols: Vec<usize> = (0..channel_of.len())
                .filter(|&j| channel_of[j] == i)
                .collect();
            let scale = spread(&squares, cols[0]..cols[cols.len() - 1] + 1, &factor);
            cols.iter().for_each(|&j| plan.divide[j] = scale);
        }
    }
    // in place, the operations `Plan::apply` does on the demonstration: times the factor,
    // then divided by the scale (the same bits for the same values)
    for y in ys.iter_mut() {
        let flat = y.as_slice_mut().expect("standard layout");
        for (j, &f) in factor.iter().enumerate() {
            if f != 1.0 {
                let column = flat.get_mut(j..).unwrap_or_default().iter_mut();
                column.step_by(width).for_each(|v| *v *= f);
            }
        }
        divide_columns(flat, &plan.divide);
    }
    (plan, ys, kinds, several)
}

/// The features of one sample at a time, as [`invariant`] forms them for a whole input
/// (the same operations in the same order, so the same bits): for a stream.
#[derive(Clone, Debug)]
pub(crate) struct Online {
    plan: Plan,
    prev: Option<Vec<f64>>,
    onset: Vec<f64>,
    held: bool,
}

impl Online {
    /// Back to before the first sample.
    pub(crate) fn reset(&mut self) {
        self.prev = None;
        self.onset.clear();
        self.held = false;
    }

    /// The features of the next sample `x` (its values already scaled as the templates').
    pub(crate) fn push(&mut self, x: &[f64], out: &mut Vec<f64>) {
        let away = self.plan.away(x);
        if away && !self.held {
            self.onset.clear();
            self.onset.extend_from_slice(x);
        }
        self.held = away;
        out.clear();
        out.resize(self.plan.columns.len(), 0.0);
        let onset = self.held.then_some(&self.onset[..]);
        self.plan.row(x, self.prev.as_deref(), onset, out);
        match &mut self.prev {
            Some(p) => p.copy_from_slice(x),
            None => self.prev = Some(x.to_vec()),
        }
    }
}

/// [`invariant_scaled`]'s templates, kinds and unitlessness for templates already scaled,
/// and the [`Online`] features of the samples to come.
pub(crate) fn online(
    templates: &[ArrayView2<f64>],
    groups: &[Range<usize>],
) -> (Online, Vec<Array2<f64>>, Vec<Kind>, bool) {
    let d = templates.first().map_or(0, |y| y.ncols());
    let dummy = Array2::zeros((0, d));
    let (plan, ys, kinds, several) = plan_scaled(dummy.view(), templates, groups, Scaler::new(0));
    let online = Online {
        plan,
        prev: None,
        onset: Vec::new(),
        held: false,
    };
    (online, ys, kinds, several)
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
        assert_eq!(x.ncols(), 3); // the change, the distance held, the level
        assert_eq!(Features::from_name("RAW").unwrap(), Features::Raw);
        assert!(Features::from_name("velocity").is_err());
    }

    #[test]
    fn a_held_object_adds_the_distance_it_was_carried() {
        // a gripper (column 1) closes on rows 2..=4 while the position (column 0) moves
        let y = |a: f64, b: f64| {
            array![
                [a, 0.05],
                [a + 1.0, 0.05],
                [a + 2.0, 0.001],
                [b, 0.001],
                [b + 0.5, 0.001],
                [b, 0.05]
            ]
        };
        let t1 = y(0.0, 4.0);
        let t2 = y(10.0, 20.0);
        let demo = array![
            [3.0, 0.05],
            [5.0, 0.001],
            [9.0, 0.001],
            [12.0, 0.001],
            [12.0, 0.05]
        ];
        let (x, ys, kinds) = invariant(demo.view(), &[t1.view(), t2.view()], &[0..1, 1..2]);
        assert_eq!(kinds, vec![Kind::Change, Kind::Level]);
        // 0 at rest and at the grasp's first row, then the distance from the grasp's position
        let held = x.column(1).to_vec();
        assert_eq!(held[0], 0.0);
        assert_eq!(held[1], 0.0);
        assert_eq!(held[4], 0.0);
        assert!((held[2] / held[3] - 4.0 / 7.0).abs() < 1e-12, "{held:?}");
        let t1h = ys[0].column(1).to_vec();
        assert!((t1h[3] / t1h[4] - 2.0 / 2.5).abs() < 1e-12, "{t1h:?}");
        // it weighs as one more column of the position: in the templates its spread is the
        // spread of the position's change
        let pooled = |c: usize| {
            let v: Vec<f64> = ys.iter().flat_map(|y| y.column(c).to_vec()).collect();
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / v.len() as f64).sqrt()
        };
        assert!((pooled(1) / pooled(0) - 1.0).abs() < 1e-12);
        // without a level channel, or with one channel, nothing is added
        let (x1, _, _) = invariant(demo.view(), &[t1.view(), t2.view()], &[]);
        assert_eq!(x1.ncols(), 2);
        assert_eq!(max_columns(2, 1), 2);
        assert_eq!(max_columns(4, 2), 5);
    }
}
