"""Multi-channel demonstrations: several signals of one recording on one clock.

A robot recording has more than one signal: the end-effector position, the orientation,
the joint angles, the gripper. :class:`Demonstration` holds them side by side -- an
ordered, read-only mapping channel name -> float64 ``(T, d_c)`` array, every channel with
the same ``T`` samples on one clock, plus optional time stamps. :func:`combine` turns a
demonstration and its sub-task templates into the plain ``(T, D)`` matrices the
segmentation takes, by one scale per channel taken from the templates (the *spread
rule*, see :func:`combine`).

The resampling primitives that put channels recorded on different clocks onto one
(:func:`resample_linear`, :func:`resample_hold`, :func:`resample_quaternion`,
:func:`continuous_quaternions`) are here too; :func:`pfcs.io.load_channels` uses them to
read Fetch recorder ``.h5`` files.

>>> import numpy as np
>>> from pfcs.channels import Demonstration, combine
>>> demo = Demonstration({"position": np.zeros((5, 3)), "gripper": np.ones((5, 1))})
>>> demo.names, demo.n_samples, demo.dims
(('position', 'gripper'), 5, {'position': 3, 'gripper': 1})
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any, Dict, Iterator, List, Optional, Tuple

import numpy as np

from . import _memory, _pfcs

__all__ = [
    "Demonstration",
    "combine",
    "channel_scales",
    "column_slices",
    "resample_linear",
    "resample_hold",
    "resample_quaternion",
    "continuous_quaternions",
]


def _channel_array(name: str, value: Any, where: str) -> np.ndarray:
    """One channel as a read-only float64 C-contiguous ``(T, d)`` array, or a clear error."""
    try:
        arr = np.asarray(value)
    except ValueError as e:  # ragged nested lists
        raise ValueError(f"{where}channel {name!r} is not a rectangular array ({e}); every row needs the same length") from None
    if arr.dtype.kind not in "biuf":
        raise TypeError(
            f"{where}channel {name!r} must be numeric (float or integer), got dtype {arr.dtype}; "
            "convert it with np.asarray(x, dtype=float)"
            + (" (complex data: pass x.real or np.abs(x) explicitly)" if arr.dtype.kind == "c" else "")
        )
    if arr.ndim != 2:
        hint = (
            f"; a 1-D signal of {arr.shape[0]} samples is one column: pass x[:, None] (or x.reshape(-1, 1))"
            if arr.ndim == 1
            else "; rows are samples: reshape it, e.g. x.reshape(len(x), -1)"
            if arr.ndim > 2
            else ""
        )
        raise ValueError(f"{where}channel {name!r} must be 2-D (T, d) with samples as rows, got shape {arr.shape}{hint}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{where}channel {name!r} is empty (shape {arr.shape}); every channel needs at least one sample and one column")
    limit = _memory.limit()
    need = 9 * arr.size  # the float64 copy and the finiteness mask
    if limit is not None and need > limit:
        raise MemoryError(
            f"{where}channel {name!r} ({arr.shape[0]} samples x {arr.shape[1]} columns) needs {need} bytes "
            f"({need / 2**30:.1f} GiB: a float64 copy and its finiteness check), more than the memory available "
            f"({limit / 2**30:.1f} GiB); split the demonstration into pieces and segment each"
        )
    out = np.array(arr, dtype=np.float64, order="C", copy=True)
    bad = np.argwhere(~np.isfinite(out))
    if bad.size:
        row, col = bad[0]
        raise ValueError(
            f"{where}channel {name!r} has {len(bad)} non-finite value(s) (NaN or inf), the first "
            f"{out[row, col]} at row {row}, column {col}; remove or interpolate them first "
            "(e.g. np.interp over the finite samples of that column)"
        )
    out.setflags(write=False)
    return out


class Demonstration(Mapping):
    """An ordered, read-only mapping channel name -> float64 ``(T, d_c)`` array on one clock.

    Every channel has the same number of samples ``T`` (row ``n`` of every channel is the
    same instant); the number of columns ``d_c`` may differ per channel. The arrays are
    copied on construction and made read-only, so a Demonstration never changes.

    Parameters
    ----------
    channels : mapping of str to array_like
        Channel name -> ``(T, d_c)`` numeric array, in the order to keep. Integer and
        float32 data are converted to float64 exactly.
    time : array_like, shape (T,), optional
        Time stamps in seconds, one per sample, non-decreasing (repeated stamps are
        allowed: some recorders repeat samples).

    Raises
    ------
    ValueError
        No channels; a channel that is not 2-D (a 1-D signal must be passed as ``x[:, None]``),
        empty, or has NaN/inf (the message names the channel, the first bad row and column);
        channels with different ``T`` (the message lists every channel's length); bad
        ``time``.
    TypeError
        A non-string channel name, or non-numeric data.

    Examples
    --------
    >>> import numpy as np
    >>> d = Demonstration({"xyz": np.zeros((4, 3)), "grip": np.ones((4, 1))}, time=[0.0, 0.1, 0.2, 0.3])
    >>> d["grip"].shape, len(d), d.n_samples
    ((4, 1), 2, 4)
    """

    __slots__ = ("_channels", "_time", "_n")

    def __init__(self, channels: Mapping, time: Any = None) -> None:
        if isinstance(channels, Demonstration) and time is None:
            time = channels.time
        if not isinstance(channels, Mapping):
            raise TypeError(
                f"a Demonstration is built from a mapping channel name -> (T, d) array, got {type(channels).__name__}; "
                "for one array use {'position': X}"
            )
        if not channels:
            raise ValueError("a Demonstration needs at least one channel, got an empty mapping")
        arrays: Dict[str, np.ndarray] = {}
        for name, value in channels.items():
            if not isinstance(name, str) or not name:
                raise TypeError(f"channel names must be non-empty strings, got {name!r}")
            arrays[name] = _channel_array(name, value, "")
        lengths = {n: a.shape[0] for n, a in arrays.items()}
        if len(set(lengths.values())) > 1:
            shown = ", ".join(f"{n!r}: {t}" for n, t in lengths.items())
            raise ValueError(
                f"the channels of a Demonstration must have the same number of samples (rows on one clock), got {shown}; "
                "resample them onto one clock first (pfcs.channels.resample_linear / resample_hold, or "
                "pfcs.io.load_channels for Fetch .h5 files)"
            )
        n = next(iter(lengths.values()))
        t: Optional[np.ndarray] = None
        if time is not None:
            t = np.array(time, dtype=np.float64, copy=True)
            if t.ndim != 1 or t.shape[0] != n:
                raise ValueError(f"time must have shape ({n},), one stamp per sample, got shape {t.shape}")
            if not np.all(np.isfinite(t)):
                raise ValueError(f"time has non-finite value(s) at row {int(np.argmax(~np.isfinite(t)))}; time stamps must be finite")
            back = np.flatnonzero(np.diff(t) < 0)
            if back.size:
                i = int(back[0]) + 1
                raise ValueError(
                    f"time goes backwards at row {i} ({t[i - 1]!r} -> {t[i]!r}); time stamps must be non-decreasing "
                    "(sort the samples by time first)"
                )
            t.setflags(write=False)
        object.__setattr__(self, "_channels", MappingProxyType(arrays))
        object.__setattr__(self, "_time", t)
        object.__setattr__(self, "_n", n)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Demonstration is immutable; build a new one (cannot set {name!r})")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"Demonstration is immutable (cannot delete {name!r})")

    @classmethod
    def from_dict(cls, channels: Mapping, time: Any = None) -> "Demonstration":
        """Build from a dict channel name -> ``(T, d_c)`` array (same as the constructor)."""
        return cls(channels, time)

    # Mapping protocol
    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._channels[name]
        except KeyError:
            raise KeyError(f"no channel {name!r}; the channels are: {', '.join(self._channels)}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._channels)

    def __len__(self) -> int:
        return len(self._channels)

    @property
    def names(self) -> Tuple[str, ...]:
        """The channel names, in order."""
        return tuple(self._channels)

    @property
    def n_samples(self) -> int:
        """``T``, the number of samples of every channel."""
        return self._n

    @property
    def dims(self) -> Dict[str, int]:
        """Channel name -> number of columns ``d_c``."""
        return {n: a.shape[1] for n, a in self._channels.items()}

    @property
    def time(self) -> Optional[np.ndarray]:
        """Time stamps in seconds, shape ``(T,)``, or None."""
        return self._time

    def select(self, names: Sequence[str]) -> "Demonstration":
        """A Demonstration with only the channels `names`, in that order (same clock)."""
        if isinstance(names, str):
            names = [names]
        missing = [n for n in names if n not in self._channels]
        if missing:
            raise KeyError(f"no channel(s) {', '.join(map(repr, missing))}; the channels are: {', '.join(self._channels)}")
        return Demonstration({n: self._channels[n] for n in names}, self._time)

    def to_array(self) -> np.ndarray:
        """The channels side by side, unscaled, as one ``(T, sum d_c)`` array in channel order."""
        return np.concatenate(list(self._channels.values()), axis=1)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Demonstration):
            return NotImplemented
        if self.names != other.names or (self._time is None) != (other._time is None):
            return False
        if self._time is not None and not np.array_equal(self._time, other._time):
            return False
        return all(np.array_equal(a, other._channels[n]) for n, a in self._channels.items())

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        chans = ", ".join(f"{n}: {a.shape[1]}" for n, a in self._channels.items())
        span = ""
        if self._time is not None and self._n > 1:
            span = f", {self._time[-1] - self._time[0]:.6g} s"
        return f"Demonstration(T={self._n}{span}, channels={{{chans}}})"

    def __reduce__(self):
        return (Demonstration, (dict(self._channels), self._time))


# ---------------------------------------------------------------------------
# combining channels


def _as_demonstration(value: Any, where: str) -> Demonstration:
    if isinstance(value, Demonstration):
        return value
    try:
        return Demonstration(value)
    except (ValueError, TypeError) as e:
        raise type(e)(f"{where}: {e}") from None


def _is_channel_mapping(value: Any) -> bool:
    return isinstance(value, Mapping)


def _samples(name: str, value: Any) -> Tuple[List[Any], bool]:
    """The samples of one sub-task entry and whether it was a list of them."""
    if isinstance(value, (list, tuple)):
        if not value:
            raise ValueError(f"sub-task {name!r} is an empty list; give at least one demonstration of it")
        return list(value), True
    return [value], False


def _subtask_items(subtasks: Any) -> Tuple[List[Tuple[str, Any]], bool]:
    if isinstance(subtasks, Mapping):
        return [(str(k), v) for k, v in subtasks.items()], True
    if isinstance(subtasks, np.ndarray) or not isinstance(subtasks, Sequence) or isinstance(subtasks, (str, bytes)):
        raise TypeError(
            "subtasks must be a mapping name -> sub-task (or a sequence of sub-tasks), "
            f"got {type(subtasks).__name__}"
        )
    return [(str(i), v) for i, v in enumerate(subtasks)], False


def _label(name: str, k: int, listed: bool) -> str:
    return f"sub-task {name!r}" + (f" (demonstration {k})" if listed else "")


def column_slices(demo: Mapping) -> Dict[str, slice]:
    """Where each channel's columns are in the matrices :func:`combine` returns.

    Channels are laid out in sorted name order (the fixed order of :func:`combine`).

    >>> import numpy as np
    >>> column_slices({"position": np.zeros((2, 3)), "gripper": np.zeros((2, 1))})
    {'gripper': slice(0, 1, None), 'position': slice(1, 4, None)}
    """
    d = demo if isinstance(demo, Demonstration) else _as_demonstration(demo, "the demonstration")
    out: Dict[str, slice] = {}
    start = 0
    for n in sorted(d.names):
        out[n] = slice(start, start + d.dims[n])
        start += d.dims[n]
    return out


def channel_scales(templates: Sequence[Mapping]) -> Dict[str, float]:
    """The spread of every channel over the sub-task templates (the scales of :func:`combine`).

    For channel ``c`` all rows of ``c`` of all templates are pooled into one ``(N, d_c)``
    set ``P``; the spread is ``sqrt(mean_n ||P_n - mean(P)||^2)``, the root-mean-square
    distance of a sample to the pooled per-column mean. A spread of 0 (the channel is
    constant over every template) becomes 1. Keys in sorted name order.
    """
    demos = [t if isinstance(t, Demonstration) else _as_demonstration(t, f"template {i}") for i, t in enumerate(templates)]
    if not demos:
        raise ValueError("channel_scales needs at least one template")
    out: Dict[str, float] = {}
    for c in sorted(demos[0].names):
        P = np.concatenate([d[c] for d in demos], axis=0)
        spread = math.sqrt(float(np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=1))))
        out[c] = spread if spread > 0 and math.isfinite(spread) else 1.0
    return out


def combine(demo: Any, subtasks: Any, *, scaled: bool = True) -> Tuple[Any, Any, Dict[str, float]]:
    """Turn a multi-channel demonstration and its sub-tasks into plain ``(T, D)`` matrices.

    Parameters
    ----------
    demo : ndarray, Mapping or Demonstration
        The full-task demonstration: a plain array, or channel name -> ``(T, d_c)`` array.
    subtasks : mapping name -> sub-task (or a sequence of sub-tasks)
        Each sub-task is an array, a Mapping / Demonstration of channels, or a list of
        those (several demonstrations of the same sub-task; all of them enter the scales).
    scaled : bool, default True
        False: the channels side by side as they are (every scale 1), for a caller that
        scales them itself (the default warp scales each channel after its features).

    Returns
    -------
    X : ndarray, shape (T, D)
        The demonstration with every channel divided by its scale, channels side by side
        in sorted name order (see :func:`column_slices`).
    subtasks_out : dict (or list)
        The same structure as `subtasks` (a list stays a list) with plain float64
        ``(t, D)`` arrays, scaled and laid out like `X`.
    scales : dict of str to float
        Channel -> the scale it was divided by, in sorted name order.

    If `demo` and every sub-task are plain arrays they are returned unchanged (the same
    objects, sub-tasks in a new dict or list) with ``scales == {}``.

    Notes
    -----
    **The spread rule.** Each channel ``c`` is divided by *one* number, its spread in the
    templates: all samples of ``c`` in all sub-task demonstrations are pooled, and the
    spread is the root-mean-square distance of a sample to their per-column mean,
    ``s_c = sqrt(mean_n ||y_n - mean(y)||^2)``. The same ``s_c`` divides the demonstration
    and every template. No value has to be chosen:

    * it is fixed by the data, and by the templates only -- the part of the input that
      describes the sub-tasks -- so the demonstration being segmented does not change
      how its channels are weighted;
    * it makes the result independent of units: multiplying a channel by ``k`` (metres
      to millimetres, radians to degrees) multiplies ``s_c`` by ``k`` and the scaled data
      is the same to rounding, so the labels are the same;
    * one scale per channel (not per column) keeps each channel's geometry: ``x y z``
      stay isotropic, a quaternion stays on its sphere up to a common factor;
    * after scaling every channel's typical variation within the sub-tasks is 1, so no
      channel dominates the metrics merely because of its units or its number range.

    If a channel does not vary at all in the templates (``s_c = 0``, e.g. a gripper that
    never moves during the sub-tasks) its scale is 1: the data then gives no unit to
    measure the channel in, and it is left as it is.

    Columns are concatenated in sorted channel-name order, so the order of the keys in
    the mappings does not matter. Every sub-task (and every demonstration in a list) must
    have exactly the demonstration's channels, each with the same number of columns.

    Raises
    ------
    ValueError
        Missing or extra channels (named), a channel with a different number of columns,
        an invalid channel (see :class:`Demonstration`), an empty list of demonstrations.
    TypeError
        An array mixed with channel mappings.

    Examples
    --------
    >>> import numpy as np
    >>> demo = {"position": np.array([[0.0], [2.0], [4.0]]), "gripper": np.array([[0.0], [1.0], [1.0]])}
    >>> sub = {"a": {"position": np.array([[0.0], [2.0]]), "gripper": np.array([[0.0], [1.0]])}}
    >>> X, subs, scales = combine(demo, sub)
    >>> scales
    {'gripper': 0.5, 'position': 1.0}
    >>> X.tolist()
    [[0.0, 0.0], [2.0, 2.0], [2.0, 4.0]]
    """
    items, named = _subtask_items(subtasks)
    demo_is_map = _is_channel_mapping(demo)
    flat: List[Tuple[str, int, bool, Any]] = []
    for name, value in items:
        samples, listed = _samples(name, value)
        for k, s in enumerate(samples):
            flat.append((name, k, listed, s))
    maps = [_is_channel_mapping(s) for *_, s in flat]
    if not demo_is_map and not any(maps):
        out = {n: v for n, v in items} if named else [v for _, v in items]
        return demo, out, {}
    if not demo_is_map:
        raise TypeError(
            "the demonstration is a plain array but the sub-tasks are channel mappings; "
            "pass the demonstration as a mapping channel -> (T, d) array too (or every sub-task as an array)"
        )
    if not all(maps):
        name, k, listed, _ = flat[maps.index(False)]
        raise TypeError(
            f"{_label(name, k, listed)} is a plain array but the demonstration has channels; "
            "pass it as a mapping channel -> (t, d) array with the same channels"
        )
    if not flat:
        raise ValueError("no sub-tasks: combine needs at least one sub-task to take the channel scales from")
    D = _as_demonstration(demo, "the demonstration")
    want = set(D.names)
    ddims = D.dims
    templates: List[Demonstration] = []
    for name, k, listed, s in flat:
        where = _label(name, k, listed)
        Y = _as_demonstration(s, where)
        have = set(Y.names)
        if have != want:
            parts = []
            if want - have:
                parts.append("lacks channel(s) " + ", ".join(map(repr, sorted(want - have))))
            if have - want:
                parts.append("has extra channel(s) " + ", ".join(map(repr, sorted(have - want))))
            raise ValueError(
                f"{where} {' and '.join(parts)}; the demonstration has {', '.join(map(repr, sorted(want)))}. "
                "Every sub-task needs exactly the demonstration's channels (load them with the same channel list)"
            )
        ydims = Y.dims
        for c in D.names:
            if ydims[c] != ddims[c]:
                raise ValueError(
                    f"channel {c!r} has {ddims[c]} column(s) in the demonstration but {ydims[c]} in {where}; "
                    "a channel must have the same columns everywhere"
                )
        templates.append(Y)
    _check_memory(D, templates, scaled)
    scales = channel_scales(templates) if scaled else {c: 1.0 for c in sorted(D.names)}
    order = list(scales)

    def matrix(d: Demonstration) -> np.ndarray:
        # the core's copy: np.concatenate copies each row of each channel as its own block
        return _pfcs.side_by_side([d[c] / scales[c] if scaled else d[c] for c in order])

    X = matrix(D)
    it = iter(templates)
    out_items: List[Tuple[str, Any]] = []
    for name, value in items:
        if isinstance(value, (list, tuple)):
            out_items.append((name, [matrix(next(it)) for _ in value]))
        else:
            out_items.append((name, matrix(next(it))))
    out = dict(out_items) if named else [v for _, v in out_items]
    return X, out, scales


def _check_memory(demo: "Demonstration", templates: List["Demonstration"], scaled: bool) -> None:
    """MemoryError, before anything is allocated, if laying the channels side by side (a
    float64 copy of every input; with scaling, one channel's quotient on top) needs more
    than the memory available."""
    limit = _memory.limit()
    if limit is None:
        return
    width = sum(demo.dims.values())
    rows = demo.n_samples + sum(y.n_samples for y in templates)
    widest = max(demo.dims.values())
    need = 8 * (rows * width + (demo.n_samples * widest if scaled else 0))
    if need > limit:
        raise MemoryError(
            f"combining the channels needs {need} bytes ({need / 2**30:.1f} GiB: the demonstration's "
            f"{width} columns side by side for {demo.n_samples} samples, float64), more than the memory "
            f"available ({limit / 2**30:.1f} GiB); split the demonstration into pieces and segment each, or "
            "pass fewer channels"
        )


# ---------------------------------------------------------------------------
# resampling onto another clock


def _clock(t: Any, what: str) -> np.ndarray:
    a = np.asarray(t, dtype=np.float64)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"{what} must be a non-empty 1-D array of time stamps, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} has non-finite time stamps")
    back = np.flatnonzero(np.diff(a) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise ValueError(f"{what} goes backwards at row {i} ({a[i - 1]!r} -> {a[i]!r}); time stamps must be non-decreasing")
    return a


def _source(t_src: Any, values: Any, what: str) -> Tuple[np.ndarray, np.ndarray]:
    t = _clock(t_src, f"{what}: the source clock")
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        v = v[:, None]
    if v.ndim != 2 or v.shape[0] != t.shape[0]:
        raise ValueError(f"{what}: {v.shape[0] if v.ndim else 0} sample(s) for {t.shape[0]} time stamp(s); they must match")
    return t, v


def _unique_last(t: np.ndarray, v: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Drop all but the last of every run of equal time stamps."""
    keep = np.r_[t[1:] != t[:-1], True]
    return t[keep], v[keep]


def resample_linear(t_src: Any, values: Any, t_dst: Any) -> np.ndarray:
    """Linear interpolation in time, per column, onto the clock `t_dst`.

    `t_src` must be non-decreasing; of samples with the same stamp the last is used.
    Outside ``[t_src[0], t_src[-1]]`` the end values are held. Returns ``(len(t_dst), d)``.

    >>> resample_linear([0.0, 1.0], [[0.0], [10.0]], [-1.0, 0.25, 2.0]).ravel().tolist()
    [0.0, 2.5, 10.0]
    """
    t, v = _unique_last(*_source(t_src, values, "resample_linear"))
    td = _clock(t_dst, "resample_linear: the target clock")
    return np.column_stack([np.interp(td, t, v[:, j]) for j in range(v.shape[1])])


def resample_hold(t_src: Any, values: Any, t_dst: Any) -> np.ndarray:
    """Zero-order hold onto `t_dst`: each target time takes the latest source sample at or before it.

    Of source samples with the same stamp the last is used; target times before the
    first source sample take the first sample. Meant for discrete signals (an
    open/closed state), which must not be interpolated into values they never take.

    >>> resample_hold([0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]], [-1.0, 0.5, 1.0, 1.99, 5.0]).ravel().tolist()
    [0.0, 0.0, 1.0, 1.0, 0.0]
    """
    t, v = _source(t_src, values, "resample_hold")
    td = _clock(t_dst, "resample_hold: the target clock")
    idx = np.clip(np.searchsorted(t, td, side="right") - 1, 0, len(t) - 1)
    return np.ascontiguousarray(v[idx])


def continuous_quaternions(q: Any) -> np.ndarray:
    """Quaternions with continuous sign: each sample flipped into the hemisphere of the previous one.

    ``q`` and ``-q`` are the same rotation, so a recorder may switch between them from
    one sample to the next; as 4-vectors that is a jump the similarity metrics would see.
    Sample ``n`` is negated when its dot product with (the already corrected) sample
    ``n - 1`` is negative; the first sample is kept. The rotations are unchanged.

    >>> continuous_quaternions([[0, 0, 0, 1.0], [0, 0, 0, -1.0], [0, 0, 0.1, -0.99]]).tolist()
    [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -0.1, 0.99]]
    """
    a = np.asarray(q, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 4:
        raise ValueError(f"quaternions must have shape (T, 4), got {a.shape}")
    if len(a) < 2:
        return a.copy()
    dots = np.einsum("ij,ij->i", a[1:], a[:-1])
    signs = np.cumprod(np.r_[1.0, np.where(dots < 0, -1.0, 1.0)])
    return a * signs[:, None] + 0.0  # + 0.0: no negative zeros


def resample_quaternion(t_src: Any, q: Any, t_dst: Any, method: str = "auto") -> np.ndarray:
    """Orientation quaternions resampled onto `t_dst`, with continuous sign.

    The source is first made sign-continuous (:func:`continuous_quaternions`), then
    interpolated between the samples around each target time: by spherical linear
    interpolation (SciPy's :class:`~scipy.spatial.transform.Slerp`, constant angular
    velocity between samples) with ``method="slerp"``, or by normalised linear
    interpolation (component-wise :func:`numpy.interp`, then each row divided by its norm;
    the same arc, traversed at a slightly uneven speed; the difference to slerp shrinks
    with the cube of the step between samples) with ``method="nlerp"``.
    ``"auto"`` is slerp if SciPy is installed, else nlerp. Outside the source range the
    end orientations are held. Of samples with the same stamp the last is used. The
    result is sign-continuous and in the hemisphere of the source samples; the order of
    the components (``x y z w`` or ``w x y z``) does not matter. Returns ``(len(t_dst), 4)``.
    """
    t, a = _source(t_src, q, "resample_quaternion")
    if a.shape[1] != 4:
        raise ValueError(f"resample_quaternion: quaternions must have 4 columns, got {a.shape[1]}")
    td = _clock(t_dst, "resample_quaternion: the target clock")
    norms = np.linalg.norm(a, axis=1)
    if np.any(norms == 0):
        raise ValueError(f"resample_quaternion: the quaternion at row {int(np.argmax(norms == 0))} is zero, not a rotation")
    a = continuous_quaternions(a / norms[:, None])
    t, a = _unique_last(t, a)
    if method not in ("auto", "slerp", "nlerp"):
        raise ValueError(f"unknown method {method!r}; valid: auto, slerp, nlerp")
    if method == "auto":
        try:
            import scipy.spatial.transform  # noqa: F401

            method = "slerp"
        except ImportError:
            method = "nlerp"
    tc = np.clip(td, t[0], t[-1])
    if len(t) == 1:
        return np.repeat(a, len(td), axis=0)
    if method == "slerp":
        try:
            from scipy.spatial.transform import Rotation, Slerp
        except ImportError as exc:
            raise ImportError("method='slerp' needs SciPy (pip install pfcs[preprocess]); method='nlerp' does not") from exc
        out = Slerp(t, Rotation.from_quat(a))(tc).as_quat()
    else:
        out = np.column_stack([np.interp(tc, t, a[:, j]) for j in range(4)])
        out /= np.linalg.norm(out, axis=1)[:, None]
    # into the hemisphere of the source sample at or before each target time
    left = np.clip(np.searchsorted(t, tc, side="right") - 1, 0, len(t) - 1)
    flip = np.einsum("ij,ij->i", out, a[left]) < 0
    out[flip] *= -1.0
    return np.ascontiguousarray(out)
