"""A segment-level prototype of the warp chain, for trying occurrence rules the core's
one-pass programme cannot express (2026-12-23; needs numba: ``pip install numba``).

Every (start block, stop block) of the demonstration is costed per template by a plain
time warp entered at the template's first frame and left from its last (the core's step
pattern: stay, or advance 1..J frames a block, J=0 any number); a dynamic programme over
(stop, classes used) then chains the occurrences, each class at most once (``subset``) or
exactly once (``once``). On the default features at the automatic stride, with J=0, it
reproduces ``pfcs.segment(..., order="exact")`` on the handwriting benchmark to the digit
(0.9351 / 0.9404 / 0.9486 for seeds 1 / 2 / 3), so each rule below is judged against the
programme it changes and nothing else.

    python research/segment_chain.py handwriting [--seeds 1 2 3] [--rule R] [--own] [--paths any|same]
    python research/segment_chain.py table       [--step 37] [--rule R]

Rules (``--rule``): ``inf`` (the default's advance, J=0), ``2`` (the classic pattern),
``moving`` (per template J = round(2 x frames / moving frames), at least 2: a template
may be run through twice as fast where it moves and freely where it idles; a frame moves
when its block-to-block change exceeds 0.1 of the template's largest), ``hold`` (``moving``,
and a moving frame may not be held two blocks running), ``rmin=X`` (no occurrence shorter
than X times its template), ``penalty=X`` (X times a template's typical cost added to each
occurrence), ``sym`` (every template frame visited: a skipped frame pays its distance to
the block that skips it, symmetric1; 2026-12-24, dropped), ``disp`` (the classic pattern,
and each block also pays how far its displacement since the occurrence's start is from the
frame's since the template's start; 2026-12-24). ``--own`` gives each word only its own
templates, with ``once``. ``--shapes N --unused U`` make the words longer and the library
larger (``unused_template_words(shapes_per_word=N, unused=U)``, 8 words a seed for N > 3).
The figures of every rule are in docs/beyond.md ("Handwriting with an unused template";
``sym`` and ``disp`` in "What is still open").
"""

from __future__ import annotations

import argparse
import itertools
import types

import numba
import numpy as np

from pfcs import features as F


def blocks(x, s):
    """Block means of `s` rows, the last block shorter (as the core's ``block_mean``)."""
    n = -(-len(x) // s)
    cnt = np.full(n, float(s))
    cnt[-1] = len(x) - (n - 1) * s
    return np.add.reduceat(x, np.arange(0, len(x), s), axis=0) / cnt[:, None]


@numba.njit(cache=True)
def distances(X, Y):
    """Squared distances of every block of `X` to every frame of `Y`."""
    out = np.empty((X.shape[0], Y.shape[0]))
    for b in range(X.shape[0]):
        for j in range(Y.shape[0]):
            acc = 0.0
            for c in range(X.shape[1]):
                d = X[b, c] - Y[j, c]
                acc += d * d
            out[b, j] = acc
    return out


@numba.njit(cache=True)
def occurrence_costs(X, Y, J, idle, bounded_hold):
    """cost[a, b]: template `Y` entered at frame 0 at block `a`, left from its last frame at
    block `b` (inclusive); advances of 1..J frames (J <= 0: any); with `bounded_hold` a
    frame that is not `idle` may not be held two blocks running."""
    n, m = X.shape[0], Y.shape[0]
    out = np.full((n, n), np.inf)
    dist = distances(X, Y)
    pa, ph, ca, ch = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for a in range(n):
        pa[:] = np.inf
        ph[:] = np.inf
        pa[0] = dist[a, 0]
        if m == 1:
            out[a, a] = pa[0]
        for b in range(a + 1, n):
            run = np.inf
            for j in range(m):
                if J <= 0:
                    if j > 0:
                        run = min(run, pa[j - 1], ph[j - 1])
                    best = run
                else:
                    best = np.inf
                    for k in range(max(0, j - J), j):
                        best = min(best, pa[k], ph[k])
                ca[j] = best + dist[b, j]
                h = pa[j]
                if idle[j] or not bounded_hold:
                    h = min(h, ph[j])
                ch[j] = h + dist[b, j]
            pa[:] = ca
            ph[:] = ch
            out[a, b] = min(pa[m - 1], ph[m - 1])
    return out


@numba.njit(cache=True)
def occurrence_costs_sym(X, Y):
    """As :func:`occurrence_costs`, with every template frame visited: a block pays its
    distance to the frame it lands on, and every frame it skips pays its distance to that
    block (symmetric1: D[b, j] = d[b, j] + min(D[b-1, j], D[b-1, j-1], D[b, j-1]))."""
    n, m = X.shape[0], Y.shape[0]
    out = np.full((n, n), np.inf)
    dist = distances(X, Y)
    prev, cur = np.empty(m), np.empty(m)
    for a in range(n):
        # row a: entered at frame 0, then skips along the row
        prev[0] = dist[a, 0]
        for j in range(1, m):
            prev[j] = prev[j - 1] + dist[a, j]
        out[a, a] = prev[m - 1]
        for b in range(a + 1, n):
            cur[0] = prev[0] + dist[b, 0]
            for j in range(1, m):
                cur[j] = dist[b, j] + min(prev[j], prev[j - 1], cur[j - 1])
            prev[:] = cur
            out[a, b] = prev[m - 1]
    return out


@numba.njit(cache=True)
def occurrence_costs_disp(X, P, Y, Q):
    """As :func:`occurrence_costs` with the classic pattern (J = 2), each block also paying
    the squared distance of its displacement since the occurrence's first block, ``P[b] -
    P[a]``, to the frame's since the template's first, ``Q[j] - Q[0]`` (how far, which
    changes alone do not say; a cost that depends on where the occurrence starts, so the
    core's one-pass programme cannot express it)."""
    n, m = X.shape[0], Y.shape[0]
    out = np.full((n, n), np.inf)
    dv = distances(X, Y)
    pa, ca = np.empty(m), np.empty(m)
    for a in range(n):
        pa[:] = np.inf
        pa[0] = dv[a, 0]
        if m == 1:
            out[a, a] = pa[0]
        for b in range(a + 1, n):
            for j in range(m):
                best = pa[j]
                for k in range(max(0, j - 2), j):
                    best = min(best, pa[k])
                acc = 0.0
                for c in range(P.shape[1]):
                    d = (P[b, c] - P[a, c]) - (Q[j, c] - Q[0, c])
                    acc += d * d
                ca[j] = best + dv[b, j] + acc
            pa[:] = ca
            out[a, b] = pa[m - 1]
    return out


@numba.njit(cache=True)
def chain(cost):
    """best[b][mask]: blocks 0..b-1 explained, the classes of `mask` used once each."""
    C, n, _ = cost.shape
    best = np.full((n + 1, 1 << C), np.inf)
    arg = np.full((n + 1, 1 << C, 2), -1, np.int64)
    best[0, 0] = 0.0
    for b in range(n):
        for mask in range(1, 1 << C):
            for c in range(C):
                if (mask >> c) & 1:
                    pm = mask ^ (1 << c)
                    for a in range(b + 1):
                        w = best[a, pm] + cost[c, a, b]
                        if w < best[b + 1, mask]:
                            best[b + 1, mask] = w
                            arg[b + 1, mask, 0] = a
                            arg[b + 1, mask, 1] = c
    return best, arg


def moving(pos, s, tol=0.1):
    """Per frame of a template (blocks of `s`): does its position change by more than `tol`
    of the template's largest block-to-block change?"""
    p = blocks(pos, s)
    v = np.linalg.norm(np.diff(p, axis=0, prepend=p[:1]), axis=1)
    return v > tol * v.max()


def advance(rule, mv):
    """The advance bound J of a template under `rule` (0: any number of frames a block);
    `mv` its moving frames."""
    if rule in ("moving", "hold"):
        return max(2, int(round(2 * len(mv) / max(1, mv.sum()))))
    return 2 if rule == "2" else 0


def segment(x, ys, positions, owner, C, s, rule="inf", mode="subset", demo_position=None):
    """Labels per sample of the demonstration features `x`, templates `ys` (their raw
    positions for the rules that look at motion, and the demonstration's for ``disp``),
    `owner[i]` the class of template i."""
    X = blocks(x, s)
    n = len(X)
    cost = np.full((C, n, n), np.inf)
    if rule == "disp":
        # the displacements weigh as one more channel: divided by their spread (root mean
        # square norm) over the templates' frames, as each channel of `x` is by its own
        ps = [blocks(p, s) for p in positions]
        spread = np.sqrt(np.mean(np.concatenate([np.sum((p - p[0]) ** 2, 1) for p in ps])))
        P = blocks(demo_position, s) / spread
    for y, p, o in zip(ys, positions, owner):
        mv = moving(p, s)
        if rule == "disp":
            cc = occurrence_costs_disp(X, P, blocks(y, s), blocks(p, s) / spread)
        elif rule == "sym":
            cc = occurrence_costs_sym(X, blocks(y, s))
        else:
            cc = occurrence_costs(X, blocks(y, s), advance(rule, mv), ~mv, rule == "hold")
        if rule.startswith("rmin="):
            span = (np.arange(n)[None, :] - np.arange(n)[:, None] + 1) * s
            cc[span < float(rule[5:]) * len(y)] = np.inf
        cost[o] = np.minimum(cost[o], cc)
    if rule.startswith("penalty="):
        # a template's typical cost: the demonstration's mean squared feature norm per block
        # times its mean template length in blocks
        cost += float(rule[8:]) * np.mean(np.sum(X**2, 1)) * np.mean([len(y) for y in ys]) / s
    best, arg = chain(cost)
    fin = best[n].copy()
    if mode == "once":
        fin[:-1] = np.inf
    mask, b = int(np.argmin(fin)), n
    lab = np.zeros(len(x), int)
    while b > 0:
        a, c = arg[b, mask]
        lab[a * s : b * s] = c
        mask ^= 1 << c
        b = a
    return lab


def handwriting(seeds, rule, own, paths="any", shapes=3, unused=1):
    from pfcs.experiments.handwriting import shapes_right, unused_template_words

    for seed in seeds:
        acc = []
        words = unused_template_words(40 if shapes <= 3 else 8, seed, paths=paths, shapes_per_word=shapes,
                                      unused=unused)
        for w, t in words:
            if own:
                t = {k: t[k] for k in w.classes}
            names = list(t)
            ys = [t[k] for k in names]
            x, fy, _ = F.invariant(w.demo, ys, [slice(0, 2)])
            s = max(1, min(len(y) for y in ys) // 64)
            lab = segment(x, fy, ys, range(len(names)), len(names), s, rule, "once" if own else "subset", w.demo)
            acc.append(shapes_right(w, types.SimpleNamespace(names=names, labels=lab)))
        print(f"handwriting seed {seed}, {shapes} shapes + {unused} unused, templates on {paths} path, rule {rule}{', own templates, once' if own else ''}: "
              f"mean {np.mean(acc):.4f} min {np.min(acc):.3f}", flush=True)


def table(step, rule):
    from pfcs import evaluate, io
    from pfcs.experiments import gripper_labels

    data = io.load_table_setting()
    truths = gripper_labels.all_truth(data)
    classes = list(data.classes)
    chans = ("position", "gripper_log")
    subs = {c: [data.channels(s, chans) for s in sorted(data.subtasks_of(c))] for c in classes}
    arr = lambda d: np.concatenate([d["gripper_log"], d["position"]], axis=1)  # noqa: E731 (sorted names)
    choices = list(itertools.product(range(4), repeat=len(classes)))[::step]
    for task in sorted(truths):
        X, truth = arr(data.channels(task, chans)), truths[task].labels(data.classes)
        accs = []
        for ch in choices + [None]:
            picked = [(c, k) for c in range(len(classes)) for k in range(4)] if ch is None else list(enumerate(ch))
            ys = [arr(subs[classes[c]][k]) for c, k in picked]
            x, fy, _ = F.invariant(X, ys, [slice(0, 1), slice(1, 4)])
            s = max(1, min(len(y) for y in ys) // 64)
            lab = segment(x, fy, [y[:, 1:] for y in ys], [c for c, _ in picked], len(classes), s, rule,
                          demo_position=X[:, 1:])
            accs.append(100 * evaluate.accuracy(lab, truth, data.classes).overall)
        print(f"{task} rule {rule}: one demo per class {np.mean(accs[:-1]):.1f} / min {np.min(accs[:-1]):.1f} "
              f"({len(choices)} choices), all demos {accs[-1]:.1f}", flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=("handwriting", "table"))
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--rule", default="inf")
    p.add_argument("--own", action="store_true")
    p.add_argument("--paths", choices=("any", "same"), default="any",
                   help="handwriting: templates any other demonstration (the test as filed) or on the word's path")
    p.add_argument("--step", type=int, default=37)
    p.add_argument("--shapes", type=int, default=3, help="handwriting: shapes per word")
    p.add_argument("--unused", type=int, default=1, help="handwriting: templates of shapes the word lacks")
    a = p.parse_args()
    if a.what == "handwriting":
        handwriting(a.seeds, a.rule, a.own, a.paths, a.shapes, a.unused)
    else:
        table(a.step, a.rule)


if __name__ == "__main__":
    main()
