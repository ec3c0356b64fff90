"""Robot recordings: real ROS 1 / ROS 2 / MCAP files written by rosbags' writers, read back."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="rosbags is not installed (pip install 'pfcs[ros]')")

sys.path.insert(0, str(Path(__file__).parent))
import bagdata as B  # noqa: E402

from pfcs import bags, cli, io  # noqa: E402

KINDS = ["ros1", "ros2", "ros2-mcap", "mcap"]


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    d = tmp_path_factory.mktemp("recordings")
    return {k: B.write_recording(d / f"run_{k.replace('-', '_')}", k) for k in KINDS}


@pytest.fixture(params=KINDS)
def rec(request, recordings):
    return recordings[request.param]


def test_the_fixture_is_what_it_claims(recordings):
    assert recordings["ros1"].suffix == ".bag" and recordings["mcap"].suffix == ".mcap"
    assert (recordings["ros2"] / "metadata.yaml").is_file() and list(recordings["ros2"].glob("*.db3"))
    assert list(recordings["ros2-mcap"].glob("*.mcap"))
    assert all(bags.is_bag(p) for p in recordings.values())


def test_topics_and_frames(rec):
    tops = bags.bag_topics(rec)
    assert tops == {
        "/gripper": ("std_msgs/msg/Int32", 10),
        "/joint_states": ("sensor_msgs/msg/JointState", 60),
        "/odom": ("nav_msgs/msg/Odometry", 40),
        "/pose": ("geometry_msgs/msg/PoseStamped", 100),
        "/tf": ("tf2_msgs/msg/TFMessage", 200),
    }
    assert bags.bag_frames(rec) == {"camera_link": ("base_link", 200), "gripper_link": ("base_link", 200)}


def test_pose_stamped(rec):
    ns = B.sample_ns("/pose")
    t, X = bags.load_bag(rec, "/pose")
    np.testing.assert_array_equal(t, B.secs(ns))  # header stamps, exact
    np.testing.assert_array_equal(X, B.pose_values(ns)[:, :3])
    _, Q = bags.load_bag(rec, "/pose", field="orientation")
    np.testing.assert_array_equal(Q, B.pose_values(ns)[:, 3:])
    _, P = bags.load_bag(rec, "/pose", "pose")
    assert P.shape == (100, 7) and P.dtype == np.float64 and P.flags.c_contiguous


def test_tf_picks_the_frame(rec):
    ns = B.sample_ns("/tf")
    for frame in ("gripper_link", "/camera_link"):  # a leading slash (ROS 1 style) is ignored
        t, X = bags.load_bag(rec, "/tf", frame=frame, field="pose")
        np.testing.assert_array_equal(t, B.secs(ns))
        np.testing.assert_array_equal(X, B.tf_values(ns, frame.lstrip("/")))
    s = bags.read_bag(rec, "/tf", "translation", "gripper_link")
    assert s.columns == ("x", "y", "z") and s.frame == "gripper_link" and s.values.shape == (200, 3)


def test_joint_state(rec):
    ns = B.sample_ns("/joint_states")
    t, X = bags.load_bag(rec, "/joint_states")
    np.testing.assert_array_equal(t, B.secs(ns))
    np.testing.assert_array_equal(X, B.joint_values(ns))
    _, Y = bags.load_bag(rec, "/joint_states", joints=["j3", "j1"])
    np.testing.assert_array_equal(Y, B.joint_values(ns)[:, [2, 0]])
    _, E = bags.load_bag(rec, "/joint_states", field="effort")
    np.testing.assert_array_equal(E, np.ones((60, 3)))


def test_odometry(rec):
    ns = B.sample_ns("/odom")
    expected = B.odom_values(ns)
    t, X = bags.load_bag(rec, "/odom")
    np.testing.assert_array_equal(t, B.secs(ns))
    np.testing.assert_array_equal(X, expected[:, :3])
    np.testing.assert_array_equal(bags.load_bag(rec, "/odom", "pose")[1], expected[:, :7])
    np.testing.assert_array_equal(bags.load_bag(rec, "/odom", "twist")[1], expected[:, 7:])
    np.testing.assert_array_equal(bags.load_bag(rec, "/odom", "linear")[1], expected[:, 7:10])


def test_clocks_and_relative_times(rec):
    ns = B.sample_ns("/pose")
    t_bag, _ = bags.load_bag(rec, "/pose", clock="bag")
    np.testing.assert_allclose(t_bag - B.secs(ns), B.DELAY_NS * 1e-9, atol=1e-6)
    t_rel, _ = bags.load_bag(rec, "/pose", relative=True)
    # relative to the recording's start (the first message received, 5 ms after the first stamp)
    np.testing.assert_allclose(t_rel, B.rel(ns) - B.DELAY_NS * 1e-9, atol=1e-12)
    # no header: the receive time, under "auto"; "header" refuses
    t, g = bags.load_bag(rec, "/gripper", field="data")
    np.testing.assert_allclose(t, B.secs(B.sample_ns("/gripper")) + B.DELAY_NS * 1e-9, atol=1e-6)
    np.testing.assert_array_equal(g[:, 0], B.gripper_values(t))
    with pytest.raises(ValueError, match="no header stamps"):
        bags.load_bag(rec, "/gripper", field="data", clock="header")


def test_attribute_path_field(rec):
    _, X = bags.load_bag(rec, "/odom", field="pose.pose.position")
    np.testing.assert_array_equal(X, B.odom_values(B.sample_ns("/odom"))[:, :3])
    _, c = bags.load_bag(rec, "/odom", field="twist.covariance")
    assert c.shape == (40, 36)
    with pytest.raises(ValueError, match="'nope' is not an attribute"):
        bags.load_bag(rec, "/odom", field="pose.nope")


def test_io_load_reads_recordings(rec):
    X = io.load(rec, topic="/tf", frame="gripper_link")
    np.testing.assert_array_equal(X, B.tf_values(B.sample_ns("/tf"), "gripper_link")[:, :3])
    Y = io.load(rec, topic="/joint_states", columns=["j2"])
    np.testing.assert_array_equal(Y[:, 0], B.joint_values(B.sample_ns("/joint_states"))[:, 1])
    Z = io.load(rec, topic="/pose", field="pose", columns=["qw", "x"])
    np.testing.assert_array_equal(Z, B.pose_values(B.sample_ns("/pose"))[:, [6, 0]])


# -- errors -------------------------------------------------------------------------------


def test_missing_topic_lists_topics_with_types(rec):
    with pytest.raises(ValueError, match=r"no topic '/poze'.*/tf \(tf2_msgs/msg/TFMessage, 200 messages\).*Did you mean: '/pose'"):
        bags.load_bag(rec, "/poze")
    with pytest.raises(ValueError, match="choose a topic.*/joint_states"):
        io.load(rec)  # several supported topics: which?


def test_unsupported_type(rec):
    with pytest.raises(ValueError, match=r"std_msgs/msg/Int32, which pfcs does not read.*supported:.*JointState.*field="):
        bags.load_bag(rec, "/gripper")


def test_frame_errors(rec):
    with pytest.raises(ValueError, match=r"no transform with child frame 'gripper'.*camera_link \(parent base_link.*gripper_link.*Did you mean: 'gripper_link'"):
        bags.load_bag(rec, "/tf", frame="gripper")
    with pytest.raises(ValueError, match="carries 2 frames; choose one with frame=.*camera_link.*gripper_link"):
        bags.load_bag(rec, "/tf")
    with pytest.raises(ValueError, match="frame= applies to TF topics"):
        bags.load_bag(rec, "/pose", frame="gripper_link")


def test_joint_errors(rec):
    with pytest.raises(ValueError, match=r"no joint\(s\) 'j9'; its joints: j1, j2, j3"):
        bags.load_bag(rec, "/joint_states", joints=["j1", "j9"])
    with pytest.raises(ValueError, match="joints= applies to sensor_msgs/JointState"):
        bags.load_bag(rec, "/pose", joints=["j1"])


def test_path_errors(tmp_path, recordings):
    with pytest.raises(FileNotFoundError, match="missing.bag"):
        bags.load_bag(tmp_path / "missing.bag", "/tf")
    (tmp_path / "empty.bag").write_bytes(b"")
    with pytest.raises(ValueError, match="empty"):
        bags.load_bag(tmp_path / "empty.bag", "/tf")
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all" * 10)
    with pytest.raises(ValueError, match="junk.mcap' is not a readable recording"):
        bags.load_bag(tmp_path / "junk.mcap", "/tf")
    (tmp_path / "plain").mkdir()
    with pytest.raises(ValueError, match="without metadata.yaml"):
        bags.load_bag(tmp_path / "plain", "/tf")
    db3 = next(recordings["ros2"].glob("*.db3"))
    with pytest.raises(ValueError, match="pass the bag's directory"):
        bags.load_bag(db3, "/tf")
    with pytest.raises(ValueError, match="clock must be"):
        bags.load_bag(recordings["ros1"], "/pose", clock="wall")
    np.savetxt(tmp_path / "demo.txt", np.ones((5, 2)))
    with pytest.raises(ValueError, match="topic only apply to robot recordings"):
        io.load(tmp_path / "demo.txt", topic="/tf")
    with pytest.raises(ValueError, match="key does not apply to robot recordings"):
        io.load(recordings["ros1"], topic="/pose", key="x")


def test_missing_rosbags_says_how_to_install(monkeypatch, recordings):
    import builtins

    real = builtins.__import__

    def fake(name, *a, **k):
        if name.startswith("rosbags"):
            raise ImportError("No module named 'rosbags'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(ImportError, match=r'pip install "pfcs\[ros\]"'):
        bags.load_bag(recordings["ros1"], "/pose")


# -- align --------------------------------------------------------------------------------


def test_align_to_a_reference_and_a_rate(recordings):
    rec = recordings["ros1"]
    streams = {
        "tf": bags.load_bag(rec, "/tf", frame="gripper_link", relative=True),
        "joints": bags.load_bag(rec, "/joint_states", relative=True),
        "odom": bags.load_bag(rec, "/odom", relative=True),
        "gripper": bags.load_bag(rec, "/gripper", field="data", relative=True),
    }
    t, out = bags.align(streams, reference="joints", discrete=["gripper"])
    tj = streams["joints"][0]
    lo = max(s[0][0] for s in streams.values())
    hi = min(s[0][-1] for s in streams.values())
    assert t[0] >= lo and t[-1] <= hi and np.all(np.diff(t) > 0)
    np.testing.assert_array_equal(t, tj[(tj >= lo) & (tj <= hi)])  # the reference's own stamps
    keep = (tj >= lo) & (tj <= hi)
    np.testing.assert_array_equal(out["joints"], streams["joints"][1][keep])
    # tf and odom are linear in time: linear interpolation is exact (to rounding)
    s = t + B.DELAY_NS * 1e-9  # header times relative to T0 (relative=True subtracts the first receive time)
    np.testing.assert_allclose(out["tf"], np.c_[0.3 + 0.1 * s, 0.2 * s, 0.8 - 0.05 * s], atol=1e-12)
    np.testing.assert_allclose(out["odom"], np.c_[2 * s, -s, 0 * s], atol=1e-12)
    # gripper: previous-value hold, never a value between 0 and 1
    tg, g = streams["gripper"]
    idx = np.searchsorted(tg, t, side="right") - 1
    np.testing.assert_array_equal(out["gripper"], g[idx])
    assert set(np.unique(out["gripper"])) <= {0.0, 1.0}
    # a regular clock
    t2, out2 = bags.align(streams, rate=40.0, discrete=["gripper"])
    np.testing.assert_allclose(np.diff(t2), 1 / 40, atol=1e-12)
    assert t2[0] == lo and t2[-1] <= hi + 1e-12 and len(t2) == int(np.floor((hi - lo) * 40 + 1e-9)) + 1
    assert all(v.shape[0] == len(t2) for v in out2.values())
    # default reference: the stream with the most samples (tf, 100 Hz)
    t3, _ = bags.align(streams)
    ttf = streams["tf"][0]
    np.testing.assert_array_equal(t3, ttf[(ttf >= lo) & (ttf <= hi)])


def test_align_rules_and_errors():
    t1, x1 = np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 10.0, 20.0, 30.0])
    t2, x2 = np.array([0.5, 2.5, 1.5]), np.array([[1, 0], [3, 0], [2, 0]])  # unsorted, integer: discrete
    t, out = bags.align({"a": (t1, x1), "b": (t2, x2)}, reference="a")
    np.testing.assert_array_equal(t, [1.0, 2.0])
    np.testing.assert_array_equal(out["a"], [[10.0], [20.0]])
    np.testing.assert_array_equal(out["b"], [[1, 0], [2, 0]])  # held, integer dtype kept
    assert out["b"].dtype.kind == "i"
    # repeated stamps: the last sample counts
    t, out = bags.align({"a": ([0.0, 1.0, 1.0, 2.0], [0.0, 5.0, 7.0, 9.0])}, rate=2)
    np.testing.assert_array_equal(t, [0.0, 0.5, 1.0, 1.5, 2.0])
    np.testing.assert_array_equal(out["a"][:, 0], [0.0, 3.5, 7.0, 8.0, 9.0])
    with pytest.raises(ValueError, match="do not overlap"):
        bags.align({"a": ([0.0, 1.0], [0, 1.0]), "b": ([2.0, 3.0], [0, 1.0])})
    with pytest.raises(ValueError, match="not both"):
        bags.align({"a": (t1, x1)}, rate=10, reference="a")
    with pytest.raises(ValueError, match="reference 'z' is not a stream"):
        bags.align({"a": (t1, x1)}, reference="z")
    with pytest.raises(ValueError, match="do not match 4 time stamps"):
        bags.align({"a": (t1, x1[:3])})
    with pytest.raises(ValueError, match="rate must be a positive"):
        bags.align({"a": (t1, x1)}, rate=0)
    with pytest.raises(ValueError, match="NaN"):
        bags.align({"a": ([0.0, np.nan], [1.0, 2.0])})
    with pytest.raises(ValueError, match="discrete names"):
        bags.align({"a": (t1, x1)}, discrete=["b"])


# -- the command line ---------------------------------------------------------------------


def _strokes_recording(path: Path, kind: str, pieces) -> Path:
    """A recording whose /tf gripper_link traces the concatenated pieces (and a distractor frame)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ros1 = kind == "ros1"
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if "tf2_msgs/msg/TFMessage" not in ts.types:
        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    T = ts.types
    X = np.concatenate(pieces)
    typ = "tf2_msgs/msg/TFMessage"

    def msg(k, x):
        ns = B.T0 * 10**9 + k * 10_000_000
        stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        hdr = T["std_msgs/msg/Header"](**({"seq": k} if ros1 else {}), stamp=stamp, frame_id="base_link")
        V, Q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
        trs = [T["geometry_msgs/msg/TransformStamped"](
            header=hdr, child_frame_id=f,
            transform=T["geometry_msgs/msg/Transform"](translation=V(x=float(v[0]), y=float(v[1]), z=0.0),
                                                      rotation=Q(x=0.0, y=0.0, z=0.0, w=1.0)))
            for f, v in (("gripper_link", x), ("camera_link", (0.0, 0.0)))]
        return ns, T[typ](transforms=trs)

    if ros1:
        from rosbags.rosbag1 import Writer

        path = path.with_suffix(".bag")
        with Writer(path) as w:
            c = w.add_connection("/tf", typ, typestore=ts)
            for k, x in enumerate(X):
                ns, m = msg(k, x)
                w.write(c, ns, ts.serialize_ros1(m, typ))
        return path
    from rosbags.rosbag2 import StoragePlugin, Writer

    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/tf", typ, typestore=ts)
        for k, x in enumerate(X):
            ns, m = msg(k, x)
            w.write(c, ns, ts.serialize_cdr(m, typ))
    return path


@pytest.mark.parametrize("kind", ["ros1", "ros2-mcap"])
def test_cli_segments_a_bag(tmp_path, capsys, kind):
    t = np.linspace(0, 1, 80)
    right, up = np.c_[t, 0 * t], np.c_[0 * t, t]
    demo = _strokes_recording(tmp_path / "run", kind, [right, up + right[-1], right + right[-1] + up[-1]])
    a = _strokes_recording(tmp_path / "right", kind, [right[:60]])
    np.savetxt(tmp_path / "up.txt", up[:60])  # a text sub-task beside a recorded one
    out = tmp_path / "r.json"
    argv = ["segment", str(demo), "--topic", "/tf", "--frame", "gripper_link", "--columns", "0,1",
            "-s", f"right={a}", "-s", f"up={tmp_path / 'up.txt'}", "--out", str(out), "--metric", "cos"]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "240 samples x 2 dims" in text and "right" in text and "up" in text
    labels = np.array(json.loads(out.read_text())["labels"])
    assert (labels[:80] == 0).mean() > 0.9 and (labels[80:160] == 1).mean() > 0.9 and (labels[160:] == 0).mean() > 0.9
    # errors are messages: a wrong frame lists the frames
    assert cli.main(argv[:4] + ["--frame", "gripper", "-s", f"right={a}"]) == 2
    err = capsys.readouterr().err
    assert "camera_link" in err and "gripper_link" in err and "Traceback" not in err
    assert cli.main(["segment", str(tmp_path / "up.txt"), "--topic", "/tf", "-s", f"up={tmp_path / 'up.txt'}"]) == 2
    assert "only apply to robot recordings" in capsys.readouterr().err
