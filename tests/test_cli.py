"""The `pfcs` command line, through its entry point."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from pfcs import cli
from pfcs.experiments import table_setting


@pytest.fixture
def files(tmp_path):
    t = np.linspace(0, 1, 80)
    right, up = np.c_[t, 0 * t], np.c_[0 * t, t]
    demo = np.r_[right, up + right[-1], right + right[-1] + up[-1]]
    np.savetxt(tmp_path / "demo.txt", demo)
    np.savetxt(tmp_path / "right.txt", right[:60])
    np.savetxt(tmp_path / "up.txt", up[:60])
    return tmp_path


def test_segment_prints_the_segments_and_writes_results(files, capsys):
    out_json, out_csv = files / "r.json", files / "r.csv"
    # The templates are drawn elsewhere (translated): the paper's COS is the metric for that.
    argv = ["segment", str(files / "demo.txt"), "-s", f"right={files / 'right.txt'}", "-s", f"up={files / 'up.txt'}",
            "--metric", "cos"]
    assert cli.main(argv + ["--out", str(out_json)]) == 0
    text = capsys.readouterr().out
    assert "right" in text and "up" in text and "start" in text
    result = json.loads(out_json.read_text())
    labels = np.array(result["labels"])
    assert len(labels) == 240
    # The two "right" strokes and the "up" stroke are found where they are.
    assert (labels[:80] == 0).mean() > 0.9 and (labels[80:160] == 1).mean() > 0.9 and (labels[160:] == 0).mean() > 0.9
    assert cli.main(argv + ["--out", str(out_csv), "--mode", "gaps", "--metric", "sse"]) == 0
    rows = out_csv.read_text().splitlines()
    assert rows[0] == "label,name,start,stop,score" and len(rows) >= 3


def test_segment_errors_are_messages_not_tracebacks(files, capsys):
    assert cli.main(["segment", str(files / "missing.txt"), "-s", f"a={files / 'up.txt'}"]) == 2
    assert "missing.txt" in capsys.readouterr().err
    np.savetxt(files / "flat.txt", np.zeros((300, 2)))
    assert cli.main(["segment", str(files / "demo.txt"), "-s", f"a={files / 'flat.txt'}", "--metric", "cos"]) == 2
    err = capsys.readouterr().err
    assert "'a'" in err and "300 samples" in err
    # warp, by default any faster than a sub-task, needs a block (7 samples here) for the
    # first and one for the last frame of each
    np.savetxt(files / "long.txt", np.zeros((500, 2)))
    np.savetxt(files / "tiny.txt", np.zeros((7, 2)))
    assert cli.main(["segment", str(files / "demo.txt"), "-s", f"a={files / 'long.txt'}"]) == 0
    assert cli.main(["segment", str(files / "tiny.txt"), "-s", f"a={files / 'long.txt'}"]) == 2
    assert "too short" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["segment", str(files / "demo.txt"), "-s", "no-equals-sign"])


@pytest.mark.parametrize("command", [[], ["segment"], ["reproduce"], ["demo"]])
def test_help_for_every_command(command, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(command + ["--help"])
    assert e.value.code == 0
    assert "usage: pfcs" in capsys.readouterr().out


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "pfcs", "--help"], capture_output=True, text=True, check=True)
    assert "reproduce" in out.stdout and "segment" in out.stdout


@pytest.mark.requires_shared
def test_reproduce_table_setting_matches_the_paper_to_the_digit(capsys):
    result = table_setting.reproduce()
    for key, paper in table_setting.PAPER_TABLE_II.items():
        assert table_setting.percentages(result.reports[(*key, "gaps")]) == paper, key
    # The authors' code labels by argmax; the data README gives its smoothed COS number.
    assert table_setting.percentages(result.reports["smoothed", "cos", "fill"])[-1] == 76.74
    assert cli.main(["reproduce", "table-setting"]) == 0
    assert "matches the paper's Table II to every digit" in capsys.readouterr().out


@pytest.mark.requires_shared
def test_reproduce_writes_the_figures_and_json(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "figs"
    assert cli.main(["reproduce", "table-setting", "--figures", str(out), "--json", str(tmp_path / "t.json")]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(f"{n}.{s}" for n in ("timeline", "curves", "cos-raw", "cos-smoothed") for s in ("png", "pdf"))
    for p in out.iterdir():
        head = p.read_bytes()[:8]
        assert head.startswith(b"\x89PNG") or head.startswith(b"%PDF"), p
        assert p.stat().st_size > 10_000, p
    numbers = json.loads((tmp_path / "t.json").read_text())
    assert numbers["smoothed/cos/gaps"]["percent"] == [72.62, 96.25, 95.05, 94.52, 95.33, 91.8]


def _write_fetch(path, positions, aperture):
    """A minimal Fetch recorder file: every channel on the same 45 Hz clock."""
    h5py = pytest.importorskip("h5py")
    T = len(positions)
    ns = np.arange(T, dtype=np.int64) * 22_222_222
    stamps = np.c_[1_730_000_000 + ns // 1_000_000_000, ns % 1_000_000_000].astype(np.float64)
    with h5py.File(path, "w") as h:
        h["transform_info/transform_time"] = stamps
        h["transform_info/transform_positions"] = positions
        h["gripper_info/gripper_time"] = stamps
        h["gripper_info/gripper_position"] = np.asarray(aperture, dtype=float).reshape(T, 1)


@pytest.fixture
def h5_files(tmp_path):
    t = np.linspace(0, 1, 80)
    right, up = np.c_[t, 0 * t, 0 * t], np.c_[0 * t, 0 * t, t]
    open_, closed = np.full(80, 0.06), np.full(80, 0.04)
    _write_fetch(tmp_path / "demo.h5", np.r_[right, up + right[-1]], np.r_[open_, closed])
    _write_fetch(tmp_path / "right.h5", right[:60], open_[:60])
    _write_fetch(tmp_path / "up.h5", up[:60], closed[:60])
    return tmp_path


def test_segment_with_channels(h5_files, capsys):
    f = h5_files
    out = f / "r.json"
    argv = ["segment", str(f / "demo.h5"), "-s", f"right={f / 'right.h5'}", "-s", f"up={f / 'up.h5'}", "--mode", "gaps"]
    assert cli.main(argv + ["--channels", "position,gripper_closed", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "channels gripper_closed (divided by 0.5), position (divided by" in text and "x 4 dims" in text
    labels = np.array(json.loads(out.read_text())["labels"])
    assert set(labels[:80]) <= {0, -1} and (labels[:80] == 0).sum() == 60
    assert set(labels[80:]) <= {1, -1} and (labels[80:] == 1).sum() == 60
    # position only through --channels: the same segments as without it
    assert cli.main(argv + ["--channels", "position", "--out", str(f / "p.json")]) == 0
    assert cli.main(argv + ["--out", str(f / "n.json")]) == 0
    capsys.readouterr()
    assert json.loads((f / "p.json").read_text())["segments"][0]["stop"] == json.loads((f / "n.json").read_text())["segments"][0]["stop"]


def test_segment_channels_errors(h5_files, files, capsys):
    f = h5_files
    assert cli.main(["segment", str(files / "demo.txt"), "-s", f"up={f / 'up.h5'}", "--channels", "position"]) == 2
    err = capsys.readouterr().err
    assert "--channels only applies to Fetch recorder .h5 files" in err and "demo.txt is not" in err
    assert cli.main(["segment", str(f / "demo.h5"), "-s", f"up={f / 'up.h5'}", "--channels", "position", "--columns", "0"]) == 2
    assert "--channels and --columns cannot be combined" in capsys.readouterr().err
    assert cli.main(["segment", str(f / "demo.h5"), "-s", f"up={f / 'up.h5'}", "--channels", "position,elbow"]) == 2
    assert "unknown channel 'elbow'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["segment", str(f / "demo.h5"), "-s", f"up={f / 'up.h5'}", "--channels", ","])


@pytest.mark.requires_shared
def test_reproduce_with_channels(capsys):
    # position only is the paper's experiment, to the digit
    result = table_setting.reproduce(channels=["position"])
    assert result.paper_channels and result.matches_paper()
    assert cli.main(["reproduce", "table-setting", "--channels", "position,gripper_closed"]) == 0
    out = capsys.readouterr().out
    assert "channels position, gripper_closed combined by the spread rule" in out and "shown for comparison" in out


def test_segment_defaults_to_warp_and_takes_several_demonstrations_per_name(tmp_path, capsys):
    t = np.linspace(0, 1, 60)
    right, up = np.c_[t, 0 * t], np.c_[1 + 0 * t, t]
    slow_right = np.c_[np.linspace(0, 1, 100), np.zeros(100)]
    np.savetxt(tmp_path / "demo.txt", np.r_[slow_right, up])
    np.savetxt(tmp_path / "right.txt", right)
    np.savetxt(tmp_path / "right2.txt", right[::2])
    np.savetxt(tmp_path / "up.txt", up)
    out = tmp_path / "r.json"
    argv = ["segment", str(tmp_path / "demo.txt"), "-s", f"right={tmp_path / 'right.txt'}",
            "-s", f"right={tmp_path / 'right2.txt'}", "-s", f"up={tmp_path / 'up.txt'}", "--out", str(out)]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "metric warp, mode subset" in text and "confidence" in text
    result = json.loads(out.read_text())
    assert [(s["name"], s["start"], s["stop"]) for s in result["segments"]] == [("right", 0, 100), ("up", 100, 160)]
    assert all(0 <= s["confidence"] <= 1 for s in result["segments"])
    assert cli.main(argv[:-2] + ["--metric", "warp", "--mode", "gaps"]) == 2  # a paper mode for warp
    assert "once, repeat" in capsys.readouterr().err


def test_segment_names_the_sub_tasks_a_library_holds_and_the_demonstration_does_not(tmp_path, capsys):
    t = np.linspace(0, 1, 60)
    right, up, down = np.c_[t, 0 * t], np.c_[1 + 0 * t, t], np.c_[0 * t, 1 - t]
    np.savetxt(tmp_path / "demo.txt", np.r_[right, up])
    for name, y in (("right", right), ("up", up), ("down", down)):
        np.savetxt(tmp_path / f"{name}.txt", y)
    out = tmp_path / "r.json"
    argv = ["segment", str(tmp_path / "demo.txt")] + [
        a for n in ("right", "down", "up") for a in ("-s", f"{n}={tmp_path / (n + '.txt')}")]
    assert cli.main(argv + ["--out", str(out)]) == 0
    assert "not performed (no samples): down" in capsys.readouterr().out
    result = json.loads(out.read_text())
    assert result["unused"] == ["down"] and [s["name"] for s in result["segments"]] == ["right", "up"]
    # every sub-task performed: no such line
    assert cli.main(argv[:2] + argv[2:4] + argv[6:]) == 0
    assert "not performed" not in capsys.readouterr().out


@pytest.mark.requires_shared
def test_segment_fetch_h5_defaults_to_position_and_gripper_log(shared_dir, tmp_path, capsys):
    pytest.importorskip("h5py")
    from pfcs import evaluate, io

    h5 = shared_dir / "data" / "table-setting" / "h5"
    ts = io.load_table_setting(shared_dir / "data" / "table-setting")
    task = "fetch_recorded_demo_1730997119"
    out = tmp_path / "r.json"
    argv = ["segment", str(h5 / f"{task}.h5"), "--out", str(out)]
    for c in ts.classes:
        argv += ["-s", f"{c}={h5 / (ts.representatives[c] + '.h5')}"]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "channels position,gripper_log (the default" in text and "metric warp, mode subset" in text
    truth = ts.ground_truth[task].labels(ts.classes)
    report = evaluate.accuracy(np.array(json.loads(out.read_text())["labels"]), truth, ts.classes)
    # the napkin's representative (1730996415, 800 idle samples) is more than twice as long
    # as the napkin's segment: the classic step pattern (max_advance 2) fits it nowhere and
    # 'subset' left the napkin out (79.4%); the default's unbounded advances fit it (97.4%)
    assert report.overall > 0.95 and report.per_class["napkin"] > 0.85
    assert cli.main(argv + ["--mode", "once"]) == 0  # every sub-task exactly once
    once = evaluate.accuracy(np.array(json.loads(out.read_text())["labels"]), truth, ts.classes)
    assert once.overall > 0.95  # the paper's best on these representatives: 91.80


def test_segment_takes_the_order_and_the_max_advance(tmp_path, capsys):
    """--order and --max-advance reach pfcs.segment: a sub-task performed three times as
    fast as its template, which waits twice as long as it moves, fits with the default's
    pace (a template runs through at most twice as fast as it moves, on average: 6x here)
    and with unbounded advances, not with the classic step pattern (at most twice as fast);
    an order that puts it last leaves it out."""
    t = np.linspace(0, 1, 60)
    up = np.c_[1 + 0 * t, t]
    move = np.c_[np.linspace(0, 1, 20), np.zeros(20)]
    demo = np.r_[move, up]
    np.savetxt(tmp_path / "demo.txt", demo)
    np.savetxt(tmp_path / "right.txt", np.r_[np.zeros((40, 2)), move])
    np.savetxt(tmp_path / "up.txt", up)
    out = tmp_path / "r.json"
    argv = ["segment", str(tmp_path / "demo.txt"), "-s", f"right={tmp_path / 'right.txt'}",
            "-s", f"up={tmp_path / 'up.txt'}", "--out", str(out)]

    def runs(extra):
        assert cli.main(argv + extra) == 0
        return [(s["name"], s["start"], s["stop"]) for s in json.loads(out.read_text())["segments"]]

    assert runs([]) == runs(["--max-advance", "inf"]) == [("right", 0, 20), ("up", 20, 80)]
    assert runs(["--max-advance", "2"]) == [("up", 0, 80)]
    assert runs(["--order", "up,right"]) == [("up", 0, 80)]
    assert runs(["--order", "right,up"]) == [("right", 0, 20), ("up", 20, 80)]
    capsys.readouterr()
    assert cli.main(argv + ["--order", "right,cup"]) == 2
    assert "not a sub-task" in capsys.readouterr().err
    assert cli.main(argv + ["--metric", "cos", "--max-advance", "2"]) == 2
    assert "metric='warp' only" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(argv + ["--max-advance", "0"])
    assert "positive integer or inf" in capsys.readouterr().err
