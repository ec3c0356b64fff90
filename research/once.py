"""Exactly-once / at-most-once one-stage DTW, Hungarian relabel, temporal downsampling and
gripper features (issues 6, 8).  Numba prototype; see NOTES.md section 6.

Kernel `_masked` (one DP for all three constraints):
  state (mask, frame s of template j); mask = set of classes whose segment is finished or
  in progress (always contains cls[j]); mode 0 ("free") uses one mask (0) = the old
  repeats-allowed one-stage DTW of dtw.py, identical results.
  D[k, s] = squared euclidean distance of demo sample k and template frame s.
  A_k[m, s] = D[k, s] + min( A_{k-1}[m, s]           (stay)
                             A_{k-1}[m, s-1]          (advance, s >= 1)
                             A_{k-1}[m, s-2]          (skip one, s >= 2)
                             E_{k-1}[m \\ cls[j]]      (entry, s == 0 only; needs cls[j] in m,
                                                       and, modes 1/2, cls[j] not in m\\cls[j] i.e.
                                                       the class not used before) )
  E_k[m] = min over templates j with cls[j] in m of A_k[m, last frame of j]
  E_{-1}[0] = 0, E_{-1}[m != 0] = inf.   Result: mode 0 E_{T-1}[0]; mode 1 min_m E_{T-1}[m];
  mode 2 E_{T-1}[all classes].
  Ties: first of (stay, advance, skip, entry) with strict '<' ; E over templates in
  ascending template order with strict '<'; mode 1 final mask ascending, strict '<'.
  Backtrack: per (k, m) the winning template and its start sample; previous mask = m minus
  the template's class (mode 0: 0).
"""
import sys, time, itertools
sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np
import numba as nb
from scipy.optimize import linear_sum_assignment
import common as C
import pfcs.io as io

CLOSED = 0.0499
INF = 1e300


@nb.njit(cache=True)
def _masked(X, Ycat, offs, lens, cls, mode, ncls):
    T, d = X.shape
    J = len(lens)
    S = Ycat.shape[0]
    NM = 1 if mode == 0 else (1 << ncls)
    A = np.full((NM, S), INF); Ast = np.zeros((NM, S), np.int64)
    E = np.full((T, NM), INF); Et = np.full((T, NM), -1, np.int64); Es = np.zeros((T, NM), np.int64)
    Eprev = np.full(NM, INF); Eprev[0] = 0.0
    D = np.empty(S)
    for k in range(T):
        for s in range(S):
            acc = 0.0
            for c in range(d):
                df = X[k, c] - Ycat[s, c]; acc += df * df
            D[s] = acc
        for j in range(J):
            o = offs[j]; L = lens[j]; bit = 1 << cls[j]
            for m in range(NM):
                if mode != 0 and (m & bit) == 0:
                    continue
                mp = 0 if mode == 0 else (m ^ bit)
                for f in range(L - 1, -1, -1):        # descending: in-place update
                    best = A[m, o + f]; bs = Ast[m, o + f]
                    if f >= 1 and A[m, o + f - 1] < best:
                        best = A[m, o + f - 1]; bs = Ast[m, o + f - 1]
                    if f >= 2 and A[m, o + f - 2] < best:
                        best = A[m, o + f - 2]; bs = Ast[m, o + f - 2]
                    if f == 0 and Eprev[mp] < best:
                        best = Eprev[mp]; bs = k
                    if best >= INF:
                        A[m, o + f] = INF
                    else:
                        A[m, o + f] = best + D[o + f]; Ast[m, o + f] = bs
        for j in range(J):
            e = offs[j] + lens[j] - 1; bit = 1 << cls[j]
            for m in range(NM):
                if mode != 0 and (m & bit) == 0:
                    continue
                if A[m, e] < E[k, m]:
                    E[k, m] = A[m, e]; Et[k, m] = j; Es[k, m] = Ast[m, e]
        for m in range(NM):
            Eprev[m] = E[k, m]
    return E, Et, Es


@nb.njit(cache=True)
def _full_dtw(X, Y):
    """Cost of aligning all of Y to all of X (X[0]~Y[0], X[-1]~Y[-1]), same step pattern."""
    T, d = X.shape; L = Y.shape[0]
    A = np.full(L, INF)
    for k in range(T):
        for f in range(L - 1, -1, -1):
            if k == 0:
                best = 0.0 if f == 0 else INF
            else:
                best = A[f]
                if f >= 1 and A[f - 1] < best: best = A[f - 1]
                if f >= 2 and A[f - 2] < best: best = A[f - 2]
            if best >= INF:
                A[f] = INF; continue
            acc = 0.0
            for c in range(d):
                df = X[k, c] - Y[f, c]; acc += df * df
            A[f] = best + acc
    return A[L - 1]


def segment(X, Ys, cls, mode, ncls=5):
    """X (T,d), Ys list of (t_j,d), cls class per template. -> [(class, start, stop)], cells."""
    X = np.ascontiguousarray(X, np.float64)
    lens = np.array([len(y) for y in Ys], np.int64)
    offs = np.concatenate([[0], np.cumsum(lens)[:-1]]).astype(np.int64)
    Ycat = np.ascontiguousarray(np.vstack(Ys), np.float64)
    cls = np.asarray(cls, np.int64)
    E, Et, Es = _masked(X, Ycat, offs, lens, cls, mode, ncls)
    T = len(X)
    full = 0
    for c in set(cls.tolist()): full |= 1 << c
    if mode == 0: m = 0
    elif mode == 2: m = full
    else: m = int(np.argmin(E[T - 1]))
    segs = []; k = T - 1
    while k >= 0:
        j, s = int(Et[k, m]), int(Es[k, m])
        if j < 0: raise RuntimeError("no alignment")
        segs.append((int(cls[j]), s, k + 1, j))
        if mode != 0: m ^= 1 << int(cls[j])
        k = s - 1
    cells = T * int(lens.sum()) * (1 if mode == 0 else (1 << (ncls - 1)))
    return segs[::-1], cells


def hungarian(X, Ys, cls, segs):
    """Relabel segments: cost(seg, class) = min over class templates of full DTW cost."""
    ncl = max(cls) + 1
    Cm = np.full((len(segs), ncl), INF)
    for i, (_, a, b, _) in enumerate(segs):
        Xa = np.ascontiguousarray(X[a:b])
        for j, y in enumerate(Ys):
            Cm[i, cls[j]] = min(Cm[i, cls[j]], _full_dtw(Xa, np.ascontiguousarray(y)))
    big = 1e12
    Cf = np.where(Cm >= INF, big, Cm)
    r, c = linear_sum_assignment(Cf)
    lab = [int(np.argmin(Cm[i])) for i in range(len(segs))]   # unassigned (nseg > 5): argmin
    for i, cc in zip(r, c): lab[i] = int(cc)
    cells = sum((b - a) for _, a, b, _ in segs) * sum(len(y) for y in Ys)
    return [(lab[i], a, b, j) for i, (_, a, b, j) in enumerate(segs)], cells


# ------------------------------------------------------------------ data and features
_cache = {}
def raw(name):
    if name not in _cache:
        p = io.load_fetch_h5(C.H5.format(name), "position")
        g = io.load_fetch_h5(C.H5.format(name), "gripper")[:, 0]
        _cache[name] = (p, g)
    return _cache[name]


def rms(v):
    v = v.reshape(len(v), -1)
    return float(np.sqrt(((v - v.mean(0)) ** 2).sum(1).mean()))


def features(fs, task, demos):
    """fs: '+'-separated channel names; every channel divided by its pooled spread (RMS
    around mean) over the given templates.  p position(3); g aperture; s closed state
    (1 if aperture <= 0.0499); w grasp width: aperture while closed, else the templates'
    closed-mean; spread of w = RMS of the closed template samples around that mean;
    l log aperture (clipped at 1e-4; lN: clipped at 10^-N); m grasp width as w but scaled by the MAD (median
    absolute deviation from the median) of the closed template samples instead of their RMS
    (closed samples include the closing/opening ramps, which inflate the RMS ~30x);
    open samples get the closed median"""
    P = [raw(d)[0] for d in demos]; G = [raw(d)[1] for d in demos]
    px, gx = raw(task)
    Gc = np.concatenate(G); closed = Gc <= CLOSED; mu_c = Gc[closed].mean()
    med_c = float(np.median(Gc[closed])); mad_c = float(np.median(np.abs(Gc[closed] - med_c)))
    def chan(name, p, g):
        if name == "p": return p
        if name == "g": return g[:, None]
        if name == "s": return (g <= CLOSED).astype(float)[:, None]
        if name == "w": return np.where(g <= CLOSED, g, mu_c)[:, None]
        if name == "m": return np.where(g <= CLOSED, g, med_c)[:, None]
        if name == "l": return np.log(np.maximum(g, 1e-4))[:, None]
        if name.startswith("l"): return np.log(np.maximum(g, 10.0 ** -int(name[1:])))[:, None]
        raise ValueError(name)
    Xc, Yc = [], [[] for _ in demos]
    for name in fs.split("+"):
        if name == "w":
            sc = rms(Gc[closed])
        elif name == "m":
            sc = mad_c
        else:
            sc = rms(np.concatenate([chan(name, p, g) for p, g in zip(P, G)]))
        Xc.append(chan(name, px, gx) / sc)
        for i, (p, g) in enumerate(zip(P, G)): Yc[i].append(chan(name, p, g) / sc)
    return np.hstack(Xc), [np.hstack(y) for y in Yc]


def block(A, s):
    if s == 1: return A
    n = -(-len(A) // s)
    return np.stack([A[i * s:(i + 1) * s].mean(0) for i in range(n)])


def stride_rule(demos):
    return max(1, min(len(raw(d)[0]) for d in demos) // 64)


def run_one(task, demos, cls, fs, algo, s):
    """algo: free | atmost | once | hung. s int or 'rule'. -> (labels (T,), cells, segs)"""
    X, Ys = features(fs, task, demos)
    T = len(X)
    if s == "rule": s = stride_rule(demos)
    elif s == "r100": s = max(1, min(len(raw(d)[0]) for d in demos) // 100)
    Xd = block(X, s); Yd = [block(y, s) for y in Ys]
    mode = dict(free=0, atmost=1, once=2, hung=0)[algo]
    segs, cells = segment(Xd, Yd, cls, mode)
    if algo == "hung":
        segs, c2 = hungarian(Xd, Yd, list(cls), segs); cells += c2
    Z = np.full(T, -1, np.int64)
    out = []
    for c, a, b, j in segs:
        Z[a * s:min(b * s, T)] = c; out.append((c, a * s, min(b * s, T)))
    return Z, cells, out


def choice_demos(ch):
    if ch is None:
        demos = [d for c in C.CLASSES for d in C.DEMOS[c]]
        cls = [ci for ci, c in enumerate(C.CLASSES) for _ in C.DEMOS[c]]
    else:
        demos = [C.DEMOS[c][ch[ci]] for ci, c in enumerate(C.CLASSES)]
        cls = list(range(5))
    return demos, cls


def _work(args):
    ch, fs, algo, s = args
    demos, cls = choice_demos(ch)
    Z, cells, _ = run_one(C.TASK, demos, cls, fs, algo, s)
    return ch, C.overall(Z), C.per_class(Z), cells


def study(fs, algo, s, subset, procs=2):
    from multiprocessing import Pool
    choices = {"all": C.CHOICES, "tune": C.TUNE, "held": C.HELD}[subset]
    jobs = [(ch, fs, algo, s) for ch in choices] + [(None, fs, algo, s)]
    t0 = time.time()
    with Pool(procs) as pool:
        res = pool.map(_work, jobs, chunksize=4)
    dt = time.time() - t0
    accs = {r[0]: r[1] for r in res}; pcs = {r[0]: r[2] for r in res}
    cells = np.mean([r[3] for r in res if r[0] is not None])
    keys = [k for k in accs if k is not None]
    a = 100 * np.array([accs[k] for k in keys]); pc = 100 * np.mean([pcs[k] for k in keys], 0)
    line = (f"{algo:<6} {fs:<8} s={str(s):<4} {subset}: mean {a.mean():6.2f} min {a.min():6.2f} "
            f"max {a.max():6.2f} | all-demos {100*accs[None]:6.2f} | per-class "
            + " ".join(f"{v:5.1f}" for v in pc) + f" | cells {cells/1e6:7.2f}M | {dt:.0f}s")
    if subset == "all":
        sm = C.summarize(accs)
        line += "\n    " + " | ".join(f"{k} {sm[k][0]:6.2f} {sm[k][1]:6.2f} {sm[k][2]:6.2f}" for k in ("all", "tune", "held"))
    return line


if __name__ == "__main__":
    # python research/once.py FEATS ALGO STRIDE SUBSET    (lists comma-separated -> grid)
    fss, algos, ss, subset = sys.argv[1:5]
    # warm up the JIT in the parent before forking
    segment(np.zeros((5, 2)), [np.zeros((2, 2))], [0], 1, 1); _full_dtw(np.zeros((3, 2)), np.zeros((2, 2)))
    for fs in fss.split(","):
        for algo in algos.split(","):
            for s in ss.split(","):
                s = s if s in ("rule", "r100") else int(s)
                print(study(fs, algo, s, subset), flush=True)
