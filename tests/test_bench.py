"""pfcs.bench and `pfcs bench`: the slope fit, the data, the baselines, and a tiny run that
writes bench.json, bench.md and bench.png."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import pfcs
from pfcs import bench, cli


@pytest.mark.parametrize("k", [0.5, 1.0, 1.07, 1.5, 2.0])
def test_slope_fit_recovers_the_exponent_of_synthetic_timings(k):
    Ts = [1e4, 3e4, 1e5, 3e5, 1e6, 1e7]
    assert bench.fit_slope([(T, 3e-9 * T**k) for T in Ts]) == pytest.approx(k, abs=1e-12)
    # multiplicative noise of a few percent moves it little; order of points does not matter
    rng = np.random.default_rng(0)
    noisy = [(T, 3e-9 * T**k * math.exp(rng.normal(0, 0.03))) for T in reversed(Ts)]
    assert bench.fit_slope(noisy) == pytest.approx(k, abs=0.03)
    # T log T over 1e5..1e7 reads as a little above 1
    s = bench.fit_slope([(T, T * math.log2(T)) for T in (1e5, 1e6, 1e7)])
    assert 1.05 < s < 1.1


def test_slope_fit_needs_two_sizes():
    assert math.isnan(bench.fit_slope([]))
    assert math.isnan(bench.fit_slope([(1e4, 0.1), (1e4, 0.2)]))
    assert math.isnan(bench.fit_slope([(1e4, 0.0), (1e5, 0.1)]))  # no log of zero


def test_parse_method():
    assert bench.parse_method("warp") == {"name": "warp", "impl": "pfcs-auto", "metric": "warp", "mode": None}
    assert bench.parse_method("warp-once")["mode"] == "once"
    assert bench.parse_method("SSE")["mode"] == "fill"
    assert bench.parse_method("numpy-cos-gaps") == {"name": "numpy-cos-gaps", "impl": "numpy-fft", "metric": "cos",
                                                    "mode": "gaps"}
    assert bench.parse_method("scipy-fft-sse")["impl"] == "scipy-fft"
    assert bench.parse_method("scipy-sse")["impl"] == "scipy-oa"
    for bad in ("", "warp-fill", "cos-once", "numpy-warp", "fast"):
        with pytest.raises(ValueError):
            bench.parse_method(bad)


def test_make_demo_is_the_ar1_walk():
    """The NumPy-only generator is the AR(1) filter (scipy's lfilter) to rounding."""
    signal = pytest.importorskip("scipy.signal")
    T, d, seed = 300_000, 3, 5
    X = bench.make_demo(T, d, seed)
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-1, 1, d)
    zi, Y, chunk = np.zeros((1, d)), np.empty((T, d)), 1 << 17
    for s in range(0, T, chunk):
        n = min(chunk, T - s)
        v, zi = signal.lfilter([1.0], [1.0, -0.995], rng.standard_normal((n, d)), axis=0, zi=zi)
        Y[s:s + n] = pos + 1e-3 * np.cumsum(v, axis=0)
        pos = Y[s + n - 1].copy()
    assert np.abs(X - Y).max() < 1e-9
    ys = bench.make_subtasks(X, 4, 500, seed)
    assert [y.shape for y in ys] == [(500, 3)] * 4


def test_sliding_max_is_the_covering_maximum():
    rng = np.random.default_rng(1)
    for T, t in [(50, 1), (50, 7), (64, 8), (100, 100), (101, 13)]:
        s = rng.standard_normal(T - t + 1)
        want = np.array([max(s[max(0, n - t + 1):min(n, T - t) + 1]) for n in range(T)])
        assert np.array_equal(bench.sliding_max(s, t, T), want)


@pytest.mark.parametrize("metric", ["ccs", "sse", "cos"])
@pytest.mark.parametrize("mode", ["fill", "gaps"])
def test_numpy_baseline_agrees_with_pfcs(metric, mode):
    X = bench.make_demo(6000, 3, 2)
    ys = bench.make_subtasks(X, 3, 400, 2)
    ref = bench.IMPLEMENTATIONS["pfcs-auto"]()(X, ys, metric, mode)
    got = bench.IMPLEMENTATIONS["numpy-fft"]()(X, ys, metric, mode)
    c = bench.compare(ref, got)
    assert c["curve_rel"] < 1e-9 and c["q_rel"] < 1e-9 and c["label_agree"] == 1.0


def test_tiny_run_writes_json_table_and_plot(tmp_path, capsys):
    out = tmp_path / "b"
    argv = ["bench", "--T", "2000,4000,8000", "--t", "200", "--M", "3", "--repeats", "2",
            "--methods", "warp,cos-gaps,numpy-sse-fill", "--out", str(out)]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "| method" in text and "samples/s" in text and "log-log slope" in text
    data = json.loads((out / "bench.json").read_text())
    recs = data["records"]
    assert sorted({(r["name"], r["T"]) for r in recs}) == sorted(
        (m, T) for m in ("warp", "cos-gaps", "numpy-sse-fill") for T in (2000, 4000, 8000))
    for r in recs:
        assert r["median_s"] > 0 and len(r["samples_s"]) == 2 and r["threads"] == 1
        assert r["peak_rss_bytes"] > 10 * 2**20 and 0 <= r["call_bytes"] < r["peak_rss_bytes"]
        assert (r["d"], r["M"], r["t"]) == (3, 3, 200)
    assert set(data["slopes"]) == {"warp", "cos-gaps", "numpy-sse-fill"}
    assert all(isinstance(v, float) and -1 < v < 3 for v in data["slopes"].values())
    assert data["meta"]["data"] == {"kind": "generate", "d": 3, "M": 3, "t": 200, "seed": 0}
    md = (out / "bench.md").read_text()
    by_method, every_case = md.split("## Every case")
    assert by_method.count("| warp ") == 1 and "| T=2000 " in by_method and "| T=8000 " in by_method
    assert every_case.count("| warp ") == 3 and "| numpy-sse-fill " in every_case and "pfcs bench" in md
    png = (out / "bench.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000


def test_bench_on_files_and_skips(tmp_path, capsys):
    X = bench.make_demo(3000, 2, 3)
    ys = bench.make_subtasks(X, 2, 300, 3)
    np.savetxt(tmp_path / "demo.txt", X)
    for i, y in enumerate(ys):
        np.savetxt(tmp_path / f"s{i}.txt", y)
    argv = ["bench", str(tmp_path / "demo.txt"), "-s", f"a={tmp_path / 's0.txt'}", "-s", f"b={tmp_path / 's1.txt'}",
            "--repeats", "1", "--methods", "warp,sse-gaps,authors-ccs", "--no-memory"]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "demo.txt (3000 samples x 2 dims, 2 sub-tasks)" in text and "| sse-gaps" in text
    # errors: sub-tasks without a demo, --T with a demo, an unknown method
    assert cli.main(["bench", "-s", f"a={tmp_path / 's0.txt'}"]) == 2
    assert cli.main(argv[:6] + ["--T", "1e4"]) == 2
    with pytest.raises(SystemExit):
        cli.main(["bench", "--methods", "warp,best"])
    # a case predicted to exceed --max-seconds is skipped and listed
    r = bench.run(["cos-fill"], T=[2000, 10**9], t=100, M=2, repeats=1, memory=False, max_seconds=1e-9)
    assert [s["T"] for s in r.skipped] == [10**9] and "skipped" in r.table()


def test_svg_plot_without_matplotlib():
    series = [("warp", [(1e4, 0.01), (1e5, 0.1)], "warp (slope 1.00)"), ("cos", [(1e4, 0.001)], "cos (T=1e4 only)")]
    root = ET.fromstring(bench._svg_plot(series, "t"))
    assert root.tag.endswith("svg") and len(root.findall("{http://www.w3.org/2000/svg}polyline")) == 2


def test_warp_default_is_what_bench_times():
    X = bench.make_demo(3000, 3, 4)
    ys = bench.make_subtasks(X, 2, 300, 4)
    labels, seg, _ = bench.IMPLEMENTATIONS["pfcs-auto"]()(X, ys, "warp", None)
    assert seg.metric == "warp" and seg.mode == "subset"
    assert np.array_equal(labels, pfcs.segment(X, ys).labels)


def test_bench_needs_only_numpy(tmp_path):
    """`pip install pfcs && pfcs bench`: with SciPy and matplotlib unimportable (in the
    workers too) the run still times, and writes the plot as SVG."""
    import os
    import subprocess
    import sys

    block = tmp_path / "block"
    for name in ("scipy", "matplotlib"):
        (block / name).mkdir(parents=True)
        (block / name / "__init__.py").write_text(f"raise ImportError('{name} is not installed here')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(block)] + [p for p in sys.path if p]))
    out = tmp_path / "b"
    cmd = [sys.executable, "-m", "pfcs", "bench", "--T", "2000,4000", "--t", "200", "--M", "2", "--repeats", "1",
           "--methods", "warp,cos-gaps,numpy-cos-gaps", "--out", str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert sorted(f.name for f in out.iterdir()) == ["bench.json", "bench.md", "bench.svg"]
    assert len(json.loads((out / "bench.json").read_text())["records"]) == 6
    ET.fromstring((out / "bench.svg").read_text())
