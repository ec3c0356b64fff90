"""metric="warp" against the segment-level reference (tests/reference.py): the chain the
engine finds is optimal (its cost equals the reference's least cost to rounding), covers
every sample, respects the occurrence rule, and its stride is a block mean; plus the
behaviour users rely on (several demonstrations per sub-task, confidences, channels)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pfcs
from reference import ref_align_cost, ref_block_mean, ref_warp_cost

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def cases(draw):
    d = draw(st.integers(1, 3))
    n_classes = draw(st.integers(1, 3))
    per_class = [draw(st.integers(1, 2)) for _ in range(n_classes)]
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    offset = draw(st.sampled_from([0.0, 1e3]))  # positions near 1e3 with small motion
    step = draw(st.sampled_from([1.0, 1e-3]))
    templates, classes = [], []
    for c, n in enumerate(per_class):
        for _ in range(n):
            t = draw(st.integers(1, 5))
            templates.append(offset + step * np.cumsum(rng.standard_normal((t, d)), axis=0))
            classes.append(c)
    shortest = max(2, sum(math.ceil(len(y) / 2) for y in templates))  # what a chain needs at least
    T = draw(st.integers(shortest, max(shortest, 13)))
    X = offset + step * np.cumsum(rng.standard_normal((T, d)), axis=0)
    if draw(st.booleans()):  # a constant stretch
        a = draw(st.integers(0, T - 1))
        X[a:] = X[a]
    return X, templates, classes, step


def _run(X, templates, classes, occurrence, stride=1):
    names = [f"c{c}" for c in range(max(classes) + 1)]
    subs = {n: [y for y, c in zip(templates, classes) if c == i] for i, n in enumerate(names)}
    # The engine on the values as given (the reference compares them so); the default
    # features are tested in tests/test_features.py.
    # order="exact": the optimal chain at this stride (not the majority of three resolutions).
    # max_advance=2: the reference's step pattern (tests/test_warp_modes.py checks the default's).
    return pfcs.segment(X, subs, metric="warp", mode=occurrence, stride=stride, features="raw", order="exact",
                        max_advance=2)


def _chain_cost(X, seg, templates, classes):
    """The cost of the engine's chain, each segment re-aligned by the reference to the
    best template of its class."""
    total = 0.0
    for s in seg.segments:
        total += min(ref_align_cost(X[s.start:s.stop], y) for y, c in zip(templates, classes) if c == s.label)
    return total


@SETTINGS
@given(cases(), st.sampled_from(["once", "repeat"]))
def test_chain_is_optimal(case, occurrence):
    X, templates, classes, step = case
    want = ref_warp_cost(X, templates, classes, occurrence)
    if math.isinf(want):
        with pytest.raises(ValueError, match="too short"):
            _run(X, templates, classes, occurrence)
        return
    seg = _run(X, templates, classes, occurrence)
    tol = 1e-9 * max(want, step**2) + 1e-12
    assert abs(-sum(s.score for s in seg.segments) - want) <= tol
    assert abs(_chain_cost(X, seg, templates, classes) - want) <= tol
    assert seg.segments[0].start == 0 and seg.segments[-1].stop == len(X)
    assert all(a.stop == b.start for a, b in zip(seg.segments, seg.segments[1:]))
    if occurrence == "once":
        assert sorted(s.label for s in seg.segments) == list(range(max(classes) + 1))
    for s in seg.segments:
        assert (seg.labels[s.start:s.stop] == s.label).all()
    assert all(0.0 <= c <= 1.0 for c in seg.confidence)


@SETTINGS
@given(cases(), st.integers(2, 4))
def test_stride_is_a_block_mean(case, s):
    X, templates, classes, step = case
    coarse = [ref_block_mean(y, s) for y in templates]
    Xc = ref_block_mean(X, s)
    want = ref_warp_cost(Xc, coarse, classes, "repeat")
    if math.isinf(want):
        return
    seg = _run(X, templates, classes, "repeat", stride=s)
    assert abs(-sum(x.score for x in seg.segments) - want) <= 1e-9 * max(want, step**2) + 1e-12
    assert all(x.start % s == 0 for x in seg.segments)
    assert seg.segments[-1].stop == len(X)


def test_float32_and_int_input_equal_their_float64_cast():
    rng = np.random.default_rng(0)
    X = np.cumsum(rng.standard_normal((200, 3)), axis=0).astype(np.float32)
    subs = {"a": X[:60], "b": X[60:140], "c": X[140:]}
    a = pfcs.segment(X, subs)
    b = pfcs.segment(X.astype(np.float64), {k: v.astype(np.float64) for k, v in subs.items()})
    np.testing.assert_array_equal(a.labels, b.labels)
    Xi = (X * 100).astype(np.int64)
    c = pfcs.segment(Xi, {k: (v * 100).astype(np.int64) for k, v in subs.items()})
    d = pfcs.segment(Xi.astype(np.float64), {k: (v * 100).astype(np.int64).astype(np.float64) for k, v in subs.items()})
    np.testing.assert_array_equal(c.labels, d.labels)


def test_time_warped_subtasks_are_found_where_the_paper_fails():
    # Three sub-tasks; in the demonstration the first is performed 1.8x slower with an idle
    # pause, the second 1.6x faster: the rigid window of the paper's metrics misplaces
    # boundaries, warping finds them.
    rng = np.random.default_rng(1)
    parts = [np.cumsum(rng.standard_normal((120, 3)), axis=0) * 0.01 for _ in range(3)]
    for i in range(1, 3):
        parts[i] += parts[i - 1][-1] - parts[i][0]
    def resample(y, n):
        u = np.linspace(0, len(y) - 1, n)
        return np.column_stack([np.interp(u, np.arange(len(y)), y[:, j]) for j in range(3)])
    demo_parts = [np.r_[np.repeat(parts[0][:1], 40, axis=0), resample(parts[0], 216)], resample(parts[1], 75), parts[2]]
    X = np.concatenate(demo_parts)
    truth = np.repeat([0, 1, 2], [len(p) for p in demo_parts])
    subs = {"a": parts[0], "b": parts[1], "c": parts[2]}
    classic = pfcs.segment(X, subs, max_advance=2)
    assert np.mean(classic.labels == truth) > 0.98
    paper = pfcs.segment(X, subs, metric="sse", mode="gaps")
    assert np.mean(paper.labels == truth) < np.mean(classic.labels == truth)
    # The default lets a template run through at any speed: on changes (velocities), which a
    # slowed-down stretch makes smaller, the sped-up second template then takes 46 samples
    # of the slowed first one (0.898; the values as given: 1.0). Noted in docs/beyond.md.
    w = pfcs.segment(X, subs)
    assert [g.name for g in w.segments] == ["a", "b", "c"]
    assert np.mean(paper.labels == truth) < np.mean(w.labels == truth) > 0.85
    assert np.mean(pfcs.segment(X, subs, features="raw").labels == truth) > 0.98


def test_several_demonstrations_per_subtask_and_repeat():
    t = np.linspace(0, 1, 40)
    right, up = np.c_[t, 0 * t], np.c_[1 + 0 * t, t]
    down = np.c_[1 + 0 * t, 1 - t]
    X = np.r_[right, up, down, up]
    seg = pfcs.segment(X, {"right": right, "vertical": [up, down]}, mode="repeat")
    assert [(s.name, s.start, s.stop) for s in seg.segments] == [
        ("right", 0, 40), ("vertical", 40, 80), ("vertical", 80, 120), ("vertical", 120, 160)
    ]
    assert seg.template_labels == (0, 1, 1)
    once = pfcs.segment(X, {"right": right, "vertical": [up, down]})
    assert sorted(s.name for s in once.segments) == ["right", "vertical"]


def test_confidence_is_low_when_two_subtasks_look_alike():
    t = np.linspace(0, 1, 40)
    a = np.c_[t, 0 * t]
    b = a + [0, 1e-3]  # nearly the same motion
    c = np.c_[1 + 0 * t, t]
    X = np.r_[a, c] + np.random.default_rng(3).normal(0, 1e-2, (80, 2))  # a recording is never exact
    seg = pfcs.segment(X, {"a": a, "b": b, "c": c}, mode="repeat", features="raw")
    conf = dict(zip([s.name for s in seg.segments], seg.confidence))
    assert conf["c"] > 0.9
    assert conf[seg.segments[0].name] < 0.5


def test_channels_scaled_by_1000_change_nothing():
    rng = np.random.default_rng(2)
    pos = np.cumsum(rng.standard_normal((150, 3)), axis=0) * 0.01
    grip = (np.arange(150) % 50 > 25).astype(float)[:, None]
    demo = {"position": pos, "gripper": grip}
    subs = {n: {"position": pos[a:b], "gripper": grip[a:b]} for n, (a, b) in {"x": (0, 50), "y": (50, 100), "z": (100, 150)}.items()}
    base = pfcs.segment(demo, subs)
    scaled = pfcs.segment({"position": pos, "gripper": grip * 1000},
                          {n: {"position": v["position"], "gripper": v["gripper"] * 1000} for n, v in subs.items()})
    np.testing.assert_array_equal(base.labels, scaled.labels)
    assert [s[:4] for s in base.segments] == [s[:4] for s in scaled.segments]
