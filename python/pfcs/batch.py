"""Segment many demonstrations: locally, or on a Dask distributed cluster.

* :func:`segment_many` -- one call for a whole data set, with a progress bar;
  ``client=`` runs it on a ``dask.distributed`` cluster with the same results.
* :class:`BatchResult` -- one table row per (demonstration, segment), a summary per
  demonstration, writers for CSV, JSON and Parquet.
* :func:`expand_demos` -- a directory, a glob pattern or a list of them as file paths.
"""

from __future__ import annotations

import csv
import glob
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _memory
from .segment import as_matrix, segment

__all__ = ["segment_many", "BatchResult", "expand_demos", "SEGMENT_COLUMNS", "SUMMARY_COLUMNS"]

PathLike = Union[str, "os.PathLike[str]"]

#: Columns of :meth:`BatchResult.to_records` (one row per segment).
SEGMENT_COLUMNS = ("demo", "segment", "label", "name", "start", "stop", "samples", "score", "confidence")
#: Fixed columns of :meth:`BatchResult.summary_records`; ``segments:<name>`` columns follow.
SUMMARY_COLUMNS = ("demo", "samples", "dims", "segments", "unlabelled", "seconds", "error")

_DEMO_SUFFIXES = (".txt", ".dat", ".csv", ".tsv", ".npy", ".npz", ".h5", ".hdf5", ".bag", ".mcap")


# ---------------------------------------------------------------------------
# inputs


def expand_demos(specs: Union[PathLike, Iterable[PathLike]]) -> List[str]:
    """File paths from directories, glob patterns and plain paths, in sorted order per spec.

    A directory stands for the demonstration files in it (the suffixes :func:`pfcs.io.load`
    reads, and ROS 2 bag directories); a pattern with ``*``, ``?`` or ``[`` is expanded
    (``**`` recursively); anything else is taken as one path. Duplicates are dropped.
    """
    from .io import _is_bag_path

    if isinstance(specs, (str, os.PathLike)):
        specs = [specs]
    out: List[str] = []
    for spec in specs:
        s = os.fspath(spec)
        p = Path(s).expanduser()
        if p.is_dir() and not _is_bag_path(p):
            found = [
                q for q in p.iterdir()
                if (q.is_file() and q.suffix.lower() in _DEMO_SUFFIXES) or (q.is_dir() and _is_bag_path(q))
            ]
            if not found:
                raise FileNotFoundError(
                    f"'{p}' holds no demonstration files ({', '.join(_DEMO_SUFFIXES)} or ROS 2 bag directories)."
                )
            out.extend(str(q) for q in sorted(found))
        elif any(c in s for c in "*?["):
            found = sorted(glob.glob(os.path.expanduser(s), recursive=True))
            if not found:
                raise FileNotFoundError(f"the pattern {s!r} matches no file.")
            out.extend(found)
        else:
            out.append(s)
    seen: set = set()
    return [x for x in out if not (x in seen or seen.add(x))]


def _demo_items(demos: Any) -> List[Tuple[str, Any]]:
    """(name, array or path) pairs, in the caller's order."""
    if isinstance(demos, Mapping):
        items = [(str(k), v) for k, v in demos.items()]
    elif isinstance(demos, (str, os.PathLike)):
        items = [(p, p) for p in expand_demos(demos)]
    elif isinstance(demos, np.ndarray):
        raise TypeError(
            "demos must be a mapping name -> array or a list of file paths, got one array; "
            "use pfcs.segment for a single demonstration, or {'name': array}"
        )
    else:
        try:
            seq = list(demos)
        except TypeError:
            raise TypeError(
                f"demos must be a mapping name -> array or a list of file paths, got {type(demos).__name__}"
            ) from None
        bad = [x for x in seq if not isinstance(x, (str, os.PathLike))]
        if bad:
            raise TypeError(
                "a list of demos must hold file paths; for arrays pass a mapping name -> array "
                f"(got an item of type {type(bad[0]).__name__})"
            )
        items = [(os.fspath(x), os.fspath(x)) for x in seq]
    if not items:
        raise ValueError("no demonstrations to segment (demos is empty).")
    names = [n for n, _ in items]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"duplicate demonstration name(s): {', '.join(map(repr, twice))}")
    return items


def _subtask_dict(subtasks: Any, load_options: Mapping[str, Any]) -> Dict[str, np.ndarray]:
    if not isinstance(subtasks, Mapping):
        if isinstance(subtasks, np.ndarray) or isinstance(subtasks, (str, bytes)):
            raise TypeError("subtasks must be a mapping name -> array (or file path), or a list of arrays")
        subtasks = {str(i): v for i, v in enumerate(subtasks)}
    out: Dict[str, np.ndarray] = {}
    for name, v in subtasks.items():
        if isinstance(v, (str, os.PathLike)):
            v = _load(v, load_options)
        if _is_channels(v):  # channels stay channels: segment() combines them
            out[str(name)] = v
            continue
        out[str(name)] = np.ascontiguousarray(as_matrix(v, f"sub-task {str(name)!r}"))
    if not out:
        raise ValueError("no sub-tasks given.")
    return out


def _is_channels(v: Any) -> bool:
    from .channels import Demonstration

    return isinstance(v, (Mapping, Demonstration))


def _load(path: PathLike, load_options: Mapping[str, Any]) -> Any:
    """A demonstration file: with ``channels`` in the options (Fetch .h5 files) the
    :class:`pfcs.channels.Demonstration` of :func:`pfcs.io.load_channels`, else the array
    of :func:`pfcs.io.load`."""
    from . import io

    channels = load_options.get("channels")
    if channels:
        return io.load_channels(path, list(channels))
    return io.load(path, **_options_for(path, load_options))


def _options_for(path: PathLike, load_options: Mapping[str, Any]) -> Dict[str, Any]:
    """Recording-only options (topic, frame, field, joints) only go to recordings."""
    from .io import _is_bag_path

    opts = dict(load_options)
    opts.pop("channels", None)  # read by _load
    if not _is_bag_path(path):
        for k in ("topic", "frame", "field", "joints"):
            opts.pop(k, None)
    return opts


# ---------------------------------------------------------------------------
# one demonstration (runs locally or on a worker)


def _run_one(
    name: str,
    demo: Any,
    subtasks: Mapping[str, np.ndarray],
    metric: str,
    mode: str,
    method: str,
    load_options: Mapping[str, Any],
    preprocess: Optional[Callable[[np.ndarray], np.ndarray]],
    keep_labels: bool,
    warp_options: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Any]:
    """Segment one demonstration; plain data out (picklable, no extension objects)."""
    start = time.perf_counter()
    if isinstance(demo, (str, os.PathLike)):
        X = _load(demo, load_options)
    elif not _is_channels(demo):
        X = as_matrix(demo, f"demonstration {name!r}")
    else:
        X = demo
    if preprocess is not None:
        X = _preprocessed(X, preprocess)
    seg = segment(X, subtasks, metric=metric, mode=mode, method=method, **(warp_options or {}))
    seconds = time.perf_counter() - start
    dims = sum(np.shape(a)[1] for a in X.values()) if _is_channels(X) else X.shape[1]
    rows = [
        (s.label, s.name, int(s.start), int(s.stop), float(s.score), float(c))
        for s, c in zip(seg.segments, seg.confidence)
    ]
    return {
        "name": name,
        "samples": int(len(seg.labels)),
        "dims": int(dims),
        "names": list(seg.names),
        "rows": rows,
        "unlabelled": int(np.count_nonzero(seg.labels < 0)),
        "seconds": seconds,
        "labels": seg.labels if keep_labels else None,
        "error": None,
    }


def _preprocessed(X: Any, preprocess: Callable[[np.ndarray], np.ndarray]) -> Any:
    """``preprocess`` applied to an array, or to each channel of a demonstration."""
    if not _is_channels(X):
        return preprocess(X)
    from .channels import Demonstration

    return Demonstration({c: preprocess(a) for c, a in X.items()}, getattr(X, "time", None))


def _failed(name: str, exc: BaseException) -> Dict[str, Any]:
    return {"name": name, "samples": 0, "dims": 0, "names": [], "rows": [], "unlabelled": 0,
            "seconds": 0.0, "labels": None, "error": f"{type(exc).__name__}: {exc}"}


# ---------------------------------------------------------------------------
# progress


class _Progress:
    """tqdm if installed, else a counter on stderr; silent unless enabled and stderr is a TTY."""

    def __init__(self, total: int, enabled: bool, desc: str = "pfcs"):
        stream = sys.stderr
        self.enabled = bool(enabled) and hasattr(stream, "isatty") and stream.isatty()
        self.total, self.n, self.bar = total, 0, None
        self.desc = desc
        if not self.enabled:
            return
        try:
            from tqdm.auto import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None:
            self.bar = tqdm(total=total, desc=desc, unit="demo", file=stream, dynamic_ncols=True)
        else:
            self._plain()

    def _plain(self) -> None:
        sys.stderr.write(f"\r{self.desc}: {self.n}/{self.total} demos")
        sys.stderr.flush()

    def update(self, name: str) -> None:
        self.n += 1
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix_str(Path(name).name[-30:], refresh=False)
            self.bar.update(1)
        else:
            self._plain()

    def close(self) -> None:
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.close()
        else:
            sys.stderr.write("\n")
            sys.stderr.flush()


# ---------------------------------------------------------------------------
# result


def _csv_cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return v


@dataclass(frozen=True, repr=False, eq=False)
class BatchResult:
    """The result of :func:`segment_many`.

    Attributes
    ----------
    names : tuple of str
        The sub-tasks' names.
    demos : tuple of str
        The demonstrations' names (for files, the paths), in input order.
    metric, mode, method : str
        The choices.
    labels : dict name -> ndarray
        Per demonstration the labels, only with ``keep_labels=True``.
    seconds : float
        Wall time of the whole call.
    """

    names: Tuple[str, ...]
    metric: str
    mode: str
    method: str
    _results: Tuple[Dict[str, Any], ...] = field(repr=False)
    seconds: float = 0.0
    scheduler: Optional[str] = None

    @property
    def demos(self) -> Tuple[str, ...]:
        return tuple(r["name"] for r in self._results)

    @property
    def labels(self) -> Dict[str, np.ndarray]:
        return {r["name"]: r["labels"] for r in self._results if r["labels"] is not None}

    @property
    def errors(self) -> Dict[str, str]:
        """Demonstrations that failed (with ``on_error="record"``): name -> message."""
        return {r["name"]: r["error"] for r in self._results if r["error"]}

    def __len__(self) -> int:
        return sum(len(r["rows"]) for r in self._results)

    # -- tables ------------------------------------------------------------

    def to_records(self) -> List[Dict[str, Any]]:
        """One dict per (demonstration, segment), keys :data:`SEGMENT_COLUMNS`.

        ``label`` -1 / ``name`` None / ``score`` NaN mark an unlabelled run (gaps mode);
        ``stop`` is exclusive; ``segment`` counts the runs of a demonstration from 0;
        ``confidence`` is :attr:`pfcs.Segmentation.confidence` (NaN for the paper's metrics).
        """
        out = []
        for r in self._results:
            for i, (label, name, start, stop, score, conf) in enumerate(r["rows"]):
                out.append({"demo": r["name"], "segment": i, "label": label, "name": name,
                            "start": start, "stop": stop, "samples": stop - start, "score": score,
                            "confidence": conf})
        return out

    def summary_records(self) -> List[Dict[str, Any]]:
        """One dict per demonstration: samples, dims, number of segments, ``segments:<name>``
        (segments per sub-task), unlabelled fraction, seconds, error (None if it worked)."""
        out = []
        for r in self._results:
            counts = {f"segments:{n}": 0 for n in self.names}
            for label, *_ in r["rows"]:
                if label >= 0:
                    counts[f"segments:{self.names[label]}"] += 1
            out.append({
                "demo": r["name"],
                "samples": r["samples"],
                "dims": r["dims"],
                "segments": sum(counts.values()),
                **counts,
                "unlabelled": (r["unlabelled"] / r["samples"]) if r["samples"] else float("nan"),
                "seconds": r["seconds"],
                "error": r["error"],
            })
        return out

    def _table(self, table: str) -> List[Dict[str, Any]]:
        if table == "segments":
            return self.to_records()
        if table == "summary":
            return self.summary_records()
        raise ValueError(f"table must be 'segments' or 'summary', got {table!r}")

    def _columns(self, table: str) -> List[str]:
        if table == "segments":
            return list(SEGMENT_COLUMNS)
        return list(SUMMARY_COLUMNS[:4]) + [f"segments:{n}" for n in self.names] + list(SUMMARY_COLUMNS[4:])

    def to_csv(self, path: PathLike, table: str = "segments") -> Path:
        """Write the segment table (or ``table="summary"``) as CSV; scores are written
        with ``repr`` (round-trip exact), unlabelled scores and names as empty cells."""
        rows, cols = self._table(table), self._columns(table)
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        with p.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(cols)
            for r in rows:
                w.writerow([_csv_cell(r[c]) for c in cols])
        return p

    def to_dict(self) -> Dict[str, Any]:
        """JSON-ready: the choices, the sub-task names, the segments and the summary
        (NaN scores become null)."""
        def clean(rows: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
            return [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()} for r in rows]

        return {"metric": self.metric, "mode": self.mode, "method": self.method,
                "subtasks": list(self.names), "seconds": self.seconds,
                "segments": clean(self.to_records()), "summary": clean(self.summary_records())}

    def to_json(self, path: PathLike) -> Path:
        """Write :meth:`to_dict` as JSON."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(self.to_dict(), indent=1))
        return p

    def to_pandas(self, table: str = "segments") -> Any:
        """The segment table (or ``table="summary"``) as a pandas DataFrame."""
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError("to_pandas needs pandas: `pip install pandas`") from exc
        return pd.DataFrame(self._table(table), columns=self._columns(table))

    def to_parquet(self, path: PathLike, table: str = "segments") -> Path:
        """Write the segment table (or ``table="summary"``) as Parquet (pandas + pyarrow)."""
        try:
            import pandas  # noqa: F401
            import pyarrow  # noqa: F401
        except ImportError as exc:
            raise ImportError(
                'Parquet output needs pandas and pyarrow: `pip install "pfcs[batch]"` '
                "(or `pip install pandas pyarrow`); .csv and .json need nothing."
            ) from exc
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        df = self.to_pandas(table)
        if table == "segments":
            df["name"] = df["name"].astype("string")  # None (unlabelled) -> <NA>, one column type
        else:
            df["error"] = df["error"].astype("string")
        df.to_parquet(p, index=False, engine="pyarrow")
        return p

    def write(self, path: PathLike, table: str = "segments") -> Path:
        """Write by suffix: ``.csv``, ``.json`` (both tables), ``.parquet``/``.pq``."""
        suffix = Path(path).suffix.lower()
        if suffix == ".csv":
            return self.to_csv(path, table)
        if suffix == ".json":
            return self.to_json(path)
        if suffix in (".parquet", ".pq"):
            return self.to_parquet(path, table)
        raise ValueError(f"{path}: use a .csv, .json or .parquet file name")

    # -- text --------------------------------------------------------------

    def __repr__(self) -> str:
        return (f"BatchResult({len(self._results)} demos, {len(self)} segments, metric={self.metric!r}, "
                f"mode={self.mode!r}, errors={len(self.errors)})")

    def __str__(self) -> str:
        summary = self.summary_records()
        cols = ["demo", "samples", "segments"] + [f"segments:{n}" for n in self.names] + ["unlabelled", "seconds"]
        heads = ["demo", "samples", "segments"] + list(self.names) + ["unlabelled", "seconds"]
        shown = summary if len(summary) <= 20 else summary[:10] + summary[-5:]
        body = []
        for r in shown:
            if r["error"]:
                body.append([r["demo"], "-", "-"] + ["-"] * len(self.names) + ["-", "error: " + r["error"][:60]])
                continue
            body.append([r["demo"], str(r["samples"]), str(r["segments"])]
                        + [str(r[c]) for c in cols[3:-2]]
                        + [f"{100 * r['unlabelled']:.1f}%", f"{r['seconds']:.3f}"])
        table = [heads] + body
        widths = [max(len(row[i]) for row in table) for i in range(len(heads))]
        lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths)))
                 for row in table]
        if len(summary) > len(shown):
            lines.insert(11, f"... {len(summary) - len(shown)} more")
        ok = [r for r in summary if not r["error"]]
        samples = sum(r["samples"] for r in ok)
        unl = sum(r["unlabelled"] * r["samples"] for r in ok) / samples if samples else float("nan")
        where = f" on {self.scheduler}" if self.scheduler else ""
        lines.append(
            f"{len(summary)} demos ({len(self.errors)} failed), {samples} samples, "
            f"{sum(r['segments'] for r in ok)} segments, {100 * unl:.1f}% unlabelled; "
            f"metric {self.metric}, mode {self.mode}; {self.seconds:.2f} s{where}"
        )
        return "\n".join(lines)


# ---------------------------------------------------------------------------
# the call


def segment_many(
    demos: Any,
    subtasks: Any,
    *,
    metric: Optional[str] = None,
    mode: Optional[str] = None,
    method: str = "auto",
    progress: bool = True,
    client: Any = None,
    load_options: Optional[Mapping[str, Any]] = None,
    preprocess: Optional[Callable[[np.ndarray], np.ndarray]] = None,
    on_error: str = "raise",
    keep_labels: bool = False,
    channels: Optional[Sequence[str]] = None,
    order: Optional[Sequence[str]] = None,
    max_advance: Any = None,
    features: Optional[str] = None,
) -> BatchResult:
    """Segment many demonstrations with the same sub-tasks.

    Parameters
    ----------
    demos : mapping name -> array_like, or sequence of paths (or a directory / glob string)
        The demonstrations. Paths are read with :func:`pfcs.io.load` where the work runs
        (on the workers, with ``client=``: they must see the files).
    subtasks : mapping name -> array_like or path, or a sequence of arrays
        As for :func:`pfcs.segment`; paths are loaded here, once.
    metric, mode, method : str
        As for :func:`pfcs.segment` (defaults: ``"warp"``, ``"subset"``).
    progress : bool, default True
        A progress bar on stderr (tqdm if installed, else a counter); only on a terminal.
    client : dask.distributed.Client or str, optional
        Run on a Dask cluster: a ``Client``, or a scheduler address such as
        ``"tcp://host:8786"`` (a client is opened and closed for the call). The sub-tasks
        are scattered to every worker once (``broadcast=True``) and reused by all tasks;
        one task per demonstration. Results equal the local run bit for bit.
    load_options : mapping, optional
        Keyword arguments for :func:`pfcs.io.load` on demonstration and sub-task files
        (``columns``, ``key``; ``topic``/``frame``/``field``/``joints`` go to
        recordings only).
    preprocess : callable, optional
        Applied to every demonstration after loading (e.g.
        ``pfcs.preprocess.parse_smoothing("savgol:301:2")``); not to the sub-tasks.
        With a cluster of processes it must be picklable.
    on_error : {"raise", "record"}
        ``"record"`` keeps going when a demonstration fails and reports it in
        :attr:`BatchResult.errors` and the summary's ``error`` column.
    keep_labels : bool, default False
        Keep every demonstration's per-sample labels (:attr:`BatchResult.labels`).
    channels : sequence of str, optional
        Fetch recorder ``.h5`` files: read these channels of every demonstration and
        sub-task file with :func:`pfcs.io.load_channels` (e.g. ``["position",
        "gripper_log"]``, what ``pfcs segment`` uses by default for warp) and segment them
        together, as :func:`pfcs.segment` does with channels; `preprocess` then applies to
        each channel.
    order, max_advance, features : optional
        ``metric="warp"``: as for :func:`pfcs.segment`, the same for every demonstration
        (checked once, before any demonstration is read).

    Returns
    -------
    BatchResult
        Rows in the order of `demos`, whatever order the work finished in.
    """
    from .segment import METHODS, _choice, _metric_and_mode

    metric, mode = _metric_and_mode(metric, mode)
    method = _choice(method, METHODS, "method")
    if on_error not in ("raise", "record"):
        raise ValueError(f"on_error must be 'raise' or 'record', got {on_error!r}")
    load_options = dict(load_options or {})
    if channels is not None:
        from .io import _channel_list

        load_options["channels"] = list(_channel_list(channels))  # unknown names fail before any file is read
    items = _demo_items(demos)
    subs = _subtask_dict(subtasks, load_options)
    names = tuple(subs)
    warp_options = _warp_options(metric, mode, names, order=order, max_advance=max_advance, features=features)
    started = time.perf_counter()
    bar = _Progress(len(items), progress)
    try:
        if client is None:
            results = _run_local(items, subs, metric, mode, method, load_options, preprocess, on_error, keep_labels, bar,
                                 warp_options)
            where = None
        else:
            results, where = _run_dask(client, items, subs, metric, mode, method, load_options, preprocess,
                                       on_error, keep_labels, bar, warp_options)
    finally:
        bar.close()
    return BatchResult(names, metric, mode, method, tuple(results), time.perf_counter() - started, where)


def _warp_options(metric: str, mode: str, names: Tuple[str, ...], **given: Any) -> Dict[str, Any]:
    """The warp's options that were given, checked as :func:`pfcs.segment` checks them (a
    bad one fails the batch at once, not every demonstration in turn)."""
    from .features import FEATURES
    from .segment import _choice, _max_advance, _order_indices

    options = {k: v for k, v in given.items() if v is not None}
    if options and metric != "warp":
        raise ValueError(f"{', '.join(options)} appl{'ies' if len(options) == 1 else 'y'} to metric='warp' only")
    if "order" in options:
        _order_indices(options["order"], names, mode)
    if "max_advance" in options:
        _max_advance(options["max_advance"])
    if "features" in options:
        _choice(options["features"], FEATURES, "features")
    return options


def _run_local(items, subs, metric, mode, method, load_options, preprocess, on_error, keep_labels, bar,
               warp_options=None):
    results = []
    for name, demo in items:
        try:
            results.append(_run_one(name, demo, subs, metric, mode, method, load_options, preprocess, keep_labels,
                                    warp_options))
        except Exception as exc:
            if on_error == "raise":
                raise
            results.append(_failed(name, exc))
        bar.update(name)
    return results


def _sendable(name: str, demo: Any) -> np.ndarray:
    """The demonstration as the contiguous float64 array scattered to a worker; MemoryError
    (before copying) where that copy would not fit in the memory available."""
    X = as_matrix(demo, f"demonstration {name!r}")
    limit = _memory.limit()
    if not X.flags.c_contiguous and limit is not None and 8 * X.size > limit:
        raise MemoryError(
            f"demonstration {name!r} ({X.shape[0]} x {X.shape[1]}) needs a contiguous copy of {8 * X.size} bytes "
            f"({8 * X.size / 2**30:.1f} GiB) to be sent to the cluster, more than the memory available "
            f"({limit / 2**30:.1f} GiB); split it into pieces, or save it to a file the workers read"
        )
    return np.ascontiguousarray(X)


def _run_dask(client, items, subs, metric, mode, method, load_options, preprocess, on_error, keep_labels, bar,
              warp_options=None):
    try:
        from distributed import Client, as_completed
    except ImportError as exc:
        raise ImportError(
            'client= needs dask.distributed: `pip install "pfcs[dask]"` (or `pip install "dask[distributed]"`).'
        ) from exc
    own = isinstance(client, str)
    if own:
        address = client
        client = Client(address)
    elif not isinstance(client, Client):
        raise TypeError(f"client must be a dask.distributed.Client or a scheduler address, got {type(client).__name__}")
    try:
        where = getattr(client.scheduler, "address", None) or "dask"
        # One future for the whole mapping (scattering the dict itself would use its keys,
        # the sub-task names, as cluster-wide keys: two calls with different sub-tasks of the
        # same names would collide). broadcast: a copy on every worker, reused by every task.
        (sub_future,) = client.scatter([subs], broadcast=True, hash=False)
        futures = {}
        failed: Dict[str, Dict[str, Any]] = {}
        for name, demo in items:
            if not isinstance(demo, (str, os.PathLike)):
                try:
                    demo = client.scatter(_sendable(name, demo), hash=False)
                except MemoryError as exc:
                    if on_error == "raise":
                        raise
                    failed[name] = _failed(name, exc)
                    bar.update(name)
                    continue
            f = client.submit(_run_one, name, demo, sub_future, metric, mode, method, load_options, preprocess,
                              keep_labels, warp_options, pure=False, key=f"pfcs-segment-{len(futures)}-{abs(hash(name))}")
            futures[f] = name
        done: Dict[str, Dict[str, Any]] = dict(failed)
        for f in as_completed(list(futures)):
            name = futures[f]
            try:
                done[name] = f.result()
            except Exception as exc:
                if on_error == "raise":
                    for g in futures:
                        g.cancel()
                    raise
                done[name] = _failed(name, exc)
            bar.update(name)
        return [done[name] for name, _ in items], where
    finally:
        if own:
            client.close()
