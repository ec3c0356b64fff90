"""A step pattern that compares displacements (2026-12-24, fourth session; a lead, not in the
core): on changes (velocities), a step that holds one template frame for several blocks, or
skips frames in one block, compares the *sum* of the blocks' changes with the sum of the
frames' changes, so a performance slower or faster than its template costs nothing for its
speed. The core's pattern compares each block with the frame it lands on, so a performance
twice as slow as its template pays for changes half their size at every block.

Steps (blocks, frames): stay (1, 0), advance (1, 1), skip (1, 2), and held for 2, 3 or 4
blocks (2, 1), (3, 1), (4, 1); each pays the squared distance of the summed changes. The
chain in a *given order* is solved exactly by a programme over (block, frame), numba; there
is no search over orders here, so what is measured is whether the objective prefers the
true order:

    python research/summed_steps.py synthetic [--seeds 0 1 2 3 4 5]   # research/many_variations.py --lo 0.7 --hi 2
    python research/summed_steps.py long      [--seeds 2 3] [--shapes 24]
    python research/summed_steps.py small     [--seeds 21 22] [--paths same any]
    python research/summed_steps.py optimum   [--seeds 2 3] [--shapes 6]
    python research/summed_steps.py table     [--choices 32]

synthetic / long: for each task or word where the default's chain is not the true order,
the cost of the true order over the cost of the default's order, under the core's pattern
(reimplemented here: the classic steps, one term a block) and under the summed one. small:
three-shape handwriting words with an unused template, every ordered subset of the four
templates costed: how often the least is the true order. optimum: words of --shapes shapes
plus 3 unused templates (1 for 3 shapes), the exact optimum over every chain with each
template at most once (the `2^T` programme, so up to about 12 templates): how often the true
order's cost is that optimum. table: the four table-setting recordings, seeded choices of
one demonstration per class, the default's features (the position's changes summed, its
distance held and the gripper per block), the same question. The features are the first
differences of the positions at the automatic stride (what the default compares for these
inputs, up to one scale). Figures: docs/beyond.md, "What is still open".
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import many_variations  # noqa: E402
from segment_chain import blocks  # noqa: E402

import pfcs  # noqa: E402

FRAMES_PER_TEMPLATE = 64  # pfcs_core::FRAMES_PER_TEMPLATE: the automatic stride
CLASSIC = ((1, 0), (1, 1), (1, 2))
SUMMED = ((1, 0), (1, 1), (1, 2), (2, 1), (3, 1), (4, 1))


@numba.njit(cache=True)
def step_cost(X, Y, CX, CY, a, b, f, r, q, summed_col):
    """What a step of the `r` blocks `a..b` onto frame `f` (having advanced `q` frames)
    pays: in the columns of `summed_col` the squared distance of the blocks' summed changes
    to the frames' (q = 0: the frame's own, r times), in the others each block's squared
    distance to frame `f` (the core's comparison). `CX`, `CY`: cumulative sums of X, Y."""
    acc = 0.0
    for c in range(X.shape[1]):
        if summed_col[c]:
            want = (CY[f + 1, c] - CY[f + 1 - q, c]) if q > 0 else r * Y[f, c]
            dx = (CX[b, c] - CX[a, c]) - want
            acc += dx * dx
        else:
            for bb in range(a, b):
                dx = X[bb, c] - Y[f, c]
                acc += dx * dx
    return acc


@numba.njit(cache=True)
def cumulative(A):
    """`C[i] = A[0] + .. + A[i-1]` (C[0] = 0), row by row: a step's summed changes are
    differences of two rows."""
    C = np.zeros((A.shape[0] + 1, A.shape[1]))
    for i in range(A.shape[0]):
        C[i + 1] = C[i] + A[i]
    return C


@numba.njit(cache=True)
def ordered_cost(X, Y, offs, lens, steps_r, steps_q, summed_col):
    """The least cost of the chain of the templates (frames `Y`, template p at `offs[p]`,
    `lens[p]` frames) in this order over the blocks `X`, each entered at its first frame and
    left from its last; each step pays :func:`step_cost`."""
    n = X.shape[0]
    F = Y.shape[0]
    INF = 1e300
    D = np.full((n + 1, F), INF)
    CX, CY = cumulative(X), cumulative(Y)
    T = len(offs)
    end = np.full((n + 1, T + 1), INF)  # end[b, p]: the first p templates done, blocks < b
    end[0, 0] = 0.0
    for b in range(1, n + 1):
        for p in range(T):
            o, m = offs[p], lens[p]
            for j in range(m):
                f = o + j
                best = INF
                for k in range(len(steps_r)):
                    r, q = steps_r[k], steps_q[k]
                    a = b - r
                    if a < 0:
                        continue
                    acc = step_cost(X, Y, CX, CY, a, b, f, r, q, summed_col)
                    if q == 0:
                        prev = D[a, f]
                    elif j - q >= 0:
                        prev = D[a, f - q]
                    elif j - q == -1:
                        prev = end[a, p]  # entering: the previous template ended before block a
                    else:
                        continue
                    if prev + acc < best:
                        best = prev + acc
                D[b, f] = best
            if D[b, o + m - 1] < end[b, p + 1]:
                end[b, p + 1] = D[b, o + m - 1]
    return end[n, T]


@numba.njit(cache=True)
def subset_optimum(X, Y, offs, lens, steps_r, steps_q, summed_col, order_only, order):
    """The least cost of any chain of the templates, each at most once in any order (the
    default's premise; with `order_only` only the chain in `order`, template indices): the
    exact `2^T` programme over (block, templates used, frame). Columns with `summed_col`
    pay the summed changes of a step; the others each block's distance to the frame."""
    n = X.shape[0]
    T = len(offs)
    M = 1 << T
    F = Y.shape[0]
    INF = 1e300
    R = 5  # a ring of the last blocks: steps go back at most 4
    D = np.full((R, M, F), INF)
    end = np.full((n + 1, M), INF)
    end[0, 0] = 0.0
    CX, CY = cumulative(X), cumulative(Y)
    # with order_only, template p may run only with the templates before it in `order` done
    allowed = np.zeros((M, T), np.bool_)
    if order_only:
        pre = 0
        for i in range(len(order)):
            p = order[i]
            allowed[pre | (1 << p), p] = True
            pre |= 1 << p
    for b in range(1, n + 1):
        cur = b % R
        D[cur, :, :] = INF
        for mask in range(1, M):
            for p in range(T):
                if not (mask >> p) & 1:
                    continue
                if order_only and not allowed[mask, p]:
                    continue
                o, m = offs[p], lens[p]
                before = mask ^ (1 << p)
                for j in range(m):
                    f = o + j
                    best = INF
                    for k in range(len(steps_r)):
                        r, q = steps_r[k], steps_q[k]
                        a = b - r
                        if a < 0:
                            continue
                        if q == 0:
                            prev = D[a % R, mask, f] if a > 0 else INF
                        elif j - q >= 0:
                            prev = D[a % R, mask, f - q] if a > 0 else INF
                        elif j - q == -1:
                            prev = end[a, before]
                        else:
                            continue
                        if prev >= INF:
                            continue
                        acc = step_cost(X, Y, CX, CY, a, b, f, r, q, summed_col)
                        if prev + acc < best:
                            best = prev + acc
                    D[cur, mask, f] = best
                e = D[cur, mask, o + m - 1]
                if e < end[b, mask]:
                    end[b, mask] = e
    return end[n, 1:].min()

def true_is_optimal(X, ys, steps, cols, true):
    """Whether the chain of the templates `ys` (frames) in the order `true` (indices) costs
    the optimum of every chain with each at most once."""
    lens = np.array([len(y) for y in ys])
    offs = np.r_[0, np.cumsum(lens)[:-1]]
    Y, order = np.concatenate(ys), np.array(true)
    r, q = np.array([v for v, _ in steps]), np.array([v for _, v in steps])
    opt = subset_optimum(X, Y, offs, lens, r, q, cols, False, order)
    return subset_optimum(X, Y, offs, lens, r, q, cols, True, order) <= opt * (1 + 1e-9)


def chain_cost(X, library, names, s, steps, summed):
    ys = [blocks(np.diff(library[k], axis=0, prepend=library[k][:1]), s) for k in names]
    lens = np.array([len(y) for y in ys])
    offs = np.r_[0, np.cumsum(lens)[:-1]]
    r = np.array([a for a, _ in steps])
    q = np.array([b for _, b in steps])
    return ordered_cost(X, np.concatenate(ys), offs, lens, r, q, np.full(X.shape[1], summed))


def features(demo, library):
    s = max(1, min(len(y) for y in library.values()) // FRAMES_PER_TEMPLATE)
    return blocks(np.diff(demo, axis=0, prepend=demo[:1]), s), s


def compare(name, demo, library, true, found):
    """Prints the true order's cost over the found order's under both patterns; returns
    whether the true order is the cheaper under each."""
    X, s = features(demo, library)
    out, cheaper = [name], []
    for label, steps, summed in (("core's pattern", CLASSIC, False), ("summed", SUMMED, True)):
        ratio = chain_cost(X, library, true, s, steps, summed) / chain_cost(X, library, found, s, steps, summed)
        cheaper.append(ratio < 1)
        out.append(f"{label}: true / found {ratio:.3f}")
    print("; ".join(out), flush=True)
    return cheaper


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["synthetic", "long", "small", "optimum", "table"])
    ap.add_argument("--choices", type=int, default=32, help="table: choices of one demonstration per class")
    ap.add_argument("--seeds", type=int, nargs="+", default=None)
    ap.add_argument("--shapes", type=int, default=24)
    ap.add_argument("--paths", nargs="+", default=["same", "any"])
    a = ap.parse_args()
    tally = np.zeros(2, int)
    n = 0
    if a.what == "synthetic":
        for seed in a.seeds or [0, 1, 2, 3, 4, 5]:
            X, lib, order, truth = many_variations.task(seed, var=0.1, speed=(0.7, 2.0))
            seg = pfcs.segment(X, lib)
            found = [g.name for g in seg.segments]
            if found != order:
                n += 1
                tally += compare(f"seed {seed}: default {np.mean(seg.labels == truth):.4f}", X, lib, order, found)
    elif a.what == "long":
        from pfcs.experiments.handwriting import shapes_right, unused_template_words

        for seed in a.seeds or [2, 3]:
            for k, (w, t) in enumerate(unused_template_words(8, seed, paths="same", shapes_per_word=a.shapes, unused=3)):
                seg = pfcs.segment(w.demo, t)
                found = [g.name for g in seg.segments]
                if found != list(w.classes):
                    n += 1
                    tally += compare(f"seed {seed} word {k}: default {shapes_right(w, seg):.3f}", w.demo, t,
                                     list(w.classes), found)
    elif a.what == "table":
        from pfcs import io
        from pfcs.experiments import gripper_labels
        from pfcs.features import invariant

        data = io.load_table_setting()
        truths = gripper_labels.all_truth(data)
        chans = ("position", "gripper_log")
        stems = {c: sorted(data.subtasks_of(c)) for c in data.classes}
        rng = np.random.default_rng(0)
        choices = [tuple(int(v) for v in rng.integers(0, 4, len(data.classes))) for _ in range(a.choices)]
        both = lambda r: np.hstack([r["position"], r["gripper_log"]])  # noqa: E731
        for task in sorted(truths):
            true = [data.classes.index(c) for c in truths[task].classes]
            hits = np.zeros(2, int)
            for ch in choices:
                ys = [both(data.channels(stems[c][ch[i]], chans)) for i, c in enumerate(data.classes)]
                x, ys, _ = invariant(both(data.channels(task, chans)), ys, [slice(0, 3), slice(3, 4)])
                s = max(1, min(len(y) for y in ys) // FRAMES_PER_TEMPLATE)
                # columns: the position's changes (summed), its distance held and the gripper
                changes = np.zeros(x.shape[1], np.bool_)
                changes[:3] = True
                for i, (steps, cols) in enumerate(((CLASSIC, np.zeros_like(changes)), (SUMMED, changes))):
                    hits[i] += true_is_optimal(blocks(x, s), [blocks(y, s) for y in ys], steps, cols, true)
            print(f"{task}: {len(choices)} choices of one demonstration per class, the true order the optimum in "
                  f"{hits[0]} (the core's pattern) and {hits[1]} (summed)", flush=True)
        return
    elif a.what == "optimum":
        from pfcs.experiments.handwriting import unused_template_words

        hits = np.zeros(2, int)
        for seed in a.seeds or [2, 3]:
            for w, t in unused_template_words(8 if a.shapes > 3 else 40, seed, paths="same",
                                              shapes_per_word=a.shapes, unused=3 if a.shapes > 3 else 1):
                X, s = features(w.demo, t)
                ys = [blocks(np.diff(t[k], axis=0, prepend=t[k][:1]), s) for k in t]
                n += 1
                d = X.shape[1]
                for i, (steps, cols) in enumerate(((CLASSIC, np.zeros(d, np.bool_)), (SUMMED, np.ones(d, np.bool_)))):
                    hits[i] += true_is_optimal(X, ys, steps, cols, [list(t).index(k) for k in w.classes])
            print(f"{a.shapes} shapes, through seed {seed}: {n} words, the true order the optimum in {hits[0]} "
                  f"(the core's pattern) and {hits[1]} (summed)", flush=True)
        return
    else:
        from pfcs.experiments.handwriting import unused_template_words

        for paths in a.paths:
            hits, n = np.zeros(2, int), 0
            for seed in a.seeds or [21, 22]:
                for w, t in unused_template_words(40, seed, paths=paths):
                    X, s = features(w.demo, t)
                    orders = [list(p) for k in range(1, len(t) + 1) for p in itertools.permutations(t, k)]
                    n += 1
                    for i, (steps, summed) in enumerate(((CLASSIC, False), (SUMMED, True))):
                        costs = [chain_cost(X, t, o, s, steps, summed) for o in orders]
                        hits[i] += orders[int(np.argmin(costs))] == list(w.classes)
            print(f"paths {paths}, {n} words: the least-cost ordered subset is the true order in {hits[0]} "
                  f"(the core's pattern) and {hits[1]} (summed)", flush=True)
        return
    print(f"{n} chains not the true order; the true order the cheaper in {tally[0]} (the core's pattern) "
          f"and {tally[1]} (summed)")


if __name__ == "__main__":
    main()
