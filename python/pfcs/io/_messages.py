"""ROS messages as numbers: the message types :mod:`pfcs.io.bags` reads by name, their
fields and column names, and how a field (or an attribute path) becomes a row of floats."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

_POSE_FIELDS = ("position", "orientation", "pose")
_ODOM_FIELDS = _POSE_FIELDS + ("linear", "angular", "twist")
_JOINT_FIELDS = ("position", "velocity", "effort")

#: Message types with named fields (ROS 2 spelling; ROS 1 names such as
#: ``geometry_msgs/PoseStamped`` are the same types) -> their fields, default first.
SUPPORTED_TYPES: Dict[str, Tuple[str, ...]] = {
    "geometry_msgs/msg/PoseStamped": _POSE_FIELDS,
    "geometry_msgs/msg/PointStamped": ("position",),
    "geometry_msgs/msg/TransformStamped": _POSE_FIELDS,
    "tf2_msgs/msg/TFMessage": _POSE_FIELDS,
    "sensor_msgs/msg/JointState": _JOINT_FIELDS,
    "nav_msgs/msg/Odometry": _ODOM_FIELDS,
}

_FIELD_ALIASES = {
    "translation": "position",
    "positions": "position",
    "xyz": "position",
    "rotation": "orientation",
    "quaternion": "orientation",
    "velocities": "velocity",
    "efforts": "effort",
    "linear_velocity": "linear",
    "angular_velocity": "angular",
}

_XYZ = ("x", "y", "z")
_QUAT = ("qx", "qy", "qz", "qw")


def _normal_type(msgtype: str) -> str:
    """``pkg/Name`` -> ``pkg/msg/Name`` (rosbags reports ROS 1 types in the ROS 2 form)."""
    parts = msgtype.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return msgtype


def _stamp_ns(msg: Any) -> Optional[int]:
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return None
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _frame_key(name: str) -> str:
    return name.lstrip("/")


def _transforms(msg: Any) -> list:
    if hasattr(msg, "transforms"):
        return list(msg.transforms)
    return [msg]


def _describe_frames(frames: Mapping[str, Tuple[str, int]]) -> str:
    if not frames:
        return "no transforms at all"
    return ", ".join(f"{c} (parent {p or '-'}, {n} transforms)" for c, (p, n) in frames.items())


def _vec(v: Any, names: Sequence[str]) -> List[float]:
    return [float(getattr(v, n)) for n in names]


def _pose_values(position: Any, orientation: Any, field: str) -> List[float]:
    if field == "position":
        return _vec(position, _XYZ)
    if field == "orientation":
        return _vec(orientation, ("x", "y", "z", "w"))
    return _vec(position, _XYZ) + _vec(orientation, ("x", "y", "z", "w"))


def _pose_columns(field: str) -> List[str]:
    return {
        "position": list(_XYZ),
        "orientation": list(_QUAT),
        "pose": list(_XYZ) + list(_QUAT),
        "linear": ["vx", "vy", "vz"],
        "angular": ["wx", "wy", "wz"],
        "twist": ["vx", "vy", "vz", "wx", "wy", "wz"],
    }[field]


def _resolve_attr(msg: Any, path: str, p: Path, topic: str) -> Any:
    obj = msg
    for part in path.split("."):
        if not hasattr(obj, part):
            have = [a for a in getattr(type(obj), "__dataclass_fields__", {}) if a != "__msgtype__"]
            raise ValueError(
                f"'{p}': topic {topic!r} ({getattr(msg, '__msgtype__', type(msg).__name__)}): "
                f"field {path!r} not found ({part!r} is not an attribute"
                + (f"; there are: {', '.join(have)}" if have else "")
                + ")."
            )
        obj = getattr(obj, part)
    return obj


def _generic_values(value: Any, path: str, p: Path, topic: str) -> Tuple[List[float], List[str]]:
    if isinstance(value, (bool, int, float, np.integer, np.floating, np.bool_)):
        return [float(value)], [path]
    if all(hasattr(value, n) for n in _XYZ):
        names = list(_XYZ) + (["w"] if hasattr(value, "w") else [])
        return _vec(value, names), names
    arr = np.asarray(value)
    if arr.dtype.kind in "biuf" and arr.ndim == 1:
        return [float(x) for x in arr], [f"{path}[{i}]" for i in range(len(arr))]
    raise ValueError(
        f"'{p}': topic {topic!r}: field {path!r} is {type(value).__name__}, not a number, a "
        "vector (x, y, z) or a numeric array."
    )
