"""The warped chain online: segments of a recording as it arrives.

:class:`WarpStream` runs the default method's programme (``metric="warp"``, the default
features) one sample at a time, on the core's ``pfcs_core::WarpStream``: push the rows of a
recording as they come (from a robot's driver, a ROS subscriber, a file being written), and
each segment is returned once no continuation of the recording can change it.
:meth:`WarpStream.finish` ends the recording and returns the rest.

What it returns, pushed in any chunks, is what ``pfcs.segment(recording, subtasks,
order=...)`` returns offline with the order known, or with ``mode="repeat"`` (the same
segments; the stream gives no confidences, which need the
whole recording). With the order unknown it solves the chain exactly, as offline, up to 12
sub-tasks. ``max_delay`` bounds how long a segment may wait (fixed-lag decoding), at the
price of optimality.
"""

from __future__ import annotations

from typing import Any, List, Mapping, Optional, Sequence

import numpy as np

from . import _memory, _pfcs
from .segment import Segment, _choice, _max_advance, _order_indices, _stride, _subtask_arrays, _template_names, as_matrix

__all__ = ["WarpStream"]


class WarpStream:
    """The warped chain of ``subtasks`` over a recording pushed piece by piece.

    Parameters
    ----------
    subtasks : mapping name -> array_like, or sequence of array_like
        As for :func:`pfcs.segment`: one ``(t_i, D)`` demonstration per sub-task, a list of
        several, or channel mappings (name -> ``(t_i, d_c)`` array, e.g. ``position`` and
        ``gripper_log``), whose channels are then laid side by side in sorted name order.
    mode : {"subset", "once", "repeat"}, optional
        As for :func:`pfcs.segment` (default ``"subset"``: each sub-task at most once).
    order : sequence of names, optional
        The order the sub-tasks are performed in, if known (``subset`` and ``once``).
    stride : int, optional
        Samples per block (default: the automatic rule, as offline).
    max_advance : int or math.inf, optional
        As for :func:`pfcs.segment`.
    features : {"auto", "raw"}, optional
        ``"auto"`` (default): each channel kept or differenced and scaled as decided from
        the templates, every pushed sample transformed as it arrives.
    max_delay : int, optional
        Emit every segment at most ``max_delay + stride - 1`` samples after its stop
        (fixed-lag decoding; the result may then differ from the exact one). Default: exact.

    Examples
    --------
    >>> import numpy as np, pfcs
    >>> t = np.linspace(0, 1, 60)
    >>> right, up = np.c_[t, 0 * t], np.c_[0 * t, t]
    >>> stream = pfcs.WarpStream({"right": right, "up": up}, order=["right", "up"])
    >>> recording = np.r_[right, up + [1, 0]]
    >>> final = [s for chunk in np.array_split(recording, 6) for s in stream.push(chunk)]
    >>> [(s.name, s.start, s.stop) for s in final + stream.finish()]
    [('right', 0, 60), ('up', 60, 120)]
    """

    def __init__(
        self,
        subtasks: Any,
        *,
        mode: Optional[str] = None,
        order: Optional[Sequence[str]] = None,
        stride: Optional[int] = None,
        max_advance: Any = None,
        features: Optional[str] = None,
        max_delay: Optional[int] = None,
    ) -> None:
        from .channels import _samples, _subtask_items, column_slices, combine
        from .features import FEATURES

        mode = _choice("subset" if mode is None else mode, tuple(_pfcs.OCCURRENCES), "mode")
        features = _choice("auto" if features is None else features, FEATURES, "features")
        if max_delay is not None and (
            isinstance(max_delay, bool) or not isinstance(max_delay, (int, np.integer)) or max_delay < 0
        ):
            raise ValueError(f"max_delay must be a non-negative integer (samples), got {max_delay!r}")
        # channel mappings: laid side by side in sorted name order, as pfcs.segment does
        # (unscaled: the default features scale each channel after its features)
        items, _ = _subtask_items(subtasks)
        first = _samples(*items[0])[0][0] if items else None
        self._channels: Optional[List[str]] = None
        groups = None
        if isinstance(first, Mapping):
            _, subtasks, _ = combine(first, subtasks, scaled=False)
            slices = column_slices(first)
            self._channels = list(slices)
            groups = [(g.start, g.stop) for g in slices.values()]
        names, ys, owner, named = _subtask_arrays(subtasks)
        self.names = names
        classes = None if order is None else _order_indices(order, names, mode)
        self._stream = _pfcs.WarpStream(
            ys, owner, _template_names(names, owner, named), mode, _stride(stride), classes,
            _max_advance(max_advance), features, groups, None if max_delay is None else int(max_delay),
            _memory.limit(),
        )

    @property
    def dims(self) -> int:
        """The columns a pushed row has (channels side by side, in sorted name order)."""
        return self._stream.dims

    @property
    def stride(self) -> int:
        """Samples per block."""
        return self._stream.stride

    @property
    def samples_seen(self) -> int:
        """Samples pushed since the stream began or since the last :meth:`finish`."""
        return self._stream.samples_seen

    def push(self, samples: Any) -> List[Segment]:
        """Push the next rows (``(n, D)``, one row ``(D,)``, or a channel mapping of
        ``(n, d_c)`` arrays, a 1-D array there being one column); returns the segments
        that became final, in order.

        A row with a NaN or inf, or of the wrong width, raises ``ValueError`` (the rows
        before it are pushed)."""
        if isinstance(samples, Mapping):
            if self._channels is None:
                raise ValueError("this stream's sub-tasks are plain arrays: push arrays, not channel mappings")
            missing = [c for c in self._channels if c not in samples]
            extra = [c for c in samples if c not in self._channels]
            if missing or extra:
                raise ValueError(f"push the stream's channels {self._channels}; missing {missing}, unknown {extra}")
            parts = [as_matrix(samples[c], f"the pushed channel {c!r}") for c in self._channels]
            if len({len(p) for p in parts}) > 1:
                raise ValueError(f"the channels pushed together need one length each, got {[len(p) for p in parts]}")
            x = np.ascontiguousarray(np.concatenate(parts, axis=1))
        else:
            x = np.asarray(samples)
            x = as_matrix(x[None, :] if x.ndim == 1 else x, "the pushed samples")  # a 1-D push is one row
        return self._segments(self._stream.push(x))

    def finish(self) -> List[Segment]:
        """End the recording: the segments not yet returned. The stream is then empty and
        takes the next recording from sample 0. With nothing pushed since the stream began
        or since the last finish there is no recording to end: ``ValueError``."""
        return self._segments(self._stream.finish())

    def _segments(self, rows: list) -> List[Segment]:
        return [Segment(cls, self.names[cls], start, stop, 0.0 - cost) for cls, _tpl, start, stop, cost in rows]
