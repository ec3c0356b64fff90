"""Multi-channel demonstrations: the Demonstration type, combine(), resampling, load_channels."""

from __future__ import annotations

import pickle
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pfcs
from pfcs import io as pio
from pfcs.channels import (
    Demonstration,
    channel_scales,
    column_slices,
    combine,
    continuous_quaternions,
    resample_hold,
    resample_linear,
    resample_quaternion,
)


def walk(rng, T, d, step=1.0):
    return np.cumsum(rng.normal(scale=step, size=(T, d)), axis=0)


def demo_and_templates(seed, T=400, sizes=(60, 80, 50)):
    """A random-walk demonstration with two channels and templates cut out of it (plus noise)."""
    rng = np.random.default_rng(seed)
    demo = {"position": walk(rng, T, 3, 0.01), "gripper": np.abs(walk(rng, T, 1, 0.003))}
    subs = {}
    start = 0
    for i, t in enumerate(sizes):
        sl = slice(start + 10, start + 10 + t)
        subs[f"s{i}"] = {c: a[sl] + rng.normal(scale=1e-3, size=a[sl].shape) for c, a in demo.items()}
        start += T // len(sizes)
    return demo, subs


# ---------------------------------------------------------------------------
# the Demonstration type


def test_demonstration_is_an_ordered_read_only_mapping():
    x = np.arange(12.0).reshape(4, 3)
    g = np.array([[0], [1], [1], [0]], dtype=np.int32)
    d = Demonstration({"xyz": x, "grip": g}, time=[0.0, 0.1, 0.1, 0.3])
    assert d.names == ("xyz", "grip") and list(d) == ["xyz", "grip"] and len(d) == 2
    assert d.n_samples == 4 and d.dims == {"xyz": 3, "grip": 1}
    assert d["grip"].dtype == np.float64 and d["grip"].flags.c_contiguous
    np.testing.assert_array_equal(d.to_array(), np.c_[x, g])
    # copied and read-only: neither the input nor the stored arrays can change it
    x[0, 0] = 99
    assert d["xyz"][0, 0] == 0
    with pytest.raises(ValueError):
        d["xyz"][0, 0] = 1
    with pytest.raises(ValueError):
        d.time[0] = 1
    with pytest.raises(AttributeError, match="immutable"):
        d.time = None
    with pytest.raises(TypeError):
        d["new"] = x  # type: ignore[index]
    with pytest.raises(KeyError, match="no channel 'joints'; the channels are: xyz, grip"):
        d["joints"]
    assert Demonstration.from_dict({"xyz": d["xyz"], "grip": d["grip"]}, d.time) == d
    assert pickle.loads(pickle.dumps(d)) == d
    assert d.select(["grip"]).names == ("grip",) and np.array_equal(d.select("grip").time, d.time)
    with pytest.raises(KeyError, match="no channel"):
        d.select(["joints"])
    assert Demonstration(d) == d  # from another Demonstration, keeping its time
    assert "T=4" in repr(d) and "xyz: 3" in repr(d)


@pytest.mark.parametrize(
    "channels, kind, match",
    [
        ({}, ValueError, "at least one channel"),
        ({"a": np.zeros((5, 2)), "b": np.zeros((4, 1))}, ValueError, r"same number of samples.*'a': 5, 'b': 4.*resample"),
        ({"grip": np.zeros(5)}, ValueError, r"channel 'grip' must be 2-D.*got shape \(5,\).*x\[:, None\]"),
        ({"img": np.zeros((5, 2, 2))}, ValueError, r"channel 'img' must be 2-D.*reshape"),
        ({"s": np.float64(1.0)}, ValueError, r"channel 's' must be 2-D"),
        ({"e": np.zeros((0, 3))}, ValueError, r"channel 'e' is empty"),
        ({"q": np.array([[0.0], [np.nan], [np.nan]])}, ValueError, r"channel 'q' has 2 non-finite.*row 1, column 0.*interpolate"),
        ({"q": np.array([[0.0, np.inf]])}, ValueError, r"channel 'q' has 1 non-finite.*inf at row 0, column 1"),
        ({"c": np.zeros((3, 1), dtype=complex)}, TypeError, r"channel 'c' must be numeric.*complex"),
        ({"o": np.array([["a"]], dtype=object)}, TypeError, r"channel 'o' must be numeric"),
        ({1: np.zeros((3, 1))}, TypeError, "channel names must be non-empty strings"),
    ],
)
def test_demonstration_errors_name_the_channel_and_the_fix(channels, kind, match):
    with pytest.raises(kind, match=match):
        Demonstration(channels)


def test_demonstration_time_errors():
    x = {"a": np.zeros((3, 1))}
    with pytest.raises(ValueError, match=r"time must have shape \(3,\)"):
        Demonstration(x, time=[0.0, 1.0])
    with pytest.raises(ValueError, match="goes backwards at row 2"):
        Demonstration(x, time=[0.0, 1.0, 0.5])
    with pytest.raises(ValueError, match="non-finite"):
        Demonstration(x, time=[0.0, np.nan, 1.0])
    with pytest.raises(TypeError, match="mapping channel name"):
        Demonstration(np.zeros((3, 2)))  # type: ignore[arg-type]


# ---------------------------------------------------------------------------
# combine


def test_plain_arrays_pass_through_unchanged():
    demo = np.zeros((10, 2))
    a, b = np.ones((3, 2)), np.ones((4, 2))
    X, subs, scales = combine(demo, {"a": a, "b": [b, a]})
    assert X is demo and subs["a"] is a and subs["b"][0] is b and scales == {}
    X, subs, scales = combine(demo, [a, b])
    assert X is demo and subs[0] is a and subs[1] is b and scales == {}


def test_spread_rule_by_hand():
    demo = {"p": np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 8.0]]), "g": np.array([[0.0], [1.0], [5.0]])}
    t1 = {"p": np.array([[0.0, 0.0], [3.0, 4.0]]), "g": np.array([[2.0], [2.0]])}
    t2 = {"p": np.array([[6.0, 8.0], [3.0, 4.0]]), "g": np.array([[2.0], [2.0]])}
    X, subs, scales = combine(demo, {"one": t1, "two": [t2, t1]})
    # p: pooled samples (0,0),(3,4),(6,8),(3,4),(0,0),(3,4); mean (2.5, 10/3); RMS distance:
    P = np.array([[0, 0], [3, 4], [6, 8], [3, 4], [0, 0], [3, 4]], dtype=float)
    s_p = np.sqrt(np.mean(np.sum((P - P.mean(0)) ** 2, axis=1)))
    assert scales == pytest.approx({"g": 1.0, "p": s_p}, rel=1e-15)  # g never varies: scale 1
    assert list(scales) == ["g", "p"]  # sorted channel order
    np.testing.assert_array_equal(X, np.c_[demo["g"], demo["p"] / s_p])
    assert column_slices(demo) == {"g": slice(0, 1), "p": slice(1, 3)}
    assert isinstance(subs["two"], list) and len(subs["two"]) == 2
    np.testing.assert_array_equal(subs["two"][0], np.c_[t2["g"], t2["p"] / s_p])
    np.testing.assert_array_equal(subs["one"], np.c_[t1["g"], t1["p"] / s_p])
    assert subs["one"].dtype == np.float64 and subs["one"].flags.c_contiguous
    assert channel_scales([t1, t2, t1]) == scales


def test_combine_accepts_demonstrations_and_sequences():
    demo, subs = demo_and_templates(0)
    D = Demonstration(demo)
    X1, s1, k1 = combine(demo, subs)
    X2, s2, k2 = combine(D, {n: Demonstration(v) for n, v in subs.items()})
    X3, s3, k3 = combine(D, list(subs.values()))
    np.testing.assert_array_equal(X1, X2)
    np.testing.assert_array_equal(X1, X3)
    assert k1 == k2 == k3 and isinstance(s3, list)
    for n, i in zip(subs, range(3)):
        np.testing.assert_array_equal(s1[n], s3[i])


@settings(max_examples=60, deadline=None)
@given(
    T=st.integers(0, 40),
    widths=st.lists(st.integers(0, 7), min_size=1, max_size=5),
    seed=st.integers(0, 2**32 - 1),
    layout=st.sampled_from(["c", "fortran", "strided"]),
)
def test_side_by_side_is_numpys_concatenation(T, widths, seed, layout):
    """The core's copy that combine() lays channels side by side with gives NumPy's
    concatenation bit for bit, for any widths (the fixed-width kernels 1..4 and the others)
    and any memory layout, as a fresh C-contiguous float64 array."""
    from pfcs import _pfcs

    rng = np.random.default_rng(seed)
    parts = []
    for w in widths:
        a = rng.normal(size=(T, 2 * w)) * 10.0 ** rng.integers(-300, 300)
        a = {"c": np.ascontiguousarray(a[:, :w]), "fortran": np.asfortranarray(a[:, :w]), "strided": a[:, ::2]}[layout]
        parts.append(a)
    got = _pfcs.side_by_side(parts)
    want = np.concatenate(parts, axis=1)
    assert got.flags["C_CONTIGUOUS"] and got.flags["WRITEABLE"] and got.dtype == np.float64
    assert got.shape == want.shape
    assert got.tobytes() == want.tobytes()
    assert not any(np.shares_memory(got, p) for p in parts)


def test_side_by_side_refuses_other_lengths_and_nothing():
    from pfcs import _pfcs

    with pytest.raises(ValueError, match="channel 1 has 3 samples but channel 0 has 4"):
        _pfcs.side_by_side([np.zeros((4, 2)), np.zeros((3, 1))])
    with pytest.raises(ValueError, match="no channels to lay side by side"):
        _pfcs.side_by_side([])


def test_combine_errors():
    demo = {"position": np.zeros((20, 3)), "gripper": np.zeros((20, 1))}
    ok = {"position": np.ones((5, 3)), "gripper": np.ones((5, 1))}
    with pytest.raises(ValueError, match=r"sub-task 'cup' lacks channel\(s\) 'gripper'; the demonstration has 'gripper', 'position'"):
        combine(demo, {"plate": ok, "cup": {"position": np.ones((5, 3))}})
    with pytest.raises(ValueError, match=r"sub-task 'cup' \(demonstration 1\) lacks channel\(s\) 'gripper' and has extra channel\(s\) 'joints'"):
        combine(demo, {"cup": [ok, {"position": np.ones((5, 3)), "joints": np.ones((5, 7))}]})
    with pytest.raises(ValueError, match=r"channel 'position' has 3 column\(s\) in the demonstration but 2 in sub-task 'a'"):
        combine(demo, {"a": {"position": np.ones((5, 2)), "gripper": np.ones((5, 1))}})
    with pytest.raises(ValueError, match=r"sub-task 'a': channel 'gripper' has 1 non-finite"):
        combine(demo, {"a": {"position": np.ones((5, 3)), "gripper": np.r_[np.ones((4, 1)), [[np.nan]]]}})
    with pytest.raises(ValueError, match=r"sub-task 'a': the channels of a Demonstration must have the same number of samples"):
        combine(demo, {"a": {"position": np.ones((5, 3)), "gripper": np.ones((4, 1))}})
    with pytest.raises(ValueError, match="the demonstration: channel 'gripper' must be 2-D"):
        combine({"position": np.zeros((20, 3)), "gripper": np.zeros(20)}, {"a": ok})
    with pytest.raises(TypeError, match="sub-task 'b' is a plain array but the demonstration has channels"):
        combine(demo, {"a": ok, "b": np.ones((5, 4))})
    with pytest.raises(TypeError, match="the demonstration is a plain array but the sub-tasks are channel mappings"):
        combine(np.zeros((20, 4)), {"a": ok})
    with pytest.raises(ValueError, match="sub-task 'a' is an empty list"):
        combine(demo, {"a": []})
    with pytest.raises(ValueError, match="no sub-tasks"):
        combine(demo, {})
    with pytest.raises(TypeError, match="subtasks must be a mapping"):
        combine(demo, ok["position"])


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), channel=st.sampled_from(["position", "gripper"]),
       factor=st.sampled_from([1000.0, 1e-3, 7.3]))
def test_scaling_a_channel_changes_nothing(seed, channel, factor):
    demo, subs = demo_and_templates(seed)

    def scaled(m):
        return {c: a * factor if c == channel else a for c, a in m.items()}

    X, S, k = combine(demo, subs)
    X2, S2, k2 = combine(scaled(demo), {n: scaled(v) for n, v in subs.items()})
    assert k2[channel] == pytest.approx(k[channel] * factor, rel=1e-12)
    np.testing.assert_allclose(X2, X, rtol=1e-12, atol=1e-12)
    for n in S:
        np.testing.assert_allclose(S2[n], S[n], rtol=1e-12, atol=1e-12)
    for metric in ("cos", "sse", "ccs"):
        for mode in ("fill", "gaps"):
            a = pfcs.segment(X, S, metric=metric, mode=mode).labels
            b = pfcs.segment(X2, S2, metric=metric, mode=mode).labels
            np.testing.assert_array_equal(a, b, err_msg=f"{metric}/{mode}")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_channel_order_in_the_dict_does_not_matter(seed):
    demo, subs = demo_and_templates(seed)
    rev = lambda m: dict(reversed(list(m.items())))  # noqa: E731
    X, S, k = combine(demo, subs)
    X2, S2, k2 = combine(rev(demo), {n: rev(v) for n, v in subs.items()})
    X3, S3, k3 = combine(demo, {n: rev(v) for n, v in subs.items()})  # only the templates reordered
    assert k == k2 == k3 and list(k) == ["gripper", "position"]
    for Y, T in ((X2, S2), (X3, S3)):
        np.testing.assert_array_equal(Y, X)
        for n in S:
            np.testing.assert_array_equal(T[n], S[n])
    assert np.array_equal(pfcs.segment(X, S, mode="gaps").labels, pfcs.segment(X2, S2, mode="gaps").labels)


def test_a_channel_segmented_by_itself_is_found():
    # only the gripper distinguishes the two sub-tasks: the positions are the same line
    t = np.linspace(0, 1, 100)[:, None]
    pos = np.c_[t, 0 * t, 0 * t]
    a = {"position": pos, "gripper": np.full((100, 1), 0.01)}
    b = {"position": pos, "gripper": np.full((100, 1), 0.05) + 0.001 * np.sin(20 * t)}
    demo = {c: np.r_[a[c], b[c] + (pos[-1] if c == "position" else 0)] for c in a}
    X, S, _ = combine(demo, {"a": a, "b": b})
    z = pfcs.segment(X, S, metric="sse", mode="gaps").labels
    assert (z[:100] == 0).all() and (z[100:] == 1).all()


# ---------------------------------------------------------------------------
# resampling


def test_linear_resampling_is_exact_on_linear_signals():
    t_src = np.arange(0, 2, 1 / 64) + 1 / 128
    f = lambda t: np.c_[3.0 + 2.0 * t, -1.0 * t]  # noqa: E731
    t_dst = np.arange(0, 2.1, 1 / 50)
    got = resample_linear(t_src, f(t_src), t_dst)
    inside = (t_dst >= t_src[0]) & (t_dst <= t_src[-1])
    np.testing.assert_allclose(got[inside], f(t_dst[inside]), rtol=0, atol=1e-13)
    # outside the source range the end values are held
    np.testing.assert_array_equal(got[t_dst < t_src[0]], np.repeat(f(t_src[:1]), (t_dst < t_src[0]).sum(), 0))
    np.testing.assert_array_equal(got[t_dst > t_src[-1]], np.repeat(f(t_src[-1:]), (t_dst > t_src[-1]).sum(), 0))
    # repeated stamps: the last of them counts; a 1-D signal is one column
    np.testing.assert_array_equal(resample_linear([0, 1, 1, 2], [0, 5, 1, 2], [1.0, 1.5]).ravel(), [1.0, 1.5])
    with pytest.raises(ValueError, match="goes backwards at row 2"):
        resample_linear([0, 1, 0.5], [0, 1, 2], [0.0])
    with pytest.raises(ValueError, match="3 sample"):
        resample_linear([0, 1], [0, 1, 2], [0.0])


def test_zero_order_hold_takes_the_latest_sample_at_or_before():
    t_src = [0.0, 1.0, 1.0, 2.0, 3.0]
    v = [[0.0], [7.0], [1.0], [0.0], [1.0]]
    t_dst = [-5.0, 0.0, 0.999, 1.0, 1.5, 2.0, 2.999, 3.0, 10.0]
    np.testing.assert_array_equal(resample_hold(t_src, v, t_dst).ravel(), [0, 0, 0, 1, 1, 0, 0, 1, 1])
    # never a value the signal does not take
    rng = np.random.default_rng(0)
    ts = np.sort(rng.uniform(0, 10, 200))
    state = (rng.uniform(size=200) < 0.5).astype(float)
    out = resample_hold(ts, state, np.linspace(-1, 11, 999))
    assert set(np.unique(out)) <= {0.0, 1.0}


def rotation_z(t, rate=0.7):
    """Unit quaternions (x, y, z, w) of a rotation about z at a constant rate (rad/s)."""
    return np.c_[0 * t, 0 * t, np.sin(rate * t / 2), np.cos(rate * t / 2)]


def test_quaternion_sign_is_made_continuous():
    t = np.linspace(0, 20, 400)  # more than a full turn: the true quaternion crosses w = 0
    q = rotation_z(t)
    rng = np.random.default_rng(1)
    flips = np.where(rng.uniform(size=len(t)) < 0.3, -1.0, 1.0)
    c = continuous_quaternions(q * flips[:, None])
    assert np.all(np.einsum("ij,ij->i", c[1:], c[:-1]) > 0)
    np.testing.assert_array_equal(c, q * flips[0])  # the same rotations, in the first sample's hemisphere
    assert continuous_quaternions(q[:1]).tolist() == q[:1].tolist()
    with pytest.raises(ValueError, match=r"shape \(T, 4\)"):
        continuous_quaternions(np.zeros((3, 3)))


@pytest.mark.parametrize("method", ["slerp", "nlerp", "auto"])
def test_quaternion_interpolation(method):
    if method == "slerp":
        pytest.importorskip("scipy")
    t_src = np.arange(0, 3, 1 / 45)
    rng = np.random.default_rng(2)
    q = rotation_z(t_src) * np.where(rng.uniform(size=len(t_src)) < 0.5, -1.0, 1.0)[:, None]
    t_dst = np.arange(-0.2, 3.2, 1 / 31)
    out = resample_quaternion(t_src, q, t_dst, method=method)
    assert out.shape == (len(t_dst), 4)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1, atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", out[1:], out[:-1]) > 0)  # continuous
    truth = rotation_z(np.clip(t_dst, t_src[0], t_src[-1]))  # held outside the range
    err = np.abs(np.abs(np.einsum("ij,ij->i", out, truth)) - 1)
    # slerp is exact on a constant-rate rotation; nlerp only close
    exact = method == "slerp" or (method == "auto" and _has_scipy())
    assert err.max() < (1e-12 if exact else 1e-6)
    with pytest.raises(ValueError, match="unknown method"):
        resample_quaternion(t_src, q, t_dst, method="squad")


def _has_scipy():
    try:
        import scipy.spatial.transform  # noqa: F401
    except ImportError:
        return False
    return True


def test_quaternion_interpolation_without_scipy_is_nlerp(monkeypatch):
    t_src = np.arange(0, 1, 0.1)
    q = rotation_z(t_src, rate=3.0)
    t_dst = np.linspace(0, 0.9, 37)
    expected = resample_quaternion(t_src, q, t_dst, method="nlerp")
    monkeypatch.setitem(sys.modules, "scipy.spatial.transform", None)
    np.testing.assert_array_equal(resample_quaternion(t_src, q, t_dst), expected)
    with pytest.raises(ImportError, match="needs SciPy"):
        resample_quaternion(t_src, q, t_dst, method="slerp")


# ---------------------------------------------------------------------------
# load_channels on synthetic Fetch files


def h5():
    """h5py, or skip (only the tests that write .h5 files need it)."""
    return pytest.importorskip("h5py")

SEC0 = 1_730_000_000
# Clocks on multiples of 1/128 s, so (seconds, nanoseconds) pairs are exact integers.
STEP = 1 / 64


def stamps(t):
    ns = np.round(np.asarray(t) * 1e9).astype(np.int64)
    return np.c_[SEC0 + ns // 1_000_000_000, ns % 1_000_000_000].astype(np.float64)


def pos_f(t):
    return np.c_[0.5 + 0.1 * t, -0.2 * t, 1.0 + 0.05 * t]


def joint_f(t):
    return np.outer(t, np.arange(1.0, 8.0)) * 0.01 - 0.3


def aperture_f(t):
    return (0.06 - 0.004 * t)[:, None]  # crosses 0.0499 at t = 2.525 s


def write_synthetic(path, rng_seed=0, repeat=True):
    """A Fetch-like file: transform clock (with repeated rows) and offset joint/gripper clocks."""
    rng = np.random.default_rng(rng_seed)
    tt = np.arange(0, 5, STEP) + 1.0
    if repeat:  # every 4th row repeats the previous one, as in the shared data
        idx = np.arange(len(tt))
        idx[3::4] -= 1
        tt = tt[idx]
    jt = np.arange(0, 4.5, STEP) + 1.0 + 3 / 128  # starts later, ends earlier
    gt = np.arange(0, 5.5, STEP * 2) + 1.0 - 5 / 128
    q = rotation_z(tt) * np.where(rng.uniform(size=len(tt)) < 0.3, -1.0, 1.0)[:, None]
    data = {
        "transform_info/transform_time": stamps(tt),
        "transform_info/transform_positions": pos_f(tt),
        "transform_info/transform_orientations": q,
        "joint_state_info/joint_time": stamps(jt),
        "joint_state_info/joint_positions": joint_f(jt),
        "joint_state_info/joint_velocities": np.ones((len(jt), 7)),
        "joint_state_info/joint_effort": np.zeros((len(jt), 7)),
        "gripper_info/gripper_time": stamps(gt),
        "gripper_info/gripper_position": aperture_f(gt),
    }
    with h5().File(path, "w") as h:
        for k, v in data.items():
            h.create_dataset(k, data=v)
    return data, tt, jt, gt


def test_load_channels_aligns_every_channel_onto_the_position_clock(tmp_path):
    p = tmp_path / "rec.h5"
    data, tt, jt, gt = write_synthetic(p)
    d = pio.load_channels(p, ["position", "joints", "gripper", "gripper_closed", "orientation"])
    assert isinstance(d, Demonstration)
    assert d.names == ("position", "joint_positions", "gripper", "gripper_closed", "orientation")
    assert d.n_samples == len(tt)
    t = tt - tt[0]
    np.testing.assert_allclose(d.time, t, rtol=0, atol=1e-12)
    # the clock's own channel is taken as recorded, bit for bit
    np.testing.assert_array_equal(d["position"], data["transform_info/transform_positions"])
    # linear signals on offset clocks: exact interpolation inside, end values held outside
    tj = np.clip(tt, jt[0], jt[-1])
    np.testing.assert_allclose(d["joint_positions"], joint_f(tj), rtol=0, atol=1e-12)
    assert (tt < jt[0]).any() and (tt > jt[-1]).any()
    np.testing.assert_allclose(d["gripper"], aperture_f(np.clip(tt, gt[0], gt[-1])), rtol=0, atol=1e-12)
    # gripper_closed: threshold on the gripper clock, then zero-order hold
    closed_src = (aperture_f(gt) <= 0.0499).astype(float)
    held = closed_src[np.clip(np.searchsorted(gt, tt, side="right") - 1, 0, None)]
    np.testing.assert_array_equal(d["gripper_closed"], held)
    assert set(np.unique(d["gripper_closed"])) == {0.0, 1.0}
    # ... not a threshold on the interpolated aperture: closed only from the first closed gripper sample on
    first_closed_src = gt[np.argmax(closed_src[:, 0] == 1)]
    assert np.all(d["gripper_closed"][tt < first_closed_src] == 0) and np.all(d["gripper_closed"][tt >= first_closed_src] == 1)
    assert not np.array_equal(d["gripper_closed"], (d["gripper"] <= 0.0499).astype(float))
    # orientation on its own clock: only the sign is made continuous
    q = d["orientation"]
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) > 0)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", q, rotation_z(tt))), 1, atol=1e-12)


def test_load_channels_on_another_clock(tmp_path):
    p = tmp_path / "rec.h5"
    data, tt, jt, gt = write_synthetic(p)
    d = pio.load_channels(p, "position, orientation,joint_positions", clock="joints")
    assert d.n_samples == len(jt)
    np.testing.assert_allclose(d.time, jt - jt[0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(d["joint_positions"], data["joint_state_info/joint_positions"])
    np.testing.assert_allclose(d["position"], pos_f(jt), rtol=0, atol=1e-12)  # repeated rows do no harm
    q = d["orientation"]
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) > 0)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", q, rotation_z(jt))), 1, atol=1e-12)
    g = pio.load_channels(p, ["gripper_closed", "position"], clock="gripper_closed")
    assert g.n_samples == len(gt)
    np.testing.assert_array_equal(g["gripper_closed"], (aperture_f(gt) <= 0.0499).astype(float))
    assert pio.derived_channels() == ("gripper_log", "gripper_closed") and "gripper_closed" in pio.DERIVED_CHANNELS
    assert set(pio.CHANNEL_RESAMPLING) == set(pio.FETCH_CHANNELS) | set(pio.DERIVED_CHANNELS)


def test_load_channels_default_is_position_and_gripper(tmp_path):
    p = tmp_path / "rec.h5"
    write_synthetic(p, repeat=False)
    d = pio.load_channels(p)
    assert d.names == ("position", "gripper") and d.dims == {"position": 3, "gripper": 1}


def test_load_channels_errors(tmp_path):
    p = tmp_path / "rec.h5"
    write_synthetic(p)
    with pytest.raises(ValueError, match=r"rec.h5.*unknown channel 'grip'; valid: position, .*gripper_closed.*Did you mean 'gripper'"):
        pio.load_channels(p, ["position", "grip"])
    with pytest.raises(ValueError, match=r"channel\(s\) 'joint_positions' given twice"):
        pio.load_channels(p, ["joints", "joint_positions"])
    with pytest.raises(ValueError, match="unknown clock 'wall'"):
        pio.load_channels(p, ["position"], clock="wall")
    with pytest.raises(ValueError, match="no channels given"):
        pio.load_channels(p, [])
    with pytest.raises(FileNotFoundError):
        pio.load_channels(tmp_path / "nope.h5")

    def edit(name, key, value):
        q = tmp_path / name
        q.write_bytes(p.read_bytes())
        with h5().File(q, "a") as h:
            del h[key]
            h.create_dataset(key, data=value)
        return q

    with h5().File(p, "r") as h:
        t = h["joint_state_info/joint_time"][()]
    back = t.copy()
    back[5] = back[2]
    q = edit("back.h5", "joint_state_info/joint_time", back)
    with pytest.raises(ValueError, match=r"back.h5.*'joint_state_info/joint_time' goes backwards at row 5"):
        pio.load_channels(q, ["position", "joints"])
    q = edit("short.h5", "joint_state_info/joint_positions", np.zeros((len(t) - 1, 7)))
    with pytest.raises(ValueError, match=rf"short.h5.*'joint_positions' has {len(t) - 1} rows.*has {len(t)}"):
        pio.load_channels(q, ["position", "joints"])
    bad = np.zeros((len(t), 7))
    bad[3, 2] = np.nan
    q = edit("nan.h5", "joint_state_info/joint_positions", bad)
    with pytest.raises(ValueError, match=r"nan.h5.*'joint_positions'.*non-finite.*row 3, column 2"):
        pio.load_channels(q, ["position", "joints"])
    with h5().File(tmp_path / "partial.h5", "w") as h:
        h.create_dataset("transform_info/transform_time", data=stamps([0.0, 1.0]))
        h.create_dataset("transform_info/transform_positions", data=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="no group 'gripper_info'"):
        pio.load_channels(tmp_path / "partial.h5")


# ---------------------------------------------------------------------------
# the shared data


@pytest.fixture(scope="module")
def table_dir(shared_dir):
    d = shared_dir / "data" / "table-setting"
    if not (d / "h5").is_dir():
        pytest.skip(f"table-setting h5 data not found at {d}")
    return d


def test_position_channel_equals_the_text_files(table_dir):
    for sub in ("full_tasks", "subtasks"):
        for f in sorted((table_dir / sub).glob("*.txt")):
            d = pio.load_channels(table_dir / "h5" / f"{f.stem}.h5", ["position"])
            np.testing.assert_array_equal(d["position"], np.loadtxt(f), err_msg=f.name)


def test_table_setting_recordings_as_demonstrations(table_dir):
    ts = pio.load_table_setting(table_dir)
    task = "fetch_recorded_demo_1730997119"
    d = ts.channels(task, ["position", "gripper_closed", "orientation"])
    assert ts.channels(1730997119, "position") == ts.channels("1730997119.h5", ["position"])
    np.testing.assert_array_equal(d["position"], ts.full_tasks[task])
    assert d.n_samples == 7338 and d.time[0] == 0 and 160 < d.time[-1] < 170
    closed = d["gripper_closed"][:, 0]
    assert set(np.unique(closed)) == {0.0, 1.0} and 0.2 < closed.mean() < 0.6
    q = d["orientation"]
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) > 0)  # the raw data flips sign a few times
    raw = pio.load_fetch_h5(table_dir / "h5" / f"{task}.h5", "orientation")
    assert np.any(np.einsum("ij,ij->i", raw[1:], raw[:-1]) < 0)
    np.testing.assert_allclose(np.abs(q), np.abs(raw), rtol=0, atol=0)
    subs = ts.subtask_channels(["position", "gripper"])
    assert list(subs) == list(ts.classes) and all(len(v) == 4 for v in subs.values())
    for c, demos in subs.items():
        for stem, dem in zip(ts.subtasks_of(c), demos):
            np.testing.assert_array_equal(dem["position"], ts.subtasks[stem])
    with pytest.raises(ValueError, match=r"unknown recording '1730996324'.*did you mean"):
        ts.channels("1730996324")
    # every demonstration of a class may enter the scales: lists of Demonstrations
    X, S, scales = combine(d.select(["position"]), {c: [y.select(["position"]) for y in v] for c, v in subs.items()})
    assert X.shape == (7338, 3) and [len(v) for v in S.values()] == [4] * 5 and list(scales) == ["position"]


def test_gripper_log_is_the_log_of_the_floored_interpolated_aperture(tmp_path):
    p = tmp_path / "rec.h5"
    data, tt, jt, gt = write_synthetic(p)
    d = pio.load_channels(p, ["gripper", "gripper_log"])
    assert d.names == ("gripper", "gripper_log")
    np.testing.assert_array_equal(d["gripper_log"], np.log(np.maximum(d["gripper"], pio.GRIPPER_LOG_FLOOR)))
    # below the floor (closed on nothing: sensor noise around 0) it is flat
    assert np.log(pio.GRIPPER_LOG_FLOOR) == pytest.approx(-9.2103, abs=1e-4)
    assert "gripper_log" in pio.derived_channels()
