"""pfcs.plot: figures for 2-D, 3-D and >3-D data, their axes, legends, colours and files."""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")

from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import pfcs  # noqa: E402
from pfcs import plot as pp  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
NAMES = ("loop", "line", "wave")


def _templates(d: int) -> dict:
    t = np.linspace(0, 2 * np.pi, 60)
    loop = np.c_[np.cos(t) - 1, np.sin(t)]
    line = np.c_[np.linspace(0, 2, 40), np.zeros(40)]
    s = np.linspace(0, 6 * np.pi, 50)
    wave = np.c_[np.linspace(0, 2, 50), 0.4 * np.sin(s)]
    subs = {"loop": loop, "line": line, "wave": wave}
    if d == 2:
        return subs
    out = {}
    for k, (n, Y) in enumerate(subs.items()):
        extra = [np.linspace(0, 0.5 * (j + 1), len(Y)) * (k + 1) for j in range(d - 2)]
        out[n] = np.column_stack([Y, *extra])
    return out


def _case(d: int):
    """A demonstration made of the three templates plus an unmatched stretch, so that
    ``gaps`` leaves unlabelled (-1) samples; returns (demo, subtasks, seg, truth)."""
    subs = _templates(d)
    parts, offset = [], np.zeros(d)
    for Y in subs.values():
        parts.append(Y - Y[0] + offset)
        offset = parts[-1][-1]
    rng = np.random.default_rng(7)
    tail = offset + np.cumsum(rng.normal(0, 0.05, size=(30, d)), axis=0)
    demo = np.vstack(parts + [tail])
    demo = demo + rng.normal(0, 0.005, demo.shape)
    seg = pfcs.segment(demo, subs, metric="sse", mode="gaps")
    lengths = [len(Y) for Y in subs.values()]
    truth = np.full(len(demo), -1, dtype=np.int64)
    start = 0
    for i, n in enumerate(lengths):
        truth[start : start + n] = i
        start += n
    return demo, subs, seg, truth


@pytest.fixture(params=[2, 3, 5], ids=["2d", "3d", "5d"])
def case(request):
    demo, subs, seg, truth = _case(request.param)
    assert (seg.labels == -1).any(), "the fixture must contain unlabelled samples"
    assert set(seg.labels[seg.labels >= 0]) == {0, 1, 2}
    return request.param, demo, subs, seg, truth


def _axes(fig, label):
    found = [a for a in fig.get_axes() if a.get_label() == label]
    assert found, f"no axes labelled {label!r}; have {[a.get_label() for a in fig.get_axes()]}"
    return found[0]


def _legend_texts(fig):
    legends = list(fig.legends) + [a.get_legend() for a in fig.get_axes() if a.get_legend() is not None]
    return [t.get_text() for leg in legends for t in leg.get_texts()]


def _trajectory_collection(ax):
    colls = [c for c in ax.collections if c.get_gid() == "pfcs-trajectory"]
    assert len(colls) == 1
    return colls[0]


# ---------------------------------------------------------------------------
# trajectory


def test_trajectory_axes_and_legend(case):
    d, demo, subs, seg, truth = case
    fig = pp.trajectory(demo, seg, subs, truth=truth)
    assert isinstance(fig, Figure)
    labels = sorted(a.get_label() for a in fig.get_axes())
    assert labels == sorted(["trajectory"] + [f"template {n}" for n in NAMES])
    main = _axes(fig, "trajectory")
    assert (main.name == "3d") == (d >= 3)
    assert main.get_xlabel() == "x [m]" and main.get_ylabel() == "y [m]"
    if d >= 3:
        assert main.get_zlabel() == "z [m]"
    texts = _legend_texts(fig)
    for n in NAMES:
        assert n in texts
    assert "unlabelled" in texts and "true boundary" in texts
    assert fig._suptitle is not None and fig._suptitle.get_text() == "SSE segmentation (gaps)"


def test_trajectory_colours_agree_with_labels(case):
    d, demo, subs, seg, truth = case
    fig = pp.trajectory(demo, seg, subs)
    main = _axes(fig, "trajectory")
    coll = _trajectory_collection(main)
    colors = np.asarray(coll.get_colors())
    assert colors.shape == (len(demo) - 1, 4)
    palette = pp.class_colors(len(seg.names))
    # every step k -> k+1 is drawn in the colour of labels[k]
    expected = np.array([to_rgba(pp.UNLABELLED_COLOR if lab < 0 else palette[lab]) for lab in seg.labels[:-1]])
    np.testing.assert_allclose(colors, expected)
    # one segment explicitly: the samples of the "line" segment are orange-ish tab10 #1
    s = next(s for s in seg.segments if s.name == "line")
    np.testing.assert_allclose(colors[s.start : s.stop - 1], [to_rgba(palette[1])] * (s.stop - 1 - s.start))
    u = next(s for s in seg.segments if s.label == -1)
    np.testing.assert_allclose(colors[u.start : min(u.stop, len(demo) - 1)][0], to_rgba(pp.UNLABELLED_COLOR))
    # each template panel draws its template in the same class colour
    for i, n in enumerate(NAMES):
        tax = _axes(fig, f"template {n}")
        line = tax.get_lines()[0]
        assert to_rgba(line.get_color()) == to_rgba(palette[i])
        assert tax.get_title() == n


def test_trajectory_into_given_axes_and_subfigures():
    demo, subs, seg, truth = _case(2)
    fig = Figure()
    ax = fig.add_subplot()
    assert pp.trajectory(demo, seg, ax=ax, title="") is fig
    assert ax.get_label() == "trajectory"
    with pytest.raises(ValueError, match="fig="):
        pp.trajectory(demo, seg, subs, ax=ax)
    big = Figure(figsize=(9, 3), layout="constrained")
    for sub, metric in zip(big.subfigures(1, 3), pfcs.METRICS):
        pp.trajectory(demo, pfcs.segment(demo, subs, metric=metric), subs, fig=sub, title=metric)
    assert sum(a.get_label() == "trajectory" for a in big.get_axes()) == 3


def test_trajectory_one_dimensional_and_truth_as_starts():
    t = np.linspace(0, 1, 40)
    up, down = t, 1 - t
    demo = np.r_[up, down]
    seg = pfcs.segment(demo, {"up": up, "down": down}, metric="sse")
    fig = pp.trajectory(demo, seg, {"up": up, "down": down}, truth=[0, 40], unit=None)
    main = _axes(fig, "trajectory")
    assert main.get_xlabel() == "sample"
    assert "true boundary" in _legend_texts(fig)


def test_trajectory_errors():
    demo, subs, seg, truth = _case(2)
    with pytest.raises(ValueError, match="samples"):
        pp.trajectory(demo[:-1], seg)
    with pytest.raises(ValueError, match="sub-task"):
        pp.trajectory(demo, seg, list(subs.values())[:2])
    with pytest.raises(TypeError, match="Segmentation"):
        pp.trajectory(demo, seg.labels)
    with pytest.raises(ValueError, match="starts"):
        pp.trajectory(demo, seg, truth=[0, 5, 3])


# ---------------------------------------------------------------------------
# timeline


def test_timeline_axes_bands_and_legend(case):
    d, demo, subs, seg, truth = case
    gripper = np.linspace(0, 0.05, len(demo))
    fig = pp.timeline(demo, seg, truth, gripper=gripper)
    labels = [a.get_label() for a in fig.get_axes()]
    assert labels == [f"dim {k}" for k in range(d)] + ["gripper", "segments"]
    dims = ["x", "y", "z"] + [f"dim {k}" for k in range(3, d)]
    for k in range(d):
        assert _axes(fig, f"dim {k}").get_ylabel() == f"{dims[k]} [m]"
    assert _axes(fig, "gripper").get_ylabel() == "gripper [m]"
    band = _axes(fig, "segments")
    assert band.get_xlabel() == "sample"
    assert [t.get_text() for t in band.get_yticklabels()] == ["truth", "predicted"]
    # one bar per run in each band row, coloured by class
    n_runs = len(seg.segments) + len([r for r in pp._runs(truth)])
    assert len(band.collections) == n_runs
    palette = pp.class_colors(len(seg.names))
    first_pred = next(s for s in seg.segments if s.label >= 0)
    bar_colors = [tuple(c.get_facecolor()[0]) for c in band.collections]
    assert to_rgba(palette[first_pred.label]) in bar_colors
    texts = _legend_texts(fig)
    for n in NAMES:
        assert n in texts
    assert "unlabelled" in texts and "true start" in texts
    # the axes share the sample axis
    assert _axes(fig, "dim 0").get_shared_x_axes().joined(_axes(fig, "dim 0"), band)


def test_timeline_truth_as_starts_and_names():
    demo, subs, seg, truth = _case(3)
    fig = pp.timeline(demo, seg, [0, 60, 100], names=["A", "B", "C"], unit=None)
    assert [a.get_label() for a in fig.get_axes()] == ["dim 0", "dim 1", "dim 2", "segments"]
    assert _axes(fig, "dim 0").get_ylabel() == "x"
    band = _axes(fig, "segments")
    assert [t.get_text() for t in band.get_yticklabels()] == ["predicted"]
    # two true boundaries after 0, as dashed vertical lines in every panel
    assert sum(1 for ln in _axes(fig, "dim 1").get_lines() if ln.get_linestyle() == "--") == 2
    assert {"A", "B", "C"} <= set(_legend_texts(fig))
    with pytest.raises(ValueError, match="gripper"):
        pp.timeline(demo, seg, gripper=np.zeros(3))
    with pytest.raises(ValueError, match="name"):
        pp.timeline(demo, seg, names=["only one"])


# ---------------------------------------------------------------------------
# curves


def test_curves_axes_and_markers(case):
    d, demo, subs, seg, truth = case
    fig = pp.curves(seg)
    assert [a.get_label() for a in fig.get_axes()] == ["similarity", "scores"]
    ax_s, ax_q = fig.get_axes()
    assert ax_q.get_xlabel() == "sample" and "offset" in ax_s.get_xlabel()
    assert "Q" in ax_q.get_ylabel()
    palette = pp.class_colors(len(seg.names))
    # one curve per sub-task with the right length and colour, then one star per labelled run
    curves = [ln for ln in ax_s.get_lines() if ln.get_marker() in ("None", None, "")]
    assert [len(ln.get_xdata()) for ln in curves] == [len(c) for c in seg.curves]
    assert [to_rgba(ln.get_color(), 1) for ln in curves] == [to_rgba(c) for c in palette]
    stars = [ln for ln in ax_s.get_lines() if ln.get_marker() == "*"]
    labelled = [s for s in seg.segments if s.label >= 0]
    assert len(stars) == len(labelled)
    for star, s in zip(stars, labelled):
        assert star.get_ydata()[0] == pytest.approx(s.score)
        assert to_rgba(star.get_color()) == to_rgba(palette[s.label])
    qs = [ln for ln in ax_q.get_lines()]
    assert len(qs) == len(seg.names)
    np.testing.assert_allclose(qs[0].get_ydata(), seg.scores[:, 0])
    texts = _legend_texts(fig)
    for n in NAMES:
        assert n in texts


# ---------------------------------------------------------------------------
# save


@pytest.mark.parametrize("suffix", [".png", ".pdf", ".PNG"])
def test_save_formats(tmp_path, suffix):
    demo, subs, seg, truth = _case(3)
    fig = pp.trajectory(demo, seg, subs, truth=truth)
    out = pp.save(fig, tmp_path / "a" / "b" / f"traj{suffix}")
    assert out.is_file() and out.stat().st_size > 1000
    head = out.read_bytes()[:8]
    if suffix.lower() == ".png":
        assert head == PNG_SIGNATURE
    else:
        assert head.startswith(b"%PDF")


def test_save_png_dpi(tmp_path):
    fig = Figure(figsize=(2, 1))
    fig.add_subplot().plot([0, 1])
    p = pp.save(fig, tmp_path / "f.png", bbox_inches=None)
    data = p.read_bytes()
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (400, 200)  # 2 x 1 in at 200 dpi


def test_save_errors(tmp_path):
    fig = Figure()
    with pytest.raises(ValueError, match="suffix"):
        pp.save(fig, tmp_path / "f.jpeg")
    with pytest.raises(TypeError):
        pp.save(object(), tmp_path / "f.png")


# ---------------------------------------------------------------------------
# environment


def test_threads_headless(tmp_path):
    demo, subs, seg, truth = _case(3)
    errors = []

    def work(k):
        try:
            fig = [pp.trajectory, pp.timeline][k % 2](demo, seg, subs if k % 2 == 0 else truth)
            pp.save(fig, tmp_path / f"t{k}.png")
            pp.save(pp.curves(seg), tmp_path / f"c{k}.png")
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert all((tmp_path / f"t{k}.png").read_bytes()[:8] == PNG_SIGNATURE for k in range(4))


def test_no_pyplot_and_lazy_import():
    code = (
        "import sys, numpy as np, pfcs, pfcs.plot as pp\n"
        "assert 'matplotlib' not in sys.modules, 'imported matplotlib eagerly'\n"
        "t = np.linspace(0, 1, 30); a = np.c_[t, 0 * t]; b = np.c_[0 * t, t]\n"
        "x = np.r_[a, b + a[-1]]; s = pfcs.segment(x, [a, b], metric='cos')\n"
        "w = pfcs.segment(x, [a, b + a[-1]])\n"
        "pp.trajectory(x, s, [a, b]); pp.timeline(x, s); pp.curves(s); pp.timeline(x, w)\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'used pyplot'\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_curves_of_warp_is_a_clear_error():
    t = np.linspace(0, 1, 30)
    a, b = np.c_[t, 0 * t], np.c_[1 + 0 * t, t]
    w = pfcs.segment(np.r_[a, b], [a, b])
    with pytest.raises(ValueError, match="no similarity curves"):
        pp.curves(w)


def test_missing_matplotlib_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    demo, subs, seg, truth = _case(2)
    with pytest.raises(ImportError, match=r'pip install "pfcs\[plot\]"'):
        pp.trajectory(demo, seg)


def test_class_colors():
    assert pp.class_colors(3) == list(pp.PALETTE[:3])
    assert pp.class_colors(len(pp.PALETTE) + 1)[-1] == pp.PALETTE[0]
    assert pp.UNLABELLED_COLOR not in pp.PALETTE


# ---------------------------------------------------------------------------
# the paper's table-setting data


@pytest.mark.requires_shared
def test_table_setting_figures(shared_dir, tmp_path):
    from pfcs.evaluate import labels_from_segments

    d = Path(shared_dir) / "data" / "table-setting"
    X = np.loadtxt(d / "full_tasks" / "fetch_recorded_demo_1730997119.txt")
    names = ["plate", "napkin", "cup", "fork", "spoon"]
    ids = [1730996323, 1730996415, 1730996653, 1730996760, 1730996917]
    reps = {n: np.loadtxt(d / "subtasks" / f"fetch_recorded_demo_{k}.txt") for n, k in zip(names, ids)}
    seg = pfcs.segment(X, reps, metric="cos", mode="gaps")
    truth = labels_from_segments([0, 1125, 2591, 3986, 5666], names, len(X), names)
    fig = pp.trajectory(X, seg, reps, truth=truth)
    colors = np.asarray(_trajectory_collection(_axes(fig, "trajectory")).get_colors())
    fork = next(s for s in seg.segments if s.name == "fork")
    assert np.allclose(colors[fork.start : fork.stop - 1], to_rgba(pp.class_colors(5)[3]))
    for f, name in [(fig, "traj.png"), (pp.timeline(X, seg, truth), "time.pdf"), (pp.curves(seg), "curves.png")]:
        assert pp.save(f, tmp_path / name).stat().st_size > 10_000
