"""Property tests: the pfcs package equals the loop-level reference (tests/reference.py).

Tolerances (see reference.py's docstring for the definitions)::

    |pfcs curve_n - ref curve_n| <= 1e-9 * terms_abs_n + 1e-12 * scale
    |pfcs Q[k, i] - ref Q[k, i]| <= max of that tolerance over the windows covering k

``scale`` is global per (demo, template, metric): ``||Y||_F ||X||_F`` for CCS,
``||Y - c||_F^2 + ||X - c||_F^2`` (``c`` = the demo's mean) for SSE, ``||A^||_F ||B^||_F``
(unit tangents) for COS. A label is compared only where the reference's decision margin
exceeds 100 times the largest value tolerance (a decision closer than that is decided by
rounding); exact ties between bitwise-identical columns (identical templates) are not
rounding and are always compared. Bit-exact properties: float32/int input == its float64
cast, and RAYON_NUM_THREADS=1 == RAYON_NUM_THREADS=2.
"""

from __future__ import annotations

import json
import math
import operator
import os
import string
import subprocess
import sys
import textwrap
from dataclasses import dataclass, field

import numpy as np
import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import event as _event
from hypothesis import strategies as st

from reference import (
    MARGIN_FACTOR,
    as_2d,
    ref_fill,
    ref_gaps,
    ref_margin_fill,
    ref_margin_gaps,
    ref_runs,
    ref_scale,
    ref_scores_fast_from_curves,
    ref_scores_from_curves,
    ref_similarity,
    ref_terms_abs,
    ref_terms_abs_fast,
    ref_tolerance,
)

pfcs = pytest.importorskip("pfcs", reason="the pfcs package is not built/installed")

METRICS = ("ccs", "sse", "cos")
METHODS = ("direct", "fft", "auto")
MODES = ("fill", "gaps")
LAYOUTS = ("C", "F", "strided", "negative", "list")
DTYPES = ("float64", "float32", "int64", "int32")
KINDS = ("walk", "normal", "offset", "flat")

#: multiply every property test's example count (e.g. PFCS_EXAMPLES_SCALE=20 for a long hunt)
EXAMPLES_SCALE = float(os.environ.get("PFCS_EXAMPLES_SCALE", "1"))


def examples(n):
    return max(1, int(n * EXAMPLES_SCALE))


SETTINGS = dict(
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


# ======================================================================== data makers
def make_signal(rng, T, d, kind):
    """A ``T x d`` float64 signal of one of several shapes."""
    if kind == "walk":
        return np.cumsum(rng.normal(size=(T, d)), axis=0)
    if kind == "normal":
        return rng.normal(size=(T, d))
    if kind == "offset":  # positions near 1e3 (metres) moving by millimetres
        return 1e3 + rng.uniform(-1, 1, size=d) + np.cumsum(rng.normal(scale=1e-3, size=(T, d)), axis=0)
    if kind == "flat":  # a walk with constant stretches (zero tangents)
        X = np.cumsum(rng.normal(size=(T, d)), axis=0)
        k = 0
        while k < T:
            run = int(rng.integers(1, max(2, T // 3)))
            if rng.random() < 0.5:
                X[k : k + run] = X[k]
            k += run
        return X
    if kind == "int":
        return rng.integers(-5, 6, size=(T, d)).astype(np.float64)
    raise ValueError(kind)


def cast(a, dtype):
    """``a`` (float64) in ``dtype``; the returned float64 array is what pfcs should see."""
    if dtype.startswith("int"):
        a = np.round(a)
    out = np.asarray(a).astype(dtype)
    return out, out.astype(np.float64)


def layout(a, how):
    """The same values as ``a`` in another memory layout (or as nested lists)."""
    a = np.asarray(a)
    if how == "C":
        return np.ascontiguousarray(a)
    if how == "F":
        return np.asfortranarray(a)
    if how == "strided":
        big = np.zeros(tuple(2 * n + 1 for n in a.shape), dtype=a.dtype)
        idx = tuple(slice(1, None, 2) for _ in a.shape)
        big[idx] = a
        v = big[idx]
        assert not v.flags.c_contiguous or a.size <= 1
        return v
    if how == "negative":
        rev = tuple(slice(None, None, -1) for _ in a.shape)
        return np.ascontiguousarray(a[rev])[rev]
    if how == "list":
        return a.tolist()
    raise ValueError(how)


@dataclass
class Case:
    metric: str
    X: np.ndarray  # float64 T x d, what the reference sees
    Ys: list  # float64 t_i x d
    demo: object  # what pfcs is given
    subtasks: object  # sequence or mapping of what pfcs is given
    names: tuple
    desc: dict = field(default_factory=dict)

    @property
    def T(self):
        return self.X.shape[0]

    @property
    def lengths(self):
        return [Y.shape[0] for Y in self.Ys]


@st.composite
def cases(draw, metrics=METRICS, max_T=120, dtypes=DTYPES, layouts=LAYOUTS, kinds=KINDS):
    metric = draw(st.sampled_from(metrics))
    tmin = 2 if metric == "cos" else 1
    T = draw(st.integers(tmin, max_T))
    d = draw(st.integers(1, 4))
    M = draw(st.integers(1, 4))
    dtype = draw(st.sampled_from(dtypes))
    kind = "int" if dtype.startswith("int") else draw(st.sampled_from(kinds))
    seed = draw(st.integers(0, 2**32 - 1))
    one_d = d == 1 and draw(st.booleans())
    mapping = draw(st.booleans())
    rng = np.random.default_rng(seed)

    X_raw, X = cast(make_signal(rng, T, d, kind), dtype)
    Ys_raw, Ys, srcs = [], [], []
    for _ in range(M):
        t = draw(st.integers(tmin, T))
        src = draw(st.sampled_from(["slice", "fresh", "noisy"]))
        if src == "slice":
            n0 = int(rng.integers(0, T - t + 1))
            Yr = X_raw[n0 : n0 + t].copy()
        else:
            Y = make_signal(rng, t, d, kind)
            if src == "noisy":
                n0 = int(rng.integers(0, T - t + 1))
                Y = X[n0 : n0 + t] + 0.1 * rng.normal(size=(t, d)) * (X.std() + 1e-3)
            Yr, _ = cast(Y, dtype)
        Ys_raw.append(Yr)
        Ys.append(Yr.astype(np.float64))
        srcs.append(src)

    def give(a):
        a = a[:, 0] if one_d else a
        return layout(a, draw(st.sampled_from(layouts)))

    demo = give(X_raw)
    given_ys = [give(Y) for Y in Ys_raw]
    if mapping:
        names = tuple(
            draw(
                st.lists(
                    st.text(string.ascii_letters + "_- ", min_size=1, max_size=6),
                    min_size=M,
                    max_size=M,
                    unique=True,
                )
            )
        )
        subtasks = dict(zip(names, given_ys))
    else:
        names = tuple(str(i) for i in range(M))
        subtasks = given_ys if draw(st.booleans()) else tuple(given_ys)
    desc = dict(T=T, d=d, M=M, lengths=[Y.shape[0] for Y in Ys], dtype=dtype, kind=kind,
                seed=seed, one_d=one_d, mapping=mapping, srcs=srcs)
    return Case(metric, X, Ys, demo, subtasks, names, desc)


def event(msg):
    """hypothesis.event, also usable from plain (non-hypothesis) tests."""
    try:
        _event(msg)
    except Exception:  # outside a hypothesis test: nothing to record
        pass


# ======================================================================== reference
@dataclass
class Ref:
    curves: list
    tols: list
    Q: np.ndarray
    tolQ: np.ndarray
    thresh: float  # decision margin below which a label is rounding-dependent
    templates: list = field(default_factory=list)

    @classmethod
    def of(cls, X, Ys, metric):
        T = X.shape[0]
        curves = [ref_similarity(X, Y, metric) for Y in Ys]
        tols = [ref_tolerance(X, Y, metric, ref_terms_abs(X, Y, metric)) for Y in Ys]
        Q = ref_scores_from_curves(curves, T)
        tolQ = ref_scores_from_curves(tols, T)  # max tolerance over the covering windows
        return cls(curves, tols, Q, tolQ, MARGIN_FACTOR * float(tolQ.max()), list(Ys))


def describe_diff(got, want, tol):
    err = np.abs(np.asarray(got) - np.asarray(want))
    k = int(np.argmax(err - tol))
    return f"worst at {k}: got {got[k]!r}, want {want[k]!r}, |err|={err[k]:.3e}, tol={tol[k]:.3e}"


def assert_curve(got, want, tol, what=""):
    got = np.asarray(got)
    assert got.dtype == np.float64, (what, got.dtype)
    assert got.shape == want.shape, (what, got.shape, want.shape)
    assert np.all(np.isfinite(got)), what
    ok = np.abs(got - want) <= tol
    assert ok.all(), f"{what}: {describe_diff(got, want, tol)}"


def check_labels_fill(labels, ref):
    want = ref_fill(ref.Q)
    margin = ref_margin_fill(ref.Q, ref.templates)
    sure = margin > ref.thresh
    if not sure.all():
        event("fill: some rows within rounding (skipped)")
    bad = np.flatnonzero((labels != want) & sure)
    assert bad.size == 0, (
        f"fill labels differ at rows {bad[:10].tolist()}: got {labels[bad[:10]].tolist()}, "
        f"want {want[bad[:10]].tolist()} (margins {margin[bad[:10]].tolist()}, "
        f"thresh {ref.thresh:.3e})"
    )


def check_labels_gaps(labels, ref, lengths):
    want = ref_gaps(ref.Q, lengths)
    margins = ref_margin_gaps(ref.Q, lengths, ref.curves, ref.templates)
    if margins.size and margins.min() <= ref.thresh:
        event("gaps: a decision within rounding (skipped)")
        return
    bad = np.flatnonzero(labels != want)
    assert bad.size == 0, (
        f"gaps labels differ at rows {bad[:10].tolist()}: got {labels.tolist()}, "
        f"want {want.tolist()}"
    )


def check_segments(seg, T):
    segs = seg.segments
    assert isinstance(segs, tuple)
    labels = np.asarray(seg.labels)
    assert [(s.label, s.start, s.stop) for s in segs] == ref_runs(labels)
    pos = 0
    for s in segs:
        assert isinstance(s, pfcs.Segment)
        label, name, start, stop, score = s  # a named tuple of exactly these five
        assert (label, name, start, stop) == (s.label, s.name, s.start, s.stop)
        start, stop, label = operator.index(start), operator.index(stop), operator.index(label)
        assert start == pos and stop > start
        assert np.all(labels[start:stop] == label)
        if label == -1:
            assert name is None
            assert math.isnan(score)
        else:
            assert name == seg.names[label]
            assert score == seg.scores[start:stop, label].max()
        pos = stop
    assert pos == T


def check_segmentation(seg, case, ref, mode, method):
    T, M = case.T, len(case.Ys)
    what = f"{case.metric}/{mode}/{method}"
    assert seg.metric == case.metric and seg.mode == mode
    assert tuple(seg.names) == case.names and isinstance(seg.names, tuple)
    assert isinstance(seg.curves, tuple) and len(seg.curves) == M
    for i in range(M):
        assert_curve(seg.curves[i], ref.curves[i], ref.tols[i], f"{what} curve {i}")
    scores = np.asarray(seg.scores)
    assert scores.dtype == np.float64 and scores.shape == (T, M), (scores.dtype, scores.shape)
    ok = np.abs(scores - ref.Q) <= ref.tolQ
    assert ok.all(), f"{what} scores: worst {np.unravel_index(np.argmax(np.abs(scores - ref.Q) - ref.tolQ), ok.shape)}"
    labels = np.asarray(seg.labels)
    assert labels.dtype == np.int64 and labels.shape == (T,), (labels.dtype, labels.shape)
    if mode == "fill":
        assert labels.min() >= 0 and labels.max() < M
        check_labels_fill(labels, ref)
    else:
        assert labels.min() >= -1 and labels.max() < M
        check_labels_gaps(labels, ref, case.lengths)
    check_segments(seg, T)


def note_case(case):
    note(f"case: {json.dumps(case.desc)} metric={case.metric}")
    note(f"X = np.array({case.X.tolist()!r})")
    for i, Y in enumerate(case.Ys):
        note(f"Y{i} = np.array({Y.tolist()!r})")


# ======================================================================== properties
@settings(max_examples=examples(150), **SETTINGS)
@given(case=cases(max_T=200))
def test_segment_matches_reference(case):
    """Curves, Q, labels (fill and gaps) and segments for every method, dtype and layout."""
    note_case(case)
    ref = Ref.of(case.X, case.Ys, case.metric)
    for method in METHODS:
        for mode in MODES:
            seg = pfcs.segment(case.demo, case.subtasks, metric=case.metric, mode=mode, method=method)
            check_segmentation(seg, case, ref, mode, method)


@settings(max_examples=examples(60), **SETTINGS)
@given(case=cases(max_T=200))
def test_similarity_matches_reference(case):
    note_case(case)
    subtasks = list(case.subtasks.values()) if isinstance(case.subtasks, dict) else case.subtasks
    for Y, Yg in zip(case.Ys, subtasks):
        want = ref_similarity(case.X, Y, case.metric)
        tol = ref_tolerance(case.X, Y, case.metric)
        for method in METHODS:
            got = pfcs.similarity(case.demo, Yg, metric=case.metric, method=method)
            assert_curve(got, want, tol, f"similarity {case.metric}/{method}")


@settings(max_examples=examples(40), **SETTINGS)
@given(case=cases(dtypes=("float32", "int64", "int32"), layouts=("C",)))
def test_narrow_dtypes_equal_float64_cast_bitwise(case):
    """float32/int input gives exactly the result of its float64 cast."""
    note_case(case)
    subtasks = list(case.subtasks.values()) if isinstance(case.subtasks, dict) else list(case.subtasks)
    as64 = [np.asarray(Y, dtype=np.float64) for Y in subtasks]
    demo64 = np.asarray(case.demo, dtype=np.float64)
    for method in METHODS:
        for Yg, Y64 in zip(subtasks, as64):
            a = pfcs.similarity(case.demo, Yg, metric=case.metric, method=method)
            b = pfcs.similarity(demo64, Y64, metric=case.metric, method=method)
            assert np.asarray(a).tobytes() == np.asarray(b).tobytes(), method
        for mode in MODES:
            a = pfcs.segment(case.demo, subtasks, metric=case.metric, mode=mode, method=method)
            b = pfcs.segment(demo64, as64, metric=case.metric, mode=mode, method=method)
            assert np.asarray(a.scores).tobytes() == np.asarray(b.scores).tobytes()
            assert np.array_equal(a.labels, b.labels)
            assert all(x.tobytes() == y.tobytes() for x, y in zip(a.curves, b.curves))


@settings(max_examples=examples(30), **SETTINGS)
@given(case=cases(dtypes=("float64",)))
def test_segment_curves_are_similarity_curves(case):
    """segment(...).curves[i] is similarity(demo, Y_i): bitwise for the direct method (each
    curve on its own); within tolerance for fft, whose block size depends on the whole set
    of sub-tasks (so a curve may differ in the last bits from the single-template one)."""
    note_case(case)
    subtasks = list(case.subtasks.values()) if isinstance(case.subtasks, dict) else list(case.subtasks)
    for method in ("direct", "fft"):
        seg = pfcs.segment(case.demo, case.subtasks, metric=case.metric, method=method)
        for c, Yg, Y in zip(seg.curves, subtasks, case.Ys):
            s = pfcs.similarity(case.demo, Yg, metric=case.metric, method=method)
            if method == "direct":
                np.testing.assert_array_equal(c, s)
            else:
                assert_curve(c, s, 2 * ref_tolerance(case.X, Y, case.metric), "segment vs similarity")


def test_mapping_names_and_sequence_names():
    rng = np.random.default_rng(7)
    X = np.cumsum(rng.normal(size=(50, 2)), axis=0)
    Ys = {"plate": X[5:15], "cup": X[30:42], "fork": rng.normal(size=(8, 2))}
    a = pfcs.segment(X, Ys, metric="sse")
    b = pfcs.segment(X, list(Ys.values()), metric="sse")
    assert a.names == ("plate", "cup", "fork")
    assert b.names == ("0", "1", "2")
    np.testing.assert_array_equal(a.labels, b.labels)
    np.testing.assert_array_equal(a.scores, b.scores)
    for s in a.segments:
        assert s.name == (None if s.label == -1 else a.names[s.label])
    assert a.metric == "sse" and a.mode == "fill"


# ======================================================================== nasty data
def both_methods_match_reference(X, Ys, metric, modes=MODES):
    ref = Ref.of(X, Ys, metric)
    for method in ("direct", "fft"):
        for Y, s, tol in zip(Ys, ref.curves, ref.tols):
            assert_curve(pfcs.similarity(X, Y, metric=metric, method=method), s, tol,
                         f"{metric}/{method}")
        for mode in modes:
            seg = pfcs.segment(X, Ys, metric=metric, mode=mode, method=method)
            case = Case(metric, X, Ys, X, Ys, tuple(str(i) for i in range(len(Ys))))
            check_segmentation(seg, case, ref, mode, method)
    return ref


@pytest.mark.parametrize("metric", METRICS)
@pytest.mark.parametrize("seed", range(3))
def test_large_offsets_millimetre_motion(metric, seed):
    rng = np.random.default_rng(100 + seed)
    T, d = 160, 3
    X = make_signal(rng, T, d, "offset")
    Ys = [X[20:60].copy(), X[90:130] + rng.normal(scale=2e-4, size=(40, d)),
          make_signal(rng, 25, d, "offset"), X[140:].copy()]
    both_methods_match_reference(X, Ys, metric)


@pytest.mark.parametrize("metric", METRICS)
def test_constant_stretches(metric):
    rng = np.random.default_rng(11)
    X = np.cumsum(rng.normal(size=(120, 2)), axis=0)
    X[10:40] = X[10]
    X[70:75] = X[70]
    X[100:] = X[100]
    Ys = [X[5:45].copy(), X[60:90].copy(), np.repeat(X[:1], 6, axis=0),
          np.vstack([np.repeat(X[3:4], 4, axis=0), rng.normal(size=(5, 2))])]
    both_methods_match_reference(X, Ys, metric)
    # an entirely constant demo: CCS/SSE windows all tie exactly, COS is identically 0
    Xc = np.full((30, 2), 2.5)
    ref = both_methods_match_reference(Xc, [Xc[:5], X[:7]], metric)
    if metric == "cos":
        for method in ("direct", "fft"):
            np.testing.assert_array_equal(pfcs.similarity(Xc, X[:7], metric="cos", method=method), 0.0)
    del ref


@pytest.mark.parametrize("metric", METRICS)
@pytest.mark.parametrize("method", METHODS)
def test_identical_templates_tie_to_lowest_index(metric, method):
    rng = np.random.default_rng(12)
    X = np.cumsum(rng.normal(size=(90, 2)), axis=0)
    A, B = X[10:30].copy(), X[50:65] + 0.3 * rng.normal(size=(15, 2))
    Ys = [B, A, A.copy(), B.copy(), A.copy()]  # groups {0, 3} and {1, 2, 4}
    ref = Ref.of(X, Ys, metric)
    fill = pfcs.segment(X, Ys, metric=metric, mode="fill", method=method)
    S = np.asarray(fill.scores)
    for i, j in [(0, 3), (1, 2), (1, 4)]:
        assert S[:, i].tobytes() == S[:, j].tobytes(), "identical templates, different columns"
        assert fill.curves[i].tobytes() == fill.curves[j].tobytes()
    assert not np.isin(fill.labels, [2, 3, 4]).any()  # ties go to the lowest index
    case = Case(metric, X, Ys, X, Ys, tuple(str(i) for i in range(5)))
    check_segmentation(fill, case, ref, "fill", method)
    gaps = pfcs.segment(X, Ys, metric=metric, mode="gaps", method=method)
    check_segmentation(gaps, case, ref, "gaps", method)
    Z = np.asarray(gaps.labels)
    for lo, hi in [(0, 3), (1, 2), (1, 4), (2, 4)]:
        assert (Z == lo).any() or not (Z == hi).any()


@pytest.mark.parametrize("metric", METRICS)
def test_templates_that_are_exact_slices(metric):
    rng = np.random.default_rng(13)
    X = np.cumsum(rng.normal(size=(150, 3)), axis=0)
    starts, t = [5, 47, 101], 30
    Ys = [X[n : n + t].copy() for n in starts]
    ref = both_methods_match_reference(X, Ys, metric)
    for method in ("direct", "fft"):
        for n0, Y in zip(starts, Ys):
            s = pfcs.similarity(X, Y, metric=metric, method=method)
            if metric in ("sse", "cos"):  # the exact slice is the best offset
                assert int(np.argmax(s)) == n0
            if metric == "cos":
                assert abs(s[n0] - (t - 1)) <= 1e-12 * t
    del ref


def test_sse_exact_slice_is_exactly_zero_direct():
    """The direct method sums (y - x)^2, so an exact slice scores exactly 0 there."""
    rng = np.random.default_rng(14)
    for X in (np.cumsum(rng.normal(size=(80, 2)), axis=0), make_signal(rng, 80, 3, "offset")):
        for n0, t in [(0, 1), (3, 10), (40, 40), (0, 80)]:
            s = pfcs.similarity(X, X[n0 : n0 + t], metric="sse", method="direct")
            assert s[n0] == 0.0, (n0, t, s[n0])
            s = pfcs.similarity(X, X[n0 : n0 + t], metric="sse", method="fft")
            assert abs(s[n0]) <= 1e-12 * ref_scale(X, X[n0 : n0 + t], "sse")


@pytest.mark.parametrize("metric", METRICS)
def test_template_as_long_as_demo(metric):
    rng = np.random.default_rng(15)
    X = np.cumsum(rng.normal(size=(40, 2)), axis=0)
    Ys = [X + 0.1 * rng.normal(size=X.shape), rng.normal(size=(40, 2)), X[:20].copy()]
    both_methods_match_reference(X, Ys, metric)
    for method in METHODS:
        assert pfcs.similarity(X, Ys[0], metric=metric, method=method).shape == (1,)


@pytest.mark.parametrize("metric", ["ccs", "sse"])
def test_single_sample_templates(metric):
    rng = np.random.default_rng(16)
    X = np.cumsum(rng.normal(size=(50, 2)), axis=0)
    Ys = [X[7:8].copy(), rng.normal(size=(1, 2)), X[30:31] + 0.01, X[:3].copy()]
    both_methods_match_reference(X, Ys, metric)
    # T == t == 1
    X1 = np.array([[2.0, -1.0]])
    for method in METHODS:
        np.testing.assert_allclose(
            pfcs.similarity(X1, [[3.0, 4.0]], metric=metric, method=method),
            ref_similarity(X1, [[3.0, 4.0]], metric), rtol=1e-15,
        )


@pytest.mark.parametrize("metric", ["cos"])
def test_cos_two_sample_template(metric):
    rng = np.random.default_rng(17)
    X = np.cumsum(rng.normal(size=(40, 2)), axis=0)
    Ys = [X[3:5].copy(), np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[1.0, 1.0], [1.0, 1.0]])]
    both_methods_match_reference(X, Ys, metric)
    X2 = np.array([[0.0], [1.0]])
    for method in METHODS:
        np.testing.assert_array_equal(pfcs.similarity(X2, [[5.0], [4.0]], metric="cos", method=method), [-1.0])


# ======================================================================== large case
@pytest.mark.parametrize("metric", METRICS)
def test_large_fft_equals_direct(metric):
    """T = 20000, t ~ 500: fft and direct agree within twice the reference tolerance."""
    rng = np.random.default_rng(18)
    T, d = 20000, 3
    X = np.cumsum(rng.normal(size=(T, d)), axis=0)
    X[5000:5600] = X[5000]  # constant stretch
    Ys = [X[1000:1500].copy(), X[7000:7537] + 0.05 * rng.normal(size=(537, d)),
          np.cumsum(rng.normal(size=(480, d)), axis=0), X[4900:5400].copy()]
    curves = {}
    for method in ("direct", "fft"):
        curves[method] = [pfcs.similarity(X, Y, metric=metric, method=method) for Y in Ys]
    tols = [ref_tolerance(X, Y, metric, ref_terms_abs_fast(X, Y, metric)) for Y in Ys]
    for i, (a, b, tol) in enumerate(zip(curves["direct"], curves["fft"], tols)):
        assert a.shape == b.shape == (T - Ys[i].shape[0] + 1,)
        ok = np.abs(a - b) <= 2 * tol
        assert ok.all(), f"template {i}: {describe_diff(b, a, 2 * tol)}"
    # Q and fill labels, fft against direct
    segs = {m: pfcs.segment(X, Ys, metric=metric, mode="fill", method=m) for m in ("direct", "fft")}
    tolQ = ref_scores_fast_from_curves(tols, T)
    Qd, Qf = np.asarray(segs["direct"].scores), np.asarray(segs["fft"].scores)
    np.testing.assert_array_equal(Qd, ref_scores_fast_from_curves(curves["direct"], T))
    assert (np.abs(Qd - Qf) <= 2 * tolQ).all()
    sure = ref_margin_fill(Qd) > MARGIN_FACTOR * tolQ.max()
    assert np.array_equal(segs["direct"].labels, ref_fill(Qd))
    assert np.array_equal(segs["direct"].labels[sure], segs["fft"].labels[sure])
    assert sure.mean() > 0.5


# ======================================================================== threads
THREAD_SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    import pfcs
    rng = np.random.default_rng(19)
    out = {}
    for T, t, M in [(20000, 500, 4), (3000, 37, 3), (257, 256, 2)]:
        X = np.cumsum(rng.normal(size=(T, 3)), axis=0)
        starts = [k * (T - t) // max(M - 1, 1) for k in range(M)]
        Ys = [X[n:n + t] + 0.01 * rng.normal(size=(t, 3)) for n in starts]
        for metric in ("ccs", "sse", "cos"):
            for method in ("direct", "fft", "auto"):
                key = f"{T}-{metric}-{method}"
                out[key + "-sim"] = pfcs.similarity(X, Ys[0], metric=metric, method=method)
                for mode in ("fill", "gaps"):
                    seg = pfcs.segment(X, Ys, metric=metric, mode=mode, method=method)
                    out[f"{key}-{mode}-scores"] = np.asarray(seg.scores)
                    out[f"{key}-{mode}-labels"] = np.asarray(seg.labels)
                    for i, c in enumerate(seg.curves):
                        out[f"{key}-{mode}-curve{i}"] = np.asarray(c)
    np.savez(sys.argv[1], **out)
    """
)


def test_results_identical_across_thread_counts(tmp_path):
    results = {}
    for n in ("1", "2"):
        env = dict(os.environ, RAYON_NUM_THREADS=n)
        path = tmp_path / f"threads{n}.npz"
        proc = subprocess.run([sys.executable, "-c", THREAD_SCRIPT, str(path)], env=env,
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr
        with np.load(path) as f:
            results[n] = {k: f[k] for k in f.files}
    assert results["1"].keys() == results["2"].keys()
    differ = [k for k in results["1"]
              if results["1"][k].tobytes() != results["2"][k].tobytes()
              or results["1"][k].dtype != results["2"][k].dtype]
    assert not differ, f"differ between RAYON_NUM_THREADS=1 and 2: {differ[:10]}"
