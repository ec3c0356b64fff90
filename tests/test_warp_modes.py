"""metric="warp" with mode="subset" (each sub-task at most once; unused templates take no
samples), with a known order (``order=``), and with many sub-tasks (more than the exact
``2^C`` programme takes: Lagrangian relaxation). The engine's chains are checked against
the segment-level references of tests/reference.py (``ref_warp_cost`` with "subset",
``ref_warp_order_cost``), called on the engine directly (``_pfcs.warp``: no preprocessing
of the data between the reference and the engine); the plumbing of ``pfcs.segment``
(names, errors) and a synthetic 24-sub-task task through the public API."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pfcs
from pfcs import _pfcs
from reference import ref_align_cost, ref_warp_cost, ref_warp_order_cost
from test_warp import cases

SETTINGS = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _engine(X, templates, classes, occurrence, order=None, exact_classes=None, stride=1, max_advance=2):
    """The engine's segments as (class, template, start, stop, cost, confidence) rows, with
    the classic step pattern unless ``max_advance`` is given (None: the automatic one)."""
    return _engine_gap(X, templates, classes, occurrence, order, exact_classes, stride, max_advance)[0]


def _engine_gap(X, templates, classes, occurrence, order=None, exact_classes=None, stride=1, max_advance=2):
    """:func:`_engine`'s rows and the chain's gap to the optimum."""
    return _pfcs.warp(np.asarray(X, float), [np.asarray(y, float) for y in templates], list(classes), None,
                      occurrence, stride, order, exact_classes, max_advance=max_advance)


def _check_chain(rows, X, templates, classes, want, step):
    tol = 1e-9 * max(want, step**2) + 1e-12
    assert abs(sum(r[4] for r in rows) - want) <= tol
    # Each segment's cost is the reference's alignment of the best template of its class.
    again = sum(min(ref_align_cost(X[a:b], y) for y, c in zip(templates, classes) if c == cls)
                for cls, _, a, b, _, _ in rows)
    assert abs(again - want) <= tol
    assert rows[0][2] == 0 and rows[-1][3] == len(X)
    assert all(p[3] == q[2] for p, q in zip(rows, rows[1:]))
    assert all(r[3] > r[2] for r in rows)
    assert all(0.0 <= r[5] <= 1.0 for r in rows)


@SETTINGS
@given(cases())
def test_subset_chain_is_optimal_and_uses_each_class_at_most_once(case):
    X, templates, classes, step = case
    want = ref_warp_cost(X, templates, classes, "subset")
    if math.isinf(want):
        with pytest.raises(ValueError, match="too short"):
            _engine(X, templates, classes, "subset")
        return
    rows = _engine(X, templates, classes, "subset")
    _check_chain(rows, X, templates, classes, want, step)
    used = [r[0] for r in rows]
    assert len(set(used)) == len(used)
    # Never worse than "once" (a subset may be all classes), and "once" may be infeasible.
    once = ref_warp_cost(X, templates, classes, "once")
    assert want <= once + 1e-12


@SETTINGS
@given(cases(), st.sampled_from(["once", "subset"]))
def test_the_automatic_advance_is_the_optimal_chain_at_any_speed(case, occurrence):
    """The default (no max_advance): the exact 2^C chain with unbounded advances (the
    side-by-side layout of crates/pfcs-core/src/warp/chain/lanes.rs), against the
    reference's chain of alignments at any speed."""
    X, templates, classes, step = case
    want = ref_warp_cost(X, templates, classes, occurrence, max_advance=math.inf)
    if math.isinf(want):
        with pytest.raises(ValueError, match="too short"):
            _engine(X, templates, classes, occurrence, max_advance=None)
        return
    rows = _engine(X, templates, classes, occurrence, max_advance=None)
    tol = 1e-9 * max(want, step**2) + 1e-12
    assert abs(sum(r[4] for r in rows) - want) <= tol
    again = sum(min(ref_align_cost(X[a:b], y, math.inf) for y, c in zip(templates, classes) if c == cls)
                for cls, _, a, b, _, _ in rows)
    assert abs(again - want) <= tol
    assert len({r[0] for r in rows}) == len(rows)
    assert want <= ref_warp_cost(X, templates, classes, occurrence) + tol  # more moves, never dearer


@st.composite
def ordered_cases(draw):
    X, templates, classes, step = draw(cases())
    occurrence = draw(st.sampled_from(["once", "subset"]))
    n = max(classes) + 1
    order = draw(st.permutations(range(n)))
    if occurrence == "subset":
        order = order[: draw(st.integers(1, n))]
    return X, templates, classes, step, occurrence, list(order)


@SETTINGS
@given(ordered_cases())
def test_known_order_chain_is_optimal_and_follows_the_order(case):
    X, templates, classes, step, occurrence, order = case
    want = ref_warp_order_cost(X, templates, classes, order, occurrence)
    if math.isinf(want):
        with pytest.raises(ValueError, match="too short"):
            _engine(X, templates, classes, occurrence, order)
        return
    rows = _engine(X, templates, classes, occurrence, order)
    _check_chain(rows, X, templates, classes, want, step)
    used = [r[0] for r in rows]
    if occurrence == "once":
        assert used == order
    else:  # a subsequence of the order
        it = iter(order)
        assert all(any(o == c for o in it) for c in used), (used, order)
    # The order is a constraint: never better than the free optimum.
    assert want >= ref_warp_cost(X, templates, classes, occurrence) - 1e-9 * max(want, step**2) - 1e-12


@SETTINGS
@given(cases(), st.sampled_from(["once", "subset"]))
def test_relaxation_is_feasible_and_never_below_the_optimum(case, occurrence):
    # exact_classes=0 sends even these small problems to the relaxation used above 12 classes.
    X, templates, classes, step = case
    want = ref_warp_cost(X, templates, classes, occurrence)
    try:
        rows, gap = _engine_gap(X, templates, classes, occurrence, exact_classes=0)
    except ValueError as e:
        assert "too short" in str(e)
        # The relaxation only fails where its relaxed (repeat) chain or its repairs do not fit.
        return
    got = sum(r[4] for r in rows)
    tol = 1e-9 * max(want, step**2) + 1e-12
    assert got >= want - tol
    # the gap it reports is to a true lower bound: got (1 - gap) is never above the optimum,
    # and 0 only where the chain is optimal
    assert 0.0 <= gap <= 1.0
    assert got * (1.0 - gap) <= want + tol
    if gap == 0.0:
        assert got <= want + tol
    # the exact programme's chain has no gap
    assert _engine_gap(X, templates, classes, occurrence)[1] == 0.0
    used = [r[0] for r in rows]
    assert len(set(used)) == len(used)
    if occurrence == "once":
        assert sorted(used) == list(range(max(classes) + 1))
    assert rows[0][2] == 0 and rows[-1][3] == len(X)
    assert all(p[3] == q[2] for p, q in zip(rows, rows[1:]))


def _ramp(a, b, n):
    return np.linspace(a, b, n)[:, None] * np.ones((1, 2))


def test_unused_templates_take_no_samples():
    library = {"up": _ramp(0, 1, 30), "far": _ramp(5, 7, 30), "down": _ramp(1, 0, 30), "other": _ramp(-3, -4, 25)}
    X = np.r_[_ramp(0, 1, 41), _ramp(1, 0, 22)]
    for order in (None, ["far", "up", "other", "down"], ["up", "down"]):
        seg = pfcs.segment(X, library, metric="warp", mode="subset", order=order, stride=1, **RAW)
        assert [(s.name, s.start, s.stop) for s in seg.segments] == [("up", 0, 41), ("down", 41, 63)], order
        assert set(np.unique(seg.labels)) == {0, 2}
    # "once" must fit the unused ones in: every name appears.
    once = pfcs.segment(X, library, metric="warp", mode="once", stride=1, **RAW)
    assert sorted(s.name for s in once.segments) == sorted(library)


def test_order_is_followed_by_name():
    a, b, c = _ramp(0, 1, 30), _ramp(1, 0, 30), _ramp(0, 2, 30)
    X = np.r_[a, b, c]
    subs = {"a": a, "b": b, "c": c}
    free = pfcs.segment(X, subs, metric="warp", mode="once", **RAW)
    assert [s.name for s in free.segments] == ["a", "b", "c"]
    forced = pfcs.segment(X, subs, metric="warp", mode="once", order=["c", "a", "b"], **RAW)
    assert [s.name for s in forced.segments] == ["c", "a", "b"]
    assert sum(s.score for s in forced.segments) < sum(s.score for s in free.segments)
    # A sequence's sub-tasks are named "0", "1", ...; ints are taken for those names.
    seq = pfcs.segment(X, [a, b, c], metric="warp", mode="subset", order=["0", "2"], **RAW)
    assert [s.name for s in seq.segments] == ["0", "2"]
    tail = pfcs.segment(np.r_[b, c], [a, b, c], mode="subset", order=[1, 2], **RAW)
    assert [s.name for s in tail.segments] == ["1", "2"]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(mode="repeat", order=["a", "b"]), "order applies to mode='once' or mode='subset'"),
        (dict(mode="subset", order=["a", "x"]), "'x', which is not a sub-task; the sub-tasks are: a, b, c"),
        (dict(mode="subset", order=["a", "b", "a"]), "'a' appears twice"),
        (dict(mode="once", order=["a", "c"]), "must list all of them; missing: b"),
        (dict(mode="subset", order=[]), "empty"),
        (dict(mode="subset", order="abc"), "sequence of sub-task names"),
        (dict(mode="subset", order=[True]), "not a sub-task"),
        (dict(metric="cos", mode="gaps", order=["a"]), "order applies to metric='warp' only"),
    ],
)
def test_bad_order_is_a_clear_value_error(kwargs, match):
    a = _ramp(0, 1, 20)
    with pytest.raises(ValueError, match=match):
        pfcs.segment(np.r_[a, a, a], {"a": a, "b": a, "c": a}, **kwargs)


def test_core_refuses_a_bad_order_without_panicking():
    a = _ramp(0, 1, 10)
    X, ys = np.r_[a, a], [a, a]
    for occurrence, order, match in [
        ("repeat", [0, 1], "'repeat'"),
        ("once", [1], "missing: 0"),
        ("subset", [0, 0], "twice"),
        ("subset", [2], "does not exist"),
        ("subset", [], "empty"),
    ]:
        with pytest.raises(ValueError, match=match):
            _engine(X, ys, [0, 1], occurrence, order)
    with pytest.raises(OverflowError):
        _engine(X, ys, [0, 1], "subset", [-1])


def test_subset_is_a_warp_mode():
    assert "subset" in pfcs.WARP_MODES
    assert pfcs.segment(np.r_[_ramp(0, 1, 20)], {"a": _ramp(0, 1, 20)}, mode="subset").mode == "subset"
    with pytest.raises(ValueError, match="subset"):
        pfcs.segment(np.r_[_ramp(0, 1, 20)], {"a": _ramp(0, 1, 20)}, metric="cos", mode="subset")


# ------------------------------------------------------------- many sub-tasks, synthetic


def _smooth_path(rng, n):
    u = np.linspace(0, 1, n)[:, None]
    out = np.zeros((n, 3))
    for _ in range(3):
        f = rng.uniform(0.5, 2.0, size=(1, 3))
        phase = rng.uniform(0, 2 * np.pi, size=(1, 3))
        out += rng.uniform(0.1, 0.4, size=(1, 3)) * np.sin(2 * np.pi * f * u + phase)
    return out - out[0]


def _time_warp(rng, y, factor):
    """``y`` resampled to ``factor`` times its length, at a rate that varies along it."""
    m = max(2, int(round(len(y) * factor)))
    rate = np.interp(np.linspace(0, 5, m), np.arange(6), rng.uniform(0.6, 1.4, size=6))
    s = np.cumsum(rate)
    s = (s - s[0]) / (s[-1] - s[0]) * (len(y) - 1)
    return np.column_stack([np.interp(s, np.arange(len(y)), y[:, j]) for j in range(3)])


def synthetic(seed=0, n_used=24, n_unused=3, lens=(700, 1100), noise=0.01):
    """A task of ``n_used`` sub-tasks performed once each in random order (random smooth 3-D
    paths, each time-warped by 0.7-1.4x at a varying rate, with noise), and a library of
    their templates plus ``n_unused`` that the task does not use. Returns the demonstration,
    the library (name -> template), the order performed (names) and per sample the true name
    index."""
    rng = np.random.default_rng(seed)
    n = n_used + n_unused
    order = [int(c) for c in rng.permutation(n)[:n_used]]
    shapes = [_smooth_path(rng, int(rng.integers(lens[0], lens[1] + 1))) for _ in range(n)]
    templates = [None] * n
    parts, truth, pos = [], [], np.zeros(3)
    for c in order:
        templates[c] = shapes[c] + pos  # each sub-task recorded where the task performs it
        parts.append(_time_warp(rng, templates[c], rng.uniform(0.7, 1.4)))
        truth.append(np.full(len(parts[-1]), c))
        pos = templates[c][-1]
    for c in range(n):
        if templates[c] is None:
            templates[c] = shapes[c] + rng.uniform(-1, 1, 3)
    X = np.concatenate(parts)
    X = X + rng.normal(0, noise, X.shape)
    names = [f"s{c:02d}" for c in range(n)]
    return X, dict(zip(names, templates)), [names[c] for c in order], np.concatenate(truth)


# The engine's own input, whatever preprocessing segment() may add by default.
RAW = {"features": "raw"} if "features" in pfcs.segment.__code__.co_varnames else {}


def test_24_subtasks_with_3_unused_templates_unknown_and_known_order():
    X, library, order, truth = synthetic()
    assert 20_000 <= len(X) <= 30_000
    t0 = time.perf_counter()
    free = pfcs.segment(X, library, metric="warp", mode="subset")
    t_free = time.perf_counter() - t0
    assert np.mean(free.labels == truth) >= 0.98
    assert [s.name for s in free.segments] == order  # the unused three take no samples
    assert free.unused == tuple(n for n in library if n not in order)
    assert free.to_dict()["unused"] == list(free.unused)
    known = pfcs.segment(X, library, metric="warp", mode="subset", order=order)
    assert np.mean(known.labels == truth) >= 0.98
    # "once" with only the 24 used sub-tasks, order unknown (the relaxation) and known.
    used = {n: library[n] for n in order}
    names = list(used)
    truth_used = np.asarray([names.index(list(library)[c]) for c in truth])
    once = pfcs.segment(X, used, metric="warp", mode="once")
    assert np.mean(once.labels == truth_used) >= 0.98
    assert t_free < 5.0


def test_50_subtasks_are_accepted_and_run():
    X, library, order, truth = synthetic(seed=3, n_used=42, n_unused=8, lens=(100, 180))
    assert len(library) == 50
    for mode, kw in [("subset", {}), ("subset", {"order": order})]:
        seg = pfcs.segment(X, library, metric="warp", mode=mode, **kw)
        assert np.mean(seg.labels == truth) >= 0.95, (mode, kw)
    used = {n: library[n] for n in order}
    for kw in ({}, {"order": order}):
        seg = pfcs.segment(X, used, metric="warp", mode="once", **kw)
        assert sorted(s.name for s in seg.segments) == sorted(used)


def test_relaxation_meets_the_exact_programme_on_structured_chains():
    # C = 8 and 10: pieces of smooth paths, time-warped, with noise, and two unused templates:
    # the relaxation (forced by exact_classes=0) must find the exact optimum.
    for seed, n in [(0, 8), (1, 10)]:
        X, library, order, truth = synthetic(seed=seed, n_used=n - 2, n_unused=2, lens=(40, 80), noise=0.01)
        ys = list(library.values())
        cls = list(range(len(ys)))
        for occurrence in ("subset",):
            exact = sum(r[4] for r in _engine(X, ys, cls, occurrence, stride=1))
            approx = sum(r[4] for r in _engine(X, ys, cls, occurrence, stride=1, exact_classes=0))
            assert approx == pytest.approx(exact, rel=1e-9)


# --- max_advance: how much faster than a template the demonstration may be ---------------


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.sampled_from([1, 2, 3, 5, math.inf]))
def test_max_advance_segment_costs_are_the_references_alignments(seed, advance):
    """Each segment's cost is the reference DTW with that step pattern (tests/reference.py),
    and the segments tile the demonstration (at 2, the classic pattern; math.inf, what the
    default runs where the chain is exact)."""
    rng = np.random.default_rng(seed)
    templates = [np.cumsum(rng.normal(size=(int(rng.integers(4, 12)), 2)), axis=0) for _ in range(3)]
    # each template performed up to three times as fast (every 1st, 2nd or 3rd sample)
    X = np.concatenate([y[:: int(rng.integers(1, 4))] for y in templates])
    X = X + rng.normal(0, 0.05, X.shape)
    core = 2**63 - 1 if advance == math.inf else advance
    try:
        rows, _ = _pfcs.warp(X, templates, [0, 1, 2], None, "repeat", 1, None, None, max_advance=core)
    except ValueError as e:
        assert "too short" in str(e)
        return
    assert rows[0][2] == 0 and rows[-1][3] == len(X)
    assert all(a[3] == b[2] for a, b in zip(rows, rows[1:]))
    for cls, tpl, a, b, cost, _ in rows:
        want = ref_align_cost(X[a:b], templates[tpl], advance)
        assert abs(cost - want) <= 1e-9 * max(want, 1.0)
        # no template warps onto the segment more cheaply (repeat: each its own class)
        assert cost <= min(ref_align_cost(X[a:b], y, advance) for y in templates) * (1 + 1e-9) + 1e-12


def test_max_advance_finds_sub_tasks_whose_templates_idle_longer():
    """Templates that idle 60 samples before their 30-sample motion, performed with 10: each
    occurrence is under half its template's length, which the classic step pattern (the
    demonstration at most twice as fast) cannot shrink; max_advance=3 or more, math.inf and
    the default (None: unbounded here, where the chain is exact) find every sub-task."""
    t = np.linspace(0, 1, 30)[:, None]
    moves = {"right": np.c_[t, 0 * t], "up": np.c_[0 * t, t], "back": np.c_[-t, -t]}
    subs = {n: np.r_[np.zeros((60, 2)), m] for n, m in moves.items()}
    parts, at = [], np.zeros(2)
    for m in moves.values():
        parts += [np.tile(at, (10, 1)), m + at]
        at = at + m[-1]
    demo = np.concatenate(parts)
    truth = np.repeat([0, 1, 2], 40)
    classic = pfcs.segment(demo, subs, max_advance=2)
    assert len(classic.segments) == 2  # one sub-task left out (which: the exact chain's choice)
    for advance in (4, 7, math.inf, None):
        seg = pfcs.segment(demo, subs, max_advance=advance)
        assert [s.name for s in seg.segments] == ["right", "up", "back"], advance
        assert np.mean(seg.labels == truth) >= 0.95, advance
        np.testing.assert_array_equal(pfcs.labels(demo, subs, max_advance=advance), seg.labels)
    with pytest.raises(ValueError, match="too short"):
        pfcs.segment(demo, subs, mode="once", order="exact", max_advance=2)
    # the default is unbounded advances where the chain is exact (a given order too)
    for kw in ({}, {"order": ["right", "up", "back"]}, {"mode": "once"}):
        np.testing.assert_array_equal(pfcs.segment(demo, subs, **kw).labels,
                                      pfcs.segment(demo, subs, max_advance=math.inf, **kw).labels)


@pytest.mark.parametrize("bad", [0, -1, 2.5, True, "inf", float("nan")])
def test_max_advance_must_be_a_positive_integer_or_inf(bad):
    t = np.linspace(0, 1, 40)
    with pytest.raises(ValueError, match="max_advance must be a positive integer or math.inf"):
        pfcs.segment(np.c_[t, t], [np.c_[t, t]], max_advance=bad)


def test_max_advance_is_refused_by_the_papers_metrics():
    t = np.linspace(0, 1, 40)
    for f in (pfcs.segment, pfcs.labels):
        with pytest.raises(ValueError, match="max_advance applies to metric='warp' only"):
            f(np.c_[t, t], [np.c_[t, t][:10]], metric="cos", max_advance=3)


def test_max_advance_reaches_the_relaxation():
    """Above 12 sub-tasks with the order unknown the relaxation runs at the advance asked
    for (2 by default): 13 sub-tasks performed three times as fast are found, in their
    order, with max_advance=5 and not with the default or 2."""
    rng = np.random.default_rng(0)
    subs = {f"s{i}": np.cumsum(rng.normal(size=(60, 2)), 0) for i in range(13)}
    order = list(subs)
    rng.shuffle(order)
    parts, at = [], np.zeros(2)
    for k in order:
        p = subs[k][::3] - subs[k][0] + at
        parts.append(p)
        at = p[-1]
    X = np.concatenate(parts)
    names = {a: [s.name for s in pfcs.segment(X, subs, max_advance=a).segments] for a in (2, 5, None)}
    assert names[5] == order
    assert names[2] != order and names[None] == names[2]


def _noisy_library_task(seed):
    """14 random sub-tasks, 12 of them performed in a random order with heavy noise."""
    rng = np.random.default_rng(seed)
    subs = {f"s{i}": np.cumsum(rng.normal(size=(60 + 5 * i, 2)), 0) for i in range(14)}
    order = list(subs)
    rng.shuffle(order)
    order = order[:12]
    parts, at = [], np.zeros(2)
    for k in order:
        p = subs[k] - subs[k][0] + at + rng.normal(0, 1.0, subs[k].shape)
        parts.append(p)
        at = p[-1]
    return np.concatenate(parts), subs, order


def test_the_gap_bounds_every_chain_through_the_public_call():
    """Segmentation.gap above 12 sub-tasks: the found cost times 1 - gap is a lower bound,
    so no chain (here the one in the order performed) costs less; 0 where exact; nan for the
    paper's metrics; in to_dict."""
    cost = lambda seg: -sum(s.score for s in seg.segments)  # noqa: E731
    opened = 0
    for seed in range(30):
        X, subs, order = _noisy_library_task(seed)
        seg = pfcs.segment(X, subs)
        assert 0.0 <= seg.gap <= 1.0
        given = pfcs.segment(X, subs, order=order)
        assert given.gap == 0.0
        tol = 1e-9 * cost(given)
        assert cost(seg) * (1.0 - seg.gap) <= cost(given) + tol
        if seg.gap == 0.0:
            assert cost(seg) <= cost(given) + tol  # no gap: the optimum, never dearer
        opened += seg.gap > 0
        assert seg.to_dict()["gap"] == seg.gap
    assert opened  # the bound's property is exercised where it is not met
    few = {k: subs[k] for k in list(subs)[:5]}
    assert pfcs.segment(X, few).gap == 0.0
    paper = pfcs.segment(X, few, metric="cos", mode="gaps")
    assert math.isnan(paper.gap) and paper.to_dict()["gap"] is None


def test_the_cli_says_when_the_chain_may_not_be_the_optimum():
    import dataclasses

    from pfcs.cli import _gap_note

    X, subs, _ = _noisy_library_task(0)
    seg = pfcs.segment(X, subs)
    assert _gap_note(dataclasses.replace(seg, gap=0.0)) is None
    assert _gap_note(dataclasses.replace(seg, gap=math.nan)) is None
    note = _gap_note(dataclasses.replace(seg, gap=0.05))
    assert "5% above the optimum" in note and "--order" in note
