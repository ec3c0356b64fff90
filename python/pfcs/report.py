"""An interactive HTML report of one segmentation: ``pfcs segment ... --report out.html``.

:func:`write_report` writes **one self-contained HTML file** (no network, no library: the
data is embedded as JSON and drawn by inline JavaScript as SVG) showing

* every channel of the demonstration over time, with the segments as coloured bands, and
  a segment track with each segment's name and confidence (``metric="warp"``; the paper's
  metrics have none), zoomable (mouse wheel, or drag a range on the segment track), pannable
  (drag), linked across channels; a click on a segment's row zooms to it;
* the trajectory (the first two or three position dimensions, any pair of them) coloured by
  segment, zoomable and pannable;
* the sub-task templates, each demonstration's channels over its own time.

Long recordings are downsampled for display (per bucket of samples its minimum and maximum
for the channels, every k-th sample for the trajectory); the page says so and by how much.
The page records any JavaScript error in the DOM (``#pfcs-errors``) and sets
``data-status="ok"`` on ``<body>`` once everything is drawn, so a headless browser can check it.

>>> import numpy as np, pfcs
>>> from pfcs.report import report_html
>>> t = np.linspace(0, 1, 50)
>>> right, up = np.c_[t, 0 * t], np.c_[1 + 0 * t, t]
>>> seg = pfcs.segment(np.r_[right, up], {"right": right, "up": up})
>>> html = report_html(np.r_[right, up], seg, {"right": right, "up": up})
>>> html.startswith("<!DOCTYPE html>") and "http" not in html.split("<script")[0]
True
"""

from __future__ import annotations

import html as _html
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

__all__ = ["write_report", "report_html", "PALETTE"]

#: Segment colours by sub-task index (unlabelled samples are grey).
PALETTE = ("#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#b07aa1", "#76b7b2", "#edc948", "#ff9da7",
           "#9c755f", "#2f4b7c", "#a05195", "#d45087", "#665191", "#00a6a6", "#8cd17d", "#b6992d")


def _channels(data: Any, what: str) -> Tuple[List[Tuple[str, np.ndarray]], Optional[np.ndarray]]:
    """(channel name, (T, d_c) array) pairs and the time stamps (or None)."""
    from .channels import Demonstration
    from .segment import as_matrix

    if isinstance(data, (Mapping, Demonstration)):
        time = getattr(data, "time", None)
        return [(str(k), as_matrix(v, f"{what} channel {k!r}")) for k, v in data.items()], time
    return [("values", as_matrix(data, what))], None


def _column_names(name: str, d: int) -> List[str]:
    if name == "position" and d == 3:
        return ["x", "y", "z"]
    if name == "orientation" and d == 4:
        return ["qx", "qy", "qz", "qw"]
    if d == 1:
        return [name]
    return [f"{name}[{k}]" for k in range(d)] if name != "values" else [f"column {k}" for k in range(d)]


def _numbers(a: np.ndarray) -> List[Any]:
    """Compact JSON numbers (6 significant digits) of a 1-D or 2-D array, rows as lists."""
    a = np.asarray(a, dtype=float)
    text = np.char.mod("%.6g", a)
    if a.ndim == 1:
        return [float(x) for x in text]
    return [[float(x) for x in row] for row in text]


def _envelope(values: np.ndarray, max_points: int) -> Tuple[np.ndarray, np.ndarray, int]:
    """Sample indices and values kept for display: everything when short, else per bucket
    of ``k`` samples the minimum and the maximum of each column (in time order)."""
    T = len(values)
    if T <= max_points:
        return np.arange(T), values, 1
    k = int(math.ceil(2 * T / max_points))
    nb = T // k
    head = values[:nb * k].reshape(nb, k, -1)
    base = np.arange(nb) * k
    lo, hi = head.argmin(axis=1), head.argmax(axis=1)  # (nb, d) per column
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    cols = values.shape[1]
    # one pair of points per bucket and column: each column keeps its own extremes, drawn at
    # the bucket's two ends (the columns share an x grid)
    idx = np.empty(2 * nb, dtype=np.int64)
    idx[0::2], idx[1::2] = base, base + k - 1
    out = np.empty((2 * nb, cols))
    rows = np.arange(nb)[:, None]
    c = np.arange(cols)[None, :]
    out[0::2] = head[rows, first, c]
    out[1::2] = head[rows, second, c]
    if nb * k < T:  # the tail
        idx = np.r_[idx, np.arange(nb * k, T)]
        out = np.r_[out, values[nb * k:]]
    return idx, out, k


def _stride(T: int, max_points: int) -> int:
    return max(1, int(math.ceil(T / max_points)))


def _template_list(subtasks: Any) -> List[Tuple[str, List[Any]]]:
    from .channels import Demonstration

    if subtasks is None:
        return []
    if isinstance(subtasks, Mapping) and not isinstance(subtasks, Demonstration):
        items = list(subtasks.items())
    else:
        items = [(str(i), v) for i, v in enumerate(subtasks)]
    from .segment import _is_array_list

    out = []
    for name, v in items:
        several = isinstance(v, (list, tuple)) and bool(v) and (
            all(isinstance(y, (Mapping, Demonstration)) for y in v) or _is_array_list(v))
        out.append((str(name), list(v) if several else [v]))
    return out


def _trajectory_columns(channels: List[Tuple[str, np.ndarray]]) -> Tuple[str, List[int], List[str]]:
    """Which columns of the side-by-side matrix draw the trajectory: the position channel's
    first three, else the first channel with two or more columns, else the first columns."""
    start, chosen = 0, None
    for name, a in channels:
        if name == "position":
            chosen = (name, start, a.shape[1])
            break
        start += a.shape[1]
    if chosen is None:
        start = 0
        for name, a in channels:
            if a.shape[1] >= 2:
                chosen = (name, start, a.shape[1])
                break
            start += a.shape[1]
    if chosen is None:
        total = sum(a.shape[1] for _, a in channels)
        names = [n for name, a in channels for n in _column_names(name, a.shape[1])]
        return "columns", list(range(min(3, total))), names[:3]
    name, s, d = chosen
    return name, list(range(s, s + min(3, d))), _column_names(name, d)[:3]


def report_data(demo: Any, result: Any, subtasks: Any = None, *, title: Optional[str] = None,
                max_points: int = 10000, template_points: int = 600) -> Dict[str, Any]:
    """The JSON-ready data of a report (what :func:`report_html` embeds)."""
    channels, time = _channels(demo, "the demonstration")
    T = channels[0][1].shape[0]
    if len(result.labels) != T:
        raise ValueError(f"the result has {len(result.labels)} labels but the demonstration {T} samples; "
                         "pass the demonstration that was segmented")
    if not isinstance(max_points, int) or max_points < 10:
        raise ValueError(f"max_points must be an integer >= 10, got {max_points!r}")
    X = np.concatenate([a for _, a in channels], axis=1)
    idx, env, k = _envelope(X, max_points)
    col_channel, cols = [], []
    for name, a in channels:
        for cname in _column_names(name, a.shape[1]):
            cols.append(cname)
            col_channel.append(name)
    names = list(result.names)
    conf = list(result.confidence) if len(result.confidence) == len(result.segments) else [math.nan] * len(result.segments)
    segments = []
    for s, c in zip(result.segments, conf):
        segments.append({
            "label": int(s.label), "name": s.name if s.name is not None else "unlabelled",
            "start": int(s.start), "stop": int(s.stop),
            "score": None if s.score is None or math.isnan(s.score) else float(f"{s.score:.6g}"),
            "confidence": None if c is None or math.isnan(c) else float(f"{c:.4g}"),
        })
    traj_name, traj_cols, traj_names = _trajectory_columns(channels)
    step = _stride(T, max_points)
    tidx = np.arange(0, T, step)
    if tidx[-1] != T - 1:
        tidx = np.r_[tidx, T - 1]
    labels = np.asarray(result.labels)
    templates = []
    for name, demos in _template_list(subtasks):
        for j, y in enumerate(demos):
            ych, _ = _channels(y, f"sub-task {name!r}")
            Y = np.concatenate([a for _, a in ych], axis=1)
            yi, yv, _ = _envelope(Y, template_points)
            templates.append({
                "name": name, "demo": j, "label": names.index(name) if name in names else -1,
                "samples": int(len(Y)), "x": yi.tolist(), "values": _numbers(yv.T),
                "columns": [c for cn, a in ych for c in _column_names(cn, a.shape[1])],
            })
    meta = {
        "title": title or "pfcs segmentation", "T": int(T), "d": int(X.shape[1]), "metric": result.metric,
        "mode": result.mode, "names": names, "bucket": k, "shown": int(len(idx)), "trajectory_stride": step,
        "trajectory_shown": int(len(tidx)), "duration_s": (float(time[-1] - time[0]) if time is not None and len(time) else None),
        "confidence": result.metric == "warp",
    }
    return {
        "meta": meta, "palette": list(PALETTE), "segments": segments,
        "series": {"x": idx.tolist(), "columns": cols, "channel_of": col_channel, "values": _numbers(env.T)},
        "trajectory": {"channel": traj_name, "columns": traj_names, "values": _numbers(X[tidx][:, traj_cols].T),
                       "labels": labels[tidx].tolist(), "x": tidx.tolist()},
        "templates": templates,
    }


def report_html(demo: Any, result: Any, subtasks: Any = None, *, title: Optional[str] = None,
                max_points: int = 10000) -> str:
    """The report as one HTML document (a string); see :func:`write_report`."""
    data = report_data(demo, result, subtasks, title=title, max_points=max_points)
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    page_title = _html.escape(data["meta"]["title"])
    return (_TEMPLATE.replace("__TITLE__", page_title).replace("__CSS__", _CSS).replace("__JS__", _JS)
            .replace("__DATA__", payload))


def write_report(path: Any, demo: Any, result: Any, subtasks: Any = None, *, title: Optional[str] = None,
                 max_points: int = 10000) -> Path:
    """Write an interactive, self-contained HTML report of a segmentation.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.html`` file to write (its folder is created).
    demo : array_like (T, d) or mapping channel -> array (e.g. :class:`pfcs.channels.Demonstration`)
        The demonstration that was segmented, as given to :func:`pfcs.segment`: each
        channel is drawn in its own panel.
    result : pfcs.Segmentation
        What :func:`pfcs.segment` returned for it.
    subtasks : mapping name -> array or list of arrays (or channels), optional
        The sub-task demonstrations (templates), drawn beside the segments.
    title : str, optional
        The page's title (default "pfcs segmentation").
    max_points : int, default 10000
        Samples kept for display per channel panel and for the trajectory; longer
        recordings are downsampled (the page says by how much).

    Returns
    -------
    pathlib.Path
        The file written. It needs no network and no other file to open.
    """
    p = Path(os.fspath(path))
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(report_html(demo, result, subtasks, title=title, max_points=max_points), encoding="utf-8")
    return p


_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="pfcs.report">
<title>__TITLE__</title>
<style>__CSS__</style>
</head>
<body data-status="loading">
<header>
  <h1 id="title">__TITLE__</h1>
  <p id="summary"></p>
  <p id="notes" class="note"></p>
</header>
<div id="pfcs-errors" hidden></div>
<section>
  <h2>Channels over time</h2>
  <p class="help">Wheel: zoom (time). Drag: pan. Shift-drag on the segment track: zoom to a range.
    Double-click: everything. Click a segment: zoom to it. Band opacity in the channels: the
    segment's confidence (warp).</p>
  <div class="toolbar"><button id="reset" type="button">Show everything</button>
    <span id="range"></span></div>
  <div id="timeline"></div>
</section>
<section class="two">
  <div>
    <h2>Trajectory</h2>
    <p class="help">Wheel: zoom. Drag: pan. Double-click: everything.
      <label>view <select id="pair"></select></label></p>
    <div id="trajectory"></div>
    <div id="legend" class="legend"></div>
  </div>
  <div>
    <h2>Segments</h2>
    <div class="tablewrap"><table id="segments"><thead><tr><th>#</th><th>sub-task</th><th>start</th><th>stop</th>
      <th>samples</th><th>score</th><th>confidence</th></tr></thead><tbody></tbody></table></div>
  </div>
</section>
<section>
  <h2>Sub-task templates</h2>
  <p class="help">Each demonstration of each sub-task, its channels over its own samples.</p>
  <div id="templates"></div>
</section>
<footer class="note">Written by pfcs.report: one file, no network; the data is embedded below as JSON.</footer>
<script type="application/json" id="pfcs-data">__DATA__</script>
<script>__JS__</script>
</body>
</html>
"""

_CSS = """
body { font: 14px/1.4 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 16px 24px; color: #222; background: #fff; }
h1 { font-size: 20px; margin: 0 0 4px; } h2 { font-size: 16px; margin: 18px 0 4px; }
.note, .help { color: #666; font-size: 12px; margin: 2px 0; }
#pfcs-errors { background: #fee; color: #900; border: 1px solid #c00; padding: 6px; white-space: pre-wrap; }
svg { display: block; user-select: none; }
svg text { font-size: 11px; fill: #333; }
.axis line, .axis path { stroke: #999; }
.grid { stroke: #eee; }
.panel-title { font-weight: 600; }
.band { cursor: pointer; }
.band:hover { stroke: #000; stroke-width: 1; }
.toolbar { margin: 4px 0; } .toolbar span { color: #555; margin-left: 8px; font-size: 12px; }
.two { display: flex; gap: 24px; flex-wrap: wrap; } .two > div { flex: 1 1 460px; min-width: 0; }
.tablewrap { max-height: 420px; overflow: auto; border: 1px solid #ddd; }
table { border-collapse: collapse; width: 100%; font-size: 12px; }
th, td { padding: 3px 6px; border-bottom: 1px solid #eee; text-align: right; }
th { position: sticky; top: 0; background: #f6f6f6; } td:nth-child(2), th:nth-child(2) { text-align: left; }
tbody tr { cursor: pointer; } tbody tr:hover { background: #f0f4ff; }
.swatch { display: inline-block; width: 10px; height: 10px; margin-right: 5px; vertical-align: middle; border-radius: 2px; }
.legend span { margin-right: 12px; font-size: 12px; white-space: nowrap; }
#templates { display: flex; flex-wrap: wrap; gap: 12px; }
.tpl { border: 1px solid #ddd; border-top-width: 4px; padding: 2px 4px; }
.conf { display: inline-block; height: 8px; background: #555; vertical-align: middle; margin-right: 4px; }
"""

_JS = r"""
(function () {
  "use strict";
  var errors = [];
  function fail(msg) {
    errors.push(String(msg));
    var box = document.getElementById("pfcs-errors");
    if (box) { box.hidden = false; box.textContent = "Error while drawing the report:\n" + errors.join("\n"); }
    document.body.setAttribute("data-status", "error");
  }
  window.onerror = function (msg, src, line, col) { fail(msg + " (line " + line + ":" + col + ")"); };
  window.addEventListener("unhandledrejection", function (e) { fail("unhandled rejection: " + e.reason); });
  var consoleError = console.error;
  console.error = function () { fail(Array.prototype.join.call(arguments, " ")); consoleError.apply(console, arguments); };

  var D = JSON.parse(document.getElementById("pfcs-data").textContent);
  var NS = "http://www.w3.org/2000/svg";
  var meta = D.meta, segs = D.segments, S = D.series;

  function el(tag, attrs, parent, text) {
    var e = document.createElementNS(NS, tag);
    for (var k in attrs) if (attrs.hasOwnProperty(k)) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  function colour(label) { return label < 0 ? "#bbbbbb" : D.palette[label % D.palette.length]; }
  function fmt(v) {
    if (v === null || v === undefined) return "-";
    var a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(2);
    return (Math.round(v * 1000) / 1000).toString();
  }
  function ticks(lo, hi, n) {
    var span = hi - lo; if (!(span > 0)) return [lo];
    var step = Math.pow(10, Math.floor(Math.log10(span / n)));
    var err = span / n / step;
    if (err >= 7.5) step *= 10; else if (err >= 3.5) step *= 5; else if (err >= 1.5) step *= 2;
    var out = [], v = Math.ceil(lo / step) * step;
    for (; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return out;
  }
  function minmax(arr, i0, i1) {
    var lo = Infinity, hi = -Infinity;
    for (var i = i0; i < i1; i++) { var v = arr[i]; if (v < lo) lo = v; if (v > hi) hi = v; }
    if (lo === Infinity) { lo = 0; hi = 1; }
    if (lo === hi) { lo -= 0.5; hi += 0.5; }
    var pad = (hi - lo) * 0.05; return [lo - pad, hi + pad];
  }
  function bisect(xs, v) { var lo = 0, hi = xs.length; while (lo < hi) { var m = (lo + hi) >> 1; if (xs[m] < v) lo = m + 1; else hi = m; } return lo; }

  // ----- summary
  var title = document.getElementById("summary");
  var used = {}; segs.forEach(function (s) { if (s.label >= 0) used[s.name] = (used[s.name] || 0) + 1; });
  title.textContent = meta.T + " samples x " + meta.d + " dims" + (meta.duration_s ? " (" + meta.duration_s.toFixed(1) + " s)" : "") +
    "; metric " + meta.metric + ", mode " + meta.mode + "; " + segs.length + " segments; sub-tasks: " + meta.names.join(", ") + ".";
  var notes = [];
  if (meta.bucket > 1) notes.push("Downsampled for display: the channels show " + meta.shown + " of " + meta.T +
    " samples (per bucket of " + meta.bucket + " samples its minimum and maximum), the trajectory one sample in " +
    meta.trajectory_stride + " (" + meta.trajectory_shown + " points). Segments are exact.");
  else notes.push("Every sample is shown.");
  if (!meta.confidence) notes.push("The paper's metrics give no confidence per segment (warp does).");
  document.getElementById("notes").textContent = notes.join(" ");

  // ----- segments table
  var tbody = document.querySelector("#segments tbody");
  segs.forEach(function (s, i) {
    var tr = document.createElement("tr");
    tr.setAttribute("data-segment", i);
    var conf = s.confidence === null ? "-" : '<span class="conf" style="width:' + Math.round(40 * s.confidence) + 'px"></span>' + s.confidence.toFixed(2);
    tr.innerHTML = "<td>" + i + "</td><td><span class=\"swatch\" style=\"background:" + colour(s.label) + "\"></span>" +
      s.name.replace(/[&<>]/g, function (c) { return {"&": "&amp;", "<": "&lt;", ">": "&gt;"}[c]; }) + "</td><td>" + s.start +
      "</td><td>" + s.stop + "</td><td>" + (s.stop - s.start) + "</td><td>" + fmt(s.score) + "</td><td>" + conf + "</td>";
    tr.addEventListener("click", function () { zoomTo(s.start - 0.05 * (s.stop - s.start), s.stop + 0.05 * (s.stop - s.start)); });
    tbody.appendChild(tr);
  });
  var legend = document.getElementById("legend");
  meta.names.forEach(function (n, i) {
    var sp = document.createElement("span");
    sp.innerHTML = '<span class="swatch" style="background:' + colour(i) + '"></span>';
    sp.appendChild(document.createTextNode(n + (used[n] ? "" : " (not used)")));
    legend.appendChild(sp);
  });
  if (segs.some(function (s) { return s.label < 0; })) {
    var sp = document.createElement("span");
    sp.innerHTML = '<span class="swatch" style="background:#bbbbbb"></span>unlabelled'; legend.appendChild(sp);
  }

  // ----- timeline: the segment track and one panel per channel, sharing the time range
  var view = { x0: 0, x1: meta.T };
  var box = document.getElementById("timeline");
  var W = Math.max(640, Math.min(1600, (box.clientWidth || 1100))), L = 70, R = 16;
  var channels = [];
  S.channel_of.forEach(function (c, j) {
    var last = channels[channels.length - 1];
    if (!last || last.name !== c) channels.push(last = { name: c, cols: [] });
    last.cols.push(j);
  });
  var lineColours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#17becf", "#7f7f7f", "#bcbd22"];
  var trackH = 46, panelH = 130, gap = 22;
  var H = trackH + 28 + channels.length * (panelH + gap) + 20;
  var svg = el("svg", { width: W, height: H, id: "timeline-svg", viewBox: "0 0 " + W + " " + H }, box);
  el("defs", {}, svg).appendChild((function () {
    var cp = document.createElementNS(NS, "clipPath"); cp.setAttribute("id", "clip-time");
    el("rect", { x: L, y: 0, width: W - L - R, height: H }, cp); return cp; })());
  function sx(x) { return L + (x - view.x0) / (view.x1 - view.x0) * (W - L - R); }
  function invx(px) { return view.x0 + (px - L) / (W - L - R) * (view.x1 - view.x0); }

  var track = el("g", { id: "segment-track" }, svg);
  var panels = [];
  channels.forEach(function (ch, k) {
    var top = trackH + 28 + k * (panelH + gap);
    var g = el("g", { "class": "panel", "data-channel": ch.name }, svg);
    panels.push({ g: g, top: top, ch: ch });
  });
  var axisG = el("g", { "class": "axis" }, svg);

  function drawTimeline() {
    var i, s;
    while (track.firstChild) track.removeChild(track.firstChild);
    el("text", { x: 4, y: 14, "class": "panel-title" }, track, "segments");
    var bands = el("g", { "clip-path": "url(#clip-time)" }, track);
    for (i = 0; i < segs.length; i++) {
      s = segs[i];
      var x0 = sx(s.start), x1 = sx(s.stop);
      var r = el("rect", { "class": "band", "data-segment": i, "data-name": s.name, "data-label": s.label,
        "data-confidence": s.confidence === null ? "" : s.confidence, x: x0, y: 4, width: Math.max(0.5, x1 - x0),
        height: trackH - 8, fill: colour(s.label), "fill-opacity": s.label < 0 ? 0.5 : 0.9, stroke: "#fff", "stroke-width": 1 }, bands);
      el("title", {}, r, s.name + " [" + s.start + ", " + s.stop + ")" + (s.confidence === null ? "" : ", confidence " + s.confidence.toFixed(2)) +
        (s.score === null ? "" : ", score " + fmt(s.score)));
      (function (s) { r.addEventListener("click", function (e) { if (!e.shiftKey) zoomTo(s.start, s.stop); }); })(s);
      if (s.confidence !== null) el("rect", { x: x0, y: trackH - 7, width: Math.max(0.5, (x1 - x0) * s.confidence), height: 3,
        fill: "#222", "fill-opacity": 0.6, "pointer-events": "none" }, bands);
      if (x1 - x0 > 30) {
        el("text", { x: Math.max(x0, L) + 3, y: 20, "class": "band-label", "pointer-events": "none", style: "fill:#fff" }, bands,
          s.name + (s.confidence === null ? "" : " " + s.confidence.toFixed(2)));
      }
    }
    panels.forEach(drawPanel);
    drawAxis();
    document.getElementById("range").textContent = "samples " + Math.round(view.x0) + " to " + Math.round(view.x1) + " of " + meta.T;
  }
  function drawPanel(p) {
    var g = p.g, top = p.top, ch = p.ch, i, j;
    while (g.firstChild) g.removeChild(g.firstChild);
    var i0 = Math.max(0, bisect(S.x, view.x0) - 1), i1 = Math.min(S.x.length, bisect(S.x, view.x1) + 1);
    var lo = Infinity, hi = -Infinity;
    ch.cols.forEach(function (c) { var m = minmax(S.values[c], i0, i1); lo = Math.min(lo, m[0]); hi = Math.max(hi, m[1]); });
    function sy(v) { return top + panelH - (v - lo) / (hi - lo) * panelH; }
    el("rect", { x: L, y: top, width: W - L - R, height: panelH, fill: "none", stroke: "#ccc" }, g);
    var clip = el("g", { "clip-path": "url(#clip-time)" }, g);
    for (i = 0; i < segs.length; i++) {
      var s = segs[i];
      if (s.stop < view.x0 || s.start > view.x1) continue;
      el("rect", { "class": "band-bg", x: sx(s.start), y: top, width: Math.max(0.5, sx(s.stop) - sx(s.start)), height: panelH,
        fill: colour(s.label), "fill-opacity": s.confidence === null ? 0.18 : 0.08 + 0.22 * s.confidence }, clip);
    }
    ticks(lo, hi, 4).forEach(function (v) {
      el("line", { x1: L, x2: W - R, y1: sy(v), y2: sy(v), "class": "grid" }, g);
      el("text", { x: L - 4, y: sy(v) + 4, "text-anchor": "end" }, g, fmt(v));
    });
    ch.cols.forEach(function (c, k) {
      var vals = S.values[c], pts = [];
      for (j = i0; j < i1; j++) pts.push(sx(S.x[j]).toFixed(1) + "," + sy(vals[j]).toFixed(1));
      el("polyline", { points: pts.join(" "), fill: "none", stroke: lineColours[k % lineColours.length], "stroke-width": 1.2,
        "class": "series", "data-column": S.columns[c] }, clip);
    });
    el("text", { x: 4, y: top - 6, "class": "panel-title" }, g, ch.name);
    var lx = L + 8 + ch.name.length * 7;
    ch.cols.forEach(function (c, k) {
      if (ch.cols.length === 1) return;
      el("text", { x: lx, y: top - 6, style: "fill:" + lineColours[k % lineColours.length] }, g, S.columns[c]);
      lx += 8 + S.columns[c].length * 7;
    });
  }
  function drawAxis() {
    while (axisG.firstChild) axisG.removeChild(axisG.firstChild);
    var y = H - 18;
    el("line", { x1: L, x2: W - R, y1: y, y2: y }, axisG);
    ticks(view.x0, view.x1, 8).forEach(function (v) {
      el("line", { x1: sx(v), x2: sx(v), y1: y, y2: y + 4 }, axisG);
      el("text", { x: sx(v), y: y + 15, "text-anchor": "middle" }, axisG, Math.round(v).toString());
    });
    el("text", { x: W - R, y: y - 4, "text-anchor": "end" }, axisG, "sample");
  }
  function clampView() {
    var span = Math.max(10, Math.min(meta.T, view.x1 - view.x0));
    if (view.x0 < 0) view.x0 = 0;
    view.x1 = view.x0 + span;
    if (view.x1 > meta.T) { view.x1 = meta.T; view.x0 = meta.T - span; }
  }
  function zoomTo(a, b) { view.x0 = a; view.x1 = b; clampView(); drawTimeline(); }
  svg.addEventListener("wheel", function (e) {
    e.preventDefault();
    var rect = svg.getBoundingClientRect(), px = (e.clientX - rect.left) * W / rect.width, at = invx(px);
    var f = e.deltaY < 0 ? 0.8 : 1.25;
    zoomTo(at - (at - view.x0) * f, at + (view.x1 - at) * f);
  }, { passive: false });
  var drag = null, sel = null;
  svg.addEventListener("mousedown", function (e) {
    var rect = svg.getBoundingClientRect(), px = (e.clientX - rect.left) * W / rect.width, py = (e.clientY - rect.top) * H / rect.height;
    drag = { px: px, x0: view.x0, x1: view.x1, range: e.shiftKey && py < trackH + 10 };
    if (drag.range) sel = el("rect", { x: px, y: 0, width: 0, height: H, fill: "#36c", "fill-opacity": 0.15 }, svg);
  });
  window.addEventListener("mousemove", function (e) {
    if (!drag) return;
    var rect = svg.getBoundingClientRect(), px = (e.clientX - rect.left) * W / rect.width;
    if (drag.range) { sel.setAttribute("x", Math.min(px, drag.px)); sel.setAttribute("width", Math.abs(px - drag.px)); return; }
    var dx = (px - drag.px) / (W - L - R) * (drag.x1 - drag.x0);
    view.x0 = drag.x0 - dx; view.x1 = drag.x1 - dx; clampView(); drawTimeline();
  });
  window.addEventListener("mouseup", function (e) {
    if (drag && drag.range && sel) {
      var a = invx(+sel.getAttribute("x")), b = invx(+sel.getAttribute("x") + +sel.getAttribute("width"));
      svg.removeChild(sel); sel = null; if (b - a > 2) zoomTo(a, b);
    }
    drag = null;
  });
  svg.addEventListener("dblclick", function () { zoomTo(0, meta.T); });
  document.getElementById("reset").addEventListener("click", function () { zoomTo(0, meta.T); });

  // ----- trajectory
  var Tr = D.trajectory, tbox = document.getElementById("trajectory");
  var TW = 560, TH = 440, pairSel = document.getElementById("pair");
  var pairs = [];
  if (Tr.columns.length >= 2) {
    for (var a = 0; a < Tr.columns.length; a++) for (var b = a + 1; b < Tr.columns.length; b++) pairs.push([a, b]);
  }
  var bestPair = 0, bestArea = -1;
  pairs.forEach(function (p, i) {
    var o = document.createElement("option"); o.value = i; o.textContent = Tr.columns[p[0]] + " - " + Tr.columns[p[1]];
    pairSel.appendChild(o);
    var a = minmax(Tr.values[p[0]], 0, Tr.x.length), b = minmax(Tr.values[p[1]], 0, Tr.x.length);
    if ((a[1] - a[0]) * (b[1] - b[0]) > bestArea) { bestArea = (a[1] - a[0]) * (b[1] - b[0]); bestPair = i; }
  });
  pairSel.value = String(bestPair);  // the view with the widest spread first
  var tsvg = el("svg", { width: TW, height: TH, id: "trajectory-svg", viewBox: "0 0 " + TW + " " + TH }, tbox);
  var tv = null, tg = el("g", {}, tsvg);
  function fitTrajectory() {
    if (!pairs.length) { tv = null; return; }
    var p = pairs[+pairSel.value || 0];
    var mx = minmax(Tr.values[p[0]], 0, Tr.x.length), my = minmax(Tr.values[p[1]], 0, Tr.x.length);
    var span = Math.max(mx[1] - mx[0], (my[1] - my[0]) * (TW - 60) / (TH - 50));
    var cx = (mx[0] + mx[1]) / 2, cy = (my[0] + my[1]) / 2;
    tv = { p: p, cx: cx, cy: cy, scale: (TW - 60) / span };
  }
  function drawTrajectory() {
    while (tg.firstChild) tg.removeChild(tg.firstChild);
    if (!tv) { el("text", { x: 10, y: 20 }, tg, "one dimension only: no trajectory to draw"); return; }
    var xs = Tr.values[tv.p[0]], ys = Tr.values[tv.p[1]];
    function px(v) { return 40 + (TW - 60) / 2 + (v - tv.cx) * tv.scale; }
    function py(v) { return 10 + (TH - 50) / 2 - (v - tv.cy) * tv.scale; }
    el("rect", { x: 40, y: 10, width: TW - 60, height: TH - 50, fill: "none", stroke: "#ccc" }, tg);
    var lo = (0 - (TW - 60) / 2) / tv.scale + tv.cx, hi = ((TW - 60) / 2) / tv.scale + tv.cx;
    ticks(lo, hi, 5).forEach(function (v) { el("text", { x: px(v), y: TH - 24, "text-anchor": "middle" }, tg, fmt(v)); });
    var ylo = tv.cy - ((TH - 50) / 2) / tv.scale, yhi = tv.cy + ((TH - 50) / 2) / tv.scale;
    ticks(ylo, yhi, 5).forEach(function (v) { el("text", { x: 36, y: py(v) + 4, "text-anchor": "end" }, tg, fmt(v)); });
    el("text", { x: TW - 20, y: TH - 8, "text-anchor": "end" }, tg, Tr.columns[tv.p[0]]);
    el("text", { x: 4, y: 22 }, tg, Tr.columns[tv.p[1]]);
    var inner = el("svg", { x: 40, y: 10, width: TW - 60, height: TH - 50, viewBox: "40 10 " + (TW - 60) + " " + (TH - 50) }, tg);
    // one polyline per run of one label
    var start = 0;
    for (var i = 1; i <= Tr.x.length; i++) {
      if (i === Tr.x.length || Tr.labels[i] !== Tr.labels[start]) {
        var pts = [];
        for (var j = start; j < Math.min(i + 1, Tr.x.length); j++) pts.push(px(xs[j]).toFixed(1) + "," + py(ys[j]).toFixed(1));
        el("polyline", { points: pts.join(" "), fill: "none", stroke: colour(Tr.labels[start]), "stroke-width": 2,
          "class": "trajectory-run", "data-label": Tr.labels[start] }, inner);
        start = i;
      }
    }
    el("circle", { cx: px(xs[0]), cy: py(ys[0]), r: 4, fill: "#000" }, inner);
    el("title", {}, el("circle", { cx: px(xs[xs.length - 1]), cy: py(ys[ys.length - 1]), r: 4, fill: "#fff", stroke: "#000" }, inner), "end");
  }
  pairSel.addEventListener("change", function () { fitTrajectory(); drawTrajectory(); });
  tsvg.addEventListener("wheel", function (e) {
    if (!tv) return; e.preventDefault();
    var rect = tsvg.getBoundingClientRect(), mx = (e.clientX - rect.left) * TW / rect.width, my = (e.clientY - rect.top) * TH / rect.height;
    var f = e.deltaY < 0 ? 1.25 : 0.8;
    var wx = (mx - 40 - (TW - 60) / 2) / tv.scale + tv.cx, wy = tv.cy - (my - 10 - (TH - 50) / 2) / tv.scale;
    tv.scale *= f; tv.cx = wx - (wx - tv.cx) / f; tv.cy = wy - (wy - tv.cy) / f; drawTrajectory();
  }, { passive: false });
  var tdrag = null;
  tsvg.addEventListener("mousedown", function (e) { if (tv) tdrag = { x: e.clientX, y: e.clientY, cx: tv.cx, cy: tv.cy }; });
  window.addEventListener("mousemove", function (e) {
    if (!tdrag) return;
    var rect = tsvg.getBoundingClientRect(), k = TW / rect.width;
    tv.cx = tdrag.cx - (e.clientX - tdrag.x) * k / tv.scale; tv.cy = tdrag.cy + (e.clientY - tdrag.y) * k / tv.scale; drawTrajectory();
  });
  window.addEventListener("mouseup", function () { tdrag = null; });
  tsvg.addEventListener("dblclick", function () { fitTrajectory(); drawTrajectory(); });

  // ----- templates
  var tplBox = document.getElementById("templates");
  if (!D.templates.length) tplBox.textContent = "(no sub-task demonstrations given)";
  D.templates.forEach(function (t) {
    var div = document.createElement("div"); div.className = "tpl"; div.style.borderTopColor = colour(t.label);
    div.setAttribute("data-template", t.name);
    var cap = document.createElement("div"); cap.className = "note";
    cap.textContent = t.name + (t.demo ? " (demonstration " + (t.demo + 1) + ")" : "") + ": " + t.samples + " samples";
    div.appendChild(cap);
    var w = 260, h = 110, s2 = el("svg", { width: w, height: h }, div);
    var n = t.x.length, xmax = Math.max(1, t.samples - 1);
    t.values.forEach(function (vals, k) {
      var m = minmax(vals, 0, n), pts = [];
      for (var j = 0; j < n; j++) pts.push((4 + t.x[j] / xmax * (w - 8)).toFixed(1) + "," + (h - 4 - (vals[j] - m[0]) / (m[1] - m[0]) * (h - 8)).toFixed(1));
      var pl = el("polyline", { points: pts.join(" "), fill: "none", stroke: lineColours[k % lineColours.length], "stroke-width": 1.2 }, s2);
      el("title", {}, pl, t.columns[k] + " (each curve scaled to the panel)");
    });
    tplBox.appendChild(div);
  });

  drawTimeline();
  fitTrajectory();
  drawTrajectory();
  if (!errors.length) {
    document.body.setAttribute("data-status", "ok");
    document.body.setAttribute("data-segments", String(document.querySelectorAll("#segment-track rect.band").length));
  }
})();
"""
