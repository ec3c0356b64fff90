"""Demonstrations from robot recordings: ROS 1 bags, ROS 2 bags and MCAP files.

Reading uses the pure-Python `rosbags <https://pypi.org/project/rosbags/>`_ package
(``pip install "pfcs[ros]"``); no ROS installation is needed.

* :func:`load_bag` -- one topic as ``(times_s, array)``.
* :func:`bag_topics` -- the topics of a recording with their types and message counts.
* :func:`bag_frames` -- the frames of a ``/tf`` topic (child frame -> parent, count).
* :func:`align` -- several streams on one clock (linear interpolation for continuous
  channels, previous-value hold for discrete ones).
* :func:`is_bag` -- whether a path is a recording this module reads.

Recordings
----------
``*.bag``
    ROS 1 bag (rosbag v2.0).
``*.mcap``
    A single MCAP file (as written by ``ros2 bag record -s mcap``).
a directory containing ``metadata.yaml``
    A ROS 2 bag (sqlite3 ``.db3`` or MCAP storage).

Message types and fields
------------------------
================================  ==========================================  =======
type                              ``field`` (default first)                    columns
================================  ==========================================  =======
geometry_msgs/PoseStamped         ``position``, ``orientation``, ``pose``      3, 4, 7
geometry_msgs/PointStamped        ``position``                                 3
geometry_msgs/TransformStamped    ``position``, ``orientation``, ``pose``      3, 4, 7
tf2_msgs/TFMessage (``/tf``)      as TransformStamped; ``frame=`` chooses      3, 4, 7
                                  the transform by its ``child_frame_id``
sensor_msgs/JointState            ``position``, ``velocity``, ``effort``;      n joints
                                  ``joints=`` chooses joints by name
nav_msgs/Odometry                 ``position``, ``orientation``, ``pose``,     3, 4, 7,
                                  ``linear``, ``angular``, ``twist``           3, 3, 6
================================  ==========================================  =======

``translation``/``rotation``/``quaternion`` are accepted as aliases of ``position`` and
``orientation``. Orientations are quaternions ``qx qy qz qw``. Any other ``field``
containing a dot (or naming an attribute of the message) is followed as an attribute
path, e.g. ``field="data"`` for ``std_msgs/Float64`` or
``field="wrench.force"`` for ``geometry_msgs/WrenchStamped``; it must lead to a number,
a vector (``x y z`` [``w``]) or a numeric array.

Time stamps
-----------
``clock="auto"`` (the default) uses the messages' ``header.stamp`` unless every one of
them is zero (a publisher that leaves it unset), then the time the recorder received
the message; ``clock="header"`` and ``clock="bag"`` force one of the two. Times are in
seconds (float64), absolute (Unix time) unless ``relative=True``, which subtracts the
recording's start time -- the same origin for every topic of the recording, so streams
read with ``relative=True`` stay comparable. Samples are returned in time order.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from ._messages import (
    _FIELD_ALIASES,
    _POSE_FIELDS,
    _XYZ,
    SUPPORTED_TYPES,
    _describe_frames,
    _frame_key,
    _generic_values,
    _normal_type,
    _pose_columns,
    _pose_values,
    _resolve_attr,
    _stamp_ns,
    _transforms,
    _vec,
)

__all__ = [
    "load_bag",
    "read_bag",
    "bag_topics",
    "bag_frames",
    "align",
    "is_bag",
    "BagStream",
    "BAG_SUFFIXES",
    "SUPPORTED_TYPES",
]

PathLike = Union[str, "os.PathLike[str]"]  # noqa: F821 - only for annotations

#: File suffixes read as recordings (a ROS 2 bag is a directory with ``metadata.yaml``).
BAG_SUFFIXES = (".bag", ".mcap")


def _require_rosbags() -> Any:
    try:
        import rosbags.highlevel  # noqa: F401
        import rosbags.typesys  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "Reading ROS bags and MCAP files needs the 'rosbags' package, which is not "
            'installed. Install it with `pip install "pfcs[ros]"` (or `pip install rosbags`).'
        ) from exc
    import rosbags

    return rosbags


def is_bag(path: PathLike) -> bool:
    """True for a ``.bag`` or ``.mcap`` path, or a directory holding ``metadata.yaml``."""
    p = Path(path).expanduser()
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    return p.suffix.lower() in BAG_SUFFIXES


def _check_bag_path(path: PathLike) -> Path:
    p = Path(path).expanduser()
    if not p.exists():
        raise FileNotFoundError(f"No such file or directory: '{p}'.")
    if p.is_dir():
        if not (p / "metadata.yaml").is_file():
            raise ValueError(
                f"'{p}' is a directory without metadata.yaml, so not a ROS 2 bag "
                "(a ROS 2 bag is the directory that `ros2 bag record` writes)."
            )
        return p
    if p.suffix.lower() == ".db3":
        raise ValueError(
            f"'{p}' is the database inside a ROS 2 bag; pass the bag's directory "
            f"('{p.parent}', which holds metadata.yaml) instead."
        )
    if p.suffix.lower() not in BAG_SUFFIXES:
        raise ValueError(
            f"'{p}' is not a recording pfcs reads: expected a .bag (ROS 1) or .mcap file, or "
            "a ROS 2 bag directory (with metadata.yaml)."
        )
    if p.stat().st_size == 0:
        raise ValueError(f"'{p}' is empty (0 bytes).")
    return p


class _Bag:
    """An open recording (context manager around rosbags' AnyReader)."""

    def __init__(self, path: PathLike):
        _require_rosbags()
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        self.path = _check_bag_path(path)
        is1 = self.path.suffix.lower() == ".bag"
        store = get_typestore(Stores.ROS1_NOETIC if is1 else Stores.ROS2_HUMBLE)
        try:
            self.reader = AnyReader([self.path], default_typestore=store)
        except FileNotFoundError:
            raise
        except Exception as exc:  # rosbags' reader errors: corrupt, truncated, wrong format
            raise ValueError(f"'{self.path}' is not a readable recording: {exc}") from exc

    def __enter__(self) -> "_Bag":
        try:
            self.reader.open()
        except Exception as exc:
            raise ValueError(f"'{self.path}' is not a readable recording: {exc}") from exc
        return self

    def __exit__(self, *exc: Any) -> None:
        self.reader.close()

    def topics(self) -> Dict[str, Tuple[str, int]]:
        out: Dict[str, Tuple[str, int]] = {}
        for con in self.reader.connections:
            typ, n = out.get(con.topic, (con.msgtype, 0))
            out[con.topic] = (typ, n + (con.msgcount or 0))
        return dict(sorted(out.items()))

    def describe_topics(self) -> str:
        tops = self.topics()
        if not tops:
            return "no topics at all"
        return ", ".join(f"{t} ({typ}, {n} messages)" for t, (typ, n) in tops.items())

    def connections(self, topic: str) -> list:
        cons = [c for c in self.reader.connections if c.topic == topic]
        if not cons:
            close = difflib.get_close_matches(topic, list(self.topics()), n=3)
            hint = (" Did you mean: " + ", ".join(map(repr, close)) + "?") if close else ""
            raise ValueError(
                f"'{self.path}' has no topic {topic!r}; it has: {self.describe_topics()}.{hint}"
            )
        return cons

    def messages(self, topic: str) -> Iterable[Tuple[int, Any]]:
        """(receive time in ns, deserialized message) in the recording's order."""
        cons = self.connections(topic)
        try:
            for con, t, raw in self.reader.messages(connections=cons):
                yield t, self.reader.deserialize(raw, con.msgtype)
        except ValueError:
            raise
        except Exception as exc:
            raise ValueError(f"'{self.path}': cannot read topic {topic!r}: {exc}") from exc


def bag_topics(path: PathLike) -> Dict[str, Tuple[str, int]]:
    """The topics of a recording: ``{topic: (message type, number of messages)}``."""
    with _Bag(path) as bag:
        return bag.topics()


def bag_frames(path: PathLike, topic: str = "/tf") -> Dict[str, Tuple[str, int]]:
    """The frames of a TF topic: ``{child_frame_id: (parent frame_id, number of transforms)}``."""
    with _Bag(path) as bag:
        return _frames(bag, topic)


def _frames(bag: _Bag, topic: str) -> Dict[str, Tuple[str, int]]:
    out: Dict[str, Tuple[str, int]] = {}
    for _, msg in bag.messages(topic):
        for tr in _transforms(msg):
            parent, n = out.get(tr.child_frame_id, (tr.header.frame_id, 0))
            out[tr.child_frame_id] = (parent, n + 1)
    return dict(sorted(out.items()))


@dataclass(frozen=True)
class BagStream:
    """One channel read from a recording (what :func:`read_bag` returns).

    ``times`` in seconds (float64, increasing), ``values`` float64 ``(T, d)``, ``columns``
    the names of the ``d`` columns (``x y z``, ``qx qy qz qw``, joint names, ...),
    ``msgtype`` the topic's message type and ``frame`` the child frame of a TF stream.
    """

    times: np.ndarray
    values: np.ndarray
    columns: Tuple[str, ...]
    topic: str
    msgtype: str
    field: str
    frame: Optional[str] = None


def read_bag(
    path: PathLike,
    topic: Optional[str] = None,
    field: Optional[str] = None,
    frame: Optional[str] = None,
    *,
    joints: Optional[Sequence[str]] = None,
    clock: str = "auto",
    relative: bool = False,
) -> BagStream:
    """Like :func:`load_bag`, also returning the column names and the resolved choices."""
    if clock not in ("auto", "header", "bag"):
        raise ValueError(f"clock must be 'auto', 'header' or 'bag', got {clock!r}.")
    if isinstance(joints, str):
        joints = [j for j in joints.split(",") if j]
    with _Bag(path) as bag:
        p = bag.path
        tops = bag.topics()
        if topic is None:
            known = [t for t, (typ, _) in tops.items() if _normal_type(typ) in SUPPORTED_TYPES]
            if len(known) != 1:
                raise ValueError(
                    f"'{p}': choose a topic with topic=... (--topic); "
                    + ("it has several of the supported types" if known else "none has a supported type")
                    + f". Topics: {bag.describe_topics()}."
                )
            topic = known[0]
        cons = bag.connections(topic)  # raises for a missing topic
        msgtype = _normal_type(cons[0].msgtype)
        count = sum(c.msgcount or 0 for c in cons)
        fields = SUPPORTED_TYPES.get(msgtype)
        generic = field is not None and ("." in field or fields is None or
                                         _FIELD_ALIASES.get(field, field) not in fields)
        if fields is None and field is None:
            raise ValueError(
                f"'{p}': topic {topic!r} has type {msgtype}, which pfcs does not read by itself; "
                "supported: " + ", ".join(SUPPORTED_TYPES)
                + ". For another type pass field='attribute.path' (e.g. field='data')."
            )
        if field is None:
            assert fields is not None
            field = fields[0]
        elif not generic:
            field = _FIELD_ALIASES.get(field, field)
        is_tf = msgtype in ("tf2_msgs/msg/TFMessage", "geometry_msgs/msg/TransformStamped")
        if frame is not None and not is_tf:
            raise ValueError(
                f"'{p}': frame= applies to TF topics (tf2_msgs/TFMessage, TransformStamped); "
                f"topic {topic!r} has type {msgtype}."
            )
        if joints is not None and msgtype != "sensor_msgs/msg/JointState":
            raise ValueError(
                f"'{p}': joints= applies to sensor_msgs/JointState topics; topic {topic!r} has "
                f"type {msgtype}."
            )
        if count == 0:
            raise ValueError(f"'{p}': topic {topic!r} ({msgtype}) has no messages.")
        if is_tf and not generic:
            frames = _frames(bag, topic)
            if frame is None:
                if len(frames) != 1:
                    raise ValueError(
                        f"'{p}': topic {topic!r} carries {len(frames)} frames; choose one with "
                        f"frame=... (--frame): {_describe_frames(frames)}."
                    )
                frame = next(iter(frames))
            else:
                match = [c for c in frames if _frame_key(c) == _frame_key(frame)]
                if not match:
                    close = difflib.get_close_matches(frame, list(frames), n=3)
                    hint = (" Did you mean: " + ", ".join(map(repr, close)) + "?") if close else ""
                    raise ValueError(
                        f"'{p}': topic {topic!r} has no transform with child frame {frame!r}; "
                        f"its frames: {_describe_frames(frames)}.{hint}"
                    )
                frame = match[0]

        bag_t: List[int] = []
        head_t: List[Optional[int]] = []
        rows: List[List[float]] = []
        columns: List[str] = []
        name_sets: Dict[Tuple[str, ...], int] = {}
        for t, msg in bag.messages(topic):
            if generic:
                assert field is not None
                vals, cols = _generic_values(_resolve_attr(msg, field, p, topic), field, p, topic)
                if not columns:
                    columns = cols
                elif len(cols) != len(columns):
                    raise ValueError(
                        f"'{p}': topic {topic!r}: field {field!r} has {len(cols)} values in one "
                        f"message and {len(columns)} in an earlier one."
                    )
                bag_t.append(t)
                head_t.append(_stamp_ns(msg))
                rows.append(vals)
            elif is_tf:
                for tr in _transforms(msg):
                    if _frame_key(tr.child_frame_id) != _frame_key(frame or ""):
                        continue
                    bag_t.append(t)
                    head_t.append(_stamp_ns(tr))
                    rows.append(_pose_values(tr.transform.translation, tr.transform.rotation, field))
                columns = _pose_columns(field)
            elif msgtype == "sensor_msgs/msg/JointState":
                names = tuple(str(n) for n in msg.name)
                name_sets[names] = name_sets.get(names, 0) + 1
                values = np.asarray(getattr(msg, field), dtype=np.float64)
                if len(values) == 0 and len(names):
                    continue  # this message does not carry the field (checked below)
                if len(values) != len(names):
                    raise ValueError(
                        f"'{p}': topic {topic!r}: a JointState message has {len(names)} names "
                        f"but {len(values)} {field} values."
                    )
                want = tuple(joints) if joints is not None else None
                if want is None:
                    if columns and tuple(columns) != names:
                        continue  # another publisher's joints (reported below)
                    columns = list(names)
                    rows.append(values.tolist())
                else:
                    index = {n: i for i, n in enumerate(names)}
                    if not all(j in index for j in want):
                        continue
                    columns = list(want)
                    rows.append([float(values[index[j]]) for j in want])
                bag_t.append(t)
                head_t.append(_stamp_ns(msg))
            elif msgtype == "nav_msgs/msg/Odometry":
                if field in _POSE_FIELDS:
                    rows.append(_pose_values(msg.pose.pose.position, msg.pose.pose.orientation, field))
                else:
                    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
                    rows.append(
                        {"linear": _vec(lin, _XYZ), "angular": _vec(ang, _XYZ)}.get(field)
                        or _vec(lin, _XYZ) + _vec(ang, _XYZ)
                    )
                columns = _pose_columns(field)
                bag_t.append(t)
                head_t.append(_stamp_ns(msg))
            elif msgtype == "geometry_msgs/msg/PointStamped":
                rows.append(_vec(msg.point, _XYZ))
                columns = list(_XYZ)
                bag_t.append(t)
                head_t.append(_stamp_ns(msg))
            else:  # PoseStamped
                rows.append(_pose_values(msg.pose.position, msg.pose.orientation, field))
                columns = _pose_columns(field)
                bag_t.append(t)
                head_t.append(_stamp_ns(msg))

        if msgtype == "sensor_msgs/msg/JointState" and not generic:
            if joints is None and len(name_sets) > 1:
                sets = "; ".join(f"[{', '.join(k)}] ({n} messages)" for k, n in name_sets.items())
                raise ValueError(
                    f"'{p}': topic {topic!r} has messages with different joint names; choose "
                    f"joints with joints=[...] (--joints a,b,c): {sets}."
                )
            if not rows:
                every = sorted({n for k in name_sets for n in k})
                if joints is not None and not any(all(j in k for j in joints) for k in name_sets):
                    missing = [j for j in joints if j not in every]
                    raise ValueError(
                        f"'{p}': topic {topic!r} has no joint(s) {', '.join(map(repr, missing))}; "
                        f"its joints: {', '.join(every)}."
                    )
                raise ValueError(f"'{p}': topic {topic!r}: no message carries joint {field} values.")
        if not rows:  # pragma: no cover - guarded above
            raise ValueError(f"'{p}': topic {topic!r}: no samples.")

        bag_ns = np.array(bag_t, dtype=np.int64)
        stamps = None if any(h is None for h in head_t) else np.array(head_t, dtype=np.int64)
        if clock == "header":
            if stamps is None:
                raise ValueError(
                    f"'{p}': topic {topic!r} ({msgtype}) has no header stamps; use clock='bag' "
                    "(the recorder's receive times)."
                )
            ns = stamps
        elif clock == "bag" or stamps is None or not stamps.any():
            ns = bag_ns
        else:
            ns = stamps
        order = np.argsort(ns, kind="stable")
        ns = ns[order]
        if relative:
            t0 = int(bag.reader.start_time)
            times = (ns - t0).astype(np.float64) * 1e-9
        else:
            sec = ns // 1_000_000_000
            times = sec.astype(np.float64) + (ns - sec * 1_000_000_000).astype(np.float64) * 1e-9
        values = np.ascontiguousarray(np.asarray(rows, dtype=np.float64)[order])
        return BagStream(times, values, tuple(columns), topic, msgtype, field, frame)


def load_bag(
    path: PathLike,
    topic: Optional[str] = None,
    field: Optional[str] = None,
    frame: Optional[str] = None,
    *,
    joints: Optional[Sequence[str]] = None,
    clock: str = "auto",
    relative: bool = False,
) -> Tuple[np.ndarray, np.ndarray]:
    """Read one topic of a ROS 1 bag, a ROS 2 bag or an MCAP file.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.bag`` file (ROS 1), a ``.mcap`` file, or a ROS 2 bag directory (with
        ``metadata.yaml``).
    topic : str, optional
        The topic, e.g. ``"/tf"``, ``"/joint_states"``. Optional if exactly one topic
        has a supported type.
    field : str, optional
        What to read from each message (see the module documentation): ``position``
        (default), ``orientation`` or ``pose`` for poses, transforms and odometry;
        ``linear``/``angular``/``twist`` for odometry velocities; ``position``,
        ``velocity`` or ``effort`` for joint states; or an attribute path.
    frame : str, optional
        For ``tf2_msgs/TFMessage`` (``/tf``) and ``TransformStamped`` topics: the
        ``child_frame_id`` of the transform to read (a leading ``/`` is ignored).
        Optional if the topic carries a single frame.
    joints : sequence of str, optional
        For ``sensor_msgs/JointState``: the joints, in this order (messages lacking one
        of them are skipped). Default: every joint, in the order of the messages (which
        must then all name the same joints).
    clock : {"auto", "header", "bag"}
        Which time stamps: see the module documentation.
    relative : bool, default False
        Subtract the recording's start time.

    Returns
    -------
    times : numpy.ndarray, float64, shape (T,)
        Seconds, in increasing order.
    values : numpy.ndarray, float64, shape (T, d)

    Raises
    ------
    FileNotFoundError
        The path does not exist.
    ValueError
        Not a readable recording; the topic is missing (the message lists the topics with
        their types); an unsupported type without ``field``; the frame is not on the topic
        (the frames are listed); missing joints (the joints are listed); and so on.
    ImportError
        ``rosbags`` is not installed (``pip install "pfcs[ros]"``).

    Examples
    --------
    >>> t, xyz = load_bag("run.bag", "/tf", frame="gripper_link")  # doctest: +SKIP
    >>> t, q = load_bag("run.mcap", "/joint_states", joints=["j1", "j2"])  # doctest: +SKIP
    """
    s = read_bag(path, topic, field, frame, joints=joints, clock=clock, relative=relative)
    return s.times, s.values


# Streams on one clock: defined in pfcs.io.align, exported here as before (and listed last).
from .align import align  # noqa: E402
