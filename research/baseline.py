"""Baselines: the paper's metrics (pfcs.similarity), raw and Savitzky-Golay 301/2, gaps
and fill, over all 1024 representative choices. Validates the loop against pfcs.segment.

    python research/baseline.py
"""
import sys, time
sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np
import common as C
import pfcs, pfcs.preprocess as pp

t0 = time.time()
preps = {"raw": lambda a: a, "savgol301": lambda a: pp.savgol(a, window=301, order=2)}
print(C.HEADER)
for pname, f in preps.items():
    X = f(C.X_RAW)
    Ys = {(c, i): f(C.DATA.subtasks[d]) for c in C.CLASSES for i, d in enumerate(C.DEMOS[c])}
    for metric in ("ccs", "sse", "cos"):
        curves = {k: [(pfcs.similarity(X, y, metric=metric), len(y))] for k, y in Ys.items()}
        cols = C.demo_columns(curves)
        for mode in ("gaps", "fill"):
            accs = C.evaluate_cols(cols, mode)
            # validation against the engine on a few choices
            for ch in C.CHOICES[::211] + [(1, 0, 1, 0, 0)]:
                sub = {c: Ys[c, ch[ci]] for ci, c in enumerate(C.CLASSES)}
                seg = pfcs.segment(X, sub, metric=metric, mode=mode)
                assert abs(C.overall(seg.labels) - accs[ch]) < 1e-12, (pname, metric, mode, ch)
            s = C.summarize(accs)
            print(C.fmt_row(f"{pname} {metric.upper()} {mode}", s, accs[None]),
                  f"| paper-choice {100*accs[(1,0,1,0,0)]:.2f}")
print(f"({time.time()-t0:.1f} s)")
