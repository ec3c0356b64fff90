//! The score matrix `Q`: per sample, the best window of each sub-task that covers it.

use ndarray::{Array2, Axis};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::pool::in_pool;

/// Outputs per parallel chunk of one column; each chunk restarts its own window.
const CHUNK: usize = 1 << 16;

/// `Q[k, i] = max { curves[i][n] : n <= k <= n + t_i - 1 }`, a `T x M` matrix, where
/// `t_i = T - curves[i].len() + 1` is the sub-task's length.
///
/// A sliding-window maximum (van Herk / Gil-Werman), `O(T)` per sub-task; columns, and long
/// columns in chunks, are filled in parallel. Maxima are exact, so the result does not
/// depend on the number of threads.
///
/// ```
/// let q = pfcs_core::score_matrix(&[&[1.0, 3.0, 2.0][..]], 4).unwrap();
/// assert_eq!(q.column(0).to_vec(), vec![1.0, 3.0, 3.0, 2.0]);
/// ```
pub fn score_matrix(curves: &[&[f64]], demo_len: usize) -> Result<Array2<f64>> {
    score_rows(curves, demo_len, 0..demo_len)
}

/// Rows `rows` of [`score_matrix`], without computing the others.
pub fn score_rows(
    curves: &[&[f64]],
    demo_len: usize,
    rows: std::ops::Range<usize>,
) -> Result<Array2<f64>> {
    check_curves(curves, demo_len)?;
    if rows.end > demo_len || rows.start > rows.end {
        return Err(Error::ShapeMismatch(format!(
            "rows {rows:?} are outside a demonstration of {demo_len} samples"
        )));
    }
    let mut q = zeros(rows.len(), curves.len())?;
    in_pool(|| {
        q.axis_iter_mut(Axis(1))
            .into_par_iter()
            .zip(curves.par_iter())
            .for_each(|(mut col, curve)| {
                let width = demo_len - curve.len() + 1;
                let chunk = chunk_len(CHUNK, width);
                col.axis_chunks_iter_mut(Axis(0), chunk)
                    .into_par_iter()
                    .enumerate()
                    .for_each_init(CoveringMax::default, |m, (c, mut out)| {
                        let v = m.run(curve, width, rows.start + c * chunk, out.len());
                        out.iter_mut().zip(v).for_each(|(o, &v)| *o = v);
                    });
            });
    });
    Ok(q)
}

/// A zeroed `rows x cols` matrix, or [`Error::TooLarge`] where it cannot be allocated.
pub(crate) fn zeros(rows: usize, cols: usize) -> Result<Array2<f64>> {
    let too_large = || Error::TooLarge {
        bytes: 8 * rows as u128 * cols as u128,
        limit: isize::MAX as u128,
    };
    let n = rows
        .checked_mul(cols)
        .filter(|&n| n <= isize::MAX as usize / 8)
        .ok_or_else(too_large)?;
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| too_large())?;
    v.resize(n, 0.0);
    Array2::from_shape_vec((rows, cols), v).map_err(|_| too_large())
}

/// Checks that every curve fits a demonstration of `demo_len` samples.
pub(crate) fn check_curves(curves: &[&[f64]], demo_len: usize) -> Result<()> {
    for (i, c) in curves.iter().enumerate() {
        if c.is_empty() || c.len() > demo_len {
            return Err(Error::ShapeMismatch(format!(
                "curve {i} has {} offsets; a demonstration of {demo_len} samples needs 1 to {demo_len}",
                c.len()
            )));
        }
    }
    Ok(())
}

/// Outputs per chunk of covering maxima for windows of at most `w` samples: about
/// `target`, at least `w` (so a chunk's work stays O(chunk)), and such that a chunk and its
/// windows span whole groups of four blocks of `w`, which [`CoveringMax`] scans in AVX
/// registers (a remainder of 1-3 blocks goes one value at a time: fill at T = 1e6, M = 5,
/// w = 2000 took 7.7-8.0 ms with 16384 rows, 6.9-7.0 ms with 14001). No result depends on it.
pub(crate) fn chunk_len(target: usize, w: usize) -> usize {
    let groups = (target / (4 * w)).max(1);
    groups * 4 * w - w + 1
}

/// Blocks scanned side by side by [`CoveringMax`]: independent running maxima, so the
/// processor overlaps them instead of waiting on one long dependency chain.
const LANES: usize = 8;

/// The covering maximum of one curve over a range of samples: `max curve[n]` over the
/// windows `n` of `width` samples that cover each sample; buffers reused between calls.
///
/// Van Herk / Gil-Werman: with `a[i] = curve[first + i - width + 1]` (−∞ outside the
/// curve), the answer at `q` is `max a[q ..= q + width - 1]`, the larger of a suffix
/// maximum of one block of `width` and a prefix maximum of the next. Branch-free, any data;
/// the blocks are scanned [`LANES`] at a time.
#[derive(Default)]
pub(crate) struct CoveringMax {
    a: Vec<f64>,
    suffix: Vec<f64>,
    prefix: Vec<f64>,
}

impl CoveringMax {
    /// The covering maxima of samples `first .. first + len` (compiled for AVX2 too: the
    /// same operations, so the same numbers on every CPU).
    pub(crate) fn run(&mut self, curve: &[f64], width: usize, first: usize, len: usize) -> &[f64] {
        self.dispatch::<true>(curve, width, first, len).0
    }

    /// [`CoveringMax::run`] before its last pass: `(s, p)` with the covering maxima
    /// `if p[k] > s[k] { p[k] } else { s[k] }` (`_mm256_max_pd(p, s)`), for a caller that
    /// reads them once anyway (the fill's merge), so they are not written out first.
    pub(crate) fn parts(
        &mut self,
        curve: &[f64],
        width: usize,
        first: usize,
        len: usize,
    ) -> (&[f64], &[f64]) {
        self.dispatch::<false>(curve, width, first, len)
    }

    fn dispatch<const COMBINE: bool>(
        &mut self,
        curve: &[f64],
        width: usize,
        first: usize,
        len: usize,
    ) -> (&[f64], &[f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked on the line above.
            return unsafe { self.run_avx2::<COMBINE>(curve, width, first, len) };
        }
        self.run_with::<false, COMBINE>(curve, width, first, len)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2<const COMBINE: bool>(
        &mut self,
        curve: &[f64],
        width: usize,
        first: usize,
        len: usize,
    ) -> (&[f64], &[f64]) {
        self.run_with::<true, COMBINE>(curve, width, first, len)
    }

    /// The algorithm; with `AVX` (only from [`CoveringMax::run_avx2`]) blocks are scanned four at
    /// a time in AVX registers ([`scan4_avx2`]), the same maxima in the same order. With
    /// `COMBINE` the maxima (and nothing else), else [`CoveringMax::parts`].
    #[inline(always)]
    fn run_with<const AVX: bool, const COMBINE: bool>(
        &mut self,
        curve: &[f64],
        width: usize,
        first: usize,
        len: usize,
    ) -> (&[f64], &[f64]) {
        let w = width;
        if len == 0 {
            return (&[], &[]);
        }
        // a[0 .. span], padded to whole blocks. Only a[0 .. span] is ever read for an
        // output (a window never leaves the span), so inside the curve `a` is the curve
        // itself; at its ends it is a copy with -inf outside the curve.
        let span = len + w - 1;
        let padded = span.div_ceil(w) * w;
        let lo = first.saturating_sub(w - 1); // first curve offset inside the span
        let skip = (w - 1).saturating_sub(first); // span positions before it
        let a: &[f64] = if skip == 0 && lo + padded <= curve.len() {
            &curve[lo..lo + padded]
        } else {
            let a = &mut self.a;
            a.clear();
            a.resize(padded, f64::NEG_INFINITY);
            if lo < curve.len() {
                let n = (curve.len() - lo).min(span - skip);
                a[skip..skip + n].copy_from_slice(&curve[lo..lo + n]);
            }
            a
        };
        self.suffix.resize(padded, 0.0);
        self.prefix.resize(padded, 0.0);
        let (suffix, prefix) = (&mut self.suffix[..], &mut self.prefix[..]);
        // As many blocks side by side as there are, 8, then 4, 2 and 1 for the rest.
        let mut group = 0;
        while group < padded {
            let blocks = (padded - group) / w;
            let lanes = [LANES, 4, 2, 1]
                .into_iter()
                .find(|&l| l <= blocks)
                .unwrap_or(1);
            #[cfg(target_arch = "x86_64")]
            if AVX && blocks >= 4 {
                let end = group + blocks / 4 * 4 * w;
                for at in (group..end).step_by(4 * w) {
                    let (a, s, p) = (
                        &a[at..at + 4 * w],
                        &mut suffix[at..at + 4 * w],
                        &mut prefix[at..at + 4 * w],
                    );
                    // SAFETY: AVX is only true on the path of `run_avx2`, which is compiled
                    // for and called only on CPUs with AVX2.
                    unsafe { scan4_avx2(a, s, p, w) };
                }
                group = end;
                continue;
            }
            let end = group + blocks / lanes * lanes * w;
            let (a, s, p) = (
                &a[group..end],
                &mut suffix[group..end],
                &mut prefix[group..end],
            );
            match lanes {
                LANES => scan_lanes::<LANES>(a, s, p, w),
                4 => scan_lanes::<4>(a, s, p, w),
                2 => scan_lanes::<2>(a, s, p, w),
                _ => scan_lanes::<1>(a, s, p, w),
            }
            group = end;
        }
        // Window q: the suffix of its first block and the prefix of its last (the same
        // block when aligned: then either is the whole block). Without `COMBINE` the two
        // are returned side by side; with it their maximum is written over `suffix`.
        if !COMBINE {
            return (&self.suffix[..len], &self.prefix[w - 1..w - 1 + len]);
        }
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: as for `scan4_avx2` above.
            unsafe { combine_avx2(&mut suffix[..len], &prefix[w - 1..w - 1 + len]) };
            return (&self.suffix[..len], &[]);
        }
        for (s, &p) in suffix[..len].iter_mut().zip(&prefix[w - 1..]) {
            *s = if p > *s { p } else { *s };
        }
        (&self.suffix[..len], &[])
    }
}

/// [`scan_lanes`] for four blocks in AVX registers: offsets four at a time, a 4x4
/// transpose turning four blocks' runs of four into four vectors of one offset each, so a
/// vector's lanes are the four blocks. `_mm256_max_pd(v, r)` is `if v > r { v } else { r }`
/// per lane (its second operand wins ties and NaNs), the scalar code's operation, so the
/// maxima are identical. Offsets beyond a multiple of four are done one at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scan4_avx2(a: &[f64], suffix: &mut [f64], prefix: &mut [f64], w: usize) {
    use std::arch::x86_64::*;
    /// Rows (four values each) to columns; its own inverse.
    #[inline(always)]
    unsafe fn transpose(r: [__m256d; 4]) -> [__m256d; 4] {
        let t0 = _mm256_unpacklo_pd(r[0], r[1]);
        let t1 = _mm256_unpackhi_pd(r[0], r[1]);
        let t2 = _mm256_unpacklo_pd(r[2], r[3]);
        let t3 = _mm256_unpackhi_pd(r[2], r[3]);
        [
            _mm256_permute2f128_pd(t0, t2, 0x20),
            _mm256_permute2f128_pd(t1, t3, 0x20),
            _mm256_permute2f128_pd(t0, t2, 0x31),
            _mm256_permute2f128_pd(t1, t3, 0x31),
        ]
    }
    assert!(a.len() == 4 * w && suffix.len() == 4 * w && prefix.len() == 4 * w);
    let w4 = w - w % 4;
    let (ap, sp, pp) = (a.as_ptr(), suffix.as_mut_ptr(), prefix.as_mut_ptr());
    // SAFETY (every pointer access below): block l < 4 and offset off + k < w index
    // l * w + off + k < 4 * w, the slices' length (asserted).
    unsafe {
        // Prefix maxima, forward.
        let mut run = _mm256_set1_pd(f64::NEG_INFINITY);
        for off in (0..w4).step_by(4) {
            let c = transpose(std::array::from_fn(|l| {
                _mm256_loadu_pd(ap.add(l * w + off))
            }));
            let mut p = [run; 4];
            for k in 0..4 {
                run = _mm256_max_pd(c[k], run);
                p[k] = run;
            }
            for (l, row) in transpose(p).into_iter().enumerate() {
                _mm256_storeu_pd(pp.add(l * w + off), row);
            }
        }
        let mut lane = [0.0f64; 4];
        _mm256_storeu_pd(lane.as_mut_ptr(), run);
        for off in w4..w {
            for (l, r) in lane.iter_mut().enumerate() {
                let v = *ap.add(l * w + off);
                *r = if v > *r { v } else { *r };
                *pp.add(l * w + off) = *r;
            }
        }
        // Suffix maxima, backward: the offsets beyond w4 first.
        let mut lane = [f64::NEG_INFINITY; 4];
        for off in (w4..w).rev() {
            for (l, r) in lane.iter_mut().enumerate() {
                let v = *ap.add(l * w + off);
                *r = if v > *r { v } else { *r };
                *sp.add(l * w + off) = *r;
            }
        }
        let mut run = _mm256_loadu_pd(lane.as_ptr());
        for off in (0..w4).step_by(4).rev() {
            let c = transpose(std::array::from_fn(|l| {
                _mm256_loadu_pd(ap.add(l * w + off))
            }));
            let mut s = [run; 4];
            for k in (0..4).rev() {
                run = _mm256_max_pd(c[k], run);
                s[k] = run;
            }
            for (l, row) in transpose(s).into_iter().enumerate() {
                _mm256_storeu_pd(sp.add(l * w + off), row);
            }
        }
    }
}

/// `s = if p > s { p } else { s }` elementwise, as `_mm256_max_pd(p, s)` (the same
/// operation) and a plain store. Written as the scalar select, the compiler turns it into a
/// masked store (`vmaskmovpd`: the old value need not be stored), which on AMD Zen cost
/// a third of the whole covering maximum.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn combine_avx2(suffix: &mut [f64], prefix: &[f64]) {
    use std::arch::x86_64::*;
    assert_eq!(suffix.len(), prefix.len());
    let (sp, pp) = (suffix.as_mut_ptr(), prefix.as_ptr());
    let len = suffix.len();
    let quads = len - len % 4;
    // SAFETY: i + 3 < quads <= len, the length of both slices (asserted).
    unsafe {
        for i in (0..quads).step_by(4) {
            let m = _mm256_max_pd(_mm256_loadu_pd(pp.add(i)), _mm256_loadu_pd(sp.add(i)));
            _mm256_storeu_pd(sp.add(i), m);
        }
    }
    for (s, &p) in suffix[quads..].iter_mut().zip(&prefix[quads..]) {
        *s = if p > *s { p } else { *s };
    }
}

/// Suffix and prefix maxima within each block of `w` of `a`, `L` blocks side by side.
/// `if v > r` rather than `f64::max`: the same result (a NaN never wins either way) in one
/// instruction.
#[inline(always)]
fn scan_lanes<const L: usize>(a: &[f64], suffix: &mut [f64], prefix: &mut [f64], w: usize) {
    for ((a, s), p) in a
        .chunks_exact(L * w)
        .zip(suffix.chunks_exact_mut(L * w))
        .zip(prefix.chunks_exact_mut(L * w))
    {
        // Lane `l` is the block `l * w .. (l + 1) * w` of each slice; indexed unchecked,
        // since checked indexing into L slices the compiler cannot prove long enough was
        // half of this loop's instructions.
        assert!(a.len() == L * w && s.len() == L * w && p.len() == L * w);
        let mut run = [f64::NEG_INFINITY; L];
        for off in (0..w).rev() {
            for (l, r) in run.iter_mut().enumerate() {
                // SAFETY: l < L and off < w, so l * w + off < L * w, the slices' length.
                unsafe {
                    let v = *a.get_unchecked(l * w + off);
                    *r = if v > *r { v } else { *r };
                    *s.get_unchecked_mut(l * w + off) = *r;
                }
            }
        }
        let mut run = [f64::NEG_INFINITY; L];
        for off in 0..w {
            for (l, r) in run.iter_mut().enumerate() {
                // SAFETY: as above.
                unsafe {
                    let v = *a.get_unchecked(l * w + off);
                    *r = if v > *r { v } else { *r };
                    *p.get_unchecked_mut(l * w + off) = *r;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(curve: &[f64], t: usize) -> Vec<f64> {
        let width = t - curve.len() + 1;
        (0..t)
            .map(|k| {
                (0..curve.len())
                    .filter(|&n| n <= k && k < n + width)
                    .map(|n| curve[n])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect()
    }

    #[test]
    fn matches_the_definition() {
        let mut s = 7u64;
        for t in 1..40 {
            for len in 1..=t {
                let curve: Vec<f64> = (0..len)
                    .map(|_| {
                        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                        ((s >> 40) % 7) as f64 // small range: many ties
                    })
                    .collect();
                let q = score_matrix(&[&curve], t).unwrap();
                assert_eq!(q.column(0).to_vec(), naive(&curve, t), "t={t} len={len}");
            }
        }
    }

    /// The AVX2 path (four blocks per register) gives the portable path's maxima bit for
    /// bit: every width modulo 4, block counts around multiples of four, ties, NaNs and
    /// signed zeros.
    #[test]
    fn avx2_blocks_are_the_portable_maxima_bit_for_bit() {
        if !std::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut s = 11u64;
        let specials = [f64::NAN, -0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY];
        for w in [1usize, 2, 3, 4, 5, 6, 7, 8, 9, 13, 64, 101] {
            for blocks in [1usize, 3, 4, 5, 8, 9, 13] {
                let len = w * blocks + (w / 3);
                let curve: Vec<f64> = (0..len)
                    .map(|_| {
                        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                        match (s >> 33) % 23 {
                            k @ 0..=4 => specials[k as usize],
                            k => ((s >> 40) % 5) as f64 - k as f64 % 2.0,
                        }
                    })
                    .collect();
                let t = len + w - 1;
                for first in [0, w / 2, w + 1].into_iter().filter(|&f| f < t) {
                    let rows = t - first;
                    let (mut m, mut r) = (CoveringMax::default(), CoveringMax::default());
                    let fast = m.run(&curve, w, first, rows).to_vec();
                    let plain = r.run_with::<false, true>(&curve, w, first, rows).0.to_vec();
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        bits(&fast),
                        bits(&plain),
                        "w {w}, blocks {blocks}, first {first}"
                    );
                }
            }
        }
    }

    #[test]
    fn chunk_boundaries_do_not_matter() {
        let t = 3 * CHUNK + 17;
        let curve: Vec<f64> = (0..t - 999).map(|n| ((n * 7919) % 1013) as f64).collect();
        let q = score_matrix(&[&curve], t).unwrap();
        let want = naive_fast(&curve, t);
        assert_eq!(q.column(0).to_vec(), want);
    }

    #[test]
    fn windows_wider_than_a_chunk() {
        // Chunks grow to the window width; every chunk start is a different alignment.
        let t = 2 * CHUNK + 4321;
        for len in [1, 7, CHUNK / 3, t - CHUNK - 5] {
            let curve: Vec<f64> = (0..len).map(|n| ((n * 7919) % 1013) as f64).collect();
            let q = score_matrix(&[&curve], t).unwrap();
            assert_eq!(q.column(0).to_vec(), naive_fast(&curve, t), "len={len}");
            let rows = score_rows(&[&curve], t, 12345..t - 99).unwrap();
            assert_eq!(
                rows.column(0).to_vec(),
                naive_fast(&curve, t)[12345..t - 99].to_vec()
            );
        }
    }

    fn naive_fast(curve: &[f64], t: usize) -> Vec<f64> {
        CoveringMax::default()
            .run(curve, t - curve.len() + 1, 0, t)
            .to_vec()
    }

    #[test]
    fn rejects_bad_lengths() {
        assert!(score_matrix(&[&[]], 3).is_err());
        assert!(score_matrix(&[&[1.0, 2.0]], 1).is_err());
    }
}
