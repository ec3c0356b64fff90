//! The forward pass of a chain with many rows per template (the `2^C` chains of `once` and
//! `subset`) whose templates may advance any number of frames per sample: the rows of a
//! template side by side, one vector lane per row.
//!
//! Why: with unbounded advances a row's step is a running minimum over its frames, a serial
//! scan in the row layout (one dependent minimum after another, a few frames per vector at
//! best). A template's rows share its frames and distances, so with them side by side
//! (frame-major: cell `(f, r)` at `f * rows + r`) the scan runs over the frames with the
//! rows in the lanes, and updates its column in place. Each cell is formed by the same
//! operations as in the row layout ([`super::relax_wide`]): the same bits.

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
}

/// Rows per template below which the lanes are not worth it (the row layout is kept).
const MIN_LANES: usize = 4;

impl Lanes {
    /// The layout for `chain`, or `None` where it does not apply: a chain entered through a
    /// running minimum over the states (`prefix`), a template with fewer than [`MIN_LANES`]
    /// rows, or advances too small to reach every frame.
    pub(super) fn of(chain: &Chain) -> Option<Self> {
        let lens = &chain.frames.lens;
        lens.iter().max()?; // no templates: nothing to lay out
        let bounded = (chain.advance.iter().zip(lens)).any(|(&a, &len)| a < len.saturating_sub(1));
        if chain.prefix || bounded || chain.rows.is_empty() {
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
            groups.push(Group {
                template,
                rows,
                offset,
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
                // the lanes in chunks whose running minima stay in registers
                let mut lane = 0;
                while n - lane >= 16 {
                    scan::<16>(cells, n, lane, entry, dj);
                    lane += 16;
                }
                if n - lane >= 8 {
                    scan::<8>(cells, n, lane, entry, dj);
                    lane += 8;
                }
                if n - lane >= 4 {
                    scan::<4>(cells, n, lane, entry, dj);
                    lane += 4;
                }
                while lane < n {
                    scan::<1>(cells, n, lane, entry, dj);
                    lane += 1;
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
        for i in 0..W {
            low[i] = fmin(low[i], frame[i]);
            frame[i] = low[i] + df;
        }
    }
}
