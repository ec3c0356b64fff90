"""Robustness (issue 5): every bad input answered clearly, numerics that hold, thread safety.

One table per surface, one row per bad-input case:

* ``API_CASES`` -- ``pfcs.segment`` / ``pfcs.similarity``: shapes, values, types, memory
  layout, options, size;
* ``IO_CASES`` -- ``pfcs.io.load`` on broken files;
* ``CLI_CASES`` -- ``pfcs segment`` (``pfcs.cli.main``) on broken files and options.

A row is ``(class, input, expected, words)``: ``expected`` is an exception type, whose
message must contain every one of ``words`` (what is wrong and how to fix it; compared
case-insensitively), or ``"ok"`` with ``check``, a property of the result. Rows for known
bugs carry ``bug=...`` and run as ``xfail(strict=True)``, so they flip when fixed.

The numerics (COS on constant stretches, tie order, bit-identical results across runs and
RAYON_NUM_THREADS) and concurrency tests follow the tables.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import textwrap
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import pytest

import pfcs
from pfcs import cli
from pfcs import io as pio


def walk(t, d, seed=0):
    return np.cumsum(np.random.default_rng(seed).standard_normal((t, d)), axis=0)


X = walk(300, 3)
SUBS = {"a": X[20:80].copy(), "b": X[150:230].copy(), "c": X[240:290].copy()}
# An exact copy of each sub-task is in X: SSE finds them exactly (a well-separated case).
EXACT = [("a", 20, 80), ("b", 150, 230), ("c", 240, 290)]


# ----------------------------------------------------------------------------- helpers
def same(a: pfcs.Segmentation, b: pfcs.Segmentation) -> bool:
    """Bit-identical labels, scores and curves."""
    return (
        np.array_equal(a.labels, b.labels)
        and np.array_equal(a.scores, b.scores)
        and len(a.curves) == len(b.curves)
        and all(np.array_equal(p, q) for p, q in zip(a.curves, b.curves))
    )


def seg(demo=X, subs=SUBS, **kw):
    kw.setdefault("metric", "cos")  # the table is about the paper's correlation engine
    return pfcs.segment(demo, subs, **kw)


def warp(demo=X, subs=SUBS, **kw):
    return pfcs.segment(demo, subs, metric="warp", **kw)


def equals(reference: Callable[[], Any]) -> Callable[[Any], bool]:
    """Check: the result is bit-identical to the one of ``reference()``."""

    def check(result):
        want = reference()
        if isinstance(result, pfcs.Segmentation):
            return same(result, want)
        return np.array_equal(result, want)

    return check


def close_to(reference: Callable[[], Any], rtol: float, atol_scale: float = 0.0) -> Callable[[Any], bool]:
    """Check: scores/curves equal ``reference()``'s to ``rtol`` (+ ``atol_scale`` x max |ref|)."""

    def check(result):
        want = reference()
        pairs = (
            [(result.scores, want.scores), *zip(result.curves, want.curves)]
            if isinstance(result, pfcs.Segmentation)
            else [(result, want)]
        )
        for got, ref in pairs:
            np.testing.assert_allclose(got, ref, rtol=rtol, atol=atol_scale * np.abs(ref).max())
        return True

    return check


def finds_exact_copies(s: pfcs.Segmentation) -> bool:
    return [(x.name, x.start, x.stop) for x in s.segments if x.label >= 0] == EXACT


def well_formed(s: pfcs.Segmentation, t: int, m: int) -> bool:
    return (
        s.labels.shape == (t,)
        and s.scores.shape == (t, m)
        and np.isfinite(s.scores).all()
        and s.labels.min() >= -1
        and s.labels.max() < m
    )


def read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def with_value(a: np.ndarray, row: int, col: int, value: float) -> np.ndarray:
    a = np.array(a, dtype=float)
    a[row, col] = value
    return a


pd = None
try:  # pandas is optional for the package; the DataFrame rows need it
    import pandas as pd  # type: ignore[no-redef]
except ImportError:  # pragma: no cover
    pass


def needs_pandas(f):
    def call():
        if pd is None:
            pytest.skip("pandas not installed (pip install pandas)")
        return f()

    return call


@dataclass
class Case:
    cls: str  # the bad-input class of issue 5
    id: str
    call: Callable[[], Any]
    expect: Union[type, str]  # an exception type, or "ok"
    words: Sequence[str] = ()
    check: Optional[Callable[[Any], bool]] = None
    bug: Optional[str] = None  # known bug: xfail(strict=True, reason=bug)


def params(cases):
    out = []
    for c in cases:
        marks = [pytest.mark.xfail(strict=True, reason=c.bug)] if c.bug else []
        out.append(pytest.param(c, id=f"{c.cls}:{c.id}", marks=marks))
    return out


def assert_outcome(case: Case, run: Callable[[], Any]):
    if case.expect == "ok":
        result = run()
        assert case.check is not None, "an 'ok' row needs a check"
        assert case.check(result), f"check failed on {result!r}"
        return
    with pytest.raises(BaseException) as info:
        run()
    assert type(info.value) is case.expect or isinstance(info.value, case.expect), (
        f"expected {case.expect.__name__}, got {type(info.value).__name__}: {info.value}"
    )
    msg = str(info.value).lower()
    for w in case.words:
        assert w.lower() in msg, f"{w!r} not in {str(info.value)!r}"


# ----------------------------------------------------------------------------- the API table
ONE = X[:1]
FLAT = np.zeros((10, 2))
SUBNORMAL = np.ldexp(X, -1060)  # |x| ~ 1e-319: subnormal, fewer significant bits
HUGE_COS = np.array([1.5e308, -1.5e308, 1.5e308, 0.0, 1.0, 2.0])  # finite, differences overflow
CCS_152 = X / np.abs(X).max() * 1e152  # finite products; the direct sum is finite

API_CASES = [
    # --- shapes
    Case("shape", "0-D demo", lambda: seg(5.0), ValueError, ["the demonstration", "1-D", "2-D", "shape ()"]),
    Case("shape", "0-D numpy scalar sub-task", lambda: seg(X, [np.float64(3.0)]), ValueError, ["sub-task 0", "shape ()", "(T, d)"]),
    Case("shape", "3-D demo", lambda: seg(np.zeros((2, 3, 4))), ValueError, ["the demonstration", "1-D", "2-D", "(2, 3, 4)", "samples as rows"]),
    Case("shape", "3-D sub-task", lambda: seg(X, {"cup": np.zeros((2, 5, 3))}), ValueError, ["'cup'", "(2, 5, 3)", "2-D"]),
    Case("shape", "empty demo (0, d)", lambda: seg(np.zeros((0, 3))), ValueError, ["empty", "0 samples", "T >= 1"]),
    Case("shape", "empty demo []", lambda: seg([]), ValueError, ["empty", "T >= 1"]),
    Case("shape", "empty sub-task list", lambda: seg(X, []), ValueError, ["no sub-tasks", "at least one"]),
    Case("shape", "empty sub-task dict", lambda: seg(X, {}), ValueError, ["no sub-tasks", "at least one"]),
    Case("shape", "empty sub-task tuple", lambda: seg(X, ()), ValueError, ["no sub-tasks", "at least one"]),
    Case("shape", "sub-task with 0 samples (sse)", lambda: seg(X, {"none": X[:0]}, metric="sse"), ValueError, ["'none'", "0 sample", "at least 1", "longer sub-task"]),
    Case("shape", "sub-task with 0 samples (cos)", lambda: seg(X, {"none": X[:0]}), ValueError, ["'none'", "0 sample", "at least 2"]),
    Case("shape", "sub-task with 1 sample (cos needs 2)", lambda: seg(X, {"one": ONE}), ValueError, ["'one'", "1 sample", "'cos'", "at least 2", "another metric"]),
    Case("shape", "similarity: template with 1 sample (cos)", lambda: pfcs.similarity(X, ONE), ValueError, ["1 sample", "at least 2", "cos"]),
    Case("shape", "sub-task with 1 sample (sse) is fine", lambda: seg(X, {"one": ONE}, metric="sse"), "ok",
         check=lambda s: well_formed(s, 300, 1) and s.curves[0].shape == (300,)),
    Case("shape", "sub-task with 1 sample (ccs) is fine", lambda: pfcs.similarity(X, ONE, metric="ccs"), "ok",
         check=lambda c: np.allclose(c, X @ ONE[0], rtol=1e-12, atol=1e-12)),
    Case("shape", "sub-task longer than the demo", lambda: seg(X, {"long": walk(301, 3)}), ValueError, ["'long'", "301", "300", "not be longer"]),
    Case("shape", "sub-task as long as the demo is fine", lambda: seg(X, {"all": X}, metric="sse"), "ok",
         check=lambda s: s.curves[0].shape == (1,) and (s.labels == 0).all()),
    Case("shape", "dimension mismatch (named)", lambda: seg(X, {"cup": np.zeros((5, 2))}), ValueError, ["'cup'", "2 dimensions", "has 3", "same channels"]),
    Case("shape", "dimension mismatch (second of a list)", lambda: seg(X, [X[:5], np.zeros((5, 2))]), ValueError, ["sub-task 1", "2 dimensions", "has 3"]),
    Case("shape", "1-D demo with a (t, 3) sub-task", lambda: seg(X[:, 0], [X[:5]]), ValueError, ["sub-task 0", "3 dimensions", "has 1"]),
    Case("shape", "d = 0", lambda: seg(np.zeros((5, 0)), [np.zeros((2, 0))]), ValueError, ["0 dimensions", "d >= 1"]),
    Case("shape", "d = 0 sub-task only", lambda: seg(X, [np.zeros((2, 0))]), ValueError, ["sub-task 0", "0 dimensions", "has 3"]),
    Case("shape", "1-D input is one dimension", lambda: seg(X[:, 0], [X[20:80, 0]], metric="sse"), "ok",
         check=equals(lambda: seg(X[:, :1], [X[20:80, :1]], metric="sse"))),
    # --- values
    Case("value", "NaN in the demo", lambda: seg(with_value(X, 7, 2, np.nan)), ValueError, ["the demonstration", "NaN", "row 7", "column 2", "interpolate"]),
    Case("value", "NaN in a sub-task (similarity)", lambda: pfcs.similarity(X, with_value(X[:5], 1, 0, np.nan)), ValueError, ["NaN", "row 1", "interpolate"]),
    Case("value", "+inf in a sub-task", lambda: seg(X, {"s": np.r_[X[:5], [[np.inf, 0, 0]]]}), ValueError, ["'s'", "inf", "row 5", "non-finite"]),
    Case("value", "-inf in the demo", lambda: seg(with_value(X, 299, 0, -np.inf)), ValueError, ["-inf", "row 299", "column 0"]),
    Case("value", "1e200 overflows SSE", lambda: seg(np.full((10, 3), 1e200), [np.full((3, 3), -1e200)], metric="sse"), ValueError, ["overflow", "rescale"]),
    Case("value", "1e200 overflows CCS", lambda: seg(X * 1e200, {"big": X[:5] * 1e200}, metric="ccs"), ValueError, ["'big'", "overflow", "rescale"]),
    Case("value", "1e200 is fine for COS (scale-invariant)", lambda: seg(X * 1e200, {k: v * 1e200 for k, v in SUBS.items()}), "ok",
         check=close_to(lambda: seg(X, SUBS), rtol=1e-9, atol_scale=1e-12)),
    Case("value", "COS of finite values near f64 max", lambda: pfcs.similarity(HUGE_COS, HUGE_COS[:3]), "ok",
         check=lambda c: np.allclose(c, pfcs.similarity(HUGE_COS / 1e300, HUGE_COS[:3] / 1e300))),
    Case("value", "CCS at 1e152: FFT overflows where the direct sum is finite",
         lambda: pfcs.similarity(CCS_152, CCS_152[100:250], metric="ccs", method="fft"), "ok",
         check=lambda c: np.allclose(c, pfcs.similarity(CCS_152, CCS_152[100:250], metric="ccs", method="direct"), rtol=1e-8)),
    Case("value", "subnormal COS equals the exactly rescaled computation", lambda: seg(SUBNORMAL, {k: np.ldexp(v, -1060) for k, v in SUBS.items()}, mode="gaps"), "ok",
         check=equals(lambda: seg(np.ldexp(SUBNORMAL, 1060), {k: np.ldexp(np.ldexp(v, -1060), 1060) for k, v in SUBS.items()}, mode="gaps"))),
    Case("value", "COS of X*1e-310 equals COS of X (within subnormal precision)", lambda: seg(X * 1e-310, {k: v * 1e-310 for k, v in SUBS.items()}), "ok",
         check=close_to(lambda: seg(X, SUBS), rtol=0, atol_scale=1e-9)),
    # Issue 17: the curves of subnormal data are not representable (they were exact ties,
    # silently); the labels are computed on an exactly rescaled copy.
    Case("value", "subnormal SSE: curves underflow, a clear error", lambda: seg(SUBNORMAL, [SUBNORMAL[:50], SUBNORMAL[100:150]], metric="sse", method="fft"), ValueError,
         ["sub-task 0", "underflow", "rescale", "pfcs.labels"]),
    Case("value", "subnormal SSE labels equal the exactly rescaled computation's", lambda: pfcs.labels(SUBNORMAL, [SUBNORMAL[:50], SUBNORMAL[100:150]], metric="sse", method="fft"), "ok",
         check=equals(lambda: pfcs.labels(np.ldexp(SUBNORMAL, 1060), [np.ldexp(SUBNORMAL[:50], 1060), np.ldexp(SUBNORMAL[100:150], 1060)], metric="sse", method="fft"))),
    Case("value", "subnormal CCS: curves underflow, a clear error", lambda: seg(SUBNORMAL, [SUBNORMAL[:50]], metric="ccs", method="direct"), ValueError, ["underflow", "pfcs.labels"]),
    Case("value", "subnormal CCS gaps labels equal the exactly rescaled computation's", lambda: pfcs.labels(SUBNORMAL, [SUBNORMAL[:50], SUBNORMAL[200:260]], metric="ccs", mode="gaps"), "ok",
         check=equals(lambda: pfcs.labels(np.ldexp(SUBNORMAL, 1060), [np.ldexp(SUBNORMAL[:50], 1060), np.ldexp(SUBNORMAL[200:260], 1060)], metric="ccs", mode="gaps"))),
    Case("value", "2^900 SSE: the curves overflow, the labels are those of the data", lambda: pfcs.labels(np.ldexp(X, 900), [np.ldexp(v, 900) for v in SUBS.values()], metric="sse"), "ok",
         check=equals(lambda: pfcs.labels(X, list(SUBS.values()), metric="sse"))),
    Case("value", "-0.0 equals 0.0", lambda: seg(np.where(X > 0, X, -0.0), [np.zeros((5, 3)) * -1.0, X[20:80]], metric="ccs"), "ok",
         check=equals(lambda: seg(np.where(X > 0, X, 0.0), [np.zeros((5, 3)), X[20:80]], metric="ccs"))),
    # --- types
    Case("type", "object array", lambda: seg(X.astype(object)), TypeError, ["the demonstration", "numeric", "object", "dtype=float"]),
    Case("type", "object sub-task (Python ints and floats)", lambda: seg(X, {"o": np.array([[1, 2.0, 3], [4, 5, 6]], dtype=object)}), TypeError, ["'o'", "numeric", "object"]),
    Case("type", "str array", lambda: seg(np.array([["1", "2", "3"]] * 10)), TypeError, ["numeric", "<U1", "dtype=float"]),
    Case("type", "bytes array", lambda: seg(X, [X[:5].astype(bytes)]), TypeError, ["sub-task 0", "numeric", "|S"]),
    Case("type", "datetime64 array", lambda: seg(np.arange(10).astype("M8[s]"), [np.arange(3.0)]), TypeError, ["numeric", "datetime64"]),
    Case("type", "complex demo", lambda: seg(X.astype(complex)), TypeError, ["complex", "real data", "x.real"]),
    Case("type", "complex sub-task with zero imaginary part is still refused", lambda: seg(X, {"z": X[:5] + 0j}), TypeError, ["'z'", "complex", "np.abs(x)"]),
    Case("type", "complex64 template (similarity)", lambda: pfcs.similarity(X, X[:5].astype(np.complex64)), TypeError, ["complex64"]),
    Case("type", "complex Python list", lambda: seg([[1 + 1j, 2, 3]] * 10, [X[:2]]), TypeError, ["complex"]),
    Case("type", "bool arrays equal their float cast", lambda: seg(X > 0, {k: v > 0 for k, v in SUBS.items()}, metric="sse", mode="gaps"), "ok",
         check=equals(lambda: seg((X > 0).astype(float), {k: (v > 0).astype(float) for k, v in SUBS.items()}, metric="sse", mode="gaps"))),
    *[
        Case("type", f"{dt} arrays equal their float cast", (lambda dt=dt: seg((X * 10).astype(dt), {k: (v * 10).astype(dt) for k, v in SUBS.items()}, metric=m)), "ok",
             check=equals(lambda dt=dt: seg((X * 10).astype(dt).astype(float), {k: (v * 10).astype(dt).astype(float) for k, v in SUBS.items()}, metric=m)))
        for dt, m in [("int8", "ccs"), ("int32", "sse"), ("int64", "cos"), ("uint16", "sse"), (">i8", "ccs")]
    ],
    Case("type", "uint64 extremes", lambda: pfcs.similarity(np.array([2**64 - 1, 0, 5], dtype=np.uint64), np.array([1, 2], dtype=np.uint64), metric="ccs"), "ok",
         check=lambda c: np.array_equal(c, [float(2**64 - 1), 10.0])),
    Case("type", "Python lists equal arrays", lambda: seg(X.tolist(), {k: v.tolist() for k, v in SUBS.items()}, metric="sse", mode="gaps"), "ok",
         check=equals(lambda: seg(X, SUBS, metric="sse", mode="gaps"))),
    Case("type", "tuples of tuples equal arrays", lambda: seg(tuple(map(tuple, X)), [tuple(map(tuple, SUBS["a"]))]), "ok",
         check=equals(lambda: seg(X, [SUBS["a"]]))),
    Case("type", "Python list of 1-D floats", lambda: pfcs.similarity([1.0, 2.0, 3.0], [1.0, 1.0], metric="ccs"), "ok",
         check=lambda c: np.array_equal(c, [3.0, 5.0])),
    Case("type", "nested ragged list demo", lambda: seg([[1.0, 2.0], [3.0]]), ValueError, ["the demonstration", "not a rectangular", "same length"]),
    Case("type", "nested ragged list sub-task", lambda: seg(X, {"r": [[1.0, 2.0, 3.0], [4.0, 5.0]]}), ValueError, ["'r'", "rectangular", "same length"]),
    Case("type", "deeply ragged list", lambda: seg(X, [[[1.0, [2.0]], [3.0, 4.0]]]), ValueError, ["sub-task 0", "rectangular"]),
    Case("type", "pandas DataFrames are accepted", needs_pandas(lambda: seg(pd.DataFrame(X, columns=list("xyz")), {k: pd.DataFrame(v) for k, v in SUBS.items()}, metric="sse", mode="gaps")), "ok",
         check=lambda s: finds_exact_copies(s) and same(s, seg(X, SUBS, metric="sse", mode="gaps"))),
    Case("type", "pandas Series is one dimension", needs_pandas(lambda: seg(pd.Series(X[:, 0]), [pd.Series(X[20:80, 0])], metric="sse")), "ok",
         check=equals(lambda: seg(X[:, :1], [X[20:80, :1]], metric="sse"))),
    Case("type", "pandas nullable Int64 with NA", needs_pandas(lambda: seg(pd.DataFrame({"a": pd.array([None, *range(49)], dtype="Int64")}), [np.arange(5.0)])), ValueError, ["NaN", "row 0"]),
    Case("type", "pandas DataFrame with a text column", needs_pandas(lambda: seg(pd.DataFrame({"x": X[:, 0], "label": ["a"] * 300}), [X[:5, :2]])), TypeError, ["numeric", "object"]),
    Case("type", "memoryviews are accepted", lambda: seg(memoryview(X), {k: memoryview(v) for k, v in SUBS.items()}, metric="sse", mode="gaps"), "ok",
         check=lambda s: finds_exact_copies(s) and same(s, seg(X, SUBS, metric="sse", mode="gaps"))),
    Case("type", "memoryview of a strided, read-only array", lambda: seg(memoryview(read_only(X)[::2]), [memoryview(X[::2][10:40])]), "ok",
         check=equals(lambda: seg(X[::2].copy(), [X[::2][10:40].copy()]))),
    Case("type", "memoryview of bytes is uint8", lambda: pfcs.similarity(memoryview(b"\x01\x02\x03\x04"), memoryview(b"\x01\x01"), metric="ccs"), "ok",
         check=lambda c: np.array_equal(c, [3.0, 5.0, 7.0])),
    Case("type", "sub-tasks given as one ndarray", lambda: seg(X, X[:5]), TypeError, ["sequence", "mapping", "ndarray", "[subtask]"]),
    Case("type", "sub-tasks None", lambda: seg(X, None), TypeError, ["sequence", "mapping", "NoneType"]),
    Case("type", "sub-tasks a generator", lambda: seg(X, (v for v in SUBS.values())), TypeError, ["sequence", "mapping", "generator"]),
    Case("type", "sub-tasks a string", lambda: seg(X, "abc"), TypeError, ["sequence", "str"]),
    # --- memory layout
    *[
        Case("layout", name, (lambda f=f: seg(f(X), {k: f(v) for k, v in SUBS.items()}, metric="sse", mode="gaps")), "ok",
             check=lambda s: finds_exact_copies(s) and same(s, seg(X, SUBS, metric="sse", mode="gaps")))
        for name, f in [
            ("Fortran order", np.asfortranarray),
            ("non-contiguous row slices", lambda a: np.repeat(a, 2, axis=0)[::2]),
            ("non-contiguous column slices", lambda a: np.repeat(a, 2, axis=1)[:, ::2]),
            ("negative strides", lambda a: np.ascontiguousarray(a[::-1])[::-1]),
            ("negative column strides", lambda a: np.ascontiguousarray(a[:, ::-1])[:, ::-1]),
            ("read-only", read_only),
            ("read-only Fortran", lambda a: read_only(np.asfortranarray(a))),
            ("non-native byte order", lambda a: a.astype(">f8")),
        ]
    ],
    Case("layout", "zero-stride (broadcast, read-only) demo", lambda: seg(np.broadcast_to(np.arange(3.0), (50, 3)), [np.zeros((5, 3))], metric="sse"), "ok",
         check=equals(lambda: seg(np.tile(np.arange(3.0), (50, 1)), [np.zeros((5, 3))], metric="sse"))),
    Case("layout", "a strided column is 1-D", lambda: seg(X[:, 1], [X[20:80, 1]], metric="sse"), "ok",
         check=equals(lambda: seg(X[:, 1:2].copy(), [X[20:80, 1:2].copy()], metric="sse"))),
    Case("layout", "float32 equals float64 input within rounding", lambda: seg(X.astype(np.float32), {k: v.astype(np.float32) for k, v in SUBS.items()}, metric="sse", mode="gaps"), "ok",
         check=lambda s: finds_exact_copies(s) and close_to(lambda: seg(X, SUBS, metric="sse", mode="gaps"), rtol=0, atol_scale=1e-5)(s)),
    Case("layout", "float32 COS equals float64 within rounding", lambda: seg(X.astype(np.float32), {k: v.astype(np.float32) for k, v in SUBS.items()}), "ok",
         check=close_to(lambda: seg(X, SUBS), rtol=0, atol_scale=1e-5)),
    Case("layout", "float32 equals its exact float64 cast", lambda: pfcs.similarity(X.astype(np.float32), X[5:50].astype(np.float32), metric="ccs"), "ok",
         check=equals(lambda: pfcs.similarity(X.astype(np.float32).astype(float), X[5:50].astype(np.float32).astype(float), metric="ccs"))),
    Case("layout", "float16 equals its exact float64 cast", lambda: seg(X.astype(np.float16), [X[5:50].astype(np.float16)]), "ok",
         check=equals(lambda: seg(X.astype(np.float16).astype(float), [X[5:50].astype(np.float16).astype(float)]))),
    # --- options
    Case("option", "unknown metric", lambda: seg(metric="dtw"), ValueError, ["unknown metric", "'dtw'", "ccs", "sse", "cos"]),
    Case("option", "unknown mode", lambda: seg(mode="greedy"), ValueError, ["unknown mode", "'greedy'", "fill", "gaps"]),
    Case("option", "unknown method", lambda: seg(method="gpu"), ValueError, ["unknown method", "'gpu'", "auto", "direct", "fft"]),
    Case("option", "similarity: unknown metric", lambda: pfcs.similarity(X, X[:5], metric="l2"), ValueError, ["metric", "'l2'", "ccs, sse, cos"]),
    Case("option", "metric name that does not exist", lambda: seg(metric="dtw"), ValueError, ["unknown metric", "'dtw'", "ccs", "sse", "cos", "warp"]),
    Case("option", "metric None is the default (warp)", lambda: pfcs.segment(X, SUBS, metric=None), "ok", check=lambda r: r.metric == "warp" and r.mode == "subset"),
    Case("option", "a paper mode alone means the paper's metric", lambda: pfcs.segment(X, SUBS, mode="gaps"), "ok", check=lambda r: r.metric == "cos"),
    Case("option", "warp: a paper mode", lambda: warp(mode="fill"), ValueError, ["unknown mode", "'fill'", "once", "repeat"]),
    Case("option", "warp: stride 0", lambda: warp(stride=0), ValueError, ["stride", "positive integer"]),
    Case("option", "warp: stride for a paper metric", lambda: seg(stride=2), ValueError, ["stride", "warp"]),
    # the default runs a sub-task that moves throughout at most twice as fast (its own pace)
    Case("shape", "warp: demonstration too short for the sub-tasks", lambda: warp(X[:1]), ValueError, ["too short", "(1 sample)", "twice as fast", "'subset', of at least one", "shorter sub-task"]),
    Case("shape", "warp: too short for sub-tasks at their own paces", lambda: warp(X[:1], {"a": SUBS["a"], "idles": np.r_[SUBS["b"], np.repeat(SUBS["b"][-1:], 240, axis=0)]}), ValueError, ["too short", "(1 sample)", "own pace", "at most 2 to", "max_advance"]),
    Case("shape", "warp: too short even at any speed", lambda: warp(X[:1], max_advance=float("inf")), ValueError, ["too short", "(1 sample)", "any faster", "first", "'subset', of at least one", "shorter sub-task"]),
    Case("shape", "warp: demonstration too short for the classic step pattern", lambda: warp(X[:20], max_advance=2), ValueError, ["too short", "twice as fast", "shorter sub-task"]),
    Case("shape", "warp once: demonstration too short for every sub-task", lambda: warp(X[:20], mode="once", max_advance=2), ValueError, ["too short", "of every sub-task together", "fewer sub-tasks", "'subset' or 'repeat'"]),
    Case("shape", "warp: 1-sample sub-task is fine", lambda: warp(X[:40], {"a": X[:1], "b": X[20:21]}, mode="repeat"), "ok", check=lambda r: r.labels.shape == (40,)),
    Case("shape", "warp: sub-task with 0 samples", lambda: warp(X, {"none": X[:0], "a": SUBS["a"]}), ValueError, ["'none'", "0 sample", "warp"]),
    Case("shape", "warp: dimension mismatch", lambda: warp(X, {"a": SUBS["a"], "b": SUBS["a"][:, :2]}), ValueError, ["'b'", "dimensions"]),
    Case("shape", "warp: empty list of demonstrations", lambda: warp(X, {"a": []}), ValueError, ["'a'", "empty list"]),
    Case("value", "warp: NaN in a sub-task", lambda: warp(X, {"a": np.where(np.arange(len(SUBS["a"]))[:, None] == 3, np.nan, SUBS["a"])}), ValueError, ["'a'", "nan", "row 3"]),
    Case("value", "warp: a cost that overflows at the input's scale", lambda: warp(X * 1e160, {k: v * 1e160 for k, v in SUBS.items()}), ValueError, ["warping cost", "overflow", "rescale", "pfcs.labels"]),
    Case("value", "warp: its labels at 2^900 are those of the data", lambda: pfcs.labels(np.ldexp(X, 900), {k: np.ldexp(v, 900) for k, v in SUBS.items()}), "ok",
         check=equals(lambda: warp(X, SUBS).labels)),
    Case("value", "warp: channels are unitless, fine at 2^-1000", lambda: warp({"p": np.ldexp(X[:, :2], -1000), "g": np.ldexp(X[:, 2:], -1000)}, {k: {"p": np.ldexp(v[:, :2], -1000), "g": np.ldexp(v[:, 2:], -1000)} for k, v in SUBS.items()}), "ok",
         check=lambda r: r.segments == warp(*(lambda u: ({"p": u(X[:, :2]), "g": u(X[:, 2:])}, {k: {"p": u(v[:, :2]), "g": u(v[:, 2:])} for k, v in SUBS.items()}))(lambda a: np.ldexp(np.ldexp(a, -1000), 1000))).segments),
    Case("value", "warp: 1e100 is fine", lambda: warp(X * 1e100, {k: v * 1e100 for k, v in SUBS.items()}), "ok", check=lambda r: r.labels.shape == (len(X),)),
    Case("value", "warp: inf in the demonstration", lambda: warp(np.where(np.arange(len(X))[:, None] == 7, np.inf, X)), ValueError, ["demonstration", "inf", "row 7"]),
    Case("option", "metric an int", lambda: seg(metric=3), ValueError, ["unknown metric", "3", "ccs"]),
    Case("option", "mode bytes", lambda: seg(mode=b"fill"), ValueError, ["unknown mode", "fill", "gaps"]),
    Case("option", "names are case-insensitive", lambda: seg(metric="SSE", mode="Gaps", method="FFT"), "ok",
         check=lambda s: (s.metric, s.mode, s.method) == ("sse", "gaps", "fft") and finds_exact_copies(s)),
    Case("option", "duplicate sub-task names after str()", lambda: seg(X, {1: X[:5], "1": X[:6]}), ValueError, ["unique", "'1', '1'"]),
    Case("option", "non-string names are str()-ed", lambda: seg(X, {1: SUBS["a"], (2, 3): SUBS["b"]}), "ok",
         check=lambda s: s.names == ("1", "(2, 3)")),
]


@pytest.mark.parametrize("case", params(API_CASES))
def test_api(case: Case):
    assert_outcome(case, case.call)


def test_the_api_table_covers_every_class_of_issue_5():
    classes = {c.cls for c in API_CASES} | {"file", "size"}
    assert classes == {"shape", "value", "type", "layout", "option", "file", "size"}
    assert len(API_CASES) + len(IO_CASES) + len(CLI_CASES) >= 100


# ----------------------------------------------------------------------------- size
MEMORY_PROBE = textwrap.dedent(
    """
    import resource, sys, time
    import numpy as np
    import pfcs
    resource.setrlimit(resource.RLIMIT_AS, (8 << 30, 8 << 30))  # never take the machine down
    T, M = 2**40, int(sys.argv[2])
    base = np.zeros(1)
    demo = np.lib.stride_tricks.as_strided(base, shape=(T, 1), strides=(0, 8))  # no memory
    subs = [np.lib.stride_tricks.as_strided(base, shape=(100 + i, 1), strides=(0, 8)) for i in range(M)]
    t0 = time.perf_counter()
    try:
        if sys.argv[1] == "segment":
            pfcs.segment(demo, subs, metric="sse")
        else:
            pfcs.similarity(demo, subs[0], metric="sse")
        print("NO ERROR")
    except MemoryError as e:
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # MiB
        print(f"MemoryError {time.perf_counter() - t0:.3f}s rss={rss:.0f}MiB: {e}")
    """
)


def assert_fails_fast_with_memoryerror(argv):
    try:
        out = subprocess.run([sys.executable, "-c", MEMORY_PROBE, *argv], capture_output=True, text=True, timeout=20)
    except subprocess.TimeoutExpired:
        pytest.fail("no MemoryError within 20 s: the request was not refused up front")
    assert out.returncode == 0, f"exit {out.returncode}: {out.stderr[-1500:]}"
    line = out.stdout.strip()
    assert line.startswith("MemoryError"), line
    secs, rss = re.match(r"MemoryError ([\d.]+)s rss=(\d+)MiB", line).groups()
    assert float(secs) < 2.0 and int(rss) < 1024, line  # refused before allocating
    msg = line.split(": ", 1)[1]
    # states the size (e.g. "327680.0 GiB" or "175921860444160 bytes") and what to do
    assert re.search(r"\d+(\.\d+)?\s*(bytes|[kKMGTPE]i?B)", msg), msg
    assert "split" in msg or "fewer" in msg, msg


# Was xfail(strict=True, "MemoryError precheck not implemented"); it flipped with d19b726.
@pytest.mark.parametrize("m", [1, 20])
def test_size_a_q_that_cannot_fit_fails_fast_with_memoryerror_stating_the_size(m):
    # Q alone is 2**40 x 20 float64 = 160 TiB: refuse before allocating or scanning.
    assert_fails_fast_with_memoryerror(["segment", str(m)])


def test_size_a_curve_that_cannot_fit_fails_fast_with_memoryerror():
    assert_fails_fast_with_memoryerror(["similarity", "1"])


# ----------------------------------------------------------------------------- files
@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("files")
    demo = walk(60, 3, seed=3)
    np.savetxt(d / "demo.txt", demo)
    np.savetxt(d / "sub.txt", demo[10:25])
    np.savetxt(d / "sub2d.txt", demo[10:25, :2])
    np.savetxt(d / "long.txt", walk(61, 3))
    (d / "empty.txt").write_text("")
    (d / "blank.txt").write_text("\n   \n# only a comment\n")
    (d / "empty.csv").write_text("")
    (d / "empty.npy").write_bytes(b"")
    lines = (d / "demo.txt").read_text().splitlines()
    (d / "truncated.txt").write_text("\n".join(lines[:-1] + [lines[-1][:30]]))
    np.save(d / "full.npy", demo)
    raw = (d / "full.npy").read_bytes()
    (d / "truncated.npy").write_bytes(raw[: len(raw) // 2])
    np.savetxt(d / "semicolon.csv", demo, delimiter=";")
    np.savetxt(d / "comma.txt", demo, delimiter=",")
    (d / "nonnumeric.txt").write_text("1 2 3\n4 abc 6\n7 8 9\n")
    (d / "nonnumeric.csv").write_text("x,y,z\n1,2,3\n4,5,n/a\n")
    (d / "nan.txt").write_text("1 2 3\nnan 5 6\n7 8 9\n" + "1 1 1\n" * 20)
    (d / "huge.txt").write_text("\n".join(f"{(-1) ** k * 1e200} 1e200 0" for k in range(20)))
    try:
        import h5py
    except ImportError:  # pragma: no cover
        pass
    else:
        with h5py.File(d / "nogroup.h5", "w") as h:
            h.create_dataset("joint_state_info/joint_positions", data=walk(60, 7))
        with h5py.File(d / "nodataset.h5", "w") as h:
            h.create_dataset("transform_info/transform_time", data=np.zeros((60, 2)))
    (d / "corrupt.h5").write_bytes(b"this is not an HDF5 file")
    return d


def needs_h5(name):
    return name.endswith(".h5")


@dataclass
class FileCase:
    cls: str
    id: str
    path: str
    expect: Union[type, str]
    words: Sequence[str] = ()
    kwargs: dict = field(default_factory=dict)
    check: Optional[Callable[[Any], bool]] = None
    bug: Optional[str] = None


IO_CASES = [
    FileCase("file", "missing", "missing.txt", FileNotFoundError, ["No such file", "missing.txt"]),
    FileCase("file", "missing, close name suggested", "dem.txt", FileNotFoundError, ["No such file", "Did you mean", "demo.txt"]),
    FileCase("file", "missing directory", "nodir/demo.txt", FileNotFoundError, ["No such file", "does not exist"]),
    FileCase("file", "a directory", ".", ValueError, ["is a directory"]),
    FileCase("file", "empty .txt", "empty.txt", ValueError, ["empty.txt", "empty"]),
    FileCase("file", "blank and comments only", "blank.txt", ValueError, ["blank.txt", "no data rows"]),
    FileCase("file", "empty .csv", "empty.csv", ValueError, ["empty.csv", "empty"]),
    FileCase("file", "empty .npy", "empty.npy", ValueError, ["empty.npy", "empty", "0 bytes"]),
    FileCase("file", "truncated .txt", "truncated.txt", ValueError, ["truncated.txt", "line 60", "expected 3", "truncated"]),
    FileCase("file", "truncated .npy", "truncated.npy", ValueError, ["truncated.npy", "not a readable .npy", "truncated"]),
    FileCase("file", "wrong delimiter: ';' in a .csv", "semicolon.csv", ValueError, ["semicolon.csv", "semicolon-separated", "delimiter=';'"]),
    FileCase("file", "wrong delimiter: ',' in a .txt", "comma.txt", ValueError, ["comma.txt", "comma-separated", "delimiter=','"]),
    FileCase("file", "wrong delimiter given explicitly", "demo.txt", ValueError, ["demo.txt", "whitespace"], kwargs={"delimiter": ","}),
    FileCase("file", "non-numeric cell (.txt)", "nonnumeric.txt", ValueError, ["nonnumeric.txt", "line 2, column 1", "'abc'", "not a number"]),
    FileCase("file", "non-numeric cell (.csv with header)", "nonnumeric.csv", ValueError, ["nonnumeric.csv", "line 3, column 2", "'n/a'", "not a number"]),
    FileCase("file", "HDF5 without the expected group", "nogroup.h5", ValueError, ["nogroup.h5", "no group 'transform_info'", "it has: joint_state_info", "Fetch recorder"]),
    FileCase("file", "HDF5 without the expected data set", "nodataset.h5", ValueError, ["nodataset.h5", "no data set 'transform_positions'", "transform_time"]),
    FileCase("file", "HDF5 channel that does not exist", "nogroup.h5", ValueError, ["unknown channel", "position", "joint_positions"], kwargs={"key": "elbow"}),
    FileCase("file", "corrupt HDF5", "corrupt.h5", ValueError, ["corrupt.h5", "not a readable HDF5"]),
    FileCase("file", "NaN cells are read as they are", "nan.txt", "ok", check=lambda a: a.shape == (23, 3) and np.isnan(a[1, 0])),
]


@pytest.mark.parametrize("case", params(IO_CASES))
def test_io_load(case: FileCase, files: Path):
    if needs_h5(case.path):
        pytest.importorskip("h5py")
    path = case.path if case.path == "." else files / case.path
    if case.path == ".":
        path = files
    assert_outcome(case, lambda: pio.load(path, **case.kwargs))


# CLI rows: argv (FILES/ is the files directory) -> exit code 2 and "pfcs: error: <words>" on
# stderr; "argparse" rows exit through argparse (SystemExit 2, "usage" and the choices); "ok"
# rows exit 0 and check stdout.
CLI_CASES = [
    *[
        FileCase("file", f"CLI: {c.id} ({role})", c.path, 2, c.words, kwargs={"role": role})
        for c in IO_CASES
        if c.expect != "ok" and not c.kwargs and c.path != "."
        for role in ("demo", "sub-task")
    ],
    FileCase("file", "CLI: a directory", ".", 2, ["is a directory"], kwargs={"role": "demo"}),
    FileCase("shape", "CLI: sub-task longer than the demo", "long.txt", 2, ["sub-task 'a'", "61 samples", "only 60", "not be longer"], kwargs={"role": "sub-task", "extra": ["--metric", "cos"]}),
    FileCase("shape", "CLI: dimension mismatch", "sub2d.txt", 2, ["sub-task 'a'", "2 dimensions", "has 3"], kwargs={"role": "sub-task"}),
    FileCase("value", "CLI: NaN in a file names the file", "nan.txt", 2, ["nan.txt", "NaN", "interpolate"], kwargs={"role": "demo"}),
    FileCase("value", "CLI: huge values overflow CCS", "huge.txt", 2, ["overflow", "rescale"], kwargs={"role": "demo", "extra": ["--metric", "ccs"], "sub": "huge.txt"}),
    FileCase("option", "CLI: unknown metric lists the valid ones", "demo.txt", "argparse", ["invalid choice", "'dtw'", "ccs", "sse", "cos"], kwargs={"role": "demo", "extra": ["--metric", "dtw"]}),
    FileCase("option", "CLI: unknown mode lists the valid ones", "demo.txt", "argparse", ["invalid choice", "fill", "gaps"], kwargs={"role": "demo", "extra": ["--mode", "greedy"]}),
    FileCase("option", "CLI: sub-task without NAME=", "demo.txt", "argparse", ["NAME=FILE"], kwargs={"role": "demo", "extra": ["-s", "sub.txt"]}),
    FileCase("option", "CLI: a repeated NAME is another demonstration, checked like the first", "demo.txt", 2, ["'a (demonstration 1)'", "dimensions"], kwargs={"role": "demo", "extra": ["-s", "a=FILES/sub2d.txt"]}),
    FileCase("option", "CLI: a clean run", "demo.txt", "ok", kwargs={"role": "demo"}, check=lambda out: "label" in out and "start" in out),
]


def run_cli(argv, capsys):
    try:
        rc = cli.main(argv)
    except SystemExit as e:
        rc = ("argparse", e.code)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.mark.parametrize("case", params(CLI_CASES))
def test_cli(case: FileCase, files: Path, capsys):
    if needs_h5(case.path):
        pytest.importorskip("h5py")
    target = str(files) if case.path == "." else str(files / case.path)
    kw = case.kwargs
    if kw["role"] == "demo":
        argv = ["segment", target, "-s", f"a={files / kw.get('sub', 'sub.txt')}"]
    else:
        argv = ["segment", str(files / "demo.txt"), "-s", f"a={target}"]
    argv += [a.replace("FILES", str(files)) for a in kw.get("extra", [])]
    rc, out, err = run_cli(argv, capsys)
    if case.expect == "ok":
        assert rc == 0, err
        assert case.check(out), out
        return
    if case.expect == "argparse":
        assert rc == ("argparse", 2), (rc, err)
        assert "usage: pfcs segment" in err
    else:
        assert rc == 2, (rc, out, err)
        assert err.startswith("pfcs: error: "), err
        assert "Traceback" not in err
    for w in case.words:
        assert w.lower() in err.lower(), f"{w!r} not in {err!r}"


# ----------------------------------------------------------------------------- numerics
def reference_cos(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """SPEC.md's COS, literally: 0 where either tangent has zero norm."""

    def unit(a):
        t = np.diff(a, axis=0)
        n = np.linalg.norm(t, axis=1, keepdims=True)
        return np.divide(t, n, out=np.zeros_like(t), where=n > 0)

    a, b = unit(y), unit(x)
    return np.array([np.sum(a * b[n:n + len(a)]) for n in range(len(b) - len(a) + 1)])


def reference_q(curves, t):
    q = np.full((t, len(curves)), -np.inf)
    for i, c in enumerate(curves):
        w = t - len(c) + 1
        for k in range(t):
            q[k, i] = c[max(0, k - w + 1):min(k, len(c) - 1) + 1].max()
    return q


def reference_fill(q):
    return np.argmax(q, axis=1)  # first maximum: ties to the lowest index


def reference_gaps(q, lengths):
    """SPEC.md's Algorithm 1, literally (mutates a copy of Q)."""
    q = np.array(q, dtype=float)
    t, _ = q.shape
    z = np.full(t, -1)
    while q.max() > -np.inf:
        i = int(np.argmax(q.max(axis=0)))  # first column holding the global maximum
        j = int(np.argmax(q[:, i]))  # first such row
        k = 0
        while j + k < t and k < lengths[i] and z[j + k] == -1:
            k += 1
        z[j:j + k] = i
        q[:, i] = -np.inf
        q[j:j + k, :] = -np.inf
    return z


CONSTANT_STRETCHES = np.r_[
    np.zeros((40, 2)),  # constant: zero tangents
    np.c_[np.linspace(0, 1, 30), np.zeros(30)],
    np.ones((50, 2)),  # constant again
    np.c_[np.ones(30), np.linspace(1, 3, 30)],
    np.full((20, 2), 3.0),
]


@pytest.mark.parametrize("method", ["direct", "fft"])
def test_cos_on_constant_stretches_follows_spec_and_is_never_nan(method):
    x = CONSTANT_STRETCHES
    templates = {
        "ramp+flat": x[60:100],
        "all flat": np.full((25, 2), 7.0),  # every tangent zero: the curve is 0 everywhere
        "flat+ramp": x[30:50],
        "two samples": x[40:42],
    }
    s = pfcs.segment(x, templates, metric="cos", method=method)
    for c, y in zip(s.curves, templates.values()):
        assert np.isfinite(c).all()
        np.testing.assert_allclose(c, reference_cos(x, y), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(s.curves[1], 0.0)
    assert np.isfinite(s.scores).all()
    np.testing.assert_allclose(s.scores, reference_q(s.curves, len(x)), rtol=0, atol=0)
    # An all-constant demonstration: every similarity is 0, every label the first sub-task.
    flat = pfcs.segment(np.zeros((50, 3)), [np.zeros((5, 3)), walk(7, 3)], metric="cos", method=method, mode="fill")
    assert (flat.scores == 0).all() and (flat.labels == 0).all()


TIE_INPUTS = [
    # (id, demo, sub-tasks, metric, method)
    ("identical templates", X, [SUBS["a"], SUBS["a"].copy(), SUBS["b"], SUBS["a"].copy()], "cos", "auto"),
    ("identical templates sse fft", X, [SUBS["b"], SUBS["b"].copy()], "sse", "fft"),
    ("constant demo ccs", np.ones((40, 2)), [np.ones((5, 2)), np.ones((5, 2)), np.ones((9, 2))], "ccs", "direct"),
    ("all-zero curves", np.zeros((30, 1)), [np.ones((4, 1)), np.ones((6, 1)), np.ones((2, 1))], "ccs", "fft"),
    *[
        (f"small integers {seed}", np.random.default_rng(seed).integers(0, 3, (25, 2)).astype(float),
         [np.random.default_rng(seed + 100 + i).integers(0, 3, (2 + i, 2)).astype(float) for i in range(4)],
         metric, "direct")
        for seed in range(6)
        for metric in ("ccs", "sse")
    ],
]


@pytest.mark.parametrize("demo, subs, metric, method", [p[1:] for p in TIE_INPUTS], ids=[p[0] for p in TIE_INPUTS])
def test_ties_follow_the_spec_order_deterministically(demo, subs, metric, method):
    lengths = [len(y) for y in subs]
    for mode, ref in [("fill", lambda q: reference_fill(q)), ("gaps", lambda q: reference_gaps(q, lengths))]:
        runs = [pfcs.segment(demo, subs, metric=metric, mode=mode, method=method) for _ in range(3)]
        assert all(same(runs[0], r) for r in runs[1:])
        s = runs[0]
        np.testing.assert_array_equal(s.scores, reference_q(s.curves, len(demo)))
        np.testing.assert_array_equal(s.labels, ref(s.scores))
    # Identical templates give bit-identical columns, so a later copy never wins in fill mode.
    for i, y in enumerate(subs):
        for j in range(i):
            if np.array_equal(subs[j], y):
                f = pfcs.segment(demo, subs, metric=metric, mode="fill", method=method)
                np.testing.assert_array_equal(f.scores[:, i], f.scores[:, j])
                assert not (f.labels == i).any()


def test_exact_ties_by_hand():
    # Every Q entry is 5: fill labels everything 0; gaps places 0 at row 0 (first column,
    # first row), then 1 at its first free row, then 2.
    demo, subs = np.ones((12, 1)), [np.ones((5, 1)), np.ones((5, 1)), np.ones((5, 1))]
    f = pfcs.segment(demo, subs, metric="ccs", mode="fill", method="direct")
    assert (f.scores == 5).all() and (f.labels == 0).all()
    g = pfcs.segment(demo, subs, metric="ccs", mode="gaps", method="direct")
    assert g.labels.tolist() == [0] * 5 + [1] * 5 + [2] * 2


DIGEST = textwrap.dedent(
    """
    import hashlib, json, sys
    import numpy as np
    import pfcs
    rng = np.random.default_rng(7)
    T = 150_000
    x = np.cumsum(rng.standard_normal((T, 3)), axis=0)
    x[40_000:45_000] = x[40_000]  # a constant stretch (zero tangents)
    subs = {f"s{i}": x[i * 20_000 + 1000:i * 20_000 + 1000 + 700 + 300 * i].copy() for i in range(5)}
    out = {}
    for metric in pfcs.METRICS:
        for mode in pfcs.MODES:
            for method in pfcs.METHODS:
                s = pfcs.segment(x, subs, metric=metric, mode=mode, method=method)
                h = hashlib.sha256(s.labels.tobytes() + s.scores.tobytes())
                for c in s.curves:
                    h.update(c.tobytes())
                out[f"{metric}/{mode}/{method}"] = h.hexdigest()
    print(json.dumps(out))
    """
)


def test_results_are_bit_identical_across_runs_and_rayon_thread_counts():
    digests = {}
    for threads in ["1", "2", "4", "4"]:  # 4 twice: run to run
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        out = subprocess.run([sys.executable, "-c", DIGEST], capture_output=True, text=True, env=env, timeout=600)
        assert out.returncode == 0, out.stderr[-2000:]
        digests.setdefault(threads, []).append(json.loads(out.stdout))
    runs = [d for ds in digests.values() for d in ds]
    assert len(runs[0]) == 18
    for r in runs[1:]:
        assert r == runs[0], {k: (runs[0][k], r[k]) for k in r if r[k] != runs[0][k]}
    # ... and equal to this process's (default thread count) results.
    assert json.loads(subprocess.run([sys.executable, "-c", DIGEST], capture_output=True, text=True, timeout=600).stdout) == runs[0]


# ----------------------------------------------------------------------------- concurrency
def test_eight_threads_at_once_give_the_serial_results_bit_for_bit():
    rng = np.random.default_rng(11)
    demos = [np.cumsum(rng.standard_normal((40_000 + 5_000 * i, 3)), axis=0) for i in range(4)]
    shared = read_only(demos[0])  # one read-only array used by several threads at once
    jobs = []
    k = 0
    for metric in pfcs.METRICS:
        for mode in pfcs.MODES:
            for method in ("auto", "direct", "fft") if metric != "ccs" else ("fft",):
                d = shared if k % 3 == 0 else demos[k % 4]
                subs = {f"t{j}": d[j * 6000 + 500:j * 6000 + 500 + 400 + 150 * j] for j in range(5)}
                if method == "direct":  # keep the O(T t) path affordable
                    subs = {n: v[:120] for n, v in subs.items()}
                jobs.append((d, subs, metric, mode, method))
                k += 1
    serial = [pfcs.segment(d, s, metric=m, mode=o, method=h) for d, s, m, o, h in jobs]

    barrier = threading.Barrier(8)
    results: dict = {}
    errors: list = []

    def worker(w):
        try:
            barrier.wait()
            for r in range(2):  # every thread runs every job, in a different order
                for n in range(len(jobs)):
                    idx = (n + w * 3 + r) % len(jobs)
                    d, s, m, o, h = jobs[idx]
                    results[(w, r, idx)] = pfcs.segment(d, s, metric=m, mode=o, method=h)
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=worker, args=(w,)) for w in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=600)
    assert not errors, errors
    assert len(results) == 8 * 2 * len(jobs)
    for (w, r, idx), s in results.items():
        assert same(s, serial[idx]), (w, r, jobs[idx][2:])
    assert shared.flags.writeable is False and np.array_equal(shared, demos[0])


ONE_THREAD_CONCURRENT = textwrap.dedent(
    """
    import threading, numpy as np, pfcs
    rng = np.random.default_rng(5)
    x = np.cumsum(rng.standard_normal((30_000, 3)), axis=0)
    subs = [x[a:a + 500 + 100 * i].copy() for i, a in enumerate((1000, 9000, 17000))]
    calls = [(m, o) for m in pfcs.METRICS for o in pfcs.MODES]
    serial = {c: pfcs.segment(x, subs, metric=c[0], mode=c[1]) for c in calls}
    serial_labels = {c: pfcs.labels(x, subs, metric=c[0], mode=c[1]) for c in calls}
    bad = []
    def worker(w):
        for c in calls[w % 2::2] + calls:
            s = pfcs.segment(x, subs, metric=c[0], mode=c[1])
            ok = (np.array_equal(s.labels, serial[c].labels)
                  and all(a.tobytes() == b.tobytes() for a, b in zip(s.curves, serial[c].curves))
                  and repr(s.segments) == repr(serial[c].segments)  # NaN scores of unlabelled runs
                  and np.array_equal(pfcs.labels(x, subs, metric=c[0], mode=c[1]), serial_labels[c])
                  and s.scores.tobytes() == serial[c].scores.tobytes())
            if not ok:
                bad.append((w, c))
    warp = pfcs.segment(x, subs)  # metric="warp", also computed on the calling thread
    sim = pfcs.similarity(x, subs[0], metric="cos")
    # Large enough for the shared pool: threads that computed small calls on themselves
    # hand it over.
    big = np.cumsum(rng.standard_normal((400_000, 3)), axis=0)
    big_subs = [big[a:a + 3000].copy() for a in (5_000, 150_000, 300_000)]
    big_seg = pfcs.segment(big, big_subs, metric="sse")
    def other(w):
        if (pfcs.segment(x, subs).segments != warp.segments
                or pfcs.similarity(x, subs[0], metric="cos").tobytes() != sim.tobytes()):
            bad.append((w, "warp/similarity"))
        for _ in range(2):
            s = pfcs.segment(big, big_subs, metric="sse")
            if not (np.array_equal(s.labels, big_seg.labels)
                    and all(a.tobytes() == b.tobytes() for a, b in zip(s.curves, big_seg.curves))):
                bad.append((w, "large call"))
            pfcs.segment(x, subs, metric="cos", mode="gaps")  # and small again
    threads = [threading.Thread(target=worker, args=(w,)) for w in range(4)]
    threads += [threading.Thread(target=other, args=(w,)) for w in range(4, 6)]
    [t.start() for t in threads]
    [t.join(timeout=300) for t in threads]
    assert not any(t.is_alive() for t in threads), "a thread hung"
    assert not bad, bad
    print("ok")
    """
)


@pytest.mark.parametrize("threads", ["1", "2"])
def test_calls_on_the_calling_thread_and_on_the_pool_concurrently(threads):
    # Small calls (and, with RAYON_NUM_THREADS=1, every call) run on the thread that makes
    # them, its own one-thread pool; larger ones go to the shared pool, also from threads
    # that computed small ones before. Six Python threads at once, none hangs and each gets
    # the serial results bit for bit.
    env = dict(os.environ, RAYON_NUM_THREADS=threads)
    out = subprocess.run([sys.executable, "-c", ONE_THREAD_CONCURRENT], capture_output=True, text=True,
                         env=env, timeout=600)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-3000:]
