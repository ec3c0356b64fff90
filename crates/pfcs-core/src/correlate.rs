//! Sliding similarity curves: the direct definition and an exact FFT overlap-save path.
//!
//! The FFT path transforms the demonstration once per block and reuses that spectrum for
//! every sub-task; dimensions are summed in the frequency domain, so one inverse FFT per
//! block and sub-task gives the whole correlation. Blocks are independent, so they run in
//! parallel and every output is computed by the same operations whatever the thread count.

use std::fmt;
use std::mem::MaybeUninit;
use std::str::FromStr;
use std::sync::Arc;

use ndarray::{ArrayView2, CowArray, Ix2};
use rayon::prelude::*;
use rustfft::num_complex::Complex;

use crate::cancel::Cancel;
use crate::check::check_lengths;
use crate::error::{Error, Result};
use crate::metric::{unit_tangents, Correlated, Metric, Scan, Shift};
use crate::pool::in_pool;
use crate::rfft::RealFft;

/// How similarity curves are computed. Both methods give the same numbers to rounding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// The cheaper of the two by a cost model of `T`, `t` and `d` (the default).
    #[default]
    Auto,
    /// The definition, `O(T t d)` per sub-task.
    Direct,
    /// FFT overlap-save, `O(T d log t)` per sub-task.
    Fft,
}

impl Method {
    /// The names [`Method::from_str`] accepts.
    pub const NAMES: &'static [&'static str] = &["auto", "direct", "fft"];

    /// The lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Direct => "direct",
            Method::Fft => "fft",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = Error;
    /// Parses "auto", "direct" or "fft" (any case).
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Method::Auto),
            "direct" => Ok(Method::Direct),
            "fft" => Ok(Method::Fft),
            _ => Err(Error::UnknownName {
                kind: "method",
                given: s.into(),
                valid: Self::NAMES,
            }),
        }
    }
}

// Cost model, in nanoseconds on one core, fitted to `pfcs.similarity` timings over
// T = 2e4..2e5, d = 1..7, t = 2..128 (`python benches/harness.py --quick` checks it): one
// multiply-add of the direct sum and the fixed cost of one direct output; one `n log2 n`
// unit of a real FFT and the fixed cost of one transform call; one complex multiply-add in
// the spectrum; one sample of a block's own work (filling, energy, post-processing). The
// direct per-output constant was raised from 4 to 12 after the FFT path's block work got
// cheaper (issue 4: measured by the harness's `auto` group, the FFT path is now at least
// as fast down to t = 2 at T = 1e4..1e5; direct still wins on tiny inputs).
const DIRECT_NS: f64 = 0.28;
const DIRECT_OUT_NS: f64 = 12.0;
const FFT_NS: f64 = 0.45;
const CALL_NS: f64 = 300.0;
const CMUL_NS: f64 = 0.9;
const POST_NS: f64 = 1.5;

/// Curves for validated input: one per sub-task, of length `T - t_i + 1`.
pub(crate) fn curves(
    metric: Metric,
    x: ArrayView2<f64>,
    ys: &[ArrayView2<f64>],
    method: Method,
    scan: &Scan,
    cancel: &Cancel,
) -> Vec<Vec<f64>> {
    in_pool(|| {
        let c = Correlator::new(metric, x, ys, method, scan).polling(cancel);
        c.compute(0..c.longest())
    })
}

/// One call's correlation set-up, so that curves can be computed piece by piece (the
/// labels-only path) with exactly the numbers of the whole computation.
pub(crate) struct Correlator<'a> {
    metric: Metric,
    x: ArrayView2<'a, f64>,
    ys: &'a [ArrayView2<'a, f64>],
    /// Curve length of each sub-task.
    lens: Vec<usize>,
    fft: Option<FftSetup>,
    /// Polled every block (FFT) or every few outputs (direct); once cancelled, the rest of
    /// the curves is left zero and the caller returns [`Error::Interrupted`].
    cancel: Cancel,
}

/// What the FFT path shares between blocks.
struct FftSetup {
    shift: Shift,
    subs: Vec<Correlated>,
    /// Per sub-task `d` conjugated spectra of `n / 2 + 1` bins, one after the other; empty
    /// when `inline`.
    spectra: Vec<Complex<f64>>,
    /// One block on one thread (small calls): each sub-task's spectra are made just before
    /// its correlation, in the worker's scratch, instead of all up front: used from cache,
    /// not written out and read back (a megabyte at the table-setting task).
    inline: bool,
    kernel: BlockKernel,
    step: usize,
}

impl<'a> Correlator<'a> {
    pub(crate) fn new(
        metric: Metric,
        x: ArrayView2<'a, f64>,
        ys: &'a [ArrayView2<'a, f64>],
        method: Method,
        scan: &Scan,
    ) -> Self {
        let d = x.ncols();
        let v_len = metric.transformed_len(x.nrows());
        let u_lens: Vec<usize> = ys
            .iter()
            .map(|y| metric.transformed_len(y.nrows()))
            .collect();
        let lens = u_lens.iter().map(|&t| v_len - t + 1).collect();
        let use_fft = Plan::of(v_len, &u_lens, d, method).method == Method::Fft;
        let fft = use_fft.then(|| in_pool(|| FftSetup::new(metric, x, ys, scan)));
        Correlator {
            metric,
            x,
            ys,
            lens,
            fft,
            cancel: Cancel::never(),
        }
    }

    /// The correlator, stopping early once `cancel` is cancelled.
    pub(crate) fn polling(mut self, cancel: &Cancel) -> Self {
        self.cancel = cancel.clone();
        self
    }

    /// The longest curve.
    pub(crate) fn longest(&self) -> usize {
        self.lens.iter().copied().max().unwrap_or(0)
    }

    /// Offsets where a piece may start: pieces aligned to FFT blocks give the same numbers
    /// as the whole curve.
    pub(crate) fn unit(&self) -> usize {
        self.fft.as_ref().map_or(1, |f| f.step)
    }

    /// Every curve at offsets `range` (each clipped to its own length; `range.start` a
    /// multiple of [`Correlator::unit`]).
    pub(crate) fn compute(&self, range: std::ops::Range<usize>) -> Vec<Vec<f64>> {
        in_pool(|| match &self.fft {
            Some(f) => f.compute(self.metric, self.x, &self.lens, range, &self.cancel),
            None => direct_curves(self.metric, self.x, self.ys, range, &self.cancel),
        })
    }
}

/// How a call computes its curves, decided before any work: the method (Auto resolved by
/// the cost model) and, for the FFT, the block size and count. [`plan`] tells it without
/// computing anything, so that benchmarks and users see what Auto does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// [`Method::Direct`] or [`Method::Fft`], never Auto.
    pub method: Method,
    /// FFT block size in samples (0 for the direct method).
    pub block: usize,
    /// FFT blocks over the demonstration (0 for the direct method).
    pub blocks: usize,
    /// The cost model's time of the direct method and of the FFT at that block size, in
    /// nanoseconds on one core.
    pub direct_ns: f64,
    /// See `direct_ns`.
    pub fft_ns: f64,
}

impl Plan {
    /// For validated lengths of the transformed demonstration and sub-tasks.
    fn of(v_len: usize, u_lens: &[usize], d: usize, method: Method) -> Plan {
        let (block, fft_ns) = fft_block(v_len, u_lens, d);
        let direct_ns = direct_cost(v_len, u_lens, d);
        let method = match method {
            Method::Auto if fft_ns < direct_ns => Method::Fft,
            Method::Auto => Method::Direct,
            m => m,
        };
        let (block, blocks) = if method == Method::Fft {
            (block, block_count(v_len, u_lens, block))
        } else {
            (0, 0)
        };
        Plan {
            method,
            block,
            blocks,
            direct_ns,
            fft_ns,
        }
    }
}

/// The [`Plan`] of a segmentation of a `demo_len x d` demonstration by sub-tasks of
/// `subtask_lens` samples (errors: the shapes [`crate::Segmenter::segment`] refuses).
///
/// ```
/// use pfcs_core::{plan, Method, Metric};
/// let p = plan(Metric::Sse, 1_000_000, &[2000; 5], 3, Method::Auto).unwrap();
/// assert_eq!(p.method, Method::Fft);
/// assert!(p.block >= 2000 && p.blocks * (p.block - 1999) >= 1_000_000 - 1999);
/// ```
pub fn plan(
    metric: Metric,
    demo_len: usize,
    subtask_lens: &[usize],
    d: usize,
    method: Method,
) -> Result<Plan> {
    check_lengths(metric, demo_len, d, subtask_lens)?;
    let v_len = metric.transformed_len(demo_len);
    let u_lens: Vec<usize> = subtask_lens
        .iter()
        .map(|&t| metric.transformed_len(t))
        .collect();
    Ok(Plan::of(v_len, &u_lens, d, method))
}

/// Predicted time of the direct method, in nanoseconds.
pub(crate) fn direct_cost(v_len: usize, u_lens: &[usize], d: usize) -> f64 {
    u_lens
        .iter()
        .map(|&t| (v_len - t + 1) as f64 * (DIRECT_OUT_NS + (t * d) as f64 * DIRECT_NS))
        .sum()
}

/// The FFT block size with the least predicted time, and that time in nanoseconds.
///
/// Candidates are the powers of two from twice the longest sub-task (the first engine's
/// sizes) and, from [`SMOOTH_MIN`] up, every size `2^a·3^b` (`b <= 2`) that leaves a few
/// outputs per block: rustfft is as fast per `n log n` on those, and a block that fits the
/// sub-tasks closely saves up to a third of the work (table-setting: 6144 instead of 8192).
pub(crate) fn fft_block(v_len: usize, u_lens: &[usize], d: usize) -> (usize, f64) {
    let t_max = u_lens.iter().copied().max().unwrap_or(1);
    let m = u_lens.len() as f64;
    let mut best = (0, f64::INFINITY);
    // Up to one block for everything.
    let pow2 = (2 * t_max).next_power_of_two().max(16);
    let smooth = (t_max + t_max / 8 + 1).max(SMOOTH_MIN);
    let hi = (v_len + t_max).next_power_of_two().max(pow2);
    let allowed = |n: &usize| (n.is_power_of_two() && *n >= pow2) || *n >= smooth;
    for n in block_sizes(hi).filter(allowed) {
        let blocks = block_count(v_len, u_lens, n) as f64;
        let nf = n as f64;
        let transform = FFT_NS * size_factor(n) * nf * nf.log2() + CALL_NS;
        let per_block = (d as f64 + m) * transform
            + m * d as f64 * (nf / 2.0 + 1.0) * CMUL_NS
            + (m + d as f64) * nf * POST_NS;
        // Plus the sub-tasks' own spectra, once per call.
        let cost = blocks * per_block + m * d as f64 * transform;
        if cost < best.1 {
            best = (n, cost);
        }
    }
    best
}

/// How many blocks of `n` samples the curves of sub-tasks of `u_lens` samples need.
fn block_count(v_len: usize, u_lens: &[usize], n: usize) -> usize {
    let t_max = u_lens.iter().copied().max().unwrap_or(1);
    let t_min = u_lens.iter().copied().min().unwrap_or(1);
    let step = n - t_max + 1;
    (v_len - t_min + 1)
        .div_ceil(step)
        .min(last_block(v_len, n, step) + 1)
}

/// The first block (starting at `b·step`) whose `n` samples reach the end of a transformed
/// demonstration of `v_len` samples: it computes every offset from its start on.
fn last_block(v_len: usize, n: usize, step: usize) -> usize {
    v_len.saturating_sub(n).div_ceil(step)
}

/// rustfft's time per `n log2 n` relative to a power of two: sizes with a factor 3 cost
/// about 3 % more, with 9 about 9 % (`cargo run -p pfcs-core --release --example
/// fft_sizes`: 0.149 ns at 16384, 0.154 at 12288, 0.170 at 18432).
fn size_factor(n: usize) -> f64 {
    match n >> n.trailing_zeros() {
        1 => 1.0,
        3 => 1.03,
        _ => 1.09,
    }
}

/// Below this many samples a block's size saves little, and the powers of two are kept
/// (so small inputs have the first engine's rounding).
const SMOOTH_MIN: usize = 1024;

/// The sizes `2^a·3^b` (`a >= 3`, `b <= 2`) up to `hi`, ascending.
fn block_sizes(hi: usize) -> impl Iterator<Item = usize> {
    let mut sizes: Vec<usize> = [1usize, 3, 9]
        .iter()
        .flat_map(|&f| (3..usize::BITS - 4).map(move |a| f << a))
        .filter(|&n| n <= hi)
        .collect();
    sizes.sort_unstable();
    sizes.into_iter()
}

/// The definition: every offset in `range`, every term. Only the rows those windows touch
/// are prepared, so a piece costs what it covers and has the whole computation's numbers.
fn direct_curves(
    metric: Metric,
    x: ArrayView2<f64>,
    ys: &[ArrayView2<f64>],
    range: std::ops::Range<usize>,
    cancel: &Cancel,
) -> Vec<Vec<f64>> {
    let d = x.ncols();
    let t = x.nrows();
    let t_max = ys.iter().map(|y| y.nrows()).max().unwrap_or(1);
    // Windows at offsets lo..hi read samples lo .. hi + t_i - 1 (COS: one more for the
    // last tangent, which the sample count already includes).
    let rows = range.start.min(t)..(range.end + t_max - 1).min(t);
    let v = prepared(metric, x.slice(ndarray::s![rows.clone(), ..]));
    let v_flat = flat(&v);
    ys.iter()
        .map(|y| {
            let u = prepared(metric, *y);
            let u_flat = flat(&u);
            let width = u_flat.len();
            let len = t - y.nrows() + 1;
            let (lo, hi) = (range.start.min(len), range.end.min(len));
            let mut out = vec![0.0; hi - lo];
            let every = Cancel::every(width);
            out.par_chunks_mut(4096).enumerate().for_each(|(c, chunk)| {
                for (q, o) in chunk.iter_mut().enumerate() {
                    if q % every == 0 && cancel.is_cancelled() {
                        return; // the rest stays zero: the caller reports the interruption
                    }
                    let n = (lo - rows.start + c * 4096 + q) * d;
                    *o = window_sum(metric, &u_flat, &v_flat[n..n + width]);
                }
            });
            out
        })
        .collect()
}

/// What the direct sum runs over: the rows themselves (COS: their unit tangents), row-major.
fn prepared(metric: Metric, a: ArrayView2<'_, f64>) -> CowArray<'_, f64, Ix2> {
    match metric {
        Metric::Cos => unit_tangents(a).into(),
        _ if a.is_standard_layout() => a.into(),
        _ => a.as_standard_layout().into_owned().into(),
    }
}

/// A row-major array as one slice (borrowed where it already is one).
fn flat<'a>(a: &'a CowArray<f64, Ix2>) -> std::borrow::Cow<'a, [f64]> {
    match a.as_slice() {
        Some(s) => s.into(),
        None => a.iter().copied().collect::<Vec<_>>().into(),
    }
}

/// `Σ_p SIM` over a flattened window, in eight fixed lanes (vectorisable, deterministic).
#[inline]
pub(crate) fn window_sum(metric: Metric, u: &[f64], v: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 8];
    let (uc, vc) = (u.chunks_exact(8), v.chunks_exact(8));
    let (ur, vr) = (uc.remainder(), vc.remainder());
    match metric {
        Metric::Sse => {
            for (a, b) in uc.zip(vc) {
                for l in 0..8 {
                    let e = a[l] - b[l];
                    lanes[l] += e * e;
                }
            }
            let tail: f64 = ur.iter().zip(vr).map(|(a, b)| (a - b) * (a - b)).sum();
            -(lanes.iter().sum::<f64>() + tail)
        }
        Metric::Ccs | Metric::Cos => {
            for (a, b) in uc.zip(vc) {
                for l in 0..8 {
                    lanes[l] += a[l] * b[l];
                }
            }
            let tail: f64 = ur.iter().zip(vr).map(|(a, b)| a * b).sum();
            lanes.iter().sum::<f64>() + tail
        }
    }
}

impl FftSetup {
    /// Shift, sub-task spectra and plans for overlap-save blocks sized to the sub-tasks.
    fn new(metric: Metric, x: ArrayView2<f64>, ys: &[ArrayView2<f64>], scan: &Scan) -> Self {
        let d = x.ncols();
        let shift = metric.shift(scan);
        let subs: Vec<Correlated> = ys
            .par_iter()
            .zip(&scan.subtasks)
            .map(|(y, stats)| metric.correlated(*y, stats, &shift))
            .collect();
        let v_len = metric.transformed_len(x.nrows());
        let u_lens: Vec<usize> = subs.iter().map(|s| s.u.nrows()).collect();
        let t_max = u_lens.iter().copied().max().unwrap_or(1);
        let (n, _) = fft_block(v_len, &u_lens, d);
        let h = n / 2 + 1;
        let kernel = BlockKernel {
            fft: RealFft::of_size(n),
            n,
            d,
        };
        let step = n - t_max + 1;
        let inline = last_block(v_len, n, step) == 0 && rayon::current_num_threads() == 1;
        if inline {
            return FftSetup {
                shift,
                subs,
                spectra: Vec::new(),
                inline,
                kernel,
                step,
            };
        }
        // Conjugated spectra of every sub-task and dimension (correlation is conj(U)·V),
        // `d` runs of `h` per sub-task; one task per (sub-task, dimension).
        // Transformed in the worker's scratch and written conjugated, so the megabytes of
        // spectra are written once, never zeroed first.
        let total = subs.len() * d * h;
        let mut spectra: Vec<Complex<f64>> = Vec::with_capacity(total);
        let tasks = spectra.spare_capacity_mut()[..total]
            .par_chunks_mut(h)
            .enumerate();
        kernel.for_each_with_scratch(tasks, |scr, (c, dst)| {
            let spec = &mut scr.spec[..h];
            kernel.subtask_spectrum(
                &subs[c / d].u,
                c % d,
                &mut scr.cols[..n],
                spec,
                &mut scr.fft,
            );
            write_conj(dst, spec);
        });
        // SAFETY: the chunks of `h` cover all `total` values, and each chunk's task wrote
        // every value of it (`spec` has `h` bins).
        unsafe { spectra.set_len(total) };
        FftSetup {
            shift,
            subs,
            spectra,
            inline,
            kernel,
            step,
        }
    }

    /// Overlap-save over the blocks covering `range`. Block `b` starts at sample `b·step`
    /// and yields offsets `b·step .. (b+1)·step`, except the last block (the first that
    /// reaches the end of the demonstration), which yields every offset from its start on:
    /// a block holding all remaining samples has every remaining window whole. Which block
    /// computes an offset depends on the offset alone, so a piece has the whole
    /// computation's numbers.
    fn compute(
        &self,
        metric: Metric,
        x: ArrayView2<f64>,
        lens: &[usize],
        range: std::ops::Range<usize>,
        cancel: &Cancel,
    ) -> Vec<Vec<f64>> {
        let (n, d, step) = (self.kernel.n, self.kernel.d, self.step);
        let h = n / 2 + 1;
        let v_len = metric.transformed_len(x.nrows());
        let last = last_block(v_len, n, step);
        let block_of = |at: usize| (at / step).min(last);
        let first_block = block_of(range.start);
        let sizes: Vec<usize> = lens
            .iter()
            .map(|&l| range.end.min(l).saturating_sub(range.start.min(l)))
            .collect();
        // Written whole below before their lengths are set: no zeroing pass.
        let mut curves: Vec<Vec<f64>> = sizes.iter().map(|&l| Vec::with_capacity(l)).collect();
        let end = range.start + sizes.iter().copied().max().unwrap_or(0);
        let blocks = block_of(end.max(1) - 1).max(first_block) - first_block + 1;
        // Per block: (sub-task, offset in the block, the piece of its curve to write).
        type Piece<'c> = (usize, usize, &'c mut [MaybeUninit<f64>]);
        let mut work: Vec<Vec<Piece>> = (0..blocks).map(|_| Vec::new()).collect();
        for (i, (curve, &size)) in curves.iter_mut().zip(&sizes).enumerate() {
            // Split at block boundaries; remember where each piece starts in its block.
            let mut rest: &mut [MaybeUninit<f64>] = &mut curve.spare_capacity_mut()[..size];
            let mut at = range.start;
            while !rest.is_empty() {
                let b = block_of(at);
                let take = if b == last {
                    rest.len()
                } else {
                    ((b + 1) * step - at).min(rest.len())
                };
                let (head, tail) = std::mem::take(&mut rest).split_at_mut(take);
                work[b - first_block].push((i, at - b * step, head));
                rest = tail;
                at += take;
            }
        }
        let needs_energy = self.subs.iter().any(|s| s.energy);
        let kernel = &self.kernel;
        let blocks = work
            .into_par_iter()
            .enumerate()
            .filter(|(_, w)| !w.is_empty());
        kernel.for_each_with_scratch(blocks, |scr, (b, outputs)| {
            if cancel.is_cancelled() {
                return; // its pieces stay unwritten: the curves are dropped below
            }
            let start = (first_block + b) * step;
            let len = n.min(v_len - start);
            metric.fill_columns(x, &self.shift, start, len, &mut scr.cols, n);
            if len < n {
                for col in scr.cols.chunks_exact_mut(n) {
                    col[len..].fill(0.0);
                }
            }
            if needs_energy {
                scr.energy(len);
            }
            kernel.forward(scr);
            for (i, skip, out) in outputs {
                if self.inline {
                    // The block's columns are spent (transformed): room for the sub-task's.
                    let mut conj = std::mem::take(&mut scr.conj);
                    conj.resize(d * h, Complex::default());
                    for (j, spec) in conj.chunks_exact_mut(h).enumerate() {
                        let buf = &mut scr.cols[..n];
                        kernel.subtask_spectrum(&self.subs[i].u, j, buf, spec, &mut scr.fft);
                        spec.iter_mut().for_each(|c| c.im = -c.im);
                    }
                    kernel.correlate(scr, &conj);
                    scr.conj = conj;
                } else {
                    kernel.correlate(scr, &self.spectra[i * d * h..(i + 1) * d * h]);
                }
                self.subs[i].finish(scr, n, skip, out);
            }
        });
        if cancel.is_cancelled() {
            // Some blocks were skipped (a block that saw the flag set implies this load sees
            // it too: the loop's join orders them). Nothing was written to fresh pages for
            // them; the caller reports the interruption.
            return vec![Vec::new(); curves.len()];
        }
        for (curve, size) in curves.iter_mut().zip(sizes) {
            // SAFETY: the pieces above split every curve's first `size` values among the
            // blocks, and `finish` writes every value of its piece (no block was skipped:
            // the flag, checked above after every block ran, was not set).
            unsafe { curve.set_len(size) };
        }
        curves
    }
}

impl Correlated {
    /// The curve from the block's correlation in `s.real`, at block offsets `skip ..`, into
    /// every value of `out` (compiled for AVX2 too, like [`spectral_sum`]: the same numbers
    /// on every CPU).
    #[inline(never)]
    fn finish(&self, s: &Scratch, n: usize, skip: usize, out: &mut [MaybeUninit<f64>]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked on the line above.
            return unsafe { self.finish_avx2(s, n, skip, out) };
        }
        self.finish_portable(s, n, skip, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn finish_avx2(&self, s: &Scratch, n: usize, skip: usize, out: &mut [MaybeUninit<f64>]) {
        self.finish_portable(s, n, skip, out)
    }

    #[inline(always)]
    fn finish_portable(&self, s: &Scratch, n: usize, skip: usize, out: &mut [MaybeUninit<f64>]) {
        let (scale, offset, unscale) = (self.scale / n as f64, self.offset, self.unscale);
        let len = out.len();
        let real = &s.real[skip..skip + len];
        if self.energy {
            let t = self.u.nrows();
            let (hi, lo) = (&s.energy_hi, &s.energy_lo);
            let (hi_a, hi_b) = (&hi[skip..skip + len], &hi[skip + t..skip + t + len]);
            let (lo_a, lo_b) = (&lo[skip..skip + len], &lo[skip + t..skip + t + len]);
            let windows = hi_a.iter().zip(hi_b).zip(lo_a.iter().zip(lo_b));
            for ((o, &r), ((&ha, &hb), (&la, &lb))) in out.iter_mut().zip(real).zip(windows) {
                let w = (hb - ha) + (lb - la);
                o.write((scale * r + offset - w) * unscale);
            }
        } else {
            for (o, &r) in out.iter_mut().zip(real) {
                o.write((scale * r + offset) * unscale);
            }
        }
    }
}

/// The FFT plans shared by every block.
struct BlockKernel {
    fft: Arc<RealFft>,
    n: usize,
    d: usize,
}

/// One worker's buffers, reused from block to block and from call to call.
struct Scratch {
    n: usize,
    d: usize,
    /// The block's `d` columns, transformed in place (the FFT uses its input as scratch).
    cols: Vec<f64>,
    spec: Vec<Complex<f64>>,
    acc: Vec<Complex<f64>>,
    real: Vec<f64>,
    energy_hi: Vec<f64>,
    energy_lo: Vec<f64>,
    fft: Vec<Complex<f64>>,
    /// A sub-task's conjugated spectra, for `FftSetup::inline` (empty otherwise).
    conj: Vec<Complex<f64>>,
}

/// Scratch larger than this is made per rayon job and dropped, not kept in a thread for the
/// next call (small calls are the ones that would spend their time faulting in fresh
/// pages; large ones amortise it, and should not leave it behind).
const KEEP_SCRATCH_BYTES: usize = 16 << 20;

thread_local! {
    /// The buffers of the last FFT block size this thread worked on.
    static SCRATCH: std::cell::Cell<Option<Scratch>> = const { std::cell::Cell::new(None) };
}

impl Scratch {
    /// Compensated prefix sums of `‖v_k‖²` over the block's first `len` samples (constant
    /// after), shared by every sub-task: a window's energy is `(hi[b] - hi[a]) + (lo[b] -
    /// lo[a])`.
    #[inline(never)]
    fn energy(&mut self, len: usize) {
        let (n, d) = (self.n, self.d);
        // Per-sample energies first (dimensions in order 0..d), into `real`, which is free.
        let e = &mut self.real[..len];
        e.iter_mut()
            .zip(&self.cols[..len])
            .for_each(|(e, &v)| *e = v * v);
        for j in 1..d {
            let col = &self.cols[j * n..j * n + len];
            e.iter_mut().zip(col).for_each(|(e, &v)| *e += v * v);
        }
        let mut sum = NeumaierSum::default();
        let prefix = self.energy_hi[1..=len]
            .iter_mut()
            .zip(&mut self.energy_lo[1..=len]);
        for ((hi, lo), &e) in prefix.zip(&self.real[..len]) {
            sum.add(e);
            (*hi, *lo) = (sum.sum, sum.comp);
        }
        self.energy_hi[len + 1..].fill(sum.sum);
        self.energy_lo[len + 1..].fill(sum.comp);
    }
}

impl BlockKernel {
    fn scratch(&self) -> Scratch {
        let h = self.n / 2 + 1;
        Scratch {
            n: self.n,
            d: self.d,
            cols: vec![0.0; self.d * self.n],
            spec: vec![Complex::default(); self.d * h],
            acc: vec![Complex::default(); h],
            real: vec![0.0; self.n],
            energy_hi: vec![0.0; self.n + 1],
            energy_lo: vec![0.0; self.n + 1],
            fft: vec![Complex::default(); self.fft.scratch_len()],
            conj: Vec::new(),
        }
    }

    /// `spec` = the spectrum of column `j` of a sub-task's rows `u`, zero-padded to the
    /// block (`buf`, `n` values, is overwritten).
    fn subtask_spectrum(
        &self,
        u: &ndarray::Array2<f64>,
        j: usize,
        buf: &mut [f64],
        spec: &mut [Complex<f64>],
        scratch: &mut [Complex<f64>],
    ) {
        let d = u.ncols();
        match u.as_slice() {
            // Row-major (as `correlated` makes it): column j is every d-th value.
            Some(rows) => buf
                .iter_mut()
                .zip(rows[j..].iter().step_by(d))
                .for_each(|(b, &v)| *b = v),
            None => buf.iter_mut().zip(u.column(j)).for_each(|(b, &v)| *b = v),
        }
        buf[u.nrows()..].fill(0.0);
        self.fft.forward(buf, spec, scratch);
    }

    /// Runs `body` on every item in parallel with a worker's scratch: the one this thread
    /// keeps between calls (see [`SCRATCH`]) when it is small enough to keep, else one made
    /// per rayon job.
    fn for_each_with_scratch<I, F>(&self, items: I, body: F)
    where
        I: ParallelIterator,
        F: Fn(&mut Scratch, I::Item) + Sync + Send,
    {
        let h = self.n / 2 + 1;
        let bytes = 8 * (self.d * self.n + 3 * (self.n + 1))
            + 16 * ((self.d + 1) * h + self.fft.scratch_len());
        if bytes <= KEEP_SCRATCH_BYTES {
            items.for_each(|item| self.with_scratch(|s| body(s, item)));
        } else {
            items.for_each_init(|| self.scratch(), |s, item| body(s, item));
        }
    }

    /// Runs `f` with this thread's kept scratch for this kernel's size (made if needed).
    fn with_scratch<R>(&self, f: impl FnOnce(&mut Scratch) -> R) -> R {
        let kept = SCRATCH.with(|c| c.take());
        let mut s = match kept {
            Some(s) if s.n == self.n && s.d == self.d => s,
            _ => self.scratch(),
        };
        let r = f(&mut s);
        SCRATCH.with(|c| c.set(Some(s)));
        r
    }

    /// Spectra of the block's columns (the columns are overwritten).
    #[inline(never)]
    fn forward(&self, s: &mut Scratch) {
        let h = self.n / 2 + 1;
        for (col, spec) in s
            .cols
            .chunks_exact_mut(self.n)
            .zip(s.spec.chunks_exact_mut(h))
        {
            self.fft.forward(col, spec, &mut s.fft);
        }
    }

    /// `s.real` = unnormalised circular correlation of the block with one sub-task, summed
    /// over dimensions in the frequency domain.
    #[inline(never)]
    fn correlate(&self, s: &mut Scratch, conj_spectrum: &[Complex<f64>]) {
        let h = self.n / 2 + 1;
        spectral_sum(&mut s.acc, &s.spec, conj_spectrum, self.d, h);
        // A real signal's spectrum is real at DC and Nyquist: the inverse takes the rounding
        // there as zero.
        self.fft.inverse(&mut s.acc, &mut s.real, &mut s.fft);
    }
}

/// `dst = conj(src)`, every value of `dst` (compiled for AVX2 too: negation is exact, so
/// the numbers are the same).
fn write_conj(dst: &mut [MaybeUninit<Complex<f64>>], src: &[Complex<f64>]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { write_conj_avx2(dst, src) };
    }
    write_conj_portable(dst, src)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn write_conj_avx2(dst: &mut [MaybeUninit<Complex<f64>>], src: &[Complex<f64>]) {
    write_conj_portable(dst, src)
}

#[inline(always)]
fn write_conj_portable(dst: &mut [MaybeUninit<Complex<f64>>], src: &[Complex<f64>]) {
    assert_eq!(dst.len(), src.len());
    dst.iter_mut().zip(src).for_each(|(o, s)| {
        o.write(s.conj());
    });
}

/// `acc = Σ_j v_j · u_j` over the `d` runs of `h` bins of `v` and `u`.
///
/// On x86-64 with AVX2 the same code is compiled a second time for wider vectors; the
/// operations and their order are the same (Rust never contracts to FMA), so the numbers
/// are identical on every CPU.
fn spectral_sum(
    acc: &mut [Complex<f64>],
    v: &[Complex<f64>],
    u: &[Complex<f64>],
    d: usize,
    h: usize,
) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { spectral_sum_avx2(acc, v, u, d, h) };
    }
    spectral_sum_portable(acc, v, u, d, h)
}

/// [`spectral_sum_portable`] two bins at a time in AVX registers. A complex product is
/// `addsub(a · re(b), swap(a) · im(b))`: per component the same two rounded products and
/// one rounded sum or difference as `num_complex` (whose imaginary part adds them in the
/// other order, which IEEE addition does not see), so the numbers are identical.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn spectral_sum_avx2(
    acc: &mut [Complex<f64>],
    v: &[Complex<f64>],
    u: &[Complex<f64>],
    d: usize,
    h: usize,
) {
    use std::arch::x86_64::*;
    #[inline(always)]
    unsafe fn cmul(a: *const f64, b: *const f64) -> __m256d {
        let (a, b) = (_mm256_loadu_pd(a), _mm256_loadu_pd(b));
        let re = _mm256_movedup_pd(b); // [br0 br0 br1 br1]
        let im = _mm256_permute_pd(b, 0b1111); // [bi0 bi0 bi1 bi1]
        let swapped = _mm256_permute_pd(a, 0b0101); // [ai0 ar0 ai1 ar1]
        _mm256_addsub_pd(_mm256_mul_pd(a, re), _mm256_mul_pd(swapped, im))
    }
    assert!(acc.len() >= h && v.len() >= d * h && u.len() >= d * h);
    let (out, vp, up) = (
        acc.as_mut_ptr() as *mut f64,
        v.as_ptr() as *const f64,
        u.as_ptr() as *const f64,
    );
    // The portable code starts from zero for d > 3 and from the first product otherwise.
    let first = usize::from(d <= 3);
    for k in (0..h - h % 2).step_by(2) {
        // SAFETY: bins k and k + 1 < h of every run of h bins are in bounds (asserted).
        unsafe {
            let mut sum = if first == 1 {
                cmul(vp.add(2 * k), up.add(2 * k))
            } else {
                _mm256_setzero_pd()
            };
            for j in first..d {
                let at = 2 * (j * h + k);
                sum = _mm256_add_pd(sum, cmul(vp.add(at), up.add(at)));
            }
            _mm256_storeu_pd(out.add(2 * k), sum);
        }
    }
    if h % 2 == 1 {
        let k = h - 1;
        let mut sum = if first == 1 {
            v[k] * u[k]
        } else {
            Complex::default()
        };
        for j in first..d {
            sum += v[j * h + k] * u[j * h + k];
        }
        acc[k] = sum;
    }
}

#[inline(always)]
fn spectral_sum_portable(
    acc: &mut [Complex<f64>],
    v: &[Complex<f64>],
    u: &[Complex<f64>],
    d: usize,
    h: usize,
) {
    // One pass over the frequencies, dimensions summed in order 0..d (the rounding of
    // a loop over dimensions outside).
    match d {
        1 => {
            for ((a, &p), &q) in acc.iter_mut().zip(v).zip(u) {
                *a = p * q;
            }
        }
        2 => {
            let (v1, u1) = (&v[h..2 * h], &u[h..2 * h]);
            for ((((a, &p0), &q0), &p1), &q1) in acc.iter_mut().zip(v).zip(u).zip(v1).zip(u1) {
                *a = p0 * q0 + p1 * q1;
            }
        }
        3 => {
            let (v1, u1, v2, u2) = (
                &v[h..2 * h],
                &u[h..2 * h],
                &v[2 * h..3 * h],
                &u[2 * h..3 * h],
            );
            let pairs = v
                .iter()
                .zip(u)
                .zip(v1.iter().zip(u1))
                .zip(v2.iter().zip(u2));
            for (a, (((&p0, &q0), (&p1, &q1)), (&p2, &q2))) in acc.iter_mut().zip(pairs) {
                *a = p0 * q0 + p1 * q1 + p2 * q2;
            }
        }
        _ => {
            acc.iter_mut().for_each(|c| *c = Complex::default());
            for j in 0..d {
                let (vj, uj) = (&v[j * h..(j + 1) * h], &u[j * h..(j + 1) * h]);
                for ((a, &p), &q) in acc.iter_mut().zip(vj).zip(uj) {
                    *a += p * q;
                }
            }
        }
    }
}

/// Neumaier's compensated sum: the running energy of a block, kept as `sum + comp`.
#[derive(Default)]
struct NeumaierSum {
    sum: f64,
    comp: f64,
}

impl NeumaierSum {
    #[inline]
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.comp += (self.sum - t) + x;
        } else {
            self.comp += (x - t) + self.sum;
        }
        self.sum = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_data::lcg;
    use ndarray::{array, Array2};

    fn curves(
        metric: Metric,
        x: ArrayView2<f64>,
        ys: &[ArrayView2<f64>],
        m: Method,
    ) -> Vec<Vec<f64>> {
        super::curves(metric, x, ys, m, &Scan::of(x, ys), &Cancel::never())
    }

    #[test]
    fn ccs_by_hand() {
        let x = array![[1.0], [2.0], [3.0]];
        let y = array![[1.0], [1.0]];
        for m in [Method::Direct, Method::Fft] {
            let c = curves(Metric::Ccs, x.view(), &[y.view()], m);
            assert!(
                (c[0][0] - 3.0).abs() < 1e-12 && (c[0][1] - 5.0).abs() < 1e-12,
                "{m}: {c:?}"
            );
        }
    }

    #[test]
    fn sse_and_cos_by_hand() {
        let x = array![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0]];
        let y = array![[0.0, 0.0], [1.0, 0.0]];
        for m in [Method::Direct, Method::Fft] {
            let s = curves(Metric::Sse, x.view(), &[y.view()], m);
            // offset 1: ‖(-1,0)‖² + ‖(0,-1)‖²; offset 2: ‖(-1,-1)‖² + ‖(0,-1)‖².
            let want = [0.0, -2.0, -3.0];
            for (a, b) in s[0].iter().zip(want) {
                assert!((a - b).abs() < 1e-12, "{m}: {:?}", s[0]);
            }
            let c = curves(Metric::Cos, x.view(), &[y.view()], m);
            // tangents of x: (1,0), (0,1), (0,0); of y: (1,0).
            let want = [1.0, 0.0, 0.0];
            for (a, b) in c[0].iter().zip(want) {
                assert!((a - b).abs() < 1e-12, "{m}: {:?}", c[0]);
            }
        }
    }

    #[test]
    fn scratch_too_large_to_keep_gives_the_same_numbers() {
        // d = 96: a worker's scratch exceeds KEEP_SCRATCH_BYTES, so it is made per job.
        let (t_len, d, t_sub) = (30_000, 96, 9000);
        let x = Array2::from_shape_vec((t_len, d), lcg(3, t_len * d)).unwrap();
        let y = x
            .slice(ndarray::s![5000..5000 + t_sub, ..])
            .mapv(|v| v + 1e-3);
        let ys = [y.view()];
        let scan = Scan::of(x.view(), &ys);
        for metric in Metric::ALL {
            let fft = Correlator::new(metric, x.view(), &ys, Method::Fft, &scan);
            let kernel = &fft.fft.as_ref().unwrap().kernel;
            assert!(8 * kernel.d * kernel.n > KEEP_SCRATCH_BYTES);
            let direct = Correlator::new(metric, x.view(), &ys, Method::Direct, &scan);
            let (a, b) = (fft.compute(0..fft.longest()), direct.compute(0..40));
            for (p, q) in a[0].iter().zip(&b[0]) {
                assert!(
                    (p - q).abs() <= 1e-9 * (t_sub * d) as f64,
                    "{metric}: {p} vs {q}"
                );
            }
            let tail = fft.longest() - 40..fft.longest();
            let c = direct.compute(tail.clone());
            for (p, q) in a[0][tail].iter().zip(&c[0]) {
                assert!(
                    (p - q).abs() <= 1e-9 * (t_sub * d) as f64,
                    "{metric}: {p} vs {q}"
                );
            }
        }
    }

    #[test]
    fn spectral_sum_is_the_portable_sum_bit_for_bit() {
        for d in 1..7 {
            for h in [1usize, 2, 7, 64, 1025] {
                let c = |seed, len| -> Vec<Complex<f64>> {
                    let r = lcg(seed, 2 * len);
                    r.chunks_exact(2)
                        .map(|p| Complex::new(p[0] * 1e3, p[1] * 1e-3))
                        .collect()
                };
                let (mut v, u) = (c(d as u64, d * h), c(99, d * h));
                v[0] = Complex::new(-0.0, 0.0); // signed zeros survive alike
                let (mut a, mut b) = (vec![Complex::default(); h], vec![Complex::default(); h]);
                spectral_sum(&mut a, &v, &u, d, h);
                spectral_sum_portable(&mut b, &v, &u, d, h);
                for (p, q) in a.iter().zip(&b) {
                    assert!(
                        p.re.to_bits() == q.re.to_bits() && p.im.to_bits() == q.im.to_bits(),
                        "d={d} h={h}: {p} vs {q}"
                    );
                }
            }
        }
    }

    #[test]
    fn pieces_have_the_whole_curves_numbers_bit_for_bit() {
        // Pieces start at multiples of the block step, including inside the last block,
        // which computes every offset from its start on.
        for (t_len, lens) in [
            (20_000usize, vec![900usize, 40, 2100]),
            (5000, vec![4000, 3]),
        ] {
            let x = Array2::from_shape_vec((t_len, 2), lcg(7, t_len * 2)).unwrap();
            let ys: Vec<Array2<f64>> = lens
                .iter()
                .map(|&l| x.slice(ndarray::s![..l, ..]).mapv(|v| v + 1e-3))
                .collect();
            let views: Vec<_> = ys.iter().map(|y| y.view()).collect();
            let scan = Scan::of(x.view(), &views);
            for metric in Metric::ALL {
                let c = Correlator::new(metric, x.view(), &views, Method::Fft, &scan);
                let whole = c.compute(0..c.longest());
                let (unit, f) = (c.unit(), c.fft.as_ref().unwrap());
                let v_len = metric.transformed_len(t_len);
                let last = last_block(v_len, f.kernel.n, f.step);
                assert!(last * unit < c.longest(), "the last block yields offsets");
                for a in (0..c.longest()).step_by(unit) {
                    for b in [a + 1, a + unit / 2 + 1, c.longest()] {
                        let piece = c.compute(a..b);
                        for (i, p) in piece.iter().enumerate() {
                            let w = &whole[i][a.min(whole[i].len())..b.min(whole[i].len())];
                            assert!(
                                p.iter().zip(w).all(|(p, q)| p.to_bits() == q.to_bits())
                                    && p.len() == w.len(),
                                "{metric} T={t_len} piece {a}..{b} sub-task {i}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn fft_matches_direct_on_large_offsets() {
        let (t_len, d) = (3000, 3);
        let x = Array2::from_shape_vec((t_len, d), lcg(1, t_len * d))
            .unwrap()
            .mapv(|v| 1e3 + 1e-3 * v);
        let y = x.slice(ndarray::s![1000..1400, ..]).mapv(|v| v + 1e-4);
        let y2 = Array2::from_shape_vec((77, d), lcg(2, 77 * d))
            .unwrap()
            .mapv(|v| 1e3 + 1e-3 * v);
        for metric in Metric::ALL {
            let a = curves(metric, x.view(), &[y.view(), y2.view()], Method::Direct);
            let b = curves(metric, x.view(), &[y.view(), y2.view()], Method::Fft);
            for (i, (ca, cb)) in a.iter().zip(&b).enumerate() {
                let tu = [y.nrows(), y2.nrows()][i];
                let bound = match metric {
                    Metric::Ccs => 1e6 * (tu * d) as f64,
                    Metric::Sse => 1e-6 * (tu * d) as f64,
                    Metric::Cos => tu as f64,
                };
                for (p, q) in ca.iter().zip(cb) {
                    assert!(
                        (p - q).abs() <= 1e-9 * bound,
                        "{metric} sub-task {i}: {p} vs {q}"
                    );
                }
            }
        }
    }
}
