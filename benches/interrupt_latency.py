"""Ctrl-C latency (issue 17): seconds from SIGINT to the exit of a process running a long call.

A subprocess runs a long call (the default warp on T samples with five 60-sample sub-tasks,
or the paper's COS gaps on five 4000-sample sub-tasks); SIGINT is sent ``--delay`` s after
the call starts; the time until the process has exited (KeyboardInterrupt raised, caught,
the process gone) is measured ``--runs`` times. Prints each and the median.

    python benches/interrupt_latency.py [--runs 7] [--delay 1.5] [--what warp|cos]
"""

from __future__ import annotations

import argparse
import signal
import statistics
import subprocess
import sys
import textwrap
import time

CALLS = {
    "warp": ("pfcs.segment(x, {f's{i}': x[1000 + 70 * i:1060 + 70 * i].copy() for i in range(5)})", 800_000),
    "cos": ("[pfcs.segment(x, [x[a:a + 4000].copy() for a in (10, 10**5, 10**6, 2 * 10**6, 3 * 10**6)], "
            "metric='cos', mode='gaps') for _ in range(100)]", 4_000_000),
}


def once(what: str, delay: float) -> float:
    call, t = CALLS[what]
    script = textwrap.dedent(
        f"""
        import sys, numpy as np, pfcs
        x = np.cumsum(np.random.default_rng(0).standard_normal(({t}, 3)), axis=0)
        print("start", flush=True)
        try:
            {call}
        except KeyboardInterrupt:
            sys.exit(3)
        sys.exit(0)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    time.sleep(delay)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    code = p.wait(timeout=120)
    latency = time.perf_counter() - sent
    assert code == 3, f"exit code {code}: the call was not interrupted"
    return latency


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--delay", type=float, default=1.5)
    ap.add_argument("--what", choices=sorted(CALLS), default="warp")
    a = ap.parse_args()
    times = [once(a.what, a.delay) for _ in range(a.runs)]
    print(" ".join(f"{1e3 * s:.0f}" for s in times), "ms")
    print(f"median {1e3 * statistics.median(times):.0f} ms, max {1e3 * max(times):.0f} ms over {a.runs} runs ({a.what})")


if __name__ == "__main__":
    main()
