"""pfcs.preprocess: Savitzky-Golay and spline smoothing, and the CLI smoothing specs."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pfcs import preprocess

scipy_signal = pytest.importorskip("scipy.signal")
scipy_interpolate = pytest.importorskip("scipy.interpolate")


def quadratic(T: int, coeffs=((0.3, -1.2, 2.5), (-4.0, 0.5, 0.01))) -> np.ndarray:
    t = np.linspace(-1.0, 2.0, T)
    return np.stack([a + b * t + c * t**2 for a, b, c in coeffs], axis=1)


# ----------------------------------------------------------------------------- savgol
@pytest.mark.parametrize("window", [3, 5, 51, 301])
def test_savgol_reproduces_quadratic_exactly_including_edges(window):
    X = quadratic(1000)
    Y = preprocess.savgol(X, window=window, order=2)
    assert Y.shape == X.shape and Y.dtype == np.float64
    np.testing.assert_allclose(Y, X, rtol=0, atol=1e-9)


def test_savgol_default_is_the_papers_301_2():
    X = quadratic(700) + np.random.default_rng(0).normal(0, 0.01, (700, 2))
    np.testing.assert_array_equal(
        preprocess.savgol(X), scipy_signal.savgol_filter(X, 301, 2, axis=0, mode="interp")
    )


def test_savgol_window_equal_to_length_is_allowed():
    X = quadratic(301)
    np.testing.assert_allclose(preprocess.savgol(X, 301, 2), X, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    coeffs=st.lists(st.floats(-10, 10), min_size=3, max_size=3),
    half=st.integers(2, 40),
    extra=st.integers(0, 100),
)
def test_savgol_exact_for_any_quadratic(coeffs, half, extra):
    window = 2 * half + 1
    T = window + extra
    t = np.linspace(0.0, 1.0, T)
    x = coeffs[0] + coeffs[1] * t + coeffs[2] * t**2
    np.testing.assert_allclose(preprocess.savgol(x, window, 2), x, atol=1e-8 * (1 + np.abs(coeffs).max()))


def test_savgol_order_one_is_exact_for_lines_but_not_parabolas():
    t = np.linspace(0, 1, 200)
    np.testing.assert_allclose(preprocess.savgol(3 * t - 1, 21, 1), 3 * t - 1, atol=1e-12)
    assert np.abs(preprocess.savgol(t**2, 21, 1) - t**2).max() > 1e-4


def test_savgol_reduces_noise_variance():
    rng = np.random.default_rng(42)
    noise = rng.normal(0.0, 1.0, (5000, 3))
    smoothed = preprocess.savgol(noise, 301, 2)
    ratio = smoothed.var(axis=0) / noise.var(axis=0)
    assert np.all(ratio < 0.05), ratio
    # and it keeps the signal: noisy quadratic gets closer to the truth
    X = quadratic(5000)
    err_before = np.abs((X + 0.05 * noise[:, :2]) - X).mean()
    err_after = np.abs(preprocess.savgol(X + 0.05 * noise[:, :2]) - X).mean()
    assert err_after < err_before / 5


def test_savgol_smooths_each_dimension_independently():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(400, 3))
    Y = preprocess.savgol(X, 31, 2)
    for j in range(3):
        np.testing.assert_allclose(Y[:, j], preprocess.savgol(X[:, j], 31, 2))


def test_savgol_1d_in_1d_out_and_input_untouched():
    x = np.random.default_rng(3).normal(size=100)
    before = x.copy()
    y = preprocess.savgol(x, 11, 2)
    assert y.shape == (100,)
    np.testing.assert_array_equal(x, before)
    y2 = preprocess.savgol(x.tolist(), 11, 2)  # lists are accepted
    np.testing.assert_array_equal(y, y2)


def test_savgol_padding_modes_allow_windows_longer_than_data():
    X = quadratic(50)
    Y = preprocess.savgol(X, 101, 2, mode="nearest")
    assert Y.shape == X.shape and np.all(np.isfinite(Y))


@pytest.mark.parametrize(
    "kwargs, fragments",
    [
        (dict(window=300), ["odd", "300", "301", "299"]),
        (dict(window=4, order=2), ["odd", "5"]),
        (dict(window=3, order=3), ["larger than the polynomial order", "5"]),
        (dict(window=1, order=2), ["larger than the polynomial order"]),
        (dict(window=0), ["odd positive"]),
        (dict(window=5.0), ["odd positive integer"]),
        (dict(order=-1), ["non-negative"]),
        (dict(mode="reflect"), ["interp", "mirror"]),
    ],
)
def test_savgol_bad_parameters(kwargs, fragments):
    with pytest.raises(ValueError) as exc:
        preprocess.savgol(quadratic(1000), **kwargs)
    for f in fragments:
        assert f in str(exc.value)


def test_savgol_window_longer_than_data_says_which_and_suggests():
    with pytest.raises(ValueError) as exc:
        preprocess.savgol(quadratic(100), 301, 2)
    msg = str(exc.value)
    assert "301" in msg and "100 samples" in msg and "window=99" in msg
    with pytest.raises(ValueError, match="window=101"):
        preprocess.savgol(quadratic(101), 301, 2)
    with pytest.raises(ValueError, match="too short for order 2"):
        preprocess.savgol(np.zeros(2), 301, 2)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_savgol_rejects_non_finite(bad):
    X = quadratic(400)
    X[17, 1] = bad
    with pytest.raises(ValueError) as exc:
        preprocess.savgol(X, 11, 2)
    assert "non-finite" in str(exc.value) and "sample 17, dimension 1" in str(exc.value)


@pytest.mark.parametrize("X", [np.zeros((10, 2, 2)), np.zeros((0, 3)), np.float64(3.0), [["a", "b"]]])
def test_savgol_rejects_bad_arrays(X):
    with pytest.raises(ValueError, match="savgol"):
        preprocess.savgol(X, 3, 1)


def test_missing_scipy_gives_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "scipy", None)
    with pytest.raises(ImportError, match=r"pip install pfcs\[preprocess\]"):
        preprocess.savgol(quadratic(50), 5, 2)
    with pytest.raises(ImportError, match=r"pip install pfcs\[preprocess\]"):
        preprocess.spline(quadratic(50))


# ----------------------------------------------------------------------------- spline
def test_spline_interpolating_keeps_samples():
    X = np.random.default_rng(0).normal(size=(60, 3))
    Y = preprocess.spline(X, smoothing=0)
    assert Y.shape == X.shape
    np.testing.assert_allclose(Y, X, atol=1e-10)


def test_spline_resampling_reproduces_a_cubic():
    t = np.linspace(0, 1, 40)
    X = np.c_[t**3 - 2 * t, 1 + t**2]
    Y = preprocess.spline(X, num=97, smoothing=0)
    u = np.linspace(0, 1, 97)
    np.testing.assert_allclose(Y, np.c_[u**3 - 2 * u, 1 + u**2], atol=1e-10)


def test_spline_default_smoothing_is_scipys():
    rng = np.random.default_rng(5)
    x = np.sin(np.linspace(0, 6, 200)) * 10 + rng.normal(0, 1, 200)
    u = np.linspace(0, 1, 200)
    expected = scipy_interpolate.UnivariateSpline(u, x)(u)
    np.testing.assert_allclose(preprocess.spline(x), expected)
    assert preprocess.spline(x).shape == (200,)


def test_spline_smoothing_reduces_noise():
    rng = np.random.default_rng(7)
    T = 500
    u = np.linspace(0, 1, T)
    clean = np.c_[np.sin(2 * np.pi * u), np.cos(2 * np.pi * u)]
    sigma = 0.05
    noisy = clean + rng.normal(0, sigma, clean.shape)
    Y = preprocess.spline(noisy, smoothing=T * sigma**2)
    assert np.abs(Y - clean).mean() < np.abs(noisy - clean).mean() / 2


def test_spline_too_few_samples():
    with pytest.raises(ValueError) as exc:
        preprocess.spline(np.zeros((3, 2)))
    assert "at least 4 samples" in str(exc.value) and "got 3" in str(exc.value)
    assert preprocess.spline(np.arange(3.0), k=2, smoothing=0).shape == (3,)
    with pytest.raises(ValueError, match="one sample"):
        preprocess.spline(np.zeros(1), k=1)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(num=0), "num must be a positive integer"),
        (dict(num=2.5), "num must be a positive integer"),
        (dict(smoothing=-1.0), "non-negative"),
        (dict(smoothing="lots"), "non-negative number"),
        (dict(k=6), "from 1 to 5"),
    ],
)
def test_spline_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        preprocess.spline(np.zeros((20, 2)), **kwargs)


def test_spline_rejects_non_finite():
    x = np.zeros(20)
    x[3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        preprocess.spline(x)


# ----------------------------------------------------------------------------- parse_smoothing
@pytest.mark.parametrize(
    "spec, kind, params, canonical",
    [
        ("none", "none", {}, "none"),
        ("  NONE ", "none", {}, "none"),
        ("savgol", "savgol", dict(window=301, order=2), "savgol:301:2"),
        ("savgol:51", "savgol", dict(window=51, order=2), "savgol:51:2"),
        ("savgol:301:2", "savgol", dict(window=301, order=2), "savgol:301:2"),
        ("Savgol:7:3", "savgol", dict(window=7, order=3), "savgol:7:3"),
        ("spline", "spline", {}, "spline"),
        ("spline:200", "spline", dict(num=200), "spline:200"),
        ("spline:200:0.5", "spline", dict(num=200, smoothing=0.5), "spline:200:0.5"),
        ("spline::0.5", "spline", dict(smoothing=0.5), "spline::0.5"),
    ],
)
def test_parse_smoothing_forms(spec, kind, params, canonical):
    f = preprocess.parse_smoothing(spec)
    assert callable(f)
    assert f.kind == kind and f.params == params and f.spec == canonical
    assert preprocess.parse_smoothing(f.spec) == f  # the canonical form round-trips


def test_parsed_smoothers_do_what_they_say():
    rng = np.random.default_rng(11)
    X = quadratic(400) + rng.normal(0, 0.1, (400, 2))
    np.testing.assert_array_equal(preprocess.parse_smoothing("savgol:31:2")(X), preprocess.savgol(X, 31, 2))
    np.testing.assert_array_equal(preprocess.parse_smoothing("savgol")(X), preprocess.savgol(X))
    np.testing.assert_array_equal(preprocess.parse_smoothing("spline:50")(X), preprocess.spline(X, num=50))
    assert preprocess.parse_smoothing("spline:50")(X).shape == (50, 2)
    out = preprocess.parse_smoothing("none")(X)
    np.testing.assert_array_equal(out, X)
    assert out is not X


@pytest.mark.parametrize(
    "spec, reason",
    [
        ("gauss", "unknown method 'gauss'"),
        ("savgol:abc", "WINDOW must be an integer"),
        ("savgol:300", "odd"),
        ("savgol:5:5", "larger than the polynomial order"),
        ("savgol:5:2:1", "at most two"),
        ("spline:0", "NUM must be a positive"),
        ("spline:x", "NUM must be an integer"),
        ("spline:10:-1", "non-negative"),
        ("none:3", "unknown method"),
        ("", "unknown method"),
    ],
)
def test_parse_smoothing_errors_list_valid_forms(spec, reason):
    with pytest.raises(ValueError) as exc:
        preprocess.parse_smoothing(spec)
    msg = str(exc.value)
    assert reason in msg
    assert "valid forms" in msg
    for form in ("none", "savgol:WINDOW:ORDER", "spline:NUM"):
        assert form in msg


def test_parse_smoothing_rejects_non_strings():
    with pytest.raises(ValueError, match="must be a string"):
        preprocess.parse_smoothing(301)  # type: ignore[arg-type]


def test_window_is_checked_against_data_when_called():
    f = preprocess.parse_smoothing("savgol:301:2")
    with pytest.raises(ValueError, match="longer than the data"):
        f(np.zeros((100, 3)))


def test_gcv_smoothing_needs_no_parameter_and_removes_noise():
    from pfcs.preprocess import gcv, parse_smoothing

    t = np.linspace(0, 1, 400)
    clean = np.c_[np.sin(6 * t), np.cos(3 * t)]
    noisy = clean + np.random.default_rng(4).normal(0, 0.05, clean.shape)
    out = gcv(noisy)
    assert out.shape == noisy.shape
    assert np.abs(out - clean).mean() < 0.5 * np.abs(noisy - clean).mean()
    np.testing.assert_allclose(gcv(clean[:, 0]), gcv(clean)[:, 0], rtol=0, atol=1e-12)
    sm = parse_smoothing(" GCV ")
    assert sm.spec == "gcv" and sm.kind == "gcv"
    np.testing.assert_array_equal(sm(noisy), out)
    with pytest.raises(ValueError, match="no numbers"):
        parse_smoothing("gcv:3")
    with pytest.raises(ValueError, match="at least 5"):
        gcv(np.zeros((4, 2)))
