"""Prototype (issue 6 research phase): segmentation by one-stage (connected-word) DTW.

The demonstration is explained as a concatenation of time-warped sub-task
demonstrations (Ney's one-pass dynamic programming for connected word recognition):

* every sample of the demonstration pays exactly one local squared distance, so short
  and long templates compete fairly without any length normalisation;
* inside a template the alignment may stay on a template frame (the demonstration is
  slower, without bound), advance one frame, or skip one (up to 2x faster);
* after the last frame of any template the next sample may start any template, so a
  sub-task can occur any number of times and every sample is labelled;
* several demonstrations per sub-task are all offered; the best one explains each
  segment;
* channels (e.g. position and gripper) are each divided by their pooled RMS spread
  in the templates: one scale per channel, computed from the data, so a channel in
  other units (x1000) gives the same result.

No window, threshold or class count is chosen. Each segment carries a confidence: the
relative margin between the best class and the best *other* class explaining the same
samples, ``1 - cost_best / cost_second`` (0 = a tie, 1 = no doubt).

Research results and the evaluation protocol: ``research/NOTES.md``. This is pure
NumPy (O(T * sum t_i) time, O(sum t_i) memory); the Rust core would host the DP.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

__all__ = ["segment_robust", "RobustSegmentation", "RobustSegment", "one_stage"]

ArrayOrChannels = Union[np.ndarray, Mapping[str, np.ndarray]]
_INF = np.inf


class RobustSegment(NamedTuple):
    label: int
    name: str
    start: int
    stop: int  # exclusive
    cost: float  # alignment cost of the chosen class on this segment (spread units)
    confidence: float  # 1 - cost_best / cost_second_best class, in [0, 1]
    template: int  # index of the winning demonstration within its class


@dataclass(frozen=True)
class RobustSegmentation:
    labels: np.ndarray
    names: Tuple[str, ...]
    segments: Tuple[RobustSegment, ...]
    cost: float
    scales: Dict[str, float]

    def __repr__(self) -> str:
        runs = ", ".join(f"{s.name}[{s.start}:{s.stop}] c={s.confidence:.2f}" for s in self.segments)
        return f"RobustSegmentation({runs})"


def one_stage(X: np.ndarray, templates: Sequence[np.ndarray]) -> Tuple[List[Tuple[int, int, int]], float]:
    """Best concatenation of time-warped templates explaining X.

    Returns ``([(template, start, stop), ...], total cost)`` with stops exclusive and
    the runs covering ``0 .. len(X)``.
    """
    X = np.ascontiguousarray(X, dtype=np.float64)
    T = len(X)
    lens = np.array([len(y) for y in templates], dtype=np.int64)
    if T == 0 or len(templates) == 0 or np.any(lens < 1):
        raise ValueError("one_stage needs a non-empty demonstration and non-empty templates")
    Y = np.ascontiguousarray(np.vstack(templates), dtype=np.float64)
    S = len(Y)
    first = np.concatenate([[0], np.cumsum(lens)[:-1]])
    last = first + lens - 1
    tpl_of = np.repeat(np.arange(len(templates)), lens)
    m = np.arange(S) - first[tpl_of]  # frame index inside its template
    ok1 = m >= 1
    ok2 = m >= 2
    yy = (Y ** 2).sum(1)

    def local(k: int) -> np.ndarray:
        return np.maximum(yy + X[k] @ X[k] - 2.0 * (Y @ X[k]), 0.0)

    A = np.full(S, _INF)
    A[first] = local(0)[first]
    st = np.zeros(S, dtype=np.int64)
    end_tpl = np.empty(T, dtype=np.int64)
    end_start = np.empty(T, dtype=np.int64)
    end_cost = np.empty(T)

    def record(k: int) -> None:
        e = A[last]
        j = int(np.argmin(e))
        end_tpl[k], end_start[k], end_cost[k] = j, st[last[j]], e[j]

    record(0)
    for k in range(1, T):
        c1 = np.full(S, _INF)
        c1[1:] = np.where(ok1[1:], A[:-1], _INF)
        c2 = np.full(S, _INF)
        c2[2:] = np.where(ok2[2:], A[:-2], _INF)
        s1 = np.empty_like(st)
        s1[1:] = st[:-1]
        s1[0] = 0
        s2 = np.empty_like(st)
        s2[2:] = st[:-2]
        s2[:2] = 0
        best, bst = A, st
        take = c1 < best
        best, bst = np.where(take, c1, best), np.where(take, s1, bst)
        take = c2 < best
        best, bst = np.where(take, c2, best), np.where(take, s2, bst)
        enter = end_cost[k - 1]
        take = best[first] > enter  # strictly better to start afresh
        fb = best[first].copy()
        fs = bst[first].copy()
        fb[take] = enter
        fs[take] = k
        best = best.copy()
        bst = bst.copy()
        best[first] = fb
        bst[first] = fs
        A = best + local(k)
        st = bst
        record(k)
    runs = []
    k = T - 1
    while k >= 0:
        j, s = int(end_tpl[k]), int(end_start[k])
        runs.append((j, s, k + 1))
        k = s - 1
    return runs[::-1], float(end_cost[T - 1])


def _as_channels(a: ArrayOrChannels, what: str) -> Dict[str, np.ndarray]:
    if isinstance(a, Mapping):
        out = {}
        for k, v in a.items():
            v = np.asarray(v, dtype=np.float64)
            out[str(k)] = v[:, None] if v.ndim == 1 else v
        return out
    v = np.asarray(a, dtype=np.float64)
    if v.ndim not in (1, 2):
        raise ValueError(f"{what}: expected shape (T,) or (T, d), got {v.shape}")
    return {"x": v[:, None] if v.ndim == 1 else v}


def _stack(ch: Dict[str, np.ndarray], order: Sequence[str], what: str) -> np.ndarray:
    missing = [c for c in order if c not in ch]
    if missing:
        raise ValueError(f"{what} lacks channel(s) {missing}; it has {sorted(ch)}")
    lens = {len(ch[c]) for c in order}
    if len(lens) != 1:
        raise ValueError(f"{what}: channels have different lengths {sorted(lens)}; align them first")
    out = np.hstack([ch[c] for c in order])
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{what} contains NaN or inf")
    return out


def segment_robust(
    demo: ArrayOrChannels,
    subtasks_by_class: Mapping[str, Union[ArrayOrChannels, Sequence[ArrayOrChannels]]],
    *,
    features: str = "position",
) -> RobustSegmentation:
    """Segment `demo` into sub-tasks with one-stage DTW over all their demonstrations.

    Parameters
    ----------
    demo : array (T, d) or mapping channel -> array (T, d_c)
        The full demonstration (one clock for all channels).
    subtasks_by_class : mapping name -> array, mapping of channels, or a list of them
        Every demonstration of every sub-task; all are used.
    features : {"position", "velocity"}
        ``"position"`` aligns the channels as given; ``"velocity"`` aligns their sample
        differences (translation-free: for data whose templates were recorded elsewhere
        than where the sub-task occurs, e.g. handwriting).
    """
    if features not in ("position", "velocity"):
        raise ValueError(f"features must be 'position' or 'velocity', got {features!r}")
    names = tuple(str(n) for n in subtasks_by_class)
    if not names:
        raise ValueError("give at least one sub-task")
    dch = _as_channels(demo, "the demonstration")
    order = list(dch)
    X = _stack(dch, order, "the demonstration")
    Ys: List[np.ndarray] = []
    cls: List[int] = []
    idx: List[int] = []
    for ci, n in enumerate(names):
        v = subtasks_by_class[n]
        items = list(v) if isinstance(v, (list, tuple)) else [v]
        if not items:
            raise ValueError(f"sub-task {n!r} has no demonstration")
        for ii, y in enumerate(items):
            Ys.append(_stack(_as_channels(y, f"sub-task {n!r}"), order, f"sub-task {n!r} #{ii}"))
            if Ys[-1].shape[1] != X.shape[1]:
                raise ValueError(f"sub-task {n!r} #{ii} has {Ys[-1].shape[1]} columns, the demonstration {X.shape[1]}")
            cls.append(ci)
            idx.append(ii)
    if features == "velocity":
        X = np.diff(X, axis=0, prepend=X[:1])
        Ys = [np.diff(y, axis=0, prepend=y[:1]) for y in Ys]
    # one scale per channel: pooled RMS spread around the mean over the templates
    scales: Dict[str, float] = {}
    o = 0
    X = X.copy()
    Ys = [y.copy() for y in Ys]
    for c in order:
        w = dch[c].shape[1]
        P = np.vstack([y[:, o:o + w] for y in Ys])
        s = float(np.sqrt(((P - P.mean(0)) ** 2).sum(1).mean()))
        if not s > 0:
            s = 1.0
        scales[c] = s
        X[:, o:o + w] /= s
        for y in Ys:
            y[:, o:o + w] /= s
        o += w
    runs, total = one_stage(X, Ys)
    labels = np.empty(len(X), dtype=np.int64)
    segs = []
    cls_a = np.array(cls)
    for j, a, b in runs:
        labels[a:b] = cls[j]
    # merge consecutive runs of the same class, then score the alternatives per segment
    merged: List[List[int]] = []
    for j, a, b in runs:
        if merged and cls[merged[-1][0]] == cls[j]:
            merged[-1][2] = b
        else:
            merged.append([j, a, b])
    for j, a, b in merged:
        costs = []
        for ci in range(len(names)):
            sel = [Ys[q] for q in np.flatnonzero(cls_a == ci)]
            costs.append(one_stage(X[a:b], sel)[1])
        costs = np.array(costs)
        c = cls[j]
        other = np.min(np.delete(costs, c)) if len(names) > 1 else np.inf
        conf = 1.0 - costs[c] / other if np.isfinite(other) and other > 0 else 1.0
        segs.append(RobustSegment(c, names[c], a, b, float(costs[c]), float(np.clip(conf, 0.0, 1.0)), idx[j]))
    return RobustSegmentation(labels, names, tuple(segs), total, scales)
