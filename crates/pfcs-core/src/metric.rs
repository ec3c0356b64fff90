//! The similarity metrics and how each one becomes a plain cross-correlation.
//!
//! All three metrics are higher-is-better sums over a window, and each is a
//! cross-correlation `C_n = Σ_m u_m · v_{m+n}` of transformed data plus terms that need no
//! correlation:
//!
//! | metric | `u` (sub-task)  | `v` (demonstration) | `s_n`                                   |
//! |--------|-----------------|---------------------|-----------------------------------------|
//! | CCS    | `y`             | `x`                 | `C_n`                                   |
//! | SSE    | `y - c`         | `x - c`             | `2 C_n - Σ‖u‖² - Σ_{window} ‖v‖²`       |
//! | COS    | unit tangents of `y` | unit tangents of `x` | `C_n`                             |
//!
//! `c` is the mean of the demonstration. SSE is unchanged by a common shift, and subtracting
//! `c` keeps the three expanded terms of the size of the motion, not of the position, so
//! that positions near 1e3 with millimetre motion do not cancel catastrophically.

use std::fmt;
use std::str::FromStr;

use ndarray::{Array2, ArrayView2, Axis};
use rayon::prelude::*;

use crate::buffer::unwritten;
use crate::error::{Error, Result};

/// A similarity metric `SIM(y_m, x_{m+n})`, summed over a window (SPEC.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Metric {
    /// Cross-correlation: `y · x`.
    Ccs,
    /// Negative sum of squared errors: `-‖y - x‖²`.
    Sse,
    /// Cosine of the tangents `y_{m+1} - y_m` and `x_{k+1} - x_k`; 0 where a tangent is zero.
    /// The paper's best metric, and the default.
    #[default]
    Cos,
}

impl Metric {
    /// Every metric, in the paper's order.
    pub const ALL: [Metric; 3] = [Metric::Ccs, Metric::Sse, Metric::Cos];
    /// The names [`Metric::from_str`] accepts.
    pub const NAMES: &'static [&'static str] = &["ccs", "sse", "cos"];

    /// The lower-case name ("ccs", "sse", "cos").
    pub fn name(self) -> &'static str {
        match self {
            Metric::Ccs => "ccs",
            Metric::Sse => "sse",
            Metric::Cos => "cos",
        }
    }

    /// The fewest samples a sub-task needs: COS needs two for one tangent.
    pub fn min_len(self) -> usize {
        match self {
            Metric::Cos => 2,
            _ => 1,
        }
    }

    /// How many rows the correlated form of an array of `len` samples has (tangents are one
    /// fewer than samples).
    pub(crate) fn transformed_len(self, len: usize) -> usize {
        match self {
            Metric::Cos => len - 1,
            _ => len,
        }
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Metric {
    type Err = Error;
    /// Parses "ccs", "sse" or "cos" (any case).
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "ccs" => Ok(Metric::Ccs),
            "sse" => Ok(Metric::Sse),
            "cos" => Ok(Metric::Cos),
            _ => Err(Error::UnknownName {
                kind: "metric",
                given: s.into(),
                valid: Self::NAMES,
            }),
        }
    }
}

/// Writes the unit tangent `(b - a) / ‖b - a‖` into `out`, or zeros where `b == a`.
///
/// Scales by a power of two that brings the largest component into `[1, 2)` first: exact,
/// so the tangent of a step is that of the step times any power of two (subnormal, huge
/// and ordinary steps alike), and normalising can neither underflow nor overflow.
#[inline]
pub(crate) fn unit_tangent(a: &[f64], b: &[f64], out: &mut [f64]) {
    let mut big = 0.0f64;
    for ((o, &p), &q) in out.iter_mut().zip(a).zip(b) {
        *o = q - p;
        big = big.max(o.abs());
    }
    if big == 0.0 {
        return; // out is all zeros already
    }
    if !scalable(big) {
        // Outside the normal range of `inverse_pow2`: a first exact power of two.
        if big.is_infinite() {
            // Finite samples near f64::MAX whose difference overflows: halve first.
            big = 0.0;
            for ((o, &p), &q) in out.iter_mut().zip(a).zip(b) {
                *o = 0.5 * q - 0.5 * p;
                big = big.max(o.abs());
            }
        }
        let pre = if big < f64::MIN_POSITIVE {
            2f64.powi(600) // subnormal: every component becomes normal, exactly
        } else if big >= 2f64.powi(1023) {
            0.5
        } else {
            1.0
        };
        big *= pre;
        out.iter_mut().for_each(|o| *o *= pre);
    }
    let r = inverse_pow2(big);
    let mut norm2 = 0.0;
    for o in out.iter_mut() {
        *o *= r;
        norm2 += *o * *o;
    }
    let inv = 1.0 / norm2.sqrt();
    for o in out.iter_mut() {
        *o *= inv;
    }
}

/// Whether `x >= 0` is normal and below `2^1023`, so [`inverse_pow2`] is exact.
#[inline(always)]
fn scalable(x: f64) -> bool {
    (1..=2045).contains(&(x.to_bits() >> 52))
}

/// `2^-⌊log2 x⌋` for a [`scalable`] `x` (a finite power of two for any `x >= 0`): `x`
/// times it is in `[1, 2)`, and multiplying by it is exact. From the exponent bits, so
/// runs of samples vectorise; a multiplication where a division by `x` was.
#[inline(always)]
fn inverse_pow2(x: f64) -> f64 {
    let e = (x.to_bits() >> 52).clamp(1, 2045);
    f64::from_bits((2046 - e) << 52)
}

/// The unit tangents of an array's rows, `(len - 1) x d`, row-major.
pub(crate) fn unit_tangents(x: ArrayView2<f64>) -> Array2<f64> {
    let (len, d) = x.dim();
    let rows = len.saturating_sub(1);
    if rows == 0 || d == 0 {
        return Array2::zeros((rows, d));
    }
    let mut out = unwritten(rows * d);
    let mut a: Vec<f64> = x.row(0).to_vec();
    let mut b = vec![0.0; d];
    for (k, tangent) in out.chunks_exact_mut(d).enumerate() {
        b.iter_mut().zip(x.row(k + 1)).for_each(|(o, &v)| *o = v);
        unit_tangent(&a, &b, tangent);
        std::mem::swap(&mut a, &mut b);
    }
    Array2::from_shape_vec((rows, d), out).unwrap_or_else(|_| Array2::zeros((rows, d)))
}

/// A metric rewritten as `s_n = unscale · (scale · C_n + offset − [energy] Σ_{window} ‖v‖²)`.
pub(crate) struct Correlated {
    /// The sub-task's transformed rows `u`, `t_u x d`, times a power of two.
    pub u: Array2<f64>,
    /// The factor of the correlation (2 for SSE's cross term).
    pub scale: f64,
    /// The constant term (SSE: `-Σ‖u‖²`).
    pub offset: f64,
    /// Whether the windowed energy of `v` is subtracted (SSE).
    pub energy: bool,
    /// Undoes the powers of two applied to `u` and `v` (exact).
    pub unscale: f64,
}

/// How the demonstration is transformed before correlating: `v = gain · (x - centre)`
/// (COS: unit tangents, no shift, gain 1).
pub(crate) struct Shift {
    pub centre: Vec<f64>,
    /// A power of two that brings the largest `|x - centre|` near 1, so that products in
    /// the FFT cannot overflow where the definition's sum does not; exact, so it changes no
    /// rounding.
    pub gain: f64,
}

/// A power of two near `1 / largest`, or 1 for zero.
fn pow2_gain(largest: f64) -> f64 {
    if largest > 0.0 && largest.is_finite() {
        2f64.powi(-(largest.log2().floor() as i32).clamp(-1000, 1000))
    } else {
        1.0
    }
}

/// What one pass over an input gives: per column the mean (as `Σ a / len`, which cannot
/// overflow), and the largest `|a|`. The same pass is the finiteness check (see
/// [`Stats::maybe_non_finite`]), so the demonstration is read once before correlating.
#[derive(Clone, Debug)]
pub(crate) struct Stats {
    pub mean: Vec<f64>,
    pub max_abs: f64,
}

impl Stats {
    /// Rows are taken in fixed chunks summed in order, so the result is the same for any
    /// number of threads. Row-major chunks are read row by row, every column's sum running
    /// side by side (the same additions in the same order as column by column).
    pub(crate) fn of(a: ArrayView2<f64>) -> Stats {
        let d = a.ncols();
        let inv = 1.0 / a.nrows().max(1) as f64;
        let parts: Vec<(Vec<f64>, f64)> = a
            .axis_chunks_iter(Axis(0), 1 << 15)
            .into_par_iter()
            .map(|chunk| match (chunk.as_slice(), d) {
                (Some(flat), 1) => row_sums::<1>(flat, inv),
                (Some(flat), 2) => row_sums::<2>(flat, inv),
                (Some(flat), 3) => row_sums::<3>(flat, inv),
                (Some(flat), 4) => row_sums::<4>(flat, inv),
                (Some(flat), 5) => row_sums::<5>(flat, inv),
                (Some(flat), 6) => row_sums::<6>(flat, inv),
                (Some(flat), 7) => row_sums::<7>(flat, inv),
                (Some(flat), 8) => row_sums::<8>(flat, inv),
                _ => {
                    let (mut sum, mut big) = (vec![0.0; d], 0.0f64);
                    for (j, col) in chunk.columns().into_iter().enumerate() {
                        // Row k into accumulator k % 4, as `row_sums` does: the same
                        // numbers whatever the layout.
                        let mut acc = [0.0f64; 4];
                        for (k, v) in col.iter().enumerate() {
                            acc[k % 4] += v * inv;
                        }
                        sum[j] = (acc[0] + acc[1]) + (acc[2] + acc[3]);
                        big = col.iter().fold(big, |b, v| b.max(v.abs()));
                    }
                    (sum, big)
                }
            })
            .collect();
        let mut mean = vec![0.0; d];
        let mut big = 0.0f64;
        for (s, b) in parts {
            mean.iter_mut().zip(s).for_each(|(t, v)| *t += v);
            big = big.max(b);
        }
        Stats { mean, max_abs: big }
    }

    /// False proves every value finite: a NaN or an infinity makes its column's sum NaN or
    /// infinite. True asks for a scan (huge finite values can also overflow a sum).
    pub(crate) fn maybe_non_finite(&self) -> bool {
        !(self.max_abs.is_finite() && self.mean.iter().all(|m| m.is_finite()))
    }
}

/// The statistics of a call's inputs, from the scan that checked them.
#[derive(Clone, Debug)]
pub(crate) struct Scan {
    pub demo: Stats,
    pub subtasks: Vec<Stats>,
}

impl Scan {
    /// The statistics alone, for input known to be finite.
    #[cfg(test)]
    pub(crate) fn of(x: ArrayView2<f64>, ys: &[ArrayView2<f64>]) -> Scan {
        Scan {
            demo: Stats::of(x),
            subtasks: ys.iter().map(|y| Stats::of(*y)).collect(),
        }
    }

    /// The largest `|value|` of the demonstration and every sub-task.
    pub(crate) fn largest(&self) -> f64 {
        self.subtasks
            .iter()
            .fold(self.demo.max_abs, |m, s| m.max(s.max_abs))
    }

    /// Whether every curve value is finite, whatever the method, proven from the largest
    /// `|value|` `L`: every metric's window sum is at most `128 t d L²` in magnitude (SSE's
    /// expansion after its power-of-two gains: `|u|, |v| < 2`, unscaled by at most `4 L²`),
    /// with a wide margin for rounding. Only data near 1e150 and beyond fail it; their
    /// curves are then checked value by value.
    pub(crate) fn curves_bounded(&self, t_max: usize, d: usize) -> bool {
        let l = self
            .subtasks
            .iter()
            .fold(self.demo.max_abs, |m, s| m.max(s.max_abs));
        128.0 * t_max as f64 * d as f64 * l * l < 1e300
    }
}

/// Per column the sum of `v · inv` over row-major rows of `D` values, and the largest `|v|`.
///
/// Four rows at a time, row `k` summed into accumulator `k % 4` (combined in a fixed order
/// at the end), so the additions are four independent chains per column instead of one,
/// and the row length is a constant the compiler unrolls.
/// Compiled for AVX2 too, like [`tangent_columns`]: the same operations, the same numbers.
fn row_sums<const D: usize>(flat: &[f64], inv: f64) -> (Vec<f64>, f64) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { row_sums_avx2::<D>(flat, inv) };
    }
    row_sums_portable::<D>(flat, inv)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_sums_avx2<const D: usize>(flat: &[f64], inv: f64) -> (Vec<f64>, f64) {
    row_sums_portable::<D>(flat, inv)
}

#[inline(always)]
fn row_sums_portable<const D: usize>(flat: &[f64], inv: f64) -> (Vec<f64>, f64) {
    let mut sum = [[0.0f64; D]; 4];
    let mut big = [[0.0f64; D]; 4];
    let quads = flat.chunks_exact(4 * D);
    let tail = quads.remainder();
    for quad in quads {
        for (r, row) in quad.chunks_exact(D).enumerate() {
            for j in 0..D {
                sum[r][j] += row[j] * inv;
                let a = row[j].abs();
                big[r][j] = if a > big[r][j] { a } else { big[r][j] };
            }
        }
    }
    for (r, row) in tail.chunks_exact(D).enumerate() {
        for j in 0..D {
            sum[r][j] += row[j] * inv;
            big[r][j] = big[r][j].max(row[j].abs());
        }
    }
    let total = (0..D)
        .map(|j| (sum[0][j] + sum[1][j]) + (sum[2][j] + sum[3][j]))
        .collect();
    let largest = big.iter().flatten().fold(0.0f64, |m, &b| m.max(b));
    (total, largest)
}

/// `cols[j·stride + k] = (row_k[j] - centre[j]) · gain` for every row `k` of `flat`: one
/// pass over the rows writing all `D` columns (a compile-time `D`, so a row is unrolled),
/// where a pass per column re-read the block `D` times with a runtime stride.
fn shifted_columns<const D: usize>(
    flat: &[f64],
    centre: &[f64],
    gain: f64,
    cols: &mut [f64],
    stride: usize,
) {
    let len = flat.len() / D;
    let c: [f64; D] = std::array::from_fn(|j| centre[j]);
    let mut parts = cols.chunks_exact_mut(stride);
    let mut out: [&mut [f64]; D] = std::array::from_fn(|_| parts.next().unwrap_or_default());
    for o in out.iter_mut() {
        let col = std::mem::take(o);
        *o = &mut col[..len];
    }
    for (k, row) in flat.chunks_exact(D).enumerate() {
        for j in 0..D {
            out[j][k] = (row[j] - c[j]) * gain;
        }
    }
}

impl Metric {
    /// The shift and gain of the demonstration (SSE: the demonstration's mean, and one gain
    /// shared with every sub-task, since SSE mixes them).
    pub(crate) fn shift(self, scan: &Scan) -> Shift {
        let d = scan.demo.mean.len();
        match self {
            Metric::Cos => Shift {
                centre: vec![0.0; d],
                gain: 1.0,
            },
            Metric::Ccs => Shift {
                centre: vec![0.0; d],
                gain: pow2_gain(scan.demo.max_abs),
            },
            Metric::Sse => {
                // The mean as Σ(x/T), which cannot overflow for finite input; |x - c| is at
                // most 2 max|x|, which bounds the gain.
                let largest = scan
                    .subtasks
                    .iter()
                    .fold(scan.demo.max_abs, |m, y| m.max(y.max_abs));
                Shift {
                    gain: pow2_gain(2.0 * largest),
                    centre: scan.demo.mean.clone(),
                }
            }
        }
    }

    /// The sub-task side of the correlated form.
    pub(crate) fn correlated(self, y: ArrayView2<f64>, stats: &Stats, shift: &Shift) -> Correlated {
        match self {
            Metric::Ccs => {
                let gain = pow2_gain(stats.max_abs);
                let u = y.mapv(|v| v * gain);
                Correlated {
                    u,
                    scale: 1.0,
                    offset: 0.0,
                    energy: false,
                    unscale: 1.0 / (gain * shift.gain),
                }
            }
            Metric::Cos => Correlated {
                u: unit_tangents(y),
                scale: 1.0,
                offset: 0.0,
                energy: false,
                unscale: 1.0,
            },
            Metric::Sse => {
                let g = shift.gain;
                let mut u = y.to_owned();
                for mut row in u.axis_iter_mut(Axis(0)) {
                    row.iter_mut()
                        .zip(&shift.centre)
                        .for_each(|(v, c)| *v = (*v - c) * g);
                }
                let energy: f64 = u.iter().map(|v| v * v).sum();
                Correlated {
                    u,
                    scale: 2.0,
                    offset: -energy,
                    energy: true,
                    unscale: 1.0 / (g * g),
                }
            }
        }
    }

    /// Writes the demonstration's transformed rows `v[start .. start + len]` column by column
    /// into `cols` (`d` columns of stride `stride`); used block by block so the transformed
    /// demonstration is never stored whole.
    #[inline(never)]
    pub(crate) fn fill_columns(
        self,
        x: ArrayView2<f64>,
        shift: &Shift,
        start: usize,
        len: usize,
        cols: &mut [f64],
        stride: usize,
    ) {
        let d = x.ncols();
        match self {
            Metric::Ccs | Metric::Sse if x.is_standard_layout() && (1..=8).contains(&d) => {
                let rows = x.slice(ndarray::s![start..start + len, ..]);
                let flat = rows.as_slice().unwrap_or(&[]);
                let (c, g) = (&shift.centre[..], shift.gain);
                match d {
                    1 => shifted_columns::<1>(flat, c, g, cols, stride),
                    2 => shifted_columns::<2>(flat, c, g, cols, stride),
                    3 => shifted_columns::<3>(flat, c, g, cols, stride),
                    4 => shifted_columns::<4>(flat, c, g, cols, stride),
                    5 => shifted_columns::<5>(flat, c, g, cols, stride),
                    6 => shifted_columns::<6>(flat, c, g, cols, stride),
                    7 => shifted_columns::<7>(flat, c, g, cols, stride),
                    _ => shifted_columns::<8>(flat, c, g, cols, stride),
                }
            }
            Metric::Ccs | Metric::Sse if x.is_standard_layout() => {
                // Rows are contiguous: read them in order, writing the d columns.
                let rows = x.slice(ndarray::s![start..start + len, ..]);
                let flat = rows.as_slice().unwrap_or(&[]);
                let g = shift.gain;
                for (j, (col, &c)) in cols.chunks_exact_mut(stride).zip(&shift.centre).enumerate() {
                    // One column at a time: a strided read from cache, a contiguous write.
                    let rows = flat[j..].iter().step_by(d);
                    col[..len]
                        .iter_mut()
                        .zip(rows)
                        .for_each(|(o, &v)| *o = (v - c) * g);
                }
            }
            Metric::Ccs | Metric::Sse => {
                for j in 0..d {
                    let col = x.column(j);
                    let dst = &mut cols[j * stride..j * stride + len];
                    let (c, g) = (shift.centre[j], shift.gain);
                    for (k, o) in dst.iter_mut().enumerate() {
                        *o = (col[start + k] - c) * g;
                    }
                }
            }
            Metric::Cos if x.is_standard_layout() => {
                let rows = x.slice(ndarray::s![start..start + len + 1, ..]);
                tangent_columns(rows.as_slice().unwrap_or(&[]), d, len, cols, stride);
            }
            Metric::Cos => {
                let mut a = vec![0.0; d];
                let mut b = vec![0.0; d];
                let mut t = vec![0.0; d];
                for j in 0..d {
                    a[j] = x[[start, j]];
                }
                for k in 0..len {
                    for j in 0..d {
                        b[j] = x[[start + k + 1, j]];
                    }
                    unit_tangent(&a, &b, &mut t);
                    for j in 0..d {
                        cols[j * stride + k] = t[j];
                    }
                    std::mem::swap(&mut a, &mut b);
                }
            }
        }
    }
}

/// [`unit_tangent`] of consecutive rows of `flat` (row-major, `d` columns, `len + 1`
/// rows), written column by column into `cols` (stride `stride`).
///
/// The same operations as [`unit_tangent`], in the same order, so the same numbers, but
/// for a run of samples at once, so that the square roots and divisions vectorise; `d` of
/// 1..8 is a constant of the loops. Compiled for AVX2 too (the same operations, so the
/// same numbers on every CPU).
fn tangent_columns(flat: &[f64], d: usize, len: usize, cols: &mut [f64], stride: usize) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { tangent_columns_avx2(flat, d, len, cols, stride) };
    }
    tangent_columns_portable(flat, d, len, cols, stride)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn tangent_columns_avx2(
    flat: &[f64],
    d: usize,
    len: usize,
    cols: &mut [f64],
    stride: usize,
) {
    tangent_columns_portable(flat, d, len, cols, stride)
}

#[inline(always)]
fn tangent_columns_portable(flat: &[f64], d: usize, len: usize, cols: &mut [f64], stride: usize) {
    match d {
        1 => tangent_run::<1>(flat, d, len, cols, stride),
        2 => tangent_run::<2>(flat, d, len, cols, stride),
        3 => tangent_run::<3>(flat, d, len, cols, stride),
        4 => tangent_run::<4>(flat, d, len, cols, stride),
        5 => tangent_run::<5>(flat, d, len, cols, stride),
        6 => tangent_run::<6>(flat, d, len, cols, stride),
        7 => tangent_run::<7>(flat, d, len, cols, stride),
        8 => tangent_run::<8>(flat, d, len, cols, stride),
        _ => tangent_run::<0>(flat, d, len, cols, stride),
    }
}

/// The body of [`tangent_columns`]; `D` is `d` as a constant, or 0 for any `d`.
#[inline(always)]
fn tangent_run<const D: usize>(
    flat: &[f64],
    d: usize,
    len: usize,
    cols: &mut [f64],
    stride: usize,
) {
    const RUN: usize = 64;
    let d = if D == 0 { d } else { D };
    // Per dimension a run of differences, in fixed-length local runs: loops the compiler
    // turns into vector code.
    let mut diff = vec![[0.0f64; RUN]; d];
    for base in (0..len).step_by(RUN) {
        let cnt = RUN.min(len - base);
        let rows = &flat[base * d..(base + cnt + 1) * d];
        let mut big = [0.0f64; RUN];
        for (k, (now, next)) in rows
            .chunks_exact(d)
            .zip(rows[d..].chunks_exact(d))
            .enumerate()
        {
            let mut m = 0.0f64;
            for j in 0..d {
                let v = next[j] - now[j];
                diff[j][k] = v;
                m = m.max(v.abs());
            }
            big[k] = m;
        }
        let r: [f64; RUN] = std::array::from_fn(|k| inverse_pow2(big[k]));
        let mut norm2 = [0.0f64; RUN];
        for dj in diff.iter_mut() {
            for ((o, &r), n) in dj.iter_mut().zip(&r).zip(norm2.iter_mut()) {
                *o *= r;
                *n += *o * *o;
            }
        }
        let inv: [f64; RUN] = std::array::from_fn(|k| 1.0 / norm2[k].sqrt());
        for (j, dj) in diff.iter().enumerate() {
            let col = &mut cols[j * stride + base..j * stride + base + cnt];
            for (((c, &o), &i), &b) in col.iter_mut().zip(dj).zip(&inv).zip(&big) {
                *c = if b == 0.0 { 0.0 } else { o * i };
            }
        }
        // Subnormal or huge steps take unit_tangent's first scaling.
        let special = |b: f64| b != 0.0 && !scalable(b);
        if big[..cnt].iter().fold(false, |any, &b| any | special(b)) {
            let mut tk = vec![0.0; d];
            for k in (0..cnt).filter(|&k| special(big[k])) {
                let at = (base + k) * d;
                unit_tangent(&flat[at..at + d], &flat[at + d..at + 2 * d], &mut tk);
                for (j, &v) in tk.iter().enumerate() {
                    cols[j * stride + base + k] = v;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_tangents_have_unit_length_and_the_step_direction() {
        // Steps from subnormal to near f64::MAX, in every direction: unit length to a few
        // ulps, and parallel to the step as computed in higher precision by hand.
        let mut s = 9u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for scale in [5e-324, 1e-310, 1e-300, 1e-3, 1.0, 1e3, 1e300, 8e307] {
            for d in 1..9 {
                let a: Vec<f64> = (0..d).map(|_| next() * scale).collect();
                let b: Vec<f64> = (0..d).map(|_| next() * scale).collect();
                let mut t = vec![0.0; d];
                unit_tangent(&a, &b, &mut t);
                let step: Vec<f64> = a.iter().zip(&b).map(|(p, q)| q - p).collect();
                if step.iter().all(|&v| v == 0.0) {
                    assert!(t.iter().all(|&v| v == 0.0));
                    continue;
                }
                let norm: f64 = t.iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!(
                    (norm - 1.0).abs() < 8.0 * f64::EPSILON,
                    "scale {scale} d {d}: {norm}"
                );
                // Parallel: t_j * |step|_max == step_j / (|step|/|step|_max) up to rounding.
                let m = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let rel: Vec<f64> = step.iter().map(|v| v / m).collect();
                let rn = rel.iter().map(|v| v * v).sum::<f64>().sqrt();
                for (tj, rj) in t.iter().zip(&rel) {
                    assert!(
                        (tj - rj / rn).abs() < 8.0 * f64::EPSILON,
                        "scale {scale} d {d}"
                    );
                }
            }
        }
    }

    #[test]
    fn tangent_columns_equal_unit_tangents_bit_for_bit() {
        let mut s = 3u64;
        for d in 1..11 {
            let rows = 300;
            let mut x = Array2::from_shape_fn((rows, d), |_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e3
            });
            let prev = x.row(9).to_owned();
            x.row_mut(10).assign(&prev); // a zero step
            x.row_mut(20).fill(f64::MAX); // steps that overflow
            x.row_mut(21).fill(-f64::MAX);
            x[[40, 0]] = 5e-324; // subnormal steps
            x[[41, 0]] = 0.0;
            x.row_mut(60).fill(0.0); // steps of at least 2^1023, finite
            x.row_mut(61).fill(9e307);
            x[[90, 0]] = x[[89, 0]] + 2f64.powi(-1022); // the smallest normal step
            let want = unit_tangents(x.view());
            let (len, stride) = (rows - 1, rows + 3);
            // The dispatched version (AVX2 where the CPU has it) and the portable one.
            type Tangents = fn(&[f64], usize, usize, &mut [f64], usize);
            let fns: [Tangents; 2] = [tangent_columns, tangent_columns_portable];
            for f in fns {
                let mut cols = vec![7.0; d * stride];
                f(x.as_slice().unwrap(), d, len, &mut cols, stride);
                for k in 0..len {
                    for j in 0..d {
                        assert_eq!(
                            cols[j * stride + k].to_bits(),
                            want[[k, j]].to_bits(),
                            "d={d} k={k} j={j}"
                        );
                    }
                }
            }
        }
    }
}
