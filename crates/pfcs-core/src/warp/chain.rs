//! The chain the warp searches: every template's frames, which template may follow which
//! (the chain states of an [`Occurrence`]), and the one-pass dynamic programme over them
//! with its back-tracking. The `Warper` sets it up; `relax` prices it.

use ndarray::ArrayView2;

mod lanes;
use lanes::Lanes;

use crate::cancel::Cancel;
use crate::error::{Error, Result};

/// How often each class may occur in the chain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Occurrence {
    /// Any class any number of times (tasks that repeat motions).
    Repeat,
    /// Every class exactly once, in any order.
    #[default]
    Once,
    /// Every class at most once, in any order; classes not used take no samples (a library
    /// of sub-tasks, some of which the task does not contain).
    Subset,
}

impl Occurrence {
    /// The names [`Occurrence::from_name`] accepts.
    pub const NAMES: &'static [&'static str] = &["once", "repeat", "subset"];

    /// Parses "once", "repeat" or "subset" (any case).
    pub fn from_name(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "once" => Ok(Occurrence::Once),
            "repeat" => Ok(Occurrence::Repeat),
            "subset" => Ok(Occurrence::Subset),
            _ => Err(Error::UnknownName {
                kind: "occurrence",
                given: name.to_string(),
                valid: Self::NAMES,
            }),
        }
    }
}

impl std::str::FromStr for Occurrence {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Occurrence::from_name(s)
    }
}

/// The frames of several templates, stored per dimension (column-major) so the distances
/// of one demonstration sample to every frame are computed in vector lanes.
struct Frames {
    columns: Vec<Vec<f64>>,
    /// Each template's first frame in `columns`.
    offset: Vec<usize>,
    lens: Vec<usize>,
}

impl Frames {
    fn new(ys: &[ArrayView2<f64>]) -> Self {
        let lens: Vec<usize> = ys.iter().map(|y| y.nrows()).collect();
        let mut offset = Vec::with_capacity(ys.len());
        let mut columns = vec![Vec::with_capacity(lens.iter().sum()); ys[0].ncols()];
        for y in ys {
            offset.push(columns[0].len());
            // over the flat rows (column views of a row-major array are strided)
            let y = y.as_standard_layout();
            let flat = y.as_slice().expect("standard layout");
            for row in flat.chunks_exact(y.ncols().max(1)) {
                for (col, &v) in columns.iter_mut().zip(row) {
                    col.push(v);
                }
            }
        }
        Frames {
            columns,
            offset,
            lens,
        }
    }

    /// Squared distances of sample `xk` to the frames of template `j` (the same operations
    /// in the same order as [`Frames::distances`]).
    fn distances_of(&self, j: usize, xk: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked on the line above.
            return unsafe { self.distances_of_avx2(j, xk, out) };
        }
        self.distances_of_portable(j, xk, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn distances_of_avx2(&self, j: usize, xk: &[f64], out: &mut [f64]) {
        self.distances_of_portable(j, xk, out)
    }

    #[inline(always)]
    fn distances_of_portable(&self, j: usize, xk: &[f64], out: &mut [f64]) {
        let o = self.offset[j];
        self.distances_in(o..o + self.lens[j], xk, out);
    }

    /// Squared distances of sample `xk` to every frame.
    #[inline(always)]
    fn distances(&self, xk: &[f64], out: &mut [f64]) {
        self.distances_in(0..self.columns[0].len(), xk, out);
    }

    /// Squared distances of sample `xk` to the frames `frames` (concatenated numbering).
    ///
    /// With the width a constant (the usual few channels) each frame's sum is formed in
    /// registers, column by column in order (the same operations as the loop over columns
    /// that the other widths take).
    #[inline(always)]
    fn distances_in(&self, frames: std::ops::Range<usize>, xk: &[f64], out: &mut [f64]) {
        match xk.len() {
            1 => self.distances_of_width::<1>(frames, xk, out),
            2 => self.distances_of_width::<2>(frames, xk, out),
            3 => self.distances_of_width::<3>(frames, xk, out),
            4 => self.distances_of_width::<4>(frames, xk, out),
            5 => self.distances_of_width::<5>(frames, xk, out),
            6 => self.distances_of_width::<6>(frames, xk, out),
            7 => self.distances_of_width::<7>(frames, xk, out),
            8 => self.distances_of_width::<8>(frames, xk, out),
            _ => self.distances_by_column(frames, xk, out),
        }
    }

    #[inline(always)]
    fn distances_of_width<const D: usize>(
        &self,
        frames: std::ops::Range<usize>,
        xk: &[f64],
        out: &mut [f64],
    ) {
        let n = out.len().min(frames.len());
        let cols: [&[f64]; D] = std::array::from_fn(|c| &self.columns[c][frames.clone()][..n]);
        let x: [f64; D] = std::array::from_fn(|c| xk[c]);
        for (m, v) in out[..n].iter_mut().enumerate() {
            let mut sum = (x[0] - cols[0][m]) * (x[0] - cols[0][m]);
            for c in 1..D {
                sum += (x[c] - cols[c][m]) * (x[c] - cols[c][m]);
            }
            *v = sum;
        }
    }

    #[inline(always)]
    fn distances_by_column(&self, frames: std::ops::Range<usize>, xk: &[f64], out: &mut [f64]) {
        for (c, (&xc, col)) in xk.iter().zip(&self.columns).enumerate() {
            let col = &col[frames.clone()];
            if c == 0 {
                for (v, &y) in out.iter_mut().zip(col) {
                    *v = (xc - y) * (xc - y);
                }
            } else {
                for (v, &y) in out.iter_mut().zip(col) {
                    *v += (xc - y) * (xc - y);
                }
            }
        }
    }
}

/// One time step of one template's column: `b[m] = dist[m] + min(a[m], a[m-1], a[m-2])`,
/// frame 0 also from `entry` (the best chain ending at the previous sample). Costs only:
/// where a segment started is recovered afterwards by [`Chain::start_of`], so this loop
/// moves half the data it would with start samples carried along.
#[inline(always)]
fn relax(a: &[f64], b: &mut [f64], dist: &[f64], entry: f64) {
    let min = fmin;
    let len = a.len();
    b[0] = min(entry, a[0]) + dist[0];
    if len > 1 {
        b[1] = min(a[0], a[1]) + dist[1];
    }
    if len < 3 {
        return;
    }
    let n = len - 2;
    let (skip, step, stay) = (&a[..n], &a[1..n + 1], &a[2..]);
    for ((bb, dd), ((&k, &p), &s)) in b[2..]
        .iter_mut()
        .zip(&dist[2..])
        .zip(skip.iter().zip(step).zip(stay))
    {
        *bb = min(k, min(p, s)) + dd;
    }
}

/// One step of the step pattern run backwards (for [`Chain::start_of`]):
/// `out[m] = dist[m] + min(rev[m], rev[m+1], rev[m+2])` (`rev` has two trailing infinities).
fn back_step(rev: &[f64], out: &mut [f64], dist: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked on the line above.
        return unsafe { back_step_avx2(rev, out, dist) };
    }
    back_step_portable(rev, out, dist)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn back_step_avx2(rev: &[f64], out: &mut [f64], dist: &[f64]) {
    back_step_portable(rev, out, dist)
}

#[inline(always)]
fn back_step_portable(rev: &[f64], out: &mut [f64], dist: &[f64]) {
    let len = out.len();
    let (stay, step, skip) = (&rev[..len], &rev[1..len + 1], &rev[2..len + 2]);
    for ((o, &dd), ((&s, &p), &k)) in out
        .iter_mut()
        .zip(dist)
        .zip(stay.iter().zip(step).zip(skip))
    {
        *o = s.min(p).min(k) + dd;
    }
}

/// The least of `v` (`inf` if empty; costs, never NaN), in 8 independent lanes so that it
/// vectorises: the minimum is exact in any order.
#[inline(always)]
fn least(v: &[f64]) -> f64 {
    let mut lanes = [f64::INFINITY; 8];
    let chunks = v.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for (l, &x) in lanes.iter_mut().zip(c) {
            *l = fmin(*l, x);
        }
    }
    let m = rest.iter().fold(f64::INFINITY, |m, &x| fmin(m, x));
    lanes.iter().fold(m, |m, &x| fmin(m, x))
}

/// The default [`Warper::max_advance`](crate::Warper::max_advance): a template advances 0, 1
/// or 2 frames per demonstration block (the demonstration at most twice as fast).
pub const DEFAULT_MAX_ADVANCE: usize = 2;

#[inline(always)]
fn fmin(p: f64, q: f64) -> f64 {
    if p < q {
        p
    } else {
        q
    }
}

/// `out[i] = min(a[i..i + W]) + dist[i]` for every `i < out.len()` (`a` holds
/// `out.len() + W - 1` values): `W` shifted slices in one pass (vector lanes over `i`).
#[inline(always)]
fn window_min_fixed<const W: usize>(a: &[f64], out: &mut [f64], dist: &[f64]) {
    let n = out.len();
    let s: [&[f64]; W] = std::array::from_fn(|j| &a[j..j + n]);
    let dist = &dist[..n];
    for (i, (o, &dd)) in out.iter_mut().zip(dist).enumerate() {
        let mut m = s[0][i];
        for sj in &s[1..] {
            m = fmin(m, sj[i]);
        }
        *o = m + dd;
    }
}

/// `out[i] = min(a[i..i + w]) + dist[i]` for every `i < out.len()` (`a` holds
/// `out.len() + w - 1` values), for any width `w >= 1`: minima of widths 1, 2, 4, .. `p` by
/// doubling (each a vectorised pass over shifted slices, in `t1` / `t2`), then the two
/// overlapping windows of width `p` that cover `w`. Minima are exact, so this is the same
/// value as the direct minimum.
#[inline(always)]
fn window_min(a: &[f64], w: usize, out: &mut [f64], dist: &[f64], t1: &mut [f64], t2: &mut [f64]) {
    let n = out.len();
    match w {
        1 => return window_min_fixed::<1>(a, out, dist),
        2 => return window_min_fixed::<2>(a, out, dist),
        3 => return window_min_fixed::<3>(a, out, dist),
        4 => return window_min_fixed::<4>(a, out, dist),
        5 => return window_min_fixed::<5>(a, out, dist),
        6 => return window_min_fixed::<6>(a, out, dist),
        7 => return window_min_fixed::<7>(a, out, dist),
        8 => return window_min_fixed::<8>(a, out, dist),
        9 => return window_min_fixed::<9>(a, out, dist),
        _ => {}
    }
    let total = n + w - 1;
    let a = &a[..total];
    // level 1: width 2 from `a` into t1
    let mut p = 1;
    let mut len = total - 1; // values of width 2p valid in the destination
    {
        let dst = &mut t1[..len];
        for (d, (&x, &y)) in dst.iter_mut().zip(a[..len].iter().zip(&a[1..=len])) {
            *d = fmin(x, y);
        }
    }
    p *= 2;
    let mut in_t1 = true;
    while 2 * p <= w {
        let next = len - p;
        let (src, dst): (&[f64], &mut [f64]) = if in_t1 {
            (&t1[..len], &mut t2[..next])
        } else {
            (&t2[..len], &mut t1[..next])
        };
        for (d, (&x, &y)) in dst
            .iter_mut()
            .zip(src[..next].iter().zip(&src[p..p + next]))
        {
            *d = fmin(x, y);
        }
        len = next;
        p *= 2;
        in_t1 = !in_t1;
    }
    let src: &[f64] = if in_t1 { &t1[..len] } else { &t2[..len] };
    let r = w - p; // 0 <= r < p: windows [i, i + p) and [i + r, i + r + p) cover [i, i + w)
    for (i, (o, &dd)) in out.iter_mut().zip(&dist[..n]).enumerate() {
        *o = fmin(src[i], src[i + r]) + dd;
    }
}

/// `b[f] = min(start, a[0..=f]) + dist[f]` for every `f < b.len()`: a running minimum.
/// Four frames at a time: the minimum up to frame `f` is the minimum up to `f - 4` and of
/// the window `a[f-3..=f]`, so the only dependent step is one vector minimum per four
/// frames (the windows are shifted loads), and the distances are added as it goes. The
/// minimum is exact in any order: the same bits as the plain loop.
/// Returns the minimum of `start` and all of `a[..b.len()]`.
#[inline(always)]
fn prefix_min(a: &[f64], b: &mut [f64], dist: &[f64], start: f64) -> f64 {
    const K: usize = 4;
    let n = b.len();
    let (a, dist) = (&a[..n], &dist[..n]);
    if n < 2 * K {
        let mut m = start;
        for ((bb, &x), &dd) in b.iter_mut().zip(a).zip(dist) {
            m = fmin(m, x);
            *bb = m + dd;
        }
        return m;
    }
    // per lane `l`, the minimum up to frame `f + l` of the block at `f`
    let mut low = [start; K];
    let mut m = start;
    for (l, v) in low.iter_mut().enumerate() {
        m = fmin(m, a[l]);
        *v = m;
        b[l] = m + dist[l];
    }
    low = running_blocks::<false>(a, b, dist, low);
    let mut m = low[K - 1];
    for f in n - n % K..n {
        m = fmin(m, a[f]);
        b[f] = m + dist[f];
    }
    m
}

/// Scratch buffers of the wide windows (twice a template's length).
pub(super) struct Scratch {
    t1: Vec<f64>,
    t2: Vec<f64>,
}

impl Scratch {
    pub(super) fn new(len: usize) -> Self {
        Scratch {
            t1: vec![0.0; len],
            t2: vec![0.0; len],
        }
    }
}

/// One time step of one template's column with advances of up to `jmax` frames:
/// `b[f] = dist[f] + min(a[f - jmax ..= f])` (clipped at frame 0), frame 0 also from
/// `entry`. `jmax = 2` is [`relax`]; `jmax >= len - 1` a running minimum.
#[inline(always)]
fn relax_wide(a: &[f64], b: &mut [f64], dist: &[f64], entry: f64, jmax: usize, sc: &mut Scratch) {
    let len = a.len();
    if jmax >= len - 1 {
        prefix_min(a, b, dist, f64::INFINITY);
    } else {
        // frames < jmax: windows clipped at frame 0 (a running minimum)
        prefix_min(a, &mut b[..jmax], dist, f64::INFINITY);
        window_min(
            a,
            jmax + 1,
            &mut b[jmax..],
            &dist[jmax..],
            &mut sc.t1,
            &mut sc.t2,
        );
    }
    // the entry reaches frame 0 only
    b[0] = fmin(entry, a[0]) + dist[0];
}

/// [`back_step`] with advances of up to `jmax` frames:
/// `out[m] = dist[m] + min(rev[m ..= m + jmax])` (clipped at the last frame; `rev` holds at
/// least `out.len()` values, any beyond are ignored).
#[inline(always)]
fn back_step_wide(rev: &[f64], out: &mut [f64], dist: &[f64], jmax: usize, sc: &mut Scratch) {
    let len = out.len();
    let head = len.saturating_sub(jmax); // frames whose window lies inside the template
    if head > 0 {
        window_min(
            rev,
            jmax + 1,
            &mut out[..head],
            &dist[..head],
            &mut sc.t1,
            &mut sc.t2,
        );
    }
    // frames whose window runs past the last frame: a running minimum from the end
    suffix_min(&rev[head..len], &mut out[head..], &dist[head..len]);
}

/// `b[i] = min(a[i..]) + dist[i]` for every `i` (the three of one length): [`prefix_min`]
/// run from the end, four frames at a time (the minimum from frame `i` is the minimum from
/// `i + 4` and of the window `a[i..i + 4]`); the minimum is exact in any order, so the same
/// bits as the plain loop.
fn suffix_min(a: &[f64], b: &mut [f64], dist: &[f64]) {
    const K: usize = 4;
    let n = b.len();
    let (a, dist) = (&a[..n], &dist[..n]);
    let inf = f64::INFINITY;
    if n < 2 * K {
        let mut m = inf;
        for i in (0..n).rev() {
            m = fmin(m, a[i]);
            b[i] = m + dist[i];
        }
        return;
    }
    // per lane `l`, the minimum from frame `i + l` of the block at `i` (the last block first)
    let last = n - K;
    let mut high = [inf; K];
    let mut m = inf;
    for l in (0..K).rev() {
        m = fmin(m, a[last + l]);
        high[l] = m;
        b[last + l] = m + dist[last + l];
    }
    high = running_blocks::<true>(a, b, dist, high);
    let mut m = high[0];
    for i in (0..n % K).rev() {
        m = fmin(m, a[i]);
        b[i] = m + dist[i];
    }
}

/// The blocks of four frames after the first of [`prefix_min`] (`BACK` false: block `q` at
/// frame `4 q`) or of [`suffix_min`] (`BACK`: at `n - 4 (q + 1)`, `n` the length of the
/// three), `q` in `1..n / 4`: each lane takes the minimum of its window of four frames
/// (back toward the first block) and of the lane's minimum a block before (`low`: the first
/// block's), then its distance. Returns the last block's minima.
#[inline(always)]
fn running_blocks<const BACK: bool>(
    a: &[f64],
    b: &mut [f64],
    dist: &[f64],
    low: [f64; 4],
) -> [f64; 4] {
    let n = b.len();
    assert!(a.len() == n && dist.len() == n && n >= 8);
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked on the line above); every block lies within
        // the three slices of length `n` (asserted above) and its windows reach 3 frames
        // toward the first block, which lies within them too.
        return unsafe { running_blocks_avx2::<BACK>(a, b, dist, low) };
    }
    running_blocks_portable::<BACK>(a, b, dist, low)
}

/// Where block `q` of [`running_blocks`] starts.
#[inline(always)]
fn block_at<const BACK: bool>(n: usize, q: usize) -> usize {
    if BACK {
        n - 4 * (q + 1)
    } else {
        4 * q
    }
}

/// [`running_blocks`] in AVX registers (the compiler keeps the portable loop's lanes
/// scalar): `_mm256_min_pd(p, q)` is [`fmin`]`(p, q)` lane by lane, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn running_blocks_avx2<const BACK: bool>(
    a: &[f64],
    b: &mut [f64],
    dist: &[f64],
    low: [f64; 4],
) -> [f64; 4] {
    use std::arch::x86_64::*;
    let n = b.len();
    let toward: isize = if BACK { 1 } else { -1 };
    let mut lo = _mm256_loadu_pd(low.as_ptr());
    for q in 1..n / 4 {
        let at = block_at::<BACK>(n, q);
        let p = a.as_ptr().add(at);
        let w = _mm256_min_pd(
            _mm256_min_pd(_mm256_loadu_pd(p), _mm256_loadu_pd(p.offset(toward))),
            _mm256_min_pd(
                _mm256_loadu_pd(p.offset(2 * toward)),
                _mm256_loadu_pd(p.offset(3 * toward)),
            ),
        );
        lo = _mm256_min_pd(lo, w);
        let d = _mm256_loadu_pd(dist.as_ptr().add(at));
        _mm256_storeu_pd(b.as_mut_ptr().add(at), _mm256_add_pd(lo, d));
    }
    let mut out = [0.0; 4];
    _mm256_storeu_pd(out.as_mut_ptr(), lo);
    out
}

#[inline(always)]
fn running_blocks_portable<const BACK: bool>(
    a: &[f64],
    b: &mut [f64],
    dist: &[f64],
    mut low: [f64; 4],
) -> [f64; 4] {
    const K: usize = 4;
    let n = b.len();
    for q in 1..n / K {
        let at = block_at::<BACK>(n, q);
        // the block's frames, then shifted 1, 2, 3 frames toward the first block
        let s: [&[f64; K]; K] = std::array::from_fn(|j| {
            let from = if BACK { at + j } else { at - j };
            a[from..from + K].try_into().expect("K frames")
        });
        let out: &mut [f64; K] = (&mut b[at..at + K]).try_into().expect("K frames");
        let dd: &[f64; K] = dist[at..at + K].try_into().expect("K frames");
        for l in 0..K {
            let w = fmin(fmin(s[0][l], s[1][l]), fmin(s[2][l], s[3][l]));
            low[l] = fmin(low[l], w);
            out[l] = low[l] + dd[l];
        }
    }
    low
}

/// A chain's segments: (template, start, stop, cost).
pub(super) type Segments = Vec<(usize, usize, usize, f64)>;

/// One template's dynamic-programming column in one chain state.
struct Row {
    /// Chain state it enters from (classes used before it, as a bit set; 0 for `Repeat`).
    from: usize,
    /// Chain state it leaves to.
    to: usize,
    template: usize,
    /// Offset of its frames in the concatenated state vectors.
    offset: usize,
    /// Added to the cost of entering it (the relaxation's price of its class; else 0).
    penalty: f64,
}

/// A chain of templates: which template may follow which (through chain states), the
/// states a chain may start in (0) and may end in (`accept`, the best of them is taken).
pub(super) struct Chain {
    frames: Frames,
    rows: Vec<Row>,
    states: usize,
    accept: Vec<usize>,
    /// A row leaving state `from` is entered from the best chain ending in any state
    /// `<= from` (a running minimum over the states: a known order with skips).
    prefix: bool,
    /// Polled between samples; once cancelled the passes stop early (their results are
    /// then meaningless, and the caller returns [`Error::Interrupted`]).
    cancel: Cancel,
    /// Per template, the most frames it advances per sample (at least 1; 2: [`relax`]).
    advance: Vec<usize>,
}

impl Chain {
    /// Rows from `(from, to, template)` transitions.
    fn new(
        ys: &[ArrayView2<f64>],
        moves: &[(usize, usize, usize)],
        states: usize,
        accept: Vec<usize>,
    ) -> Self {
        let frames = Frames::new(ys);
        let mut offset = 0;
        let rows = moves
            .iter()
            .map(|&(from, to, template)| {
                let row = Row {
                    from,
                    to,
                    template,
                    offset,
                    penalty: 0.0,
                };
                offset += frames.lens[template];
                row
            })
            .collect();
        Chain {
            frames,
            rows,
            states,
            accept,
            prefix: false,
            cancel: Cancel::never(),
            advance: vec![DEFAULT_MAX_ADVANCE; ys.len()],
        }
    }

    /// The chain, stopping early once `cancel` is cancelled.
    pub(super) fn polling(mut self, cancel: &Cancel) -> Self {
        self.cancel = cancel.clone();
        self
    }

    /// The chain with templates advancing up to `advance` frames per sample (at least 1).
    #[cfg(test)]
    pub(super) fn advancing(mut self, advance: usize) -> Self {
        self.advance.fill(advance.max(1));
        self
    }

    /// The chain with template `j` advancing up to `advance[j]` frames per sample (at
    /// least 1; one value per template).
    pub(super) fn advancing_each(mut self, advance: &[usize]) -> Self {
        debug_assert_eq!(advance.len(), self.advance.len());
        for (a, &b) in self.advance.iter_mut().zip(advance) {
            *a = b.max(1);
        }
        self
    }

    /// Any sequence of the templates allowed by `occurrence`.
    pub(super) fn of(
        occurrence: Occurrence,
        ys: &[ArrayView2<f64>],
        classes: &[usize],
        n_classes: usize,
    ) -> Self {
        let mut moves = Vec::new();
        match occurrence {
            Occurrence::Repeat => moves.extend((0..ys.len()).map(|j| (0, 0, j))),
            Occurrence::Once | Occurrence::Subset => {
                for from in 0..1usize << n_classes {
                    for (j, &c) in classes.iter().enumerate() {
                        if from & (1 << c) == 0 {
                            moves.push((from, from | (1 << c), j));
                        }
                    }
                }
            }
        }
        let (states, accept) = match occurrence {
            Occurrence::Repeat => (1, vec![0]),
            Occurrence::Once => (1 << n_classes, vec![(1 << n_classes) - 1]),
            Occurrence::Subset => (1 << n_classes, (1..1 << n_classes).collect()),
        };
        Chain::new(ys, &moves, states, accept)
    }

    /// The classes in `order` (each at most once; checked by `check_order`): state `p` is
    /// "positions `< p` done". `Once` takes every position in turn; `Subset` may skip any,
    /// a row of position `p` being entered from the best chain in any state `<= p`.
    pub(super) fn ordered(
        occurrence: Occurrence,
        ys: &[ArrayView2<f64>],
        classes: &[usize],
        order: &[usize],
    ) -> Self {
        let mut moves = Vec::new();
        for (p, &c) in order.iter().enumerate() {
            moves.extend(
                (0..ys.len())
                    .filter(|&j| classes[j] == c)
                    .map(|j| (p, p + 1, j)),
            );
        }
        let n = order.len();
        let subset = occurrence == Occurrence::Subset;
        let accept = if subset { (1..=n).collect() } else { vec![n] };
        let mut chain = Chain::new(ys, &moves, n + 1, accept);
        chain.prefix = subset;
        chain
    }

    /// The repeat chain with a price on entering each class (`price[class]`).
    pub(super) fn priced(ys: &[ArrayView2<f64>], classes: &[usize], price: &[f64]) -> Self {
        let moves: Vec<_> = (0..ys.len()).map(|j| (0, 0, j)).collect();
        let mut chain = Chain::new(ys, &moves, 1, vec![0]);
        for row in &mut chain.rows {
            row.penalty = price[classes[row.template]];
        }
        chain
    }

    /// Exactly one of the templates, aligned to all of the input.
    pub(super) fn single(ys: &[ArrayView2<f64>]) -> Self {
        let moves: Vec<_> = (0..ys.len()).map(|j| (0, 1, j)).collect();
        Chain::new(ys, &moves, 2, vec![1])
    }

    /// The accepting state with the least cost at the last sample (the first of equals),
    /// and that cost.
    fn best_accept(&self, end_cost: &[f64], t: usize) -> (usize, f64) {
        let last = &end_cost[(t - 1) * self.states..];
        self.accept
            .iter()
            .fold((self.accept[0], f64::INFINITY), |(bs, bc), &s| {
                if last[s] < bc {
                    (s, last[s])
                } else {
                    (bs, bc)
                }
            })
    }

    /// Per sample and state, the least end cost over the states `<= ` it (`None` once
    /// cancelled).
    fn running_min(&self, end_cost: &[f64]) -> Option<Vec<f64>> {
        let mut pre = Vec::with_capacity(end_cost.len());
        let every = Cancel::every(self.states);
        for (i, k) in end_cost.chunks(self.states).enumerate() {
            if i % every == 0 && self.cancel.is_cancelled() {
                return None;
            }
            let mut m = f64::INFINITY;
            pre.extend(k.iter().map(|&e| {
                m = m.min(e);
                m
            }));
        }
        Some(pre)
    }

    /// The cost of the best chain over `x` (`inf` if none reaches the end).
    pub(super) fn cost(&self, x: ArrayView2<f64>) -> f64 {
        let x = x.as_standard_layout();
        let xs = x.as_slice().expect("standard layout");
        let (end_cost, _) = self.forward(xs, x.ncols());
        if self.cancel.is_cancelled() {
            return f64::INFINITY; // the pass stopped early; the caller reports it
        }
        self.best_accept(&end_cost, x.nrows()).1
    }

    /// The forward pass over `xs` (row-major, `d` columns): per sample and chain state, the
    /// cost of the best chain ending there and its last row.
    ///
    /// On x86-64 CPUs with AVX2 the same code is compiled a second time for 4-lane vectors
    /// (about twice as fast); the operations and their order are the same (no FMA
    /// contraction in Rust), so the result is bit-identical on every CPU.
    pub(super) fn forward(&self, xs: &[f64], d: usize) -> (Vec<f64>, Vec<usize>) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked on the line above.
            return unsafe { self.forward_avx2(xs, d) };
        }
        self.forward_portable(xs, d)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn forward_avx2(&self, xs: &[f64], d: usize) -> (Vec<f64>, Vec<usize>) {
        self.forward_portable(xs, d)
    }

    #[inline(always)]
    pub(super) fn forward_portable(&self, xs: &[f64], d: usize) -> (Vec<f64>, Vec<usize>) {
        match Lanes::of(self) {
            Some(lanes) => self.forward_lanes(&lanes, xs, d),
            None => self.forward_rows(xs, d),
        }
    }

    /// [`Chain::forward`] in the row layout (each row's frames contiguous).
    #[inline(always)]
    fn forward_rows(&self, xs: &[f64], d: usize) -> (Vec<f64>, Vec<usize>) {
        let (t, states) = (xs.len() / d, self.states);
        let lens = &self.frames.lens;
        let cells = self.rows.last().map_or(0, |r| r.offset + lens[r.template]);
        let inf = f64::INFINITY;
        let (mut cost, mut next) = (vec![inf; cells], vec![inf; cells]);
        let mut dist = vec![0.0; self.frames.columns[0].len()];
        // Grown sample by sample (reserved, not filled, up front): their pages, up to
        // gigabytes, are touched as the pass goes, between polls of `cancel`.
        let mut end_cost = Vec::with_capacity(t * states);
        let mut end_row = Vec::with_capacity(t * states);
        let mut alive = vec![false; self.rows.len()];
        // The running minimum of the previous sample's end costs (prefix chains only).
        let mut pre = vec![inf; if self.prefix { states } else { 0 }];
        let every = Cancel::every(cells + dist.len());
        let wide = self.advance.iter().any(|&a| a != 2);
        let mut scratch = Scratch::new(if wide {
            lens.iter().copied().max().unwrap_or(0)
        } else {
            0
        });
        for k in 0..t {
            if k % every == 0 && self.cancel.is_cancelled() {
                break; // `end_cost` is short: callers check `cancel` before using it
            }
            end_cost.resize((k + 1) * states, inf);
            end_row.resize((k + 1) * states, usize::MAX);
            self.frames.distances(&xs[k * d..(k + 1) * d], &mut dist);
            if self.prefix && k > 0 {
                let prev = &end_cost[(k - 1) * states..k * states];
                let mut m = inf;
                for (p, &e) in pre.iter_mut().zip(prev) {
                    m = m.min(e);
                    *p = m;
                }
            }
            for (r, row) in self.rows.iter().enumerate() {
                let entry = match k {
                    0 if row.from == 0 || self.prefix => 0.0,
                    0 => inf,
                    _ if self.prefix => pre[row.from],
                    _ => end_cost[(k - 1) * states + row.from],
                } + row.penalty;
                // A row nothing has entered yet is all infinite: skip it until it is.
                if !alive[r] {
                    if entry == inf {
                        continue;
                    }
                    alive[r] = true;
                }
                let (o, len) = (row.offset, lens[row.template]);
                let dj = &dist[self.frames.offset[row.template]..][..len];
                let advance = self.advance[row.template];
                if advance != 2 {
                    let (a, b) = (&cost[o..o + len], &mut next[o..o + len]);
                    relax_wide(a, b, dj, entry, advance, &mut scratch);
                } else {
                    relax(&cost[o..o + len], &mut next[o..o + len], dj, entry);
                }
                let last = next[o + len - 1];
                let e = k * states + row.to;
                if last < end_cost[e] {
                    end_cost[e] = last;
                    end_row[e] = r;
                }
            }
            std::mem::swap(&mut cost, &mut next);
        }
        (end_cost, end_row)
    }

    /// The best chain over `x`: (template, start, stop, cost) per segment, or `None` if no
    /// chain reaches the end.
    pub(super) fn run(&self, x: ArrayView2<f64>) -> Option<Segments> {
        let x = x.as_standard_layout();
        let xs = x.as_slice().expect("standard layout");
        let (t, d, states) = (x.nrows(), x.ncols(), self.states);
        let (end_cost, end_row) = self.forward(xs, d);
        if self.cancel.is_cancelled() {
            return None; // the pass stopped early: nothing to trace back
        }
        let inf = f64::INFINITY;
        // What a row leaving state f is entered from: that state's end cost, or for prefix
        // chains the running minimum over the states <= f.
        let pre = if self.prefix {
            self.running_min(&end_cost)?
        } else {
            Vec::new()
        };
        let source = if self.prefix { &pre } else { &end_cost };
        // floor[a * states + f]: the least cost of a chain in state f ending before sample a
        // (0 for the empty chain): a lower bound of `before(a')` for every a' <= a.
        let mut floor = Vec::with_capacity((t + 1) * states);
        floor.resize(states, inf);
        floor[0] = 0.0;
        if self.prefix {
            floor.fill(0.0);
        }
        let every = Cancel::every(states);
        for a in 1..=t {
            if a % every == 0 && self.cancel.is_cancelled() {
                return None;
            }
            for f in 0..states {
                let v = floor[(a - 1) * states + f].min(source[(a - 1) * states + f]);
                floor.push(v);
            }
        }
        // Back-track from the best accepting state at the last sample.
        let mut segs = Vec::new();
        let (mut k, mut state) = (t, self.best_accept(&end_cost, t).0);
        while k > 0 {
            if self.cancel.is_cancelled() {
                return None;
            }
            let e = (k - 1) * states + state;
            let r = end_row[e];
            if r == usize::MAX {
                return None;
            }
            let (from, penalty) = (self.rows[r].from, self.rows[r].penalty);
            let before = |a: usize| {
                (match a {
                    0 if from == 0 || self.prefix => 0.0,
                    0 => inf,
                    _ => source[(a - 1) * states + from],
                }) + penalty
            };
            let lower = |a: usize| floor[a * states + from] + penalty;
            let a = self.start_of(
                xs,
                d,
                self.rows[r].template,
                k - 1,
                end_cost[e],
                &before,
                &lower,
            );
            // A sum of squared distances: the difference of the two rounded sums can come
            // out below zero by rounding (values of very different sizes), never the cost.
            let cost = (end_cost[e] - before(a)).max(0.0);
            segs.push((self.rows[r].template, a, k, cost));
            state = match a {
                _ if !self.prefix => from,
                0 => 0,
                // The state the running minimum came from (the first of equals).
                _ => {
                    let ends = &end_cost[(a - 1) * states..][..=from];
                    let m = source[(a - 1) * states + from];
                    ends.iter().position(|&c| c == m).unwrap_or(0)
                }
            };
            k = a;
        }
        (state == 0).then(|| {
            segs.reverse();
            segs
        })
    }

    /// Where the segment of template `j` that ends at sample `last` started: the `a` that
    /// minimises `before(a) + cost of warping j onto a..=last`, by the step pattern run
    /// backwards from `last` (`before(a)` is the best chain ending at `a - 1`). The forward
    /// pass knows the optimum, `target`: the first start (going back) that reaches it, to
    /// rounding, is taken. Otherwise costs are non-negative, so the search stops once the
    /// cheapest frame plus `lower(a)` (a lower bound of `before` at and below `a`) costs
    /// more than the best start found.
    #[allow(clippy::too_many_arguments)]
    fn start_of(
        &self,
        xs: &[f64],
        d: usize,
        j: usize,
        last: usize,
        target: f64,
        before: &dyn Fn(usize) -> f64,
        lower: &dyn Fn(usize) -> f64,
    ) -> usize {
        // Forward and backward sums of the same terms differ by rounding only.
        let reached = target + 1e-12 * target.abs() + f64::MIN_POSITIVE;
        let len = self.frames.lens[j];
        let inf = f64::INFINITY;
        let (mut rev, mut nxt) = (vec![inf; len + 2], vec![inf; len + 2]);
        let mut dist = vec![0.0; len];
        let (mut best, mut start) = (inf, last);
        let advance = self.advance[j];
        let mut scratch = Scratch::new(if advance == 2 { 0 } else { len });
        let every = Cancel::every(3 * len);
        for a in (0..=last).rev() {
            if (last - a) % every == every - 1 && self.cancel.is_cancelled() {
                return start;
            }
            self.frames
                .distances_of(j, &xs[a * d..(a + 1) * d], &mut dist);
            if a == last {
                nxt[..len].fill(inf);
                nxt[len - 1] = dist[len - 1]; // 0 + dist: the segment ends on the last frame
            } else {
                if advance == 2 {
                    back_step(&rev, &mut nxt[..len], &dist);
                } else {
                    back_step_wide(&rev, &mut nxt[..len], &dist, advance, &mut scratch);
                }
            }
            std::mem::swap(&mut rev, &mut nxt);
            let total = rev[0] + before(a);
            if total <= reached {
                return a;
            }
            if total <= best {
                (best, start) = (total, a);
            }
            let cheapest = least(&rev[..len]);
            if a > 0 && cheapest + lower(a) >= best {
                break;
            }
        }
        start
    }
}

/// Per frame `i` of `x`, the least cost of warping one of `ys` onto all of `x[..=i]`
/// (`inf` where none fits, or where `cancel` stopped the pass): every prefix's
/// [`best_single`] in one pass. `advance[j]` is template `j`'s.
pub(crate) fn prefix_costs(
    x: ArrayView2<f64>,
    ys: &[ArrayView2<f64>],
    cancel: &Cancel,
    advance: &[usize],
) -> Vec<f64> {
    let mut out = vec![f64::INFINITY; x.nrows()];
    if ys.is_empty() || x.nrows() == 0 {
        return out;
    }
    let chain = Chain::single(ys).polling(cancel).advancing_each(advance);
    let x = x.as_standard_layout();
    let (end_cost, _) = chain.forward(x.as_slice().expect("standard layout"), x.ncols());
    for (o, c) in out.iter_mut().zip(end_cost.chunks(chain.states)) {
        *o = c[1];
    }
    out
}

/// The least cost of warping one of `ys` onto all of `x`; `inf` if none fits.
/// `advance[j]` is template `j`'s.
pub(crate) fn best_single(
    x: ArrayView2<f64>,
    ys: &[ArrayView2<f64>],
    cancel: &Cancel,
    advance: &[usize],
) -> f64 {
    if ys.is_empty() || x.nrows() == 0 {
        return f64::INFINITY;
    }
    Chain::single(ys)
        .polling(cancel)
        .advancing_each(advance)
        .cost(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    #[test]
    fn distances_of_every_width_are_the_column_order_sums() {
        // the fixed-width kernels (1..=8) and the column loop of wider inputs give the bits
        // of the definition: (x_0 - y_0)^2, then + (x_c - y_c)^2 for c = 1.. in order
        for d in 1..=11 {
            let y = |n: usize, seed: usize| {
                Array2::from_shape_fn((n, d), |(m, c)| {
                    ((m * 31 + c * 7 + seed) % 23) as f64 * 0.1 + 1e3
                })
            };
            let ys = [y(9, 1), y(5, 2)];
            let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
            let frames = Frames::new(&views);
            let xk: Vec<f64> = (0..d).map(|c| 1e3 + 0.3 * c as f64).collect();
            let want = |y: &Array2<f64>| -> Vec<u64> {
                y.rows()
                    .into_iter()
                    .map(|r| {
                        let mut sum = (xk[0] - r[0]) * (xk[0] - r[0]);
                        for c in 1..d {
                            sum += (xk[c] - r[c]) * (xk[c] - r[c]);
                        }
                        sum.to_bits()
                    })
                    .collect()
            };
            let mut all = vec![0.0; 14];
            frames.distances(&xk, &mut all);
            let bits = |v: &[f64]| v.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&all[..9]), want(&ys[0]), "d={d}");
            assert_eq!(bits(&all[9..]), want(&ys[1]), "d={d}");
            let mut second = vec![0.0; 5];
            frames.distances_of(1, &xk, &mut second);
            assert_eq!(bits(&second), want(&ys[1]), "d={d}");
        }
    }

    /// A reproducible sequence in `[0, 1)` (with repeats, so minima tie).
    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut z = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..n)
            .map(|_| {
                z ^= z << 13;
                z ^= z >> 7;
                z ^= z << 17;
                ((z >> 11) % 97) as f64 / 97.0
            })
            .collect()
    }

    const ADVANCES: [usize; 16] = [
        1,
        2,
        3,
        4,
        5,
        7,
        8,
        9,
        10,
        15,
        16,
        17,
        31,
        64,
        1000,
        usize::MAX,
    ];

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn wide_steps_are_their_definitions() {
        // relax_wide / back_step_wide: the minimum over the window (clipped at the ends)
        // plus the distance, bit for bit, for every advance (wider than the template too);
        // at 2 the same bits as the classic relax / back_step
        for len in [1, 2, 3, 4, 5, 9, 17, 31, 32, 33, 40, 64, 100, 257] {
            for (seed, &jmax) in ADVANCES.iter().enumerate() {
                let a = noise(len, seed as u64 + 7 * len as u64);
                let dist = noise(len, 1000 + seed as u64);
                let entry = [0.01, f64::INFINITY, 0.5][seed % 3];
                let mut sc = Scratch::new(len);
                let mut got = vec![f64::NAN; len];
                relax_wide(&a, &mut got, &dist, entry, jmax, &mut sc);
                let want: Vec<f64> = (0..len)
                    .map(|f| {
                        let lo = f.saturating_sub(jmax);
                        let mut m = a[lo..=f].iter().fold(f64::INFINITY, |m, &v| m.min(v));
                        if f == 0 {
                            m = m.min(entry);
                        }
                        m + dist[f]
                    })
                    .collect();
                assert_eq!(bits(&got), bits(&want), "relax len={len} J={jmax}");
                if jmax == 2 {
                    let mut classic = vec![f64::NAN; len];
                    relax(&a, &mut classic, &dist, entry);
                    assert_eq!(bits(&got), bits(&classic), "relax len={len}");
                }
                // backwards: rev with two trailing infinities (as start_of keeps it)
                let mut rev = a.clone();
                rev.extend([f64::INFINITY; 2]);
                let mut got = vec![f64::NAN; len];
                back_step_wide(&rev, &mut got, &dist, jmax, &mut sc);
                let want: Vec<f64> = (0..len)
                    .map(|m| {
                        let hi = m.saturating_add(jmax).min(len - 1);
                        a[m..=hi].iter().fold(f64::INFINITY, |x, &v| x.min(v)) + dist[m]
                    })
                    .collect();
                assert_eq!(bits(&got), bits(&want), "back_step len={len} J={jmax}");
                if jmax == 2 {
                    let mut classic = vec![f64::NAN; len];
                    back_step(&rev, &mut classic, &dist);
                    assert_eq!(bits(&got), bits(&classic), "back_step len={len}");
                }
            }
        }
    }

    /// The repeat chain's cost by the definition: a full table per template, frame `f` at
    /// sample `k` from frames `f - jmax[j] ..= f` at `k - 1` (template `j`), frame 0 also
    /// from the best end at `k - 1` (0 before the first sample).
    fn repeat_cost_by_definition(x: &Array2<f64>, ys: &[Array2<f64>], jmax: &[usize]) -> f64 {
        let t = x.nrows();
        let d2 = |k: usize, y: &Array2<f64>, f: usize| {
            let mut s = (x[[k, 0]] - y[[f, 0]]) * (x[[k, 0]] - y[[f, 0]]);
            for c in 1..x.ncols() {
                s += (x[[k, c]] - y[[f, c]]) * (x[[k, c]] - y[[f, c]]);
            }
            s
        };
        let mut cols: Vec<Vec<f64>> = ys.iter().map(|y| vec![f64::INFINITY; y.nrows()]).collect();
        let mut end = 0.0;
        for k in 0..t {
            let mut new_end = f64::INFINITY;
            for ((y, col), &jmax) in ys.iter().zip(cols.iter_mut()).zip(jmax) {
                let prev = col.clone();
                for f in 0..y.nrows() {
                    let lo = f.saturating_sub(jmax);
                    let mut m = prev[lo..=f].iter().fold(f64::INFINITY, |m, &v| m.min(v));
                    if f == 0 {
                        m = m.min(end);
                    }
                    col[f] = m + d2(k, y, f);
                }
                new_end = new_end.min(col[y.nrows() - 1]);
            }
            end = new_end;
        }
        end
    }

    #[test]
    fn wide_chains_cost_their_definition_and_trace_back_to_it() {
        let mk = |n: usize, seed: u64| {
            let v = noise(2 * n, seed);
            Array2::from_shape_fn((n, 2), |(m, c)| v[2 * m + c] + 0.02 * m as f64)
        };
        let x = mk(150, 1);
        let ys = [mk(12, 2), mk(40, 3), mk(5, 4), mk(70, 5)];
        let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
        let classes = [0, 1, 2, 1];
        let never = Cancel::never();
        for &jmax in &ADVANCES {
            let want = repeat_cost_by_definition(&x, &ys, &[jmax; 4]);
            let chain = Chain::of(Occurrence::Repeat, &views, &classes, 3).advancing(jmax);
            assert_eq!(chain.cost(x.view()).to_bits(), want.to_bits(), "J={jmax}");
            // the trace-back: segments cover the input, each costs its template's warp
            let segs = chain.run(x.view()).expect("a chain");
            assert_eq!((segs[0].1, segs.last().unwrap().2), (0, x.nrows()));
            let mut total = 0.0;
            for w in segs.windows(2) {
                assert_eq!(w[0].2, w[1].1);
            }
            for &(j, a, b, cost) in &segs {
                let alone =
                    best_single(x.slice(ndarray::s![a..b, ..]), &[views[j]], &never, &[jmax]);
                assert!(
                    (alone - cost).abs() <= 1e-9 * want,
                    "J={jmax}: {alone} {cost}"
                );
                total += cost;
            }
            assert!(
                (total - want).abs() <= 1e-9 * want,
                "J={jmax}: {total} {want}"
            );
            // wider advances never cost more (the step pattern only gains moves)
            if jmax > 1 {
                let narrower = Chain::of(Occurrence::Repeat, &views, &classes, 3)
                    .advancing(jmax / 2)
                    .cost(x.view());
                assert!(want <= narrower);
            }
            // the exact once-chain too: its single segments cost their definitions
            let once = Chain::of(Occurrence::Once, &views, &classes, 3).advancing(jmax);
            let segs = once.run(x.view()).expect("a once chain");
            for &(j, a, b, cost) in &segs {
                let alone =
                    best_single(x.slice(ndarray::s![a..b, ..]), &[views[j]], &never, &[jmax]);
                assert!(
                    (alone - cost).abs() <= 1e-9 * want.max(cost),
                    "J={jmax}: {alone} {cost}"
                );
            }
        }
        // 2 is the default chain, bit for bit
        let a = Chain::of(Occurrence::Once, &views, &classes, 3);
        let b = Chain::of(Occurrence::Once, &views, &classes, 3).advancing(2);
        assert_eq!(a.run(x.view()), b.run(x.view()));
        // each template its own advance (the default's pace): its definition, and every
        // segment traced back costs its own template's warp at that template's advance
        for each in [[2, 7, 1, usize::MAX], [usize::MAX, 2, 3, 2], [1, 1, 40, 5]] {
            let want = repeat_cost_by_definition(&x, &ys, &each);
            let chain = Chain::of(Occurrence::Repeat, &views, &classes, 3).advancing_each(&each);
            assert_eq!(chain.cost(x.view()).to_bits(), want.to_bits(), "{each:?}");
            for occurrence in [Occurrence::Repeat, Occurrence::Once, Occurrence::Subset] {
                let chain = Chain::of(occurrence, &views, &classes, 3).advancing_each(&each);
                let segs = chain.run(x.view()).expect("a chain");
                let mut total = 0.0;
                for &(j, a, b, cost) in &segs {
                    let alone = best_single(
                        x.slice(ndarray::s![a..b, ..]),
                        &[views[j]],
                        &never,
                        &each[j..=j],
                    );
                    assert!(
                        (alone - cost).abs() <= 1e-9 * want.max(cost),
                        "{each:?}: {alone} {cost}"
                    );
                    total += cost;
                }
                let whole = chain.cost(x.view());
                assert!(
                    (total - whole).abs() <= 1e-9 * whole,
                    "{each:?} {occurrence:?}"
                );
            }
            // one template's advance changed changes only what that template can do: the
            // same as all templates at it where every one has it
            let same =
                Chain::of(Occurrence::Once, &views, &classes, 3).advancing_each(&[each[0]; 4]);
            let uniform = Chain::of(Occurrence::Once, &views, &classes, 3).advancing(each[0]);
            assert_eq!(same.run(x.view()), uniform.run(x.view()));
        }
    }

    #[test]
    fn lanes_give_the_row_layout_s_end_costs_and_rows_bit_for_bit() {
        let mk = |n: usize, d: usize, seed: u64| {
            let v = noise(d * n, seed);
            Array2::from_shape_fn((n, d), |(m, c)| v[d * m + c] + 0.01 * m as f64)
        };
        let mut compared = 0;
        // 4, 8, 16, 32 and 64 rows a template: one chunk of lanes, several, and each width
        let cases = [
            (3, 1, 2),
            (4, 2, 1),
            (5, 1, 4),
            (3, 3, 3),
            (6, 1, 2),
            (7, 1, 1),
        ];
        for (case, &(c, per_class, d)) in cases.iter().enumerate() {
            let seed = 10 * case as u64;
            let x = mk(90, d, seed);
            let ys: Vec<Array2<f64>> = (0..c * per_class)
                .map(|j| mk(3 + (j * 7 + case) % 23, d, seed + 1 + j as u64))
                .collect();
            let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
            let classes: Vec<usize> = (0..ys.len()).map(|j| j % c).collect();
            let longest = ys.iter().map(|y| y.nrows()).max().unwrap();
            let xs = x.as_slice().unwrap();
            // per template: its own pace, from 2 (the classic pattern) to every frame; and
            // one advance for all, windows of 3 to 8 frames among them
            let paces: Vec<usize> = (0..ys.len())
                .map(|j| [2, 3, 5, usize::MAX][(j + case) % 4])
                .collect();
            for occurrence in [Occurrence::Once, Occurrence::Subset] {
                let chains = [
                    usize::MAX,
                    longest - 1,
                    longest + 5,
                    longest - 2,
                    2,
                    3,
                    4,
                    5,
                    6,
                    7,
                ]
                .map(|advance| {
                    (
                        format!("J={advance}"),
                        Chain::of(occurrence, &views, &classes, c).advancing(advance),
                    )
                });
                let each = Chain::of(occurrence, &views, &classes, c).advancing_each(&paces);
                for (what, chain) in chains.into_iter().chain([(format!("J={paces:?}"), each)]) {
                    assert!(Lanes::of(&chain).is_some(), "case {case}: the lanes apply");
                    let (ec, er) = chain.forward_portable(xs, d);
                    let (rc, rr) = chain.forward_rows(xs, d);
                    assert_eq!(bits(&ec), bits(&rc), "case {case} {occurrence:?} {what}");
                    assert_eq!(er, rr, "case {case} {occurrence:?} {what}");
                    assert!(ec.iter().filter(|v| v.is_finite()).count() > 100);
                    compared += 1;
                }
            }
        }
        assert_eq!(compared, 132);
        // chains with one row per template (a known order, the repeat chain) keep the rows
        let ys = [mk(8, 2, 1), mk(9, 2, 2)];
        let views: Vec<ArrayView2<f64>> = ys.iter().map(|y| y.view()).collect();
        let chain = Chain::of(Occurrence::Repeat, &views, &[0, 1], 2).advancing(usize::MAX);
        assert!(Lanes::of(&chain).is_none());
    }

    #[test]
    fn the_suffix_minimum_is_its_definition() {
        for n in 0..140 {
            let a = noise(n, n as u64 + 3);
            let dist = noise(n, n as u64 + 99);
            let mut got = vec![f64::NAN; n];
            suffix_min(&a, &mut got, &dist);
            let want: Vec<f64> = (0..n)
                .map(|i| a[i..].iter().fold(f64::INFINITY, |m, &v| fmin(m, v)) + dist[i])
                .collect();
            assert_eq!(bits(&got), bits(&want), "n = {n}");
        }
    }

    #[test]
    fn the_block_kernels_are_the_portable_ones() {
        // the AVX2 kernels (where this CPU has them) against the portable loops
        for n in [8, 9, 12, 13, 40, 257] {
            let a = noise(n, n as u64 + 11);
            let dist = noise(n, n as u64 + 12);
            let low = [0.3, 0.2, 0.25, 0.1];
            let (mut got, mut want) = (a.clone(), a.clone());
            let l1 = running_blocks::<false>(&a, &mut got, &dist, low);
            let l2 = running_blocks_portable::<false>(&a, &mut want, &dist, low);
            assert_eq!(
                (bits(&got), bits(&l1)),
                (bits(&want), bits(&l2)),
                "prefix n = {n}"
            );
            let h1 = running_blocks::<true>(&a, &mut got, &dist, low);
            let h2 = running_blocks_portable::<true>(&a, &mut want, &dist, low);
            assert_eq!(
                (bits(&got), bits(&h1)),
                (bits(&want), bits(&h2)),
                "suffix n = {n}"
            );
        }
    }

    #[test]
    fn the_prefix_minimum_is_its_definition() {
        // every length about the four-frame blocks, a start above, among and below the
        // values, and a row falling to its minimum late (the carry crosses many blocks)
        for n in 0..140 {
            let mut a = noise(n, n as u64 + 5);
            if n % 3 == 0 && n > 0 {
                a[n - 1] = -1.0;
            }
            let dist = noise(n, n as u64 + 77);
            for start in [f64::INFINITY, 0.5, -2.0] {
                let mut got = vec![f64::NAN; n];
                let low = prefix_min(&a, &mut got, &dist, start);
                let upto = |f: usize| a[..=f].iter().fold(start, |m, &v| fmin(m, v));
                let want: Vec<f64> = (0..n).map(|f| upto(f) + dist[f]).collect();
                assert_eq!(bits(&got), bits(&want), "n = {n}, start = {start}");
                let all = a.iter().fold(start, |m, &v| fmin(m, v));
                assert_eq!(low.to_bits(), all.to_bits(), "n = {n}, start = {start}");
            }
        }
    }
}
