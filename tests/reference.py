"""Plain, loop-level reference implementation of SPEC.md (shared/SPEC.md).

Everything here is written for obviousness, not speed: explicit Python loops over offsets,
template samples and rows, mirroring the formulas of SPEC.md line by line. The tests keep
``T`` small so this stays fast enough. ``ref_terms_abs_fast`` is the one vectorised helper
(for the large fft-vs-direct case); it is checked against the loop version in
``test_reference.py``.

All indices are 0-based, all arithmetic is float64.

Tolerance model used by the parity tests (see ``ref_tolerance``)::

    |pfcs_n - ref_n| <= 1e-9 * terms_abs_n + 1e-12 * scale

* ``terms_abs_n`` (``ref_terms_abs``): per offset, the sum of the absolute values of the
  scalar terms of the similarity sum -- ``sum_m sum_j |y_mj * x_(m+n)j|`` for CCS,
  ``sum_m ||y_m - x_(m+n)||^2`` for SSE, ``sum_m sum_j |a^_mj * b^_(m+n)j|`` (unit tangents)
  for COS. This bounds the rounding error of any direct summation.
* ``scale`` (``ref_scale``): one number per (demo, template, metric), bounding the rounding
  error of an FFT correlation, which spreads ``eps * ||f|| * ||g||`` over all offsets:
  CCS ``||Y||_F * ||X||_F``; SSE ``||Y - c||_F^2 + ||X - c||_F^2`` with ``c`` the demo's
  per-dimension mean (SSE is shift invariant, so a careful implementation centres first);
  COS ``||A^||_F * ||B^||_F`` over the unit tangents (``sqrt`` of the counts of non-zero
  tangents). It is global over the whole demo, not per window, because that is where an
  FFT's error comes from.
"""

from __future__ import annotations

import math

import numpy as np

METRICS = ("ccs", "sse", "cos")

#: relative coefficient on the per-offset sum of |terms|
REL_TOL = 1e-9
#: coefficient on the global FFT scale
SCALE_TOL = 1e-12
#: a decision (argmax) is only compared when its margin exceeds this many value tolerances
MARGIN_FACTOR = 100.0


# --------------------------------------------------------------------------------------
# inputs
# --------------------------------------------------------------------------------------
def as_2d(a) -> np.ndarray:
    """float64 copy of ``a`` as ``T x d`` (a 1-D input is one dimension)."""
    a = np.array(a, dtype=np.float64, copy=True)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise ValueError("expected a 1-D or 2-D array")
    return a


def _check(X, Y, metric):
    if metric not in METRICS:
        raise ValueError(f"unknown metric {metric!r}")
    X = as_2d(X)
    Y = as_2d(Y)
    T, d = X.shape
    t, dy = Y.shape
    if dy != d:
        raise ValueError("dimension mismatch")
    if not 1 <= t <= T:
        raise ValueError("need 1 <= t <= T")
    if metric == "cos" and t < 2:
        raise ValueError("cos needs t >= 2")
    return X, Y, T, t, d


def tangents(Z: np.ndarray) -> np.ndarray:
    """``z_(m+1) - z_m`` for every consecutive pair (``(len - 1) x d``)."""
    out = np.zeros((Z.shape[0] - 1, Z.shape[1]))
    for m in range(Z.shape[0] - 1):
        out[m] = Z[m + 1] - Z[m]
    return out


def unit_rows(A: np.ndarray) -> np.ndarray:
    """Each row divided by its Euclidean norm; rows of zero norm stay zero."""
    out = np.zeros_like(A)
    for m in range(A.shape[0]):
        nrm = math.sqrt(sum(float(v) * float(v) for v in A[m]))
        if nrm != 0.0:
            out[m] = A[m] / nrm
    return out


# --------------------------------------------------------------------------------------
# similarity correlation curve
# --------------------------------------------------------------------------------------
def sim_term(metric: str, y: np.ndarray, x: np.ndarray) -> float:
    """One SIM(y_m, x_(m+n)) term. For ``cos``, ``y`` and ``x`` are the two tangents."""
    if metric == "ccs":
        return float(sum(float(y[j]) * float(x[j]) for j in range(len(y))))
    if metric == "sse":
        return -float(sum((float(y[j]) - float(x[j])) ** 2 for j in range(len(y))))
    if metric == "cos":
        na = math.sqrt(sum(float(v) * float(v) for v in y))
        nb = math.sqrt(sum(float(v) * float(v) for v in x))
        if na == 0.0 or nb == 0.0:
            return 0.0
        return float(sum(float(y[j]) * float(x[j]) for j in range(len(y)))) / (na * nb)
    raise ValueError(metric)


def ref_similarity(X, Y, metric: str = "cos") -> np.ndarray:
    """Curve ``s`` of length ``T - t + 1``: ``s_n = sum_m SIM(y_m, x_(m+n))``."""
    X, Y, T, t, d = _check(X, Y, metric)
    s = np.zeros(T - t + 1)
    if metric == "cos":
        A = tangents(Y)  # a_m = y_(m+1) - y_m, m = 0 .. t-2
        B = tangents(X)  # b_k = x_(k+1) - x_k, k = 0 .. T-2
        for n in range(T - t + 1):
            acc = 0.0
            for m in range(t - 1):
                acc += sim_term("cos", A[m], B[m + n])
            s[n] = acc
    else:
        for n in range(T - t + 1):
            acc = 0.0
            for m in range(t):
                acc += sim_term(metric, Y[m], X[m + n])
            s[n] = acc
    return s


def ref_terms_abs(X, Y, metric: str = "cos") -> np.ndarray:
    """Per offset, the sum of |scalar terms| of the similarity sum (tolerance scale)."""
    X, Y, T, t, d = _check(X, Y, metric)
    out = np.zeros(T - t + 1)
    if metric == "cos":
        A = unit_rows(tangents(Y))
        B = unit_rows(tangents(X))
        for n in range(T - t + 1):
            out[n] = sum(abs(A[m, j] * B[m + n, j]) for m in range(t - 1) for j in range(d))
    elif metric == "ccs":
        for n in range(T - t + 1):
            out[n] = sum(abs(Y[m, j] * X[m + n, j]) for m in range(t) for j in range(d))
    else:
        for n in range(T - t + 1):
            out[n] = sum((Y[m, j] - X[m + n, j]) ** 2 for m in range(t) for j in range(d))
    return out


def ref_terms_abs_fast(X, Y, metric: str = "cos") -> np.ndarray:
    """Vectorised ``ref_terms_abs`` (loop over template rows only), for large inputs."""
    X, Y, T, t, d = _check(X, Y, metric)
    if metric == "cos":
        A = np.abs(_unit_rows_fast(np.diff(Y, axis=0)))
        B = np.abs(_unit_rows_fast(np.diff(X, axis=0)))
        L = t - 1
    elif metric == "ccs":
        A, B, L = np.abs(Y), np.abs(X), t
    else:
        A, B, L = Y, X, t
    n_off = T - t + 1
    out = np.zeros(n_off)
    for m in range(L):
        if metric == "sse":
            out += ((B[m : m + n_off] - A[m]) ** 2).sum(axis=1)
        else:
            out += B[m : m + n_off] @ A[m]
    return out


def _unit_rows_fast(A):
    nrm = np.sqrt((A * A).sum(axis=1))
    out = np.zeros_like(A)
    nz = nrm != 0
    out[nz] = A[nz] / nrm[nz, None]
    return out


def ref_scale(X, Y, metric: str = "cos") -> float:
    """Global FFT rounding scale for one template (see the module docstring)."""
    X, Y, T, t, d = _check(X, Y, metric)
    if metric == "ccs":
        return float(np.sqrt((Y**2).sum()) * np.sqrt((X**2).sum()))
    if metric == "sse":
        c = X.mean(axis=0)
        return float(((Y - c) ** 2).sum() + ((X - c) ** 2).sum())
    A = _unit_rows_fast(np.diff(Y, axis=0))
    B = _unit_rows_fast(np.diff(X, axis=0))
    return float(np.sqrt((A**2).sum()) * np.sqrt((B**2).sum()))


def ref_tolerance(X, Y, metric: str = "cos", terms_abs=None) -> np.ndarray:
    """Per-offset absolute tolerance: ``1e-9 * terms_abs + 1e-12 * scale``."""
    if terms_abs is None:
        terms_abs = ref_terms_abs(X, Y, metric)
    return REL_TOL * np.asarray(terms_abs) + SCALE_TOL * ref_scale(X, Y, metric)


# --------------------------------------------------------------------------------------
# score matrix Q
# --------------------------------------------------------------------------------------
def ref_scores_from_curves(curves, T: int) -> np.ndarray:
    """``Q[k, i] = max { s_n : n <= k <= n + t_i - 1 }`` with ``t_i = T - len(s_i) + 1``."""
    M = len(curves)
    Q = np.full((T, M), -np.inf)
    for i, s in enumerate(curves):
        s = np.asarray(s, dtype=np.float64)
        t = T - len(s) + 1
        for k in range(T):
            best = -np.inf
            for n in range(len(s)):
                if n <= k <= n + t - 1 and s[n] > best:
                    best = s[n]
            Q[k, i] = best
    return Q


def ref_scores_fast_from_curves(curves, T: int) -> np.ndarray:
    """Vectorised ``ref_scores_from_curves`` (padded sliding-window max), for large T."""
    from numpy.lib.stride_tricks import sliding_window_view

    Q = np.empty((T, len(curves)))
    for i, s in enumerate(curves):
        s = np.asarray(s, dtype=np.float64)
        t = T - len(s) + 1
        pad = np.full(t - 1, -np.inf)
        padded = np.concatenate([pad, s, pad])  # window k of length t holds s[k-t+1 .. k]
        Q[:, i] = sliding_window_view(padded, t).max(axis=1)
    return Q


def ref_scores(X, Ys, metric: str = "cos") -> np.ndarray:
    """The ``T x M`` score matrix of SPEC.md."""
    X = as_2d(X)
    return ref_scores_from_curves([ref_similarity(X, Y, metric) for Y in Ys], X.shape[0])


# --------------------------------------------------------------------------------------
# assignment
# --------------------------------------------------------------------------------------
def ref_fill(Q) -> np.ndarray:
    """``Z_k = argmax_i Q[k, i]``, ties to the lowest ``i``."""
    Q = np.asarray(Q, dtype=np.float64)
    T, M = Q.shape
    Z = np.zeros(T, dtype=np.int64)
    for k in range(T):
        best_i, best_v = 0, Q[k, 0]
        for i in range(1, M):
            if Q[k, i] > best_v:  # strictly greater: ties stay with the lower index
                best_i, best_v = i, Q[k, i]
        Z[k] = best_i
    return Z


def _first_argmax(values) -> int:
    best_i, best_v = 0, values[0]
    for i in range(1, len(values)):
        if values[i] > best_v:
            best_i, best_v = i, values[i]
    return best_i


def ref_gaps(Q, lengths) -> np.ndarray:
    """SPEC.md's Algorithm 1 (gaps mode), on a copy of ``Q``."""
    Q = np.array(Q, dtype=np.float64, copy=True)
    T, M = Q.shape
    Z = np.full(T, -1, dtype=np.int64)
    while Q.max() > -np.inf:
        col_max = [Q[:, c].max() for c in range(M)]
        i = _first_argmax(col_max)  # first column holding the global maximum
        j = _first_argmax(Q[:, i])  # first row holding that column's maximum
        k = 0
        while j + k < T and k < lengths[i] and Z[j + k] == -1:
            k += 1
        Z[j : j + k] = i
        Q[:, i] = -np.inf
        Q[j : j + k, :] = -np.inf
    return Z


# --------------------------------------------------------------------------------------
# decision margins (how far each argmax decision is from flipping)
# --------------------------------------------------------------------------------------
def ref_margin_fill(Q, templates=None) -> np.ndarray:
    """Per row, best value minus the best value of any other column (``inf`` if none).

    The column of an identical template is not a rival: identical templates give identical
    columns, and that tie is broken deterministically (lowest index), so it is not a
    rounding ambiguity. With ``templates`` given, "identical" means the templates are
    equal; without, that the columns are equal bit for bit. A column that equals the
    winner only by coincidence (e.g. one window, exact integer sums) is a rival with
    margin 0, decided by rounding.
    """
    Q = np.asarray(Q, dtype=np.float64)
    T, M = Q.shape
    Z = ref_fill(Q)
    if templates is None:
        duplicate = [[np.array_equal(Q[:, a], Q[:, b]) for b in range(M)] for a in range(M)]
    else:
        ys = [np.asarray(y, dtype=np.float64) for y in templates]
        duplicate = [[ys[a].shape == ys[b].shape and np.array_equal(ys[a], ys[b]) for b in range(M)] for a in range(M)]
    out = np.full(T, np.inf)
    for k in range(T):
        b = Z[k]
        for c in range(M):
            if c == b or duplicate[c][b]:
                continue
            out[k] = min(out[k], Q[k, b] - Q[k, c])
    return out


def ref_margin_gaps(Q, lengths, curves, templates=None) -> np.ndarray:
    """Margins of every decision Algorithm 1 takes (two per iteration: column, row).

    Column decision: global maximum minus the largest column maximum of any other live
    column (exact duplicates of the chosen column excluded, see ``ref_margin_fill``).

    Row decision: the chosen row ``j`` is the first unblocked row of the best window among
    the windows that still cover an unblocked row. The margin is the best value minus the
    best value of any such window whose first unblocked row differs from ``j`` (a rival
    window that starts at the same unblocked row leads to the same ``j``).
    """
    Q = np.array(Q, dtype=np.float64, copy=True)
    T, M = Q.shape
    # Duplicates are judged on the templates where given, else on the original columns:
    # columns that merely coincide once rows are retired come from different templates and
    # may round differently.
    if templates is None:
        duplicate = [[np.array_equal(Q[:, a], Q[:, b]) for b in range(M)] for a in range(M)]
    else:
        ys = [np.asarray(y, dtype=np.float64) for y in templates]
        duplicate = [[ys[a].shape == ys[b].shape and np.array_equal(ys[a], ys[b]) for b in range(M)] for a in range(M)]
    Z = np.full(T, -1, dtype=np.int64)
    margins = []
    while Q.max() > -np.inf:
        col_max = [Q[:, c].max() for c in range(M)]
        i = _first_argmax(col_max)
        g = col_max[i]
        m_col = np.inf
        for c in range(M):
            if c == i or col_max[c] == -np.inf or duplicate[c][i]:
                continue
            m_col = min(m_col, g - col_max[c])
        margins.append(m_col)

        j = _first_argmax(Q[:, i])
        s = np.asarray(curves[i], dtype=np.float64)
        t = lengths[i]
        m_row = np.inf
        for w in range(len(s)):
            first_free = None
            for r in range(w, w + t):
                if Z[r] == -1:
                    first_free = r
                    break
            if first_free is None or first_free == j:
                continue
            m_row = min(m_row, Q[j, i] - s[w])
        margins.append(m_row)

        k = 0
        while j + k < T and k < lengths[i] and Z[j + k] == -1:
            k += 1
        Z[j : j + k] = i
        Q[:, i] = -np.inf
        Q[j : j + k, :] = -np.inf
    return np.asarray(margins)


# --------------------------------------------------------------------------------------
# segments
# --------------------------------------------------------------------------------------
def ref_runs(Z):
    """Maximal runs ``(label, start, stop)`` of ``Z``, ``stop`` exclusive."""
    runs = []
    start = 0
    for k in range(1, len(Z) + 1):
        if k == len(Z) or Z[k] != Z[start]:
            runs.append((int(Z[start]), start, k))
            start = k
    return runs


# ----------------------------------------------------------------------------- warping
# metric="warp": the demonstration as a chain of whole, time-warped templates. The reference
# is written at the level of *segments* (the engine works frame by frame in one pass), so
# the two are independent formulations of the same optimum.


def ref_align_cost(x: np.ndarray, y: np.ndarray, max_advance: float = 2) -> float:
    """Least sum of squared distances of a warping path from (0, 0) to (len(x)-1, len(y)-1)
    that per demonstration sample stays on a template frame or advances by at most
    ``max_advance`` frames (2: stays, steps one, or skips one)."""
    T, t = len(x), len(y)
    D = np.full((T, t), math.inf)
    for k in range(T):
        for m in range(t):
            d = float(np.sum((x[k] - y[m]) ** 2))
            if k == 0:
                D[k, m] = d if m == 0 else math.inf
                continue
            lo = 0 if max_advance == math.inf else max(0, m - int(max_advance))
            D[k, m] = min(D[k - 1, lo:m + 1]) + d
    return float(D[T - 1, t - 1])


def _ref_align_table(X, templates, max_advance: float = 2) -> dict:
    """Every segment's cost: ``(a, b, j)`` -> :func:`ref_align_cost` of template j on X[a:b]."""
    T = len(X)
    return {
        (a, b, j): ref_align_cost(X[a:b], as_2d(y), max_advance)
        for a in range(T)
        for b in range(a + 1, T + 1)
        for j, y in enumerate(templates)
    }


def ref_warp_cost(X, templates, classes, occurrence: str = "once", max_advance: float = 2) -> float:
    """The least total cost of a chain of whole templates covering ``X`` (each class exactly
    once for ``"once"``, at most once for ``"subset"``, any number of times for
    ``"repeat"``): a dynamic programme over (end sample, classes used) with every segment's
    cost from :func:`ref_align_cost` (with ``max_advance``)."""
    X = as_2d(X)
    T = len(X)
    n_classes = max(classes) + 1
    align = _ref_align_table(X, templates, max_advance)
    if occurrence == "subset":
        best = _ref_subsets(T, align, classes)
        return min((c for (end, used), c in best.items() if end == T and used), default=math.inf)
    full = (1 << n_classes) - 1 if occurrence == "once" else 0
    best = {(0, 0): 0.0}
    for b in range(1, T + 1):
        for a in range(b):
            for (end, used), c in list(best.items()):
                if end != a:
                    continue
                for j, cls in enumerate(classes):
                    if occurrence == "once" and used & (1 << cls):
                        continue
                    nxt = used | (1 << cls) if occurrence == "once" else 0
                    key = (b, nxt)
                    best[key] = min(best.get(key, math.inf), c + align[a, b, j])
    return best.get((T, full), math.inf)


def _ref_subsets(T, align, classes) -> dict:
    """(end sample, classes used) -> least cost, each class at most once."""
    best = {(0, 0): 0.0}
    for b in range(1, T + 1):
        for (end, used), c in list(best.items()):
            if end >= b:
                continue
            for j, cls in enumerate(classes):
                if used & (1 << cls):
                    continue
                key = (b, used | (1 << cls))
                best[key] = min(best.get(key, math.inf), c + align[end, b, j])
    return best


def ref_warp_order_cost(X, templates, classes, order, occurrence: str = "once") -> float:
    """The least total cost of a chain of whole templates covering ``X`` whose classes follow
    ``order``: every class of it in turn (``"once"``), or any subsequence of it, at least one
    class (``"subset"``). A dynamic programme over (end sample, position in the order) with
    every segment's cost from :func:`ref_align_cost`."""
    X = as_2d(X)
    T = len(X)
    align = _ref_align_table(X, templates)
    n = len(order)
    # best[b][p]: least cost of a chain over X[:b] whose last class is order[p - 1] (p = 0:
    # the empty chain, b = 0 only).
    best = [[math.inf] * (n + 1) for _ in range(T + 1)]
    best[0][0] = 0.0
    for b in range(1, T + 1):
        for p in range(1, n + 1):
            earlier = [p - 1] if occurrence == "once" else range(p)
            for a in range(b):
                for q in earlier:
                    if math.isinf(best[a][q]):
                        continue
                    for j, cls in enumerate(classes):
                        if cls == order[p - 1]:
                            best[b][p] = min(best[b][p], best[a][q] + align[a, b, j])
    if occurrence == "once":
        return best[T][n]
    return min(best[T][1:], default=math.inf)


def ref_block_mean(X, s: int) -> np.ndarray:
    """Means of consecutive blocks of ``s`` rows, the last block possibly shorter."""
    X = as_2d(X)
    return np.array([X[i : i + s].mean(axis=0) for i in range(0, len(X), s)])
