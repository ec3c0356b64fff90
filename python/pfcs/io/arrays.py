"""Demonstrations as plain arrays: :func:`load` (any supported file, chosen by its suffix)
and :func:`save`, with the readers of text (``.txt``, ``.dat``, ``.csv``, ``.tsv``) and
NumPy (``.npy``, ``.npz``) files; HDF5 files go to :mod:`pfcs.io.fetch`, robot recordings
to :mod:`pfcs.io.bags`."""

from __future__ import annotations

import csv
import zipfile
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ._common import (
    _HDF5_SUFFIXES,
    _LOAD_SUFFIXES,
    _SAVE_SUFFIXES,
    _TEXT_SUFFIXES,
    ColumnSpec,
    PathLike,
    _as_2d_float,
    _check_exists,
)
from .fetch import load_fetch_h5

__all__ = ["load", "save"]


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
        A robot recording, read with :func:`pfcs.io.bags.load_bag`: `topic` chooses the
        topic (optional if only one has a supported type), `frame` the ``/tf`` child
        frame, `field` what to read (``position``, ``orientation``, ``pose``, joint
        ``velocity``, ...), `joints` the joints of a JointState topic. `columns` may
        name the columns (``x``, ``y``, ``z``, ``qx`` ..., joint names). The time
        stamps are dropped; use :func:`pfcs.io.bags.load_bag` to keep them. Needs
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
        :func:`pfcs.io.bags.load_bag`.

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
