"""Several streams, each on its own clock, put on one clock (the streams of a robot
recording, read with :func:`pfcs.io.bags.load_bag`, or any ``(times, values)`` pairs)."""

from __future__ import annotations

from typing import Any, Dict, Iterable, Mapping, Optional, Tuple

import numpy as np

__all__ = ["align"]


def align(
    streams: Mapping[str, Tuple[Any, Any]],
    rate: Optional[float] = None,
    reference: Optional[str] = None,
    *,
    discrete: Iterable[str] = (),
) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    """Put several streams on one clock.

    Parameters
    ----------
    streams : mapping name -> (times, values)
        Each ``times`` is 1-D (seconds, any order; sorted here), ``values`` has one row
        per time stamp (1-D values are one column).
    rate : float, optional
        A regular clock of ``rate`` samples per second, starting at the latest first time
        stamp of the streams.
    reference : str, optional
        Use the time stamps of this stream instead. Default (neither given): the stream
        with the most samples.
    discrete : iterable of str
        Streams held at their previous value instead of interpolated. Streams of integer
        or boolean dtype are always discrete.

    Returns
    -------
    times : numpy.ndarray, float64, shape (N,)
        The common clock, restricted to the span that every stream covers (no
        extrapolation).
    values : dict name -> numpy.ndarray, shape (N, d)

    Notes
    -----
    *Continuous* channels are interpolated linearly between the two neighbouring
    samples, per column (orientation quaternions too, component by component: fine
    when the sampling is fast relative to the rotation, renormalise if you need unit
    quaternions). *Discrete* channels (gripper open/closed, a mode, a label) take the
    value of the last sample at or before each time (previous-value hold, never a value
    between two states). Where a stream repeats a time stamp, its last sample counts.
    Samples of the reference stream are kept exactly.
    """
    if not isinstance(streams, Mapping) or not streams:
        raise ValueError("streams must be a non-empty mapping name -> (times, values).")
    if rate is not None and reference is not None:
        raise ValueError("give rate= or reference=, not both.")
    discrete = set(discrete)
    unknown = discrete - set(streams)
    if unknown:
        raise ValueError(f"discrete names {sorted(unknown)} are not streams; streams: {list(streams)}.")
    clean: Dict[str, Tuple[np.ndarray, np.ndarray]] = {}
    for name, item in streams.items():
        try:
            t, X = item
        except (TypeError, ValueError):
            raise ValueError(f"stream {name!r} must be a (times, values) pair.") from None
        t = np.asarray(t, dtype=np.float64)
        X = np.asarray(X)
        if t.ndim != 1:
            raise ValueError(f"stream {name!r}: times must be 1-D, got shape {t.shape}.")
        if X.ndim == 1:
            X = X[:, None]
        if X.ndim != 2 or len(X) != len(t):
            raise ValueError(
                f"stream {name!r}: values of shape {X.shape} do not match {len(t)} time stamps "
                "(expected one row per time stamp)."
            )
        if len(t) == 0:
            raise ValueError(f"stream {name!r} is empty.")
        if not np.isfinite(t).all():
            raise ValueError(f"stream {name!r}: times contain NaN or inf.")
        if X.dtype.kind not in "biuf":
            raise TypeError(f"stream {name!r}: values must be numeric, got dtype {X.dtype}.")
        order = np.argsort(t, kind="stable")
        t, X = t[order], X[order]
        last = np.r_[t[1:] != t[:-1], True]  # keep the last of repeated stamps
        clean[name] = (t[last], X[last])

    start = max(t[0] for t, _ in clean.values())
    stop = min(t[-1] for t, _ in clean.values())
    if start > stop:
        spans = ", ".join(f"{n} [{t[0]:.9g}, {t[-1]:.9g}]" for n, (t, _) in clean.items())
        raise ValueError(f"the streams do not overlap in time: {spans}.")

    if rate is not None:
        if not (isinstance(rate, (int, float, np.integer, np.floating)) and np.isfinite(rate) and rate > 0):
            raise ValueError(f"rate must be a positive number of samples per second, got {rate!r}.")
        n = int(np.floor((stop - start) * rate + 1e-9)) + 1
        clock = start + np.arange(n, dtype=np.float64) / float(rate)
    else:
        if reference is None:
            reference = max(clean, key=lambda k: len(clean[k][0]))
        if reference not in clean:
            raise ValueError(f"reference {reference!r} is not a stream; streams: {list(clean)}.")
        tr = clean[reference][0]
        clock = tr[(tr >= start) & (tr <= stop)]

    out: Dict[str, np.ndarray] = {}
    for name, (t, X) in clean.items():
        if name in discrete or X.dtype.kind in "biu":
            idx = np.searchsorted(t, clock, side="right") - 1
            out[name] = np.ascontiguousarray(X[np.clip(idx, 0, len(t) - 1)])
        elif name == reference and rate is None:
            keep = (t >= start) & (t <= stop)
            out[name] = np.ascontiguousarray(X[keep].astype(np.float64, copy=False))
        else:
            Xf = X.astype(np.float64, copy=False)
            if len(t) == 1:
                out[name] = np.repeat(Xf, len(clock), axis=0)
            else:
                out[name] = np.column_stack([np.interp(clock, t, Xf[:, j]) for j in range(Xf.shape[1])])
    return clock, out
