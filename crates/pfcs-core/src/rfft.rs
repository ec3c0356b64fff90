//! Real FFTs of even length `n` as complex FFTs of `n / 2` (rustfft), with the step that
//! packs and unpacks the real signal vectorised.
//!
//! The algorithm, twiddle factors and order of operations are realfft's
//! (`RealToComplexEven`, `ComplexToRealEven`), so the numbers are realfft's bit for bit
//! (tested); realfft's scalar loops for that step were a quarter of the transforms' time.

use std::sync::{Arc, Mutex, OnceLock};

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

/// Forward and inverse real FFTs of one even size.
pub(crate) struct RealFft {
    n: usize,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    /// `e^{-2πik/n} / 2` for `k = 1 .. n/4` (realfft's forward twiddles).
    forward_twiddles: Vec<Complex<f64>>,
    /// `e^{2πik/n}` for the same `k` (its inverse twiddles).
    inverse_twiddles: Vec<Complex<f64>>,
}

/// realfft's twiddle `e^{-2πi index / len}`, computed as it does.
fn twiddle(index: usize, len: usize) -> Complex<f64> {
    let angle = -2f64 * std::f64::consts::PI / len as f64 * index as f64;
    Complex::new(angle.cos(), angle.sin())
}

impl RealFft {
    /// The transforms of size `n` (even), planned once per process and size: planning
    /// computes twiddle factors, which costs as much as several transforms.
    pub(crate) fn of_size(n: usize) -> Arc<RealFft> {
        /// The planner (which caches rustfft's plans) and every size planned so far.
        type Plans = (FftPlanner<f64>, Vec<Arc<RealFft>>);
        static PLANS: OnceLock<Mutex<Plans>> = OnceLock::new();
        let plans = PLANS.get_or_init(|| Mutex::new((FftPlanner::new(), Vec::new())));
        // A poisoned lock only means another thread panicked while planning; what is
        // cached is still valid.
        let mut guard = match plans.lock() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        };
        let (planner, done) = &mut *guard;
        if let Some(p) = done.iter().find(|p| p.n == n) {
            return p.clone();
        }
        assert!(n % 2 == 0 && n >= 2, "real FFT sizes are even");
        let count = if n % 4 == 0 { n / 4 } else { n / 4 + 1 };
        let plan = Arc::new(RealFft {
            n,
            forward: planner.plan_fft_forward(n / 2),
            inverse: planner.plan_fft_inverse(n / 2),
            forward_twiddles: (1..count).map(|i| twiddle(i, n) * 0.5).collect(),
            inverse_twiddles: (1..count).map(|i| twiddle(i, n).conj()).collect(),
        });
        done.push(plan.clone());
        plan
    }

    /// Complex values of scratch that [`RealFft::forward`] and [`RealFft::inverse`] need.
    pub(crate) fn scratch_len(&self) -> usize {
        self.forward
            .get_outofplace_scratch_len()
            .max(self.inverse.get_outofplace_scratch_len())
    }

    /// `output` (`n / 2 + 1` bins) = the spectrum of `input` (`n` values, overwritten).
    pub(crate) fn forward(
        &self,
        input: &mut [f64],
        output: &mut [Complex<f64>],
        scratch: &mut [Complex<f64>],
    ) {
        let half = self.n / 2;
        assert!(input.len() == self.n && output.len() == half + 1);
        // SAFETY: Complex<f64> is two f64 (repr(C)), so n values are n / 2 complex ones.
        let packed = unsafe {
            std::slice::from_raw_parts_mut(input.as_mut_ptr() as *mut Complex<f64>, half)
        };
        self.forward
            .process_outofplace_with_scratch(packed, &mut output[..half], scratch);
        let first = output[0];
        output[0] = Complex::new(first.re + first.im, 0.0);
        output[half] = Complex::new(first.re - first.im, 0.0);
        let pairs = self.pairs();
        unpack(&mut output[..half], &self.forward_twiddles[..pairs]);
        if half % 2 == 0 {
            output[half / 2].im = -output[half / 2].im;
        }
    }

    /// `output` (`n` values) = the real signal of the spectrum `input` (`n / 2 + 1` bins,
    /// overwritten; the imaginary parts of its first and last bins are taken as zero).
    pub(crate) fn inverse(
        &self,
        input: &mut [Complex<f64>],
        output: &mut [f64],
        scratch: &mut [Complex<f64>],
    ) {
        let half = self.n / 2;
        assert!(input.len() == half + 1 && output.len() == self.n);
        input[0].im = 0.0;
        input[half].im = 0.0;
        let (first, last) = (input[0], input[half]);
        let (sum, diff) = (first + last, first - last);
        input[0] = Complex::new(sum.re - sum.im, diff.re - diff.im);
        let pairs = self.pairs();
        pack(&mut input[..half], &self.inverse_twiddles[..pairs]);
        if half % 2 == 0 {
            let c = input[half / 2];
            input[half / 2] = (c + c).conj();
        }
        // SAFETY: as in `forward`.
        let packed = unsafe {
            std::slice::from_raw_parts_mut(output.as_mut_ptr() as *mut Complex<f64>, half)
        };
        self.inverse
            .process_outofplace_with_scratch(&mut input[..half], packed, scratch);
    }

    /// The pairs of bins `(k, n/2 - k)`, `k >= 1`, that the twiddle loops combine.
    fn pairs(&self) -> usize {
        let half = self.n / 2;
        // realfft zips the twiddles with bins 1 .. half.div_ceil(2) and, reversed, with
        // half.div_ceil(2) .. half: the shortest of the three.
        self.forward_twiddles
            .len()
            .min(half.div_ceil(2) - 1)
            .min(half - half.div_ceil(2))
    }
}

/// The forward unpacking of realfft, pair `(k, half - k)` with twiddle `tw[k - 1]`, for
/// `k = 1 ..= tw.len()`; `bins` is the first `half` bins.
fn unpack(bins: &mut [Complex<f64>], tw: &[Complex<f64>]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { twiddle_pairs_avx2::<true>(bins, tw) };
    }
    twiddle_pairs::<true>(bins, tw, 1)
}

/// The inverse packing of realfft, as [`unpack`].
fn pack(bins: &mut [Complex<f64>], tw: &[Complex<f64>]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { twiddle_pairs_avx2::<false>(bins, tw) };
    }
    twiddle_pairs::<false>(bins, tw, 1)
}

/// realfft's loop over pairs `from ..= tw.len()`: `FORWARD` unpacks a spectrum, else
/// packs one for the inverse.
#[inline(always)]
fn twiddle_pairs<const FORWARD: bool>(bins: &mut [Complex<f64>], tw: &[Complex<f64>], from: usize) {
    let half = bins.len();
    for k in from..=tw.len() {
        let (a, b) = (bins[k], bins[half - k]);
        let (sum, diff) = (a + b, a - b);
        let t = tw[k - 1];
        let real = sum.im * t.re + diff.re * t.im;
        let imag = sum.im * t.im - diff.re * t.re;
        if FORWARD {
            let (half_sum_re, half_diff_im) = (0.5 * sum.re, 0.5 * diff.im);
            bins[k] = Complex::new(half_sum_re + real, half_diff_im + imag);
            bins[half - k] = Complex::new(half_sum_re - real, imag - half_diff_im);
        } else {
            bins[k] = Complex::new(sum.re - real, diff.im - imag);
            bins[half - k] = Complex::new(sum.re + real, -imag - diff.im);
        }
    }
}

/// [`twiddle_pairs`] two pairs at a time: bins `k, k + 1` in one register, `half - k,
/// half - k - 1` in another (its halves swapped). Per lane the same products, sums and
/// differences in the same order (a negation is exact, `x + (-y)` is `x - y`), so the
/// same numbers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn twiddle_pairs_avx2<const FORWARD: bool>(bins: &mut [Complex<f64>], tw: &[Complex<f64>]) {
    use std::arch::x86_64::*;
    let half = bins.len();
    let pairs = tw.len();
    // Pairs k and k + 1 with k + 1 <= pairs; their bins are distinct since 2 * pairs < half.
    assert!(2 * pairs < half);
    let done = pairs / 2 * 2;
    let (bp, tp) = (bins.as_mut_ptr() as *mut f64, tw.as_ptr() as *const f64);
    // SAFETY: for k <= pairs - 1, bins k, k + 1 and half - k - 1, half - k are within
    // `bins` (2 * pairs < half) and twiddles k - 1, k within `tw`.
    unsafe {
        let odd_sign = _mm256_set_pd(-0.0, 0.0, -0.0, 0.0);
        for pair in 0..done / 2 {
            let k = 1 + 2 * pair;
            let a = _mm256_loadu_pd(bp.add(2 * k));
            let r = _mm256_loadu_pd(bp.add(2 * (half - k - 1)));
            let b = _mm256_permute2f128_pd(r, r, 0x01);
            let t = _mm256_loadu_pd(tp.add(2 * (k - 1)));
            let (sum, diff) = (_mm256_add_pd(a, b), _mm256_sub_pd(a, b));
            // [sum.im·t.re, sum.im·t.im] and [diff.re·t.im, diff.re·t.re] per pair.
            let p1 = _mm256_mul_pd(_mm256_permute_pd(sum, 0b1111), t);
            let p2 = _mm256_mul_pd(_mm256_movedup_pd(diff), _mm256_permute_pd(t, 0b0101));
            // [real, imag] = [p1.0 + p2.0, p1.1 - p2.1].
            let q = _mm256_add_pd(p1, _mm256_xor_pd(p2, odd_sign));
            // [sum.re, diff.im]
            let v = _mm256_blend_pd(sum, diff, 0b1010);
            let (lo, hi) = if FORWARD {
                let h = _mm256_mul_pd(_mm256_set1_pd(0.5), v);
                (
                    _mm256_add_pd(h, q),
                    _mm256_blend_pd(_mm256_sub_pd(h, q), _mm256_sub_pd(q, h), 0b1010),
                )
            } else {
                let neg_q = _mm256_xor_pd(q, _mm256_set1_pd(-0.0));
                (
                    _mm256_sub_pd(v, q),
                    _mm256_blend_pd(_mm256_add_pd(v, q), _mm256_sub_pd(neg_q, v), 0b1010),
                )
            };
            _mm256_storeu_pd(bp.add(2 * k), lo);
            _mm256_storeu_pd(
                bp.add(2 * (half - k - 1)),
                _mm256_permute2f128_pd(hi, hi, 0x01),
            );
        }
    }
    twiddle_pairs::<FORWARD>(bins, tw, done + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_data::lcg;
    use realfft::RealFftPlanner;

    #[test]
    fn realffts_numbers_bit_for_bit() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let cbits = |v: &[Complex<f64>]| {
            v.iter()
                .flat_map(|c| [c.re.to_bits(), c.im.to_bits()])
                .collect::<Vec<_>>()
        };
        let mut planner = RealFftPlanner::<f64>::new();
        for n in [
            2usize, 4, 6, 8, 10, 12, 14, 16, 18, 22, 24, 48, 96, 100, 1000, 1024, 6144, 8192,
        ] {
            let ours = RealFft::of_size(n);
            let (r2c, c2r) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
            let mut scratch = vec![Complex::default(); ours.scratch_len()];
            let x = lcg(n as u64, n);
            let (mut a, mut b) = (x.clone(), x.clone());
            let mut spec_ours = vec![Complex::default(); n / 2 + 1];
            let mut spec_theirs = r2c.make_output_vec();
            ours.forward(&mut a, &mut spec_ours, &mut scratch);
            r2c.process(&mut b, &mut spec_theirs).unwrap();
            assert_eq!(cbits(&spec_ours), cbits(&spec_theirs), "forward n={n}");
            // A spectrum with rounding in the first and last imaginary parts, as the
            // correlation's products have: cleared first by both.
            let mut s1 = spec_ours.clone();
            s1.iter_mut()
                .zip(lcg(7, n + 2).chunks(2))
                .for_each(|(c, r)| *c += Complex::new(r[0], r[1]));
            s1[0].im = 0.0;
            s1[n / 2].im = 0.0;
            let mut s2 = s1.clone();
            let (mut y1, mut y2) = (vec![0.0; n], vec![0.0; n]);
            ours.inverse(&mut s1, &mut y1, &mut scratch);
            c2r.process(&mut s2, &mut y2).unwrap();
            assert_eq!(bits(&y1), bits(&y2), "inverse n={n}");
        }
    }

    #[test]
    fn avx2_pairs_are_the_scalar_pairs_bit_for_bit() {
        // Signed zeros, ties and huge values in the bins, every pair count mod 2. (Not
        // infinities: where inf - inf makes a NaN, its sign bit may differ, which nothing
        // reads; the transforms see finite, validated data.)
        let specials = [0.0, -0.0, 1.0, -1.0, 0.5, 1e300, -1e300, 3.0];
        for half in [3usize, 4, 5, 6, 7, 8, 9, 16, 17, 64] {
            let pairs = half.div_ceil(2) - 1;
            let pairs = pairs.min(half - half.div_ceil(2));
            let tw: Vec<Complex<f64>> = (1..=pairs).map(|i| twiddle(i, 2 * half) * 0.5).collect();
            let mut s = half as u64;
            let bins: Vec<Complex<f64>> = (0..half)
                .map(|_| {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                    let pick = |s: u64| specials[(s >> 40) as usize % specials.len()];
                    Complex::new(pick(s), pick(s >> 7))
                })
                .collect();
            for forward in [true, false] {
                let (mut fast, mut plain) = (bins.clone(), bins.clone());
                if forward {
                    unpack(&mut fast, &tw);
                    twiddle_pairs::<true>(&mut plain, &tw, 1);
                } else {
                    pack(&mut fast, &tw);
                    twiddle_pairs::<false>(&mut plain, &tw, 1);
                }
                let cbits = |v: &[Complex<f64>]| {
                    v.iter()
                        .flat_map(|c| [c.re.to_bits(), c.im.to_bits()])
                        .collect::<Vec<_>>()
                };
                assert_eq!(cbits(&fast), cbits(&plain), "half {half} forward {forward}");
            }
        }
    }
}
