"""What the readers of :mod:`pfcs.io` share: the file suffixes, the check that a file
exists (with a suggestion when it does not) and the conversion to a float64 ``(T, d)`` array."""

from __future__ import annotations

import difflib
import os
from pathlib import Path
from typing import Any, Sequence, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]
ColumnSpec = Union[int, str, Sequence[Union[int, str]], None]

_TEXT_SUFFIXES = {".txt": None, ".dat": None, ".csv": ",", ".tsv": "\t"}
_NUMPY_SUFFIXES = (".npy", ".npz")
_HDF5_SUFFIXES = (".h5", ".hdf5")
_LOAD_SUFFIXES = tuple(_TEXT_SUFFIXES) + _NUMPY_SUFFIXES + _HDF5_SUFFIXES
_SAVE_SUFFIXES = (".txt", ".csv", ".npy", ".npz")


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
