"""Median time of pfcs.segment for comparing two builds, alternated by hand.

    RAYON_NUM_THREADS=1 python benches/ab.py sse            # T=1e6, d=3, M=5, t=2000, fill
    RAYON_NUM_THREADS=1 python benches/ab.py table          # table-setting task, gaps, each metric
    RAYON_NUM_THREADS=1 PYTHONPATH=/tmp/other_build python benches/ab.py sse

The other build is a wheel unpacked into a folder (`maturin build --release -o W` in a
worktree of the other commit, then `unzip W/pfcs-*.whl -d /tmp/other_build`); run the two
commands in turn a few times, since the machine's load moves single medians by 10-20 %.
Prints the medians in ms and which pfcs was imported.
"""
import sys
import time

import numpy as np

import pfcs


def median_ms(f, calls):
    f()
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) * 1e3


what = sys.argv[1] if len(sys.argv) > 1 else "sse"
if what == "table":
    from pfcs.io import load_table_setting

    ts = load_table_setting()
    X, ys = ts.full_tasks["fetch_recorded_demo_1730997119"], ts.templates()
    out = []
    for m in ["ccs", "sse", "cos"]:
        per_100 = median_ms(lambda: [pfcs.segment(X, ys, metric=m, mode="gaps") for _ in range(100)], 7)
        out.append(f"{m} {per_100 / 100:.3f}")
    print("table-setting gaps:", ", ".join(out), "ms |", pfcs.__file__)
else:
    rng = np.random.default_rng(1)
    X = np.cumsum(rng.standard_normal((10**6, 3)) * 0.01, axis=0)
    ys = [X[a:a + 2000].copy() for a in rng.integers(0, 10**6 - 2000, 5)]
    mode = sys.argv[2] if len(sys.argv) > 2 else "fill"
    ms = median_ms(lambda: pfcs.segment(X, ys, metric=what, mode=mode), 15)
    print(f"T=1e6 {what} {mode}: {ms:.1f} ms |", pfcs.__file__)
