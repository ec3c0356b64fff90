"""The reference implementation (tests/reference.py) checked on hand-computed examples.

Nothing here imports pfcs: these pin down the reference itself so that test_parity.py can
trust it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference import (
    ref_fill,
    ref_gaps,
    ref_margin_fill,
    ref_margin_gaps,
    ref_runs,
    ref_scale,
    ref_scores,
    ref_scores_fast_from_curves,
    ref_scores_from_curves,
    ref_similarity,
    ref_terms_abs,
    ref_terms_abs_fast,
    ref_tolerance,
)

NINF = -np.inf


# ----------------------------------------------------------------------------- curves
def test_ccs_by_hand():
    X = [[1.0], [2.0], [3.0]]
    Y = [[1.0], [1.0]]
    np.testing.assert_array_equal(ref_similarity(X, Y, "ccs"), [3.0, 5.0])


def test_ccs_two_dims_by_hand():
    X = [[1, 0], [0, 2], [3, 1]]
    Y = [[1, 1], [2, -1]]
    # n=0: (1,1).(1,0) + (2,-1).(0,2) = 1 - 2 = -1
    # n=1: (1,1).(0,2) + (2,-1).(3,1) = 2 + 5 = 7
    np.testing.assert_array_equal(ref_similarity(X, Y, "ccs"), [-1.0, 7.0])


def test_sse_by_hand():
    X = [[1.0], [2.0], [3.0]]
    Y = [[1.0], [1.0]]
    # n=0: -((1-1)^2 + (1-2)^2) = -1 ; n=1: -((1-2)^2 + (1-3)^2) = -5
    np.testing.assert_array_equal(ref_similarity(X, Y, "sse"), [-1.0, -5.0])


def test_sse_exact_slice_is_zero_and_max():
    X = np.array([[0.0, 1.0], [2.0, 5.0], [3.0, -1.0], [7.0, 2.0]])
    s = ref_similarity(X, X[1:3], "sse")
    assert s[1] == 0.0
    assert np.all(s[[0, 2]] < 0)
    # n=0: -(|(2,5)-(0,1)|^2 + |(3,-1)-(2,5)|^2) = -(4+16 + 1+36) = -57
    assert s[0] == -57.0


def test_sse_is_expansion():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(9, 3))
    Y = rng.normal(size=(4, 3))
    ccs = ref_similarity(X, Y, "ccs")
    win = np.array([(X[n : n + 4] ** 2).sum() for n in range(6)])
    np.testing.assert_allclose(
        ref_similarity(X, Y, "sse"), -((Y**2).sum() + win - 2 * ccs), rtol=1e-13
    )


def test_cos_by_hand_1d():
    X = [[0.0], [1.0], [3.0]]  # b = [1, 2]
    Y = [[0.0], [2.0]]  # a = [2]
    np.testing.assert_array_equal(ref_similarity(X, Y, "cos"), [1.0, 1.0])
    Y = [[0.0], [-5.0]]
    np.testing.assert_array_equal(ref_similarity(X, Y, "cos"), [-1.0, -1.0])


def test_cos_by_hand_2d():
    X = [[0, 0], [1, 0], [1, 1], [0, 1]]  # b = (1,0), (0,1), (-1,0)
    Y = [[0, 0], [1, 1], [1, 2]]  # a = (1,1), (0,1)
    r = 1 / math.sqrt(2)
    # n=0: cos((1,1),(1,0)) + cos((0,1),(0,1)) = r + 1
    # n=1: cos((1,1),(0,1)) + cos((0,1),(-1,0)) = r + 0
    np.testing.assert_allclose(ref_similarity(X, Y, "cos"), [r + 1, r], rtol=1e-15)


def test_cos_zero_tangents_contribute_zero():
    X = [[0.0], [0.0], [1.0], [1.0]]  # b = [0, 1, 0]
    Y = [[2.0], [2.0], [3.0]]  # a = [0, 1]
    # n=0: 0 (a0=0) + cos(1, 1) = 1 ; n=1: 0 + cos(1, 0)=0 -> 0
    np.testing.assert_array_equal(ref_similarity(X, Y, "cos"), [1.0, 0.0])
    # an all-constant template is zero everywhere
    np.testing.assert_array_equal(ref_similarity(X, [[5.0], [5.0]], "cos"), [0.0, 0.0, 0.0])


def test_cos_is_scale_invariant():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(12, 2))
    Y = rng.normal(size=(5, 2))
    np.testing.assert_allclose(
        ref_similarity(X, Y, "cos"), ref_similarity(3.0 * X, 0.25 * Y, "cos"), rtol=1e-12
    )


def test_curve_lengths_and_1d_input():
    X = np.arange(10.0)
    for metric in ("ccs", "sse"):
        assert ref_similarity(X, X[:1], metric).shape == (10,)
        assert ref_similarity(X, X, metric).shape == (1,)
    assert ref_similarity(X, X[:2], "cos").shape == (9,)
    np.testing.assert_array_equal(
        ref_similarity(X, X[2:5], "ccs"), ref_similarity(X[:, None], X[2:5, None], "ccs")
    )


def test_invalid_inputs_rejected():
    with pytest.raises(ValueError):
        ref_similarity(np.zeros((3, 1)), np.zeros((1, 1)), "cos")
    with pytest.raises(ValueError):
        ref_similarity(np.zeros((3, 1)), np.zeros((4, 1)), "ccs")
    with pytest.raises(ValueError):
        ref_similarity(np.zeros((3, 1)), np.zeros((2, 2)), "ccs")


# ------------------------------------------------------------------- tolerance helpers
def test_terms_abs_by_hand():
    X = [[1, 0], [0, 2], [3, 1]]
    Y = [[1, 1], [2, -1]]
    # n=0: |1*1|+|1*0| + |2*0|+|-1*2| = 3 ; n=1: |0|+|2| + |6|+|-1| = 9
    np.testing.assert_array_equal(ref_terms_abs(X, Y, "ccs"), [3.0, 9.0])
    np.testing.assert_array_equal(ref_terms_abs(X, Y, "sse"), -ref_similarity(X, Y, "sse"))
    Xc = [[0.0], [1.0], [3.0]]
    np.testing.assert_array_equal(ref_terms_abs(Xc, [[0.0], [-5.0]], "cos"), [1.0, 1.0])


@pytest.mark.parametrize("metric", ["ccs", "sse", "cos"])
def test_terms_abs_fast_matches_loop(metric):
    rng = np.random.default_rng(2)
    X = rng.normal(size=(30, 3))
    X[10:14] = X[10]  # zero tangents
    Y = rng.normal(size=(7, 3))
    np.testing.assert_allclose(
        ref_terms_abs_fast(X, Y, metric), ref_terms_abs(X, Y, metric), rtol=1e-13
    )


def test_scale_by_hand():
    X = np.array([[1.0], [3.0]])  # mean 2
    Y = np.array([[2.0]])
    assert ref_scale(X, Y, "ccs") == pytest.approx(2 * math.sqrt(10))
    assert ref_scale(X, Y, "sse") == pytest.approx(0 + 1 + 1)
    X = np.array([[0.0], [1.0], [1.0], [3.0]])  # tangents 1, 0, 2 -> 2 non-zero
    assert ref_scale(X, [[0.0], [1.0]], "cos") == pytest.approx(math.sqrt(2))


def test_tolerance_detects_wrong_formulas():
    """The parity tolerance must be tight enough that near-miss formulas fail it."""
    rng = np.random.default_rng(3)
    X = np.cumsum(rng.normal(size=(60, 2)), axis=0)
    Y = X[20:35] + rng.normal(scale=0.1, size=(15, 2))
    for metric in ("ccs", "sse", "cos"):
        s = ref_similarity(X, Y, metric)
        tol = ref_tolerance(X, Y, metric)
        wrong = {
            "shifted by one offset": np.roll(s, 1),
            "relative error 1e-6": s * (1 + 1e-6),
            "template reversed": ref_similarity(X, Y[::-1], metric),
        }
        for why, w in wrong.items():
            assert np.any(np.abs(w - s) > tol), (metric, why)
    # SSE without the template-energy constant, COS without normalisation
    s = ref_similarity(X, Y, "sse")
    assert np.any(np.abs((s + (Y**2).sum()) - s) > ref_tolerance(X, Y, "sse"))
    s = ref_similarity(X, Y, "cos")
    ccs_tan = ref_similarity(np.diff(X, axis=0), np.diff(Y, axis=0), "ccs")[: len(s)]
    assert np.any(np.abs(ccs_tan - s) > ref_tolerance(X, Y, "cos"))


# ----------------------------------------------------------------------------- scores
def test_scores_by_hand():
    # s = [3, 5] for t = 2, T = 3: sample 0 <- window 0, sample 1 <- both, sample 2 <- 1
    Q = ref_scores([[1.0], [2.0], [3.0]], [[[1.0], [1.0]]], "ccs")
    np.testing.assert_array_equal(Q, [[3.0], [5.0], [5.0]])


def test_scores_from_curves_by_hand():
    T = 5
    curves = [
        np.array([4.0, 1.0, 2.0, 0.0]),  # t = 2
        np.array([1.0, 7.0, 3.0]),  # t = 3
        np.array([9.0]),  # t = 5
        np.array([0.0, -1.0, 2.0, -3.0, 1.0]),  # t = 1: Q is the curve
    ]
    Q = ref_scores_from_curves(curves, T)
    np.testing.assert_array_equal(Q[:, 0], [4, 4, 2, 2, 0])
    np.testing.assert_array_equal(Q[:, 1], [1, 7, 7, 7, 3])
    np.testing.assert_array_equal(Q[:, 2], [9, 9, 9, 9, 9])
    np.testing.assert_array_equal(Q[:, 3], curves[3])


def test_scores_fast_matches_loop():
    rng = np.random.default_rng(5)
    for T in (1, 2, 7, 31):
        curves = [rng.normal(size=T - t + 1) for t in sorted({1, 2, (T + 1) // 2, T}) if t <= T]
        np.testing.assert_array_equal(
            ref_scores_fast_from_curves(curves, T), ref_scores_from_curves(curves, T)
        )


# ------------------------------------------------------------------------------- fill
def test_fill_by_hand_and_ties():
    Q = np.array([[1.0, 2.0, 0.0], [3.0, 3.0, 3.0], [0.0, 5.0, 5.0], [-1.0, -2.0, 4.0]])
    np.testing.assert_array_equal(ref_fill(Q), [1, 0, 1, 2])
    m = ref_margin_fill(Q)
    np.testing.assert_array_equal(m, [1.0, 0.0, 0.0, 5.0])
    assert ref_fill(np.array([[1.0]]))[0] == 0
    assert ref_margin_fill(np.array([[1.0], [2.0]])).tolist() == [np.inf, np.inf]


def test_fill_margin_ignores_exact_duplicate_columns():
    Q = np.array([[1.0, 1.0, 0.5], [2.0, 2.0, 3.0]])  # columns 0 and 1 identical
    np.testing.assert_array_equal(ref_fill(Q), [0, 2])
    np.testing.assert_array_equal(ref_margin_fill(Q), [0.5, 1.0])


# ------------------------------------------------------------------------------- gaps
def test_gaps_by_hand():
    Q = np.array(
        [
            [1.0, 0.0],
            [5.0, 4.0],
            [5.0, 4.0],
            [2.0, 4.0],
            [0.0, 3.0],
            [0.0, 1.0],
        ]
    )
    Qc = Q.copy()
    # 1) global max 5 in column 0, first row 1, t0 = 2 -> Z[1:3] = 0, block rows 1, 2
    # 2) column 1 left: [0, -, -, 4, 3, 1] -> row 3, t1 = 3 -> Z[3:6] = 1
    np.testing.assert_array_equal(ref_gaps(Q, [2, 3]), [-1, 0, 0, 1, 1, 1])
    np.testing.assert_array_equal(Q, Qc)  # input untouched


def test_gaps_stops_at_labelled_and_at_end():
    Q = np.array(
        [
            [0.0, 1.0, 0.0],
            [0.0, 8.0, 0.0],
            [0.0, 8.0, 0.0],
            [9.0, 8.0, 0.0],
            [9.0, 0.0, 1.0],
            [0.0, 0.0, 2.0],
            [0.0, 0.0, 6.0],
        ]
    )
    # 1) 9 in column 0 at row 3, t0 = 2 -> Z[3:5] = 0
    # 2) column 1 left [1, 8, 8, -, -, 0, 0] -> row 1, t1 = 4, stops at labelled row 3
    #    -> Z[1:3] = 1
    # 3) column 2 left [0, -, -, -, -, 2, 6] -> row 6, t2 = 3, stops at T -> Z[6:7] = 2
    np.testing.assert_array_equal(ref_gaps(Q, [2, 4, 3]), [-1, 1, 1, 0, 0, -1, 2])


def test_gaps_column_fully_blocked_is_skipped():
    Q = np.array([[5.0, 4.0, 0.0], [5.0, 4.0, 1.0], [0.0, 0.0, 0.0]])
    # 1) column 0, row 0, t0 = 2 -> Z[0:2] = 0; rows 0, 1 blocked
    # 2) global max now 0 at row 2 in columns 1 and 2 -> column 1 (first) -> Z[2] = 1
    # 3) column 2 is all -inf: loop ends
    np.testing.assert_array_equal(ref_gaps(Q, [2, 3, 3]), [0, 0, 1])


def test_gaps_ties_first_column_first_row():
    Q = np.array([[1.0, 2.0, 2.0], [1.0, 2.0, 2.0], [2.0, 2.0, 2.0], [0.0, 0.0, 0.0]])
    # 1) global max 2 first in column 0 (row 2), t0 = 1 -> Z[2] = 0
    # 2) column 1 left [2, 2, -, 0] -> first row 0, t1 = 2 -> Z[0:2] = 1
    # 3) column 2 left [-, -, -, 0] -> row 3 -> Z[3] = 2
    np.testing.assert_array_equal(ref_gaps(Q, [1, 2, 1]), [1, 1, 0, 2])


def test_gaps_each_subtask_at_most_once_and_runs_bounded():
    rng = np.random.default_rng(4)
    for _ in range(50):
        T, M = rng.integers(1, 15), rng.integers(1, 5)
        lengths = [int(rng.integers(1, T + 1)) for _ in range(M)]
        curves = [rng.normal(size=T - t + 1) for t in lengths]
        Q = ref_scores_from_curves(curves, T)
        Z = ref_gaps(Q, lengths)
        for i in range(M):
            runs = [r for r in ref_runs(Z) if r[0] == i]
            assert len(runs) <= 1
            if runs:
                assert runs[0][2] - runs[0][1] <= lengths[i]
        # with random data every decision has a positive margin
        assert np.all(ref_margin_gaps(Q, lengths, curves) > 0)


def test_margin_gaps_by_hand():
    T = 4
    lengths = [2, 2]
    curves = [np.array([1.0, 3.0, 2.5]), np.array([2.0, 0.0, 0.0])]
    Q = ref_scores_from_curves(curves, T)
    # Q col0 = [1, 3, 3, 2.5], col1 = [2, 2, 0, 0]
    np.testing.assert_array_equal(Q[:, 0], [1, 3, 3, 2.5])
    np.testing.assert_array_equal(ref_gaps(Q, lengths), [1, 0, 0, -1])
    # 1) column 0 (3 vs column 1's 2: margin 1); row: window 1 (first free row 1) beats
    #    window 2 (first free row 2, value 2.5: margin 0.5) and window 0 (row 0: margin 2)
    # 2) column 1 is the only live column (inf); rows 1, 2 are blocked: window 0 of
    #    curve 1 starts at free row 0 (chosen), window 1 covers no free row, window 2's
    #    first free row is 3 (value 0 vs 2: margin 2)
    np.testing.assert_array_equal(ref_margin_gaps(Q, lengths, curves), [1.0, 0.5, np.inf, 2.0])


def test_margin_gaps_flags_constant_curve():
    T = 5
    curves = [np.zeros(4)]  # every window ties: which row is first is rounding-dependent
    Q = ref_scores_from_curves(curves, T)
    np.testing.assert_array_equal(ref_gaps(Q, [2]), [0, 0, -1, -1, -1])
    assert ref_margin_gaps(Q, [2], curves).min() == 0.0


# ----------------------------------------------------------------------------- runs
def test_runs():
    assert ref_runs(np.array([-1, 0, 0, 1, 1, 1, -1])) == [
        (-1, 0, 1),
        (0, 1, 3),
        (1, 3, 6),
        (-1, 6, 7),
    ]
    assert ref_runs(np.array([2])) == [(2, 0, 1)]
