"""Time pfcs's methods side by side: ``pfcs bench`` (and the engine of ``benches/harness.py``).

``pfcs bench`` times the default method (``warp``) beside the paper's metrics and a plain
NumPy FFT baseline, on generated long demonstrations (``--T``, ``--d``, ``--M``, ``--t``) or
on the user's own files (the inputs of ``pfcs segment``), and reports per method and size
the median time of one call over ``--repeats``, the throughput (samples per second), the
peak memory of the call, and the log-log slope of time against ``T``:

    pfcs bench --quick --out bench/          # about a minute on 2 cores
    pfcs bench --T 1e4,1e5,1e6,1e7 --methods warp,cos-gaps,numpy-cos-fill
    pfcs bench demo.h5 -s plate=plate.h5 -s cup=cup.h5 --repeats 9

How it measures (the same rules as the harness, which builds on this module):

* Every case (one method at one size) runs in a **fresh worker process**
  (``python -m pfcs.bench --worker``, a JSON job on stdin, JSON records on the last line of
  stdout), with ``RAYON_NUM_THREADS`` set before pfcs is imported, so the thread count is
  the one asked for and the peak memory is that case's alone.
* **Peak memory** is the kernel's peak resident set (``getrusage`` ``ru_maxrss``; it sees
  the Rust core's allocations, which ``tracemalloc`` does not): after imports, the data and
  a small warm-up call the peak mark is reset (``/proc/self/clear_refs``, Linux), one call
  is made, and the growth of the peak over the resident set before the call is reported
  (``call MiB``), beside the process's whole peak.
* **Time**: the first full-size call is not counted (a warm-up); then ``repeats`` samples,
  each a loop of calls lasting at least 20 ms (one call for anything slower), and the
  median. Cases whose predicted time (the method's last measured size, scaled by ``T``)
  exceeds ``max_seconds`` are skipped and listed as such.
* **Slope**: a least-squares line through ``log10 T`` and ``log10 median`` per method
  (:func:`fit_slope`): 1 is linear, ``T log T`` reads as about 1.05-1.1 over these sizes.

The generated demonstration is a smooth random walk (AR(1) velocity, integrated:
:func:`make_demo`); its sub-tasks are ``M`` cuts of ``t`` samples spread over it with 2 %
noise (:func:`make_subtasks`). Timings depend on the data only weakly (warp's chain and
the paper's FFT blocks depend on the sizes); they are speed, not accuracy.
"""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

__all__ = [
    "DEFAULT_METHODS", "QUICK", "BenchResult", "run", "parse_method", "make_demo", "make_subtasks",
    "fit_slope", "time_group", "run_worker", "IMPLEMENTATIONS", "compare",
]  # fmt: skip

#: What ``pfcs bench`` times when ``--methods`` is not given: pfcs's default, the paper's
#: metrics (COS in both modes, SSE and CCS in their default mode) and the NumPy baseline.
DEFAULT_METHODS: Tuple[str, ...] = ("warp", "cos-gaps", "cos-fill", "sse-fill", "ccs-fill", "numpy-cos-fill")
#: The sizes of a generated run: ``--quick`` and the default.
QUICK = dict(T=(10**4, 10**5, 10**6), repeats=3)
FULL = dict(T=(10**4, 10**5, 10**6, 10**7), repeats=5)
#: Samples that one timed sample lasts at least (fast calls are looped).
MIN_SAMPLE_S = 0.02

_PAPER_METRICS = ("ccs", "sse", "cos")
_PAPER_MODES = ("fill", "gaps")
_WARP_MODES = ("subset", "once", "repeat")
#: Baselines by their name in a method: what they run.
_BASELINES = {"numpy": "numpy-fft", "scipy": "scipy-oa", "scipy-fft": "scipy-fft", "stumpy": "stumpy", "authors": "authors"}


# ---------------------------------------------------------------------------------------
# methods


def parse_method(name: str) -> Dict[str, Any]:
    """A method name of ``pfcs bench --methods`` as ``{name, impl, metric, mode}``.

    ``warp`` (pfcs's default call, ``pfcs.segment(demo, subtasks)``) or ``warp-MODE``
    (subset, once, repeat); ``METRIC`` or ``METRIC-MODE`` for the paper's metrics through
    pfcs (ccs, sse, cos; fill or gaps; fill by default); ``BASELINE-METRIC[-MODE]`` for a
    baseline computing the same curves and labels: ``numpy`` (FFT convolution with
    ``numpy.fft``, an O(T) sliding maximum; NumPy only), ``scipy`` (``scipy.signal.oaconvolve``
    and ``maximum_filter1d``), ``scipy-fft`` (``fftconvolve``), ``stumpy`` (``stumpy.mass``),
    ``authors`` (the paper's Algorithm 1 as written: Python loops; small sizes only).

    >>> parse_method("cos-gaps")
    {'name': 'cos-gaps', 'impl': 'pfcs-auto', 'metric': 'cos', 'mode': 'gaps'}
    >>> parse_method("numpy-sse")["impl"], parse_method("warp")["mode"]
    ('numpy-fft', None)
    """
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"a method is named by a string such as 'warp' or 'cos-gaps', got {name!r}")
    text = name.strip().lower()
    impl = "pfcs-auto"
    for prefix in sorted(_BASELINES, key=len, reverse=True):
        if text.startswith(prefix + "-"):
            impl, text = _BASELINES[prefix], text[len(prefix) + 1:]
            break
    metric, _, mode = text.partition("-")
    if metric == "warp" and impl == "pfcs-auto":
        if mode and mode not in _WARP_MODES:
            raise ValueError(f"unknown warp mode {mode!r} in method {name!r}; use one of {', '.join(_WARP_MODES)}")
        return {"name": name.strip().lower(), "impl": impl, "metric": "warp", "mode": mode or None}
    if metric not in _PAPER_METRICS or (mode and mode not in _PAPER_MODES):
        raise ValueError(
            f"unknown method {name!r}; methods are warp[-subset|-once|-repeat], METRIC[-fill|-gaps] with METRIC one of "
            f"{', '.join(_PAPER_METRICS)}, or a baseline {', '.join(b + '-METRIC[-MODE]' for b in _BASELINES)}"
        )
    return {"name": name.strip().lower(), "impl": impl, "metric": metric, "mode": mode or "fill"}


# ---------------------------------------------------------------------------------------
# data


def make_demo(T: int, d: int = 3, seed: int = 0) -> np.ndarray:
    """A smooth random-walk-like ``(T, d)`` trajectory: AR(1) velocity (``a = 0.995``),
    integrated, ``1e-3`` per step; NumPy only.

    Generated in chunks, so that making the data raises the peak memory by little more
    than the array itself. The AR(1) filter ``v[n] = a v[n-1] + e[n]`` runs as a
    closed form per block of 1024 samples with the carry between blocks.
    """
    T, d = int(T), int(d)
    if T < 1 or d < 1:
        raise ValueError(f"T and d must be positive, got T={T}, d={d}")
    rng = np.random.default_rng(seed)
    X = np.empty((T, d))
    a, chunk, block = 0.995, 1 << 17, 1024
    powers = a ** np.arange(block + 1)  # a^0 .. a^block
    inv = a ** -np.arange(block)  # a^-k within a block (<= a^-1023 ~ 168: no loss)
    v_last = np.zeros(d)
    pos = rng.uniform(-1, 1, d)
    for s in range(0, T, chunk):
        n = min(chunk, T - s)
        e = rng.standard_normal((n, d))
        nb = -(-n // block)
        E = np.zeros((nb * block, d))
        E[:n] = e
        E = E.reshape(nb, block, d)
        # within a block, from a zero start: w[k] = a^k sum_{j<=k} a^-j e[j]
        W = powers[:block, None] * np.cumsum(E * inv[:, None], axis=1)
        carry = np.empty((nb, d))
        c = v_last
        for b in range(nb):  # v at the end of the block before
            carry[b] = c
            c = W[b, -1] + powers[block] * c
        V = (W + powers[1:, None][None] * carry[:, None, :]).reshape(nb * block, d)[:n]
        v_last = V[-1].copy()
        X[s:s + n] = pos + 1e-3 * np.cumsum(V, axis=0)
        pos = X[s + n - 1].copy()
    return X


def make_subtasks(X: np.ndarray, M: int = 5, t: int = 2000, seed: int = 0, noise: float = 0.02) -> List[np.ndarray]:
    """``M`` sub-tasks of exactly ``t`` samples cut from ``X`` (one in each ``T / M`` span
    where it fits), plus Gaussian noise of ``noise`` x the cut's per-dimension spread."""
    rng = np.random.default_rng(seed + 1)
    T = len(X)
    if not 1 <= t <= T:
        raise ValueError(f"sub-tasks of t={t} samples do not fit a demonstration of T={T}")
    span = T // M
    ys = []
    for i in range(M):
        o = i * span + int(rng.integers(0, span - t + 1)) if span >= t else int(rng.integers(0, T - t + 1))
        cut = X[o:o + t]
        ys.append(cut + noise * (cut.std(axis=0) + 1e-12) * rng.standard_normal(cut.shape))
    return ys


def _load_data(spec: Dict[str, Any]):
    """(demo, subtasks) of a job: generated, or the pickled inputs of the user's files."""
    if spec["kind"] == "generate":
        X = make_demo(spec["T"], spec["d"], spec["seed"])
        return X, make_subtasks(X, spec["M"], spec["t"], spec["seed"])
    import pickle

    with open(spec["path"], "rb") as f:
        return pickle.load(f)


def _sizes(X: Any, ys: Any) -> Dict[str, Any]:
    """T, d, M and the template lengths of any input (arrays or channels)."""
    from .channels import Demonstration

    def shape(a):
        if isinstance(a, Demonstration):
            return a.n_samples, sum(a.dims.values())
        a = np.asarray(a)
        return a.shape[0], (a.shape[1] if a.ndim > 1 else 1)

    T, d = shape(X)
    items = ys.values() if isinstance(ys, dict) else ys
    lens = []
    for v in items:
        for y in (v if isinstance(v, list) else [v]):
            lens.append(shape(y)[0])
    return {"T": int(T), "d": int(d), "M": len(list(ys.values()) if isinstance(ys, dict) else ys), "t": lens}


# ---------------------------------------------------------------------------------------
# implementations: fn(X, ys, metric, mode) -> (labels, Q or Segmentation, curves)


def _pfcs_impl(method: str):
    def run(X, ys, metric, mode):
        import pfcs

        if metric == "warp":
            s = pfcs.segment(X, ys) if mode is None else pfcs.segment(X, ys, "warp", mode)
        else:
            s = pfcs.segment(X, ys, metric, mode, method)
        # The Segmentation stands for Q: scores are computed lazily, only when compared.
        return s.labels, s, s.curves

    return run


def _as_arrays(X, ys):
    """Plain matrices for the baselines (channels combined as pfcs.segment does)."""
    from .channels import Demonstration, combine

    if isinstance(X, Demonstration):
        X, ys, _ = combine(X, ys)
    if isinstance(ys, dict):
        out = []
        for v in ys.values():
            out.append(np.asarray(v[0] if isinstance(v, list) else v, dtype=float))
        ys = out
    X = np.asarray(X, dtype=float)
    X = X[:, None] if X.ndim == 1 else X
    return X, [y[:, None] if y.ndim == 1 else y for y in map(np.asarray, ys)]


def _unit_tangents(A):
    D = np.diff(A, axis=0)
    nrm = np.sqrt((D * D).sum(axis=1))[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(nrm > 0, D / nrm, 0.0)


def _transformed(X, ys, metric):
    """What is correlated: unit tangents (COS), positions centred on X's mean (SSE, which is
    translation invariant; centring is what a careful user does for precision), or raw (CCS)."""
    if metric == "cos":
        return _unit_tangents(X), [_unit_tangents(y) for y in ys]
    if metric == "sse":
        mu = X.mean(axis=0)
        return X - mu, [y - mu for y in ys]
    return X, list(ys)


def sliding_max(s: np.ndarray, t: int, T: int) -> np.ndarray:
    """Q's row for one curve: per sample n the largest ``s[j]`` with ``j <= n < j + t``
    (``-inf`` where no window covers n); van Herk/Gil-Werman in NumPy, O(T)."""
    ext = np.full(T + t - 1, -np.inf)
    ext[t - 1:t - 1 + len(s)] = s  # sample n is covered by windows j = n-t+1 .. n: ext[n .. n+t-1]
    nb = -(-len(ext) // t)
    pad = np.full(nb * t, -np.inf)
    pad[:len(ext)] = ext
    B = pad.reshape(nb, t)
    g = np.maximum.accumulate(B, axis=1).ravel()  # prefix maxima per block
    h = np.maximum.accumulate(B[:, ::-1], axis=1)[:, ::-1].ravel()  # suffix maxima per block
    return np.maximum(h[:T], g[t - 1:t - 1 + T])


def q_and_assign(curves, T, lengths, mode, maxfilter: Optional[str] = None):
    """Q (M, T) from the curves (NumPy sliding maximum, or ``scipy.ndimage`` with
    ``maxfilter="scipy"``), then argmax (fill) or the paper's Algorithm 1 (gaps)."""
    M = len(curves)
    Q = np.empty((M, T))
    for i, s in enumerate(curves):
        t = lengths[i]
        if maxfilter == "scipy":
            from scipy.ndimage import maximum_filter1d

            ext = np.full(T + t - 1, -np.inf)
            ext[t - 1:t - 1 + len(s)] = s
            Q[i] = maximum_filter1d(ext, t, mode="constant", cval=-np.inf)[t // 2:t // 2 + T]
        else:
            Q[i] = sliding_max(s, t, T)
    if mode == "fill":
        return Q.argmax(axis=0), Q
    return gaps_numpy(Q.copy(), lengths), Q


def gaps_numpy(Q: np.ndarray, lengths: Sequence[int]) -> np.ndarray:
    """The paper's Algorithm 1 (spec semantics) on Q (M, T), vectorised, mutating Q."""
    M, T = Q.shape
    Z = np.full(T, -1, dtype=np.int64)
    colarg = Q.argmax(axis=1)
    colmax = Q[np.arange(M), colarg]
    while True:
        i = int(colmax.argmax())
        if colmax[i] == -np.inf:
            break
        j = int(colarg[i])
        free = Z[j:j + lengths[i]] == -1
        k = len(free) if free.all() else int(free.argmin())
        Z[j:j + k] = i
        Q[i] = -np.inf
        colmax[i] = -np.inf
        if k:
            Q[:, j:j + k] = -np.inf
            for r in np.nonzero((colarg >= j) & (colarg < j + k) & (colmax > -np.inf))[0]:
                colarg[r] = Q[r].argmax()
                colmax[r] = Q[r, colarg[r]]
    return Z


def _numpy_valid_correlation(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``sum_m u[m] x[n + m]`` for n = 0 .. len(x) - len(u), by one real FFT of x's length."""
    n = len(x) + len(u) - 1
    size = 1 << (n - 1).bit_length()
    full = np.fft.irfft(np.fft.rfft(x, size) * np.fft.rfft(u[::-1], size), size)
    return full[len(u) - 1:len(x)]


def _fft_impl(kind: str):
    """The vectorised baselines: one FFT convolution per template and dimension
    (correlation = convolution with the reversed template): ``numpy.fft`` (``kind="numpy"``),
    ``scipy.signal.oaconvolve`` or ``fftconvolve``; SSE by the expansion with windowed
    energies from a cumulative sum, COS as CCS of unit tangents; then Q and the labels."""

    def run(X, ys, metric, mode):
        X, ys = _as_arrays(X, ys)
        if kind == "numpy":
            conv = _numpy_valid_correlation
        else:
            from scipy import signal

            f = signal.fftconvolve if kind == "fft" else signal.oaconvolve
            conv = lambda x, u: f(x, u[::-1], mode="valid")  # noqa: E731
        V, Us = _transformed(X, ys, metric)
        cols = [np.ascontiguousarray(V[:, j]) for j in range(V.shape[1])]
        energy = np.concatenate(([0.0], np.cumsum((V * V).sum(axis=1)))) if metric == "sse" else None
        curves = []
        for U in Us:
            u = len(U)
            s = conv(cols[0], np.ascontiguousarray(U[:, 0]))
            for j in range(1, V.shape[1]):
                s += conv(cols[j], np.ascontiguousarray(U[:, j]))
            if metric == "sse":
                s = 2.0 * s - (U * U).sum() - (energy[u:] - energy[:-u])
            curves.append(s)
        labels, Q = q_and_assign(curves, len(X), [len(y) for y in ys], mode, None if kind == "numpy" else "scipy")
        return labels, Q, curves

    return run


def _stumpy_run(X, ys, metric, mode):
    """``stumpy.mass(Q, T, normalize=False)`` per template and dimension: Euclidean distance
    profiles D_j. SSE = -sum_j D_j^2; COS and CCS from the same distances by
    ``sum_j D_j^2 = sum||u||^2 + windowed sum||v||^2 - 2 sum u.v``."""
    import stumpy

    X, ys = _as_arrays(X, ys)
    V, Us = _transformed(X, ys, metric)
    cols = [np.ascontiguousarray(V[:, j]) for j in range(V.shape[1])]
    energy = np.concatenate(([0.0], np.cumsum((V * V).sum(axis=1)))) if metric != "sse" else None
    curves = []
    for U in Us:
        u = len(U)
        D2 = None
        for j in range(V.shape[1]):
            D = stumpy.mass(np.ascontiguousarray(U[:, j]), cols[j], normalize=False)
            D2 = D * D if D2 is None else D2 + D * D
        s = -D2 if metric == "sse" else 0.5 * ((U * U).sum() + (energy[u:] - energy[:-u]) - D2)
        curves.append(s)
    labels, Q = q_and_assign(curves, len(X), [len(y) for y in ys], mode, "scipy")
    return labels, Q, curves


def _authors_run(X, ys, metric, mode="gaps"):
    """The authors' algorithm as written (paper, Algorithm 1): Python loops, SIM on row
    vectors with NumPy, Q updated sample by sample; then the gaps assignment. Tangents for
    COS are precomputed once (a favour: Algorithm 1 would difference inside SIM)."""
    X, ys = _as_arrays(X, ys)
    T, M = len(X), len(ys)
    Q = np.full((T, M), -np.inf)
    A = np.diff(X, axis=0) if metric == "cos" else X
    curves = []
    for i, Y in enumerate(ys):
        t = len(Y)
        B = np.diff(Y, axis=0) if metric == "cos" else Y
        s = np.zeros(T - t + 1)
        for j in range(T - t + 1):
            acc = 0.0
            for m in range(len(B)):
                y, x = B[m], A[m + j]
                if metric == "ccs":
                    acc += np.dot(y, x)
                elif metric == "sse":
                    e = y - x
                    acc += -np.dot(e, e)
                else:
                    na, nb = np.linalg.norm(y), np.linalg.norm(x)
                    acc += np.dot(y, x) / (na * nb) if na > 0 and nb > 0 else 0.0
            s[j] = acc
            for k in range(j, j + t):
                if acc > Q[k, i]:
                    Q[k, i] = acc
        curves.append(s)
    Qc = Q.copy()
    if mode == "fill":
        return Q.argmax(axis=1), Qc, curves
    Z = np.full(T, -1, dtype=np.int64)
    while Q.max() > -np.inf:
        i = int(Q.max(axis=0).argmax())
        j = int(Q[:, i].argmax())
        k = 0
        while j + k < T and k < len(ys[i]) and Z[j + k] == -1:
            k += 1
        Z[j:j + k] = i
        Q[:, i] = -np.inf
        Q[j:j + k, :] = -np.inf
    return Z, Qc, curves


def _fft_bound_impl():
    """The FFT work alone, as pfcs has to do it for a paper metric: ``blocks`` x (d forward +
    M inverse) real FFTs of pfcs's block size (``pfcs._pfcs.plan``), batched in numpy.fft."""
    state: Dict[str, Any] = {}

    def run(X, ys, metric, mode):
        if "v" not in state:
            from . import _pfcs

            X, ys = _as_arrays(X, ys)
            p = _pfcs.plan(len(X), [len(y) for y in ys], X.shape[1], metric, "fft")
            n, blocks = p["block"], p["blocks"]
            fwd = np.random.default_rng(0).standard_normal((blocks * X.shape[1], n))
            inv = np.fft.rfft(np.random.default_rng(1).standard_normal((blocks * len(ys), n)), axis=1)
            state["v"] = n, fwd, inv
        n, fwd, inv = state["v"]
        np.fft.rfft(fwd, axis=1)
        np.fft.irfft(inv, n=n, axis=1)
        return None, None, None

    return run


def _pfcs_labels(X, ys, metric, mode):
    """``pfcs.labels``: the labels only (fill mode computes the curves piece by piece)."""
    import pfcs

    return pfcs.labels(X, ys, metric, mode), None, None


#: Implementations by name: a factory giving ``fn(X, ys, metric, mode)``.
IMPLEMENTATIONS: Dict[str, Callable[[], Callable]] = {
    "pfcs-labels": lambda: _pfcs_labels,
    "pfcs-auto": lambda: _pfcs_impl("auto"),
    "pfcs-direct": lambda: _pfcs_impl("direct"),
    "pfcs-fft": lambda: _pfcs_impl("fft"),
    "numpy-fft": lambda: _fft_impl("numpy"),
    "scipy-oa": lambda: _fft_impl("oa"),
    "scipy-fft": lambda: _fft_impl("fft"),
    "stumpy": lambda: _stumpy_run,
    "authors": lambda: _authors_run,
    "fft-bound": _fft_bound_impl,
}


def compare(ref, got) -> Dict[str, float]:
    """Relative agreement of two (labels, Q, curves): per sub-task max|diff| / max|ref|."""
    rl, rq, rc = ref
    gl, gq, gc = got
    rq, gq = np.asarray(getattr(rq, "scores", rq)), np.asarray(getattr(gq, "scores", gq))
    if gq.shape != rq.shape:
        gq = gq.T
    crel = max(float(np.abs(a - b).max() / max(np.abs(a).max(), 1e-300)) for a, b in zip(rc, gc))
    qrel = max(
        float(np.abs(rq[:, i] - gq[:, i]).max() / max(np.abs(rq[:, i]).max(), 1e-300)) for i in range(rq.shape[1])
    )
    return {"curve_rel": crel, "q_rel": qrel, "label_agree": float((np.asarray(rl) == np.asarray(gl)).mean())}


# ---------------------------------------------------------------------------------------
# worker side


def _rss_bytes() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # kB on Linux


def _current_rss_bytes() -> Optional[int]:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):
        return None


def _reset_peak() -> bool:
    """Reset the kernel's peak-RSS mark (Linux >= 4.0) so ``ru_maxrss`` restarts from the
    current RSS; whether that worked (else the baseline is the peak so far)."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def time_group(fns: Dict[str, Callable[[], Any]], repeats: int, min_sample: float = MIN_SAMPLE_S, slow: float = 1.0,
               slow_repeats: int = 3, first: Optional[Dict[str, float]] = None) -> Dict[str, Dict[str, Any]]:
    """Median per-call seconds of each fn, interleaved: repeat r runs every fn once (in an
    order rotated by r). Fast fns are looped so that one sample takes >= ``min_sample``;
    fns slower than ``slow`` seconds get at most ``slow_repeats`` samples. The first
    (warm-up) call is not timed into the samples; ``first`` may give its duration when the
    caller already made it."""
    first, number = dict(first or {}), {}
    for name, fn in fns.items():
        if name not in first:
            t0 = time.perf_counter()
            fn()
            first[name] = time.perf_counter() - t0
        number[name] = max(1, int(math.ceil(min_sample / max(first[name], 1e-7))))
    reps = {n: (min(repeats, slow_repeats) if first[n] > slow else repeats) for n in fns}
    samples: Dict[str, List[float]] = {n: [] for n in fns}
    names = list(fns)
    for r in range(max(reps.values(), default=0)):
        for n in names[r % len(names):] + names[:r % len(names)]:
            if len(samples[n]) >= reps[n]:
                continue
            fn, k = fns[n], number[n]
            t0 = time.perf_counter()
            for _ in range(k):
                fn()
            samples[n].append((time.perf_counter() - t0) / k)
    return {
        n: {"median_s": statistics.median(s) if s else first[n], "samples_s": s, "number": number[n], "first_s": first[n]}
        for n, s in samples.items()
    }


def measure(job: Dict[str, Any]) -> List[Dict[str, Any]]:
    """Run one job in this process: its data, then each group of cases (a case is
    ``{"impl", "metric", "mode"}``; the cases of a group are timed interleaved, and with
    ``verify`` checked against the group's first case). With ``memory`` (one case per
    group) the first full-size call after a small warm-up is the memory measurement."""
    X, ys = _load_data(job["data"])
    size = _sizes(X, ys)
    out = []
    for group in job["groups"]:
        fns, first, checks, ref, mem = {}, {}, {}, None, {}
        for case in group:
            key = case.get("name") or case["impl"]
            impl = IMPLEMENTATIONS[case["impl"]]()
            call = (lambda impl=impl, case=case: impl(X, ys, case["metric"], case.get("mode")))
            if job.get("memory"):
                warm = min(size["T"], 4 * max(size["t"]))
                try:
                    impl(_head(X, warm), ys, case["metric"], case.get("mode"))  # plans, pools, imports
                except Exception:
                    pass  # too short for some method: the full call below warms up instead
                reset = _reset_peak()
                before = _current_rss_bytes()
                base = _rss_bytes()
                t0 = time.perf_counter()
                res = call()
                first[key] = time.perf_counter() - t0
                peak = _rss_bytes()
                del res
                mem[key] = {"peak_rss_bytes": peak, "call_bytes": max(0, peak - (before if reset and before else base)),
                            "peak_reset": reset}
            elif job.get("verify") and case["impl"] != "fft-bound":
                t0 = time.perf_counter()
                res = call()
                first[key] = time.perf_counter() - t0
                if ref is None:
                    ref = res  # the group's first case is the reference
                else:
                    checks[key] = compare(ref, res)
                del res
            fns[key] = (lambda call=call: call() and None)
        ref = None
        repeats = int(job.get("repeats", 5))
        timed = time_group(fns, repeats, first=first) if repeats > 0 else {
            k: {"median_s": first[k], "samples_s": [], "number": 1, "first_s": first[k]} for k in fns}
        for case in group:
            key = case.get("name") or case["impl"]
            rec = dict(kind="time", threads=job.get("threads"), **{k: v for k, v in case.items()},
                       **{k: v for k, v in size.items()}, **timed[key], **{k: v for k, v in job.get("tags", {}).items()})
            if isinstance(size["t"], list) and len(set(size["t"])) == 1 and job["data"]["kind"] == "generate":
                rec["t"] = size["t"][0]
            rec.update(mem.get(key, {}))
            if key in checks:
                rec["check"] = checks[key]
            out.append(rec)
    return out


def _head(X, n):
    from .channels import Demonstration

    if isinstance(X, Demonstration):
        return Demonstration({c: a[:n] for c, a in X.items()})
    return X[:n]


def worker_main() -> int:
    job = json.loads(sys.stdin.read())
    res = measure(job)
    sys.stdout.write("\n" + json.dumps(res) + "\n")
    return 0


# ---------------------------------------------------------------------------------------
# parent side


def run_worker(job: Dict[str, Any], threads: Optional[int] = 1, prefix: Optional[List[str]] = None,
               timeout: float = 1800) -> List[Dict[str, Any]]:
    """Run ``job`` (see :func:`measure`) in a fresh worker process with
    ``RAYON_NUM_THREADS=threads`` (None: pfcs's default, every core) and the BLAS pools at
    one thread; ``prefix`` runs the worker under another command (e.g. ``perf record``).
    Returns the worker's records."""
    env = dict(os.environ)
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    if threads:
        env.update(RAYON_NUM_THREADS=str(threads), NUMBA_NUM_THREADS=str(threads))
    job = dict(job, threads=threads)
    cmd = (prefix or []) + [sys.executable, "-m", "pfcs.bench", "--worker"]
    p = subprocess.run(cmd, input=json.dumps(job), capture_output=True, text=True, env=env, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"benchmark worker failed: {p.stderr.strip()[-3000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def fit_slope(points: Iterable[Tuple[float, float]]) -> float:
    """The least-squares slope of ``log10 time`` against ``log10 T`` over ``(T, time)``
    points (``nan`` with fewer than two sizes): the exponent ``k`` of ``time ~ T^k``.

    >>> round(fit_slope([(1e4, 2e-3), (1e5, 2e-2), (1e6, 2e-1)]), 6)
    1.0
    """
    pts = sorted((float(T), float(s)) for T, s in points if T > 0 and s > 0)
    if len({T for T, _ in pts}) < 2:
        return float("nan")
    x = np.log10([p[0] for p in pts])
    y = np.log10([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


class BenchResult:
    """What :func:`run` measured: ``records`` (one per method and size), ``skipped``,
    ``meta`` (the command, machine, versions, settings); :meth:`table`, :meth:`slopes`,
    :meth:`to_dict`, :meth:`write`."""

    def __init__(self, records: List[Dict[str, Any]], skipped: List[Dict[str, Any]], meta: Dict[str, Any]):
        self.records, self.skipped, self.meta = records, skipped, meta

    @property
    def methods(self) -> List[str]:
        seen: List[str] = []
        for r in self.records + self.skipped:
            if r["name"] not in seen:
                seen.append(r["name"])
        return seen

    def slopes(self) -> Dict[str, float]:
        """Per method the log-log slope of its median time against T (nan for one size)."""
        return {m: fit_slope((r["T"], r["median_s"]) for r in self.records if r["name"] == m) for m in self.methods}

    def rows(self) -> List[List[str]]:
        out = []
        slopes = self.slopes()
        for m in self.methods:
            recs = sorted((r for r in self.records if r["name"] == m), key=lambda r: r["T"])
            for k, r in enumerate(recs):
                out.append([m, _fmt_T(r["T"]), fmt_s(r["median_s"]), _fmt_rate(r["T"] / r["median_s"]),
                            _fmt_mib(r.get("call_bytes")), _fmt_mib(r.get("peak_rss_bytes")),
                            f"{len(r['samples_s']) or 1}", "" if k or math.isnan(slopes[m]) else f"{slopes[m]:.2f}"])
            for s in (s for s in self.skipped if s["name"] == m):
                out.append([m, _fmt_T(s["T"]), "skipped", "-", "-", "-", "-", s["reason"]])
        return out

    def summary_table(self) -> str:
        """One row per method: the median at each size, then at the largest size its
        throughput and peak memory, and the slope (a Markdown table)."""
        Ts = sorted({r["T"] for r in self.records})
        if not Ts:
            return ""
        slopes = self.slopes()
        rows = []
        for m in self.methods:
            by_T = {r["T"]: r for r in self.records if r["name"] == m}
            if not by_T:
                continue
            top = by_T[max(by_T)]
            rows.append([m] + [fmt_s(by_T[T]["median_s"]) if T in by_T else "-" for T in Ts]
                        + [f"{_fmt_rate(top['T'] / top['median_s'])} (T={_fmt_T(top['T'])})", _fmt_mib(top.get("call_bytes")),
                           "-" if math.isnan(slopes[m]) else f"{slopes[m]:.2f}"])
        return markdown_table(["method"] + [f"T={_fmt_T(T)}" for T in Ts] + ["samples/s", "call MiB", "slope"], rows)

    def table(self) -> str:
        """The results as a Markdown table (one row per method and size)."""
        return markdown_table(["method", "T", "median", "samples/s", "call MiB", "peak RSS MiB", "repeats", "slope"],
                              self.rows())

    def header(self) -> str:
        m = self.meta
        data = m["data"]
        what = (f"generated random walks, d={data['d']}, M={data['M']} sub-tasks of t={data['t']} samples"
                if data["kind"] == "generate" else f"{data['demo']} ({m['sizes']['T']} samples x {m['sizes']['d']} dims, "
                                                   f"{m['sizes']['M']} sub-tasks)")
        threads = m["threads"] if m["threads"] else "all"
        load = f", load average {m['loadavg_end'][0]:.1f} at the end" if m.get("loadavg_end") else ""
        return (f"`{m['command']}` ({m['date']}, {m['wall_s']:.0f} s wall; {m['cpus']} CPUs{load}, {threads} thread(s) per call; "
                f"pfcs {m['versions'].get('pfcs', '?')}, numpy {m['versions'].get('numpy', '?')}): {what}. Medians of "
                f"{m['repeats']} repeats; samples/s = T / median; call MiB = growth of the peak resident set during "
                "one call; slope = log-log fit of time against T.")

    def __str__(self) -> str:
        return self.header() + "\n\n" + self.table() + "\n\nBy method (median per call; samples/s and memory at the largest size):\n\n" + self.summary_table()

    def to_dict(self) -> Dict[str, Any]:
        return {"meta": self.meta, "records": self.records, "skipped": self.skipped,
                "slopes": {k: (None if math.isnan(v) else v) for k, v in self.slopes().items()}}

    def write(self, out_dir: Any) -> List[Path]:
        """Write ``bench.json``, ``bench.md`` and the scaling plot (``bench.png``; with
        matplotlib missing, ``bench.svg`` drawn without it) into ``out_dir``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "bench.json", out / "bench.md"]
        paths[0].write_text(json.dumps(self.to_dict(), indent=1))
        paths[1].write_text(f"# pfcs bench\n\n{self.header()}\n\n{self.summary_table()}\n\n## Every case\n\n{self.table()}\n")
        paths.append(plot(self, out / "bench.png"))
        return paths


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    rows = [[str(c) for c in r] for r in rows]
    w = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(headers)]
    line = lambda cells: "| " + " | ".join(c.ljust(w[i]) for i, c in enumerate(cells)) + " |"  # noqa: E731
    return "\n".join([line(headers), "|" + "|".join("-" * (x + 2) for x in w) + "|"] + [line(r) for r in rows])


def fmt_s(s: Optional[float]) -> str:
    if s is None:
        return "-"
    if s >= 1:
        return f"{s:.2f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.1f} ms"
    return f"{s * 1e6:.0f} us"


def _fmt_T(T: int) -> str:
    e = math.log10(T) if T > 0 else 0
    return f"1e{int(round(e))}" if abs(e - round(e)) < 1e-9 else str(T)


def _fmt_rate(r: float) -> str:
    for unit, f in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if r >= f:
            return f"{r / f:.3g} {unit}"
    return f"{r:.3g}"


def _fmt_mib(b: Optional[int]) -> str:
    return "-" if b is None else f"{b / 2**20:.0f}"


def plot(result: BenchResult, path: Any) -> Path:
    """Log-log time against T per method, the fitted slope in the legend: ``path`` as PNG
    with matplotlib, else an SVG beside it (``.svg``) drawn without any library."""
    path = Path(path)
    series = []
    slopes = result.slopes()
    for m in result.methods:
        pts = sorted((r["T"], r["median_s"]) for r in result.records if r["name"] == m)
        if pts:
            s = slopes[m]
            series.append((m, pts, f"{m} (slope {s:.2f})" if not math.isnan(s) else f"{m} (T={_fmt_T(pts[0][0])} only)"))
    title = "pfcs bench: median time per call"
    try:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure
    except ImportError:
        svg = path.with_suffix(".svg")
        svg.write_text(_svg_plot(series, title))
        return svg
    fig = Figure(figsize=(7.5, 5))
    ax = fig.add_subplot()
    for k, (m, pts, label) in enumerate(series):
        (line,) = ax.plot(*zip(*pts), "o-" if k < 10 else "s-", label=label)
        if len(pts) >= 2:  # the fitted power law, dashed
            x = np.log10([p[0] for p in pts])
            b, a = np.polyfit(x, np.log10([p[1] for p in pts]), 1)
            ax.plot(10 ** x, 10 ** (a + b * x), "--", color=line.get_color(), alpha=0.5, linewidth=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("T (samples)")
    ax.set_ylabel("median time per call (s)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def _svg_plot(series, title: str) -> str:
    """The same log-log plot as plain SVG (no matplotlib)."""
    W, H, L, R, Tp, B = 720, 460, 70, 230, 40, 50
    xs = [math.log10(T) for _, pts, _ in series for T, _ in pts] or [0.0, 1.0]
    ys = [math.log10(s) for _, pts, _ in series for _, s in pts] or [0.0, 1.0]
    x0, x1 = math.floor(min(xs)), math.ceil(max(xs)) + (1 if math.ceil(max(xs)) == math.floor(min(xs)) else 0)
    y0, y1 = math.floor(min(ys)), math.ceil(max(ys)) + (1 if math.ceil(max(ys)) == math.floor(min(ys)) else 0)
    px = lambda v: L + (v - x0) / (x1 - x0) * (W - L - R)  # noqa: E731
    py = lambda v: H - B - (v - y0) / (y1 - y0) * (H - Tp - B)  # noqa: E731
    colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
             f'<rect width="{W}" height="{H}" fill="white"/>',
             f'<text x="{W / 2}" y="22" text-anchor="middle" font-size="14">{title}</text>']
    for e in range(x0, x1 + 1):
        parts.append(f'<line x1="{px(e):.1f}" y1="{Tp}" x2="{px(e):.1f}" y2="{H - B}" stroke="#ddd"/>'
                     f'<text x="{px(e):.1f}" y="{H - B + 16}" text-anchor="middle">1e{e}</text>')
    for e in range(y0, y1 + 1):
        parts.append(f'<line x1="{L}" y1="{py(e):.1f}" x2="{W - R}" y2="{py(e):.1f}" stroke="#ddd"/>'
                     f'<text x="{L - 6}" y="{py(e) + 4:.1f}" text-anchor="end">1e{e} s</text>')
    parts.append(f'<text x="{(L + W - R) / 2}" y="{H - 12}" text-anchor="middle">T (samples)</text>')
    for k, (_m, pts, label) in enumerate(series):
        c = colours[k % len(colours)]
        d = " ".join(f"{px(math.log10(T)):.1f},{py(math.log10(s)):.1f}" for T, s in pts)
        parts.append(f'<polyline points="{d}" fill="none" stroke="{c}" stroke-width="2"/>')
        parts += [f'<circle cx="{px(math.log10(T)):.1f}" cy="{py(math.log10(s)):.1f}" r="3.5" fill="{c}"/>' for T, s in pts]
        parts.append(f'<text x="{W - R + 12}" y="{Tp + 16 + 18 * k}" fill="{c}">{label}</text>')
    parts.append("</svg>")
    return "\n".join(parts)


# ---------------------------------------------------------------------------------------
# the run


def run(
    methods: Sequence[str] = DEFAULT_METHODS,
    *,
    T: Sequence[int] = FULL["T"],
    d: int = 3,
    M: int = 5,
    t: int = 2000,
    seed: int = 0,
    repeats: int = FULL["repeats"],
    threads: Optional[int] = 1,
    inputs: Optional[Tuple[Any, Any]] = None,
    demo_name: str = "",
    memory: bool = True,
    max_seconds: float = 30.0,
    command: str = "pfcs.bench.run()",
    progress: Optional[Callable[[str], None]] = None,
) -> BenchResult:
    """Time ``methods`` (names of :func:`parse_method`) at each size ``T`` of a generated
    demonstration (``d`` dimensions, ``M`` sub-tasks of ``t`` samples), or once on
    ``inputs = (demo, subtasks)`` (what :func:`pfcs.segment` takes: arrays or channels);
    each case in its own worker process (see the module docstring). ``threads``: the
    rayon threads per call (None: every core). Cases predicted to take more than
    ``max_seconds`` per call are skipped."""
    cases = [parse_method(m) for m in methods]
    if not cases:
        raise ValueError("give at least one method")
    if int(repeats) < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    if inputs is None:
        sizes = sorted({int(float(x)) for x in T})
        if not sizes or sizes[0] < 1:
            raise ValueError(f"sizes T must be positive, got {list(T)}")
        if t > sizes[0]:
            raise ValueError(f"sub-tasks of t={t} samples do not fit the smallest T={sizes[0]}; raise T or lower --t")
        if M < 1 or d < 1 or t < 2:
            raise ValueError(f"need M >= 1 sub-tasks, d >= 1 dimensions and t >= 2 samples, got M={M}, d={d}, t={t}")
    say = progress or (lambda line: None)
    started = time.perf_counter()
    records: List[Dict[str, Any]] = []
    skipped: List[Dict[str, Any]] = []
    tmp = None
    try:
        if inputs is not None:
            import pickle

            tmp = tempfile.TemporaryDirectory(prefix="pfcs-bench-")
            path = os.path.join(tmp.name, "inputs.pickle")
            with open(path, "wb") as f:
                pickle.dump(tuple(inputs), f, protocol=pickle.HIGHEST_PROTOCOL)
            size = _sizes(*inputs)
            datas = [(size["T"], {"kind": "pickle", "path": path})]
            data_meta = {"kind": "files", "demo": demo_name or "the inputs"}
        else:
            size = None
            datas = [(n, {"kind": "generate", "T": n, "d": d, "M": M, "t": t, "seed": seed}) for n in sizes]
            data_meta = {"kind": "generate", "d": d, "M": M, "t": t, "seed": seed}
        last: Dict[str, Tuple[int, float]] = {}
        k, total = 0, len(datas) * len(cases)
        for r, (n, data) in enumerate(datas):
            # the order rotates from size to size, so drift on a shared machine falls on every method
            for case in cases[r % len(cases):] + cases[:r % len(cases)]:
                k += 1
                if case["name"] in last:
                    n0, s0 = last[case["name"]]
                    slope = max(1.0, _method_slope(records, case["name"]))
                    predicted = s0 * (n / n0) ** slope
                    if predicted > max_seconds:
                        skipped.append({"name": case["name"], "T": n, "reason": f"predicted {fmt_s(predicted)} > --max-seconds {max_seconds:g}"})
                        say(f"[{k}/{total}] {case['name']} T={_fmt_T(n)}: skipped (predicted {fmt_s(predicted)} per call)")
                        continue
                if case["impl"] == "authors" and n > 5000:
                    skipped.append({"name": case["name"], "T": n, "reason": "the authors' loops: T <= 5000 only"})
                    say(f"[{k}/{total}] {case['name']} T={_fmt_T(n)}: skipped (the authors' loops run at T <= 5000 only)")
                    continue
                t0 = time.perf_counter()
                job = {"data": data, "groups": [[case]], "repeats": repeats, "memory": memory}
                try:
                    recs = run_worker(job, threads)
                except (RuntimeError, subprocess.TimeoutExpired) as exc:
                    reason = str(exc).strip().splitlines()[-1][:160] if str(exc).strip() else type(exc).__name__
                    skipped.append({"name": case["name"], "T": n, "reason": f"failed: {reason}"})
                    say(f"[{k}/{total}] {case['name']} T={_fmt_T(n)}: failed: {reason}")
                    continue
                records += recs
                last[case["name"]] = (n, recs[0]["median_s"])
                say(f"[{k}/{total}] {case['name']} T={_fmt_T(n)}: {fmt_s(recs[0]['median_s'])} per call "
                    f"({time.perf_counter() - t0:.1f} s)")
    finally:
        if tmp is not None:
            tmp.cleanup()
    versions = {"python": sys.version.split()[0], "numpy": np.__version__}
    try:
        from . import __version__

        versions["pfcs"] = __version__
    except ImportError:
        pass
    meta = {
        "command": command, "date": time.strftime("%Y-%m-%d %H:%M:%S"), "wall_s": time.perf_counter() - started,
        "cpus": os.cpu_count(), "platform": platform.platform(), "machine": platform.machine(),
        "processor": _cpu_name(), "threads": threads, "repeats": repeats, "memory": memory,
        "max_seconds": max_seconds, "methods": [c["name"] for c in cases], "data": data_meta,
        "sizes": size or {"T": sizes}, "versions": versions,
        "loadavg_end": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
    return BenchResult(records, skipped, meta)


def _method_slope(records, name) -> float:
    s = fit_slope((r["T"], r["median_s"]) for r in records if r["name"] == name)
    return 1.0 if math.isnan(s) else min(s, 2.0)


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == "__main__":
    if sys.argv[1:] != ["--worker"]:
        sys.exit("python -m pfcs.bench is the worker of `pfcs bench` (--worker, a job on stdin); run `pfcs bench` "
                 "(or python -m pfcs bench)")
    sys.exit(worker_main())
