"""Segmenting a demonstration: argument coercion, the call into the core, the result type."""

from __future__ import annotations

import functools
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Optional, Union

import numpy as np

from . import _memory, _pfcs
from .features import FEATURES

ArrayLike = Any
Subtasks = Union[Sequence[ArrayLike], Mapping[str, Union[ArrayLike, Sequence[ArrayLike]]]]

#: The paper's similarity metrics (sliding-window correlation; :func:`similarity` curves).
METRICS: tuple[str, ...] = tuple(_pfcs.METRICS)
PAPER_METRICS = METRICS
#: Every metric :func:`segment` takes: the paper's, and ``"warp"`` (one-stage time
#: warping, the default).
ALL_METRICS: tuple[str, ...] = METRICS + ("warp",)
#: The paper's assignments of the sliding-window metrics.
MODES: tuple[str, ...] = tuple(_pfcs.MODES)
#: The assignments of ``metric="warp"``: every sub-task exactly once, any number of times,
#: or at most once (a library with sub-tasks the task does not use).
WARP_MODES: tuple[str, ...] = tuple(_pfcs.OCCURRENCES)
METHODS: tuple[str, ...] = tuple(_pfcs.METHODS)
#: What :func:`segment` uses when ``metric`` / ``mode`` are not given.
DEFAULT_METRIC = "warp"
DEFAULT_MODE = {"warp": "subset", **{m: "fill" for m in PAPER_METRICS}}


class Segment(NamedTuple):
    """A run of samples ``start:stop`` (stop exclusive) with one label.

    ``label`` is the sub-task's index (``-1`` for unlabelled samples), ``name`` its name
    (``None`` when unlabelled), ``score`` the best similarity of a window of that sub-task
    covering the run (``nan`` when unlabelled; for ``metric="warp"`` minus the run's warped
    sum of squared distances). Per-run confidences are :attr:`Segmentation.confidence`.
    """

    label: int
    name: Optional[str]
    start: int
    stop: int
    score: float


@dataclass(frozen=True, repr=False, eq=False)
class Segmentation:
    """The result of :func:`segment`.

    Attributes
    ----------
    labels : ndarray of int64, shape (T,)
        Per sample the index of its sub-task into ``names``, or -1 where unlabelled.
    scores : ndarray of float64, shape (T, M)
        The score matrix Q: per sample and sub-task, the similarity of the best window of
        that sub-task covering the sample. Computed from the curves on first access (it is
        as large as the curves), then cached.
    curves : tuple of ndarray of float64
        Per template the similarity curve s, of length ``T - t_i + 1`` (one per sub-task,
        or per demonstration where a sub-task has several; empty for ``metric="warp"``).
    template_labels : tuple of int
        Per template (curve) the index of its sub-task into ``names``.
    confidence : tuple of float
        Per segment (``metric="warp"``; ``nan`` for the paper's metrics)
        ``1 - cost / runner_up`` in [0, 1], where ``runner_up`` is the cost of the best
        template of any *other* sub-task warped onto the same samples: 0 when another
        sub-task explains the run as well, near 1 when none comes close.
    names : tuple of str
        The sub-tasks' names (the mapping's keys, or "0", "1", ... for a sequence).
    segments : tuple of Segment
        The labels as runs in time order, covering every sample.
    metric, mode, method : str
        The choices that produced this result.
    gap : float
        ``metric="warp"``: how far the chain's total cost may be above the optimum of its
        problem, relative to it. 0 where the chain is exact (up to 12 sub-tasks, a given
        ``order``, ``mode="repeat"``); above 12 sub-tasks with the order unknown, ``(cost -
        bound) / cost`` for the relaxation's best lower bound (1 where it has none); the
        search ends once it is at most 0.01, so a gap in (0, 0.01] is the search's own
        tolerance. It says whether the search found the optimum, not whether the optimum
        is the right segmentation. ``nan`` for the paper's metrics.
    unused : tuple of str
        The sub-tasks that label no sample, in the order of ``names``: a library's sub-tasks
        that the demonstration does not perform (``mode="subset"`` leaves them out; the
        paper's ``gaps`` may too). Empty where every sub-task takes samples.
    """

    labels: np.ndarray
    curves: tuple[np.ndarray, ...]
    names: tuple[str, ...]
    segments: tuple[Segment, ...]
    metric: str
    mode: str
    method: str
    template_labels: tuple[int, ...] = ()
    confidence: tuple[float, ...] = ()
    gap: float = math.nan

    @functools.cached_property
    def scores(self) -> np.ndarray:
        if self.metric == "warp":
            raise AttributeError(
                "metric='warp' has no score matrix (it aligns whole sub-tasks, not windows); "
                "see .segments for each run's cost and confidence"
            )
        return _pfcs.score_matrix(list(self.curves), len(self.labels))

    @functools.cached_property
    def unused(self) -> tuple[str, ...]:
        counts = np.bincount(self.labels[self.labels >= 0], minlength=len(self.names))
        return tuple(n for n, k in zip(self.names, counts) if k == 0)

    def __repr__(self) -> str:
        runs = ", ".join(
            f"{s.name if s.name is not None else '-'}[{s.start}:{s.stop}]" for s in self.segments[:8]
        )
        more = f", ... ({len(self.segments)} runs)" if len(self.segments) > 8 else ""
        return (
            f"Segmentation(T={len(self.labels)}, metric={self.metric!r}, mode={self.mode!r}, "
            f"segments=[{runs}{more}])"
        )

    def to_dict(self) -> dict:
        """A JSON-ready summary: the choices, the names, the gap, the unused sub-tasks and the
        segments."""
        return {
            "metric": self.metric,
            "mode": self.mode,
            "names": list(self.names),
            "gap": None if math.isnan(self.gap) else self.gap,
            "unused": list(self.unused),
            "segments": [
                {
                    **s._asdict(),
                    "score": None if math.isnan(s.score) else s.score,
                    "confidence": None if math.isnan(c) else c,
                }
                for s, c in zip(self.segments, self.confidence or [math.nan] * len(self.segments))
            ],
        }


def as_matrix(data: ArrayLike, what: str) -> np.ndarray:
    """``data`` as a float64 ``(T, d)`` array: a view where it already is one, else a copy.

    A 1-D array is one dimension. Integers, booleans and float32 are converted exactly;
    complex, object and string data are refused rather than silently truncated.
    """
    if type(data) is np.ndarray and data.ndim == 2 and data.dtype == np.float64 and data.dtype.isnative:
        return data  # the common case, without the checks below (a small call is microseconds)
    if isinstance(data, np.ma.MaskedArray) and np.ma.is_masked(data):
        raise TypeError(
            f"{what} is a masked array with masked samples; pfcs does not skip samples, so fill "
            "them (x.filled(...)) or interpolate them first"
        )
    try:
        arr = np.asarray(data)
    except ValueError as e:  # ragged nested lists
        raise ValueError(f"{what} is not a rectangular array ({e}); every row needs the same length") from None
    kind = arr.dtype.kind
    if kind == "c":
        raise TypeError(
            f"{what} is complex ({arr.dtype}); pfcs works on real data, pass e.g. np.abs(x) or x.real explicitly"
        )
    if kind not in "biuf":
        raise TypeError(f"{what} must be numeric (float or integer), got dtype {arr.dtype}; convert it with np.asarray(x, dtype=float)")
    if arr.ndim == 1:
        arr = arr[:, np.newaxis]
    elif arr.ndim != 2:
        raise ValueError(f"{what} must be 1-D (T,) or 2-D (T, d) with samples as rows, got shape {arr.shape}")
    if arr.dtype != np.float64 or not arr.dtype.isnative:
        arr = arr.astype(np.float64)
    return arr


def _subtask_arrays(subtasks: Subtasks) -> tuple[tuple[str, ...], list[np.ndarray], list[int], bool]:
    """Names, the templates (several per name where a list is given) and each one's name index."""
    # A list or tuple (the common case) skips the ABC checks, microseconds of a small call.
    if type(subtasks) not in (list, tuple) and isinstance(subtasks, Mapping):
        names = tuple(str(k) for k in subtasks)
        if len(set(names)) != len(names):
            raise ValueError(f"sub-task names must be unique after str(): {list(names)}")
        arrays: list[np.ndarray] = []
        owner: list[int] = []
        for i, (n, v) in enumerate(zip(names, subtasks.values())):
            if _is_array_list(v):
                for k, y in enumerate(v):
                    arrays.append(as_matrix(y, f"sub-task {n!r} (demonstration {k})"))
                    owner.append(i)
            elif isinstance(v, (list, tuple)) and len(v) == 0:
                raise ValueError(f"sub-task {n!r} is an empty list; give at least one demonstration")
            else:
                arrays.append(as_matrix(v, f"sub-task {n!r}"))
                owner.append(i)
        return names, arrays, owner, True
    if type(subtasks) not in (list, tuple) and (
        isinstance(subtasks, np.ndarray) or not isinstance(subtasks, Sequence) or isinstance(subtasks, (str, bytes))
    ):
        raise TypeError(
            "subtasks must be a sequence of arrays or a mapping name -> array (or list of arrays), "
            f"got {type(subtasks).__name__}; wrap a single sub-task in a list: [subtask]"
        )
    arrays = [as_matrix(v, f"sub-task {i}") for i, v in enumerate(subtasks)]
    return tuple(str(i) for i in range(len(arrays))), arrays, list(range(len(arrays))), False


def _is_array_list(v: Any) -> bool:
    """A list of demonstrations rather than one demonstration written as nested lists: a
    non-empty list or tuple whose items are all 2-D, or all 1-D NumPy arrays."""
    if not isinstance(v, (list, tuple)) or not v:
        return False
    dims = [np.ndim(y) for y in v]
    if all(d == 2 for d in dims):
        return True
    if all(d == 1 for d in dims):  # nested lists of a 2-D demo, or several 1-D demos?
        return any(isinstance(y, np.ndarray) for y in v)
    return False


def _template_names(names: tuple[str, ...], owner: list[int], named: bool) -> Optional[list[str]]:
    """Names for messages: the sub-task's, with the demonstration's number where it has several."""
    if not named:
        return None
    count = {i: owner.count(i) for i in owner}
    seen: dict[int, int] = {}
    out = []
    for i in owner:
        k = seen.get(i, 0)
        seen[i] = k + 1
        out.append(names[i] if count[i] == 1 else f"{names[i]} (demonstration {k})")
    return out


def _channels_input(demo: Any) -> bool:
    if isinstance(demo, np.ndarray):
        return False
    from .channels import Demonstration

    return isinstance(demo, (Mapping, Demonstration))


def _choice(value: str, valid: tuple[str, ...], what: str) -> str:
    if not isinstance(value, str) or value.lower() not in valid:
        raise ValueError(f"unknown {what} {value!r}; valid values are: {', '.join(valid)}")
    return value.lower()


def segment(
    demo: ArrayLike,
    subtasks: Subtasks,
    metric: Optional[str] = None,
    mode: Optional[str] = None,
    method: str = "auto",
    *,
    stride: Optional[int] = None,
    order: Optional[Sequence[str]] = None,
    features: Optional[str] = None,
    max_advance: Optional[float] = None,
) -> Segmentation:
    """Segment a demonstration into sub-tasks.

    Parameters
    ----------
    demo : array_like, shape (T, d) or (T,), or mapping channel -> array
        The full-task demonstration, one sample per row. A mapping (or
        :class:`pfcs.channels.Demonstration`) of several channels is combined by
        :func:`pfcs.channels.combine` (each channel scaled by its spread in the templates);
        every sub-task must then have the same channels.
    subtasks : sequence of array_like, or mapping name -> array_like or list of array_like
        Demonstrations of the sub-tasks, each ``(t_i, d)``. A name may map to a list of
        demonstrations: all of them are used (``metric="warp"``: every one is a template of
        that sub-task; the paper's metrics: every one is its own template and the labels
        are mapped to the sub-task).
    metric : {"warp", "cos", "sse", "ccs"}, optional
        ``"warp"`` (the default, pfcs's own method): the demonstration is explained as a
        chain of time-warped sub-task demonstrations (one-stage dynamic time warping), so
        sub-tasks performed at another speed, with longer idle phases, still align. The
        paper's sliding-window metrics: tangent cosine, negative sum of squared errors, or
        cross-correlation.
    mode : str, optional
        For ``"warp"``: ``"subset"`` (default; each sub-task at most once, the premise of
        the paper's gaps mode: sub-tasks of the library the task does not contain take no
        samples), ``"once"`` (every sub-task exactly once) or ``"repeat"`` (any sub-task
        any number of times). For the paper's metrics: ``"fill"`` (default) labels every sample by the
        best-scoring sub-task; ``"gaps"`` places each sub-task at most once, best first
        (the paper's Algorithm 1), leaving -1 elsewhere.
    method : {"auto", "direct", "fft"}
        How the paper's curves are computed; all give the same numbers to rounding.
        Ignored by ``"warp"``.
    features : {"auto", "raw"}, optional
        ``"warp"`` only: what is compared. ``"auto"`` (the default) decides from the
        templates alone, channel by channel (:mod:`pfcs.features`): a channel in which
        every template starts and ends in one state (a gripper, open before each grasp and
        after each release) keeps its level; any other (a position) is compared by its changes from
        sample to sample, so where a sub-task was performed does not matter. ``"raw"`` compares the values
        as given.
    stride : int, optional
        ``"warp"`` only: samples averaged into one before warping. The automatic stride
        leaves the shortest template 64 frames (boundaries are then found to within 1/64 of
        the shortest sub-task). With the order found (``order=None``) the chain is always
        the one of the automatic stride, so the answer does not depend on ``stride``: a
        finer one (1 is every sample) moves each boundary to its best place within one
        automatic block, a coarser one changes nothing. With a given order or ``"exact"``
        the chain is warped at ``stride`` itself.
    order : sequence of str or "exact", optional
        ``"warp"`` with ``"once"`` or ``"subset"`` only. A sequence: the sub-tasks' names in
        the order they are performed, if known (each at most once; with ``"once"`` every
        sub-task); the chain then follows it (``"subset"`` may leave any out), which is
        exact and fast for any number of sub-tasks. By default (None) the order is found:
        for up to 12 sub-tasks it is the optimal chain at the automatic stride (a
        Lagrangian relaxation tried first gives it where its lower bound certifies it, else
        the exact ``2^C`` programme); above 12 the relaxation's chain, not guaranteed
        optimal. ``"exact"``:
        the optimal chain at ``stride`` alone.
    max_advance : int or math.inf, optional
        ``"warp"`` only: the most template frames one demonstration block may advance, so
        the demonstration may be at most that many times as fast as a template (and any
        slower). None (automatic): where the chain is solved exactly (a given order,
        ``"repeat"``, or up to 12 sub-tasks) and the default features are compared, each
        template at its own pace, ``max(2, round(2 x frames / moving frames))``, its
        frames moving where its changed channels (positions) change by more than a tenth
        of its largest change (``pfcs_core::moving_advances``): a template that moves
        throughout is run at most twice as fast, one that idles may skip its rest. With
        ``features="raw"`` any speed there. 2 where more than 12 sub-tasks are searched by
        the relaxation, which settles far later with unbounded advances. On the
        table-setting task with one demonstration per class 93.8% (mean of four
        recordings; 93.6% at any speed, 85.2% with 2); on handwriting with an unused
        template 0.980 against 0.971 at any speed (seeds 11-20; docs/beyond.md).
        ``math.inf``: any speed. ``2``: the classic step pattern.

    Returns
    -------
    Segmentation

    Examples
    --------
    >>> import numpy as np, pfcs
    >>> t = np.linspace(0, 1, 50)
    >>> right, up = np.c_[t, 0 * t], np.c_[1 + 0 * t, t]  # recorded in the demo's frame
    >>> slow_right = np.c_[np.linspace(0, 1, 80), np.zeros(80)]
    >>> demo = np.r_[slow_right, up]  # the first sub-task performed more slowly
    >>> seg = pfcs.segment(demo, {"right": right, "up": up})
    >>> [(s.name, s.start, s.stop) for s in seg.segments]
    [('right', 0, 80), ('up', 80, 130)]
    >>> seg = pfcs.segment(demo, {"right": right, "up": up}, metric="cos", mode="gaps")
    >>> [(s.name, s.start, s.stop) for s in seg.segments]  # the paper's rigid window
    [('right', 0, 50), (None, 50, 80), ('up', 80, 130)]
    """
    return _segment(demo, subtasks, metric, mode, method, stride, order, features, max_advance=max_advance)


def _segment(demo, subtasks, metric, mode, method, stride=None, order=None, features=None, costs=True, max_advance=None) -> Segmentation:
    """:func:`segment`; ``costs=False`` (the labels alone): ``metric="warp"`` skips the
    confidences and leaves the costs as computed (on the data scaled to [1, 2), so none can
    be out of float64's range; the segments are the same)."""
    metric, mode = _metric_and_mode(metric, mode)
    method = _choice(method, METHODS, "method")
    if metric != "warp" and features is not None:
        raise ValueError("features applies to metric='warp' only (the paper's metrics compare the data as given)")
    features = _choice("auto" if features is None else features, FEATURES, "features")
    channels = None
    if _channels_input(demo):
        from .channels import column_slices, combine

        channels = [(g.start, g.stop) for g in column_slices(demo).values()]
        # the default warp scales each channel after its features: no scaling twice
        demo, subtasks, _ = combine(demo, subtasks, scaled=not (metric == "warp" and features == "auto"))
    x = as_matrix(demo, "the demonstration")
    names, ys, owner, named = _subtask_arrays(subtasks)
    messages = _template_names(names, owner, named)
    if metric == "warp":
        return _warp(x, ys, owner, names, messages, mode, method, stride, order, features, channels, costs, max_advance)
    if stride is not None:
        raise ValueError("stride applies to metric='warp' only")
    if max_advance is not None:
        raise ValueError("max_advance applies to metric='warp' only (the paper's metrics slide rigid windows)")
    if order is not None:
        raise ValueError("order applies to metric='warp' only")
    labels, curves, runs = _pfcs.segment(x, ys, messages, metric, mode, method, _memory.limit())
    if owner != list(range(len(ys))):  # several demonstrations of a sub-task: map to it
        of = np.asarray(owner, dtype=np.int64)
        labels = np.where(labels >= 0, of[np.maximum(labels, 0)], -1)
        runs = _merge_runs([(int(of[l]) if l >= 0 else -1, a, b, sc) for l, a, b, sc in runs])
    # tuple.__new__ skips the namedtuple's Python-level __new__: half the cost per run
    # (hundreds of runs at T = 1e6 with metric="cos").
    make = tuple.__new__
    segments = tuple(
        [make(Segment, (label, names[label] if label >= 0 else None, start, stop, score)) for label, start, stop, score in runs]
    )
    return Segmentation(
        labels, tuple(curves), names, segments, metric, mode, method, tuple(owner), (math.nan,) * len(segments)
    )


def _metric_and_mode(metric: Optional[str], mode: Optional[str]) -> tuple[str, str]:
    """The defaults: ``warp``/``once``; a paper mode alone (``fill``, ``gaps``) means the
    paper's default metric, ``cos``."""
    if metric is None:
        paper_mode = isinstance(mode, str) and mode.lower() in MODES
        metric = "cos" if paper_mode else DEFAULT_METRIC
    metric = _choice(metric, ALL_METRICS, "metric")
    if mode is None:
        return metric, DEFAULT_MODE[metric]
    valid = WARP_MODES if metric == "warp" else MODES
    if not isinstance(mode, str) or mode.lower() not in valid:
        hint = " (fill and gaps are the paper metrics' modes)" if metric == "warp" else f" ({', '.join(WARP_MODES)} are metric 'warp''s modes)"
        raise ValueError(f"unknown mode {mode!r} for metric {metric!r}; valid values are: {', '.join(valid)}{hint}")
    return metric, mode.lower()


def _merge_runs(runs: list) -> list:
    """Adjacent runs of one label as one run (its score the larger)."""
    out: list = []
    for label, a, b, score in runs:
        if out and out[-1][0] == label:
            prev = out[-1]
            out[-1] = (label, prev[1], b, score if math.isnan(prev[3]) else max(prev[3], score))
        else:
            out.append((label, a, b, score))
    return out


def _order_indices(order, names: tuple[str, ...], mode: str) -> list[int]:
    """``order`` (sub-task names) as class indices, checked: names that exist, each once,
    all of them for ``"once"``, none for ``"repeat"``."""
    if mode == "repeat":
        raise ValueError(
            "order applies to mode='once' or mode='subset'; with 'repeat' a sub-task may occur any "
            "number of times, so there is no order to follow"
        )
    if isinstance(order, (str, bytes)) or not isinstance(order, Sequence):
        raise ValueError(f"order must be a sequence of sub-task names, e.g. {list(names[:2])}, got {order!r}")
    index = {n: i for i, n in enumerate(names)}
    out: list[int] = []
    for n in order:
        key = str(n) if isinstance(n, (str, int, np.integer)) and not isinstance(n, bool) else None
        if key not in index:
            raise ValueError(f"order names {n!r}, which is not a sub-task; the sub-tasks are: {', '.join(names)}")
        if index[key] in out:
            raise ValueError(f"sub-task {key!r} appears twice in order; each sub-task occurs at most once")
        out.append(index[key])
    if not out:
        raise ValueError("order is empty; list the sub-tasks in the order they are performed")
    if mode == "once" and len(out) != len(names):
        missing = [n for i, n in enumerate(names) if i not in out]
        raise ValueError(
            f"mode='once' performs every sub-task exactly once, so order must list all of them; missing: "
            f"{', '.join(missing)} (use mode='subset' to leave sub-tasks out)"
        )
    return out


def _stride(value: Any) -> int:
    """``stride`` as the core takes it: 0 for None (the automatic rule), else a positive
    integer."""
    if value is None:
        return 0
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"stride must be a positive integer (or None for the automatic rule), got {value!r}")
    return int(value)


def _max_advance(value: Any) -> Optional[int]:
    """``max_advance`` as the core takes it: None (the default: the core chooses), a positive
    integer, or the largest integer for ``math.inf``."""
    if value is None:
        return None
    if isinstance(value, float) and value == math.inf:
        return sys.maxsize
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"max_advance must be a positive integer or math.inf (any speed), got {value!r}")
    return int(min(value, sys.maxsize))


def _warp(x, ys, owner, names, messages, mode, method, stride, order=None, features="auto", channels=None, costs=True,
          max_advance=None) -> Segmentation:
    """The core's ``WarpSegmenter``: the default features per channel, and with the order not
    given (up to 12 sub-tasks, not 'repeat') the optimal chain at the automatic stride."""
    stride = _stride(stride)
    if isinstance(order, str) and order != "exact":
        raise ValueError(f"order must be None, 'exact' or a sequence of sub-task names, got {order!r}")
    classes = None if order in (None, "exact") else _order_indices(order, names, mode)
    rows, gap = _pfcs.warp(x, ys, owner, messages, mode, stride, classes, runner_up=costs,
                      features=features, channels=channels, fixed_resolution=order is None, memory_limit=_memory.limit(),
                      costs=costs, max_advance=_max_advance(max_advance))
    labels = np.empty(len(x), dtype=np.int64)
    segments, confidence = [], []
    for cls, _tpl, start, stop, cost, conf in rows:
        labels[start:stop] = cls
        segments.append(Segment(cls, names[cls], start, stop, 0.0 - cost))  # not -0.0
        confidence.append(conf)
    return Segmentation(labels, (), names, tuple(segments), "warp", mode, method, tuple(owner), tuple(confidence),
                        gap)


def similarity(demo: ArrayLike, template: ArrayLike, metric: str = "cos", method: str = "auto") -> np.ndarray:
    """The similarity curve of one sub-task over a demonstration.

    ``s[n] = sum_m SIM(y_m, x_{m+n})`` for every offset ``n = 0 .. T - t``; see
    :func:`segment` for the arguments.

    Examples
    --------
    >>> import pfcs
    >>> pfcs.similarity([1.0, 2.0, 3.0], [1.0, 1.0], metric="ccs")
    array([3., 5.])
    """
    metric = _choice(metric, PAPER_METRICS, "metric (similarity curves exist for the sliding-window metrics)")
    method = _choice(method, METHODS, "method")
    x, y = as_matrix(demo, "the demonstration"), as_matrix(template, "the sub-task")
    return _pfcs.similarity(x, y, metric, method, _memory.limit())


def labels(
    demo: ArrayLike,
    subtasks: Subtasks,
    metric: Optional[str] = None,
    mode: Optional[str] = None,
    method: str = "auto",
    *,
    stride: Optional[int] = None,
    order: Optional[Sequence[str]] = None,
    features: Optional[str] = None,
    max_advance: Optional[float] = None,
) -> np.ndarray:
    """Only the labels of :func:`segment`, for recordings too long to keep curves and scores.

    With a paper metric and ``mode="fill"`` the curves are computed piece by piece and
    dropped, so memory beyond the input is about ``8 T`` bytes plus a fixed amount per
    sub-task; the labels are exactly those of :func:`segment`. ``mode="gaps"`` needs every
    curve at once (a sub-task may be placed anywhere) and costs what :func:`segment` costs;
    ``metric="warp"`` keeps no curves anyway and is :func:`segment`'s labels (``stride``,
    ``order`` and ``features`` as there), without the confidences.

    The labels do not depend on the scale: the inputs times any power of two give the same
    labels, also where :func:`segment` refuses because a curve or cost it returns would not
    be representable in float64 at that scale.

    Examples
    --------
    >>> import numpy as np, pfcs
    >>> t = np.linspace(0, 1, 50)
    >>> right, up = np.c_[t, 0 * t], np.c_[0 * t, t]
    >>> z = pfcs.labels(np.r_[right, up + right[-1]], [right, up], metric="cos")
    >>> bool((z[:50] == 0).all() and (z[50:] == 1).all())
    True
    """
    metric, mode = _metric_and_mode(metric, mode)
    if metric != "warp" and max_advance is not None:
        raise ValueError("max_advance applies to metric='warp' only (the paper's metrics slide rigid windows)")
    if metric == "warp" or _channels_input(demo):
        return _segment(demo, subtasks, metric, mode, method, stride, order, features, costs=False, max_advance=max_advance).labels
    method = _choice(method, METHODS, "method")
    x = as_matrix(demo, "the demonstration")
    names, ys, owner, named = _subtask_arrays(subtasks)
    z = _pfcs.labels(x, ys, _template_names(names, owner, named), metric, mode, method, _memory.limit())
    if owner != list(range(len(ys))):
        of = np.asarray(owner, dtype=np.int64)
        z = np.where(z >= 0, of[np.maximum(z, 0)], -1)
    return z
