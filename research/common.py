"""Shared evaluation machinery for the robustness study (issue 6 / 8).

Everything is precomputed per sub-task demonstration: a *column* is the Q column
(sliding max of a curve) of one template variant over the full task, with the template
length per row (the length of the window that achieved the max, needed when several
variants / demos with different lengths compete inside one class).
"""
from __future__ import annotations

import itertools
import numpy as np
from scipy.ndimage import maximum_filter1d

import pfcs
import pfcs.io as io
import pfcs.evaluate as ev
import pfcs.preprocess as pp

DATA = io.load_table_setting()
TASK = "fetch_recorded_demo_1730997119"
CLASSES = tuple(DATA.classes)
GT = DATA.ground_truth[TASK]
TRUTH = GT.labels(CLASSES)
X_RAW = DATA.full_tasks[TASK]
T = len(X_RAW)
DEMOS = {c: list(DATA.subtasks_of(c)) if not isinstance(DATA.subtasks_of(c), dict) else list(DATA.subtasks_of(c).keys()) for c in CLASSES}
H5 = str(DATA.data_dir) + "/h5/{}.h5"

# all 1024 choices, as tuples of demo index (0..3) per class
CHOICES = list(itertools.product(range(4), repeat=5))
# tuning subset: napkin and fork representative among the first two demos (256 choices)
TUNE = [c for c in CHOICES if c[1] < 2 and c[3] < 2]
HELD = [c for c in CHOICES if not (c[1] < 2 and c[3] < 2)]


def qcol(curve: np.ndarray, t: int) -> np.ndarray:
    """Q[k] = max curve[n] over n in [k-t+1, k] ∩ [0, len(curve)-1]; length len(curve)+t-1."""
    n = len(curve)
    Tn = n + t - 1
    pad = np.concatenate([np.full(t - 1, -np.inf), curve, np.full(t - 1, -np.inf)])
    # trailing-window max: out[k] = max pad[k .. k+t-1]
    from numpy.lib.stride_tricks import sliding_window_view
    if t <= 64:
        return sliding_window_view(pad, t).max(axis=1)[:Tn]
    # maximum_filter1d centred window: size t, element i covers i - t//2 .. i + (t-1)//2
    m = maximum_filter1d(pad, size=t, mode="constant", cval=-np.inf)
    return m[t // 2 : t // 2 + Tn]


def gaps(Q: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Algorithm 1 on Q (T x M) with per-(row, column) window length L (T x M, int).

    The window is placed at j = first row of the column max (the window start for a
    plain Q column) and extended while free, up to the length of the window that won.
    """
    Q = Q.copy()
    Tn, M = Q.shape
    Z = np.full(Tn, -1, dtype=np.int64)
    for _ in range(M):
        colmax = Q.max(axis=0)
        g = colmax.max()
        if not np.isfinite(g):
            break
        i = int(np.flatnonzero(colmax == g)[0])
        j = int(np.argmax(Q[:, i]))
        t = int(L[j, i])
        free = Z[j : j + t] == -1
        k = t if free.all() else int(np.argmin(free))
        Z[j : j + k] = i
        Q[:, i] = -np.inf
        Q[j : j + k, :] = -np.inf
    return Z


def fill(Q: np.ndarray) -> np.ndarray:
    return np.argmax(Q, axis=1).astype(np.int64)


def overall(Z: np.ndarray, truth: np.ndarray = TRUTH) -> float:
    return float(np.mean(Z == truth))


def per_class(Z, truth=TRUTH, M=5):
    return [float(np.mean(Z[truth == c] == c)) for c in range(M)]


def summarize(accs: dict) -> dict:
    """accs: choice -> overall accuracy. Returns mean/min/max on all, tune, held."""
    out = {}
    for name, sub in (("all", CHOICES), ("tune", TUNE), ("held", HELD)):
        a = np.array([accs[c] for c in sub])
        out[name] = (100 * a.mean(), 100 * a.min(), 100 * a.max())
    return out


def fmt_row(name: str, s: dict, allv=None) -> str:
    cells = [f"{name:<38}"]
    for k in ("all", "tune", "held"):
        m, lo, hi = s[k]
        cells.append(f"{m:6.2f} {lo:6.2f} {hi:6.2f}")
    if allv is not None:
        cells.append(f"{100*allv:6.2f}")
    return " | ".join(cells)


HEADER = (f"{'method':<38} | {'all: mean    min    max':<20} | {'tune: mean   min    max':<20} | "
          f"{'held: mean   min    max':<20} | all-demos")


def demo_columns(curves_by_demo):
    """curves_by_demo: {(cls, idx): [(curve, t), ...]} -> {(cls, idx): (Q (T,), L (T,))}.

    Variants of one demo (e.g. time-scaled copies) compete by score; L is the winning
    variant's length at each row."""
    out = {}
    for key, variants in curves_by_demo.items():
        Qs = np.stack([qcol(c, t) for c, t in variants])
        w = np.argmax(Qs, axis=0)
        ts = np.array([t for _, t in variants])
        out[key] = (Qs.max(axis=0), ts[w])
    return out


def class_matrix(cols, choice):
    """choice: tuple of demo indices per class, or None for 'all demos per class'."""
    Qc, Lc = [], []
    for ci, c in enumerate(CLASSES):
        idxs = range(4) if choice is None else [choice[ci]]
        Qs = np.stack([cols[c, i][0] for i in idxs]); Ls = np.stack([cols[c, i][1] for i in idxs])
        w = np.argmax(Qs, axis=0)
        Qc.append(Qs.max(axis=0)); Lc.append(np.take_along_axis(Ls, w[None], 0)[0])
    return np.stack(Qc, 1), np.stack(Lc, 1)


def evaluate_cols(cols, mode="gaps", assign=None):
    """Accuracy for all 1024 choices + the all-demos variant."""
    accs = {}
    for ch in CHOICES + [None]:
        Q, L = class_matrix(cols, ch)
        if assign is not None:
            Z = assign(Q, L)
        else:
            Z = gaps(Q, L) if mode == "gaps" else fill(Q)
        accs[ch] = overall(Z)
    return accs


def quat_to_rot(q):
    """(n, 4) quaternion (x, y, z, w) -> (n, 9) rotation matrix: sign-free (q and -q agree)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack([1-2*(y*y+z*z), 2*(x*y-z*w), 2*(x*z+y*w), 2*(x*y+z*w), 1-2*(x*x+z*z),
                     2*(y*z-x*w), 2*(x*z-y*w), 2*(y*z+x*w), 1-2*(x*x+y*y)], 1)
