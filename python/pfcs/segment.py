"""Segmenting a demonstration: argument coercion, the call into the core, the result type."""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Optional, Union

import numpy as np

from . import _pfcs

ArrayLike = Any
Subtasks = Union[Sequence[ArrayLike], Mapping[str, ArrayLike]]

METRICS: tuple[str, ...] = tuple(_pfcs.METRICS)
MODES: tuple[str, ...] = tuple(_pfcs.MODES)
METHODS: tuple[str, ...] = tuple(_pfcs.METHODS)


class Segment(NamedTuple):
    """A run of samples ``start:stop`` (stop exclusive) with one label.

    ``label`` is the sub-task's index (``-1`` for unlabelled samples), ``name`` its name
    (``None`` when unlabelled), ``score`` the best similarity of a window of that sub-task
    covering the run (``nan`` when unlabelled).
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
        Per sub-task the similarity curve s, of length ``T - t_i + 1``.
    names : tuple of str
        The sub-tasks' names (the mapping's keys, or "0", "1", ... for a sequence).
    segments : tuple of Segment
        The labels as runs in time order, covering every sample.
    metric, mode, method : str
        The choices that produced this result.
    """

    labels: np.ndarray
    curves: tuple[np.ndarray, ...]
    names: tuple[str, ...]
    segments: tuple[Segment, ...]
    metric: str
    mode: str
    method: str

    @functools.cached_property
    def scores(self) -> np.ndarray:
        return _pfcs.score_matrix(list(self.curves), len(self.labels))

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
        """A JSON-ready summary: the choices, the names and the segments."""
        return {
            "metric": self.metric,
            "mode": self.mode,
            "names": list(self.names),
            "segments": [
                {**s._asdict(), "score": None if math.isnan(s.score) else s.score}
                for s in self.segments
            ],
        }


def as_matrix(data: ArrayLike, what: str) -> np.ndarray:
    """``data`` as a float64 ``(T, d)`` array: a view where it already is one, else a copy.

    A 1-D array is one dimension. Integers, booleans and float32 are converted exactly;
    complex, object and string data are refused rather than silently truncated.
    """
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


def _subtask_arrays(subtasks: Subtasks) -> tuple[tuple[str, ...], list[np.ndarray], bool]:
    if isinstance(subtasks, Mapping):
        names = tuple(str(k) for k in subtasks)
        if len(set(names)) != len(names):
            raise ValueError(f"sub-task names must be unique after str(): {list(names)}")
        arrays = [as_matrix(v, f"sub-task {n!r}") for n, v in zip(names, subtasks.values())]
        return names, arrays, True
    if isinstance(subtasks, np.ndarray) or not isinstance(subtasks, Sequence) or isinstance(subtasks, (str, bytes)):
        raise TypeError(
            "subtasks must be a sequence of arrays or a mapping name -> array, "
            f"got {type(subtasks).__name__}; wrap a single sub-task in a list: [subtask]"
        )
    arrays = [as_matrix(v, f"sub-task {i}") for i, v in enumerate(subtasks)]
    return tuple(str(i) for i in range(len(arrays))), arrays, False


def _physical_memory() -> Optional[int]:
    """The machine's memory in bytes: the most a result may need (None where unknown)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # not on every platform
        return None


def _choice(value: str, valid: tuple[str, ...], what: str) -> str:
    if not isinstance(value, str) or value.lower() not in valid:
        raise ValueError(f"unknown {what} {value!r}; valid values are: {', '.join(valid)}")
    return value.lower()


def segment(
    demo: ArrayLike,
    subtasks: Subtasks,
    metric: str = "cos",
    mode: str = "fill",
    method: str = "auto",
) -> Segmentation:
    """Segment a demonstration into sub-tasks by similarity correlation.

    Parameters
    ----------
    demo : array_like, shape (T, d) or (T,)
        The full-task demonstration, one sample per row.
    subtasks : sequence of array_like, or mapping name -> array_like
        One representative demonstration per sub-task, each ``(t_i, d)`` with
        ``1 <= t_i <= T`` (``2 <= t_i`` for COS).
    metric : {"cos", "sse", "ccs"}
        Tangent cosine, negative sum of squared errors, or cross-correlation.
    mode : {"fill", "gaps"}
        ``"fill"`` labels every sample by the best-scoring sub-task; ``"gaps"`` places each
        sub-task at most once, best first (the paper's Algorithm 1), leaving -1 elsewhere.
    method : {"auto", "direct", "fft"}
        How curves are computed; all give the same numbers to rounding.

    Returns
    -------
    Segmentation

    Examples
    --------
    >>> import numpy as np, pfcs
    >>> t = np.linspace(0, 1, 50)
    >>> right, up = np.c_[t, 0 * t], np.c_[0 * t, t]
    >>> demo = np.r_[right, up + right[-1]]
    >>> seg = pfcs.segment(demo, {"right": right, "up": up})
    >>> [(s.name, s.start, s.stop) for s in seg.segments]
    [('right', 0, 50), ('up', 50, 100)]
    """
    metric = _choice(metric, METRICS, "metric")
    mode = _choice(mode, MODES, "mode")
    method = _choice(method, METHODS, "method")
    x = as_matrix(demo, "the demonstration")
    names, ys, named = _subtask_arrays(subtasks)
    labels, curves, runs = _pfcs.segment(
        x, ys, list(names) if named else None, metric, mode, method, _physical_memory()
    )
    segments = tuple(
        Segment(label, names[label] if label >= 0 else None, start, stop, score)
        for label, start, stop, score in runs
    )
    return Segmentation(labels, tuple(curves), names, segments, metric, mode, method)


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
    metric = _choice(metric, METRICS, "metric")
    method = _choice(method, METHODS, "method")
    x, y = as_matrix(demo, "the demonstration"), as_matrix(template, "the sub-task")
    return _pfcs.similarity(x, y, metric, method, _physical_memory())


def labels(
    demo: ArrayLike,
    subtasks: Subtasks,
    metric: str = "cos",
    mode: str = "fill",
    method: str = "auto",
) -> np.ndarray:
    """Only the labels of :func:`segment`, for recordings too long to keep curves and scores.

    With ``mode="fill"`` the curves are computed piece by piece and dropped, so memory beyond
    the input is about ``8 T`` bytes plus a fixed amount per sub-task; the labels are exactly
    those of :func:`segment`. ``mode="gaps"`` needs every curve at once (a sub-task may be
    placed anywhere) and costs what :func:`segment` costs.

    Examples
    --------
    >>> import numpy as np, pfcs
    >>> t = np.linspace(0, 1, 50)
    >>> right, up = np.c_[t, 0 * t], np.c_[0 * t, t]
    >>> z = pfcs.labels(np.r_[right, up + right[-1]], [right, up])
    >>> bool((z[:50] == 0).all() and (z[50:] == 1).all())
    True
    """
    metric = _choice(metric, METRICS, "metric")
    mode = _choice(mode, MODES, "mode")
    method = _choice(method, METHODS, "method")
    x = as_matrix(demo, "the demonstration")
    names, ys, named = _subtask_arrays(subtasks)
    return _pfcs.labels(x, ys, list(names) if named else None, metric, mode, method)
