"""Curve functions (all higher-is-better, all per-sample normalised so that templates of
different lengths / classes are comparable), preprocessing, and time-scaled variants."""
from __future__ import annotations

import functools, os
import numpy as np
from scipy.signal import correlate
from scipy.interpolate import make_smoothing_spline

import pfcs
import pfcs.preprocess as pp
import common as C

CACHE = os.path.join(os.path.dirname(__file__), ".cache")
os.makedirs(CACHE, exist_ok=True)


# ---------------------------------------------------------------- preprocessing
def gcv(A: np.ndarray) -> np.ndarray:
    """Cubic smoothing spline per dimension, strength chosen by GCV (no parameter)."""
    x = np.arange(len(A), dtype=float)
    return np.stack([make_smoothing_spline(x, A[:, d])(x) for d in range(A.shape[1])], 1)


def prep(name: str, key: str, A: np.ndarray) -> np.ndarray:
    if name == "raw":
        return A
    if name == "savgol301":
        return pp.savgol(A, window=301, order=2)
    if name == "gcv":
        f = os.path.join(CACHE, f"gcv-{key}-{A.shape[1]}-{abs(hash(A.tobytes())) % 10**8}.npy")
        if os.path.exists(f):
            return np.load(f)
        out = gcv(A)
        np.save(f, out)
        return out
    raise ValueError(name)


# ---------------------------------------------------------------- windowed helpers
def wsum(A: np.ndarray, t: int) -> np.ndarray:
    """Sum of A over every window of length t: (T-t+1, ...) ."""
    c = np.concatenate([np.zeros((1,) + A.shape[1:]), np.cumsum(A, axis=0)])
    return c[t:] - c[:-t]


def xcorr(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """sum_m sum_d Y[m,d] X[m+n,d] for n = 0..T-t."""
    return sum(correlate(X[:, d], Y[:, d], mode="valid", method="fft") for d in range(X.shape[1]))


# ---------------------------------------------------------------- curves
def cos_mean(X, Y):
    """Paper's COS divided by the number of tangents: mean cosine, in [-1, 1]."""
    return pfcs.similarity(X, Y, metric="cos") / (len(Y) - 1)


def cos_sum(X, Y):
    return pfcs.similarity(X, Y, metric="cos")


def sse_mean(X, Y):
    """Paper's SSE / t (mean squared error per sample, negated)."""
    return pfcs.similarity(X, Y, metric="sse") / len(Y)


def shape_sse(X, Y):
    """Locally centred SSE / t: window mean and template mean removed (shape error)."""
    t = len(Y)
    Yc = Y - Y.mean(0)
    sx = wsum(X, t)                       # (n, d)
    sxx = wsum((X ** 2).sum(1), t)        # (n,)
    ssx_c = sxx - (sx ** 2).sum(1) / t
    return -((Yc ** 2).sum() + ssx_c - 2 * xcorr(X, Yc)) / t


def ncc(X, Y):
    """Pearson normalised cross-correlation of centred position windows, in [-1, 1]:
    invariant to translation and to a uniform scale of the window."""
    t = len(Y)
    Yc = Y - Y.mean(0)
    sx = wsum(X, t)
    sxx = wsum((X ** 2).sum(1), t)
    ssx_c = np.maximum(sxx - (sx ** 2).sum(1) / t, 1e-300)
    return xcorr(X, Yc) / np.sqrt((Yc ** 2).sum() * ssx_c)


def vel_ncc(X, Y):
    """Cosine between the whole velocity sequence of the template and of the window:
    sum a.b / (|a| |b|); slow/noisy samples weigh little (unlike COS, unit tangents)."""
    a, b = np.diff(Y, axis=0), np.diff(X, axis=0)
    t = len(a)
    bb = np.maximum(wsum((b ** 2).sum(1), t), 1e-300)
    return xcorr(b, a) / np.sqrt((a ** 2).sum() * bb)


CURVES = dict(cos_sum=cos_sum, cos_mean=cos_mean, sse_mean=sse_mean, shape_sse=shape_sse,
              ncc=ncc, vel_ncc=vel_ncc)


def resample(Y: np.ndarray, n: int) -> np.ndarray:
    s = np.linspace(0, len(Y) - 1, n)
    return np.stack([np.interp(s, np.arange(len(Y)), Y[:, d]) for d in range(Y.shape[1])], 1)


def columns(curve, X, Ys, factors=(1.0,), combine=None):
    """Q columns for every demo (cls, idx) with time-scaled variants."""
    fn = CURVES[curve] if isinstance(curve, str) else curve
    curves = {}
    for k, Y in Ys.items():
        vs = []
        for f in factors:
            n = max(3, int(round(len(Y) * f)))
            Yf = Y if f == 1.0 else resample(Y, n)
            vs.append((fn(X, Yf), n))
        curves[k] = vs
    return C.demo_columns(curves)


@functools.lru_cache(maxsize=None)
def signals(pname: str, channels: str = "position"):
    """(X, {(cls, idx): Y}) preprocessed; channels from the HDF5 recordings."""
    def load(name):
        if channels == "position":
            return C.DATA.subtasks.get(name, C.DATA.full_tasks.get(name))
        import pfcs.io as io
        ld = lambda ch: (np.diff(io.load_fetch_h5(C.H5.format(name), "position"), axis=0, prepend=np.nan)
                         if ch == "velocity" else io.load_fetch_h5(C.H5.format(name), ch))
        parts = [ld(ch) for ch in channels.split(",")]
        parts = [np.where(np.isnan(a), 0.0, a) for a in parts]
        parts = [C.quat_to_rot(a) if ch == "orientation" else a for a, ch in zip(parts, channels.split(","))]
        return np.hstack(parts)
    X = prep(pname, "X" + channels, load(C.TASK))
    Ys = {(c, i): prep(pname, f"{d}{channels}", load(d)) for c in C.CLASSES for i, d in enumerate(C.DEMOS[c])}
    return X, Ys
