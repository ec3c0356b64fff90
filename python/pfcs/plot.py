"""Figures of a segmentation (optional; needs matplotlib: ``pip install "pfcs[plot]"``).

* :func:`trajectory` -- the demonstration in 2-D or 3-D, coloured by segment, with the
  sub-task templates in a row of small panels above it (the paper's Figs. 3 and 5).
* :func:`timeline` -- every dimension over time with the predicted segments as coloured
  bands and the ground truth below them (the paper's Fig. 4).
* :func:`curves` -- the similarity curves and the score matrix Q, with the chosen
  segments marked.
* :func:`save` -- write a figure as PNG (200 dpi) or PDF, creating parent directories.

Class ``i`` (index into ``seg.names``) is drawn in colour ``class_colors(M)[i]`` in every
figure; unlabelled samples (label -1) are grey (:data:`UNLABELLED_COLOR`).

The figures are built with the object API (:class:`matplotlib.figure.Figure`), never
pyplot, so they work headless, in threads and without touching global state. matplotlib
is imported only when a function here is called, so ``import pfcs`` works without it.
Every function returns the :class:`~matplotlib.figure.Figure`; pass ``fig=`` (a Figure or
a SubFigure, e.g. from ``fig.subfigures(1, 3)``) to draw into an existing one.

Axes carry labels (:meth:`matplotlib.axes.Axes.get_label`) naming their role:
``"trajectory"``, ``"template <name>"``, ``"dim <k>"``, ``"gripper"``, ``"segments"``,
``"similarity"``, ``"scores"``.

Examples
--------
>>> import numpy as np, pfcs, pfcs.plot
>>> t = np.linspace(0, 1, 50)
>>> right, up = np.c_[t, 0 * t], np.c_[0 * t, t]
>>> demo = np.r_[right, up + right[-1]]
>>> seg = pfcs.segment(demo, {"right": right, "up": up})
>>> fig = pfcs.plot.trajectory(demo, seg, {"right": right, "up": up})  # doctest: +SKIP
>>> pfcs.plot.save(fig, "out/trajectory.png")  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, List, Optional, Tuple

import numpy as np

__all__ = [
    "trajectory",
    "timeline",
    "curves",
    "save",
    "class_colors",
    "PALETTE",
    "UNLABELLED_COLOR",
]

#: Fixed qualitative palette: class ``i`` gets ``PALETTE[i % len(PALETTE)]``. The first
#: nine are matplotlib's "tab10" without its grey, the next nine their light "tab20"
#: partners; grey is reserved for unlabelled samples.
PALETTE: Tuple[str, ...] = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#bcbd22", "#17becf",
    "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5",
    "#c49c94", "#f7b6d2", "#dbdb8d", "#9edae5",
)  # fmt: skip

#: Colour of unlabelled samples (label -1).
UNLABELLED_COLOR = "#a0a0a0"

# Font sizes (points) for a figure about 7 in wide (a two-column paper's full width).
_FS_LABEL = 10
_FS_TICK = 9
_FS_TITLE = 11
_FS_SMALL = 9
_FS_LEGEND = 9

_SIGNAL_COLOR = "#222222"
_TRUTH_COLOR = "black"
_BAND_ALPHA = 0.16


# ---------------------------------------------------------------------------
# helpers


def _mpl() -> Any:
    """Import matplotlib (lazily) or explain how to install it."""
    try:
        import matplotlib
        import matplotlib.figure  # noqa: F401
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(
            'pfcs.plot needs matplotlib, which is an optional extra: pip install "pfcs[plot]" '
            f"(or pip install matplotlib); importing it failed: {e}"
        ) from None
    return matplotlib


def class_colors(n: int) -> List[str]:
    """The colours of classes ``0 .. n-1`` as hex strings (the palette repeats after 18).

    Parameters
    ----------
    n : int
        Number of classes.

    Returns
    -------
    list of str
    """
    if n < 0:
        raise ValueError(f"class_colors: n must be >= 0, got {n}")
    return [PALETTE[i % len(PALETTE)] for i in range(n)]


def _color(label: int) -> str:
    return UNLABELLED_COLOR if label < 0 else PALETTE[label % len(PALETTE)]


def _as_matrix(data: Any, what: str) -> np.ndarray:
    arr = np.asarray(data, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, np.newaxis]
    if arr.ndim != 2:
        raise ValueError(f"{what} must be 1-D (T,) or 2-D (T, d), got shape {arr.shape}")
    return arr


def _labels_of(seg: Any, T: Optional[int] = None) -> np.ndarray:
    try:
        labels = np.asarray(seg.labels, dtype=np.int64).ravel()
    except AttributeError:
        raise TypeError(
            f"expected a pfcs.Segmentation (the result of pfcs.segment), got {type(seg).__name__}"
        ) from None
    if T is not None and len(labels) != T:
        raise ValueError(
            f"the demonstration has {T} samples but the segmentation has {len(labels)} labels; "
            "pass the same demonstration that was segmented"
        )
    return labels


def _runs(labels: np.ndarray) -> List[Tuple[int, int, int]]:
    """``(label, start, stop)`` runs of equal labels, stop exclusive."""
    T = len(labels)
    if T == 0:
        return []
    cuts = np.flatnonzero(np.diff(labels)) + 1
    starts = np.r_[0, cuts]
    stops = np.r_[cuts, T]
    return [(int(labels[a]), int(a), int(b)) for a, b in zip(starts, stops)]


def _truth(truth: Any, T: int, n_classes: Optional[int], what: str) -> Tuple[Optional[np.ndarray], np.ndarray]:
    """Ground truth as ``(labels or None, starts)``.

    ``truth`` is either per-sample labels (length ``T``; -1 = not scored) or the true
    segment starts (a shorter, strictly increasing sequence of sample indices).
    """
    arr = np.asarray(truth)
    if arr.ndim != 1 or arr.dtype.kind not in "iu" and not (
        arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr))
    ):
        raise ValueError(
            f"{what} must be a 1-D sequence of integers: per-sample labels of length T = {T}, "
            f"or the true segment starts; got shape {arr.shape}, dtype {arr.dtype}"
        )
    arr = arr.astype(np.int64)
    if len(arr) == T:
        if n_classes is not None and arr.size and (arr.max() >= n_classes or arr.min() < -1):
            raise ValueError(
                f"{what}: labels must be -1 (not scored) or class indices 0..{n_classes - 1}, "
                f"got values {arr.min()}..{arr.max()}"
            )
        starts = [a for lab, a, _ in _runs(arr) if lab >= 0]
        return arr, np.asarray(starts, dtype=np.int64)
    if len(arr) > T or (arr.size and (arr.min() < 0 or arr.max() >= T or np.any(np.diff(arr) <= 0))):
        raise ValueError(
            f"{what}: a sequence of length {len(arr)} is read as segment starts, which must be "
            f"strictly increasing sample indices in 0..{T - 1}; per-sample labels need length T = {T}"
        )
    return None, arr


def _template_list(subtasks: Any, names: Sequence[str]) -> List[np.ndarray]:
    if isinstance(subtasks, Mapping):
        keys = [str(k) for k in subtasks]
        if sorted(keys) == sorted(names):
            by_name = {str(k): v for k, v in subtasks.items()}
            values = [by_name[n] for n in names]
        else:
            values = list(subtasks.values())
    elif isinstance(subtasks, Sequence) and not isinstance(subtasks, (str, bytes)):
        values = list(subtasks)
    else:
        raise TypeError(
            f"subtasks must be a sequence of arrays or a mapping name -> array, got {type(subtasks).__name__}"
        )
    if len(values) != len(names):
        raise ValueError(f"got {len(values)} sub-task(s) but the segmentation has {len(names)}: {list(names)}")
    return [_as_matrix(v, f"sub-task {n!r}") for n, v in zip(names, values)]


def _axis_label(name: str, unit: Optional[str]) -> str:
    return f"{name} [{unit}]" if unit else name


def _style(ax: Any) -> None:
    ax.tick_params(labelsize=_FS_TICK)
    if getattr(ax, "name", "") == "3d":
        from matplotlib.ticker import MaxNLocator

        ax.tick_params(axis="z", labelsize=_FS_TICK)
        for a in (ax.xaxis, ax.yaxis, ax.zaxis):
            a.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))


def _new_figure(fig: Any, figsize: Tuple[float, float]) -> Any:
    if fig is not None:
        return fig
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")


def _legend_handles(labels_present: Sequence[int], names: Sequence[str], kind: str = "line") -> List[Any]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = []
    for i in labels_present:
        name = names[i] if i >= 0 else "unlabelled"
        if kind == "patch":
            handles.append(Patch(facecolor=_color(i), edgecolor="none", label=name))
        else:
            handles.append(Line2D([], [], color=_color(i), lw=2.5, label=name))
    return handles


def _top_legend(ax: Any, handles: List[Any], ncol: Optional[int] = None) -> Any:
    """A legend in one or two rows above ``ax``, outside the data."""
    n = len(handles)
    if ncol is None:
        ncol = n if n <= 7 else int(np.ceil(n / 2))
    return ax.legend(
        handles=handles,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        ncol=max(ncol, 1),
        fontsize=_FS_LEGEND,
        frameon=False,
        handlelength=1.6,
        columnspacing=1.2,
        borderaxespad=0.3,
    )


def _bottom_legend(fig: Any, ax: Any, handles: List[Any], ncol: int) -> Any:
    """A legend below everything in ``fig``, outside the data (``ax`` for old matplotlib)."""
    kw = dict(handles=handles, ncol=max(ncol, 1), fontsize=_FS_LEGEND, frameon=False,
              handlelength=1.6, columnspacing=1.4)  # fmt: skip
    try:
        return fig.legend(loc="outside lower center", **kw)
    except ValueError:  # matplotlib < 3.7 has no "outside" placement
        return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), **kw)


def _points(X: np.ndarray) -> Tuple[np.ndarray, int]:
    """Coordinates to draw: 1-D data against the sample index, else the first 2 or 3 dims."""
    d = X.shape[1]
    if d == 1:
        return np.column_stack([np.arange(len(X), dtype=np.float64), X[:, 0]]), 2
    if d == 2:
        return X, 2
    return X[:, :3], 3


def _line_collection(P: np.ndarray, colors: Sequence[Any], nd: int, **kw: Any) -> Any:
    segs = np.stack([P[:-1], P[1:]], axis=1)
    if nd == 3:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        return Line3DCollection(segs, colors=colors, **kw)
    from matplotlib.collections import LineCollection

    return LineCollection(segs, colors=colors, **kw)


def _set_limits(ax: Any, P: np.ndarray, nd: int, equal: bool, square: bool = False, zoom: float = 1.0) -> None:
    """Axis limits around ``P``; with ``equal`` one scale on all axes.

    2-D: ``square`` gives every axis the largest extent (a square panel, for the
    template row); otherwise equal scale is kept by adjusting the data limits so the
    axes fill their box. 3-D: the box aspect follows the extents (flat dimensions are
    stretched to at least 25 % of the largest so the box stays readable).
    """
    lo, hi = P.min(axis=0), P.max(axis=0)
    span = hi - lo
    big = float(span.max()) if span.size else 0.0
    if big == 0.0:
        span = np.ones_like(span)
        big = 1.0
    if nd == 2 and equal and not square:
        ax.autoscale_view()
        ax.set_aspect("equal", adjustable="datalim")
        return
    if square and equal:
        span = np.full_like(span, big)
    span = np.maximum(span, 0.02 * big)  # flat dimensions get a small extent
    mid = (lo + hi) / 2
    pad = 0.04 * span
    lo, hi = mid - span / 2 - pad, mid + span / 2 + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    if nd == 3:
        ax.set_zlim(lo[2], hi[2])
        aspect = tuple(np.maximum(span, 0.25 * big)) if equal else (4, 4, 3)
        try:
            ax.set_box_aspect(aspect, zoom=zoom)
        except TypeError:  # matplotlib < 3.6: no zoom
            ax.set_box_aspect(aspect)
    elif equal:
        ax.set_aspect("equal", adjustable="box")


def _check_fig_ax(fig: Any, ax: Any) -> None:
    if fig is not None and ax is not None:
        raise ValueError("pass either fig= or ax=, not both")


# ---------------------------------------------------------------------------
# trajectory


def trajectory(
    demo: Any,
    seg: Any,
    subtasks: Any = None,
    truth: Any = None,
    title: Optional[str] = None,
    *,
    fig: Any = None,
    ax: Any = None,
    dims_names: Optional[Sequence[str]] = None,
    unit: Optional[str] = "m",
    equal: Optional[bool] = None,
    view: Optional[Tuple[float, float]] = None,
    legend: bool = True,
) -> Any:
    """The demonstration as a 2-D or 3-D path coloured by segment, templates above it.

    Each step ``k -> k+1`` of the path is drawn in the colour of ``seg.labels[k]``
    (class ``i`` in ``class_colors(M)[i]``, unlabelled samples grey). A black dot marks
    the first sample. With ``subtasks``, a row of small panels above the path shows each
    template in its class colour (the paper's Figs. 3 and 5).

    Parameters
    ----------
    demo : array_like, shape (T, d) or (T,)
        The demonstration that was segmented. ``d == 2`` is drawn in 2-D, ``d >= 3`` in
        3-D (for ``d > 3`` the first three dimensions), ``d == 1`` against the sample
        index.
    seg : pfcs.Segmentation
        The result of :func:`pfcs.segment` for ``demo``.
    subtasks : sequence or mapping of array_like, optional
        The templates, as passed to :func:`pfcs.segment`; drawn above the path.
    truth : array_like of int, optional
        Ground truth: per-sample labels of length ``T`` (indices into ``seg.names``,
        -1 = not scored) or the true segment starts. The true boundaries (starts after
        the first) are marked on the path with white diamonds.
    title : str, optional
        Figure title; by default ``"<METRIC> segmentation (<mode>)"``. ``""`` for none.
    fig : matplotlib.figure.Figure or SubFigure, optional
        Draw into this (sub)figure; by default a new 7 x 5.6 in figure.
    ax : matplotlib.axes.Axes, optional
        Draw only the path into this axes (2-D, or 3-D with ``projection="3d"``); the
        template row then needs ``fig=`` instead, so ``subtasks`` must be None.
    dims_names : sequence of str, optional
        Axis names; default ``("x", "y", "z")`` (``("sample", "x")`` for 1-D data).
    unit : str or None, default "m"
        Unit appended to the axis labels, ``"x [m]"``; None for none.
    equal : bool, optional
        Equal scale on all axes, right for positions; by default True for ``d <= 3`` and
        False for ``d > 3`` (e.g. joint angles of very different ranges). Flat dimensions
        of 3-D data are stretched to at least 25 % of the largest so the box stays
        readable.
    view : (elev, azim), optional
        3-D viewing angles in degrees, for the path and the templates; default (25, -130).
    legend : bool, default True
        Draw the legend (class names, "unlabelled" when present, markers) below the figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (``ax.figure`` when ``ax`` was given).
    """
    _mpl()
    _check_fig_ax(fig, ax)
    X = _as_matrix(demo, "the demonstration")
    T = len(X)
    if T == 0:
        raise ValueError("the demonstration is empty")
    labels = _labels_of(seg, T)
    names = tuple(seg.names)
    M = len(names)
    templates = _template_list(subtasks, names) if subtasks is not None else None
    if templates is not None and ax is not None:
        raise ValueError(
            "the template row needs its own axes: pass fig= (a Figure or a SubFigure) instead of ax= "
            "when giving subtasks"
        )
    if templates is not None:
        for n, Y in zip(names, templates):
            if Y.shape[1] != X.shape[1]:
                raise ValueError(f"sub-task {n!r} has {Y.shape[1]} dimension(s), the demonstration {X.shape[1]}")
    truth_labels, truth_starts = (None, np.zeros(0, np.int64)) if truth is None else _truth(truth, T, M, "truth")

    P, nd = _points(X)
    if equal is None:
        equal = X.shape[1] <= 3
    if dims_names is None:
        dims_names = ("sample", "x") if X.shape[1] == 1 else ("x", "y", "z")
    dims_names = list(dims_names) + [f"dim {k}" for k in range(len(dims_names), nd)]
    units = [None, unit] if X.shape[1] == 1 else [unit] * nd
    projection = "3d" if nd == 3 else None
    if nd == 3:
        import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3-D projection)
    elev, azim = view if view is not None else (25.0, -130.0)

    if ax is not None:
        fig = ax.figure
        main = ax
        if nd == 3 and getattr(ax, "name", "") != "3d":
            raise ValueError("3-D data needs a 3-D axes: fig.add_subplot(projection='3d')")
    else:
        fig = _new_figure(fig, (7.0, 5.6) if templates is not None else (6.5, 5.0))
        if templates is not None and M > 0:
            gs = fig.add_gridspec(2, M, height_ratios=[1.0, 3.6])
            main = fig.add_subplot(gs[1, :], projection=projection)
            for i, (n, Y) in enumerate(zip(names, templates)):
                tax = fig.add_subplot(gs[0, i], projection=projection)
                tax.set_label(f"template {n}")
                Q, _ = _points(Y)
                if nd == 3:
                    tax.plot(Q[:, 0], Q[:, 1], Q[:, 2], color=_color(i), lw=1.4)
                    tax.scatter(Q[:1, 0], Q[:1, 1], Q[:1, 2], color="black", s=9, depthshade=False)
                    tax.view_init(elev=elev, azim=azim)
                    tax.set_zticklabels([])
                else:
                    tax.plot(Q[:, 0], Q[:, 1], color=_color(i), lw=1.6)
                    tax.plot(Q[:1, 0], Q[:1, 1], "o", color="black", ms=3)
                _set_limits(tax, Q, nd, equal, square=True, zoom=1.3)
                tax.set_xticks([])
                tax.set_yticks([])
                if nd == 3:
                    tax.set_zticks([])
                tax.set_title(n, fontsize=_FS_SMALL, color=_color(i), fontweight="bold", pad=2)
        else:
            main = fig.add_subplot(projection=projection)
    main.set_label("trajectory")

    colors = [_color(int(lab)) for lab in labels[:-1]]
    if T >= 2:
        coll = _line_collection(P, colors, nd, linewidths=1.8, capstyle="round")
        coll.set_gid("pfcs-trajectory")
        if nd == 3:
            main.add_collection3d(coll)
        else:
            main.add_collection(coll)
    handles = _legend_handles([i for i in range(M)] + ([-1] if np.any(labels < 0) else []), names)
    from matplotlib.lines import Line2D

    start_kw = dict(marker="o", color="black", ms=5, ls="none", zorder=5)
    if nd == 3:
        main.plot(P[:1, 0], P[:1, 1], P[:1, 2], **start_kw)
    else:
        main.plot(P[:1, 0], P[:1, 1], **start_kw)
    handles.append(Line2D([], [], label="start", **start_kw))
    b = truth_starts[truth_starts > 0]
    if b.size:
        tkw = dict(marker="D", mfc="white", mec="black", mew=1.2, ms=6, ls="none", zorder=6)
        if nd == 3:
            main.plot(P[b, 0], P[b, 1], P[b, 2], **tkw)
        else:
            main.plot(P[b, 0], P[b, 1], **tkw)
        handles.append(Line2D([], [], label="true boundary", **tkw))

    _set_limits(main, P, nd, equal, zoom=1.12)
    main.set_xlabel(_axis_label(dims_names[0], units[0]), fontsize=_FS_LABEL)
    main.set_ylabel(_axis_label(dims_names[1], units[1]), fontsize=_FS_LABEL)
    if nd == 3:
        main.set_zlabel(_axis_label(dims_names[2], units[2]), fontsize=_FS_LABEL)
        main.view_init(elev=elev, azim=azim)
        main.zaxis.labelpad = 8
    else:
        main.grid(True, lw=0.4, alpha=0.5)
    _style(main)
    if legend:
        n = len(handles)
        _bottom_legend(fig, main, handles, ncol=n if n <= 8 else int(np.ceil(n / 2)))
    if title is None:
        title = f"{str(seg.metric).upper()} segmentation ({seg.mode})"
    if title:
        fig.suptitle(title, fontsize=_FS_TITLE)
    return fig


# ---------------------------------------------------------------------------
# timeline


def timeline(
    demo: Any,
    seg: Any,
    truth_labels: Any = None,
    names: Optional[Sequence[str]] = None,
    dims_names: Sequence[str] = ("x", "y", "z"),
    gripper: Any = None,
    *,
    fig: Any = None,
    unit: Optional[str] = "m",
    gripper_label: str = "gripper [m]",
    title: Optional[str] = None,
) -> Any:
    """Every dimension over time, with predicted and true segments (the paper's Fig. 4).

    One panel per dimension (stacked, shared sample axis), tinted in the colour of the
    predicted segment; an optional gripper panel; at the bottom a band panel with the
    predicted segments and, below them, the ground truth. True segment starts are dashed
    vertical lines through all panels. The legend with the class names sits above.

    Parameters
    ----------
    demo : array_like, shape (T, d) or (T,)
        The demonstration that was segmented.
    seg : pfcs.Segmentation
        The result of :func:`pfcs.segment` for ``demo``.
    truth_labels : array_like of int, optional
        Ground truth: per-sample labels of length ``T`` (indices into ``names``, -1 =
        not scored), e.g. from :func:`pfcs.evaluate.labels_from_segments`, drawn as a
        second band row; or only the true segment starts, drawn as vertical lines.
    names : sequence of str, optional
        Class names for the legend, indexed like the labels; default ``seg.names``.
    dims_names : sequence of str, default ("x", "y", "z")
        Names of the dimensions; missing ones are called ``"dim k"``.
    gripper : array_like, shape (T,) or (T, 1), optional
        Gripper opening per sample, drawn in its own panel.
    fig : matplotlib.figure.Figure or SubFigure, optional
        Draw into this (sub)figure; by default a new one, 7 in wide.
    unit : str or None, default "m"
        Unit of the dimensions, appended to their labels (``"x [m]"``); None for none.
    gripper_label : str, default "gripper [m]"
        Label of the gripper panel (the Fetch gripper position is in metres).
    title : str, optional
        Figure title; by default none.

    Returns
    -------
    matplotlib.figure.Figure
        Axes, top to bottom: ``"dim 0"`` .. ``"dim d-1"``, ``"gripper"`` (if given),
        ``"segments"``.
    """
    _mpl()
    X = _as_matrix(demo, "the demonstration")
    T, d = X.shape
    if T == 0:
        raise ValueError("the demonstration is empty")
    labels = _labels_of(seg, T)
    names = tuple(seg.names if names is None else names)
    M = len(names)
    if labels.size and labels.max() >= M:
        raise ValueError(f"labels go up to {labels.max()} but only {M} name(s) were given: {list(names)}")
    tl, tstarts = (None, np.zeros(0, np.int64)) if truth_labels is None else _truth(truth_labels, T, M, "truth_labels")
    g = None
    if gripper is not None:
        g = np.asarray(gripper, dtype=np.float64).reshape(len(gripper), -1)
        if g.shape != (T, 1):
            raise ValueError(f"gripper must have shape (T,) or (T, 1) with T = {T}, got {np.shape(gripper)}")
        g = g[:, 0]
    dims_names = list(dims_names)[:d] + [f"dim {k}" for k in range(len(dims_names), d)]

    n_sig = d + (g is not None)
    fig = _new_figure(fig, (7.0, 1.05 * n_sig + 1.5))
    band_h = 0.55 if tl is not None else 0.32
    gs = fig.add_gridspec(n_sig + 1, 1, height_ratios=[1.0] * n_sig + [band_h])
    axes = []
    for r in range(n_sig + 1):
        a = fig.add_subplot(gs[r, 0], sharex=axes[0] if axes else None)
        axes.append(a)
    sample = np.arange(T)
    runs = _runs(labels)
    # extend spans by half a sample so adjacent runs meet without gaps
    for r in range(n_sig):
        a = axes[r]
        if r < d:
            a.set_label(f"dim {r}")
            a.plot(sample, X[:, r], color=_SIGNAL_COLOR, lw=1.0)
            a.set_ylabel(_axis_label(dims_names[r], unit), fontsize=_FS_LABEL)
        else:
            a.set_label("gripper")
            a.plot(sample, g, color=_SIGNAL_COLOR, lw=1.0)
            a.set_ylabel(gripper_label, fontsize=_FS_LABEL)
        for lab, s0, s1 in runs:
            if lab >= 0:
                a.axvspan(s0 - 0.5, s1 - 0.5, color=_color(lab), alpha=_BAND_ALPHA, lw=0, zorder=0)
        for s in tstarts[tstarts > 0]:
            a.axvline(s, color=_TRUTH_COLOR, ls="--", lw=0.9, zorder=1)
        a.margins(x=0)
        a.grid(True, axis="y", lw=0.4, alpha=0.5)
        a.tick_params(labelbottom=False)
        _style(a)

    band = axes[-1]
    band.set_label("segments")
    rows = [("predicted", labels)] + ([("truth", tl)] if tl is not None else [])
    for k, (_, labs) in enumerate(rows):
        y = len(rows) - 1 - k
        for lab, s0, s1 in _runs(labs):
            band.broken_barh([(s0 - 0.5, s1 - s0)], (y - 0.4, 0.8), facecolors=_color(lab), edgecolor="none")
    for s in tstarts[tstarts > 0]:
        band.axvline(s, color=_TRUTH_COLOR, ls="--", lw=0.9)
    band.set_ylim(-0.5, len(rows) - 0.5)
    band.set_yticks(range(len(rows)))
    band.set_yticklabels([r[0] for r in rows][::-1], fontsize=_FS_TICK)
    band.tick_params(axis="y", length=0)
    for sp in ("top", "right", "left"):
        band.spines[sp].set_visible(False)
    band.set_xlim(-0.5, T - 0.5)
    band.set_xlabel("sample", fontsize=_FS_LABEL)
    _style(band)

    from matplotlib.lines import Line2D

    present = set(int(v) for v in np.unique(labels))
    if tl is not None:
        present |= set(int(v) for v in np.unique(tl))
    handles = _legend_handles(list(range(M)) + ([-1] if -1 in present else []), names, kind="patch")
    if tstarts[tstarts > 0].size:
        handles.append(Line2D([], [], color=_TRUTH_COLOR, ls="--", lw=0.9, label="true start"))
    _top_legend(axes[0], handles)
    if title:
        fig.suptitle(title, fontsize=_FS_TITLE)
    fig.align_ylabels(axes)
    return fig


# ---------------------------------------------------------------------------
# curves


def curves(
    seg: Any,
    *,
    fig: Any = None,
    names: Optional[Sequence[str]] = None,
    title: Optional[str] = None,
) -> Any:
    """The similarity curves and the score matrix Q, with the chosen segments marked.

    Top: each sub-task's similarity curve ``s_n`` over the offset ``n`` (the first sample
    of the window). Bottom: ``Q[:, i]`` over the sample index, the predicted segments as
    tinted bands. For every segment the best window of its sub-task covering it (whose
    similarity is ``Segment.score``) is marked on its curve with a star.

    Parameters
    ----------
    seg : pfcs.Segmentation
        The result of :func:`pfcs.segment`.
    fig : matplotlib.figure.Figure or SubFigure, optional
        Draw into this (sub)figure; by default a new 7 x 4.6 in figure.
    names : sequence of str, optional
        Class names for the legend; default ``seg.names``.
    title : str, optional
        Figure title; by default ``"<METRIC> similarity (<mode>)"``. ``""`` for none.

    Returns
    -------
    matplotlib.figure.Figure
        Axes ``"similarity"`` (top) and ``"scores"`` (bottom), sharing the sample axis.
    """
    _mpl()
    if getattr(seg, "metric", None) == "warp":
        raise ValueError(
            "metric='warp' aligns whole sub-tasks and has no similarity curves or scores; "
            "plot it with pfcs.plot.timeline or pfcs.plot.trajectory"
        )
    labels = _labels_of(seg)
    T = len(labels)
    cs = [np.asarray(c, dtype=np.float64).ravel() for c in seg.curves]
    Q = np.asarray(seg.scores, dtype=np.float64)
    names = tuple(seg.names if names is None else names)
    M = len(cs)
    if len(names) != M or Q.shape != (T, M):
        raise ValueError(
            f"inconsistent segmentation: {len(names)} name(s), {M} curve(s), scores of shape {Q.shape} for T = {T}"
        )
    fig = _new_figure(fig, (7.0, 4.6))
    ax_s = fig.add_subplot(2, 1, 1)
    ax_q = fig.add_subplot(2, 1, 2, sharex=ax_s)
    ax_s.set_label("similarity")
    ax_q.set_label("scores")

    for lab, s0, s1 in _runs(labels):
        if lab >= 0:
            ax_q.axvspan(s0 - 0.5, s1 - 0.5, color=_color(lab), alpha=_BAND_ALPHA, lw=0, zorder=0)
    k = np.arange(T)
    for i, c in enumerate(cs):
        ax_s.plot(np.arange(len(c)), c, color=_color(i), lw=0.8, alpha=0.85, label=names[i])
        ax_q.plot(k, Q[:, i], color=_color(i), lw=1.1, label=names[i])
    star = dict(marker="*", ms=11, mec="black", mew=0.7, ls="none", zorder=5)
    for lab, s0, s1 in _runs(labels):
        if lab < 0 or lab >= M or len(cs[lab]) == 0:
            continue
        c = cs[lab]
        t_i = T - len(c) + 1
        lo, hi = max(0, s0 - t_i + 1), min(len(c) - 1, s1 - 1)
        if hi < lo:
            continue
        n = lo + int(np.argmax(c[lo : hi + 1]))
        ax_s.plot([n], [c[n]], color=_color(lab), **star)
        ax_s.hlines(c[n], n, n + t_i - 1, color=_color(lab), lw=2.5, alpha=0.9, zorder=4)

    metric = str(seg.metric).upper()
    ax_s.set_ylabel("similarity $s_n$", fontsize=_FS_LABEL)
    ax_q.set_ylabel("score $Q$", fontsize=_FS_LABEL)
    ax_s.set_xlabel("offset $n$ [sample]", fontsize=_FS_LABEL)
    ax_q.set_xlabel("sample", fontsize=_FS_LABEL)
    for a in (ax_s, ax_q):
        a.grid(True, lw=0.4, alpha=0.5)
        a.margins(x=0)
        _style(a)
    ax_s.set_xlim(-0.5, T - 0.5)
    fig.align_ylabels([ax_s, ax_q])

    from matplotlib.lines import Line2D

    handles = _legend_handles(list(range(M)), names)
    handles.append(Line2D([], [], color="0.5", label="chosen window", **star))
    _top_legend(ax_s, handles)
    if title is None:
        title = f"{metric} similarity ({seg.mode})"
    if title:
        fig.suptitle(title, fontsize=_FS_TITLE)
    return fig


# ---------------------------------------------------------------------------
# save

_SAVE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}


def save(fig: Any, path: Any, *, dpi: int = 200, **savefig_kw: Any) -> Path:
    """Write a figure to ``path``, as PNG, PDF or SVG by its suffix.

    Parent directories are created. PNGs are written at ``dpi`` (200) dots per inch;
    the bounding box is trimmed to the drawn content.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, e.g. from :func:`trajectory`.
    path : str or os.PathLike
        Output file; the suffix (``.png``, ``.pdf``, ``.svg``) selects the format.
    dpi : int, default 200
        Resolution of raster output.
    **savefig_kw
        Passed on to :meth:`matplotlib.figure.Figure.savefig`.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    _mpl()
    p = Path(path)
    fmt = _SAVE_FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ValueError(
            f"cannot tell the format of {str(p)!r} from its suffix; use one of {', '.join(_SAVE_FORMATS)}"
        )
    if not hasattr(fig, "savefig"):
        raise TypeError(f"expected a matplotlib Figure, got {type(fig).__name__}")
    p.parent.mkdir(parents=True, exist_ok=True)
    kw = {"bbox_inches": "tight", "pad_inches": 0.05, "facecolor": "white"}
    kw.update(savefig_kw)
    fig.savefig(p, format=fmt, dpi=dpi, **kw)
    return p
