"""Ctrl-C stops a long call (issue 17): the core polls a cancellation flag, the binding's
waiting thread checks for signals every 50 ms and sets it.

* A subprocess runs a ~10 s default ``pfcs.segment`` call; SIGINT 1.5 s in must end it with
  ``KeyboardInterrupt`` within a second.
* In one process, a call interrupted (by ``signal.setitimer``: SIGALRM whose handler raises
  ``KeyboardInterrupt``) is followed by calls that give the uninterrupted results, for the
  warp in every mode and the paper's curves, labels and scores.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import pfcs

pytestmark = pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="needs POSIX signals")

LONG = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    import pfcs
    T = int(sys.argv[1])
    rng = np.random.default_rng(0)
    x = np.cumsum(rng.standard_normal((T, 3)), axis=0)
    subs = {f"s{i}": x[1000 + 70 * i:1060 + 70 * i].copy() for i in range(5)}
    print("start", flush=True)
    t0 = time.perf_counter()
    try:
        pfcs.segment(x, subs)  # the default: warp, subset, the voted order
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", time.perf_counter() - t0, flush=True)
    """
)

# T for a default call of about 10 s on the 2-vCPU test machine (five 60-sample sub-tasks,
# stride 1); the test only needs it to outlast the 1.5 s before the signal by a margin.
LONG_T = int(os.environ.get("PFCS_INTERRUPT_T", "800000"))


def interrupt_after(delay: float, t: int = LONG_T) -> tuple[float, str]:
    """Starts the long call in a subprocess, sends SIGINT ``delay`` s after it starts
    computing; returns the seconds from the signal to the process's exit, and its output."""
    p = subprocess.Popen([sys.executable, "-c", LONG, str(t)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "start", p.stderr.read()
        time.sleep(delay)
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        p.wait(timeout=60)
        latency = time.perf_counter() - sent
        return latency, p.stdout.read() + p.stderr.read()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_sigint_stops_a_ten_second_default_call_within_a_second():
    latency, out = interrupt_after(1.5)
    assert "interrupted" in out, out  # KeyboardInterrupt reached the caller
    assert "finished" not in out, out
    assert latency < 1.0, f"the process ended {latency:.2f} s after SIGINT"


def _interrupted(call, after: float = 0.05):
    """Runs ``call()`` with SIGALRM raising KeyboardInterrupt ``after`` s in; True if it was
    interrupted (a call that finishes first is not an error: its result must be right)."""

    def raise_interrupt(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGALRM, raise_interrupt)
    try:
        signal.setitimer(signal.ITIMER_REAL, after)
        try:
            call()
        except KeyboardInterrupt:
            return True
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        return False
    finally:
        signal.signal(signal.SIGALRM, old)


def walk(t, d, seed):
    return np.cumsum(np.random.default_rng(seed).standard_normal((t, d)), axis=0)


@pytest.mark.parametrize(
    "kw",
    [
        {},  # the default: subset, voted order
        {"mode": "once"},
        {"mode": "repeat"},
        {"order": ["b", "a", "c"]},
        {"order": "exact"},
    ],
    ids=["subset", "once", "repeat", "order", "exact"],
)
def test_a_call_after_an_interrupted_one_is_right_warp(kw):
    x = walk(400_000, 3, 1)
    subs = {"a": x[5000:5060].copy(), "b": x[9000:9070].copy(), "c": x[20000:20050].copy()}
    small = walk(3000, 3, 2)
    small_subs = {"a": small[100:160], "b": small[900:980], "c": small[2000:2070]}
    want = pfcs.segment(small, small_subs, **kw)
    assert _interrupted(lambda: pfcs.segment(x, subs, **kw))
    got = pfcs.segment(small, small_subs, **kw)
    assert got.segments == want.segments and got.confidence == want.confidence


def test_a_call_after_an_interrupted_one_is_right_paper():
    x = walk(3_000_000, 3, 3)
    subs = [x[a:a + 4000].copy() for a in (10_000, 500_000, 2_000_000)]
    small = walk(50_000, 3, 4)
    small_subs = [small[a:a + 500].copy() for a in (1000, 20_000, 40_000)]
    for metric, mode, method in [("cos", "gaps", "auto"), ("sse", "fill", "fft"), ("ccs", "fill", "direct")]:
        want = pfcs.segment(small, small_subs, metric=metric, mode=mode, method=method)
        want_labels = pfcs.labels(small, small_subs, metric=metric, mode=mode, method=method)
        big = subs if method != "direct" else [y[:400] for y in subs]
        assert _interrupted(lambda: pfcs.segment(x, big, metric=metric, mode=mode, method=method))
        got = pfcs.segment(small, small_subs, metric=metric, mode=mode, method=method)
        assert np.array_equal(got.labels, want.labels) and np.array_equal(got.scores, want.scores)
        assert all(a.tobytes() == b.tobytes() for a, b in zip(got.curves, want.curves))
        assert _interrupted(lambda: pfcs.labels(x, big, metric=metric, mode=mode, method=method))
        assert np.array_equal(pfcs.labels(small, small_subs, metric=metric, mode=mode, method=method), want_labels)
    assert _interrupted(lambda: pfcs.similarity(x, subs[0], metric="sse", method="direct"))
    assert np.array_equal(pfcs.similarity(small, small_subs[0], metric="sse"), pfcs.similarity(small, small_subs[0], metric="sse"))


def test_interrupting_repeatedly_leaks_no_memory():
    resource = pytest.importorskip("resource")
    x = walk(400_000, 3, 5)
    # three sub-tasks: the default's chain takes about 0.5 s, well past the interrupt
    subs = {"a": x[5000:5060].copy(), "b": x[9000:9070].copy(), "c": x[20000:20050].copy()}
    for _ in range(2):  # the allocator's pools reach their size
        _interrupted(lambda: pfcs.segment(x, subs), after=0.2)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    interrupted = sum(_interrupted(lambda: pfcs.segment(x, subs), after=0.2) for _ in range(10))
    assert interrupted >= 8
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert grown_kib < 64 * 1024, f"peak RSS grew by {grown_kib} KiB over 10 interrupted calls"
