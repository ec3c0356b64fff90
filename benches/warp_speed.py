"""Speed of metric="warp" against the paper's COS on the same input (issue 6: "no slower
than 3x the paper's COS"), and how warp scales with T.

    RAYON_NUM_THREADS=1 python benches/warp_speed.py            # table-setting, 64 choices
    RAYON_NUM_THREADS=1 python benches/warp_speed.py --scaling  # + generated T = 1e4 .. 1e6
    RAYON_NUM_THREADS=1 python benches/warp_speed.py --stream   # + pfcs.WarpStream vs offline

Table-setting: for 64 representative choices (every 16th of the 1024), interleaved repeat
by repeat, the median time of one `pfcs.segment` call of:
  * paper COS gaps on position (the paper's input and its best method),
  * warp once on position,
  * warp once on position + gripper_log, channels combined beforehand (combining is a
    per-recording preprocessing step, timed separately), values as given;
  * the default, `pfcs.segment(channels, sub-task channels)`: the whole call (combining,
    the default features of pfcs.features, the default mode);
  * the same with `max_advance=2` (the classic step pattern, the default before 2026-12-21;
    the default's templates may be run through at any speed where the chain is exact);
  * the same with `order="exact"`: the optimal chain at the stride asked for (here the
    automatic one) without the refinement, which the default's chain is (certified by the
    relaxation where it can be): the two times should agree.
The ratio is median(warp) / median(COS) per choice, then the median over choices; the
default's is checked against issue 16's target (TARGET, 3x) in the last line.
"""
from __future__ import annotations

import argparse
import itertools
import resource
import statistics
import sys
import time

import numpy as np

import pfcs
from pfcs.channels import combine
from pfcs.experiments.table_setting import TASK
from pfcs.io import load_table_setting


#: Issue 16: a default call on the table-setting task at most this many times the paper's
#: COS gaps on the same recording (the median over choices of the per-choice ratio).
TARGET = 3.0


def best_of(f, repeats=7):
    f()  # warm-up
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def table_setting(n_every=16):
    ts = load_table_setting()
    classes = ts.classes
    stems = {c: sorted(ts.subtasks_of(c)) for c in classes}
    X = ts.full_tasks[TASK]
    chans = ("position", "gripper_log")
    demo_c = ts.channels(TASK, chans)
    subs_c = {s: ts.channels(s, chans) for s in ts.subtasks}
    rows = []
    for ch in list(itertools.product(*(stems[c] for c in classes)))[::n_every]:
        pos = {c: ts.subtasks[s] for c, s in zip(classes, ch)}
        t0 = time.perf_counter()
        Xc, Yc, _ = combine(demo_c, {c: subs_c[s] for c, s in zip(classes, ch)})
        t_combine = time.perf_counter() - t0
        cos = best_of(lambda: pfcs.segment(X, pos, metric="cos", mode="gaps"))
        wp = best_of(lambda: pfcs.segment(X, pos, metric="warp", mode="once", features="raw"))
        wg = best_of(lambda: pfcs.segment(Xc, Yc, metric="warp", mode="once", features="raw"))
        sub_c = {c: subs_c[s] for c, s in zip(classes, ch)}
        default = best_of(lambda: pfcs.segment(demo_c, sub_c))  # the whole default call
        classic = best_of(lambda: pfcs.segment(demo_c, sub_c, max_advance=2))
        exact = best_of(lambda: pfcs.segment(demo_c, sub_c, order="exact"))
        rows.append((cos, wp, wg, t_combine, default, classic, exact))
    a = np.array(rows)
    med = np.median(a, axis=0)
    print(f"table-setting, {len(rows)} choices, medians of 7 repeats per choice (ms):")
    print(f"  paper COS gaps, position          {1e3 * med[0]:7.2f}")
    print(f"  warp once, position               {1e3 * med[1]:7.2f}   ratio to COS {np.median(a[:, 1] / a[:, 0]):.2f}")
    print(f"  warp once, position + gripper_log {1e3 * med[2]:7.2f}   ratio to COS {np.median(a[:, 2] / a[:, 0]):.2f}")
    print(f"  (combining the channels, once per choice: {1e3 * med[3]:.2f} ms)")
    print(f"  default pfcs.segment(channels, sub-task channels), the whole call {1e3 * med[4]:7.2f}   "
          f"ratio to COS {np.median(a[:, 4] / a[:, 0]):.2f}")
    print(f"  the default with max_advance=2 (the classic step pattern)        {1e3 * med[5]:7.2f}   "
          f"ratio to COS {np.median(a[:, 5] / a[:, 0]):.2f}")
    print(f"  the optimal chain at the automatic stride (order='exact')         {1e3 * med[6]:7.2f}   "
          f"ratio to COS {np.median(a[:, 6] / a[:, 0]):.2f}")
    ratio = float(np.median(a[:, 4] / a[:, 0]))
    print(f"  target (issue 16): the default <= {TARGET:g}x the paper's COS gaps: "
          f"{'met' if ratio <= TARGET else 'NOT met'} ({ratio:.2f}x)")
    # page faults are counted, not timed: a fresh page's fault and zeroing is time the
    # process spends in the kernel (memory the allocator handed back, then touched again)
    faults = (
        ("paper COS gaps", lambda: pfcs.segment(X, pos, metric="cos", mode="gaps")),
        ("default", lambda: pfcs.segment(demo_c, sub_c)),
    )
    print("  minor page faults per call (last choice, 50 calls): " + ", ".join(
        f"{name} {minor_faults(f):.1f}" for name, f in faults))


def minor_faults(f, calls=50):
    f()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(calls):
        f()
    return (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / calls


def stream(n_every=64, chunk=100):
    """pfcs.WarpStream over the table-setting recording (position + gripper_log, the order
    known, pushed `chunk` samples at a time) against the offline call it equals
    (`pfcs.segment(..., order=...)`), and the time per pushed chunk."""
    ts = load_table_setting()
    classes = ts.classes
    stems = {c: sorted(ts.subtasks_of(c)) for c in classes}
    chans = ("position", "gripper_log")
    demo = ts.channels(TASK, chans)
    subs_c = {s: ts.channels(s, chans) for s in ts.subtasks}
    order = list(classes)  # the order the task is performed in
    n = len(demo["position"])
    pieces = [{k: v[a:a + chunk] for k, v in demo.items()} for a in range(0, n, chunk)]
    rows = []
    for ch in list(itertools.product(*(stems[c] for c in classes)))[::n_every]:
        sub = {c: subs_c[s] for c, s in zip(classes, ch)}
        offline = best_of(lambda: pfcs.segment(demo, sub, order=order), 5)
        live = pfcs.WarpStream(sub, order=order)

        def run():
            for piece in pieces:
                live.push(piece)
            live.finish()

        rows.append((offline, best_of(run, 5)))
    a = np.array(rows)
    med = np.median(a, axis=0)
    print(f"stream, table-setting, {len(rows)} choices, {n} samples pushed {chunk} at a time (ms, medians of 5):")
    print(f"  offline pfcs.segment(..., order=...)   {1e3 * med[0]:7.2f}")
    print(f"  pfcs.WarpStream, the whole recording   {1e3 * med[1]:7.2f}   ratio to offline "
          f"{np.median(a[:, 1] / a[:, 0]):.2f}; {1e6 * med[1] / len(pieces):.0f} us per push of {chunk}")


def scaling():
    rng = np.random.default_rng(0)
    print("generated: d=3, M=5 sub-tasks of 2000 samples, warp once (auto stride) vs paper COS gaps (ms):")
    for T in (10_000, 100_000, 1_000_000):
        X = np.cumsum(rng.standard_normal((T, 3)), axis=0) * 0.01
        cuts = np.linspace(0, T - 2000, 5).astype(int)
        subs = {f"s{i}": X[a:a + 2000] + rng.normal(0, 1e-3, (2000, 3)) for i, a in enumerate(cuts)}
        cos = best_of(lambda: pfcs.segment(X, subs, metric="cos", mode="gaps"), 3)
        wp = best_of(lambda: pfcs.segment(X, subs, metric="warp", mode="repeat"), 3)
        print(f"  T={T:>9,}  COS gaps {1e3 * cos:9.2f}   warp repeat {1e3 * wp:9.2f}   ratio {wp / cos:.2f}")


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--scaling", action="store_true")
    p.add_argument("--stream", action="store_true", help="also pfcs.WarpStream against the offline call")
    a = p.parse_args()
    table_setting()
    if a.stream:
        stream()
    if a.scaling:
        scaling()
    sys.exit(0)
