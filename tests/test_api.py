"""The Python surface of pfcs.segment / pfcs.similarity: coercion, layouts, errors, threads."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import pfcs
from pfcs.segment import as_matrix

RNG = np.random.default_rng(42)


def walk(t, d, seed=0):
    return np.cumsum(np.random.default_rng(seed).standard_normal((t, d)), axis=0)


X = walk(300, 3)
SUBS = {"a": X[20:80].copy(), "b": X[150:230].copy(), "c": X[240:290].copy()}


def test_result_shapes_and_types():
    seg = pfcs.segment(X, SUBS, metric="sse", mode="gaps")
    assert seg.labels.dtype == np.int64 and seg.labels.shape == (300,)
    assert seg.scores.dtype == np.float64 and seg.scores.shape == (300, 3)
    assert [c.shape for c in seg.curves] == [(241,), (221,), (251,)]
    assert seg.names == ("a", "b", "c")
    assert (seg.metric, seg.mode, seg.method) == ("sse", "gaps", "auto")
    # Exact copies are found exactly by SSE.
    assert [(s.name, s.start, s.stop) for s in seg.segments if s.label >= 0] == [
        ("a", 20, 80), ("b", 150, 230), ("c", 240, 290)
    ]
    for s in seg.segments:
        if s.label >= 0:
            assert s.score == seg.scores[s.start:s.stop, s.label].max()
        else:
            assert s.name is None and np.isnan(s.score)
    d = seg.to_dict()
    assert d["segments"][0]["start"] == 0 and d["names"] == ["a", "b", "c"]
    assert seg.unused == () and d["unused"] == []  # every sub-task takes samples
    assert "Segmentation(T=300" in repr(seg)


def test_sequence_names_and_similarity_agree_with_curves():
    seg = pfcs.segment(X, list(SUBS.values()), metric="cos")
    assert seg.names == ("0", "1", "2")
    for c, y in zip(seg.curves, SUBS.values()):
        np.testing.assert_allclose(c, pfcs.similarity(X, y, metric="cos"), rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "transform",
    [
        lambda a: np.asfortranarray(a),
        lambda a: np.repeat(a, 2, axis=0)[::2],  # strided rows
        lambda a: a[::-1][::-1],  # negative strides twice (a view)
        lambda a: np.ascontiguousarray(a[::-1])[::-1],  # a negative-stride view
        lambda a: a.astype(">f8"),  # non-native byte order
        lambda a: a.tolist(),
    ],
)
def test_memory_layouts_give_identical_results(transform):
    base = pfcs.segment(X, SUBS, metric="cos", mode="gaps")
    other = pfcs.segment(transform(X), {k: transform(v) for k, v in SUBS.items()}, metric="cos", mode="gaps")
    np.testing.assert_array_equal(base.labels, other.labels)
    np.testing.assert_array_equal(base.scores, other.scores)


def test_float64_input_is_not_copied():
    for a in [X, np.asfortranarray(X), X[::2], X[::-1], X[:, 1]]:
        assert np.shares_memory(as_matrix(a, "x"), a)
    assert not np.shares_memory(as_matrix(X.astype(np.float32), "x"), X)


def test_float32_and_integer_input_equal_their_float64_cast():
    x32 = X.astype(np.float32)
    subs32 = {k: v.astype(np.float32) for k, v in SUBS.items()}
    a = pfcs.segment(x32, subs32, metric="sse")
    b = pfcs.segment(x32.astype(np.float64), {k: v.astype(np.float64) for k, v in subs32.items()}, metric="sse")
    np.testing.assert_array_equal(a.scores, b.scores)
    xi = (X * 100).astype(np.int32)
    a = pfcs.segment(xi, {k: (v * 100).astype(np.int64) for k, v in SUBS.items()}, metric="ccs")
    b = pfcs.segment(xi.astype(float), {k: (v * 100).astype(np.int64).astype(float) for k, v in SUBS.items()}, metric="ccs")
    np.testing.assert_array_equal(a.scores, b.scores)


def test_one_dimensional_input_is_one_dimension():
    x = np.sin(np.linspace(0, 20, 500))
    a = pfcs.similarity(x, x[100:160], metric="sse")
    b = pfcs.similarity(x[:, None], x[100:160, None], metric="sse")
    np.testing.assert_array_equal(a, b)
    assert a.argmax() == 100 or np.isclose(a[a.argmax()], a[100])


def test_methods_agree():
    for metric in pfcs.METRICS:
        d = pfcs.similarity(X, SUBS["b"], metric=metric, method="direct")
        f = pfcs.similarity(X, SUBS["b"], metric=metric, method="fft")
        np.testing.assert_allclose(d, f, rtol=1e-10, atol=1e-9 * np.abs(d).max())


# The bad-input table (shapes, values, types, options) moved to tests/test_robustness.py,
# which holds every bad-input class of issue 5 for the API, pfcs.io and the CLI.


def test_the_gil_is_released_while_computing():
    rng = np.random.default_rng(1)
    big = np.cumsum(rng.standard_normal((2_000_000, 3)), axis=0)
    subs = [big[i * 300_000:i * 300_000 + 2000] for i in range(5)]
    done = threading.Event()
    started = threading.Event()

    def work():
        started.set()
        pfcs.segment(big, subs, metric="sse", mode="gaps")
        done.set()

    # Python-loop iterations per second with nothing else running.
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < 0.2:
        n += 1
    rate = n / 0.2
    th = threading.Thread(target=work)
    th.start()
    started.wait()
    n, t0 = 0, time.perf_counter()
    while not done.is_set():
        n += 1
    elapsed = time.perf_counter() - t0
    th.join()
    # Holding the GIL would freeze this loop for the whole call.
    assert elapsed > 0.05, "the call was too quick to tell"
    assert n > 0.1 * rate * elapsed, (n, rate, elapsed)


def test_threads_give_the_same_results_as_serial_calls():
    from concurrent.futures import ThreadPoolExecutor

    demos = [walk(5000, 3, seed=s) for s in range(8)]
    subs = [d[1000:1400] for d in demos]
    serial = [pfcs.segment(d, [s, d[3000:3300]], metric="cos", mode="gaps").labels for d, s in zip(demos, subs)]
    with ThreadPoolExecutor(8) as pool:
        parallel = list(pool.map(lambda a: pfcs.segment(a[0], [a[1], a[0][3000:3300]], metric="cos", mode="gaps").labels, zip(demos, subs)))
    for a, b in zip(serial, parallel):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("metric", ["ccs", "sse", "cos"])
def test_labels_only_equals_segment(metric):
    # Long enough for several pieces (the core works in pieces of 2**18 rows).
    big = np.cumsum(np.random.default_rng(3).standard_normal((600_000, 3)), axis=0)
    subs = {"a": big[1000:3000], "b": big[300_000:301_500], "c": big[500_000:500_050]}
    want = pfcs.segment(big, subs, metric=metric).labels
    got = pfcs.labels(big, subs, metric=metric)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(pfcs.labels(big[:5000], subs, metric=metric, mode="gaps"),
                                  pfcs.segment(big[:5000], subs, metric=metric, mode="gaps").labels)
    with pytest.raises(ValueError, match="'a'"):
        pfcs.labels(big[:100], subs, metric=metric)


# --- the engine's plan (what Auto does, computed without doing it) ----------------------


@settings(max_examples=60, deadline=None)
@given(
    T=st.integers(3, 30_000),
    d=st.integers(1, 4),
    lens=st.lists(st.integers(2, 3000), min_size=1, max_size=4),
    metric=st.sampled_from(["ccs", "sse", "cos"]),
)
def test_plan_is_what_auto_does(T, d, lens, metric):
    from pfcs import _pfcs

    lens = [min(t, T) for t in lens]
    p = _pfcs.plan(T, lens, d, metric, "auto")
    assert p["method"] == ("fft" if p["fft_s"] < p["direct_s"] else "direct")
    f = _pfcs.plan(T, lens, d, metric, "fft")
    u = [t - 1 if metric == "cos" else t for t in lens]
    v = T - 1 if metric == "cos" else T
    step = f["block"] - max(u) + 1
    assert step >= 1 and f["blocks"] >= 1
    # The blocks reach every offset: the last one either ends past the demonstration (it
    # then computes all remaining offsets) or the steps cover the longest curve.
    last_start = (f["blocks"] - 1) * step
    assert last_start + f["block"] >= v or f["blocks"] * step >= v - min(u) + 1
    if T <= 4000:  # Auto's curves are those of the method the plan names, bit for bit
        rng = np.random.default_rng(T)
        X = rng.standard_normal((T, d)).cumsum(0)
        ys = [X[:t] + 1e-3 for t in lens]
        auto = pfcs.segment(X, ys, metric=metric, mode="fill", method="auto")
        named = pfcs.segment(X, ys, metric=metric, mode="fill", method=p["method"])
        for a, b in zip(auto.curves, named.curves):
            assert np.array_equal(a, b)


def test_plan_refuses_what_segment_refuses():
    from pfcs import _pfcs

    with pytest.raises(ValueError, match="longer than the demonstration"):
        _pfcs.plan(10, [20], 3, "sse", "auto")
    with pytest.raises(ValueError, match="metric"):
        _pfcs.plan(10, [2], 3, "cross", "auto")
    with pytest.raises(ValueError):
        _pfcs.plan(10, [], 3, "sse", "auto")
