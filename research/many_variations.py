"""The many-sub-task task of benches/warp_many.py under variations it does not have: each
performance and each template its own demonstration (the shape plus a smooth perturbation
of relative size --var), templates recorded elsewhere (moved by U(-move, move) per axis),
wider speed changes (--lo, --hi: each performance time-warped by U(lo, hi) at a varying
rate), noise. The default (`pfcs.segment(X, library)`) against the paper's COS gaps on the
same input: fraction of samples right, the gap, and the time ratio (one call each, after a
warm-up; run with RAYON_NUM_THREADS=1).

    python research/many_variations.py [--var 0.1] [--move 0] [--lo 0.7] [--hi 1.4]
                                       [--noise 0.01] [--used 24] [--unused 3] [--seeds 0 1 2]
                                       [--max-advance J]

With --var 0 --move 0 and the default speeds it is the bench's task, except that each
template is a separate draw (the bench's templates are the performed paths themselves).
Figures: docs/beyond.md, "What is still open".
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from test_warp_modes import _smooth_path, _time_warp  # noqa: E402

import pfcs  # noqa: E402


def task(seed, n_used=24, n_unused=3, lens=(700, 1100), noise=0.01, var=0.0, speed=(0.7, 1.4), move=0.0):
    """(demonstration, library, order performed, per sample the true template index)."""
    rng = np.random.default_rng(seed)
    n = n_used + n_unused
    order = [int(c) for c in rng.permutation(n)[:n_used]]
    shapes = [_smooth_path(rng, int(rng.integers(lens[0], lens[1] + 1))) for _ in range(n)]
    parts, truth, pos = [], [], np.zeros(3)
    for c in order:
        performed = shapes[c] + var * _smooth_path(rng, len(shapes[c]))  # this performance's own variation
        parts.append(_time_warp(rng, performed + pos, rng.uniform(*speed)))
        truth.append(np.full(len(parts[-1]), c))
        pos = parts[-1][-1]
    templates = [shapes[c] + var * _smooth_path(rng, len(shapes[c])) + rng.uniform(-move, move, 3) for c in range(n)]
    X = np.concatenate(parts)
    X = X + rng.normal(0, noise, X.shape)
    names = [f"s{c:02d}" for c in range(n)]
    return X, dict(zip(names, templates)), [names[c] for c in order], np.concatenate(truth)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--var", type=float, default=0.1)
    ap.add_argument("--move", type=float, default=0.0)
    ap.add_argument("--lo", type=float, default=0.7)
    ap.add_argument("--hi", type=float, default=1.4)
    ap.add_argument("--noise", type=float, default=0.01)
    ap.add_argument("--used", type=int, default=24)
    ap.add_argument("--unused", type=int, default=3)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--max-advance", type=int, default=None)
    a = ap.parse_args()
    kw = {} if a.max_advance is None else {"max_advance": a.max_advance}
    accs, ratios = [], []
    for seed in a.seeds:
        X, lib, order, truth = task(seed, a.used, a.unused, noise=a.noise, var=a.var, speed=(a.lo, a.hi), move=a.move)
        pfcs.segment(X, lib, metric="cos", mode="gaps")  # warm-up
        t0 = time.perf_counter()
        seg = pfcs.segment(X, lib, **kw)
        t1 = time.perf_counter()
        cos = pfcs.segment(X, lib, metric="cos", mode="gaps")
        t2 = time.perf_counter()
        given = pfcs.segment(X, lib, order=order, **kw)
        accs.append(np.mean(seg.labels == truth))
        ratios.append((t1 - t0) / (t2 - t1))
        print(f"seed {seed}: T = {len(X)}, {len(lib)} templates; default {accs[-1]:.4f} (gap {seg.gap:.4f}, "
              f"{1e3 * (t1 - t0):.0f} ms, {ratios[-1]:.1f}x the paper's COS gaps), order given "
              f"{np.mean(given.labels == truth):.4f}, COS gaps {np.mean(cos.labels == truth):.3f}", flush=True)
    print(f"mean {np.mean(accs):.4f} (min {np.min(accs):.4f}); time median {np.median(ratios):.1f}x")


if __name__ == "__main__":
    main()
