"""Scoring a segmentation against ground truth (SPEC.md, "Segments and accuracy").

* :func:`labels_from_segments` -- per-sample labels from segment starts and classes.
* :func:`accuracy` -- per-class and overall accuracy and a confusion matrix, as a
  :class:`Report` whose ``str()`` is a table in percent like the paper's.
* :func:`format_table` -- several reports (e.g. one per metric) as one table,
  like the paper's Table II.

Labels are integer indices into a list of class names; ``-1`` means
"unlabelled" (the ``gaps`` assignment leaves such samples). In the ground
truth, ``-1`` marks samples that are not scored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Sequence, Union

import numpy as np

__all__ = ["labels_from_segments", "accuracy", "Report", "format_table", "UNLABELLED"]

#: Label of samples without a class.
UNLABELLED = -1


def _check_names(class_names: Any, func: str) -> tuple:
    if isinstance(class_names, str):
        raise ValueError(
            f"{func}: class_names must be a sequence of names such as "
            f"['plate', 'napkin'], not the single string {class_names!r}."
        )
    try:
        names = tuple(class_names)
    except TypeError:
        raise ValueError(f"{func}: class_names must be a sequence of names, got {class_names!r}.") from None
    if not names:
        raise ValueError(f"{func}: class_names is empty; give at least one class name.")
    if len(set(names)) != len(names):
        dup = sorted({str(n) for n in names if names.count(n) > 1})
        raise ValueError(f"{func}: class_names has duplicates: {', '.join(dup)}.")
    return names


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def labels_from_segments(
    starts: Sequence[int],
    classes: Sequence[Union[str, int]],
    T: int,
    class_names: Sequence[str],
) -> np.ndarray:
    """Per-sample labels from a segmentation given as segment starts.

    Segment ``j`` covers samples ``starts[j] .. starts[j+1] - 1``; the last
    segment runs to ``T - 1``. Ground truth normally starts at ``starts[0] = 0``;
    if it starts later, the samples before it get ``-1`` (not scored).

    Parameters
    ----------
    starts : sequence of int
        Strictly increasing start samples, ``0 <= starts[j] < T``.
    classes : sequence of str or int
        The class of each segment, as a name in `class_names` or an index into
        it. Classes may repeat and need not follow the order of `class_names`.
    T : int
        Number of samples.
    class_names : sequence of str
        The class names; labels are indices into this list.

    Returns
    -------
    numpy.ndarray
        int64 array of shape ``(T,)``.

    Raises
    ------
    ValueError
        If `starts` and `classes` differ in length, `starts` is not strictly
        increasing within ``[0, T)``, a class is unknown, or `T` is not a
        positive integer.

    Examples
    --------
    >>> labels_from_segments([0, 2, 5], ["b", "a", "b"], 7, ["a", "b"]).tolist()
    [1, 1, 0, 0, 0, 1, 1]
    """
    names = _check_names(class_names, "labels_from_segments")
    if not _is_int(T) or T < 1:
        raise ValueError(f"labels_from_segments: T must be a positive integer, got {T!r}.")
    starts_l = list(starts)
    classes_l = list(classes) if not isinstance(classes, str) else [classes]
    if len(starts_l) != len(classes_l):
        raise ValueError(
            f"labels_from_segments: {len(starts_l)} start(s) but {len(classes_l)} class(es); "
            "give one class per segment."
        )
    if not starts_l:
        raise ValueError("labels_from_segments: no segments; give at least one start (0).")
    for s in starts_l:
        if not _is_int(s):
            raise ValueError(f"labels_from_segments: starts must be integers, got {s!r}.")
    for j, s in enumerate(starts_l):
        if not 0 <= s < T:
            raise ValueError(
                f"labels_from_segments: starts[{j}] = {s} is outside 0..{T - 1} (T = {T})."
            )
        if j and s <= starts_l[j - 1]:
            raise ValueError(
                f"labels_from_segments: starts must be strictly increasing, but starts[{j - 1}] = "
                f"{starts_l[j - 1]} and starts[{j}] = {s} (an empty or reversed segment)."
            )
    idx = []
    for j, c in enumerate(classes_l):
        if _is_int(c):
            if not 0 <= c < len(names):
                raise ValueError(
                    f"labels_from_segments: classes[{j}] = {c} is not an index into class_names "
                    f"(0..{len(names) - 1})."
                )
            idx.append(int(c))
        elif c in names:
            idx.append(names.index(c))
        else:
            raise ValueError(
                f"labels_from_segments: classes[{j}] = {c!r} is not in class_names "
                f"({', '.join(map(str, names))})."
            )
    labels = np.full(T, UNLABELLED, dtype=np.int64)
    bounds = starts_l[1:] + [T]
    for s, e, c in zip(starts_l, bounds, idx):
        labels[s:e] = c
    return labels


@dataclass(frozen=True, eq=False)
class Report:
    """Accuracy of one segmentation, as returned by :func:`accuracy`.

    Attributes
    ----------
    names : tuple of str
        Class names; row/column ``c`` of `confusion` is ``names[c]``.
    per_class : dict of str to float
        ``names[c]`` -> correctly labelled samples of class ``c`` / samples of
        class ``c`` in the truth, in ``[0, 1]``; NaN for a class that does not
        occur in the truth.
    overall : float
        Correctly labelled samples / all scored samples, in ``[0, 1]``.
    confusion : numpy.ndarray
        int64, shape ``(C, C + 1)``: ``confusion[t, p]`` counts scored samples of
        true class ``t`` predicted as ``p``; the last column counts samples left
        unlabelled (prediction ``-1``). Read-only.
    n_scored : int
        Number of scored samples (truth label not ``-1``).
    """

    names: tuple
    per_class: Dict[str, float]
    overall: float
    confusion: np.ndarray
    n_scored: int

    @property
    def column_names(self) -> tuple:
        """Names of the confusion matrix's columns: the classes, then ``"unlabelled"``."""
        return tuple(self.names) + ("unlabelled",)

    def to_dict(self) -> Dict[str, Any]:
        """Plain-Python form (JSON-serialisable; NaN stays ``float('nan')``)."""
        return {
            "names": list(self.names),
            "per_class": {k: float(v) for k, v in self.per_class.items()},
            "overall": float(self.overall),
            "confusion": self.confusion.tolist(),
            "confusion_columns": list(self.column_names),
            "n_scored": int(self.n_scored),
        }

    def __str__(self) -> str:
        return format_table({"accuracy": self})

    def __repr__(self) -> str:
        pcs = ", ".join(f"{k}={_pct(v)}" for k, v in self.per_class.items())
        return f"Report(overall={_pct(self.overall)}, {pcs})"


def _pct(v: float) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.2f}"


def format_table(reports: Mapping[str, Report], *, label: str = "") -> str:
    """Format reports as an aligned table in percent (two decimals), one row each.

    Parameters
    ----------
    reports : mapping of str to Report
        Row label -> report, e.g. ``{"raw CCS": r1, "raw SSE": r2}``. All
        reports must have the same class names.
    label : str, optional
        Heading of the first column.

    Returns
    -------
    str
        The table, columns the classes then ``overall``; ``n/a`` for a class
        absent from the truth.

    Examples
    --------
    >>> r = accuracy([0, 0, 1, -1], [0, 0, 1, 1], ["a", "b"])
    >>> print(format_table({"COS": r}, label="metric"))
    metric       a       b  overall
    COS     100.00   50.00    75.00
    """
    if not reports:
        raise ValueError("format_table: no reports given.")
    rows = list(reports.items())
    names = rows[0][1].names
    for k, r in rows:
        if not isinstance(r, Report):
            raise ValueError(f"format_table: {k!r} is not a Report (got {type(r).__name__}).")
        if tuple(r.names) != tuple(names):
            raise ValueError(
                f"format_table: report {k!r} has classes {r.names}, expected {names}."
            )
    header = [label] + [str(n) for n in names] + ["overall"]
    body = [[str(k)] + [_pct(r.per_class[n]) for n in names] + [_pct(r.overall)] for k, r in rows]
    widths = [max(len(row[i]) for row in [header] + body) for i in range(len(header))]
    widths[1:] = [max(w, 6) for w in widths[1:]]  # room for "100.00"

    def fmt(row: Sequence[str]) -> str:
        first = row[0].ljust(widths[0])
        rest = [cell.rjust(w) for cell, w in zip(row[1:], widths[1:])]
        return "  ".join([first] + rest).rstrip()

    return "\n".join(fmt(r) for r in [header] + body)


def _as_labels(a: Any, what: str, C: int, allow_unlabelled: bool = True) -> np.ndarray:
    if hasattr(a, "labels") and not isinstance(a, np.ndarray):
        a = a.labels  # a segmentation result object
        if callable(a):
            a = a()
    arr = np.asarray(a)
    if arr.ndim != 1:
        raise ValueError(f"accuracy: {what} must be a 1-D array of labels, got shape {arr.shape}.")
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            raise ValueError(f"accuracy: {what} must hold integer labels, got non-integer values.")
    elif arr.dtype.kind not in "iub":
        raise ValueError(
            f"accuracy: {what} must hold integer labels (indices into names, -1 = unlabelled), "
            f"got dtype {arr.dtype}."
        )
    arr = arr.astype(np.int64)
    lo = -1 if allow_unlabelled else 0
    bad = (arr < lo) | (arr >= C)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(
            f"accuracy: {what}[{i}] = {arr[i]} is not a valid label; expected -1 (unlabelled) "
            f"or 0..{C - 1} (indices into names)."
        )
    return arr


def accuracy(pred: Any, truth: Any, names: Sequence[str]) -> Report:
    """Per-class and overall accuracy of a labelling, with a confusion matrix.

    Parameters
    ----------
    pred : array_like of int, shape (T,)
        Predicted labels: indices into `names`, ``-1`` for unlabelled samples
        (always counted as wrong). An object with a ``labels`` attribute (a
        segmentation result) is accepted too.
    truth : array_like of int, shape (T,)
        True labels, e.g. from :func:`labels_from_segments`; samples labelled
        ``-1`` are not scored.
    names : sequence of str
        Class names (``len(names) = C``).

    Returns
    -------
    Report
        ``per_class[c]`` = correct samples of class ``c`` / samples of class
        ``c`` (NaN if ``c`` is absent from the truth); ``overall`` = correct /
        scored samples; ``confusion`` rows truth, columns prediction plus an
        ``"unlabelled"`` column.

    Raises
    ------
    ValueError
        If the arrays differ in length or hold invalid labels, or no sample is
        scored.

    Examples
    --------
    >>> r = accuracy([0, 0, 1, -1], [0, 0, 1, 1], ["a", "b"])
    >>> r.per_class, r.overall
    ({'a': 1.0, 'b': 0.5}, 0.75)
    """
    names_t = _check_names(names, "accuracy")
    C = len(names_t)
    p = _as_labels(pred, "pred", C)
    t = _as_labels(truth, "truth", C)
    if p.shape != t.shape:
        raise ValueError(
            f"accuracy: pred has {p.size} samples but truth has {t.size}; they must match."
        )
    scored = t >= 0
    n_scored = int(scored.sum())
    if n_scored == 0:
        raise ValueError("accuracy: truth has no scored samples (all are -1).")
    pcol = np.where(p[scored] < 0, C, p[scored])
    confusion = np.zeros((C, C + 1), dtype=np.int64)
    np.add.at(confusion, (t[scored], pcol), 1)
    confusion.setflags(write=False)
    support = confusion.sum(axis=1)
    correct = np.diag(confusion[:, :C])
    per_class: Dict[str, float] = {}
    for c, n in enumerate(names_t):
        per_class[str(n)] = float(correct[c] / support[c]) if support[c] else float("nan")
    overall = float(correct.sum() / n_scored)
    return Report(
        names=tuple(str(n) for n in names_t),
        per_class=per_class,
        overall=overall,
        confusion=confusion,
        n_scored=n_scored,
    )
