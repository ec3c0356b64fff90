//! The forward pass of a chain with many rows per template (the `2^C` chains of `once` and
//! `subset`): the rows of a template side by side, one vector lane per row.
//!
//! Why: with unbounded advances a row's step is a running minimum over its frames, a serial
//! scan in the row layout (one dependent minimum after another, a few frames per vector at
//! best). A template's rows share its frames and distances, so with them side by side
//! (frame-major: cell `(f, r)` at `f * rows + r`) the scan runs over the frames with the
//! rows in the lanes, and updates its column in place. With an advance bound `J` (each
//! template's pace) a frame takes the least of the last `J + 1` frames' costs before this
//! sample, in blocks of `J + 1` frames (three minima a cell whatever `J`); in the row layout
//! such a row was a windowed minimum of one row at a time. Each cell is formed by the same
//! operations as in the row layout ([`super::relax_wide`], minima being exact in any
//! order): the same bits.

use super::{fmin, Cancel, Chain};

/// The rows of each template side by side.
pub(super) struct Lanes {
    groups: Vec<Group>,
    cells: usize,
    /// Per row (in the chain's order) its last frame's cell.
    last_cell: Vec<usize>,
    widest: usize,
}

/// One template's rows: cell `(f, r)` at `offset + f * rows.len() + r`.
struct Group {
    template: usize,
    rows: Vec<usize>,
    offset: usize,
    /// The frames a row may advance per sample, `None` where that reaches every frame.
    advance: Option<usize>,
    /// The lanes in chunks whose minima stay in registers: `(width, first lane)`.
    chunks: Vec<(usize, usize)>,
}

/// Rows per template below which the lanes are not worth it (the row layout is kept).
const MIN_LANES: usize = 4;

impl Lanes {
    /// The layout for `chain`, or `None` where it does not apply: a chain entered through a
    /// running minimum over the states (`prefix`), or a template with fewer than
    /// [`MIN_LANES`] rows.
    pub(super) fn of(chain: &Chain) -> Option<Self> {
        let lens = &chain.frames.lens;
        lens.iter().max()?; // no templates: nothing to lay out
        if chain.prefix || chain.rows.is_empty() {
            return None;
        }
        let mut by_template = vec![Vec::new(); lens.len()];
        for (r, row) in chain.rows.iter().enumerate() {
            by_template[row.template].push(r);
        }
        if by_template
            .iter()
            .any(|rows| !rows.is_empty() && rows.len() < MIN_LANES)
        {
            return None;
        }
        let mut last_cell = vec![0; chain.rows.len()];
        let mut offset = 0;
        let mut groups = Vec::new();
        for (template, rows) in by_template.into_iter().enumerate() {
            if rows.is_empty() {
                continue;
            }
            let (len, n) = (lens[template], rows.len());
            for (lane, &r) in rows.iter().enumerate() {
                last_cell[r] = offset + (len - 1) * n + lane;
            }
            let advance = chain.advance[template];
            groups.push(Group {
                template,
                rows,
                offset,
                advance: (advance < len.saturating_sub(1)).then_some(advance),
                chunks: chunks(n),
            });
            offset += len * n;
        }
        let widest = groups.iter().map(|g| g.rows.len()).max().unwrap_or(0);
        Some(Lanes {
            groups,
            cells: offset,
            last_cell,
            widest,
        })
    }

    /// The scratch [`scan_window`] keeps: two blocks of the widest window, 16 lanes.
    fn scratch_len(&self) -> usize {
        let span = self.groups.iter().filter_map(|g| g.advance).max();
        span.map_or(0, |j| 2 * (j + 2) * 16)
    }
}

impl Chain {
    /// [`Chain::forward`] in the [`Lanes`] layout (the same end costs and rows, bit for bit).
    #[inline(always)]
    pub(super) fn forward_lanes(
        &self,
        lanes: &Lanes,
        xs: &[f64],
        d: usize,
    ) -> (Vec<f64>, Vec<usize>) {
        let (t, states) = (xs.len() / d, self.states);
        let lens = &self.frames.lens;
        let inf = f64::INFINITY;
        let mut cost = vec![inf; lanes.cells];
        let mut dist = vec![0.0; self.frames.columns[0].len()];
        let mut end_cost = Vec::with_capacity(t * states);
        let mut end_row = Vec::with_capacity(t * states);
        let mut entry = vec![inf; lanes.widest];
        let mut scratch = vec![inf; lanes.scratch_len()];
        let every = Cancel::every(lanes.cells + dist.len());
        for k in 0..t {
            if k % every == 0 && self.cancel.is_cancelled() {
                break; // `end_cost` is short: callers check `cancel` before using it
            }
            end_cost.resize((k + 1) * states, inf);
            end_row.resize((k + 1) * states, usize::MAX);
            self.frames.distances(&xs[k * d..(k + 1) * d], &mut dist);
            for g in &lanes.groups {
                let (len, n) = (lens[g.template], g.rows.len());
                let dj = &dist[self.frames.offset[g.template]..][..len];
                let entry = &mut entry[..n];
                for (e, &r) in entry.iter_mut().zip(&g.rows) {
                    let row = &self.rows[r];
                    *e = match k {
                        0 if row.from == 0 => 0.0,
                        0 => inf,
                        _ => end_cost[(k - 1) * states + row.from],
                    } + row.penalty;
                }
                let cells = &mut cost[g.offset..g.offset + len * n];
                for &(w, lane) in &g.chunks {
                    match (g.advance, w) {
                        (None, 16) => scan::<16>(cells, n, lane, entry, dj),
                        (None, 8) => scan::<8>(cells, n, lane, entry, dj),
                        (None, 4) => scan::<4>(cells, n, lane, entry, dj),
                        (None, _) => scan::<1>(cells, n, lane, entry, dj),
                        (Some(j), 16) => {
                            scan_window::<16>(cells, n, lane, entry, dj, j, &mut scratch)
                        }
                        (Some(j), 8) => {
                            scan_window::<8>(cells, n, lane, entry, dj, j, &mut scratch)
                        }
                        (Some(j), 4) => {
                            scan_window::<4>(cells, n, lane, entry, dj, j, &mut scratch)
                        }
                        (Some(j), _) => {
                            scan_window::<1>(cells, n, lane, entry, dj, j, &mut scratch)
                        }
                    }
                }
            }
            // the end states in the chain's row order (the first of equal rows)
            for (r, (row, &cell)) in self.rows.iter().zip(&lanes.last_cell).enumerate() {
                let last = cost[cell];
                let e = k * states + row.to;
                if last < end_cost[e] {
                    end_cost[e] = last;
                    end_row[e] = r;
                }
            }
        }
        (end_cost, end_row)
    }
}

/// One step of lanes `lane..lane + W` of a template's cells (`n` lanes a frame, the frames
/// in `dj`'s order): frame 0 from the entry or staying, frame `f` the least cost of frames
/// `0..=f` before this sample plus its distance. The running minima are a local array, so
/// they stay in registers: through memory, each frame's minimum waited on the store of the
/// one before (the lanes' scan ran at a store-forwarding latency per frame).
#[inline(always)]
fn scan<const W: usize>(cells: &mut [f64], n: usize, lane: usize, entry: &[f64], dj: &[f64]) {
    let inf = f64::INFINITY;
    let mut low = [inf; W];
    let first: &mut [f64; W] = (&mut cells[lane..lane + W]).try_into().expect("W lanes");
    let entry: &[f64; W] = entry[lane..lane + W].try_into().expect("W lanes");
    for i in 0..W {
        low[i] = fmin(inf, first[i]);
        first[i] = fmin(entry[i], first[i]) + dj[0];
    }
    for (f, &df) in dj.iter().enumerate().skip(1) {
        let at = f * n + lane;
        let frame: &mut [f64; W] = (&mut cells[at..at + W]).try_into().expect("W lanes");
        // whole-array steps: the compiler then keeps them in vector registers
        let mut out = [0.0; W];
        for i in 0..W {
            low[i] = fmin(low[i], frame[i]);
        }
        for i in 0..W {
            out[i] = low[i] + df;
        }
        *frame = out;
    }
}

/// `n` lanes in chunks of 16, 8, 4 and 1 (the widths a scan is compiled for): `(w, lane)`
/// for the chunk of `w` lanes from `lane`.
fn chunks(n: usize) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = (0..n / 16).map(|q| (16, 16 * q)).collect();
    let mut lane = 16 * (n / 16);
    for w in [8, 4] {
        if n - lane >= w {
            out.push((w, lane));
            lane += w;
        }
    }
    out.extend((lane..n).map(|l| (1, l)));
    out
}

/// [`scan`] with advances of up to `J` frames (`scratch` holds at least `2 (J + 2) W` values): frame `f`
/// the least cost of frames `f - J ..= f` (clipped at frame 0) before this sample plus its
/// distance, frame 0 also from the entry. The frames go in blocks of `w = J + 1` (van Herk,
/// Gil and Werman): the window of frame `qw + r` is the suffix of block `q - 1` from its
/// frame `r + 1` and the prefix of block `q` up to `r`, so each cell costs three minima
/// whatever `J`. A block's suffix minima are taken before its cells are overwritten.
#[inline(always)]
fn scan_window<const W: usize>(
    cells: &mut [f64],
    n: usize,
    lane: usize,
    entry: &[f64],
    dj: &[f64],
    jmax: usize,
    scratch: &mut [f64],
) {
    let inf = f64::INFINITY;
    let w = jmax + 1; // the window
    let (mut before, mut this) = scratch[..2 * (w + 1) * W].split_at_mut((w + 1) * W);
    before.fill(inf); // the frames before the first
    this[w * W..].fill(inf); // past a block's end: nothing
    let len = dj.len();
    let stay: [f64; W] = cells[lane..lane + W].try_into().expect("W lanes"); // frame 0
    let mut start = 0;
    while start < len {
        let stop = (start + w).min(len);
        // this block's suffix minima, before the sample's costs replace its cells
        let mut high = [inf; W];
        for f in (start..stop).rev() {
            let at = f * n + lane;
            let frame: &[f64; W] = cells[at..at + W].try_into().expect("W lanes");
            let slot = (f - start) * W;
            let keep: &mut [f64; W] = (&mut this[slot..slot + W]).try_into().expect("W lanes");
            for i in 0..W {
                high[i] = fmin(high[i], frame[i]);
            }
            *keep = high;
        }
        let mut low = [inf; W];
        for (r, f) in (start..stop).enumerate() {
            let at = f * n + lane;
            let frame: &mut [f64; W] = (&mut cells[at..at + W]).try_into().expect("W lanes");
            let tail: &[f64; W] = before[(r + 1) * W..(r + 2) * W]
                .try_into()
                .expect("W lanes");
            let df = dj[f];
            // whole-array steps: the compiler then keeps them in vector registers (written
            // lane by lane, it kept each lane's minimum in its own scalar register)
            let mut out = [0.0; W];
            for i in 0..W {
                low[i] = fmin(low[i], frame[i]);
            }
            for i in 0..W {
                out[i] = fmin(tail[i], low[i]) + df;
            }
            *frame = out;
        }
        if start == 0 {
            let entry: &[f64; W] = entry[lane..lane + W].try_into().expect("W lanes");
            for i in 0..W {
                // frame 0: the entry, or staying (its window is that frame alone)
                cells[lane + i] = fmin(entry[i], stay[i]) + dj[0];
            }
        }
        std::mem::swap(&mut before, &mut this);
        start = stop;
    }
}
