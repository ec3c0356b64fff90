"""Speed of metric="warp" on many sub-tasks against the paper's COS gaps on the same input
(issue 16: at most 5x the paper's time): the synthetic task of tests/test_warp_modes.py, 24
sub-tasks performed once each in random order (smooth 3-D paths time-warped 0.7-1.4x,
noise), a library of those 24 templates plus 3 unused, T ~ 23,000.

    RAYON_NUM_THREADS=1 python benches/warp_many.py [--repeats 9] [--seeds 0 1 2]

Per seed, interleaved run by run, the median time of one `pfcs.segment` call of:
  * cos gaps   (the paper's metric and mode),
  * subset     (metric="warp", mode="subset", order unknown: above 12 classes the
                relaxation of crates/pfcs-core/src/warp/relax.rs),
  * subset+order (the same with order= the true order: the linear known-order programme),
  * repeat     (the unconstrained chain, for scale),
and the ratios to cos gaps; plus each one's fraction of samples labelled right.

    RAYON_NUM_THREADS=1 python benches/warp_many.py --nowhere [--repeats 3]

The worst case of the search instead: 50 random-walk templates of 300 samples that fit
nowhere in a random-walk demonstration of 20,000 (every round finds a slightly better
chain, none meets its bound), so the relaxation runs to its cap (`relax::MOST_ROUNDS`).
Default and cos gaps only; no accuracy (there is nothing to find).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from test_warp_modes import synthetic  # noqa: E402

import pfcs  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--nowhere", action="store_true", help="50 templates that fit nowhere (the search's worst case)")
    args = ap.parse_args()
    print(f"RAYON_NUM_THREADS={os.environ.get('RAYON_NUM_THREADS', '(unset)')}")
    for seed in args.seeds:
        if args.nowhere:
            X, lib = nowhere(seed)
            calls = {
                "cos gaps": lambda: pfcs.segment(X, lib, metric="cos", mode="gaps"),
                "default": lambda: pfcs.segment(X, lib),
            }
            gap = calls["default"]().gap  # also warms up
            acc = {}
        else:
            X, lib, order, truth = synthetic(seed)
            calls = {
                "cos gaps": lambda: pfcs.segment(X, lib, metric="cos", mode="gaps"),
                "subset": lambda: pfcs.segment(X, lib, metric="warp", mode="subset"),
                "subset+order": lambda: pfcs.segment(X, lib, metric="warp", mode="subset", order=order),
                "repeat": lambda: pfcs.segment(X, lib, metric="warp", mode="repeat"),
            }
            acc = {k: float(np.mean(f().labels == truth)) for k, f in calls.items()}  # also warms up
        times = {k: [] for k in calls}
        for _ in range(args.repeats):
            for k, f in calls.items():
                t0 = time.perf_counter()
                f()
                times[k].append(time.perf_counter() - t0)
        med = {k: statistics.median(v) for k, v in times.items()}
        print(f"seed {seed}: T = {len(X)}, {len(lib)} templates"
              + (f", the default's gap {gap:.4f}" if args.nowhere else f", {len(order)} used"))
        for k in calls:
            print(f"  {k:<13} {med[k] * 1e3:8.1f} ms  {med[k] / med['cos gaps']:6.2f}x cos gaps"
                  + ("" if args.nowhere else f"  accuracy {acc[k]:.4f}"))


def nowhere(seed):
    """A random-walk demonstration of 20,000 samples and 50 random-walk templates of 300."""
    lib = {f"s{i}": np.cumsum(np.random.default_rng(100 * seed + i).normal(size=(300, 2)), 0) for i in range(50)}
    X = np.cumsum(np.random.default_rng(99 + seed).normal(size=(20000, 2)), 0)
    return X, lib


if __name__ == "__main__":
    main()
