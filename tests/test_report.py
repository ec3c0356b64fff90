"""pfcs.report: the self-contained HTML report, checked as data and in a real headless
browser (Debian's chromium): it loads without errors and draws one band per segment.

The browser test skips when no chromium is installed, except with PFCS_REQUIRE_BROWSER=1 or
in CI (CI set), where it fails: .ci/run installs chromium.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import pfcs
from pfcs import cli
from pfcs.report import report_data, report_html, write_report

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def _browser():
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    msg = ("no headless browser found (" + ", ".join(BROWSERS) + "); install Debian's chromium "
           "(apt-get install -y chromium) to run the HTML report's browser test")
    if os.environ.get("PFCS_REQUIRE_BROWSER") == "1" or os.environ.get("CI"):
        pytest.fail(msg + " (required: PFCS_REQUIRE_BROWSER=1 or CI is set)", pytrace=False)
    pytest.skip(msg)


def _dump_dom(path, tmp_path):
    """The DOM after the page's scripts ran, and the browser's log (stderr)."""
    browser = _browser()
    cmd = [browser, "--headless", "--disable-gpu", "--no-sandbox", "--enable-logging=stderr", "--v=0",
           f"--user-data-dir={tmp_path / 'profile'}", "--no-first-run", "--dump-dom", path.resolve().as_uri()]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout, p.stderr


def _console_errors(log):
    """Console messages and uncaught errors of the page (not the browser's own dbus noise)."""
    return [line for line in log.splitlines() if "CONSOLE" in line or "Uncaught" in line]


def _example():
    t = np.linspace(0, 1, 200)
    right, up = np.c_[t, 0 * t, 0 * t], np.c_[0 * t, 0 * t, t]
    demo = np.r_[right, up + right[-1], right + right[-1] + up[-1]]
    subs = {"right": right[::2], "up <b>&": [up[::2], up[::3]]}  # a name that needs escaping
    return demo, subs


def test_report_is_self_contained_and_carries_the_segments(tmp_path):
    demo, subs = _example()
    seg = pfcs.segment(demo, subs, mode="repeat")
    html = report_html(demo, seg, subs, title="a <title>")
    assert "<script src" not in html and "<link" not in html and "@import" not in html
    assert set(re.findall(r"https?://[^\s\"'<>]+", html)) <= {"http://www.w3.org/2000/svg"}  # the SVG namespace only
    assert "<title>a &lt;title&gt;</title>" in html
    payload = html.split('<script type="application/json" id="pfcs-data">', 1)[1].split("</script>", 1)[0]
    data = json.loads(payload)
    assert [(s["name"], s["start"], s["stop"]) for s in data["segments"]] == [(s.name, s.start, s.stop) for s in seg.segments]
    assert [s["confidence"] for s in data["segments"]] == pytest.approx(list(seg.confidence), abs=1e-3)
    assert data["series"]["columns"] == ["column 0", "column 1", "column 2"] and data["meta"]["bucket"] == 1
    assert len(data["templates"]) == 3 and data["trajectory"]["columns"] == ["column 0", "column 1", "column 2"]
    p = write_report(tmp_path / "sub" / "r.html", demo, seg, subs)
    assert p.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_long_recordings_are_downsampled_and_say_so():
    T = 300_000
    rng = np.random.default_rng(0)
    X = np.cumsum(rng.standard_normal((T, 2)), axis=0)
    X[123_457] = [1e6, -1e6]  # an extreme that the min/max buckets keep
    seg = pfcs.segment(X, [X[1000:3000], X[200_000:204_000]], metric="cos", mode="gaps")
    data = report_data(X, seg, max_points=2000)
    vals = np.array(data["series"]["values"])
    assert vals.shape[1] <= 2100 and data["meta"]["bucket"] > 1
    assert vals[0].max() == 1e6 and vals[1].min() == -1e6
    assert len(data["trajectory"]["x"]) <= 2001 and data["trajectory"]["x"][-1] == T - 1
    assert all(s["confidence"] is None for s in data["segments"]) and not data["meta"]["confidence"]
    with pytest.raises(ValueError, match="labels but the demonstration"):
        report_data(X[:-1], seg)


def test_report_in_a_headless_browser(tmp_path):
    demo, subs = _example()
    for metric, mode in (("warp", "repeat"), ("cos", "gaps")):
        seg = pfcs.segment(demo, subs, metric=metric, mode=mode)
        path = write_report(tmp_path / f"{metric}.html", demo, seg, subs)
        dom, log = _dump_dom(path, tmp_path)
        assert 'data-status="ok"' in dom, (dom[-3000:], log[-3000:])
        assert not _console_errors(log), _console_errors(log)
        assert re.search(r'<div id="pfcs-errors" hidden="">\s*</div>', dom)
        bands = re.findall(r'<rect class="band" data-segment="(\d+)" data-name="([^"]*)"', dom)
        assert [int(i) for i, _ in bands] == list(range(len(seg.segments)))
        want = [s.name if s.name is not None else "unlabelled" for s in seg.segments]
        assert [n.replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&") for _, n in bands] == want
        assert f'data-segments="{len(seg.segments)}"' in dom
        assert dom.count('class="trajectory-run"') >= len({s.label for s in seg.segments})
        assert dom.count('class="tpl"') == 3


def test_a_failing_script_is_caught(tmp_path):
    """The page's error marker works: a report whose data is broken says so in the DOM."""
    demo, subs = _example()
    seg = pfcs.segment(demo, subs)
    html = report_html(demo, seg, subs).replace('"segments":[', '"segments":[null,', 1)
    path = tmp_path / "broken.html"
    path.write_text(html, encoding="utf-8")
    dom, _ = _dump_dom(path, tmp_path)
    assert 'data-status="error"' in dom and "Error while drawing the report" in dom


@pytest.fixture
def h5_files(tmp_path):
    from test_cli import _write_fetch

    t = np.linspace(0, 1, 80)
    right, up = np.c_[t, 0 * t, 0 * t], np.c_[0 * t, 0 * t, t]
    open_, closed = np.full(80, 0.06), np.full(80, 0.04)
    _write_fetch(tmp_path / "demo.h5", np.r_[right, up + right[-1]], np.r_[open_, closed])
    _write_fetch(tmp_path / "right.h5", right[:60], open_[:60])
    _write_fetch(tmp_path / "up.h5", up[:60], closed[:60])
    return tmp_path


def test_segment_report_option_draws_every_channel(h5_files, capsys):
    f = h5_files
    out = f / "report.html"
    argv = ["segment", str(f / "demo.h5"), "-s", f"right={f / 'right.h5'}", "-s", f"up={f / 'up.h5'}", "--report", str(out)]
    assert cli.main(argv) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    html = out.read_text(encoding="utf-8")
    data = json.loads(html.split('id="pfcs-data">', 1)[1].split("</script>", 1)[0])
    assert data["series"]["columns"] == ["x", "y", "z", "gripper_log"]  # the default channels, each drawn
    assert data["trajectory"]["channel"] == "position" and [s["name"] for s in data["segments"]] == ["right", "up"]
    assert data["meta"]["title"] == "demo.h5" and data["meta"]["confidence"]
