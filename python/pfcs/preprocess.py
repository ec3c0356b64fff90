"""Optional preprocessing: smoothing and resampling of demonstrations.

These steps are *outside* the parameter-free core of the method (see SPEC.md,
"Preprocessing used in the paper"); they have parameters, which the paper chose
by hand:

* :func:`savgol` -- Savitzky-Golay smoothing per dimension. The paper used window
  301 and polynomial order 2 on the table-setting data, applied to the full task
  and to every sub-task.
* :func:`spline` -- smoothing and resampling with univariate splines (used on the
  handwriting data).
* :func:`parse_smoothing` -- turn a command-line string such as ``"savgol:301:2"``
  into one of the above.

SciPy is needed (``pip install pfcs[preprocess]``); it is imported only when a
function here is called, so ``import pfcs`` works without it.
"""

from __future__ import annotations

import functools
import numbers
from typing import Any, Callable, Optional

import numpy as np

__all__ = ["savgol", "spline", "gcv", "parse_smoothing", "Smoother", "SMOOTHING_FORMS"]

#: Valid forms of a smoothing specification accepted by :func:`parse_smoothing`.
SMOOTHING_FORMS = (
    "none                      no smoothing",
    "savgol                    Savitzky-Golay, window 301, order 2 (the paper's choice)",
    "savgol:WINDOW             Savitzky-Golay, odd WINDOW, order 2",
    "savgol:WINDOW:ORDER       Savitzky-Golay, odd WINDOW > ORDER >= 0",
    "spline                    univariate spline, SciPy's default smoothing, same length",
    "spline:NUM                univariate spline resampled to NUM samples",
    "spline:NUM:S              ... with smoothing factor S (NUM may be empty: 'spline::0.01')",
    "gcv                       smoothing spline, strength chosen by generalised cross-validation (no parameter)",
)


def _require_scipy(what: str) -> Any:
    try:
        import scipy  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"pfcs.preprocess.{what} needs SciPy, which is not installed. "
            "Install it with `pip install pfcs[preprocess]` (or `pip install scipy`)."
        ) from exc
    return scipy


def _as_signal(X: Any, func: str) -> np.ndarray:
    """Validate and convert input to a float64 array of shape (T,) or (T, d)."""
    try:
        A = np.asarray(X, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{func}: X must be a numeric array of shape (T,) or (T, d); "
            f"could not convert it to float64 ({exc})."
        ) from exc
    if A.ndim not in (1, 2):
        raise ValueError(
            f"{func}: X must have shape (T,) or (T, d) (rows are samples), got an array "
            f"with shape {A.shape}. Reshape it, e.g. X.reshape(len(X), -1)."
        )
    if A.shape[0] == 0 or A.size == 0:
        raise ValueError(f"{func}: X is empty (shape {A.shape}); it needs at least one sample.")
    if not np.all(np.isfinite(A)):
        bad = np.argwhere(~np.isfinite(A))[0]
        where = f"sample {bad[0]}" + (f", dimension {bad[1]}" if A.ndim == 2 else "")
        n_bad = int(np.count_nonzero(~np.isfinite(A)))
        raise ValueError(
            f"{func}: X contains {n_bad} non-finite value(s) (NaN or inf), first at {where}. "
            "Remove or interpolate them before smoothing (e.g. with numpy.interp)."
        )
    return A


def _is_int(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def _check_savgol_params(window: Any, order: Any) -> None:
    if not _is_int(window):
        raise ValueError(f"savgol: window must be an odd positive integer, got {window!r}.")
    if not _is_int(order) or order < 0:
        raise ValueError(f"savgol: order must be a non-negative integer, got {order!r}.")
    if window < 1:
        raise ValueError(f"savgol: window must be an odd positive integer, got {window}.")
    if window % 2 == 0:
        raise ValueError(
            f"savgol: window must be odd, got {window}; use {window + 1} or {window - 1}."
        )
    if window <= order:
        suggestion = order + 1 if (order + 1) % 2 == 1 else order + 2
        raise ValueError(
            f"savgol: window ({window}) must be larger than the polynomial order ({order}); "
            f"use a window of at least {suggestion}, or a lower order."
        )


def savgol(X: Any, window: int = 301, order: int = 2, *, mode: str = "interp") -> np.ndarray:
    """Savitzky-Golay smoothing of each dimension (column) of a demonstration.

    A thin, validated wrapper around :func:`scipy.signal.savgol_filter` along
    axis 0 (time). The paper smoothed the table-setting data with
    ``window=301, order=2``, applied to the full task and to every sub-task.

    Parameters
    ----------
    X : array_like, shape (T,) or (T, d)
        Demonstration; rows are samples, columns are dimensions. Must be finite.
    window : int, default 301
        Window length in samples. Must be odd, larger than `order`, and (for the
        default ``mode="interp"``) no longer than the data, ``window <= T``.
    order : int, default 2
        Order of the polynomial fitted in each window (``0 <= order < window``).
    mode : str, default "interp"
        Edge handling, passed to :func:`scipy.signal.savgol_filter`. The default,
        SciPy's default ``"interp"``, fits one polynomial of degree `order` to
        the first (and last) `window` samples and evaluates it for the first (and
        last) ``window // 2`` samples, so no padding values are invented. Other
        choices: ``"mirror"``, ``"nearest"``, ``"constant"``, ``"wrap"`` (these pad
        the signal; they allow any window length).

    Returns
    -------
    numpy.ndarray
        float64 array with the same shape as `X`.

    Raises
    ------
    ValueError
        For an even window, ``window <= order``, a window longer than the data
        (with ``mode="interp"``; the message suggests the longest usable window),
        input that is not 1-D/2-D, empty or non-finite, or an unknown mode.
    ImportError
        If SciPy is not installed (``pip install pfcs[preprocess]``).

    Notes
    -----
    A Savitzky-Golay filter reproduces any polynomial of degree <= `order`
    exactly (also at the edges with ``mode="interp"``).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 500)
    >>> Y = savgol(np.c_[t**2, 1 - t], window=51, order=2)
    >>> bool(np.allclose(Y, np.c_[t**2, 1 - t]))
    True
    """
    _check_savgol_params(window, order)
    valid_modes = ("interp", "mirror", "nearest", "constant", "wrap")
    if mode not in valid_modes:
        raise ValueError(f"savgol: mode must be one of {', '.join(valid_modes)}; got {mode!r}.")
    A = _as_signal(X, "savgol")
    T = A.shape[0]
    if mode == "interp" and window > T:
        longest = T if T % 2 == 1 else T - 1
        if longest > order:
            hint = f"use window={longest} (the longest odd window that fits) or less"
        else:
            hint = (
                f"the data is too short for order {order}; use a lower order "
                "(order < window <= T) or skip smoothing"
            )
        raise ValueError(
            f"savgol: window ({window}) is longer than the data ({T} samples); {hint}, "
            "or pass mode='mirror' / 'nearest' to pad the edges."
        )
    _require_scipy("savgol")
    from scipy.signal import savgol_filter

    out = savgol_filter(A, window_length=window, polyorder=order, axis=0, mode=mode)
    return np.ascontiguousarray(out, dtype=np.float64)


def spline(
    X: Any,
    num: Optional[int] = None,
    smoothing: Optional[float] = None,
    *,
    k: int = 3,
) -> np.ndarray:
    """Smooth and resample a demonstration with univariate splines.

    Each dimension is fitted by :class:`scipy.interpolate.UnivariateSpline` over
    a normalised time parameter ``u = linspace(0, 1, T)`` (uniform sampling is
    assumed) and evaluated at ``linspace(0, 1, num)``. This is the kind of
    smoothing and resampling the paper applied to the handwriting data.

    Parameters
    ----------
    X : array_like, shape (T,) or (T, d)
        Demonstration; rows are samples. Must be finite, with ``T >= k + 1``.
    num : int, optional
        Number of output samples (>= 1). Default: the input length ``T``.
    smoothing : float, optional
        The spline's smoothing factor ``s`` (>= 0): knots are added until
        ``sum((y - spline(u))**2) <= s`` per dimension. ``0`` interpolates the
        samples exactly. Default ``None`` is SciPy's default, ``s = T``, which
        assumes noise of standard deviation about 1 in the units of `X`; for data
        in metres that usually gives a single cubic polynomial per dimension, so
        pass a value matched to your noise level (about ``T * sigma**2``).
    k : int, default 3
        Spline degree, ``1 <= k <= 5``.

    Returns
    -------
    numpy.ndarray
        float64 array of shape ``(num,)`` for 1-D input or ``(num, d)``.

    Raises
    ------
    ValueError
        For fewer than ``k + 1`` samples, a bad `num`, `smoothing` or `k`, or
        input that is not 1-D/2-D, empty or non-finite.
    ImportError
        If SciPy is not installed (``pip install pfcs[preprocess]``).

    Examples
    --------
    >>> import numpy as np
    >>> X = np.c_[np.linspace(0, 1, 100), np.linspace(0, 2, 100)]
    >>> spline(X, num=11, smoothing=0).shape
    (11, 2)
    """
    if not _is_int(k) or not 1 <= k <= 5:
        raise ValueError(f"spline: the degree k must be an integer from 1 to 5, got {k!r}.")
    A = _as_signal(X, "spline")
    T = A.shape[0]
    if num is None:
        num = T
    if not _is_int(num) or num < 1:
        raise ValueError(f"spline: num must be a positive integer (samples out), got {num!r}.")
    if smoothing is not None:
        try:
            smoothing = float(smoothing)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"spline: smoothing must be a non-negative number or None, got {smoothing!r}."
            ) from exc
        if not np.isfinite(smoothing) or smoothing < 0:
            raise ValueError(
                f"spline: smoothing must be a non-negative finite number or None, got {smoothing}."
            )
    if T < k + 1:
        raise ValueError(
            f"spline: a degree-{k} spline needs at least {k + 1} samples, got {T}; "
            f"use more samples or a lower degree (k={max(1, T - 1)})"
            + ("." if T >= 2 else " -- one sample cannot be fitted at all.")
        )
    _require_scipy("spline")
    from scipy.interpolate import UnivariateSpline

    u = np.linspace(0.0, 1.0, T)
    u_out = np.linspace(0.0, 1.0, num)
    cols = A.reshape(T, -1)
    out = np.empty((num, cols.shape[1]), dtype=np.float64)
    for j in range(cols.shape[1]):
        spl = UnivariateSpline(u, cols[:, j], k=k, s=smoothing)
        out[:, j] = spl(u_out)
    return out[:, 0].copy() if A.ndim == 1 else out


def gcv(X: Any) -> np.ndarray:
    """Smooth each dimension by a cubic smoothing spline whose strength is chosen by
    generalised cross-validation (:func:`scipy.interpolate.make_smoothing_spline` with
    ``lam=None``), so no window or factor is picked by hand.

    GCV estimates the noise from the data itself; on the robot recordings it chooses
    light smoothing (about half a millimetre of residual), which is what the noise is.
    Uniform sampling is assumed (the time parameter is the sample index).

    Parameters
    ----------
    X : array_like, shape (T,) or (T, d)
        Demonstration; rows are samples. Must be finite, with ``T >= 5``.

    Returns
    -------
    numpy.ndarray
        float64 array of the input's shape.

    Examples
    --------
    >>> import numpy as np
    >>> from pfcs.preprocess import gcv
    >>> t = np.linspace(0, 1, 200)
    >>> noisy = np.sin(6 * t) + np.random.default_rng(0).normal(0, 0.05, 200)
    >>> bool(np.abs(gcv(noisy) - np.sin(6 * t)).mean() < np.abs(noisy - np.sin(6 * t)).mean())
    True
    """
    A = _as_signal(X, "gcv")
    if len(A) < 5:
        raise ValueError(f"gcv: the smoothing spline needs at least 5 samples, got {len(A)}.")
    interpolate = _require_scipy("gcv").interpolate
    u = np.arange(len(A), dtype=np.float64)
    if A.ndim == 1:
        return interpolate.make_smoothing_spline(u, A)(u)
    return np.column_stack([interpolate.make_smoothing_spline(u, A[:, j])(u) for j in range(A.shape[1])])


def _identity(X: Any) -> np.ndarray:
    """No smoothing: return `X` as a float64 array (validated like the smoothers)."""
    return _as_signal(X, "none").copy()


class Smoother:
    """A callable smoothing step produced by :func:`parse_smoothing`.

    Calling it applies the step to one demonstration, ``smoother(X) -> ndarray``.

    Attributes
    ----------
    kind : str
        ``"none"``, ``"savgol"`` or ``"spline"``.
    params : dict
        Keyword arguments passed to :func:`savgol` or :func:`spline`.
    spec : str
        Canonical specification string, e.g. ``"savgol:301:2"``.
    """

    __slots__ = ("kind", "params", "_func")

    def __init__(self, kind: str, **params: Any) -> None:
        funcs = {"none": _identity, "savgol": savgol, "spline": spline, "gcv": gcv}
        if kind not in funcs:
            raise ValueError(f"unknown smoothing kind {kind!r}; valid: none, savgol, spline, gcv.")
        self.kind = kind
        self.params = dict(params)
        self._func: Callable[..., np.ndarray] = functools.partial(funcs[kind], **params)

    def __call__(self, X: Any) -> np.ndarray:
        return self._func(X)

    @property
    def spec(self) -> str:
        if self.kind in ("none", "gcv"):
            return self.kind
        if self.kind == "savgol":
            return f"savgol:{self.params['window']}:{self.params['order']}"
        num = self.params.get("num")
        s = self.params.get("smoothing")
        parts = ["spline"]
        if num is not None or s is not None:
            parts.append("" if num is None else str(num))
        if s is not None:
            parts.append(repr(s))
        return ":".join(parts)

    def __repr__(self) -> str:
        return f"Smoother({self.spec!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Smoother):
            return NotImplemented
        return self.kind == other.kind and self.params == other.params

    def __hash__(self) -> int:
        return hash((self.kind, tuple(sorted(self.params.items()))))


def _forms_message() -> str:
    return "valid forms:\n  " + "\n  ".join(SMOOTHING_FORMS)


def parse_smoothing(spec: str) -> Smoother:
    """Parse a command-line smoothing specification into a callable.

    Parameters
    ----------
    spec : str
        One of (case-insensitive, surrounding spaces ignored)::

            none                 no smoothing
            savgol               Savitzky-Golay, window 301, order 2
            savgol:WINDOW        Savitzky-Golay, odd WINDOW, order 2
            savgol:WINDOW:ORDER  Savitzky-Golay, odd WINDOW > ORDER >= 0
            spline               univariate spline, SciPy's default s, same length
            spline:NUM           spline resampled to NUM samples
            spline:NUM:S         ... with smoothing factor S (NUM may be empty)

    Returns
    -------
    Smoother
        A callable ``f(X) -> numpy.ndarray``; ``f.spec`` is the canonical form.

    Raises
    ------
    ValueError
        If `spec` is not one of the forms above or its numbers are invalid
        (the message lists the valid forms). The window length is checked
        against the data only when the smoother is called.

    Examples
    --------
    >>> parse_smoothing("savgol:301:2")
    Smoother('savgol:301:2')
    >>> parse_smoothing("spline:200").params
    {'num': 200}
    """
    if not isinstance(spec, str):
        raise ValueError(f"smoothing spec must be a string, got {type(spec).__name__}; "
                         + _forms_message())
    text = spec.strip().lower()
    parts = [p.strip() for p in text.split(":")]
    kind, args = parts[0], parts[1:]

    def bad(reason: str) -> ValueError:
        return ValueError(f"invalid smoothing spec {spec!r}: {reason}; " + _forms_message())

    def to_int(s: str, what: str) -> int:
        try:
            return int(s)
        except ValueError:
            raise bad(f"{what} must be an integer, got {s!r}") from None

    if kind == "none" and not args:
        return Smoother("none")
    if kind == "gcv":
        if args:
            raise bad("gcv takes no numbers (its strength is chosen by cross-validation)")
        return Smoother("gcv")
    if kind == "savgol":
        if len(args) > 2:
            raise bad("savgol takes at most two numbers, WINDOW and ORDER")
        window = to_int(args[0], "WINDOW") if len(args) >= 1 else 301
        order = to_int(args[1], "ORDER") if len(args) == 2 else 2
        try:
            _check_savgol_params(window, order)
        except ValueError as exc:
            raise bad(str(exc)) from None
        return Smoother("savgol", window=window, order=order)
    if kind == "spline":
        if len(args) > 2:
            raise bad("spline takes at most two values, NUM and S")
        params: dict = {}
        if len(args) >= 1 and args[0] != "":
            num = to_int(args[0], "NUM")
            if num < 1:
                raise bad(f"NUM must be a positive number of samples, got {num}")
            params["num"] = num
        if len(args) == 2:
            try:
                s = float(args[1])
            except ValueError:
                raise bad(f"S must be a number, got {args[1]!r}") from None
            if not np.isfinite(s) or s < 0:
                raise bad(f"S must be a non-negative number, got {args[1]!r}")
            params["smoothing"] = s
        return Smoother("spline", **params)
    raise bad(f"unknown method {parts[0]!r}")
