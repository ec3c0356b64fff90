"""The paper's table-setting data set (Fetch robot): :func:`load_table_setting` reads the 4
full tasks and 20 sub-tasks, with their classes and the published ground truth;
:func:`find_table_setting_dir` finds the data."""

from __future__ import annotations

import difflib
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ._common import PathLike
from .arrays import load
from .fetch import load_channels

if TYPE_CHECKING:  # pragma: no cover
    from ..channels import Demonstration

__all__ = [
    "load_table_setting",
    "find_table_setting_dir",
    "TableSetting",
    "GroundTruth",
    "TABLE_SETTING_CLASSES",
    "TABLE_SETTING_SUBTASKS",
    "TABLE_SETTING_REPRESENTATIVES",
    "TABLE_SETTING_GROUND_TRUTH",
]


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
        from ..evaluate import labels_from_segments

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
    for base in (Path.cwd(), Path(__file__).resolve().parents[1]):  # cwd, the package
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
