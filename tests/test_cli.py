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
    argv = ["segment", str(files / "demo.txt"), "-s", f"right={files / 'right.txt'}", "-s", f"up={files / 'up.txt'}"]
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
    assert cli.main(["segment", str(files / "demo.txt"), "-s", f"a={files / 'flat.txt'}"]) == 2
    err = capsys.readouterr().err
    assert "'a'" in err and "300 samples" in err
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
