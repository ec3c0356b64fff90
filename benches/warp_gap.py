"""Gap of the relaxation used above 12 classes (order unknown, "once" / "subset") to the
exact 2^C programme, where that still runs: C = 8 .. 12, the relaxation forced on these
small inputs by the engine's hidden ``exact_classes=0``.

    python benches/warp_gap.py            # 10 instances per (kind, C, mode)
    python benches/warp_gap.py --n 3      # quicker

Kinds: "random" (demonstration and templates independent random walks: no chain fits, the
hard case for a relaxation), "structured" (the synthetic task of tests/test_warp_modes.py:
smooth paths time-warped 0.7-1.4x, two unused templates, noise 0.01) and "noisy" (the same
with noise 0.1, larger than the motion between samples). Per cell: the mean and largest
relative gap (approx - exact) / exact and how many instances the relaxation solved exactly
(to 1e-9), and the mean time of one call of each.

Both calls use the classic step pattern (``max_advance=2``, the relaxation's; an automatic
advance is unbounded in the exact programme, so without it the two would solve different
problems: from the unbounded automatic advance, 2026-12-23, until this was fixed on
2026-12-24 the script printed gaps of 100-2300 %).

Measured (2-core VM, `RAYON_NUM_THREADS=1 python benches/warp_gap.py --n 6`; rounds of
pricing and repair until 40 in a row find no better chain, at most 80, or until the chain
is within 1 % of its bound (the tolerance, 2026-12-24, fifth session), then up to 3C
neighbour swaps for "once". Against the same rounds without the tolerance: the same
except random 10 once, 0.55 % mean and 2/6 exact then, and random 11 once, 3.21 % and
1/6: three instances stop within 1 % instead of reaching the optimum):

    kind          C mode      mean gap    max gap   exact  t exact  t relax
    random        8 once         0.80%      3.59%   4/6     0.002s   0.002s
    random        8 subset       0.00%      0.00%   6/6     0.000s   0.000s
    random        9 once         0.29%      0.76%   3/6     0.005s   0.003s
    random        9 subset       0.00%      0.00%   6/6     0.000s   0.000s
    random       10 once         0.71%      1.54%   0/6     0.010s   0.003s
    random       10 subset       0.00%      0.00%   6/6     0.000s   0.000s
    random       11 once         3.24%      5.70%   0/6     0.026s   0.006s
    random       11 subset       0.00%      0.00%   6/6     0.000s   0.000s
    random       12 once         3.75%      6.23%   0/6     0.051s   0.010s
    random       12 subset       0.00%      0.00%   6/6     0.000s   0.000s
    structured    8 once         0.00%      0.00%   6/6     0.003s   0.003s
    structured    8 subset       0.00%      0.00%   6/6     0.000s   0.000s
    structured    9 once         0.00%      0.00%   6/6     0.008s   0.003s
    structured    9 subset       0.00%      0.00%   6/6     0.000s   0.000s
    structured   10 once         1.70%     10.23%   5/6     0.017s   0.004s
    structured   10 subset       0.00%      0.00%   6/6     0.000s   0.000s
    structured   11 once         0.93%      5.59%   5/6     0.025s   0.007s
    structured   11 subset       0.00%      0.00%   6/6     0.000s   0.000s
    structured   12 once         2.46%     13.15%   4/6     0.080s   0.008s
    structured   12 subset       0.00%      0.00%   6/6     0.000s   0.000s
    noisy         8 once         0.00%      0.00%   6/6     0.002s   0.002s
    noisy         8 subset       0.00%      0.00%   6/6     0.000s   0.000s
    noisy         9 once         0.60%      3.62%   5/6     0.007s   0.002s
    noisy         9 subset       0.00%      0.00%   6/6     0.000s   0.000s
    noisy        10 once         0.00%      0.00%   6/6     0.012s   0.003s
    noisy        10 subset       0.00%      0.00%   6/6     0.000s   0.000s
    noisy        11 once         0.82%      4.17%   4/6     0.017s   0.006s
    noisy        11 subset       0.00%      0.00%   6/6     0.000s   0.000s
    noisy        12 once         0.16%      0.93%   5/6     0.070s   0.007s
    noisy        12 subset       0.00%      0.00%   6/6     0.000s   0.000s
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from test_warp_modes import synthetic  # noqa: E402

from pfcs import _pfcs  # noqa: E402


def instance(kind, C, seed):
    rng = np.random.default_rng(1000 * C + seed)
    if kind == "random":
        ys = [np.cumsum(rng.standard_normal((int(rng.integers(8, 21)), 2)), axis=0) for _ in range(C)]
        T = int(sum(len(y) for y in ys) * rng.uniform(0.6, 1.0))
        return np.cumsum(rng.standard_normal((T, 2)), axis=0), ys, 1
    noise = 0.01 if kind == "structured" else 0.1
    X, lib, _, _ = synthetic(seed=1000 * C + seed, n_used=C - 2, n_unused=2, lens=(30, 60), noise=noise)
    return X, list(lib.values()), 2


def cost(X, ys, mode, stride, exact_classes=None):
    # the classic step pattern in both: the relaxation's (an automatic advance is unbounded
    # in the exact programme, so the two would solve different problems)
    rows, _ = _pfcs.warp(X, ys, list(range(len(ys))), None, mode, stride, None, exact_classes, max_advance=2)
    return sum(r[4] for r in rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=10)
    args = ap.parse_args()
    print(f"{'kind':<11} {'C':>3} {'mode':<7} {'mean gap':>10} {'max gap':>10} {'exact':>7} {'t exact':>8} {'t relax':>8}")
    for kind in ("random", "structured", "noisy"):
        for C in range(8, 13):
            for mode in ("once", "subset"):
                gaps, te, tr = [], 0.0, 0.0
                for seed in range(args.n):
                    X, ys, s = instance(kind, C, seed)
                    t0 = time.perf_counter()
                    exact = cost(X, ys, mode, s)
                    t1 = time.perf_counter()
                    approx = cost(X, ys, mode, s, exact_classes=0)
                    t2 = time.perf_counter()
                    te, tr = te + t1 - t0, tr + t2 - t1
                    gaps.append((approx - exact) / max(exact, 1e-300))
                g = np.array(gaps)
                print(f"{kind:<11} {C:>3} {mode:<7} {g.mean():>10.2%} {g.max():>10.2%} "
                      f"{np.sum(g <= 1e-9):>3}/{len(g):<3} {te / len(g):>7.3f}s {tr / len(g):>7.3f}s", flush=True)


if __name__ == "__main__":
    main()
