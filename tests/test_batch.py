"""segment_many and `pfcs batch`: locally and on a Dask LocalCluster, identical results."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import pfcs
from pfcs import cli
from pfcs.batch import BatchResult, expand_demos, segment_many


def _strokes(rng, n):
    t = np.linspace(0, 1, 80)
    right, up = np.c_[t, 0 * t], np.c_[0 * t, t]
    demos = {}
    for i in range(n):
        order = [right, up] if i % 2 else [up, right, up]
        pieces, at = [], np.zeros(2)
        for p in order:
            pieces.append(p + at)
            at = pieces[-1][-1]
        demos[f"demo{i:02d}"] = np.concatenate(pieces) + rng.normal(0, 1e-3, (80 * len(order), 2))
    return demos, {"right": right[:60], "up": up[:60]}


@pytest.fixture(scope="module")
def data():
    return _strokes(np.random.default_rng(7), 8)


def _bits(result: BatchResult):
    """The segment table with scores as bit patterns (NaN == NaN)."""
    return [
        {**r, "score": np.float64(r["score"]).view(np.uint64).item()} for r in result.to_records()
    ]


@pytest.mark.parametrize("mode", ["fill", "gaps"])
def test_local_equals_segment(data, mode):
    demos, subs = data
    res = segment_many(demos, subs, mode=mode, metric="cos", progress=False, keep_labels=True)
    assert res.demos == tuple(demos) and res.names == ("right", "up") and not res.errors
    rows = res.to_records()
    for name, X in demos.items():
        seg = pfcs.segment(X, subs, mode=mode)
        mine = [r for r in rows if r["demo"] == name]
        assert [(r["label"], r["name"], r["start"], r["stop"]) for r in mine] == [
            (s.label, s.name, s.start, s.stop) for s in seg.segments]
        assert all(r["score"] == s.score or (math.isnan(r["score"]) and math.isnan(s.score))
                   for r, s in zip(mine, seg.segments))
        np.testing.assert_array_equal(res.labels[name], seg.labels)
    summary = res.summary_records()
    assert [s["demo"] for s in summary] == list(demos)
    for s in summary:
        assert s["samples"] == len(demos[s["demo"]]) and s["dims"] == 2 and s["error"] is None
        assert s["segments"] == s["segments:right"] + s["segments:up"]
        assert 0 <= s["unlabelled"] <= 1 and s["seconds"] >= 0
        if mode == "fill":
            assert s["unlabelled"] == 0
    text = str(res)
    assert "demo00" in text and "8 demos (0 failed)" in text and "unlabelled" in text


def test_writers(data, tmp_path):
    demos, subs = data
    res = segment_many(demos, subs, mode="gaps", progress=False)
    rows = res.to_records()
    with res.to_csv(tmp_path / "t.csv").open() as f:
        back = list(csv.DictReader(f))
    assert len(back) == len(rows) and list(back[0]) == ["demo", "segment", "label", "name", "start", "stop", "samples", "score", "confidence"]
    for a, b in zip(rows, back):
        assert b["demo"] == a["demo"] and int(b["start"]) == a["start"]
        assert (b["score"] == "" and math.isnan(a["score"])) or float(b["score"]) == a["score"]
    res.to_csv(tmp_path / "s.csv", table="summary")
    assert (tmp_path / "s.csv").read_text().splitlines()[0] == "demo,samples,dims,segments,segments:right,segments:up,unlabelled,seconds,error"
    j = json.loads(res.write(tmp_path / "t.json").read_text())
    assert j["subtasks"] == ["right", "up"] and len(j["segments"]) == len(rows) and len(j["summary"]) == 8
    assert any(r["score"] is None for r in j["segments"])  # NaN -> null
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    df = pd.read_parquet(res.write(tmp_path / "t.parquet"))
    assert len(df) == len(rows) and list(df.columns)[:3] == ["demo", "segment", "label"]
    np.testing.assert_array_equal(df["score"].to_numpy(), np.array([r["score"] for r in rows]))
    assert pd.read_parquet(res.to_parquet(tmp_path / "s.parquet", table="summary"))["demo"].tolist() == list(demos)
    with pytest.raises(ValueError, match="csv, .json or .parquet"):
        res.write(tmp_path / "t.xlsx")


def test_paths_inputs_and_errors(data, tmp_path):
    demos, subs = data
    for name, X in demos.items():
        np.savetxt(tmp_path / f"{name}.txt", X)
    np.save(tmp_path / "right.npy", subs["right"])
    paths = expand_demos(str(tmp_path / "demo*.txt"))
    assert len(paths) == 8 and paths == sorted(paths)
    assert expand_demos(tmp_path) == sorted(paths + [str(tmp_path / "right.npy")])
    res = segment_many(paths, {"right": tmp_path / "right.npy", "up": subs["up"]}, progress=False)
    ref = segment_many({p: np.loadtxt(p) for p in paths}, subs, progress=False)
    assert _bits(res) == _bits(ref)
    # a bad file: raise by default, recorded with on_error="record"
    (tmp_path / "demo99.txt").write_text("1 2\n3\n")
    bad = paths + [str(tmp_path / "demo99.txt")]
    with pytest.raises(ValueError, match="demo99.txt"):
        segment_many(bad, subs, progress=False)
    res = segment_many(bad, subs, progress=False, on_error="record")
    assert list(res.errors) == [str(tmp_path / "demo99.txt")]
    assert "truncated" in res.errors[str(tmp_path / "demo99.txt")]
    assert "1 failed" in str(res)
    with pytest.raises(TypeError, match="mapping name -> array"):
        segment_many(np.zeros((10, 2)), subs)
    with pytest.raises(ValueError, match="empty"):
        segment_many({}, subs)
    with pytest.raises(ValueError, match="unknown metric"):
        segment_many(demos, subs, metric="dtw")
    with pytest.raises(FileNotFoundError, match="matches no file"):
        expand_demos(str(tmp_path / "nothing*.txt"))


def test_progress_counter_on_a_terminal(data, monkeypatch, capsys):
    import builtins
    import sys

    demos, subs = data
    real = builtins.__import__

    def no_tqdm(name, *a, **k):
        if name.startswith("tqdm"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_tqdm)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    segment_many(demos, subs, progress=True)
    err = capsys.readouterr().err
    assert "8/8 demos" in err
    segment_many(demos, subs, progress=False)
    assert capsys.readouterr().err == ""


# -- Dask -----------------------------------------------------------------------------------

distributed = pytest.importorskip("distributed", reason='dask.distributed is not installed (pip install "pfcs[dask]")')


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as c:
        yield c


@pytest.mark.parametrize("mode", ["fill", "gaps"])
def test_dask_equals_local_bit_for_bit(data, client, mode):
    demos, subs = data
    local = segment_many(demos, subs, mode=mode, metric="sse", progress=False, keep_labels=True)
    remote = segment_many(demos, subs, mode=mode, metric="sse", progress=False, client=client, keep_labels=True)
    assert remote.demos == local.demos
    assert _bits(remote) == _bits(local)
    for name in demos:
        np.testing.assert_array_equal(remote.labels[name], local.labels[name])
    assert remote.scheduler and remote.scheduler in str(remote)


def test_dask_scatters_subtasks_once(data, client, monkeypatch):
    demos, subs = data
    calls = []
    real = client.scatter

    def spy(obj, *a, **k):
        calls.append((type(obj).__name__, k.get("broadcast", False)))
        if isinstance(obj, list):
            assert len(obj) == 1 and list(obj[0]) == ["right", "up"]
        return real(obj, *a, **k)

    monkeypatch.setattr(client, "scatter", spy)
    segment_many(demos, subs, progress=False, client=client)
    assert calls.count(("list", True)) == 1  # the sub-tasks (one mapping): once, to every worker
    assert calls.count(("ndarray", False)) == len(demos)  # each demonstration to one worker
    # other sub-tasks under the same names: no stale copy on the cluster
    other = {"right": subs["up"][::-1].copy(), "up": subs["right"][::-1].copy()}
    assert _bits(segment_many(demos, other, progress=False, client=client)) == _bits(
        segment_many(demos, other, progress=False))


def test_dask_with_paths_errors_and_address(data, client, tmp_path):
    demos, subs = data
    for name, X in demos.items():
        np.save(tmp_path / f"{name}.npy", X)
    (tmp_path / "broken.npy").write_bytes(b"\x93NUMPY garbage")
    paths = expand_demos(tmp_path)
    res = segment_many(paths, subs, progress=False, client=client, on_error="record")
    assert list(res.errors) == [str(tmp_path / "broken.npy")]
    good = [p for p in paths if "broken" not in p]
    ref = segment_many(good, subs, progress=False)
    assert _bits(segment_many(good, subs, progress=False, client=client.scheduler.address)) == _bits(ref)
    with pytest.raises(ValueError, match="broken.npy"):
        segment_many(paths, subs, progress=False, client=client)
    with pytest.raises(TypeError, match="Client or a scheduler address"):
        segment_many(demos, subs, client=42)


def test_cli_batch(data, tmp_path, capsys, client):
    demos, subs = data
    (tmp_path / "runs").mkdir()
    for name, X in demos.items():
        np.savetxt(tmp_path / "runs" / f"{name}.txt", X)
    np.savetxt(tmp_path / "right.txt", subs["right"])
    np.savetxt(tmp_path / "up.txt", subs["up"])
    base = ["batch", "-s", f"right={tmp_path / 'right.txt'}", "-s", f"up={tmp_path / 'up.txt'}", "--mode", "gaps", "--no-progress"]
    out = tmp_path / "t.csv"
    assert cli.main(base[:1] + [str(tmp_path / "runs")] + base[1:] + ["--out", str(out), "--summary", str(tmp_path / "s.json")]) == 0
    text = capsys.readouterr().out
    assert "8 demos (0 failed)" in text and "wrote" in text
    local = out.read_text()
    assert len(local.splitlines()) > 8 and json.loads((tmp_path / "s.json").read_text())["summary"]
    out2 = tmp_path / "t2.csv"
    assert cli.main(base[:1] + [str(tmp_path / "runs" / "*.txt")] + base[1:] + ["--out", str(out2), "--scheduler", client.scheduler.address]) == 0
    assert out2.read_text() == local  # the same table from the cluster
    (tmp_path / "runs" / "zz.txt").write_text("1 2\n3\n")
    assert cli.main(base[:1] + [str(tmp_path / "runs")] + base[1:]) == 2
    assert "zz.txt" in capsys.readouterr().err
    assert cli.main(base[:1] + [str(tmp_path / "runs")] + base[1:] + ["--keep-going"]) == 1
    captured = capsys.readouterr()
    assert "1 failed" in captured.out and "zz.txt" in captured.err


def test_batch_takes_the_warp_options(tmp_path, capsys):
    """segment_many and `pfcs batch` pass order, max_advance and features to every
    demonstration's pfcs.segment (the same segments as calling it), and a bad one fails the
    batch before any demonstration is read."""
    t = np.linspace(0, 1, 60)
    up = np.c_[1 + 0 * t, t]
    move = np.c_[np.linspace(0, 1, 20), np.zeros(20)]
    fast = np.r_[move, up]  # right three times as fast as its template, which waits first
    demos = {"a": fast, "b": fast + 5.0}
    subs = {"right": np.r_[np.zeros((40, 2)), move], "up": up}

    def table(**kw):
        result = segment_many(demos, subs, progress=False, **kw)
        return [(r["demo"], r["name"], r["start"], r["stop"]) for r in result.to_records()]

    def called(**kw):
        return [(d, s.name, s.start, s.stop) for d, X in demos.items() for s in pfcs.segment(X, subs, **kw).segments]

    for kw in ({}, {"max_advance": 2}, {"order": ["up", "right"]}, {"features": "raw"}):
        assert table(**kw) == called(**kw), kw
    # the default's pace skips the template's wait; the classic pattern cannot fit it 3x as fast
    assert table() == [("a", "right", 0, 20), ("a", "up", 20, 80), ("b", "right", 0, 20), ("b", "up", 20, 80)]
    assert table(max_advance=2) != table()
    assert table(order=["up", "right"]) == [("a", "up", 0, 80), ("b", "up", 0, 80)]
    with pytest.raises(ValueError, match="not a sub-task"):
        segment_many({"a": "no-such-file.txt"}, subs, order=["right", "cup"], progress=False)
    with pytest.raises(ValueError, match="metric='warp' only"):
        segment_many(demos, subs, metric="cos", max_advance=2, progress=False)
    for name, X in demos.items():
        np.savetxt(tmp_path / f"{name}.txt", X)
    np.savetxt(tmp_path / "right.csv", subs["right"], delimiter=",")
    np.savetxt(tmp_path / "up.csv", up, delimiter=",")
    out = tmp_path / "t.json"
    argv = ["batch", str(tmp_path / "*.txt"), "-s", f"right={tmp_path / 'right.csv'}",
            "-s", f"up={tmp_path / 'up.csv'}", "--no-progress", "--out", str(out)]
    assert cli.main(argv + ["--order", "up,right", "--max-advance", "inf"]) == 0
    rows = json.loads(out.read_text())["segments"]
    assert [(r["name"], r["start"], r["stop"]) for r in rows] == [("up", 0, 80)] * 2
    capsys.readouterr()
    assert cli.main(argv + ["--order", "right,cup"]) == 2
    assert "not a sub-task" in capsys.readouterr().err
