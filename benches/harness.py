#!/usr/bin/env python
"""Benchmark harness for pfcs (issue 4): speed, scaling, threads and memory, as same-run ratios.

    python benches/harness.py --quick      # a few minutes
    python benches/harness.py --full       # the whole grid (~15-20 minutes on 2 cores)
    python benches/harness.py --full --profile   # also `perf record` pfcs at the target size

The measuring is ``pfcs.bench``'s (the engine of ``pfcs bench``, shipped in the wheel): the
generated data (``make_demo``, ``make_subtasks``), the implementations (pfcs's methods,
the SciPy, NumPy and stumpy baselines, the authors' loops, the FFT-work bound), the
verification before timing (``compare``), the interleaved medians (``time_group``), the
peak memory, and the fresh worker process per job (``run_worker``: ``RAYON_NUM_THREADS``
must be set before ``pfcs`` is imported, and peak RSS is per process). This file is the
issue's plan of jobs, its targets (ratios of medians taken in the same run, never absolute
times) and its report: ``bench-results/results.json``, ``results.md`` and ``scaling.png``.
See benches/README.md for what every column means.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import pickle
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

from pfcs.bench import fit_slope, fmt_s, markdown_table as table, run_worker as _run_worker

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
OUT = REPO / "bench-results"

# The target configuration of issue 4.
TARGET = dict(T=10**6, d=3, M=5, t=2000)
# The real task.
TABLE_TASK = "fetch_recorded_demo_1730997119"


def pfcs_plan(T, t, d, M, metric="sse", method="auto"):
    """What pfcs would do for M sub-tasks of t samples (its own cost model, asked through
    the binding, so the harness never replicates it): decides which direct runs are
    affordable, what Auto picks, and the FFT block size (for the FFT-work bound)."""
    from pfcs import _pfcs

    return _pfcs.plan(T, [t] * M, d, metric, method)


def direct_cost_s(T, t, d, M, metric="sse"):
    return pfcs_plan(T, t, d, M, metric)["direct_s"]


# ---------------------------------------------------------------------------------------
# the harness's jobs, as pfcs.bench jobs


def _generated(job):
    return {"kind": "generate", **{k: job[k] for k in ("T", "d", "M", "t", "seed")}}


_TABLE_INPUTS = {}


def _table_data():
    """The real task and its paper representatives, pickled once for the workers."""
    if "spec" not in _TABLE_INPUTS:
        import pfcs.io

        ts = pfcs.io.load_table_setting()
        X, ys = ts.full_tasks[TABLE_TASK], ts.templates()
        OUT.mkdir(parents=True, exist_ok=True)
        path = OUT / "table-inputs.pickle"
        path.write_bytes(pickle.dumps((X, list(ys))))
        _TABLE_INPUTS.update(spec={"kind": "pickle", "path": str(path)}, lengths=[len(y) for y in ys], d=X.shape[1],
                             T=len(X))
    return _TABLE_INPUTS


def bench_job(job):
    """A harness job as a pfcs.bench job (see pfcs.bench.measure)."""
    kind, tags = job["type"], {"group": job.get("group"), "pair": job.get("pair")}
    if kind == "timing":
        mode = job.get("mode", "fill")
        groups = [[{"impl": i, "metric": m, "mode": mode} for i in job["impls"]] for m in job["metrics"]]
        return {"data": _generated(job), "groups": groups, "repeats": job["repeats"], "verify": job.get("verify"), "tags": tags}
    if kind == "memory":
        return {"data": _generated(job), "groups": [[{"impl": job["impl"], "metric": job["metric"], "mode": job["mode"]}]],
                "repeats": 0, "memory": True, "tags": tags}
    if kind == "table":
        groups = [[{"impl": f"pfcs-{m}", "metric": metric, "mode": mode} for m in ("auto", "direct", "fft")]
                  for metric in job["metrics"] for mode in ("fill", "gaps")]
        return {"data": _table_data()["spec"], "groups": groups, "repeats": job["repeats"], "tags": tags}
    if kind == "authors":
        groups = [[{"impl": "pfcs-direct", "metric": m, "mode": "gaps"}, {"impl": "authors", "metric": m, "mode": "gaps"}]
                  for m in job["metrics"]]
        return {"data": _generated(job), "groups": groups, "repeats": job["repeats"], "verify": True, "tags": tags}
    if kind == "profile-loop":
        return {"data": _generated(job), "groups": [[{"impl": "pfcs-auto", "metric": job["metric"], "mode": "fill"}]],
                "repeats": job["calls"], "tags": tags}
    raise ValueError(f"unknown job type {kind!r}")


def run_worker(job, threads, prefix=None, timeout=1800):
    """Run a harness job in a fresh pfcs.bench worker; records in the harness's kinds."""
    recs = _run_worker(bench_job(job), threads, prefix=prefix, timeout=timeout)
    kind = job["type"]
    for r in recs:
        if kind == "memory":
            T, d, M = r["T"], r["d"], r["M"]
            xb, qb, delta = 8 * T * d, 8 * T * M, r["call_bytes"]
            r.update(kind="mem", seconds=r["median_s"], delta_bytes=delta, x_bytes=xb, q_bytes=qb,
                     delta_over_xq=delta / (xb + qb), total_over_xq=(xb + delta) / (xb + qb))
        elif kind == "table":
            r["kind"] = "table"
    if kind == "authors":
        tab = _table_data()
        out = []
        for r in recs:
            if r["impl"] != "authors":
                continue
            T, d = r["T"], r["d"]
            work_small = sum((T - t + 1) * t * d for t in [job["t"]] * job["M"])
            work_table = sum((tab["T"] - t + 1) * t * tab["d"] for t in tab["lengths"])
            r.update(kind="authors", work_small=work_small, work_table=work_table,
                     extrapolated_table_s=r["median_s"] * work_table / work_small)
            out.append(r)
        return out
    return recs


# ---------------------------------------------------------------------------------------
# parent side


def plan(full):
    """The list of (job, threads) to run."""
    jobs = []
    R = 7 if full else 5
    # 1. scaling sweep at d=3, M=5, t=2000 (plot, slope, target ratios at T=1e6, threads)
    Ts = [10**4, 3 * 10**4, 10**5, 3 * 10**5, 10**6, 3 * 10**6, 10**7] if full else [10**4, 10**5, 10**6, 10**7]
    for T in Ts:
        cfg = dict(T=T, d=3, M=5, t=2000, seed=T % 9973)
        extra = ["pfcs-fft"] if (full or T <= 10**6) else []
        # Budgets in predicted seconds (pfcs's direct model, ≈ 1.3x the measured time).
        if direct_cost_s(T, 2000, 3, 5) <= (9.0 if full else 1.0):
            extra.append("pfcs-direct")
        base = ["scipy-oa"] if (full or T <= 10**6) else []
        if full or T <= 10**5:
            base.append("scipy-fft")
        if T <= 10**6 and (full or T != 10**5):
            base.append("stumpy")
        if T == TARGET["T"]:
            base.append("fft-bound")
        for threads in (1, 2):
            impls = ["pfcs-auto"] + (extra + base if threads == 1 else (extra if full else []))
            jobs.append((dict(type="timing", group="scaling", metrics=["sse", "cos"], repeats=R,
                              verify=threads == 1, impls=impls, **cfg), threads))
    # 1b. threads at the target size: 1- and 2-thread workers alternated, so that load from
    # elsewhere on the shared machine falls on both (a single pair of workers minutes apart
    # measured 0.96x in one run and 2.06x for the other metric in the same run)
    for pair in range(3 if full else 4):
        for threads in (1, 2):
            jobs.append((dict(type="timing", group="threads", metrics=["sse", "cos"], repeats=R, pair=pair,
                              impls=["pfcs-auto"], seed=1, **TARGET), threads))
    # target size in gaps mode too
    for threads in (1, 2):
        jobs.append((dict(type="timing", group="target-gaps", metrics=["sse", "cos"], mode="gaps", repeats=R,
                          verify=True, impls=["pfcs-auto", "scipy-oa"] + (["stumpy"] if full and threads == 1 else []),
                          seed=1, **TARGET) if threads == 1 else
                     dict(type="timing", group="target-gaps", metrics=["sse", "cos"], mode="gaps", repeats=R,
                          impls=["pfcs-auto"], seed=1, **TARGET), threads))
    # 2. the whole grid (full only): T x d x M x t, pfcs Auto with 1 and 2 threads, SciPy up to 1e6
    if full:
        for T in [10**4, 10**5, 10**6, 10**7]:
            for d in (3, 7):
                for M in (5, 20):
                    for t in (500, 2000, 5000):
                        if (d, M, t) == (3, 5, 2000):
                            continue  # in the sweep
                        cfg = dict(T=T, d=d, M=M, t=t, seed=(T + d * 7 + M * 13 + t) % 9973)
                        for threads in (1, 2):
                            impls = ["pfcs-auto"] + (["scipy-oa"] if threads == 1 and T <= 10**6 else [])
                            jobs.append((dict(type="timing", group="grid", metrics=["sse"], repeats=3, verify=threads == 1,
                                              impls=impls, **cfg), threads))
    # 3. Auto vs the better of Direct and Fft, including small t where direct wins
    autoT = [10**4, 10**5, 10**6] if full else [10**4, 10**5]
    autot = [2, 8, 32, 100, 200, 500, 2000] if full else [2, 8, 32, 200, 2000]
    autodM = [(3, 5), (3, 20), (7, 5), (7, 20)] if full else [(3, 5), (7, 20)]
    for T in autoT:
        for d, M in autodM:
            for t in autot:
                if direct_cost_s(T, t, d, M) > (7.0 if full else 1.2):
                    continue
                jobs.append((dict(type="timing", group="auto", metrics=["sse", "cos"] if full else ["sse"],
                                  repeats=R, impls=["pfcs-auto", "pfcs-direct", "pfcs-fft"],
                                  T=T, d=d, M=M, t=t, seed=(T + t + d + M) % 9973), 1))
    # 4. memory: one fresh process per configuration and implementation
    memcfg = [dict(T=10**6, d=3, M=5, t=2000), dict(T=10**7, d=3, M=5, t=2000)]
    if full:
        memcfg += [dict(T=10**6, d=7, M=20, t=2000), dict(T=10**7, d=7, M=20, t=2000)]
    for cfg in memcfg:
        impls = ["pfcs-auto"] + (["scipy-oa"] if cfg["T"] <= 10**6 or full else [])
        for impl in impls:
            for threads in ((1, 2) if impl == "pfcs-auto" and full else (1,)):
                jobs.append((dict(type="memory", group="memory", impl=impl, metric="sse", mode="fill", seed=5, **cfg),
                             threads))
    # 5. the real task, and the authors' loops (small size, extrapolated)
    for threads in (1, 2):
        jobs.append((dict(type="table", group="table", metrics=["ccs", "sse", "cos"], repeats=R), threads))
    small = dict(T=2000, t=200) if full else dict(T=1000, t=100)
    jobs.append((dict(type="authors", group="authors", metrics=["ccs", "sse", "cos"], repeats=3, M=5, d=3, seed=7,
                      **small), 1))
    return jobs


def med(recs, **kw):
    for r in recs:
        if all(r.get(k) == v for k, v in kw.items()):
            return r
    return None


def targets(recs):
    """Issue 4's targets as same-run ratios of medians: list of (name, value, goal, ok, note)."""
    out = []
    tab = [r for r in recs if r["kind"] == "table"]
    auth = [r for r in recs if r["kind"] == "authors"]
    for a in auth:
        p1 = med(tab, impl="pfcs-auto", threads=1, metric=a["metric"], mode="gaps")
        p2 = med(tab, impl="pfcs-auto", threads=2, metric=a["metric"], mode="gaps")
        if p1:
            ratio = a["extrapolated_table_s"] / p1["median_s"]
            out.append((f"authors/pfcs table-setting {a['metric'].upper()} (1 thread)", ratio, ">= 1e5", ratio >= 1e5,
                        f"authors {a['extrapolated_table_s']:.1f} s extrapolated from T={a['T']}, t={a['t']}; "
                        f"2 threads: {a['extrapolated_table_s'] / p2['median_s']:.3g}x" if p2 else ""))
    sc = [r for r in recs if r["kind"] == "time" and r.get("group") == "scaling"]
    for metric in ("sse", "cos"):
        kw = dict(metric=metric, **TARGET)
        p1 = med(sc, impl="pfcs-auto", threads=1, **kw)
        p2 = med(sc, impl="pfcs-auto", threads=2, **kw)
        best = [med(sc, impl=b, threads=1, **kw) for b in ("scipy-oa", "scipy-fft")]
        best = [b for b in best if b]
        st = med(sc, impl="stumpy", threads=1, **kw)
        bound = med(sc, impl="fft-bound", threads=1, **kw)
        if p1 and best:
            b = min(best, key=lambda r: r["median_s"])
            ratio = b["median_s"] / p1["median_s"]
            out.append((f"SciPy/pfcs T=1e6 d=3 M=5 t=2000 {metric.upper()} (1 thread)", ratio, ">= 10", ratio >= 10,
                        f"best baseline {b['impl']} {b['median_s'] * 1e3:.0f} ms; pfcs {p1['median_s'] * 1e3:.1f} ms; "
                        f"vs pfcs 2 threads {b['median_s'] / p2['median_s']:.2f}x" if p2 else ""))
        if p1 and st:
            ratio = st["median_s"] / p1["median_s"]
            out.append((f"stumpy/pfcs T=1e6 d=3 M=5 t=2000 {metric.upper()} (1 thread)", ratio, ">= 100", ratio >= 100,
                        f"stumpy {st['median_s']:.2f} s; vs pfcs 2 threads {st['median_s'] / p2['median_s']:.0f}x" if p2 else ""))
        if p1 and bound:
            out.append((f"pfcs / FFT-work bound {metric.upper()} (1 thread)", p1["median_s"] / bound["median_s"],
                        "(info)", None, f"bound = numpy rfft/irfft of pfcs's blocks, {bound['median_s'] * 1e3:.1f} ms"))
        for threads in (1, 2):
            pts = [(r["T"], r["median_s"]) for r in sc if r["impl"] == "pfcs-auto" and r["threads"] == threads
                   and r["metric"] == metric and 10**5 <= r["T"] <= 10**7]
            if len(pts) >= 2 and max(p[0] for p in pts) >= 10**7:
                s = fit_slope(pts)
                out.append((f"log-log slope 1e5..1e7 {metric.upper()} ({threads} thread{'s' * (threads > 1)})", s,
                            "<= 1.15", s <= 1.15, f"{len(pts)} sizes"))
        th = [r for r in recs if r["kind"] == "time" and r.get("group") == "threads" and r["metric"] == metric]
        pairs = sorted({r["pair"] for r in th})
        ratios = []
        for k in pairs:
            a, b = med(th, pair=k, threads=1), med(th, pair=k, threads=2)
            if a and b:
                ratios.append(a["median_s"] / b["median_s"])
        if ratios:
            ratio = statistics.median(ratios)
            out.append((f"2 threads vs 1, T=1e6 d=3 M=5 {metric.upper()}", ratio, ">= 1.7", ratio >= 1.7,
                        f"median of {len(ratios)} alternated worker pairs: " + ", ".join(f"{r:.2f}" for r in ratios)))
    grid = [r for r in recs if r["kind"] == "time" and r.get("group") == "grid" and r["impl"] == "pfcs-auto"
            and r["T"] == 10**6]
    for r in grid:
        if r["threads"] == 1:
            r2 = med(grid, threads=2, d=r["d"], M=r["M"], t=r["t"])
            if r2 and (r["d"], r["M"]) == (7, 20) and r["t"] == 2000:
                ratio = r["median_s"] / r2["median_s"]
                out.append(("2 threads vs 1, T=1e6 d=7 M=20 t=2000 SSE", ratio, ">= 1.7", ratio >= 1.7, ""))
    mem = [r for r in recs if r["kind"] == "mem" and r["impl"] == "pfcs-auto"]
    for r in mem:
        out.append((f"peak memory (X + delta)/(X + Q) T={r['T']:.0e} d={r['d']} M={r['M']} ({r['threads']}t)",
                    r["total_over_xq"], "<= 1.5", r["total_over_xq"] <= 1.5,
                    f"delta {r['delta_bytes'] / 2**20:.0f} MiB, X {r['x_bytes'] / 2**20:.0f} MiB, Q {r['q_bytes'] / 2**20:.0f} MiB"))
    grown, lo = _labels_only_memory()
    out.append(("labels-only path (pfcs.labels), RSS growth / (8 T) at T=2e6 M=5",
                (grown or 0) / (8 * 2_000_000), "<= 2 (+64 MiB)", lo,
                "pfcs.labels missing" if grown is None else f"grew {grown / 2**20:.0f} MiB; Q would be 76 MiB"))
    au = [r for r in recs if r["kind"] == "time" and r.get("group") == "auto"]
    worst = None
    for r in au:
        if r["impl"] != "pfcs-auto":
            continue
        key = dict(metric=r["metric"], T=r["T"], d=r["d"], M=r["M"], t=r["t"], group="auto")
        dr, fr = med(au, impl="pfcs-direct", **key), med(au, impl="pfcs-fft", **key)
        if dr and fr:
            best = min(dr["median_s"], fr["median_s"])
            r["auto_ratio"] = r["median_s"] / best
            # Auto runs exactly the code of the method its model picks (plus a microsecond of
            # model), so the decision's quality is that method's time against the best.
            picked = pfcs_plan(r["T"], r["t"], r["d"], r["M"], r["metric"])["method"]
            r["pick_ratio"] = (dr if picked == "direct" else fr)["median_s"] / best
            if worst is None or r["pick_ratio"] > worst[0]:
                worst = (r["pick_ratio"], key)
    if worst:
        n_bad = sum(1 for r in au if r.get("pick_ratio", 0) > 1.10)
        n_all = sum(1 for r in au if "pick_ratio" in r)
        k = worst[1]
        out.append(("Auto's pick / best-of(Direct, Fft), worst over the grid", worst[0], "<= 1.10", worst[0] <= 1.10,
                    f"{n_bad}/{n_all} configs above 1.10; worst at {k['metric'].upper()} T={k['T']:.0e} d={k['d']} "
                    f"M={k['M']} t={k['t']}"))
        raw = max(r["auto_ratio"] for r in au if "auto_ratio" in r)
        out.append(("Auto timed itself / best-of, worst over the grid", raw, "(info)", None,
                    "the same code as its pick timed a second time: the spread is the machine's noise"))
    return out


def _labels_only_memory(T=2_000_000, M=5, t=2000):
    """Peak-RSS growth of `pfcs.labels` (fill) in a fresh pfcs.bench worker: (bytes, ok).

    O(T + M) beyond X means about 8 T bytes of labels plus fixed pieces; it passes when the
    growth stays under 16 T bytes + 64 MiB (Q alone would be 8 T M bytes).
    """
    if not hasattr(__import__("pfcs"), "labels"):
        return None, False
    job = dict(type="memory", group="labels-memory", impl="pfcs-labels", metric="sse", mode="fill", T=T, d=3, M=M, t=t,
               seed=0)
    try:
        grown = run_worker(job, None)[0]["call_bytes"]
    except (RuntimeError, IndexError, KeyError):
        return None, False
    return grown, grown <= 16 * T + 64 * 2**20


# ---------------------------------------------------------------------------------------
# reporting


def report(recs, tg):
    parts = []
    sc = [r for r in recs if r["kind"] == "time" and r.get("group") == "scaling"]
    cols = [("pfcs-auto", 1), ("pfcs-auto", 2), ("pfcs-fft", 1), ("pfcs-direct", 1), ("scipy-oa", 1),
            ("scipy-fft", 1), ("stumpy", 1), ("fft-bound", 1)]
    auth = {r["metric"]: r for r in recs if r["kind"] == "authors"}
    rows = []
    for metric in ("sse", "cos"):
        for T in sorted({r["T"] for r in sc}):
            row = [metric.upper(), f"{T:.0e}"]
            for impl, th in cols:
                r = med(sc, impl=impl, threads=th, metric=metric, T=T)
                row.append(fmt_s(r["median_s"]) if r else "-")
            a = auth.get(metric)
            row.append(fmt_s(a["median_s"] * 5 * (T - 2000 + 1) * 2000 * 3 / a["work_small"]) + "*" if a else "-")
            rows.append(row)
    parts.append("### Scaling, d=3, M=5, t=2000, mode fill (median per call; * = extrapolated)\n\n" +
                 table(["metric", "T"] + [f"{i} {t}t" for i, t in cols] + ["authors 1t*"], rows))
    # agreement
    rows = []
    for r in sc + [r for r in recs if r["kind"] == "time" and r.get("group") in ("target-gaps", "grid")]:
        if "check" in r:
            c = r["check"]
            rows.append([r["group"], r["impl"], r["metric"].upper(), r["mode"], f"{r['T']:.0e}", r["d"], r["M"], r["t"],
                         f"{c['curve_rel']:.1e}", f"{c['q_rel']:.1e}", f"{c['label_agree']:.6f}",
                         "ok" if max(c["curve_rel"], c["q_rel"]) <= 1e-6 else "DISAGREES"])
    ag = [r for r in rows if r[0] != "grid"] + ([["grid", "(all)", "SSE", "fill", "", "", "", "", 
                                                  max((r[8] for r in rows if r[0] == "grid"), default="-"),
                                                  max((r[9] for r in rows if r[0] == "grid"), default="-"),
                                                  min((r[10] for r in rows if r[0] == "grid"), default="-"),
                                                  "ok" if all(r[11] == "ok" for r in rows if r[0] == "grid") else "DISAGREES"]]
                                                if any(r[0] == "grid" for r in rows) else [])
    parts.append("### Agreement with pfcs before timing (max |diff| / max |pfcs| per sub-task)\n\n" +
                 table(["group", "impl", "metric", "mode", "T", "d", "M", "t", "curves", "Q", "labels equal", ""], ag))
    tgz = [r for r in recs if r["kind"] == "time" and r.get("group") == "target-gaps"]
    if tgz:
        rows = []
        for metric in ("sse", "cos"):
            p = med(tgz, impl="pfcs-auto", threads=1, metric=metric)
            for r in tgz:
                if r["metric"] == metric:
                    rows.append([metric.upper(), r["impl"], r["threads"], fmt_s(r["median_s"]),
                                 f"{r['median_s'] / p['median_s']:.2f}" if p else "-"])
        parts.append("### Target size T=1e6, d=3, M=5, t=2000, mode gaps\n\n" +
                     table(["metric", "impl", "threads", "median", "x pfcs-auto 1t"], rows))
    grid = [r for r in recs if r["kind"] == "time" and r.get("group") == "grid"]
    if grid:
        rows = []
        keys = sorted({(r["T"], r["d"], r["M"], r["t"]) for r in grid})
        for T, d, M, t in keys:
            a1 = med(grid, impl="pfcs-auto", threads=1, T=T, d=d, M=M, t=t)
            a2 = med(grid, impl="pfcs-auto", threads=2, T=T, d=d, M=M, t=t)
            sp = med(grid, impl="scipy-oa", threads=1, T=T, d=d, M=M, t=t)
            rows.append([f"{T:.0e}", d, M, t, fmt_s(a1 and a1["median_s"]), fmt_s(a2 and a2["median_s"]),
                         f"{a1['median_s'] / a2['median_s']:.2f}" if a1 and a2 else "-",
                         fmt_s(sp and sp["median_s"]), f"{sp['median_s'] / a1['median_s']:.1f}" if sp and a1 else "-",
                         f"{a1['median_s'] * 1e9 / (T * (d + M) * math.log2(T)):.2f}" if a1 else "-"])
        parts.append("### Grid, SSE, mode fill (pfcs Auto; SciPy oaconvolve baseline up to T=1e6)\n\n" +
                     table(["T", "d", "M", "t", "pfcs 1t", "pfcs 2t", "2t speed-up", "scipy-oa 1t", "scipy/pfcs 1t",
                            "ns per T(d+M)log2T (1t)"], rows))
    au = [r for r in recs if r["kind"] == "time" and r.get("group") == "auto"]
    if au:
        rows = []
        for r in au:
            if r["impl"] != "pfcs-auto":
                continue
            key = dict(metric=r["metric"], T=r["T"], d=r["d"], M=r["M"], t=r["t"])
            dr, fr = med(au, impl="pfcs-direct", **key), med(au, impl="pfcs-fft", **key)
            pick = pfcs_plan(r["T"], r["t"], r["d"], r["M"], r["metric"])["method"]
            rows.append([r["metric"].upper(), f"{r['T']:.0e}", r["d"], r["M"], r["t"], fmt_s(r["median_s"]),
                         fmt_s(dr["median_s"]), fmt_s(fr["median_s"]), pick,
                         "direct" if dr["median_s"] < fr["median_s"] else "fft",
                         f"{r.get('pick_ratio', float('nan')):.3f}", f"{r.get('auto_ratio', float('nan')):.3f}",
                         "" if r.get("pick_ratio", 0) <= 1.10 else "SLOW"])
        parts.append("### Auto vs Direct vs Fft (1 thread, mode fill)\n\n" +
                     table(["metric", "T", "d", "M", "t", "auto", "direct", "fft", "model picks", "faster",
                            "pick/best", "auto/best", ""], rows))
    mem = [r for r in recs if r["kind"] == "mem"]
    if mem:
        rows = [[r["impl"], r["threads"], f"{r['T']:.0e}", r["d"], r["M"], r["t"], f"{r['x_bytes'] / 2**20:.0f}",
                 f"{r['q_bytes'] / 2**20:.0f}", f"{r['delta_bytes'] / 2**20:.0f}", f"{r['delta_over_xq']:.2f}",
                 f"{r['total_over_xq']:.2f}", fmt_s(r["seconds"])] for r in mem]
        parts.append("### Peak memory (fresh process per row; SSE, fill; MiB)\n\n" +
                     table(["impl", "threads", "T", "d", "M", "t", "X", "Q", "peak - baseline", "delta/(X+Q)",
                            "(X+delta)/(X+Q)", "time"], rows))
    tab = [r for r in recs if r["kind"] == "table"]
    if tab:
        rows = []
        for metric in ("ccs", "sse", "cos"):
            for mode in ("fill", "gaps"):
                row = [metric.upper(), mode]
                for impl in ("pfcs-auto", "pfcs-direct", "pfcs-fft"):
                    for th in (1, 2):
                        r = med(tab, impl=impl, threads=th, metric=metric, mode=mode)
                        row.append(fmt_s(r and r["median_s"]))
                a = auth.get(metric)
                row.append(fmt_s(a["extrapolated_table_s"]) + "*" if a and mode == "gaps" else "-")
                rows.append(row)
        parts.append(f"### Table-setting task {TABLE_TASK} (T=7338, d=3, five templates; * = extrapolated)\n\n" +
                     table(["metric", "mode", "auto 1t", "auto 2t", "direct 1t", "direct 2t", "fft 1t", "fft 2t",
                            "authors 1t*"], rows))
        if auth:
            a0 = next(iter(auth.values()))
            rows = [[m.upper(), f"T={a['T']}, t={a['t']}, M={a['M']}, d={a['d']}", fmt_s(a["median_s"]),
                     f"{a['check']['q_rel']:.1e}", f"{a['check']['label_agree']:.4f}",
                     f"x {a['work_table'] / a['work_small']:.1f}", fmt_s(a["extrapolated_table_s"])]
                    for m, a in auth.items()]
            parts.append("### The authors' algorithm (Python loops), measured small and extrapolated by its "
                         "O(M T t d) work sum_i (T - t_i + 1) t_i d\n\n" +
                         table(["metric", "measured at", "median", "Q rel. diff vs pfcs", "labels equal",
                                "work factor", "table-setting (extrapolated)"], rows))
    rows = [[n, f"{v:.3g}", goal, "-" if ok is None else ("PASS" if ok else "FAIL"), note] for n, v, goal, ok, note in tg]
    parts.append("### Targets (issue 4; same-run ratios of medians)\n\n" + table(["target", "value", "goal", "", "note"], rows))
    return "\n\n".join(parts)


def plot(recs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    sc = [r for r in recs if r["kind"] == "time" and r.get("group") == "scaling"]
    auth = {r["metric"]: r for r in recs if r["kind"] == "authors"}
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), sharey=True)
    styles = {("pfcs-auto", 1): ("C0", "o-"), ("pfcs-auto", 2): ("C0", "s--"), ("pfcs-fft", 1): ("C1", "^:"),
              ("pfcs-direct", 1): ("C2", "v-"), ("scipy-oa", 1): ("C3", "o-"), ("scipy-fft", 1): ("C4", "d-"),
              ("stumpy", 1): ("C5", "x-"), ("fft-bound", 1): ("C7", "*")}
    for ax, metric in zip(axes, ("sse", "cos")):
        for (impl, th), (c, st) in styles.items():
            pts = sorted((r["T"], r["median_s"]) for r in sc if r["impl"] == impl and r["threads"] == th
                         and r["metric"] == metric)
            if not pts:
                continue
            fitpts = [p for p in pts if 10**5 <= p[0] <= 10**7]
            rng = "1e5-1e7"
            if len(fitpts) < 2 or max(p[0] for p in fitpts) < 10**7:
                fitpts, rng = pts, f"{pts[0][0]:.0e}-{pts[-1][0]:.0e}"
            s = fit_slope(fitpts)
            lab = f"{impl} {th}t (slope {s:.2f}, {rng})" if len(pts) > 1 else f"{impl} {th}t (T={pts[0][0]:.0e} only)"
            ax.plot(*zip(*pts), st, color=c, label=lab)
        a = auth.get(metric)
        if a:
            Ts = np.array(sorted({r["T"] for r in sc}), dtype=float)
            ax.plot(Ts, a["median_s"] * 5 * (Ts - 2000 + 1) * 2000 * 3 / a["work_small"], "k--", alpha=0.6,
                    label=f"authors (extrapolated from T={a['T']}, t={a['t']}; slope 1)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{metric.upper()}, d=3, M=5, t=2000, fill")
        ax.set_xlabel("T (samples)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_ylabel("median time per call (s)")
    fig.suptitle("pfcs scaling vs baselines (same run; 1t/2t = threads)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def profile(out_dir):
    """perf record (DWARF call graphs) of pfcs, 1 thread, at the target size; returns the
    flat and the children (inclusive) reports as text."""
    import shutil

    if not shutil.which("perf"):
        return "perf not found"
    data = out_dir / "perf.data"
    job = dict(type="profile-loop", metric="sse", calls=20, seed=1, **TARGET)
    res = {}
    for metric in ("sse", "cos"):
        job["metric"] = metric
        d = out_dir / f"perf-{metric}.data"
        run_worker(job, 1, prefix=["perf", "record", "-F", "2000", "-g", "--call-graph", "dwarf,16384", "-q",
                                   "-o", str(d)], timeout=900)
        flat = subprocess.run(["perf", "report", "-i", str(d), "--no-children", "--sort", "dso,symbol", "--stdio",
                               "-g", "none", "--percent-limit", "0.5"], capture_output=True, text=True).stdout
        incl = subprocess.run(["perf", "report", "-i", str(d), "--children", "--sort", "symbol", "--stdio",
                               "-g", "none", "--percent-limit", "2"], capture_output=True, text=True).stdout
        (out_dir / f"perf-{metric}-flat.txt").write_text(flat)
        (out_dir / f"perf-{metric}-children.txt").write_text(incl)
        res[metric] = (flat, incl)
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="a few-minute run (default)")
    g.add_argument("--full", action="store_true", help="the whole grid (~15-20 min)")
    ap.add_argument("--profile", action="store_true", help="also perf-record pfcs at T=1e6, d=3, M=5, t=2000")
    ap.add_argument("--out", default=str(OUT), help="output folder (default bench-results/)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    full = bool(args.full)
    jobs = plan(full)
    cmd = "python benches/harness.py " + ("--full" if full else "--quick") + (" --profile" if args.profile else "")
    print(f"{cmd}: {len(jobs)} worker processes", flush=True)
    recs, t_start = [], time.perf_counter()
    for k, (job, threads) in enumerate(jobs):
        t0 = time.perf_counter()
        res = run_worker(job, threads)
        recs += res
        desc = " ".join(f"{key}={job[key]}" for key in ("T", "d", "M", "t", "impl") if key in job)
        print(f"[{k + 1}/{len(jobs)} {time.perf_counter() - t_start:6.0f}s] {job['group']} {threads}t {desc} "
              f"({time.perf_counter() - t0:.1f}s)", flush=True)
        for r in res:
            if "check" in r and max(r["check"]["curve_rel"], r["check"]["q_rel"]) > 1e-6:
                print(f"   WARNING: {r['impl']} {r['metric']} disagrees with pfcs: {r['check']}", flush=True)
    tg = targets(recs)
    text = report(recs, tg)
    meta = dict(command=cmd, python=sys.version.split()[0], platform=platform.platform(), cpus=os.cpu_count(),
                loadavg_end=os.getloadavg(), wall_s=time.perf_counter() - t_start,
                date=time.strftime("%Y-%m-%d %H:%M:%S"))
    try:
        import pfcs, scipy, numpy, stumpy

        meta.update(pfcs=pfcs.__version__, scipy=scipy.__version__, numpy=numpy.__version__, stumpy=stumpy.__version__)
    except Exception:
        pass
    if args.profile:
        prof = profile(out)
        meta["profile_files"] = sorted(str(p.name) for p in out.glob("perf-*.txt"))
    header = (f"Command: `{cmd}` ({meta['date']}, {meta['wall_s']:.0f} s wall, {meta['cpus']} CPUs, "
              f"load average at end {meta['loadavg_end'][0]:.2f}). Timings are medians; pfcs 1t/2t = "
              "RAYON_NUM_THREADS; baselines run with 1 thread.\n\n")
    print("\n" + header + text)
    (out / "results.md").write_text(header + text + "\n")
    (out / "results.json").write_text(json.dumps(dict(meta=meta, records=recs,
                                                      targets=[dict(name=n, value=v, goal=g_, ok=ok, note=note)
                                                               for n, v, g_, ok, note in tg]), indent=1))
    plot(recs, out / "scaling.png")
    print(f"\nwrote {out / 'results.json'}, {out / 'results.md'}, {out / 'scaling.png'}")


if __name__ == "__main__":
    main()
