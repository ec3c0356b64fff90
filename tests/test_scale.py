"""Scale invariance (issue 17): every input times ``2^k``, ``k`` in -1000..1000, changes no
label, for the warp in every mode as for the paper's metrics in every mode and method.

Power-of-two scaling is exact where no value leaves float64's normal range, so the data
here lie on a grid (multiples of ``2^-22`` within ``±2^7``) on which ``x * 2^k`` is exact
for every such ``k`` (checked). Returned numbers are the unscaled ones times ``2^2k``
exactly (SSE and CCS curves, a single channel's warping costs; COS curves and the costs of
several channels do not depend on the scale), or, where that is not representable, a
``ValueError`` that says so -- never a rounded or different answer. ``pfcs.labels`` always
answers.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import pfcs  # noqa: E402

EXAMPLES = int(os.environ.get("PFCS_SCALE_EXAMPLES", "40"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), print_blob=True)
GRID = 2.0**-22
# Both ends and the paper window's edges (2^±128) are drawn more often than uniformly.
KS = st.one_of(st.integers(-1000, 1000), st.sampled_from([-1000, -999, -129, -128, -127, -1, 1, 127, 128, 129, 999, 1000]))
RANGE_WORDS = ("overflow", "underflow")


@st.composite
def problems(draw):
    """A demonstration (a random walk on the grid) and two or three sub-tasks cut from it
    (shifted and scaled on the grid), and the scale ``k``."""
    t = draw(st.integers(80, 220))
    d = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    steps = rng.integers(-(2**20), 2**20, size=(t, d)) * GRID
    x = np.clip(np.cumsum(steps, axis=0), -100, 100)
    if draw(st.booleans()):
        x[t // 3:t // 3 + 15] = x[t // 3]  # a constant stretch: ties, zero tangents
    subs = {}
    for i in range(draw(st.integers(2, 3))):
        a = draw(st.integers(0, t - 20))
        b = draw(st.integers(a + 12, min(t, a + 90)))
        subs[f"s{i}"] = x[a:b] * 0.75 + 0.125
    return x, subs, draw(KS)


def times(a, k):
    out = np.ldexp(a, k)
    assert np.array_equal(np.ldexp(out, -k), a), "the test data must scale exactly"
    return out


def scaled(x, subs, k):
    return times(x, k), {n: times(y, k) for n, y in subs.items()}


def outcome(call):
    """The result, or the message of a ValueError that must say the value is out of range."""
    try:
        return call(), None
    except ValueError as e:
        msg = str(e)
        assert any(w in msg for w in RANGE_WORDS), msg
        assert "pfcs.labels" in msg, msg
        return None, msg


@SETTINGS
@given(problems(), st.sampled_from([(m, o, h) for m in pfcs.METRICS for o in pfcs.MODES for h in pfcs.METHODS]))
def test_paper_metrics_keep_their_labels_at_every_power_of_two(problem, choice):
    x, subs, k = problem
    metric, mode, method = choice
    xk, sk = scaled(x, subs, k)
    base = pfcs.segment(x, subs, metric=metric, mode=mode, method=method)
    assert np.array_equal(pfcs.labels(xk, sk, metric=metric, mode=mode, method=method), base.labels)
    got, err = outcome(lambda: pfcs.segment(xk, sk, metric=metric, mode=mode, method=method))
    if got is None:
        assert metric != "cos", err  # COS curves do not depend on the scale
        return
    assert np.array_equal(got.labels, base.labels)
    f = 0 if metric == "cos" else 2 * k
    for c, b in zip(got.curves, base.curves):
        assert c.tobytes() == np.ldexp(b, f).tobytes()
    sim = pfcs.similarity(xk, sk["s0"], metric=metric, method=method) if metric == "cos" else None
    if sim is not None:
        assert sim.tobytes() == pfcs.similarity(x, subs["s0"], metric=metric, method=method).tobytes()


def chain(s):
    return [(g.label, g.start, g.stop) for g in s.segments], s.confidence


@SETTINGS
@given(problems(), st.sampled_from(["subset", "once", "repeat", "order", "exact", "raw", "stride"]))
def test_the_warp_keeps_its_segments_at_every_power_of_two(problem, how):
    x, subs, k = problem
    kw = {
        "order": {"order": list(subs)[::-1]},
        "exact": {"order": "exact"},
        "raw": {"features": "raw"},
        "stride": {"stride": 3, "mode": "once"},
    }.get(how, {"mode": how})
    xk, sk = scaled(x, subs, k)
    try:
        base = pfcs.segment(x, subs, **kw)
    except ValueError as e:  # e.g. too short for "once": the same refusal at every scale
        with pytest.raises(ValueError) as info:
            pfcs.segment(xk, sk, **kw)
        assert str(info.value) == str(e)
        return
    assert np.array_equal(pfcs.labels(xk, sk, **kw), base.labels)
    got, err = outcome(lambda: pfcs.segment(xk, sk, **kw))
    if got is None:
        return  # one channel's costs are in the input's units: out of range there
    assert chain(got) == chain(base)
    for g, b in zip(got.segments, base.segments):
        assert g.score == np.ldexp(b.score, 2 * k)


@SETTINGS
@given(problems())
def test_channels_are_unitless_at_every_power_of_two(problem):
    x, subs, k = problem
    if x.shape[1] < 2:
        x = np.c_[x, x[:, ::-1] * 0.5]
        subs = {n: np.c_[y, y[:, ::-1] * 0.5] for n, y in subs.items()}
    split = lambda a: {"p": a[:, :-1], "g": a[:, -1:]}  # noqa: E731
    xk, sk = scaled(x, subs, k)
    base = pfcs.segment(split(x), {n: split(y) for n, y in subs.items()})
    got = pfcs.segment(split(xk), {n: split(y) for n, y in sk.items()})
    assert chain(got) == chain(base)
    assert [g.score for g in got.segments] == [g.score for g in base.segments]  # unitless costs


def test_the_issue_cases():
    """The cases of issue 17: 2^-1000 gave other labels, 2^900 was refused."""
    rng = np.random.default_rng(0)
    x = np.round(np.cumsum(rng.standard_normal((400, 3)), axis=0) * 2**16) / 2**16
    subs = {"a": x[30:90] + 1, "b": x[150:230] * 0.5, "c": x[260:330]}
    for k in (-1000, 900):
        xk, sk = scaled(x, subs, k)
        for metric in ("warp", "sse", "ccs", "cos"):
            want = pfcs.labels(x, subs, metric=metric)
            assert np.array_equal(pfcs.labels(xk, sk, metric=metric), want), (metric, k)
            got, _ = outcome(lambda: pfcs.segment(xk, sk, metric=metric))
            assert got is None or np.array_equal(got.labels, want), (metric, k)
