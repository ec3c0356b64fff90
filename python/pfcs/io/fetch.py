"""The Fetch recorder's HDF5 files: one channel (:func:`load_fetch_h5`), its time stamps
(:func:`load_fetch_h5_time`), and several channels resampled onto one clock
(:func:`load_channels`). Needs h5py (``pip install pfcs[hdf5]``), imported only when a file
is read."""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ._common import PathLike, _as_2d_float, _check_exists

if TYPE_CHECKING:  # pragma: no cover
    from ..channels import Demonstration

__all__ = [
    "load_fetch_h5",
    "load_fetch_h5_time",
    "fetch_h5_channels",
    "FETCH_CHANNELS",
    "load_channels",
    "derived_channels",
    "DERIVED_CHANNELS",
    "CHANNEL_RESAMPLING",
    "GRIPPER_CLOSED_THRESHOLD",
    "GRIPPER_LOG_FLOOR",
]


def _require_h5py() -> Any:
    try:
        import h5py
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "Reading HDF5 files needs h5py, which is not installed. "
            "Install it with `pip install pfcs[hdf5]` (or `pip install h5py`)."
        ) from exc
    return h5py


#: Channels of the Fetch recorder files: name -> (data set, time-stamp data set).
FETCH_CHANNELS: Dict[str, Tuple[str, str]] = {
    "position": ("transform_info/transform_positions", "transform_info/transform_time"),
    "orientation": ("transform_info/transform_orientations", "transform_info/transform_time"),
    "joint_positions": ("joint_state_info/joint_positions", "joint_state_info/joint_time"),
    "joint_velocities": ("joint_state_info/joint_velocities", "joint_state_info/joint_time"),
    "joint_effort": ("joint_state_info/joint_effort", "joint_state_info/joint_time"),
    "gripper": ("gripper_info/gripper_position", "gripper_info/gripper_time"),
}
_CHANNEL_ALIASES = {
    "positions": "position",
    "transform": "position",
    "xyz": "position",
    "orientations": "orientation",
    "quaternion": "orientation",
    "joints": "joint_positions",
    "joint": "joint_positions",
    "gripper_position": "gripper",
}

#: The gripper aperture at or below which the gripper is closed (the data README: "closed
#: at about <= 0.0499").
GRIPPER_CLOSED_THRESHOLD = 0.0499

#: The aperture (metres) below which ``gripper_log`` reads the gripper as fully closed:
#: 0.1 mm. Closed on nothing or on a napkin the recorder reads about -0.001 .. 0.0001,
#: i.e. sensor noise around zero; every object of the shared data is held at 0.00013 ..
#: 0.0014. Chosen on the tuning part of the representative choices (research/NOTES.md,
#: section 6: 1e-4 and 1e-5 give the same result there, 1e-6 and 1e-3 do not).
GRIPPER_LOG_FLOOR = 1e-4

#: Channels :func:`load_channels` derives from recorded ones: name -> (source channel, rule).
DERIVED_CHANNELS: Dict[str, Tuple[str, str]] = {
    "gripper_log": (
        "gripper",
        "log(max(aperture, 1e-4)): the aperture on a log scale, so the few tenths of a "
        "millimetre that tell the grasped objects apart (napkin 0.0003, spoon 0.0007, cup "
        "0.001) count as much as opening and closing; interpolated linearly in time first",
    ),
    "gripper_closed": (
        "gripper",
        "1.0 where the gripper aperture is <= 0.0499 (closed), else 0.0; computed on the "
        "gripper clock, then taken onto the target clock by zero-order hold",
    ),
}

#: How :func:`load_channels` puts each channel onto the target clock: ``"linear"``
#: (interpolation in time per column), ``"quaternion"`` (sign made continuous, then slerp)
#: or ``"hold"`` (zero-order hold, for discrete channels).
CHANNEL_RESAMPLING: Dict[str, str] = {
    "position": "linear",
    "orientation": "quaternion",
    "joint_positions": "linear",
    "joint_velocities": "linear",
    "joint_effort": "linear",
    "gripper": "linear",
    "gripper_closed": "hold",
    "gripper_log": "linear",
}


def fetch_h5_channels() -> Tuple[str, ...]:
    """Names of the channels :func:`load_fetch_h5` knows (see :data:`FETCH_CHANNELS`)."""
    return tuple(FETCH_CHANNELS)


def derived_channels() -> Tuple[str, ...]:
    """Names of the channels :func:`load_channels` derives (see :data:`DERIVED_CHANNELS`)."""
    return tuple(DERIVED_CHANNELS)


def _resolve_channel(channel: str, p: Path) -> Tuple[str, Optional[str]]:
    """Return (data-set path, time-stamp path or None) for a channel name or raw path."""
    if not isinstance(channel, str) or not channel:
        raise ValueError(f"'{p}': channel must be a non-empty string, got {channel!r}.")
    name = _CHANNEL_ALIASES.get(channel.lower(), channel.lower())
    if name in FETCH_CHANNELS:
        return FETCH_CHANNELS[name]
    if "/" in channel:  # a raw data-set path inside the file
        return channel.strip("/"), None
    raise ValueError(
        f"'{p}': unknown channel {channel!r}; valid channels: "
        + ", ".join(FETCH_CHANNELS)
        + " (or a data-set path inside the file such as 'imu_info/imu_time')."
    )


def _open_h5(p: Path) -> Any:
    h5py = _require_h5py()
    try:
        return h5py.File(p, "r")
    except OSError as exc:
        raise ValueError(
            f"'{p}' is not a readable HDF5 file (truncated, corrupt or another format): {exc}"
        ) from exc


def _h5_get(h: Any, dset: str, p: Path) -> np.ndarray:
    h5py = _require_h5py()
    group, _, leaf = dset.rpartition("/")
    if group and group not in h:
        groups = sorted(k for k in h.keys())
        raise ValueError(
            f"'{p}' has no group '{group}' (needed for '{dset}'); it has: "
            + (", ".join(groups) if groups else "no groups at all")
            + ". Is it a Fetch recorder file?"
        )
    container = h[group] if group else h
    if leaf not in container:
        have = sorted(container.keys())
        raise ValueError(
            f"'{p}': group '{group or '/'}' has no data set '{leaf}'; it has: "
            + (", ".join(have) if have else "nothing")
            + "."
        )
    obj = container[leaf]
    if not isinstance(obj, h5py.Dataset):
        raise ValueError(
            f"'{p}': '{dset}' is a group, not a data set; it contains: "
            + ", ".join(sorted(obj.keys()))
            + "."
        )
    try:
        return obj[()]
    except OSError as exc:
        raise ValueError(f"'{p}': cannot read '{dset}' (truncated file?): {exc}") from exc


def load_fetch_h5(path: PathLike, channel: str = "position") -> np.ndarray:
    """Load one channel of a Fetch recorder HDF5 file.

    The recorder (files in ``data/table-setting/h5/``) writes one row per
    sample to these data sets (all float64, the same number of rows ``T``):

    ================  ==========================================  ======
    channel           data set                                    shape
    ================  ==========================================  ======
    position          ``transform_info/transform_positions``      (T, 3)
    orientation       ``transform_info/transform_orientations``   (T, 4)
    joint_positions   ``joint_state_info/joint_positions``        (T, 7)
    joint_velocities  ``joint_state_info/joint_velocities``       (T, 7)
    joint_effort      ``joint_state_info/joint_effort``           (T, 7)
    gripper           ``gripper_info/gripper_position``           (T, 1)
    ================  ==========================================  ======

    ``position`` is the end-effector ``x y z`` in metres and equals the
    corresponding ``.txt`` file of the shared data exactly. The gripper is closed
    at about ``<= 0.0499``. The files also hold an ``imu_info`` group, readable
    by passing its data-set path, e.g. ``channel="imu_info/imu_orientation"``.

    Parameters
    ----------
    path : str or os.PathLike
        ``.h5``/``.hdf5`` file.
    channel : str, default "position"
        A channel name above (aliases: ``joints``, ``gripper_position``,
        ``quaternion``) or a data-set path inside the file.

    Returns
    -------
    numpy.ndarray
        float64 array of shape ``(T, d)``.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If the file is not readable HDF5, lacks the group or data set (the
        message lists what the file has), or the channel is unknown.
    ImportError
        If h5py is not installed (``pip install pfcs[hdf5]``).
    """
    p = _check_exists(path)
    dset, _ = _resolve_channel(channel, p)
    with _open_h5(p) as h:
        A = _h5_get(h, dset, p)
    return _as_2d_float(A, p, what=f"data set '{dset}'")


def load_fetch_h5_time(
    path: PathLike, channel: str = "position", *, relative: bool = False
) -> np.ndarray:
    """Time stamps, in seconds, of one channel of a Fetch recorder HDF5 file.

    The recorder stores ROS time stamps as ``(seconds, nanoseconds)`` pairs,
    data sets ``transform_info/transform_time``, ``joint_state_info/joint_time``
    and ``gripper_info/gripper_time`` of shape ``(T, 2)``; this returns
    ``seconds + 1e-9 * nanoseconds``.

    Parameters
    ----------
    path : str or os.PathLike
        ``.h5``/``.hdf5`` file.
    channel : str, default "position"
        Channel whose clock to read (see :func:`load_fetch_h5`), or the path of a
        ``(T, 2)`` time data set such as ``"imu_info/imu_time"``.
    relative : bool, default False
        If True, subtract the first time stamp (computed from the integer parts
        first, so no precision is lost; absolute Unix times in float64 have a
        resolution of about 0.2 microseconds).

    Returns
    -------
    numpy.ndarray
        float64 array of shape ``(T,)``.

    Raises
    ------
    FileNotFoundError, ValueError, ImportError
        As for :func:`load_fetch_h5`; ValueError also if the time data set is
        not of shape ``(T, 2)``.

    Notes
    -----
    In the shared data, the transform clock repeats: about a quarter of the
    rows of ``transform_time`` (and of ``transform_positions``) duplicate the
    previous row, while the joint and gripper clocks increase strictly.
    """
    p = _check_exists(path)
    dset, tset = _resolve_channel(channel, p)
    if tset is None:
        tset = dset
    with _open_h5(p) as h:
        A = np.asarray(_h5_get(h, tset, p))
    if A.ndim != 2 or A.shape[1] != 2 or A.dtype.kind not in "iuf":
        raise ValueError(
            f"'{p}': '{tset}' has shape {A.shape} and dtype {A.dtype}; expected (T, 2) "
            "(seconds, nanoseconds) pairs."
        )
    sec = A[:, 0].astype(np.float64)
    nsec = A[:, 1].astype(np.float64)
    if relative and len(sec):
        return (sec - sec[0]) + (nsec - nsec[0]) * 1e-9
    return sec + nsec * 1e-9


def _load_channel_name(channel: Any, p: Optional[Path] = None, what: str = "channel") -> str:
    """The canonical name of a channel :func:`load_channels` knows, or a clear error."""
    valid = tuple(FETCH_CHANNELS) + tuple(DERIVED_CHANNELS)
    where = f"'{p}': " if p is not None else ""
    if not isinstance(channel, str) or not channel.strip():
        raise ValueError(f"{where}{what} must be a non-empty channel name, got {channel!r}; valid: {', '.join(valid)}.")
    name = channel.strip().lower()
    name = _CHANNEL_ALIASES.get(name, name)
    if name not in valid:
        close = difflib.get_close_matches(name, valid, n=2)
        hint = f" Did you mean {' or '.join(map(repr, close))}?" if close else ""
        raise ValueError(
            f"{where}unknown {what} {channel!r}; valid: {', '.join(valid)} "
            f"(aliases: {', '.join(sorted(_CHANNEL_ALIASES))}).{hint}"
        )
    return name


def _channel_list(channels: Any, p: Optional[Path] = None) -> List[str]:
    """Canonical channel names of `channels` (a comma-separated string or a sequence)."""
    where = f"'{p}': " if p is not None else ""
    if channels is None:
        raise ValueError(f"{where}no channels given; e.g. channels=('position', 'gripper').")
    items = channels.split(",") if isinstance(channels, str) else list(channels)
    names = [_load_channel_name(c, p) for c in items if not (isinstance(c, str) and not c.strip())]
    if not names:
        raise ValueError(f"{where}no channels given; e.g. channels=('position', 'gripper').")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"{where}channel(s) {', '.join(map(repr, twice))} given twice (names and aliases count as the same).")
    return names


def _stamps(h: Any, tset: str, p: Path) -> np.ndarray:
    A = np.asarray(_h5_get(h, tset, p))
    if A.ndim != 2 or A.shape[1] != 2 or A.dtype.kind not in "iuf" or len(A) == 0:
        raise ValueError(
            f"'{p}': '{tset}' has shape {A.shape} and dtype {A.dtype}; expected (T, 2) "
            "(seconds, nanoseconds) pairs, T >= 1."
        )
    return A.astype(np.float64)


def load_channels(
    path: PathLike,
    channels: Union[str, Sequence[str]] = ("position", "gripper"),
    clock: str = "position",
) -> "Demonstration":
    """Several channels of a Fetch recorder HDF5 file, resampled onto one clock.

    Each channel of the recorder has its own clock (see :func:`load_fetch_h5_time`);
    this puts every requested channel onto the clock of `clock`, so that row ``n`` of
    every channel is the same instant:

    * **continuous channels** (``position``, ``joint_positions``, ``joint_velocities``,
      ``joint_effort``, ``gripper`` aperture): linear interpolation in time, per column
      (:func:`pfcs.channels.resample_linear`); before the first and after the last
      sample the end values are held;
    * **orientation** (quaternions): the sign is made continuous first (``q`` and ``-q``
      are the same rotation; each sample is flipped into the hemisphere of the previous
      one), then interpolated by SciPy's ``Slerp`` if SciPy is installed, else by
      normalised linear interpolation (:func:`pfcs.channels.resample_quaternion`). On its
      own clock it is only made sign-continuous;
    * **derived, continuous** ``gripper_log``: ``log(max(aperture, 1e-4))``
      (:data:`GRIPPER_LOG_FLOOR`), after linear interpolation of the aperture; on a log
      scale the grasp widths that tell objects apart weigh as much as opening and
      closing (see ``docs/beyond.md``);
    * **derived, discrete** ``gripper_closed``: ``1.0`` where the gripper aperture is
      ``<= 0.0499`` (:data:`GRIPPER_CLOSED_THRESHOLD`, the data README's "closed"),
      else ``0.0``, computed on the gripper clock and then taken by zero-order hold
      (each target sample takes the latest gripper sample at or before it; before the
      first, the first): a state is never interpolated into values it does not take.

    A channel whose own clock *is* the target clock is taken as recorded (no
    resampling), so with the default ``clock="position"`` the ``position`` channel
    equals the shared ``.txt`` files exactly. Of source samples with equal time stamps
    (the transform clock repeats about a quarter of its rows) the last is used.

    Parameters
    ----------
    path : str or os.PathLike
        ``.h5``/``.hdf5`` file.
    channels : str or sequence of str, default ("position", "gripper")
        Channel names of :data:`FETCH_CHANNELS` (aliases such as ``joints`` allowed) or
        of :data:`DERIVED_CHANNELS` (``gripper_closed``); a string is split on commas.
        The result uses the canonical names, in this order.
    clock : str, default "position"
        The channel whose clock is the target (a derived channel means its source's).

    Returns
    -------
    pfcs.channels.Demonstration
        The channels as float64 ``(T, d_c)`` arrays, ``T`` the number of rows of the
        clock; ``time`` is in seconds since the clock's first stamp.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        Unknown or repeated channel names (the valid ones are listed), a missing data
        set, a clock that goes backwards, a channel whose row count differs from its
        clock's, NaN/inf in a channel. Every message names the file.
    ImportError
        If h5py is not installed (``pip install pfcs[hdf5]``).

    Examples
    --------
    >>> d = load_channels("h5/fetch_recorded_demo_1730997119.h5", ["position", "gripper_closed"])  # doctest: +SKIP
    >>> d  # doctest: +SKIP
    Demonstration(T=7338, 163.02 s, channels={position: 3, gripper_closed: 1})
    """
    from ..channels import Demonstration, continuous_quaternions, resample_hold, resample_linear, resample_quaternion

    p = _check_exists(path)
    names = _channel_list(channels, p)
    clock_name = _load_channel_name(clock, p, what="clock")
    clock_src = DERIVED_CHANNELS[clock_name][0] if clock_name in DERIVED_CHANNELS else clock_name
    clock_tset = FETCH_CHANNELS[clock_src][1]
    out: Dict[str, np.ndarray] = {}
    with _open_h5(p) as h:
        raw = {clock_tset: _stamps(h, clock_tset, p)}
        sec0, nsec0 = raw[clock_tset][0]
        times: Dict[str, np.ndarray] = {}

        def seconds(tset: str) -> np.ndarray:
            if tset not in times:
                A = raw[tset] if tset in raw else _stamps(h, tset, p)
                t = (A[:, 0] - sec0) + (A[:, 1] - nsec0) * 1e-9
                bad = np.flatnonzero(~np.isfinite(t))
                if bad.size:
                    raise ValueError(f"'{p}': '{tset}' has a non-finite time stamp at row {int(bad[0])}.")
                back = np.flatnonzero(np.diff(t) < 0)
                if back.size:
                    i = int(back[0]) + 1
                    raise ValueError(
                        f"'{p}': the clock '{tset}' goes backwards at row {i} ({t[i - 1]:.9f} s -> {t[i]:.9f} s "
                        "after its start); the samples must be in time order."
                    )
                times[tset] = t
            return times[tset]

        t_dst = seconds(clock_tset)
        for name in names:
            src = DERIVED_CHANNELS[name][0] if name in DERIVED_CHANNELS else name
            dset, tset = FETCH_CHANNELS[src]
            A = _as_2d_float(_h5_get(h, dset, p), p, what=f"data set '{dset}'")
            t_src = seconds(tset)
            if len(A) != len(t_src):
                raise ValueError(
                    f"'{p}': channel {name!r} has {len(A)} rows ('{dset}') but its clock '{tset}' has "
                    f"{len(t_src)}; every sample needs a time stamp."
                )
            bad = np.argwhere(~np.isfinite(A))
            if bad.size:
                row, col = bad[0]
                raise ValueError(
                    f"'{p}': channel {name!r} ('{dset}') has {len(bad)} non-finite value(s), the first at row "
                    f"{row}, column {col}; it cannot be resampled."
                )
            kind = CHANNEL_RESAMPLING[name]
            if name == "gripper_closed":
                A = (A <= GRIPPER_CLOSED_THRESHOLD).astype(np.float64)
            own = tset == clock_tset
            if kind == "quaternion":
                if A.shape[1] != 4:
                    raise ValueError(f"'{p}': channel {name!r} ('{dset}') has {A.shape[1]} columns, expected 4 (a quaternion).")
                A = continuous_quaternions(A) if own else resample_quaternion(t_src, A, t_dst)
            elif not own:
                A = (resample_hold if kind == "hold" else resample_linear)(t_src, A, t_dst)
            if name == "gripper_log":
                A = np.log(np.maximum(A, GRIPPER_LOG_FLOOR))
            out[name] = A
    try:
        return Demonstration(out, time=t_dst)
    except ValueError as exc:  # pragma: no cover - the checks above catch what it checks
        raise ValueError(f"'{p}': {exc}") from None
