"""Property-based fuzzing of the Python API (issue 5): only the documented exceptions occur.

``pfcs.segment`` and ``pfcs.similarity`` get arbitrary shapes (0..3 dimensions, sizes from
0), dtypes (float16/32/64, signed and unsigned integers, bool, complex, object, str),
values (NaN, +-inf, huge, subnormal, -0.0), options (valid, invalid and non-string metric,
mode and method) and sub-task containers (list, tuple, dict, ndarray, None). The only
exceptions allowed are ValueError, TypeError and MemoryError, each with a message; anything
else -- SystemError, a Rust panic (``pyo3_runtime.PanicException`` derives from
BaseException), a segfault (which kills the run) -- fails. A returned result must be
well-formed.

The warp's modes (``once``, ``repeat``, ``subset``, a known order valid or not, ``"exact"``,
strides and features) and channel mappings (missing, extra and mismatched channels, NaN or
inf in one channel, a constant channel, 1-D, empty and object channels, ``Demonstration``
objects) have their own fuzzers (issue 17), which also check that ``pfcs.labels`` agrees.

The example budget is ``PFCS_FUZZ_EXAMPLES`` (default 300, well under a minute):

    PFCS_FUZZ_EXAMPLES=20000 python -m pytest tests/test_fuzz.py -q
"""

from __future__ import annotations

import os

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import pfcs  # noqa: E402

EXAMPLES = int(os.environ.get("PFCS_FUZZ_EXAMPLES", "300"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=list(HealthCheck),
    print_blob=True,
)
ALLOWED = (ValueError, TypeError, MemoryError)
# Hypothesis favours the bounds of integers(); these draw True with the stated chance.
RARE = st.sampled_from([False] * 9 + [True])  # 10 %
OFTEN = st.sampled_from([True] * 3 + [False])  # 75 %

SPECIAL = [np.nan, np.inf, -np.inf, 1e200, -1e200, 1.7e308, -1.7e308, 5e-324, -5e-324, 1e-310, 2.2e-308, -0.0, 0.0]
DTYPES = [
    "float64", "float32", "float16", ">f8", "int8", "int16", "int32", "int64", "uint8", "uint16",
    "uint32", "uint64", "bool", "complex128", "complex64", "object", "str", "bytes",
]  # fmt: skip

finite = st.one_of(st.floats(-10, 10, allow_nan=False), st.integers(-3, 3).map(float))
values = st.one_of(
    st.floats(-10, 10, allow_nan=False),
    st.integers(-3, 3).map(float),  # small integers: exact ties
    st.sampled_from(SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True),
)


def cast(a: np.ndarray, dtype: str) -> np.ndarray:
    with np.errstate(all="ignore"):
        if dtype in ("str", "bytes", "object"):
            return a.astype(dtype)
        if np.dtype(dtype).kind in "iub":
            return np.nan_to_num(a, nan=0.0, posinf=0.0, neginf=0.0).clip(-1e6, 1e6).astype(dtype)
        if np.dtype(dtype).kind == "c":
            return a.astype(dtype) + 1j * (a.astype(dtype) != 0)
        return a.astype(dtype)


@st.composite
def arrays(draw, d=None, max_rows=12):
    """An array of 0..3 dimensions; with ``d`` given, mostly a (t, d) float array."""
    rows = draw(st.integers(0, max_rows)) if draw(RARE) else draw(st.integers(2, max_rows))
    if d is not None and not draw(RARE):
        shape = (rows, d) if d >= 0 else (rows,)
    else:
        ndim = draw(st.integers(0, 3))
        shape = tuple(rows if i == 0 else draw(st.integers(0, 4)) for i in range(ndim))
    n = int(np.prod(shape))
    elements = finite if draw(OFTEN) else values
    flat = np.array(draw(st.lists(elements, min_size=n, max_size=n)), dtype=float)
    a = flat.reshape(shape)
    if draw(OFTEN):
        return a  # plain float64
    dtype = draw(st.sampled_from(DTYPES))
    a = cast(a, dtype)
    layout = draw(st.sampled_from(["c", "f", "reversed", "readonly", "list"]))
    if layout == "f":
        a = np.asfortranarray(a)
    elif layout == "reversed" and a.ndim >= 1:
        a = a[::-1]
    elif layout == "readonly":
        a = np.array(a)
        a.setflags(write=False)
    elif layout == "list":
        return a.tolist()
    return a


@st.composite
def problems(draw):
    d = draw(st.sampled_from([1, 2, 3, -1, 0]) if draw(RARE) else st.sampled_from([2, 1, 3, -1]))  # -1: 1-D
    demo = draw(arrays(d=d, max_rows=16))
    n = 0 if draw(RARE) else draw(st.integers(1, 4))
    subs = []
    for _ in range(n):
        if draw(OFTEN) and isinstance(demo, np.ndarray) and demo.ndim >= 1 and len(demo) > 0:
            lo = draw(st.integers(0, len(demo) - 1))
            hi = draw(st.integers(lo, len(demo))) if draw(RARE) else draw(st.integers(min(lo + 2, len(demo)), len(demo)))
            subs.append(demo[lo:hi])  # a piece of the demo: valid more often
        else:
            subs.append(draw(arrays(d=None if draw(RARE) else d, max_rows=18)))
    container = draw(st.sampled_from(["list", "tuple", "dict"]) if not draw(RARE) else st.sampled_from(["ndarray", "None", "single"]))
    if container == "tuple":
        subtasks = tuple(subs)
    elif container == "dict":
        keys = draw(st.lists(st.one_of(st.text(max_size=3), st.integers(0, 3)), min_size=n, max_size=n))
        subtasks = dict(zip(keys, subs))  # duplicate keys collapse; str() may collide
    elif container == "ndarray":
        subtasks = np.asarray(subs[0]) if subs else np.zeros((0, 1))
    elif container == "None":
        subtasks = None
    elif container == "single":
        subtasks = subs[0] if subs else []
    else:
        subtasks = subs
    option = st.one_of(
        st.sampled_from(["cos", "sse", "ccs", "COS", "warp", "fill", "gaps", "Gaps", "once", "repeat", "auto", "direct", "fft", "FFT"]),
        st.text(max_size=5),
        st.sampled_from([None, 0, 1.5, True, b"cos", ["cos"], ("sse",)]),
    )
    opts = {}
    for name, valid in (("metric", pfcs.ALL_METRICS), ("mode", pfcs.MODES + pfcs.WARP_MODES), ("method", pfcs.METHODS)):
        if not draw(RARE):
            opts[name] = draw(st.sampled_from(valid)) if draw(OFTEN) else draw(option)
    return demo, subtasks, opts


def call(f, *args, **kwargs):
    """Run ``f``; return its result, or None after an allowed exception; fail on any other."""
    try:
        return f(*args, **kwargs)
    except ALLOWED as e:
        assert str(e), f"{type(e).__name__} without a message"
        return None
    except BaseException as e:  # SystemError, PanicException (a BaseException), ...
        if isinstance(e, KeyboardInterrupt):
            raise
        pytest.fail(f"undocumented {type(e).__module__}.{type(e).__name__}: {e!r}")


def check_segmentation(s, demo, subtasks):
    x = np.asarray(demo, dtype=float)
    t = len(x)
    ys = list(subtasks.values()) if isinstance(subtasks, dict) else list(subtasks)
    m = len(ys)
    assert isinstance(s, pfcs.Segmentation)
    assert s.labels.dtype == np.int64 and s.labels.shape == (t,)
    assert ((s.labels >= -1) & (s.labels < m)).all()
    if s.metric == "warp":  # every sample explained, no curves, a confidence per segment
        assert (s.labels >= 0).all() and s.curves == ()
        assert len(s.confidence) == len(s.segments) and all(0 <= c <= 1 for c in s.confidence)
        pos = 0
        for seg in s.segments:
            assert seg.start == pos and seg.stop > seg.start and (s.labels[seg.start:seg.stop] == seg.label).all()
            pos = seg.stop
        assert pos == t
        if s.mode == "once":
            assert sorted(g.label for g in s.segments) == list(range(m))
        if s.mode == "subset":
            labels = [g.label for g in s.segments]
            assert len(set(labels)) == len(labels)
        return
    if s.mode == "fill":
        assert (s.labels >= 0).all()
    assert s.scores.dtype == np.float64 and s.scores.shape == (t, m)
    assert np.isfinite(s.scores).all()
    assert len(s.curves) == m and len(s.names) == m
    for c, y in zip(s.curves, ys):
        assert c.shape == (t - len(np.asarray(y)) + 1,) and np.isfinite(c).all()
    # segments tile 0..T with the labels
    pos = 0
    for seg in s.segments:
        assert seg.start == pos and seg.stop > seg.start
        assert (s.labels[seg.start:seg.stop] == seg.label).all()
        pos = seg.stop
    assert pos == t
    for a, b in zip(s.segments, s.segments[1:]):
        assert a.label != b.label
    if s.mode == "gaps":  # each sub-task at most once, at most t_i samples
        for i, y in enumerate(ys):
            runs = [g for g in s.segments if g.label == i]
            assert len(runs) <= 1 and all(g.stop - g.start <= len(np.asarray(y)) for g in runs)


@FUZZ
@given(problems())
def test_segment_raises_only_documented_errors(problem):
    demo, subtasks, opts = problem
    s = call(pfcs.segment, demo, subtasks, **opts)
    if s is not None:
        check_segmentation(s, demo, subtasks)


@FUZZ
@given(arrays(d=None, max_rows=16), arrays(d=None, max_rows=16), st.sampled_from([*pfcs.METRICS, "x", None]), st.sampled_from([*pfcs.METHODS, 7]))
def test_similarity_raises_only_documented_errors(demo, template, metric, method):
    c = call(pfcs.similarity, demo, template, metric=metric, method=method)
    if c is not None:
        t, ty = len(np.asarray(demo)), len(np.asarray(template))
        assert c.dtype == np.float64 and c.shape == (t - ty + 1,) and np.isfinite(c).all()


# ----------------------------------------------------------------------------- the warp's modes
# Issue 17: every warp mode (once, repeat, subset, a known order, "exact"), stride and
# features choice, valid or not, on arbitrary values: valid labels or a documented error.

STRIDES = st.sampled_from([None, None, 1, 2, 3, 7, 0, -1, True, 2.5, "2"])
FEATURES = st.sampled_from([None, None, "auto", "raw", "RAW", "velocity", 3])


@st.composite
def warp_problems(draw):
    d = draw(st.sampled_from([1, 2, 3]))
    t = draw(st.integers(1, 40))
    elements = finite if draw(OFTEN) else values
    demo = np.array(draw(st.lists(elements, min_size=t * d, max_size=t * d)), dtype=float).reshape(t, d)
    n = draw(st.integers(1, 4))
    names = [f"s{i}" for i in range(n)]
    subs = {}
    for name in names:
        k = draw(st.integers(1, 3)) if draw(RARE) else 1
        demos = []
        for _ in range(k):
            if draw(OFTEN) and t >= 2:
                lo = draw(st.integers(0, t - 1))
                hi = draw(st.integers(lo + 1, t))
                with np.errstate(over="ignore"):
                    demos.append(demo[lo:hi] * draw(st.sampled_from([1.0, 1.0, -1.0, 0.5, 1e-300, 1e300])))
            else:
                demos.append(draw(arrays(d=d, max_rows=12)))
        subs[name] = demos if k > 1 else demos[0]
    kw = {"metric": "warp"}
    if draw(OFTEN):
        kw["mode"] = draw(st.sampled_from(list(pfcs.WARP_MODES) + ["fill", "twice"]))
    if draw(RARE):
        kw["stride"] = draw(STRIDES)
    if draw(RARE):
        kw["features"] = draw(FEATURES)
    if draw(st.booleans()):
        kind = draw(st.sampled_from(["perm", "perm", "part", "exact", "dup", "unknown", "empty", "str"]))
        perm = draw(st.permutations(names))
        kw["order"] = {
            "perm": perm,
            "part": perm[: draw(st.integers(1, n))],
            "exact": "exact",
            "dup": perm + perm[:1],
            "unknown": perm + ["nope"],
            "empty": [],
            "str": "s0",
        }[kind]
    return demo, subs, kw


def check_warp(s, demo, subs, kw):
    t = len(demo)
    names = list(subs)
    assert s.metric == "warp" and s.labels.shape == (t,) and s.labels.dtype == np.int64
    assert ((s.labels >= 0) & (s.labels < len(names))).all()
    pos = 0
    for g in s.segments:
        assert g.start == pos and g.stop > g.start and (s.labels[g.start:g.stop] == g.label).all()
        assert g.name == names[g.label] and np.isfinite(g.score) and g.score <= 0
        pos = g.stop
    assert pos == t
    assert len(s.confidence) == len(s.segments) and all(0 <= c <= 1 for c in s.confidence)
    used = [g.label for g in s.segments]
    if s.mode in ("once", "subset"):
        assert len(set(used)) == len(used)
    if s.mode == "once":
        assert sorted(used) == list(range(len(names)))
    order = kw.get("order")
    if isinstance(order, list):
        it = iter(names.index(o) for o in order)
        assert all(any(u == o for o in it) for u in used), (used, order)  # a subsequence of it


@FUZZ
@given(warp_problems())
def test_warp_modes_raise_only_documented_errors(problem):
    demo, subs, kw = problem
    s = call(pfcs.segment, demo, subs, **kw)
    hypothesis.event("segmented" if s is not None else "refused")
    if s is not None:
        check_warp(s, demo, subs, kw)
        z = call(pfcs.labels, demo, subs, **kw)
        assert z is not None and np.array_equal(z, s.labels)


# ----------------------------------------------------------------------------- channel mappings
# Missing and extra channels, mismatched columns, NaN in one channel, a constant channel,
# 1-D and empty channels, Demonstration objects, lists of demonstrations.


@st.composite
def channel_problems(draw):
    t = draw(st.integers(2, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    base = {"pos": np.cumsum(rng.standard_normal((t, 3)), axis=0), "grip": rng.uniform(-1, 1, (t, 1))}
    if draw(RARE):
        base["joints"] = rng.standard_normal((t, 2))

    def damaged(ch):
        ch = {k: v.copy() for k, v in ch.items()}
        what = draw(st.sampled_from(["none"] * 30 + ["missing", "extra", "columns", "nan", "inf", "constant",
                                                      "flat1d", "empty", "object", "rows"]))
        key = draw(st.sampled_from(sorted(ch)))
        if what == "missing" and len(ch) > 1:
            del ch[key]
        elif what == "extra":
            ch["other"] = np.zeros((len(ch[key]), 1))
        elif what == "columns":
            ch[key] = np.c_[ch[key], ch[key][:, :1]]
        elif what == "nan":
            ch[key][draw(st.integers(0, len(ch[key]) - 1)), 0] = np.nan
        elif what == "inf":
            ch[key][0, 0] = -np.inf
        elif what == "constant":
            ch[key][:] = draw(st.sampled_from([0.0, 1.0, -3.5, 1e-300]))
        elif what == "flat1d":
            ch[key] = ch[key][:, 0]
        elif what == "empty":
            ch[key] = ch[key][:0]
        elif what == "object":
            ch[key] = ch[key].astype(object)
        elif what == "rows" and len(ch) > 1:
            ch[key] = ch[key][:-1]
        return ch

    demo = damaged(base)
    subs = {}
    for i in range(draw(st.integers(1, 4))):
        k = draw(st.integers(1, 2))
        pieces = []
        for _ in range(k):
            lo = draw(st.integers(0, t - 2))
            hi = draw(st.integers(lo + 2, t))
            pieces.append(damaged({c: v[lo:hi] for c, v in base.items()}))
        subs[f"s{i}"] = pieces if k > 1 else pieces[0]
    if draw(RARE):
        from pfcs.channels import Demonstration

        try:
            demo = Demonstration(demo)
        except (ValueError, TypeError):
            pass
    kw = {}
    if draw(st.booleans()):
        kw["metric"] = draw(st.sampled_from(pfcs.ALL_METRICS))
        if draw(st.booleans()):
            kw["mode"] = draw(st.sampled_from(pfcs.WARP_MODES if kw["metric"] == "warp" else pfcs.MODES))
    return demo, subs, kw


@FUZZ
@given(channel_problems())
def test_channel_mappings_raise_only_documented_errors(problem):
    demo, subs, kw = problem
    s = call(pfcs.segment, demo, subs, **kw)
    hypothesis.event("segmented" if s is not None else "refused")
    if s is None:
        return
    t = len(next(iter(demo.values()))) if isinstance(demo, dict) else demo.n_samples
    assert s.labels.shape == (t,) and s.labels.dtype == np.int64
    assert ((s.labels >= -1) & (s.labels < len(subs))).all()
    if s.metric == "warp":
        assert (s.labels >= 0).all() and all(0 <= c <= 1 for c in s.confidence)
    z = call(pfcs.labels, demo, subs, **kw)
    assert z is not None and np.array_equal(z, s.labels)
