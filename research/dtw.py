"""One-stage (connected-word) DTW: the demonstration is explained as a concatenation of
time-warped sub-task demonstrations (Ney 1984 one-pass algorithm).

Every demonstration sample pays exactly one local distance, so templates of different
lengths and classes compete fairly (no length normalisation needed). Within a template the
path may stay on a template frame (demonstration slower), advance one, or skip one
(demonstration up to 2x faster). After any template's last frame the next sample may enter
the first frame of any template (repeats allowed). Backtracking keeps only, per sample,
the best template ending there and where it started (O(sum t) memory).
"""
import numpy as np
import numba as nb


@nb.njit(cache=True)
def _onestage(X, Ycat, offs, lens):
    T, d = X.shape
    J = len(lens)
    S = Ycat.shape[0]
    INF = 1e300
    A = np.full(S, INF); Ast = np.zeros(S, np.int64)
    B = np.full(S, INF); Bst = np.zeros(S, np.int64)
    end_cost = np.full(T, INF); end_tpl = np.full(T, -1, np.int64); end_start = np.zeros(T, np.int64)
    # k = 0
    for j in range(J):
        o = offs[j]
        acc = 0.0
        for c in range(d):
            df = X[0, c] - Ycat[o, c]; acc += df * df
        A[o] = acc; Ast[o] = 0
    for k in range(T):
        if k > 0:
            prev_end = end_cost[k - 1]
            for j in range(J):
                o = offs[j]; L = lens[j]
                for m in range(L):
                    best = A[o + m]; bs = Ast[o + m]          # stay
                    if m >= 1 and A[o + m - 1] < best:
                        best = A[o + m - 1]; bs = Ast[o + m - 1]
                    if m >= 2 and A[o + m - 2] < best:
                        best = A[o + m - 2]; bs = Ast[o + m - 2]
                    if m == 0 and prev_end < best:
                        best = prev_end; bs = k
                    if best >= INF:
                        B[o + m] = INF; continue
                    acc = 0.0
                    for c in range(d):
                        df = X[k, c] - Ycat[o + m, c]; acc += df * df
                    B[o + m] = best + acc; Bst[o + m] = bs
            for s in range(S):
                A[s] = B[s]; Ast[s] = Bst[s]
        for j in range(J):
            e = offs[j] + lens[j] - 1
            if A[e] < end_cost[k]:
                end_cost[k] = A[e]; end_tpl[k] = j; end_start[k] = Ast[e]
    return end_cost, end_tpl, end_start


def onestage(X, templates):
    """X (T, d); templates list of (t_j, d). Returns (segments [(j, start, stop)], cost)."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    lens = np.array([len(y) for y in templates], np.int64)
    offs = np.concatenate([[0], np.cumsum(lens)[:-1]]).astype(np.int64)
    Ycat = np.ascontiguousarray(np.vstack(templates), dtype=np.float64)
    ec, et, es = _onestage(X, Ycat, offs, lens)
    segs = []
    k = len(X) - 1
    while k >= 0:
        j, s = int(et[k]), int(es[k])
        if j < 0:
            raise RuntimeError("no alignment")
        segs.append((j, s, k + 1))
        k = s - 1
    return segs[::-1], float(ec[-1])


def labels_from(segs, T, cls_of):
    Z = np.full(T, -1, np.int64)
    for j, a, b in segs:
        Z[a:b] = cls_of[j]
    return Z
