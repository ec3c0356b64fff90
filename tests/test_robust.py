"""Tests of the research prototype pfcs.robust (one-stage DTW segmentation)."""
import numpy as np
import pytest

from pfcs.robust import one_stage, segment_robust


def _line(a, b, n):
    t = np.linspace(0, 1, n)[:, None]
    return a + (b - a) * t


R = _line(np.array([0.0, 0.0]), np.array([1.0, 0.0]), 50)
U = _line(np.array([1.0, 0.0]), np.array([1.0, 1.0]), 50)


def test_exact_concatenation_is_recovered_with_speed_changes():
    X = np.r_[R, np.repeat(U, 2, axis=0), R[::2] + [1.0, 1.0]]  # right, up slow, right fast
    seg = segment_robust(X, {"right": [R, R + [1.0, 1.0]], "up": U})
    assert [s.name for s in seg.segments] == ["right", "up", "right"]
    # joints are shared samples (ties), so a boundary may move by one sample
    got = np.array([(s.start, s.stop) for s in seg.segments])
    assert np.abs(got - [(0, 50), (50, 150), (150, 175)]).max() <= 1
    assert all(s.confidence > 0.5 for s in seg.segments)
    assert seg.labels.shape == (175,) and set(seg.labels) == {0, 1}


def test_velocity_features_are_translation_free():
    X = np.r_[R + 5.0, U + [5.0, 5.0]]  # drawn far from where the templates were recorded
    seg = segment_robust(X, {"right": R, "up": U}, features="velocity")
    truth = np.r_[np.zeros(50, int), np.ones(50, int)]
    assert np.mean(seg.labels == truth) > 0.95


def test_channel_units_do_not_matter():
    rng = np.random.default_rng(0)
    g = lambda n, closed: np.where(np.arange(n) >= n // 2, 0.0, 0.05)[:, None] if closed else np.full((n, 1), 0.05)
    demo = {"pos": np.r_[R, U] + 0.01 * rng.standard_normal((100, 2)), "grip": np.r_[g(50, True), g(50, False)]}
    sub = {"a": {"pos": R, "grip": g(50, True)}, "b": {"pos": U, "grip": g(50, False)}}
    s1 = segment_robust(demo, sub)
    scaled = lambda d: {"pos": d["pos"], "grip": d["grip"] * 1000.0}
    s2 = segment_robust(scaled(demo), {k: scaled(v) for k, v in sub.items()})
    assert np.array_equal(s1.labels, s2.labels)
    assert s2.scales["grip"] == pytest.approx(1000 * s1.scales["grip"])


def test_one_stage_runs_cover_everything():
    rng = np.random.default_rng(1)
    X = rng.standard_normal((120, 3))
    runs, cost = one_stage(X, [rng.standard_normal((7, 3)), rng.standard_normal((19, 3))])
    assert runs[0][1] == 0 and runs[-1][2] == 120
    assert all(a[2] == b[1] for a, b in zip(runs, runs[1:]))
    assert np.isfinite(cost) and cost >= 0


def test_one_stage_cost_is_the_sum_of_local_distances_of_a_valid_path():
    X = np.r_[R, U]
    runs, cost = one_stage(X, [R, U])
    assert cost == pytest.approx(0.0, abs=1e-12)
    assert runs == [(0, 0, 50), (1, 50, 100)]


def test_errors():
    with pytest.raises(ValueError):
        segment_robust(R, {})
    with pytest.raises(ValueError):
        segment_robust(R, {"a": np.zeros((5, 3))})
    with pytest.raises(ValueError):
        segment_robust(R, {"a": R}, features="cos")
    with pytest.raises(ValueError):
        segment_robust(np.r_[R, [[np.nan, 0.0]]], {"a": R})
