"""Memory before allocation on every path (issue 17): a 2^40-row virtual input (a
broadcast scalar, 24 TiB as float64) is refused in well under a second with a
``MemoryError`` that states the size and the way out -- by the warp in every mode, the
paper's metrics, the labels alone, channel mappings and batches, before anything is read
or copied.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import pfcs

BIG = np.broadcast_to(np.float64(0.5), (1 << 40, 3))
RNG = np.random.default_rng(0)
SUBS = {"a": RNG.standard_normal((50, 3)), "b": RNG.standard_normal((60, 3)), "c": RNG.standard_normal((70, 3))}


def chans(a):
    return {"p": a[:, :2], "g": a[:, 2:]}


CASES = {
    "warp default (subset, automatic stride)": lambda: pfcs.segment(BIG, SUBS),
    "warp once": lambda: pfcs.segment(BIG, SUBS, mode="once"),
    "warp repeat": lambda: pfcs.segment(BIG, SUBS, mode="repeat"),
    "warp order": lambda: pfcs.segment(BIG, SUBS, order=["c", "a"]),
    "warp exact": lambda: pfcs.segment(BIG, SUBS, order="exact"),
    "warp raw stride 50": lambda: pfcs.segment(BIG, SUBS, features="raw", stride=50),
    "cos fill": lambda: pfcs.segment(BIG, SUBS, metric="cos"),
    "sse gaps fft": lambda: pfcs.segment(BIG, SUBS, metric="sse", mode="gaps", method="fft"),
    "ccs direct": lambda: pfcs.segment(BIG, SUBS, metric="ccs", method="direct"),
    "similarity": lambda: pfcs.similarity(BIG, SUBS["a"]),
    "labels fill": lambda: pfcs.labels(BIG, SUBS, metric="cos"),
    "labels gaps": lambda: pfcs.labels(BIG, SUBS, metric="sse", mode="gaps"),
    "labels warp": lambda: pfcs.labels(BIG, SUBS),
    "channels warp": lambda: pfcs.segment(chans(BIG), {k: chans(v) for k, v in SUBS.items()}),
    "channels cos": lambda: pfcs.segment(chans(BIG), {k: chans(v) for k, v in SUBS.items()}, metric="cos"),
    "channels labels": lambda: pfcs.labels(chans(BIG), {k: chans(v) for k, v in SUBS.items()}),
    "combine": lambda: pfcs.channels.combine(chans(BIG), {k: chans(v) for k, v in SUBS.items()}),
}


@pytest.mark.parametrize("call", list(CASES.values()), ids=list(CASES))
def test_a_2_to_the_40_row_input_is_refused_at_once(call):
    start = time.perf_counter()
    with pytest.raises(MemoryError) as info:
        call()
    took = time.perf_counter() - start
    assert took < 1.0, f"refused after {took:.2f} s"
    msg = str(info.value)
    assert "GiB" in msg and "bytes" in msg, msg  # the size
    assert any(w in msg for w in ("split", "stride", "fewer")), msg  # the way out


def test_a_batch_records_the_refusal_and_segments_the_rest():
    good = RNG.standard_normal((400, 3)).cumsum(axis=0)
    start = time.perf_counter()
    res = pfcs.segment_many({"big": BIG, "good": good}, SUBS, on_error="record", progress=False)
    assert time.perf_counter() - start < 2.0
    assert list(res.errors) == ["big"] and res.errors["big"].startswith("MemoryError") and "GiB" in res.errors["big"]
    assert [r["demo"] for r in res.summary_records()] == ["big", "good"]
    with pytest.raises(MemoryError, match="GiB"):
        pfcs.segment_many({"big": BIG}, SUBS, progress=False)


def test_the_warp_formula_is_what_refuses():
    """The default's limits are WarpSegmenter's formulas (docs/beyond.md, "Memory"): the
    2^C programme's bytes run everything; below them, down to the relaxation's, the call
    gives the same chain where the relaxation certifies it and a MemoryError saying so
    where it does not; below those it is refused at once."""
    from pfcs import _pfcs

    x = RNG.standard_normal((20_000, 3)).cumsum(axis=0)
    ys = [x[100:160].copy(), x[5000:5070].copy(), x[9000:9050].copy()]
    run = lambda limit: _pfcs.warp(x, ys, [0, 1, 2], None, "subset", 0, None, features="auto", fixed_resolution=True, memory_limit=limit)[0]  # noqa: E731
    with pytest.raises(MemoryError) as info:
        run(1)
    need = int(str(info.value).split()[2])
    want = run(need)  # exactly the formula's bytes: accepted
    assert want
    # T samples (stride 1: the shortest template is under 64 samples), C = 3 classes,
    # d = 3: the features, then the exact chain at the automatic stride (2^C states) or
    # the relaxation's arrays (the repeat chain, and the C + 1 states of its repairs with a
    # running minimum each for subset)
    t, d, frames = len(x), 3, sum(len(y) for y in ys)
    features = 8 * (t + frames) * d
    chain = 8 * ((t + 2 * frames) * d + frames + 2 * frames * 4 + 3 * t * 8)
    assert need == features + chain
    least = features + 8 * ((t + 2 * frames) * d + frames + 2 * frames + 4 * t * 4)
    assert least < need
    for limit in (need - 1, least):
        try:
            got = run(limit)
        except MemoryError as e:
            assert "could not certify" in str(e) and f"needs {need} bytes" in str(e)
        else:
            assert [s[:4] for s in got] == [s[:4] for s in want]
    with pytest.raises(MemoryError, match=f"needs {need} bytes"):
        run(least - 1)


def test_a_programme_beyond_the_limit_certified_or_refused():
    """Seven sub-tasks with room for the relaxation but not the programme: the default's
    segmentation where the relaxation certifies it, a MemoryError naming the programme's
    bytes where not; both happen on these cases, and no other chain is ever returned."""
    from pfcs import _pfcs

    answered = refused = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        x = rng.standard_normal((2_000, 2)).cumsum(axis=0)
        # clear cases (pieces of the demonstration, one sub-task unused) and random ones
        ys = ([x[a:a + 150].copy() for a in range(0, 1800, 300)] if seed % 2 == 0 else
              [rng.standard_normal((150 + 20 * j, 2)).cumsum(axis=0) for j in range(6)])
        ys.append(rng.standard_normal((150, 2)).cumsum(axis=0))
        call = lambda limit: _pfcs.warp(x, ys, list(range(7)), None, "subset", 0, None, features="auto", fixed_resolution=True, memory_limit=limit)[0]  # noqa: E731
        with pytest.raises(MemoryError) as info:
            call(1)
        need = int(str(info.value).split()[2])
        want = call(need)
        try:
            got = call(need // 8)  # the programme's 2^7 states do not fit, the relaxation's do
        except MemoryError as e:
            assert "could not certify" in str(e)
            refused += 1
        else:
            assert [s[:4] for s in got] == [s[:4] for s in want]
            answered += 1
    assert answered and refused, (answered, refused)


def test_the_limit_is_the_memory_available_now(tmp_path):
    """MemAvailable, lowered to a cgroup's headroom; None where neither can be read."""
    from pfcs._memory import available

    info = tmp_path / "meminfo"
    info.write_text("MemTotal:       24684460 kB\nMemFree:  100 kB\nMemAvailable:   20000000 kB\n")
    cg = tmp_path / "cg"
    cg.mkdir()
    assert available(str(info), str(cg)) == 20000000 * 1024  # no cgroup files
    (cg / "memory.max").write_text("max\n")
    (cg / "memory.current").write_text("5\n")
    assert available(str(info), str(cg)) == 20000000 * 1024  # no cgroup limit
    (cg / "memory.max").write_text(str(3 << 30))
    (cg / "memory.current").write_text(str(1 << 30))
    assert available(str(info), str(cg)) == 2 << 30  # the cgroup's headroom is smaller
    assert available(str(tmp_path / "none"), str(cg)) == 2 << 30
    assert available(str(tmp_path / "none"), str(tmp_path / "none")) is None


def test_a_call_that_fits_the_machine_but_not_what_is_free_is_refused(monkeypatch):
    """A default call of ~0.4 GiB is refused when only 100 MiB are available (before, the
    check was against the machine's memory, and such a call met the kernel's OOM killer)."""
    from pfcs import _memory

    x = np.broadcast_to(np.float64(0.5), (1_000_000, 3))
    monkeypatch.setattr(_memory, "available", lambda: 100 << 20)
    monkeypatch.setattr(_memory, "_AVAILABLE", [-1.0, None])
    with pytest.raises(MemoryError, match=r"more than the limit of 104857600 bytes"):
        pfcs.segment(x, SUBS)
    monkeypatch.setattr(_memory, "available", lambda: None)  # unknown: the machine's memory
    monkeypatch.setattr(_memory, "_AVAILABLE", [-1.0, None])
    assert _memory.limit() == _memory.physical()
