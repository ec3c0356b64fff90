"""`pfcs batch --channels` and segment_many(channels=...): Fetch .h5 recordings read as
channels, as `pfcs segment --channels` reads them, with the same segments."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pfcs import cli, segment_many

pytest.importorskip("h5py")


@pytest.fixture
def runs(tmp_path):
    from test_cli import _write_fetch

    t = np.linspace(0, 1, 80)
    right, up = np.c_[t, 0 * t, 0 * t], np.c_[0 * t, 0 * t, t]
    open_, closed = np.full(80, 0.06), np.full(80, 0.04)
    (tmp_path / "runs").mkdir()
    _write_fetch(tmp_path / "runs" / "a.h5", np.r_[right, up + right[-1]], np.r_[open_, closed])
    _write_fetch(tmp_path / "runs" / "b.h5", np.r_[right[::2], up + right[-1]], np.r_[open_[::2], closed])
    _write_fetch(tmp_path / "right.h5", right[:60], open_[:60])
    _write_fetch(tmp_path / "up.h5", up[:60], closed[:60])
    return tmp_path


def _segments(path):
    return [(s["name"], s["start"], s["stop"]) for s in json.loads(path.read_text())["segments"]]


@pytest.mark.parametrize("channels", ["position,gripper_closed", "position", None])
def test_batch_channels_equal_segment_channels(runs, capsys, channels):
    f = runs
    subs = ["-s", f"right={f / 'right.h5'}", "-s", f"up={f / 'up.h5'}"]
    opt = [] if channels is None else ["--channels", channels]
    assert cli.main(["batch", str(f / "runs"), *subs, *opt, "--out", str(f / "batch.json"), "--no-progress"]) == 0
    text = capsys.readouterr().out
    if channels is None:  # the default of pfcs segment for Fetch .h5 recordings with a gripper, and warp
        assert "channels position,gripper_log (the default for Fetch .h5 recordings" in text
    rows = json.loads((f / "batch.json").read_text())
    dims = {r["demo"]: r["dims"] for r in rows["summary"]}
    want_dims = {"position,gripper_closed": 4, "position": 3, None: 4}[channels]
    assert set(dims.values()) == {want_dims}
    for demo in ("a", "b"):
        assert cli.main(["segment", str(f / "runs" / f"{demo}.h5"), *subs, *opt, "--out", str(f / f"{demo}.json")]) == 0
        got = [(r["name"], r["start"], r["stop"]) for r in rows["segments"] if r["demo"].endswith(f"{demo}.h5")]
        assert got == _segments(f / f"{demo}.json")
    capsys.readouterr()


def test_segment_many_channels_and_errors(runs, capsys):
    f = runs
    res = segment_many([f / "runs" / "a.h5"], {"right": f / "right.h5", "up": f / "up.h5"},
                       channels=["position", "gripper_closed"], progress=False, keep_labels=True,
                       preprocess=lambda a: a + 0.0)  # a preprocessing step applies per channel
    assert res.summary_records()[0]["dims"] == 4 and [r["name"] for r in res.to_records()] == ["right", "up"]
    with pytest.raises(ValueError, match="unknown channel 'elbow'"):
        segment_many([f / "runs" / "a.h5"], {"right": f / "right.h5"}, channels=["position", "elbow"])
    np.savetxt(f / "runs" / "c.txt", np.zeros((50, 3)))
    assert cli.main(["batch", str(f / "runs"), "-s", f"right={f / 'right.h5'}", "--channels", "position"]) == 2
    assert "--channels only applies to Fetch recorder .h5 files" in capsys.readouterr().err
