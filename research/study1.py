"""Study 1: normalisation, shape metrics, smoothing, multi-demo (no time scaling).

    python research/study1.py
"""
import sys, time
sys.path.insert(0, __file__.rsplit("/", 1)[0])
import common as C, methods as M

print(C.HEADER)
for pname in ("raw", "savgol301", "gcv"):
    X, Ys = M.signals(pname)
    for curve in ("cos_sum", "cos_mean", "sse_mean", "shape_sse", "ncc", "vel_ncc"):
        t0 = time.time()
        cols = M.columns(curve, X, Ys)
        for mode in ("gaps", "fill"):
            accs = C.evaluate_cols(cols, mode)
            print(C.fmt_row(f"{pname} {curve} {mode}", C.summarize(accs), accs[None]), f"| {time.time()-t0:.1f}s", flush=True)
