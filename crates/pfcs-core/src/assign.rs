//! Labelling samples from the score matrix: `fill` (argmax) and `gaps` (the paper's
//! Algorithm 1).

use std::fmt;
use std::mem::MaybeUninit;
use std::str::FromStr;

use ndarray::{Array1, ArrayView2, Axis};
use rayon::prelude::*;

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::pool::in_pool;
use crate::score::{check_curves, chunk_len, CoveringMax};

/// The label of a sample no sub-task was assigned to.
pub const UNLABELLED: i64 = -1;

/// How samples are labelled from the score matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Mode {
    /// Every sample gets the sub-task with the highest score (ties to the lowest index); a
    /// sub-task may win nowhere. What the authors' public code does.
    #[default]
    Fill,
    /// Greedy placement, best sub-task first, each at most once and never over an earlier
    /// one; samples left over are [`UNLABELLED`]. The paper's Algorithm 1.
    Gaps,
}

impl Mode {
    /// The names [`Mode::from_str`] accepts.
    pub const NAMES: &'static [&'static str] = &["fill", "gaps"];

    /// The lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Fill => "fill",
            Mode::Gaps => "gaps",
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Mode {
    type Err = Error;
    /// Parses "fill" or "gaps" (any case).
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "fill" => Ok(Mode::Fill),
            "gaps" => Ok(Mode::Gaps),
            _ => Err(Error::UnknownName {
                kind: "mode",
                given: s.into(),
                valid: Self::NAMES,
            }),
        }
    }
}

/// `Z_k = argmax_i Q[k, i]`, ties to the lowest `i`.
///
/// ```
/// let q = ndarray::array![[1.0, 2.0], [3.0, 3.0]];
/// assert_eq!(pfcs_core::fill(q.view()).to_vec(), vec![1, 0]);
/// ```
pub fn fill(q: ArrayView2<f64>) -> Array1<i64> {
    let rows: Vec<i64> = q
        .axis_iter(Axis(0))
        .into_par_iter()
        .map(|row| {
            let mut best = 0;
            for (i, &v) in row.iter().enumerate() {
                if v > row[best] {
                    best = i;
                }
            }
            if row.is_empty() {
                UNLABELLED
            } else {
                best as i64
            }
        })
        .collect();
    Array1::from(rows)
}

/// The paper's Algorithm 1 (SPEC.md): repeatedly take the sub-task holding the global
/// maximum of `Q` (first column on ties), start at its best sample `j` (first row on ties),
/// label up to `lengths[i]` free samples from `j`, then retire that column and those rows.
///
/// `Q` is not modified: retired rows are exactly the labelled ones, so each column only
/// keeps its best free row, rescanned when that row is taken.
///
/// ```
/// let q = ndarray::array![[5.0, 1.0], [5.0, 4.0], [0.0, 4.0]];
/// let z = pfcs_core::gaps(q.view(), &[2, 2]).unwrap();
/// assert_eq!(z.to_vec(), vec![0, 0, 1]);
/// ```
pub fn gaps(q: ArrayView2<f64>, lengths: &[usize]) -> Result<Array1<i64>> {
    let (t, m) = q.dim();
    if lengths.len() != m {
        return Err(Error::ShapeMismatch(format!(
            "{} sub-task lengths given for a score matrix with {m} columns",
            lengths.len()
        )));
    }
    let mut z = vec![UNLABELLED; t];
    let mut best: Vec<Option<(f64, usize)>> = (0..m)
        .into_par_iter()
        .map(|i| best_free_row(q, i, &z))
        .collect();
    while let Some((i, j)) = pick(&best) {
        let k = place(&mut z, i, j, lengths[i]);
        best[i] = None;
        let taken = j..j + k;
        let stale: Vec<usize> = (0..m)
            .filter(|&c| best[c].is_some_and(|(_, r)| taken.contains(&r)))
            .collect();
        let fresh: Vec<_> = stale.par_iter().map(|&c| best_free_row(q, c, &z)).collect();
        for (c, b) in stale.into_iter().zip(fresh) {
            best[c] = b;
        }
    }
    Ok(Array1::from(z))
}

/// Algorithm 1's choice: the first column holding the largest remaining value, and its row.
fn pick(best: &[Option<(f64, usize)>]) -> Option<(usize, usize)> {
    let mut pick: Option<(usize, f64, usize)> = None;
    for (i, b) in best.iter().enumerate() {
        if let Some((v, j)) = *b {
            if v > f64::NEG_INFINITY && pick.is_none_or(|(_, pv, _)| v > pv) {
                pick = Some((i, v, j));
            }
        }
    }
    pick.map(|(i, _, j)| (i, j))
}

/// Labels up to `len` free samples from `j` with `i`, stopping at the first taken one;
/// returns how many.
fn place(z: &mut [i64], i: usize, j: usize, len: usize) -> usize {
    let mut k = 0;
    while j + k < z.len() && k < len && z[j + k] == UNLABELLED {
        z[j + k] = i as i64;
        k += 1;
    }
    k
}

/// The largest value of column `c` over unlabelled rows, with its first row.
fn best_free_row(q: ArrayView2<f64>, c: usize, z: &[i64]) -> Option<(f64, usize)> {
    let col = q.column(c);
    let mut best: Option<(f64, usize)> = None;
    for (r, (&v, &label)) in col.iter().zip(z).enumerate() {
        if label == UNLABELLED && best.is_none_or(|(bv, _)| v > bv) {
            best = Some((v, r));
        }
    }
    best
}

/// Rows per parallel chunk of [`fill_curves`].
const ROWS: usize = 1 << 14;

/// Offsets per chunk of [`gaps_curves`]: after each placement only the chunks whose
/// candidate was taken are rescanned, so small chunks rescan little (table-setting gaps
/// 0.67-0.72 -> 0.63 ms from 16384 to 1024; T = 1e6 no slower).
const GAPS_CHUNK: usize = 1 << 10;

/// [`fill`] of `score_matrix(curves, demo_len)`, without storing `Q`: each chunk of rows
/// keeps a running best over the sub-tasks, in order, so ties go to the lowest index.
pub fn fill_curves(curves: &[&[f64]], demo_len: usize) -> Result<Array1<i64>> {
    check_curves(curves, demo_len)?;
    let widths: Vec<usize> = curves.iter().map(|c| demo_len - c.len() + 1).collect();
    // Not pre-filled: `fill_rows` writes every label (a fill of 8 MB at T = 1e6 was 2 % of
    // a call; a zeroed request would be served from fresh pages the kernel faults in).
    let mut z = Vec::with_capacity(demo_len);
    fill_rows(curves, &widths, 0, &mut z.spare_capacity_mut()[..demo_len]);
    // SAFETY: `fill_rows` wrote every one of the `demo_len` labels.
    unsafe { z.set_len(demo_len) };
    Ok(Array1::from(z))
}

/// Labels rows `first .. first + out.len()` of the curves' score matrix into every value
/// of `out` by a running best over the sub-tasks in order (ties to the lowest index;
/// [`UNLABELLED`] without curves). `curves[i]` may be a piece of sub-task `i`'s curve
/// covering the windows those rows need; `widths[i]` is its length in samples.
pub(crate) fn fill_rows(
    curves: &[&[f64]],
    widths: &[usize],
    first: usize,
    out: &mut [MaybeUninit<i64>],
) {
    if curves.is_empty() {
        out.iter_mut().for_each(|z| {
            z.write(UNLABELLED);
        });
        return;
    }
    let rows = chunk_len(ROWS, widths.iter().copied().max().unwrap_or(1));
    in_pool(|| {
        out.par_chunks_mut(rows).enumerate().for_each_init(
            || (CoveringMax::default(), Vec::new()),
            |(m, best), (c, out)| {
                let start = first + c * rows;
                // Sub-task 0 starts the running best: every sample is covered by some
                // window, so its score is finite.
                let (s, p) = m.parts(curves[0], widths[0], start, out.len());
                best.clear();
                best.extend(s.iter().zip(p).map(|(&s, &p)| if p > s { p } else { s }));
                out.iter_mut().for_each(|z| {
                    z.write(0);
                });
                // SAFETY: every label of the chunk was written on the line above, and
                // `MaybeUninit<i64>` has the layout of `i64`.
                let z = unsafe { &mut *(out as *mut [MaybeUninit<i64>] as *mut [i64]) };
                for (i, (curve, &width)) in curves.iter().zip(widths).enumerate().skip(1) {
                    let (s, p) = m.parts(curve, width, start, z.len());
                    merge_best(z, best, s, p, i as i64);
                }
            },
        );
    })
}

/// Where the covering maximum `v = if p > s { p } else { s }` ([`CoveringMax::parts`])
/// beats `best` strictly, takes its value and `label` (branch-free; compiled for AVX2 too,
/// where it has a blend instruction: the same result on every CPU).
#[inline(never)]
fn merge_best(z: &mut [i64], best: &mut [f64], s: &[f64], p: &[f64], label: i64) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { merge_best_avx2(z, best, s, p, label) };
    }
    merge_best_portable(z, best, s, p, label)
}

/// [`merge_best_portable`] four rows at a time, stored unconditionally: `best` by
/// `_mm256_max_pd(v, b)`, which is `if v > b { v } else { b }` per lane, and the labels by
/// a blend on the strict `v > b` (`_CMP_GT_OQ`: false for NaN, as the scalar `>`). Left to
/// the compiler, the selects became masked stores (`vmaskmovpd`: the old value need not
/// be written back), which on AMD Zen took four fifths of this loop's time. The blend is
/// in `asm!` because LLVM turns a blend of a value loaded from the same address into that
/// masked store again.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn merge_best_avx2(z: &mut [i64], best: &mut [f64], s: &[f64], p: &[f64], label: i64) {
    use std::arch::x86_64::*;
    let len = z.len().min(best.len()).min(s.len()).min(p.len());
    let quads = len - len % 4;
    let (zp, bp, sp, pp) = (z.as_mut_ptr(), best.as_mut_ptr(), s.as_ptr(), p.as_ptr());
    // SAFETY: i + 3 < quads <= len, within all four slices; the asm only reads and
    // writes registers.
    unsafe {
        let lab = _mm256_castsi256_pd(_mm256_set1_epi64x(label));
        for i in (0..quads).step_by(4) {
            let v = _mm256_max_pd(_mm256_loadu_pd(pp.add(i)), _mm256_loadu_pd(sp.add(i)));
            let b = _mm256_loadu_pd(bp.add(i));
            let zi = _mm256_loadu_pd(zp.add(i) as *const f64);
            let better = _mm256_cmp_pd::<_CMP_GT_OQ>(v, b);
            let labels: __m256d;
            std::arch::asm!(
                "vblendvpd {r}, {z}, {l}, {m}",
                r = lateout(ymm_reg) labels,
                z = in(ymm_reg) zi,
                l = in(ymm_reg) lab,
                m = in(ymm_reg) better,
                options(pure, nomem, nostack, preserves_flags),
            );
            _mm256_storeu_pd(bp.add(i), _mm256_max_pd(v, b));
            _mm256_storeu_pd(zp.add(i) as *mut f64, labels);
        }
    }
    merge_best_portable(
        &mut z[quads..len],
        &mut best[quads..len],
        &s[quads..len],
        &p[quads..len],
        label,
    )
}

#[inline(always)]
fn merge_best_portable(z: &mut [i64], best: &mut [f64], s: &[f64], p: &[f64], label: i64) {
    for ((z, b), (&s, &p)) in z.iter_mut().zip(best.iter_mut()).zip(s.iter().zip(p)) {
        let v = if p > s { p } else { s };
        let better = v > *b;
        *b = if better { v } else { *b };
        *z = if better { label } else { *z };
    }
}

/// [`gaps`] of `score_matrix(curves, demo_len)`, without storing `Q`.
///
/// A column's best free row is found from its curve: among windows covering a free sample,
/// the best one, and the first free sample it covers (`next_free`), ties to the earliest.
pub fn gaps_curves(curves: &[&[f64]], demo_len: usize) -> Result<Array1<i64>> {
    gaps_curves_polling(curves, demo_len, &Cancel::never())
}

/// [`gaps_curves`], stopping between placements once `cancel` is cancelled
/// ([`crate::Error::Interrupted`]).
pub(crate) fn gaps_curves_polling(
    curves: &[&[f64]],
    demo_len: usize,
    cancel: &Cancel,
) -> Result<Array1<i64>> {
    check_curves(curves, demo_len)?;
    let z = in_pool(|| gaps_labels(curves, demo_len, GAPS_CHUNK, cancel));
    cancel.check()?;
    Ok(z)
}

/// [`gaps_curves`] of checked curves, each cut into chunks of `chunk` offsets.
///
/// Every chunk keeps its candidate ([`chunk_best`]); a column's best is the first best over
/// its chunks, in order (fixed, so any number of threads gives the same result). Taking
/// samples only removes windows or moves their first free sample later, and a window whose
/// first free sample is still free keeps it: a chunk whose candidate's row was not taken
/// keeps that candidate. So only the chunks whose row was taken are rescanned, as [`gaps`]
/// rescans columns, at the cost of a chunk instead of a whole curve.
fn gaps_labels(curves: &[&[f64]], demo_len: usize, chunk: usize, cancel: &Cancel) -> Array1<i64> {
    let t = demo_len;
    let m = curves.len();
    let width: Vec<usize> = curves.iter().map(|c| t - c.len() + 1).collect();
    let mut z = vec![UNLABELLED; t];
    // next_free[k]: the first unlabelled sample at or after k (t if none).
    let mut next_free: Vec<usize> = (0..=t).collect();
    // First pass: nothing is taken, every window is a candidate and its row is its offset.
    let all: Vec<(usize, usize)> = (0..m)
        .flat_map(|c| (0..curves[c].len().div_ceil(chunk)).map(move |q| (c, q)))
        .collect();
    let first: Vec<_> = all
        .par_iter()
        .map(|&(c, q)| chunk_best(curves[c], q * chunk, chunk, None))
        .collect();
    let mut chunks: Vec<Vec<Option<(f64, usize)>>> = vec![Vec::new(); m];
    for (&(c, _), b) in all.iter().zip(first) {
        chunks[c].push(b);
    }
    let mut best: Vec<Option<(f64, usize)>> = chunks.iter().map(|c| first_best(c)).collect();
    while let Some((i, j)) = pick(&best) {
        if cancel.is_cancelled() {
            break; // the caller reports the interruption
        }
        let k = place(&mut z, i, j, width[i]);
        // The placed samples and the labelled run before them now lead to the first free
        // sample after the placement; a free sample ends the run (its own entry, and every
        // one before it, is unchanged).
        let after = next_free[j + k];
        next_free[j..j + k].fill(after);
        for r in (0..j).rev() {
            if z[r] == UNLABELLED {
                break;
            }
            next_free[r] = after;
        }
        best[i] = None;
        chunks[i].clear();
        let taken = j..j + k;
        let mut stale = Vec::new();
        for (c, chunks) in chunks.iter().enumerate() {
            for (q, b) in chunks.iter().enumerate() {
                if b.is_some_and(|(_, r)| taken.contains(&r)) {
                    stale.push((c, q));
                }
            }
        }
        let fresh: Vec<_> = stale
            .par_iter()
            .map(|&(c, q)| chunk_best(curves[c], q * chunk, chunk, Some((&next_free, width[c]))))
            .collect();
        for (&(c, q), b) in stale.iter().zip(fresh) {
            chunks[c][q] = b;
        }
        for c in 0..m {
            if best[c].is_some() {
                best[c] = first_best(&chunks[c]);
            }
        }
    }
    Array1::from(z)
}

/// Offsets scanned side by side by [`chunk_best`]: independent running bests, so the
/// processor overlaps them instead of waiting on one long dependency chain.
const LANES: usize = 8;

/// The candidate of offsets `lo .. lo + len` of a curve: the first window holding the
/// largest value as `(value, row)`, `None` if there is none. Without `free` every window
/// counts and its row is its offset; with `free = (next_free, width)` only windows covering
/// a free sample count (`next_free[n] < n + width`) and the row is that first free sample.
///
/// NaN and −∞ are skipped: Algorithm 1 never picks them. Since `next_free` never decreases,
/// the first of equal values covers the earliest free sample, the tie rule of [`gaps`].
/// Each lane keeps the first best of its offsets; the first best overall is the best lane
/// value at its smallest offset.
fn chunk_best(
    curve: &[f64],
    lo: usize,
    len: usize,
    free: Option<(&[usize], usize)>,
) -> Option<(f64, usize)> {
    let hi = curve.len().min(lo + len);
    let values = &curve[lo..hi];
    let mut bv = [f64::NEG_INFINITY; LANES];
    let mut bn = [usize::MAX; LANES];
    match free {
        None => scan_best::<false>(values, &[], lo, 0, &mut bv, &mut bn),
        Some((next_free, width)) => {
            scan_best::<true>(values, &next_free[lo..hi], lo, width, &mut bv, &mut bn)
        }
    }
    let mut best: Option<(f64, usize)> = None;
    for (&v, &n) in bv.iter().zip(&bn) {
        if n != usize::MAX && best.is_none_or(|(w, k)| v > w || (v == w && n < k)) {
            best = Some((v, n));
        }
    }
    best.map(|(v, n)| (v, free.map_or(n, |(next_free, _)| next_free[n])))
}

/// The lanes of [`chunk_best`] over `values` (offsets `lo ..`), with `FREE` the window test
/// on `next_free` (the same offsets' entries): plain slices, so the loop vectorises.
#[inline(always)]
fn scan_best<const FREE: bool>(
    values: &[f64],
    next_free: &[usize],
    lo: usize,
    width: usize,
    bv: &mut [f64; LANES],
    bn: &mut [usize; LANES],
) {
    let mut scan = |n0: usize, block: &[f64], free: &[usize]| {
        for (l, &v) in block.iter().enumerate() {
            let take = (v > bv[l]) & (!FREE || free[l] < n0 + l + width);
            bv[l] = if take { v } else { bv[l] };
            bn[l] = if take { n0 + l } else { bn[l] };
        }
    };
    let blocks = values.chunks_exact(LANES);
    let rest = blocks.remainder();
    let at_rest = values.len() - rest.len();
    for (b, block) in blocks.enumerate() {
        let at = b * LANES;
        let free = if FREE {
            &next_free[at..at + LANES]
        } else {
            &[][..]
        };
        scan(lo + at, block, free);
    }
    let free = if FREE { &next_free[at_rest..] } else { &[][..] };
    scan(lo + at_rest, rest, free);
}

/// The first of the largest chunk candidates: chunks are in offset order, so on ties the
/// earliest row, as within a chunk.
fn first_best(chunks: &[Option<(f64, usize)>]) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for &(v, r) in chunks.iter().flatten() {
        if best.is_none_or(|(bv, _)| v > bv) {
            best = Some((v, r));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{array, Array2};

    /// Algorithm 1 exactly as written, mutating a copy of `Q`.
    fn literal(q: &Array2<f64>, lengths: &[usize]) -> Vec<i64> {
        let mut q = q.clone();
        let (t, m) = q.dim();
        let mut z = vec![-1i64; t];
        while q.iter().cloned().fold(f64::NEG_INFINITY, f64::max) > f64::NEG_INFINITY {
            let colmax: Vec<f64> = (0..m)
                .map(|c| {
                    q.column(c)
                        .iter()
                        .cloned()
                        .fold(f64::NEG_INFINITY, f64::max)
                })
                .collect();
            let g = colmax.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let i = colmax.iter().position(|&v| v == g).unwrap();
            let j = q.column(i).iter().position(|&v| v == g).unwrap();
            let mut k = 0;
            while j + k < t && k < lengths[i] && z[j + k] == -1 {
                k += 1;
            }
            z[j..j + k].fill(i as i64);
            q.column_mut(i).fill(f64::NEG_INFINITY);
            for r in j..j + k {
                q.row_mut(r).fill(f64::NEG_INFINITY);
            }
        }
        z
    }

    #[test]
    fn fill_ties_to_lowest() {
        let q = array![[1.0, 1.0, 0.0], [0.0, 2.0, 2.0], [-1.0, -3.0, -0.5]];
        assert_eq!(fill(q.view()).to_vec(), vec![0, 1, 2]);
    }

    #[test]
    fn fill_without_curves_leaves_every_sample_unlabelled() {
        // The labels are not pre-filled: without a curve, `fill_rows` must still write them.
        for t in [1, 7, ROWS + 3] {
            assert_eq!(fill_curves(&[], t).unwrap().to_vec(), vec![UNLABELLED; t]);
        }
    }

    #[test]
    fn gaps_matches_the_literal_algorithm() {
        let mut s = 11u64;
        for trial in 0..400 {
            let t = 1 + trial % 23;
            let m = 1 + trial % 5;
            let q = Array2::from_shape_fn((t, m), |_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 40) % 5) as f64 // many ties
            });
            let lengths: Vec<usize> = (0..m).map(|i| 1 + (i * 7 + trial) % t).collect();
            assert_eq!(
                gaps(q.view(), &lengths).unwrap().to_vec(),
                literal(&q, &lengths),
                "{q:?}"
            );
        }
    }

    #[test]
    fn gaps_stops_at_a_taken_sample() {
        // Sub-task 0 wins rows 2..4; sub-task 1's best free row is 1, its run stops at row 2.
        let q = array![[0.0, 1.0], [0.0, 3.0], [9.0, 0.0], [9.0, 0.0]];
        assert_eq!(gaps(q.view(), &[2, 3]).unwrap().to_vec(), vec![-1, 1, 0, 0]);
    }

    #[test]
    fn curve_versions_equal_the_q_versions() {
        let mut s = 5u64;
        for trial in 0..600 {
            let t = 1 + trial % 29;
            let m = 1 + trial % 4;
            let curves: Vec<Vec<f64>> = (0..m)
                .map(|i| {
                    let len = 1 + (i * 5 + trial * 3) % t;
                    (0..len)
                        .map(|_| {
                            s = s
                                .wrapping_mul(6364136223846793005)
                                .wrapping_add(1442695040888963407);
                            ((s >> 40) % 4) as f64 // many ties
                        })
                        .collect()
                })
                .collect();
            let views: Vec<&[f64]> = curves.iter().map(|c| c.as_slice()).collect();
            let q = crate::score_matrix(&views, t).unwrap();
            let lengths: Vec<usize> = curves.iter().map(|c| t - c.len() + 1).collect();
            assert_eq!(fill_curves(&views, t).unwrap(), fill(q.view()));
            assert_eq!(
                gaps_curves(&views, t).unwrap(),
                gaps(q.view(), &lengths).unwrap(),
                "{curves:?}"
            );
        }
    }

    /// The chunked [`gaps_labels`] against [`gaps`] of the score matrix on random curves:
    /// ties, constant curves, many sub-tasks, windows narrower and wider than a chunk, and
    /// chunks from 1 offset (a placement crosses many) to [`ROWS`] on ~3 chunks of samples.
    #[test]
    fn chunked_gaps_equal_the_q_version() {
        let mut s = 0x5eedu64;
        let mut next = move |n: usize| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 33) % n as u64) as usize
        };
        for trial in 0..1200 {
            let big = trial % 100 == 0;
            let (t, chunk) = match trial % 3 {
                _ if big && trial % 200 == 0 => (3 * ROWS - 40 + next(80), GAPS_CHUNK),
                _ if big => (3 * ROWS - 40 + next(80), ROWS),
                0 => (1 + next(12), 1 + next(4)),
                1 => (1 + next(150), 1 + next(40)),
                _ => (1 + next(1500), 1 + next(200)),
            };
            let m = 1 + next(if big { 6 } else { 16 });
            let mut curves: Vec<Vec<f64>> = Vec::new();
            for _ in 0..m {
                let w = match next(6) {
                    0 => 1,
                    1 => t,
                    2 => (chunk + next(3)).saturating_sub(1).clamp(1, t),
                    3 => 1 + next(t.min(3 * chunk + 2)),
                    _ => 1 + next(t),
                };
                let len = t - w + 1;
                let kind = next(6);
                if kind == 0 {
                    if let Some(c) = curves.iter().find(|c| c.len() == len) {
                        curves.push(c.clone()); // a tie across sub-tasks
                        continue;
                    }
                }
                let (level, step) = (next(3) as f64, 1 + next(2 * chunk + 1));
                let curve = (0..len)
                    .map(|n| match kind {
                        1 => level,
                        2 | 3 => next(3) as f64 - 1.0,
                        4 => ((n / step + 3 * n % 7) % 5) as f64,
                        _ => next(1 << 20) as f64 / 1024.0,
                    })
                    .collect();
                curves.push(curve);
            }
            let views: Vec<&[f64]> = curves.iter().map(|c| c.as_slice()).collect();
            let q = crate::score_matrix(&views, t).unwrap();
            let lengths: Vec<usize> = curves.iter().map(|c| t - c.len() + 1).collect();
            let want = gaps(q.view(), &lengths).unwrap();
            assert_eq!(
                gaps_labels(&views, t, chunk, &Cancel::never()),
                want,
                "trial {trial}: t {t} chunk {chunk} lengths {lengths:?}"
            );
            if trial % 10 == 0 {
                assert_eq!(gaps_curves(&views, t).unwrap(), want, "trial {trial}");
            }
        }
    }

    #[test]
    fn fill_with_windows_wider_than_a_chunk() {
        let t = 3 * ROWS + 77;
        let curves: Vec<Vec<f64>> = [t - 2 * ROWS, 5, t - 10]
            .iter()
            .map(|&len| (0..len).map(|n| ((n * 7919 + len) % 1013) as f64).collect())
            .collect();
        let views: Vec<&[f64]> = curves.iter().map(|c| c.as_slice()).collect();
        let q = crate::score_matrix(&views, t).unwrap();
        assert_eq!(fill_curves(&views, t).unwrap(), fill(q.view()));
    }

    #[test]
    fn merge_best_is_the_portable_merge_bit_for_bit() {
        // Ties, NaN on either side, signed zeros and infinities, every length mod 4: the
        // AVX2 merge must pick the same rows and keep the same bits as the scalar `>`.
        let specials = [f64::NAN, -0.0, 0.0, 1.0, f64::INFINITY, f64::NEG_INFINITY];
        let mut s = 5u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            specials[(s >> 33) as usize % specials.len()]
        };
        for len in 0..23 {
            // The covering maximum comes in two parts (suffix, prefix), combined in the merge.
            let sfx: Vec<f64> = (0..len).map(|_| next()).collect();
            let pfx: Vec<f64> = (0..len).map(|_| next()).collect();
            let best: Vec<f64> = (0..len).map(|_| next()).collect();
            let z: Vec<i64> = (0..len as i64).collect();
            let (mut z1, mut b1) = (z.clone(), best.clone());
            let (mut z2, mut b2) = (z.clone(), best.clone());
            merge_best(&mut z1, &mut b1, &sfx, &pfx, 7);
            merge_best_portable(&mut z2, &mut b2, &sfx, &pfx, 7);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(z1, z2, "len {len}");
            assert_eq!(bits(&b1), bits(&b2), "len {len}");
            // and the portable merge is the definition
            for k in 0..len {
                let col = if pfx[k] > sfx[k] { pfx[k] } else { sfx[k] };
                let won = col > best[k];
                assert_eq!(z2[k], if won { 7 } else { k as i64 });
                assert_eq!(b2[k].to_bits(), if won { col } else { best[k] }.to_bits());
            }
        }
    }

    #[test]
    fn names_parse() {
        assert_eq!("GAPS".parse::<Mode>().unwrap(), Mode::Gaps);
        let e = "nope".parse::<Mode>().unwrap_err().to_string();
        assert!(e.contains("fill") && e.contains("gaps"), "{e}");
    }
}
