//! Scale: the same labels for data multiplied by any power of two.
//!
//! Multiplying every input by `2^k` changes no comparison the methods make, as long as no
//! number they form leaves float64's normal range: power-of-two scaling is exact, so every
//! sum, product and square is the unscaled one times a power of two, bit for bit. What goes
//! wrong at the edges is only the range: at `2^-1000` squares and products underflow
//! (subnormal or zero: ties where there were none, silently), at `2^900` they overflow.
//!
//! So the computation runs on data brought to a fixed scale, and only what is returned in
//! the input's units is scaled back:
//!
//! - **The paper's SSE and CCS** compute on the input as given when its largest `|value|`
//!   is within `2^±WINDOW` (every realistic recording: no copy, the numbers are
//!   the ones they always were) and otherwise on a copy scaled by the power of two that
//!   brings that value into `[1, 2)`; the curves (`2^2k` times a canonical one) are scaled
//!   back exactly, and a curve that cannot be represented at the input's scale is an
//!   error ([`crate::Error::Overflow`], [`crate::Error::Underflow`]), never a rounded one.
//!   Labels alone ([`crate::Segmenter::labels`]) never need scaling back. COS compares
//!   unit tangents, which are scale-free already (each normalised with its own power of
//!   two), so it needs nothing.
//! - **The warp** always computes at the fixed scale: its copies (block means, features)
//!   are made anyway, so the scaling is one multiplication per value there; the costs are
//!   scaled back exactly ([`crate::Error::WarpCostRange`] where they cannot be).
//!
//! Within the window the two ways give the same bits: the results differ only where an
//! intermediate leaves the normal range, which within `2^±WINDOW` takes values more than
//! `2^380` times smaller than the largest one.

use ndarray::{Array2, ArrayView2};

/// Inputs whose largest `|value|` lies in `[2^-WINDOW, 2^WINDOW)` are used as given by
/// the paper's SSE and CCS; others are scaled first.
pub(crate) const WINDOW: i32 = 128;

/// `⌊log2 v⌋` of a finite `v > 0` (subnormals included), exactly, from the bits; 0 for
/// zero and for values that are not finite.
pub(crate) fn exponent(v: f64) -> i32 {
    let v = v.abs();
    if v == 0.0 || !v.is_finite() {
        return 0;
    }
    let bits = v.to_bits();
    let e = (bits >> 52) as i32;
    if e == 0 {
        // subnormal: m · 2^-1074, whose exponent is that of the mantissa's leading bit
        let m = bits & ((1u64 << 52) - 1);
        (63 - m.leading_zeros() as i32) - 1074
    } else {
        e - 1023
    }
}

/// The power of two `2^k` for `k` in float64's normal range (`-1022 ..= 1023`).
#[inline]
pub(crate) fn pow2(k: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// The shift `k` that the paper's SSE and CCS apply (`x · 2^k`): 0 within the window,
/// else the one that brings `largest` into `[1, 2)`.
pub(crate) fn paper_shift(largest: f64) -> i32 {
    let e = exponent(largest);
    if largest == 0.0 || !largest.is_finite() || (-WINDOW..WINDOW).contains(&e) {
        0
    } else {
        -e
    }
}

/// `v · 2^k`, rounded once (two exact steps where `2^k` alone is out of range).
pub(crate) fn ldexp(v: f64, k: i32) -> f64 {
    let mut v = v;
    let mut k = k;
    while k != 0 {
        let step = k.clamp(-1000, 1000);
        v *= pow2(step);
        k -= step;
    }
    v
}

/// `v · 2^k` when that is exactly representable (a normal number, or zero for zero),
/// else `None`.
pub(crate) fn ldexp_exact(v: f64, k: i32) -> Option<f64> {
    let r = ldexp(v, k);
    let exact =
        r.is_finite() && (r == 0.0) == (v == 0.0) && (r == 0.0 || r.abs() >= f64::MIN_POSITIVE);
    exact.then_some(r)
}

/// Multiplication by `2^k` for any `k`: one multiplication where `2^k` is a normal
/// number, else [`ldexp`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scaler {
    k: i32,
    f: Option<f64>,
}

impl Scaler {
    pub(crate) fn new(k: i32) -> Self {
        Scaler {
            k,
            f: (-1022..=1023).contains(&k).then(|| pow2(k)),
        }
    }

    /// The shift that brings `largest` into `[1, 2)` (none for zero or non-finite).
    pub(crate) fn to_unit(largest: f64) -> Self {
        Scaler::new(-exponent(largest))
    }

    /// The factor `2^k` where it is a normal number (else the scaling is an `ldexp`).
    pub(crate) fn factor(self) -> Option<f64> {
        self.f
    }

    /// The exponent `k`.
    pub(crate) fn k(self) -> i32 {
        self.k
    }

    #[inline(always)]
    pub(crate) fn apply(self, v: f64) -> f64 {
        match self.f {
            Some(f) => v * f,
            None => ldexp(v, self.k),
        }
    }
}

/// The largest `|value|` of the arrays' finite values (0 if none).
pub(crate) fn largest_abs<'a>(arrays: impl IntoIterator<Item = ArrayView2<'a, f64>>) -> f64 {
    // branch-free and in 8 independent lanes, so that it vectorises over contiguous memory
    // (the maximum is exact in any order)
    let finite_abs = |v: f64| if v.is_finite() { v.abs() } else { 0.0 };
    let of_slice = |m: f64, xs: &[f64]| {
        let mut lanes = [m; 8];
        let chunks = xs.chunks_exact(8);
        let rest = chunks.remainder();
        for c in chunks {
            for (l, &v) in lanes.iter_mut().zip(c) {
                // a plain comparison (one vector maximum): neither side can be NaN
                let v = finite_abs(v);
                *l = if v > *l { v } else { *l };
            }
        }
        let m = rest.iter().fold(m, |m, &v| m.max(finite_abs(v)));
        lanes.iter().fold(m, |a, &b| a.max(b))
    };
    arrays
        .into_iter()
        .fold(0.0f64, |m, a| match a.as_slice_memory_order() {
            Some(xs) => of_slice(m, xs),
            None => a.iter().fold(m, |m, &v| m.max(finite_abs(v))),
        })
}

/// A row-major copy of `a` times `2^k` (exact for the finite values this is used on:
/// `k` brings the largest into `[1, 2)`, so nothing overflows, and subnormals scaled up
/// are exact).
pub(crate) fn scaled(a: ArrayView2<f64>, k: i32) -> Array2<f64> {
    let f = Scaler::new(k);
    let mut out = a.as_standard_layout().into_owned();
    if k != 0 {
        let values = out.as_slice_mut().expect("standard layout");
        match f.factor() {
            // a plain product where it is one (a loop the compiler vectorises)
            Some(m) => values.iter_mut().for_each(|v| *v *= m),
            None => values.iter_mut().for_each(|v| *v = f.apply(*v)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponents_are_exact_for_every_kind_of_number() {
        for k in -1074..=1023 {
            let v = ldexp(1.0, k);
            assert_eq!(exponent(v), k, "2^{k}");
            if k > -1074 {
                assert_eq!(exponent(-v * 1.5), k, "1.5 * 2^{k}");
            }
        }
        assert_eq!(exponent(f64::MAX), 1023);
        assert_eq!(exponent(f64::MIN_POSITIVE), -1022);
        assert_eq!(exponent(5e-324), -1074);
        assert_eq!(exponent(0.0), 0);
        assert_eq!(exponent(f64::NAN), 0);
    }

    #[test]
    fn scaling_back_is_exact_or_refused() {
        assert_eq!(ldexp_exact(3.0, 2000 - 1990), Some(3072.0));
        assert_eq!(ldexp_exact(2.0, 1023), None); // overflow
        assert_eq!(ldexp_exact(1.5, 1023), Some(1.5 * pow2(1023)));
        assert_eq!(ldexp_exact(1.0, 1023), Some(pow2(1023)));
        assert_eq!(ldexp_exact(1.0, -1022), Some(f64::MIN_POSITIVE));
        assert_eq!(ldexp_exact(1.0, -1023), None); // subnormal: fewer bits
        assert_eq!(ldexp_exact(0.0, -5000), Some(0.0));
        assert_eq!(ldexp_exact(-2.0, -1800 + 900), Some(-ldexp(1.0, -899)));
        assert_eq!(ldexp(ldexp(1.25, 900), -900), 1.25);
        assert_eq!(ldexp(ldexp(1.25, -1000), 1000), 1.25);
        assert_eq!(paper_shift(1.0), 0);
        assert_eq!(paper_shift(ldexp(1.0, 127)), 0);
        assert_eq!(paper_shift(ldexp(1.0, 128)), -128);
        assert_eq!(paper_shift(ldexp(1.5, -1000)), 1000);
        assert_eq!(paper_shift(0.0), 0);
    }

    #[test]
    fn the_largest_value_is_found_in_any_lane_and_any_layout() {
        // the largest finite |value| at every position of arrays of 0..40 values, beside
        // NaN and infinities (which are skipped), contiguous and transposed
        for n in 0..40usize {
            for at in 0..n {
                let mut v: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
                v[at] = -3.5;
                if n > 2 {
                    v[(at + 1) % n] = f64::NAN;
                    v[(at + 2) % n] = f64::NEG_INFINITY;
                }
                let a = Array2::from_shape_vec((1, n), v).expect("one row");
                assert_eq!(largest_abs([a.view()]), 3.5, "n = {n}, at = {at}");
                assert_eq!(largest_abs([a.t()]), 3.5, "transposed, n = {n}, at = {at}");
                assert_eq!(largest_abs([a.view(), a.view()]), 3.5);
            }
        }
        assert_eq!(largest_abs([Array2::<f64>::zeros((0, 3)).view()]), 0.0);
    }
}
