"""pfcs.WarpStream: the warped chain online equals the offline call with the order known
(and with mode='repeat'), pushed in any chunks; bad input gets a clear error; max_delay
bounds when a segment comes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pfcs
from pfcs import io


def _strokes(rng):
    t = np.linspace(0, 1, 80)
    right, up, down = np.c_[t, 0 * t], np.c_[0 * t, t], np.c_[0 * t, -t]
    pieces, at = [], np.zeros(2)
    for p in (right, up, right, down):
        pieces.append(p + at)
        at = pieces[-1][-1]
    X = np.concatenate(pieces) + rng.normal(0, 1e-3, (320, 2))
    return X, {"right": right[:60] + 3.0, "up": up[::2], "down": down}


def _pushed(stream, X, rng, chunks):
    """Everything a stream emits over X, pushed in `chunks` random pieces."""
    cuts = np.sort(rng.choice(np.arange(1, len(X)), size=chunks - 1, replace=False))
    out = []
    for piece in np.split(X, cuts):
        out += stream.push(piece)
    return out + stream.finish()


def _rows(segments):
    return [(s.name, s.start, s.stop) for s in segments]


@pytest.mark.parametrize("kw", [{"mode": "repeat"}, {"mode": "repeat", "max_advance": 2},
                                {"mode": "repeat", "features": "raw", "stride": 3}])
def test_a_stream_is_the_offline_chain(kw):
    rng = np.random.default_rng(3)
    X, subs = _strokes(rng)
    offline = pfcs.segment(X, subs, **kw)
    stream = pfcs.WarpStream(subs, **kw)
    for chunks in (1, 7, 40):
        got = _pushed(stream, X, rng, chunks)
        assert _rows(got) == _rows(offline.segments), (kw, chunks)
        np.testing.assert_allclose([s.score for s in got], [s.score for s in offline.segments], rtol=1e-9, atol=1e-12)
    assert stream.samples_seen == 0 and stream.dims == 2


def test_a_stream_of_the_table_setting_is_the_offline_chain(shared_dir):
    """position + gripper_log channels, each sub-task once in a known order (the ground
    truth's), pushed as channel mappings: the offline segments."""
    ts = io.load_table_setting(shared_dir / "data" / "table-setting")
    task = "fetch_recorded_demo_1730997119"
    chans = ("position", "gripper_log")
    demo = ts.channels(task, chans)
    subs = {c: [ts.channels(s, chans) for s in sorted(ts.subtasks_of(c))] for c in ts.classes}
    order = ["plate", "napkin", "cup", "fork", "spoon"]
    offline = pfcs.segment(demo, subs, order=order)
    stream = pfcs.WarpStream(subs, order=order)
    assert stream.dims == 4
    out, n = [], len(demo["position"])
    for a in range(0, n, 997):
        out += stream.push({k: v[a:a + 997] for k, v in demo.items()})
    out += stream.finish()
    assert _rows(out) == _rows(offline.segments)
    assert [s.name for s in out] == order


def test_max_delay_bounds_when_a_segment_comes():
    rng = np.random.default_rng(5)
    X, subs = _strokes(rng)
    stream = pfcs.WarpStream(subs, mode="repeat", max_delay=30)
    seen, late = 0, []
    for row in X:  # one sample at a time: a segment is seen as soon as it comes
        seen += 1
        late += [seen - s.stop for s in stream.push(row[None])]
    # the default's pace (strokes move throughout: twice as fast at most) keeps rival
    # hypotheses alive, so the lag decides them
    assert late and max(late) == 30 + stream.stride - 1
    exact = pfcs.WarpStream(subs, mode="repeat", max_delay=len(X))  # nothing decided early
    assert _rows(_pushed(exact, X, rng, 5)) == _rows(pfcs.segment(X, subs, mode="repeat").segments)


def test_the_stream_runs_each_template_at_its_own_pace_as_offline():
    """Templates that idle for different stretches get different paces (the default's
    advance per template); the stream gives the offline chain, which neither the classic
    pattern (too slow for the first, run twice as fast) nor any speed (the three run
    through again at the end) gives."""
    def path(n, a, b):
        t = np.linspace(0, 1, n)[:, None]
        return np.asarray(a) + (np.asarray(b) - np.asarray(a)) * (3 * t**2 - 2 * t**3)

    def rest(p, n):
        return np.r_[p, np.repeat(p[-1:], n, axis=0)]

    subs = {"A": rest(path(30, [0, 0], [1, 0]), 30), "B": path(40, [1, 0], [1, 1]),
            "C": rest(path(20, [1, 1], [0, 1]), 60)}
    X = np.r_[path(15, [0, 0], [1, 0]), path(30, [1, 0], [1, 1]), rest(path(20, [1, 1], [0, 1]), 10)]
    X = X + 0.002 * np.random.default_rng(3).normal(size=X.shape)
    offline = pfcs.segment(X, subs, mode="repeat").segments
    assert [s.name for s in offline] == ["A", "B", "C"]
    assert _rows(pfcs.segment(X, subs, mode="repeat", max_advance=2).segments) != _rows(offline)
    assert len(pfcs.segment(X, subs, mode="repeat", max_advance=math.inf).segments) > 3
    stream = pfcs.WarpStream(subs, mode="repeat", max_delay=len(X))
    got = [s for row in X for s in stream.push(row[None])] + stream.finish()
    assert _rows(got) == _rows(offline)


def test_a_stream_refuses_bad_input_clearly():
    rng = np.random.default_rng(1)
    X, subs = _strokes(rng)
    stream = pfcs.WarpStream(subs, mode="repeat")
    bad = X[:10].copy()
    bad[4, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        stream.push(bad)
    assert stream.samples_seen == 4  # the rows before the bad one
    with pytest.raises(ValueError, match="3 values, the templates 2"):
        stream.push(np.ones((2, 3)))
    with pytest.raises(ValueError, match="plain arrays"):
        stream.push({"position": X[:3]})
    with pytest.raises(TypeError, match="numeric"):
        stream.push(np.array([["a", "b"]]))
    with pytest.raises(ValueError, match="mode"):
        pfcs.WarpStream(subs, mode="gaps")
    with pytest.raises(ValueError, match="not a sub-task"):
        pfcs.WarpStream(subs, order=["right", "cup"])
    with pytest.raises(ValueError, match="stride"):
        pfcs.WarpStream(subs, stride=0)
    with pytest.raises(ValueError, match="max_delay"):
        pfcs.WarpStream(subs, max_delay=-1)
    with pytest.raises(ValueError, match="max_advance"):
        pfcs.WarpStream(subs, max_advance=0)
    with pytest.raises(ValueError, match="non-finite|NaN|inf"):
        pfcs.WarpStream({"right": np.array([[0.0, np.inf], [1.0, 0.0]])}, mode="repeat")
    empty = pfcs.WarpStream(subs, mode="repeat", max_advance=math.inf)
    with pytest.raises(ValueError, match="nothing was pushed"):
        empty.finish()
    empty.push(X[:5])
    empty.finish()
    with pytest.raises(ValueError, match="since the last finish"):
        empty.finish()  # finished twice


def test_a_stream_too_large_for_the_memory_is_refused(monkeypatch):
    """The stream's cells are checked against the memory available before they are
    allocated (MemoryError naming the bytes), as the offline warp's are."""
    import pfcs._memory

    rng = np.random.default_rng(2)
    X, subs = _strokes(rng)
    monkeypatch.setattr(pfcs._memory, "limit", lambda: 1000)
    with pytest.raises(MemoryError, match="warping needs .* bytes"):
        pfcs.WarpStream(subs, mode="repeat", stride=1)
    monkeypatch.setattr(pfcs._memory, "limit", lambda: 1 << 30)
    assert pfcs.WarpStream(subs, mode="repeat", stride=1).stride == 1


def test_channel_mappings_must_match_the_templates():
    t = np.linspace(0, 1, 50)[:, None]
    sub = {"position": np.c_[t, t], "gripper": np.r_[np.zeros(20), np.ones(10), np.zeros(20)][:, None]}
    stream = pfcs.WarpStream({"a": sub}, mode="repeat")
    assert stream.dims == 3
    with pytest.raises(ValueError, match="missing \\['position'\\]"):
        stream.push({"gripper": np.zeros((3, 1))})
    with pytest.raises(ValueError, match="one length each"):
        stream.push({"gripper": np.zeros((3, 1)), "position": np.zeros((2, 2))})
    assert _rows(stream.push(sub) + stream.finish()) == [("a", 0, 50)]
