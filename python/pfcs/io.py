"""Reading and writing demonstrations.

* :func:`load` -- one demonstration from ``.txt``/``.dat`` (whitespace-separated,
  the format of the shared data, the one :func:`numpy.loadtxt` reads), ``.csv``,
  ``.tsv``, ``.npy``, ``.npz``, ``.h5``/``.hdf5`` (Fetch recorder files), always
  as a float64 array of shape ``(T, d)``.
* :func:`load_fetch_h5`, :func:`load_fetch_h5_time` -- channels and time stamps of
  the Fetch recorder's HDF5 files.
* :func:`load_channels` -- several channels of a Fetch ``.h5`` file resampled onto one
  clock, as a :class:`pfcs.channels.Demonstration`.
* :func:`save` -- write ``.txt``, ``.csv``, ``.npy`` or ``.npz``.
* :func:`load_table_setting` -- the paper's table-setting data set (4 full tasks,
  20 sub-tasks, sub-task classes, the published ground truth).

Errors are :class:`FileNotFoundError` (missing file) or :class:`ValueError`
(unreadable content), and always name the file. HDF5 support needs h5py
(``pip install pfcs[hdf5]``), imported only when an HDF5 file is read.
Robot recordings (``.bag``, ``.mcap``, ROS 2 bag directories) are read by
:mod:`pfcs.bags` and need rosbags (``pip install "pfcs[ros]"``).
"""

from __future__ import annotations

import csv
import difflib
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .channels import Demonstration

__all__ = [
    "load",
    "save",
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
    "load_table_setting",
    "find_table_setting_dir",
    "TableSetting",
    "GroundTruth",
    "TABLE_SETTING_CLASSES",
    "TABLE_SETTING_SUBTASKS",
    "TABLE_SETTING_REPRESENTATIVES",
    "TABLE_SETTING_GROUND_TRUTH",
]

PathLike = Union[str, "os.PathLike[str]"]
ColumnSpec = Union[int, str, Sequence[Union[int, str]], None]

_TEXT_SUFFIXES = {".txt": None, ".dat": None, ".csv": ",", ".tsv": "\t"}
_NUMPY_SUFFIXES = (".npy", ".npz")
_HDF5_SUFFIXES = (".h5", ".hdf5")
_LOAD_SUFFIXES = tuple(_TEXT_SUFFIXES) + _NUMPY_SUFFIXES + _HDF5_SUFFIXES
_SAVE_SUFFIXES = (".txt", ".csv", ".npy", ".npz")


# ---------------------------------------------------------------------------
# helpers


def _check_exists(path: PathLike) -> Path:
    p = Path(path).expanduser()
    if p.is_dir():
        raise ValueError(f"'{p}' is a directory, not a data file.")
    if not p.exists():
        hint = ""
        parent = p.parent if str(p.parent) else Path(".")
        if parent.is_dir():
            close = difflib.get_close_matches(p.name, [q.name for q in parent.iterdir()], n=3)
            if close:
                hint = " Did you mean: " + ", ".join(repr(str(parent / c)) for c in close) + "?"
        else:
            hint = f" (the directory '{parent}' does not exist either)"
        raise FileNotFoundError(f"No such file: '{p}'.{hint}")
    return p


def _require_h5py() -> Any:
    try:
        import h5py
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "Reading HDF5 files needs h5py, which is not installed. "
            "Install it with `pip install pfcs[hdf5]` (or `pip install h5py`)."
        ) from exc
    return h5py


def _as_2d_float(A: Any, p: Path, what: str = "array") -> np.ndarray:
    A = np.asarray(A)
    if A.dtype.kind not in "biuf":
        raise ValueError(
            f"'{p}': the {what} has dtype {A.dtype}, expected numbers (int or float)."
        )
    if A.ndim == 0:
        raise ValueError(f"'{p}': the {what} is a scalar; expected shape (T,) or (T, d).")
    if A.ndim > 2:
        raise ValueError(
            f"'{p}': the {what} has shape {A.shape}; expected (T,) or (T, d) "
            "(rows are samples). Reshape it before saving, e.g. X.reshape(len(X), -1)."
        )
    if A.size == 0:
        raise ValueError(f"'{p}': the {what} is empty (shape {A.shape}).")
    A = A.astype(np.float64, copy=False)
    if A.ndim == 1:
        A = A[:, None]
    return np.ascontiguousarray(A)


def _select_columns(
    A: np.ndarray, columns: ColumnSpec, p: Path, names: Optional[Sequence[str]] = None
) -> np.ndarray:
    if columns is None:
        return A
    d = A.shape[1]
    single = isinstance(columns, (int, np.integer, str))
    items = [columns] if single else list(columns)  # type: ignore[arg-type]
    if not items:
        raise ValueError(f"'{p}': columns is empty; pass None for all columns.")
    idx: List[int] = []
    for c in items:
        if isinstance(c, str):
            if names is None:
                raise ValueError(
                    f"'{p}': column {c!r} selected by name, but the file has no header row; "
                    f"select by index (0..{d - 1})."
                )
            stripped = [n.strip() for n in names]
            if c.strip() not in stripped:
                raise ValueError(
                    f"'{p}': no column named {c!r}; the header has: "
                    + ", ".join(repr(n) for n in stripped)
                    + "."
                )
            idx.append(stripped.index(c.strip()))
        elif isinstance(c, (int, np.integer)) and not isinstance(c, bool):
            if not -d <= int(c) < d:
                raise ValueError(
                    f"'{p}': column index {int(c)} is out of range; the data has {d} "
                    f"column(s) (valid: 0..{d - 1} or -{d}..-1)."
                )
            idx.append(int(c) % d)
        else:
            raise ValueError(
                f"'{p}': columns must be ints, header names or a list of them; got {c!r}."
            )
    return np.ascontiguousarray(A[:, idx])


def _split(line: str, delimiter: Optional[str]) -> List[str]:
    if delimiter is None:
        return line.split()
    return next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _describe_delimiter(d: Optional[str]) -> str:
    return {None: "whitespace", ",": "','", ";": "';'", "\t": "'\\t' (tab)", " ": "' '"}.get(
        d, repr(d)
    )


def _guess_delimiter(cells: Sequence[str], current: Optional[str]) -> Optional[str]:
    """Suggest another delimiter when a row split into a single non-numeric cell.

    Returns ``","``, ``";"``, ``"\\t"``, ``"|"``, ``"whitespace"`` or None.
    """
    if len(cells) != 1:
        return None
    sample = cells[0]
    for cand in (",", ";", "\t", "|"):
        if cand != current and cand in sample:
            parts = [x.strip() for x in sample.split(cand)]
            if len(parts) > 1 and all(_is_number(x) for x in parts if x):
                return cand
    if current is not None and len(sample.split()) > 1 and all(_is_number(x) for x in sample.split()):
        return "whitespace"
    return None


def _delimiter_hint(guess: Optional[str]) -> str:
    if guess is None:
        return ""
    if guess == "whitespace":
        return "; the file looks whitespace-separated: pass delimiter=None (or use a .txt suffix)"
    names = {",": "comma", ";": "semicolon", "\t": "tab", "|": "pipe"}
    return f"; the file looks {names[guess]}-separated: pass delimiter={guess!r}"


def _read_text(
    p: Path,
    delimiter: Optional[str],
    skip_header: Optional[int],
    columns: ColumnSpec,
) -> np.ndarray:
    if delimiter is None:
        delimiter = _TEXT_SUFFIXES.get(p.suffix.lower())
    if delimiter is not None and (not isinstance(delimiter, str) or len(delimiter) != 1):
        if delimiter in ("whitespace", " ", ""):
            delimiter = None
        else:
            raise ValueError(
                f"'{p}': delimiter must be a single character such as ',' ';' '\\t', "
                f"or None for whitespace; got {delimiter!r}."
            )
    if delimiter == " ":
        delimiter = None  # runs of spaces, like numpy.loadtxt
    if skip_header is not None and (not isinstance(skip_header, int) or skip_header < 0):
        raise ValueError(f"'{p}': skip_header must be a non-negative int or None, got {skip_header!r}.")

    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ValueError(f"'{p}': cannot read the file ({exc}).") from exc
    if not raw.strip():
        raise ValueError(f"'{p}' is empty (no data rows).")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"'{p}' is not a UTF-8 text file (byte {exc.start}); is it binary data "
            "with the wrong suffix? Supported: " + ", ".join(_LOAD_SUFFIXES) + "."
        ) from exc
    lines = text.splitlines()

    names: Optional[List[str]] = None
    start = 0
    if skip_header:
        if skip_header >= len(lines):
            raise ValueError(
                f"'{p}': skip_header={skip_header} skips every line (the file has {len(lines)})."
            )
        start = skip_header
        last = lines[skip_header - 1].split("#", 1)[0].strip()
        if last:
            names = _split(last, delimiter)

    # (line number, cells) of the data rows, comments ('#') and blank lines dropped
    rows: List[Tuple[int, List[str]]] = []
    for lineno in range(start, len(lines)):
        content = lines[lineno].split("#", 1)[0].strip()
        if not content:
            continue
        rows.append((lineno + 1, _split(content, delimiter)))
    if not rows:
        raise ValueError(f"'{p}' contains no data rows (only comments, blank lines or skipped lines).")

    # header detection: a first row of which no cell is a number is a header row
    # (unless skip_header was given)
    first_no, first = rows[0]
    if skip_header is None and not any(_is_number(c) for c in first):
        guess = _guess_delimiter(first, delimiter)
        if guess is not None:
            raise ValueError(
                f"'{p}': line {first_no} is one column of text ({first[0][:40]!r}) when split "
                f"on {_describe_delimiter(delimiter)}" + _delimiter_hint(guess) + "."
            )
        names = first
        rows = rows[1:]
        if not rows:
            raise ValueError(f"'{p}' has a header row (line {first_no}) but no data rows.")

    ncol = len(rows[0][1])
    for lineno, cells in rows:
        if len(cells) != ncol:
            last = lineno == rows[-1][0]
            raise ValueError(
                f"'{p}': line {lineno} has {len(cells)} column(s), expected {ncol} "
                f"(as on line {rows[0][0]}) with delimiter {_describe_delimiter(delimiter)}"
                + ("; the file looks truncated." if last else "; rows are ragged.")
            )
    if names is not None and len(names) != ncol:
        if skip_header is None:
            raise ValueError(
                f"'{p}': the header (line {first_no}) has {len(names)} field(s) but the data "
                f"rows have {ncol}."
            )
        names = None  # a skipped preamble line that is not a header

    try:
        A = np.array([cells for _, cells in rows], dtype=str).astype(np.float64)
    except ValueError:
        for lineno, cells in rows:
            for j, c in enumerate(cells):
                if not _is_number(c):
                    hint = _delimiter_hint(_guess_delimiter(cells, delimiter))
                    raise ValueError(
                        f"'{p}': line {lineno}, column {j}: {c[:40]!r} is not a number "
                        f"(delimiter {_describe_delimiter(delimiter)}){hint}."
                    ) from None
        raise  # pragma: no cover - numpy rejected something float() accepts
    return _select_columns(A, columns, p, names)


# ---------------------------------------------------------------------------
# HDF5 (Fetch recorder)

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
    from .channels import Demonstration, continuous_quaternions, resample_hold, resample_linear, resample_quaternion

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


# ---------------------------------------------------------------------------
# public load / save


def load(
    path: PathLike,
    *,
    columns: ColumnSpec = None,
    delimiter: Optional[str] = None,
    skip_header: Optional[int] = None,
    key: Optional[str] = None,
    topic: Optional[str] = None,
    frame: Optional[str] = None,
    field: Optional[str] = None,
    joints: Optional[Sequence[str]] = None,
) -> np.ndarray:
    """Load one demonstration as a float64 array of shape ``(T, d)``.

    The format is chosen by the file suffix:

    ``.txt``, ``.dat``
        Whitespace-separated numbers, one sample per row, ``#`` starts a
        comment -- the format of the shared data (what :func:`numpy.loadtxt`
        reads, and what :func:`save` writes).
    ``.csv`` (``,``), ``.tsv`` (tab)
        Delimited numbers. A header row is detected: if the first non-comment
        row is not all numbers it is taken as column names.
    ``.npy``
        A 1-D or 2-D numeric array.
    ``.npz``
        An archive; `key` chooses the array (optional if it holds only one).
    ``.h5``, ``.hdf5``
        A Fetch recorder file; `key` is the channel (default ``"position"``),
        see :func:`load_fetch_h5`.
    ``.bag`` (ROS 1), ``.mcap``, or a directory containing ``metadata.yaml`` (ROS 2)
        A robot recording, read with :func:`pfcs.bags.load_bag`: `topic` chooses the
        topic (optional if only one has a supported type), `frame` the ``/tf`` child
        frame, `field` what to read (``position``, ``orientation``, ``pose``, joint
        ``velocity``, ...), `joints` the joints of a JointState topic. `columns` may
        name the columns (``x``, ``y``, ``z``, ``qx`` ..., joint names). The time
        stamps are dropped; use :func:`pfcs.bags.load_bag` to keep them. Needs
        ``rosbags`` (``pip install "pfcs[ros]"``).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    columns : int, str or sequence of them, optional
        Columns to keep, by index (negative allowed) or, for text files with a
        header row, by name. Default: all columns.
    delimiter : str, optional
        Text files only: the field separator (one character), or None for the
        suffix's default (whitespace for ``.txt``/``.dat``, ``,`` for ``.csv``,
        tab for ``.tsv``).
    skip_header : int, optional
        Text files only: the number of leading lines to skip. Default None
        detects a single header row. With ``skip_header=n >= 1`` the n-th line
        provides the column names (if it has one field per column); with
        ``skip_header=0`` every row must be numeric.
    key : str, optional
        ``.npz``: the array name. ``.h5``: the channel or data-set path.
    topic, frame, field, joints : optional
        Recordings only (``.bag``, ``.mcap``, ROS 2 bag directories): see
        :func:`pfcs.bags.load_bag`.

    Returns
    -------
    numpy.ndarray
        float64, C-contiguous, shape ``(T, d)``; 1-D arrays become ``(T, 1)``.
        NaN/inf values read from a file are kept as they are.

    Raises
    ------
    FileNotFoundError
        If `path` does not exist.
    ValueError
        For an unsupported suffix, an empty file, ragged or truncated rows, a
        non-numeric cell (with line and column; if the row looks like it uses
        another delimiter, the message says which), a header without data, a
        bad `columns` selection, a corrupt or non-numeric ``.npy``/``.npz``, an
        ambiguous or missing `key` (the keys are listed), or an HDF5 file
        without the expected group (the groups it has are listed). Every
        message names the file.
    ImportError
        For HDF5 files when h5py is not installed (``pip install pfcs[hdf5]``).

    Examples
    --------
    >>> X = load("data/table-setting/full_tasks/fetch_recorded_demo_1730997119.txt")  # doctest: +SKIP
    >>> X.shape  # doctest: +SKIP
    (7338, 3)
    """
    bag_only = {"topic": topic, "frame": frame, "field": field, "joints": joints}
    if _is_bag_path(path):
        return _load_bag(path, columns=columns, key=key, text_only={"delimiter": delimiter, "skip_header": skip_header}, **bag_only)
    p = _check_exists(path)
    suffix = p.suffix.lower()
    if suffix not in _LOAD_SUFFIXES:
        raise ValueError(
            f"'{p}': unsupported file type {p.suffix!r}; supported: "
            + ", ".join(_LOAD_SUFFIXES)
            + ", and robot recordings (.bag, .mcap, a ROS 2 bag directory)."
        )
    given_bag = [k for k, v in bag_only.items() if v is not None]
    if given_bag:
        raise ValueError(
            f"'{p}': {', '.join(given_bag)} only apply to robot recordings (.bag, .mcap, a ROS 2 "
            f"bag directory), not {suffix}."
        )
    text_only = {"delimiter": delimiter, "skip_header": skip_header}
    if suffix not in _TEXT_SUFFIXES:
        given = [k for k, v in text_only.items() if v is not None]
        if given:
            raise ValueError(f"'{p}': {', '.join(given)} only apply to text files, not {suffix}.")
    if suffix in _TEXT_SUFFIXES:
        if key is not None:
            raise ValueError(f"'{p}': key only applies to .npz and HDF5 files.")
        return _read_text(p, delimiter, skip_header, columns)
    if suffix in _HDF5_SUFFIXES:
        return _select_columns(load_fetch_h5(p, key or "position"), columns, p)
    if p.stat().st_size == 0:
        raise ValueError(f"'{p}' is empty (0 bytes).")
    if suffix == ".npy":
        if key is not None:
            raise ValueError(f"'{p}': key only applies to .npz and HDF5 files.")
        try:
            A = np.load(p, allow_pickle=False)
        except (ValueError, EOFError, OSError) as exc:
            raise ValueError(f"'{p}' is not a readable .npy file (truncated or corrupt?): {exc}") from exc
        return _select_columns(_as_2d_float(A, p), columns, p)
    # .npz
    try:
        with np.load(p, allow_pickle=False) as z:
            keys = list(z.files)
            if not keys:
                raise ValueError(f"'{p}' is an empty .npz archive (no arrays).")
            if key is None:
                if len(keys) > 1:
                    raise ValueError(
                        f"'{p}' holds {len(keys)} arrays; choose one with key=...: "
                        + ", ".join(repr(k) for k in keys)
                        + "."
                    )
                key = keys[0]
            if key not in keys:
                raise ValueError(
                    f"'{p}' has no array {key!r}; it has: " + ", ".join(repr(k) for k in keys) + "."
                )
            A = z[key]
    except (zipfile.BadZipFile, EOFError, OSError) as exc:
        raise ValueError(f"'{p}' is not a readable .npz file (truncated or corrupt?): {exc}") from exc
    return _select_columns(_as_2d_float(A, p, what=f"array {key!r}"), columns, p)


def _is_bag_path(path: PathLike) -> bool:
    p = Path(path).expanduser()
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    return p.suffix.lower() in (".bag", ".mcap")


def _load_bag(
    path: PathLike,
    *,
    columns: ColumnSpec,
    key: Optional[str],
    text_only: Dict[str, Any],
    topic: Optional[str],
    frame: Optional[str],
    field: Optional[str],
    joints: Optional[Sequence[str]],
) -> np.ndarray:
    from .bags import read_bag

    p = Path(path).expanduser()
    given = [k for k, v in text_only.items() if v is not None]
    if given:
        raise ValueError(f"'{p}': {', '.join(given)} only apply to text files, not robot recordings.")
    if key is not None:
        raise ValueError(f"'{p}': key does not apply to robot recordings; choose what to read with field=... (and topic=...).")
    s = read_bag(p, topic, field, frame, joints=joints)
    return _select_columns(_as_2d_float(s.values, p, what=f"topic {s.topic!r}"), columns, p, list(s.columns))


def save(
    path: PathLike,
    X: Any,
    *,
    names: Optional[Sequence[str]] = None,
    fmt: str = "%.18e",
) -> Path:
    """Write one demonstration.

    Parameters
    ----------
    path : str or os.PathLike
        Target; the suffix chooses the format: ``.txt`` (whitespace-separated,
        like the shared data; :func:`load` and :func:`numpy.loadtxt` read it),
        ``.csv`` (comma-separated, with a header row if `names` is given),
        ``.npy``, or ``.npz`` (one array under the key ``"X"``).
    X : array_like, shape (T,) or (T, d)
        Numeric data; 1-D is written as one column (``.npy`` keeps the shape).
    names : sequence of str, optional
        ``.csv`` only: column names for a header row (one per column, without
        commas).
    fmt : str, default "%.18e"
        Number format of text files (the default round-trips float64 exactly).

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    ValueError
        For an unsupported suffix, non-numeric, empty or >2-D data, or bad
        `names`.
    FileNotFoundError
        If the target directory does not exist.
    """
    p = Path(path).expanduser()
    suffix = p.suffix.lower()
    if suffix not in _SAVE_SUFFIXES:
        raise ValueError(
            f"'{p}': cannot save as {p.suffix!r}; supported: " + ", ".join(_SAVE_SUFFIXES) + "."
        )
    if not p.parent.is_dir():
        raise FileNotFoundError(f"Cannot write '{p}': the directory '{p.parent}' does not exist.")
    try:
        A = np.asarray(X)
    except Exception as exc:  # pragma: no cover - exotic inputs
        raise ValueError(f"'{p}': X is not array-like ({exc}).") from exc
    if A.dtype.kind not in "biuf" or A.ndim not in (1, 2) or A.size == 0:
        raise ValueError(
            f"'{p}': X must be a non-empty numeric array of shape (T,) or (T, d); "
            f"got shape {A.shape}, dtype {A.dtype}."
        )
    if names is not None and suffix != ".csv":
        raise ValueError(f"'{p}': names (a header row) is only supported for .csv.")
    if suffix == ".npy":
        np.save(p, A.astype(np.float64), allow_pickle=False)
        return p
    if suffix == ".npz":
        np.savez(p, X=A.astype(np.float64))
        return p
    A2 = A.astype(np.float64).reshape(A.shape[0], -1)
    header = ""
    if names is not None:
        names = [str(n) for n in names]
        if len(names) != A2.shape[1]:
            raise ValueError(
                f"'{p}': {len(names)} name(s) for {A2.shape[1]} column(s)."
            )
        if any(("," in n) or ("\n" in n) or ("#" in n) or not n.strip() for n in names):
            raise ValueError(f"'{p}': column names must be non-empty and free of ',', '#' and newlines.")
        if all(_is_number(n) for n in names):
            raise ValueError(f"'{p}': column names must not all be numbers (they would read as data).")
        header = ",".join(names)
    delim = "," if suffix == ".csv" else " "
    np.savetxt(p, A2, fmt=fmt, delimiter=delim, header=header, comments="")
    return p


# ---------------------------------------------------------------------------
# the table-setting data set

#: The five object classes, in the order of the paper's Table II.
TABLE_SETTING_CLASSES: Tuple[str, ...] = ("plate", "napkin", "cup", "fork", "spoon")

#: Sub-task file stem -> class, from the data README's table.
TABLE_SETTING_SUBTASKS: Dict[str, str] = {
    f"fetch_recorded_demo_{n}": c
    for c, ns in (
        ("plate", (1730996265, 1730996323, 1730996356, 1730996383)),
        ("napkin", (1730996415, 1730996496, 1730996527, 1730996563)),
        ("cup", (1730996603, 1730996653, 1730996691, 1730996720)),
        ("fork", (1730996760, 1730996811, 1730996844, 1730996879)),
        ("spoon", (1730996917, 1730996961, 1730996997, 1730997035)),
    )
    for n in ns
}

#: Class -> sub-task stem used as the template to reproduce the paper's Table II.
TABLE_SETTING_REPRESENTATIVES: Dict[str, str] = {
    "plate": "fetch_recorded_demo_1730996323",
    "napkin": "fetch_recorded_demo_1730996415",
    "cup": "fetch_recorded_demo_1730996653",
    "fork": "fetch_recorded_demo_1730996760",
    "spoon": "fetch_recorded_demo_1730996917",
}


@dataclass(frozen=True)
class GroundTruth:
    """Ground-truth segmentation of one full task.

    Segment ``j`` covers samples ``starts[j] .. starts[j+1] - 1`` (the last one
    runs to ``n_samples - 1``) and has class ``classes[j]``. Turn it into
    per-sample labels with :func:`pfcs.evaluate.labels_from_segments`, or with
    :meth:`labels`.
    """

    starts: Tuple[int, ...]
    classes: Tuple[str, ...]
    n_samples: int

    def labels(self, class_names: Sequence[str] = TABLE_SETTING_CLASSES) -> np.ndarray:
        """Per-sample labels (indices into `class_names`), int64 of shape (n_samples,)."""
        from .evaluate import labels_from_segments

        return labels_from_segments(self.starts, self.classes, self.n_samples, class_names)


#: Full-task stem -> published ground truth (only one task has one).
TABLE_SETTING_GROUND_TRUTH: Dict[str, GroundTruth] = {
    "fetch_recorded_demo_1730997119": GroundTruth(
        starts=(0, 1125, 2591, 3986, 5666),
        classes=("plate", "napkin", "cup", "fork", "spoon"),
        n_samples=7338,
    )
}


@dataclass(frozen=True)
class TableSetting:
    """The table-setting data set, as returned by :func:`load_table_setting`.

    Attributes
    ----------
    full_tasks : dict of str to ndarray
        File stem -> ``(T, 3)`` end-effector positions of the 4 full tasks.
    subtasks : dict of str to ndarray
        File stem -> ``(t, 3)`` positions of the 20 sub-task demonstrations,
        in time order.
    subtask_class : dict of str to str
        Sub-task stem -> class name.
    classes : tuple of str
        ``("plate", "napkin", "cup", "fork", "spoon")``.
    ground_truth : dict of str to GroundTruth
        Full-task stem -> ground truth (only ``fetch_recorded_demo_1730997119``).
    representatives : dict of str to str
        Class -> sub-task stem that reproduces the paper's Table II.
    data_dir : pathlib.Path
        Where the data was read from.
    """

    full_tasks: Dict[str, np.ndarray]
    subtasks: Dict[str, np.ndarray]
    subtask_class: Dict[str, str]
    classes: Tuple[str, ...]
    ground_truth: Dict[str, GroundTruth]
    representatives: Dict[str, str]
    data_dir: Path = field(default_factory=Path)

    def subtasks_of(self, cls: str) -> Dict[str, np.ndarray]:
        """The sub-task demonstrations of one class, keyed by stem."""
        if cls not in self.classes:
            raise ValueError(f"unknown class {cls!r}; classes: {', '.join(self.classes)}.")
        return {s: X for s, X in self.subtasks.items() if self.subtask_class[s] == cls}

    def templates(self) -> List[np.ndarray]:
        """The representative template of each class, in the order of `classes`."""
        return [self.subtasks[self.representatives[c]] for c in self.classes]

    def recording_path(self, name_or_id: Union[str, int]) -> Path:
        """The ``h5/`` recording of a full task or sub-task.

        `name_or_id` is a file stem (``"fetch_recorded_demo_1730997119"``, a ``.txt`` or
        ``.h5`` suffix is ignored) or its number (``1730997119``, as int or str).
        """
        text = str(name_or_id).strip()
        for suffix in (".txt", ".h5"):
            if text.endswith(suffix):
                text = text[: -len(suffix)]
        stem = f"fetch_recorded_demo_{text}" if text.isdigit() else text
        known = list(self.full_tasks) + list(self.subtasks)
        if stem not in known:
            close = difflib.get_close_matches(stem, known, n=3)
            raise ValueError(
                f"unknown recording {name_or_id!r}; the data set has the full tasks "
                + ", ".join(s[-10:] for s in self.full_tasks)
                + " and 20 sub-tasks (fetch_recorded_demo_<N>)"
                + (f"; did you mean {', '.join(map(repr, close))}?" if close else ".")
            )
        return Path(self.data_dir) / "h5" / f"{stem}.h5"

    def channels(
        self,
        name_or_id: Union[str, int],
        channels: Union[str, Sequence[str]] = ("position", "gripper"),
        clock: str = "position",
    ) -> "Demonstration":
        """One recording (full task or sub-task) as a multi-channel Demonstration.

        Reads ``h5/<stem>.h5`` with :func:`load_channels`; with the default clock the
        ``position`` channel equals :attr:`full_tasks` / :attr:`subtasks` exactly. Needs h5py.

        >>> ts = load_table_setting()  # doctest: +SKIP
        >>> ts.channels(1730997119, ["position", "gripper_closed"]).dims  # doctest: +SKIP
        {'position': 3, 'gripper_closed': 1}
        """
        return load_channels(self.recording_path(name_or_id), channels, clock)

    def subtask_channels(
        self,
        channels: Union[str, Sequence[str]] = ("position", "gripper"),
        clock: str = "position",
    ) -> Dict[str, List["Demonstration"]]:
        """Class -> the Demonstrations of all its sub-task recordings (4 each), in time order."""
        return {
            c: [self.channels(stem, channels, clock) for stem in self.subtasks if self.subtask_class[stem] == c]
            for c in self.classes
        }


def _looks_like_table_setting(d: Path) -> bool:
    return (d / "full_tasks").is_dir() and (d / "subtasks").is_dir()


def _upward(start: Path) -> List[Path]:
    start = start.resolve()
    return [start, *start.parents]


def find_table_setting_dir(data_dir: Optional[PathLike] = None) -> Path:
    """Locate the table-setting data directory.

    Order: `data_dir` if given; else the environment variable ``PFCS_DATA_DIR``;
    else ``$PFCS_SHARED_DIR/data/table-setting``; else ``shared/data/table-setting``
    in the current working directory or any of its parents (which includes
    ``../shared/data/table-setting``), then the same search upward from the
    repository / package location.

    Raises
    ------
    FileNotFoundError
        If nothing is found (the message lists the places tried), or an
        explicitly given directory (argument or environment) does not hold
        ``full_tasks/`` and ``subtasks/``.
    """
    def explicit(d: PathLike, origin: str) -> Path:
        q = Path(d).expanduser()
        if not _looks_like_table_setting(q):
            raise FileNotFoundError(
                f"{origin} '{q}' is not the table-setting data directory "
                "(expected sub-directories full_tasks/ and subtasks/)."
            )
        return q.resolve()

    if data_dir is not None:
        return explicit(data_dir, "data_dir")
    env = os.environ.get("PFCS_DATA_DIR")
    if env:
        return explicit(env, "PFCS_DATA_DIR")
    tried: List[Path] = []
    shared_env = os.environ.get("PFCS_SHARED_DIR")
    if shared_env:
        cand = Path(shared_env).expanduser() / "data" / "table-setting"
        if _looks_like_table_setting(cand):
            return cand.resolve()
        tried.append(cand)
    for base in (Path.cwd(), Path(__file__).resolve().parent):
        for d in _upward(base):
            cand = d / "shared" / "data" / "table-setting"
            if cand in tried:
                continue
            if _looks_like_table_setting(cand):
                return cand.resolve()
            tried.append(cand)
    shown = "\n  ".join(str(t) for t in tried[:12]) + ("\n  ..." if len(tried) > 12 else "")
    raise FileNotFoundError(
        "Cannot find the table-setting data (a directory with full_tasks/ and subtasks/). "
        "Pass data_dir=... or set the environment variable PFCS_DATA_DIR. Tried:\n  " + shown
    )


def load_table_setting(data_dir: Optional[PathLike] = None) -> TableSetting:
    """Load the paper's table-setting data set (Fetch robot, 3-D end-effector positions).

    Parameters
    ----------
    data_dir : str or os.PathLike, optional
        The ``data/table-setting`` directory. Default: see
        :func:`find_table_setting_dir` (``PFCS_DATA_DIR``, else
        ``../shared/data/table-setting`` searched upward from the working
        directory and from the repository).

    Returns
    -------
    TableSetting
        4 full tasks and 20 sub-tasks keyed by file stem (e.g.
        ``"fetch_recorded_demo_1730997119"``), the class of every sub-task,
        the ground truth of full task 1730997119 (starts ``[0, 1125, 2591,
        3986, 5666]``: plate, napkin, cup, fork, spoon) and the paper's
        representative templates.

    Raises
    ------
    FileNotFoundError
        If the directory or one of the 20 sub-task files is missing.
    ValueError
        If a file cannot be parsed or the ground-truth task has an unexpected
        length.

    Examples
    --------
    >>> ts = load_table_setting()  # doctest: +SKIP
    >>> X = ts.full_tasks["fetch_recorded_demo_1730997119"]  # doctest: +SKIP
    >>> truth = ts.ground_truth["fetch_recorded_demo_1730997119"].labels()  # doctest: +SKIP
    """
    d = find_table_setting_dir(data_dir)
    full_files = sorted((d / "full_tasks").glob("*.txt"))
    if not full_files:
        raise FileNotFoundError(f"No full-task files (*.txt) in '{d / 'full_tasks'}'.")
    full = {f.stem: load(f) for f in full_files}
    sub: Dict[str, np.ndarray] = {}
    for stem in TABLE_SETTING_SUBTASKS:
        f = d / "subtasks" / f"{stem}.txt"
        sub[stem] = load(f)  # FileNotFoundError names the missing file
    for stem, gt in TABLE_SETTING_GROUND_TRUTH.items():
        if stem in full and len(full[stem]) != gt.n_samples:
            raise ValueError(
                f"'{d / 'full_tasks' / (stem + '.txt')}' has {len(full[stem])} samples, but its "
                f"ground truth is for {gt.n_samples}; is this the original data?"
            )
    return TableSetting(
        full_tasks=full,
        subtasks=sub,
        subtask_class=dict(TABLE_SETTING_SUBTASKS),
        classes=TABLE_SETTING_CLASSES,
        ground_truth={k: v for k, v in TABLE_SETTING_GROUND_TRUTH.items() if k in full},
        representatives=dict(TABLE_SETTING_REPRESENTATIVES),
        data_dir=d,
    )
