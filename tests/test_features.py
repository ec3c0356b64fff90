"""The default features of metric="warp" (pfcs.features): decided from the templates alone,
they do not depend on where a sub-task was performed."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pfcs
from pfcs import features


def _path(rng, n, d=2, scale=1.0):
    """A smooth random path on a dyadic grid (sums and differences of it are exact)."""
    steps = np.round(rng.standard_normal((n // 10 + 2, d)) * 64) / 64
    path = np.cumsum(np.repeat(steps, 10, axis=0)[:n], axis=0) / 16
    return scale * (path - path[0])


def _task(seed, shift):
    """Three sub-tasks performed in order, templates recorded elsewhere (moved by `shift`)
    and at another speed."""
    rng = np.random.default_rng(seed)
    parts, templates, start = [], {}, np.zeros(2)
    for name, n in (("a", 120), ("b", 90), ("c", 150)):
        p = _path(rng, n)
        parts.append(start + p)
        start = parts[-1][-1]
        slow = np.repeat(p, 2, axis=0)[::3]  # the template drawn at 2/3 of the speed
        templates[name] = slow + shift
    truth = np.repeat([0, 1, 2], [120, 90, 150])
    return np.vstack(parts), templates, truth


def test_channel_kind_from_the_templates():
    rng = np.random.default_rng(0)
    positions = [rng.standard_normal(3) + np.cumsum(rng.standard_normal((50, 3)), axis=0) for _ in range(4)]
    grippers = [np.r_[np.full(10, 0.05), np.full(30, 0.001), np.full(10, 0.05)][:, None] for _ in range(4)]
    assert features.channel_kind(positions) == features.CHANGE
    assert features.channel_kind(grippers) == features.LEVEL
    assert features.channel_kind(grippers[:1]) == features.CHANGE  # one template: nothing to compare
    x = np.arange(12.0).reshape(4, 3)
    assert features.changes(x).tolist() == [[0, 0, 0], [3, 3, 3], [3, 3, 3], [3, 3, 3]]


@pytest.mark.parametrize("seed", range(4))
def test_templates_recorded_elsewhere_are_found(seed):
    X, templates, truth = _task(seed, shift=np.array([3.0, -2.0]))
    seg = pfcs.segment(X, templates)
    assert np.mean(seg.labels == truth) > 0.95
    raw = pfcs.segment(X, templates, features="raw")
    assert np.mean(raw.labels == truth) < np.mean(seg.labels == truth)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(-8, 8), st.integers(-8, 8), st.integers(-40, 40))
def test_labels_do_not_depend_on_where_or_at_what_scale(seed, dx, dy, k):
    """Moving the templates or the demonstration by a grid offset, or scaling everything by
    2^k, changes no label (the differences are exact on the dyadic grid)."""
    X, templates, _ = _task(seed % 1000, shift=np.zeros(2))
    base = pfcs.segment(X, templates).labels
    moved = {n: y + [dx, dy] for n, y in templates.items()}
    assert np.array_equal(pfcs.segment(X - [dy, dx], moved).labels, base)
    f = 2.0**k
    assert np.array_equal(pfcs.segment(X * f, {n: y * f for n, y in templates.items()}).labels, base)


def test_channels_keep_a_gripper_level_and_difference_a_position():
    rng = np.random.default_rng(5)
    grip = lambda n, w: np.r_[np.full(n // 3, 0.05), np.full(n - 2 * (n // 3), w), np.full(n // 3, 0.05)][:, None]  # noqa: E731
    # two sub-tasks with the same motion that differ only in how far the gripper closes
    p = _path(rng, 90, d=3)
    subs = {"thin": [{"position": p + 1.0, "gripper": grip(90, 0.001)}, {"position": p - 1.0, "gripper": grip(90, 0.001)}],
            "wide": [{"position": p + 2.0, "gripper": grip(90, 0.02)}, {"position": p, "gripper": grip(90, 0.02)}]}
    demo = {"position": np.r_[p, p + p[-1]] + 0.5, "gripper": np.r_[grip(90, 0.02), grip(90, 0.001)]}
    seg = pfcs.segment(demo, subs)
    assert [s.name for s in seg.segments] == ["wide", "thin"]
    x, ys, kinds = features.invariant(np.c_[demo["gripper"], demo["position"]],
                                      [np.c_[s["gripper"], s["position"]] for v in subs.values() for s in v],
                                      [slice(0, 1), slice(1, 4)])
    assert kinds == (features.LEVEL, features.CHANGE)


def test_features_choice_and_errors():
    X, templates, truth = _task(1, shift=np.zeros(2))
    with pytest.raises(ValueError, match="features"):
        pfcs.segment(X, templates, features="velocity")
    with pytest.raises(ValueError, match="metric='warp' only"):
        pfcs.segment(X, templates, metric="cos", features="auto")
    with pytest.raises(ValueError, match="non-finite|NaN"):
        bad = X.copy()
        bad[7, 1] = np.nan
        pfcs.segment(bad, templates)


def _carry(n_carry, speed=0.004, grip=0.001, direction=(1.0, 0.5, 0.0)):
    """Reach (40 samples), grasp, carry at `speed` for `n_carry` samples, release, retreat:
    position (T, 3) and gripper aperture (T, 1)."""
    d = np.asarray(direction) / np.linalg.norm(direction)
    reach = np.outer(np.sin(np.linspace(0, np.pi, 40)) * 0.004, [0.0, 0.0, 1.0])
    carry = np.outer(np.full(n_carry, speed), d)
    retreat = np.outer(np.sin(np.linspace(0, np.pi, 20)) * 0.004, [0.0, 0.0, -1.0])
    steps = np.vstack([reach, carry, retreat])
    g = np.r_[np.full(40, 0.05), np.full(n_carry, grip), np.full(20, 0.05)][:, None]
    return np.cumsum(steps, axis=0), g


def test_how_far_a_held_object_travels_tells_sub_tasks_apart():
    """Two sub-tasks with one motion and one grasp: one carries the object 0.16, the other
    0.48 (its template recorded at 3/4 of the speed). A demonstration that carries 0.48 at the
    short template's speed: changes alone prefer the short template (a warp stays on a
    moving stretch as long as it likes, and its speed is the demonstration's); the distance
    held tells them apart."""
    short, long_ = _carry(40), _carry(160, speed=0.003)
    subs = {"short": {"position": short[0] + 5.0, "gripper": short[1]},
            "long": {"position": long_[0] - 2.0, "gripper": long_[1]}}
    a, b = _carry(120), _carry(40)
    one = {"position": a[0] + 0.7, "gripper": a[1]}
    assert [x.name for x in pfcs.segment(one, subs).segments] == ["long"]  # changes alone: short
    demo = {"position": np.r_[a[0], b[0] + a[0][-1]] + 0.7, "gripper": np.r_[a[1], b[1]]}
    seg = pfcs.segment(demo, subs, mode="repeat")
    assert [x.name for x in seg.segments] == ["long", "short"]  # changes alone: short, short
    assert abs(seg.segments[1].start - 180) <= 8
    # the features: one more column for the position, 0 while the gripper is open
    x, ys, kinds = features.invariant(np.c_[demo["position"], demo["gripper"]],
                                      [np.c_[v["position"], v["gripper"]] for v in subs.values()],
                                      [slice(0, 3), slice(3, 4)])
    assert kinds == (features.CHANGE, features.LEVEL) and x.shape[1] == 5
    held = x[:, 3]
    assert np.all(held[:41] == 0) and np.all(held[160:220] == 0) and held[159] > 0
    p = demo["position"]
    assert np.allclose(held[40:160] / held[159], np.linalg.norm(p[40:160] - p[40], axis=1) / np.linalg.norm(p[159] - p[40]))
