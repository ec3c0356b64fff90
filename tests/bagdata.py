"""Write real ROS 1 / ROS 2 / MCAP recordings with rosbags' own writers, for the tests.

``write_recording(path, kind)`` writes the same content in every format:

* ``/pose``   geometry_msgs/PoseStamped at 50 Hz
* ``/tf``     tf2_msgs/TFMessage at 100 Hz, two transforms per message (``gripper_link``
  and ``camera_link``, both children of ``base_link``)
* ``/joint_states`` sensor_msgs/JointState at 30 Hz, joints j1 j2 j3
* ``/odom``   nav_msgs/Odometry at 20 Hz
* ``/gripper`` std_msgs/Int32 at 5 Hz (an open/closed state, no header)

Header stamps are the sample times; the recorder "receives" each message 5 ms later.
``EXPECTED`` holds the values that a reader must give back.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

T0 = 1_700_000_000  # seconds: a realistic absolute start time
DELAY_NS = 5_000_000
DURATION = 2.0
RATES = {"/pose": 50, "/tf": 100, "/joint_states": 30, "/odom": 20, "/gripper": 5}
JOINTS = ("j1", "j2", "j3")


def sample_ns(topic: str) -> np.ndarray:
    """Header stamps (ns, exact integers) of a topic."""
    n = int(DURATION * RATES[topic])
    step = 1_000_000_000 // RATES[topic]
    return T0 * 1_000_000_000 + np.arange(n, dtype=np.int64) * step


def secs(ns: np.ndarray) -> np.ndarray:
    return (ns // 1_000_000_000).astype(float) + (ns % 1_000_000_000).astype(float) * 1e-9


def rel(ns: np.ndarray) -> np.ndarray:
    return (ns - T0 * 1_000_000_000).astype(float) * 1e-9


def _quat(a: float) -> tuple:
    return (0.0, 0.0, float(np.sin(a / 2)), float(np.cos(a / 2)))


def pose_values(t: np.ndarray) -> np.ndarray:
    s = rel(t)
    return np.c_[s, np.sin(s), 0.5 + 0 * s, [_quat(a) for a in s]]


def tf_values(t: np.ndarray, frame: str) -> np.ndarray:
    s = rel(t)
    if frame == "gripper_link":
        return np.c_[0.3 + 0.1 * s, 0.2 * s, 0.8 - 0.05 * s, [_quat(0.5 * a) for a in s]]
    return np.c_[0 * s + 0.1, 0 * s, 0 * s + 1.2, [_quat(0.0) for _ in s]]


def joint_values(t: np.ndarray) -> np.ndarray:
    s = rel(t)
    return np.c_[s, 2 * s, np.cos(s)]


def odom_values(t: np.ndarray) -> np.ndarray:
    s = rel(t)
    return np.c_[2 * s, -s, 0 * s, [_quat(0.1 * a) for a in s], 0 * s + 2.0, 0 * s - 1.0, 0 * s, 0 * s, 0 * s, 0 * s + 0.1]


def gripper_values(t: np.ndarray) -> np.ndarray:
    return (np.arange(len(t)) % 4 >= 2).astype(np.int64)


def _typestore(ros1: bool):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if "tf2_msgs/msg/TFMessage" not in ts.types:
        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    return ts


def _messages(ts, ros1: bool):
    """(topic, msgtype, receive ns, message) for every message, in receive order."""
    T = ts.types
    Time = T["builtin_interfaces/msg/Time"]
    seq = [0]

    def header(ns, frame="base_link"):
        stamp = Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))
        if ros1:
            seq[0] += 1
            return T["std_msgs/msg/Header"](seq=seq[0], stamp=stamp, frame_id=frame)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    Point, Quat = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    Vec3 = T["geometry_msgs/msg/Vector3"]

    def pose(v):
        return T["geometry_msgs/msg/Pose"](position=Point(x=v[0], y=v[1], z=v[2]),
                                           orientation=Quat(x=v[3], y=v[4], z=v[5], w=v[6]))

    out = []
    t = sample_ns("/pose")
    for ns, v in zip(t, pose_values(t)):
        out.append(("/pose", "geometry_msgs/msg/PoseStamped", ns,
                    T["geometry_msgs/msg/PoseStamped"](header=header(ns, "map"), pose=pose(v))))
    t = sample_ns("/tf")
    g, c = tf_values(t, "gripper_link"), tf_values(t, "camera_link")
    for k, ns in enumerate(t):
        trs = []
        for frame, v in (("gripper_link", g[k]), ("camera_link", c[k])):
            tr = T["geometry_msgs/msg/Transform"](translation=Vec3(x=v[0], y=v[1], z=v[2]),
                                                  rotation=Quat(x=v[3], y=v[4], z=v[5], w=v[6]))
            trs.append(T["geometry_msgs/msg/TransformStamped"](header=header(ns), child_frame_id=frame, transform=tr))
        out.append(("/tf", "tf2_msgs/msg/TFMessage", ns, T["tf2_msgs/msg/TFMessage"](transforms=trs)))
    t = sample_ns("/joint_states")
    for ns, v in zip(t, joint_values(t)):
        out.append(("/joint_states", "sensor_msgs/msg/JointState", ns, T["sensor_msgs/msg/JointState"](
            header=header(ns, ""), name=list(JOINTS), position=np.asarray(v, float),
            velocity=np.zeros(3), effort=np.ones(3))))
    t = sample_ns("/odom")
    for ns, v in zip(t, odom_values(t)):
        cov = np.zeros(36)
        pwc = T["geometry_msgs/msg/PoseWithCovariance"](pose=pose(v[:7]), covariance=cov)
        tw = T["geometry_msgs/msg/Twist"](linear=Vec3(x=v[7], y=v[8], z=v[9]), angular=Vec3(x=v[10], y=v[11], z=v[12]))
        twc = T["geometry_msgs/msg/TwistWithCovariance"](twist=tw, covariance=cov)
        out.append(("/odom", "nav_msgs/msg/Odometry", ns, T["nav_msgs/msg/Odometry"](
            header=header(ns, "odom"), child_frame_id="base_link", pose=pwc, twist=twc)))
    t = sample_ns("/gripper")
    for ns, v in zip(t, gripper_values(t)):
        out.append(("/gripper", "std_msgs/msg/Int32", ns, T["std_msgs/msg/Int32"](data=int(v))))
    out.sort(key=lambda m: m[2])
    return [(topic, typ, int(ns) + DELAY_NS, msg) for topic, typ, ns, msg in out]


def write_recording(path: Path, kind: str) -> Path:
    """Write the recording; ``kind`` is ros1, ros2 (sqlite3), ros2-mcap (directory) or mcap (file).

    Returns the path to read: the .bag file, the ROS 2 directory or the .mcap file.
    """
    ros1 = kind == "ros1"
    ts = _typestore(ros1)
    msgs = _messages(ts, ros1)
    topics = {}
    for topic, typ, _, _ in msgs:
        topics.setdefault(topic, typ)
    if ros1:
        from rosbags.rosbag1 import Writer

        path = path.with_suffix(".bag")
        with Writer(path) as w:
            cons = {t: w.add_connection(t, typ, typestore=ts) for t, typ in topics.items()}
            for topic, typ, ns, msg in msgs:
                w.write(cons[topic], ns, ts.serialize_ros1(msg, typ))
        return path
    from rosbags.rosbag2 import StoragePlugin, Writer

    storage = StoragePlugin.SQLITE3 if kind == "ros2" else StoragePlugin.MCAP
    with Writer(path, version=9, storage_plugin=storage) as w:
        cons = {t: w.add_connection(t, typ, typestore=ts) for t, typ in topics.items()}
        for topic, typ, ns, msg in msgs:
            w.write(cons[topic], ns, ts.serialize_cdr(msg, typ))
    if kind == "mcap":  # the bare MCAP file, without the directory and its metadata.yaml
        (f,) = path.glob("*.mcap")
        target = path.parent / (path.name + ".mcap")
        shutil.move(str(f), target)
        shutil.rmtree(path)
        return target
    return path
