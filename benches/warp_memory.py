"""The default warp's memory: the formula (``WarpSegmenter::working_bytes``, docs/beyond.md)
against the measured peak (issue 17).

Picks the longest demonstration whose default call (``pfcs.segment(x, subs)``: the
features, the exact chain at the automatic stride) the formula puts at ``--gib`` GiB (by
default the memory available now, less the input and a margin, since a call is checked
against what is available when it starts: the largest case the formula allows here), runs it in a fresh process and reports the peak resident memory the
call added (``ru_maxrss`` after it, less before it; the input is made in place before) next
to the formula's bytes plus the labels Python makes (``8 T``).

    python benches/warp_memory.py --gib 4 [--classes 5] [--length 60] [--dims 3]
    python benches/warp_memory.py --dry      # only the largest T the formula allows here

The call is slow at large sizes (about 13 s per million samples with five 60-sample
sub-tasks on the 2-vCPU test machine); ``--length 640`` (stride 10) makes it faster per GiB.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import textwrap

import numpy as np

RUN = textwrap.dedent(
    """
    import json, resource, sys, time
    import numpy as np
    import pfcs
    t, d, c, length = map(int, sys.argv[1:5])
    rng = np.random.default_rng(0)
    x = np.empty((t, d))
    for a in range(0, t, 1 << 20):  # in place: no temporaries before the baseline
        rng.standard_normal(out=x[a:a + (1 << 20)])
    np.cumsum(x, axis=0, out=x)
    subs = {f"s{i}": x[1000 + (length + 10) * i:1000 + (length + 10) * i + length].copy() for i in range(c)}
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    start = time.perf_counter()
    seg = pfcs.segment(x, subs)
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"added": after - before, "seconds": seconds, "segments": len(seg.segments)}))
    """
)


def formula(t: int, d: int, c: int, length: int) -> int:
    """The bytes the default call is checked against (the core's own number: the binding's
    refusal at a limit of one byte states it), computed on a virtual input."""
    from pfcs import _pfcs

    x = np.broadcast_to(np.float64(0.5), (t, d))
    ys = [np.zeros((length, d)) for _ in range(c)]
    try:
        _pfcs.warp(x, ys, list(range(c)), None, "subset", 0, None, features="auto", fixed_resolution=True, memory_limit=1)
    except MemoryError as e:
        return int(str(e).split()[2])
    raise AssertionError("a one-byte limit was not refused")


def largest(limit: int, d: int, c: int, length: int) -> int:
    """The longest T whose formula (plus the labels, 8 T) is at most ``limit`` bytes."""
    lo, hi = 1 << 10, 1 << 12
    while formula(hi, d, c, length) + 8 * hi <= limit:
        lo, hi = hi, hi * 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if formula(mid, d, c, length) + 8 * mid <= limit else (lo, mid)
    return lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gib", type=float, help="target of the formula in GiB (default: the largest the memory available allows)")
    ap.add_argument("--classes", type=int, default=5)
    ap.add_argument("--length", type=int, default=60)
    ap.add_argument("--dims", type=int, default=3)
    ap.add_argument("--dry", action="store_true", help="only print T and the formula")
    a = ap.parse_args()
    from pfcs._memory import limit as memory_limit

    if a.gib:
        limit = int(a.gib * 2**30)
        t = largest(limit, a.dims, a.classes, a.length)
    else:  # what is available now must also hold the input (8 T d), a Python process and a margin
        room = int(0.97 * memory_limit()) - (300 << 20)
        t = largest(room, a.dims, a.classes, a.length)
        while formula(t, a.dims, a.classes, a.length) + 8 * t * (1 + a.dims) > room:
            t = int(t * 0.999)
        limit = room
    need = formula(t, a.dims, a.classes, a.length)
    print(f"T = {t}: formula {need / 2**30:.2f} GiB + labels {8 * t / 2**30:.2f} GiB "
          f"(limit {limit / 2**30:.2f} GiB; input {8 * t * a.dims / 2**30:.2f} GiB besides)", flush=True)
    if a.dry:
        return
    out = subprocess.run([sys.executable, "-c", RUN, str(t), str(a.dims), str(a.classes), str(a.length)],
                         capture_output=True, text=True)
    if out.returncode:
        sys.exit(out.stderr[-2000:])
    r = json.loads(out.stdout)
    expect = need + 8 * t
    print(f"measured peak added by the call {r['added'] / 2**30:.2f} GiB = {r['added'] / expect:.3f} x the formula "
          f"({r['seconds']:.0f} s, {r['segments']} segments)")


if __name__ == "__main__":
    main()
