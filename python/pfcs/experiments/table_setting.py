"""The paper's Table II: the Fetch table-setting task, every metric, raw and smoothed.

Full task 1730997119 with its published ground truth, the representatives the data README
names, Savitzky-Golay smoothing (window 301, order 2) for the smoothed rows. The paper's
numbers come from the gaps assignment (its Algorithm 1); the authors' public code labels by
argmax (fill), which is reported beside them.

``reproduce(channels=...)`` runs the same method on other channels of the raw recordings
(``h5/``, e.g. ``("position", "gripper_closed")``), resampled onto the position clock by
:func:`pfcs.io.load_channels` and combined by the spread rule of
:func:`pfcs.channels.combine` (the scales come from the five representative templates).
Position only is the paper's experiment and gives its numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence, Tuple, Union

import numpy as np

from .. import channels as _channels
from .. import evaluate, io, preprocess
from ..segment import Segmentation, segment

TASK = "fetch_recorded_demo_1730997119"
METRICS = ("ccs", "sse", "cos")
SMOOTHING = ("raw", "smoothed")
SAVGOL = dict(window=301, order=2)

#: Table II of the paper, in percent: (smoothing, metric) -> plate, napkin, cup, fork, spoon, overall.
PAPER_TABLE_II: Dict[Tuple[str, str], Tuple[float, ...]] = {
    ("raw", "ccs"): (0.00, 89.15, 0.00, 72.20, 0.00, 34.34),
    ("raw", "sse"): (89.51, 26.33, 79.50, 83.81, 0.00, 53.28),
    ("raw", "cos"): (71.82, 100.00, 0.00, 94.82, 95.63, 74.49),
    ("smoothed", "ccs"): (0.00, 87.79, 0.00, 71.01, 0.00, 33.80),
    ("smoothed", "sse"): (89.51, 26.94, 79.57, 83.87, 0.00, 53.43),
    ("smoothed", "cos"): (72.62, 96.25, 95.05, 94.52, 95.33, 91.80),
}


def percentages(report: evaluate.Report) -> Tuple[float, ...]:
    """A report as the paper prints it: per-class then overall, in percent, two decimals."""
    values = [report.per_class[n] for n in report.names] + [report.overall]
    return tuple(round(100 * v, 2) for v in values)


@dataclass(frozen=True)
class TableSettingResult:
    """Accuracy per (smoothing, metric, mode), with the segmentations that produced it."""

    classes: Tuple[str, ...]
    reports: Dict[Tuple[str, str, str], evaluate.Report]
    segmentations: Dict[Tuple[str, str, str], Segmentation]
    demos: Dict[str, np.ndarray]
    templates: Dict[str, Dict[str, np.ndarray]]
    truth: np.ndarray
    #: The channels segmented; ("position",) is the paper's experiment.
    channels: Tuple[str, ...] = ("position",)
    #: Per smoothing, channel -> the spread it was divided by (empty for position only).
    scales: Dict[str, Dict[str, float]] = field(default_factory=dict)
    #: Channel -> its columns in `demos` / `templates` (empty for position only).
    columns: Dict[str, slice] = field(default_factory=dict)

    @property
    def paper_channels(self) -> bool:
        """Whether this is the paper's experiment (position only), to be compared with Table II."""
        return self.channels == ("position",)

    def matches_paper(self) -> bool:
        """Whether the gaps rows equal the paper's Table II to every printed digit."""
        return all(percentages(self.reports[s, m, "gaps"]) == PAPER_TABLE_II[s, m] for s, m in PAPER_TABLE_II)

    def __str__(self) -> str:
        head = ["data", "metric", *self.classes, "overall", "paper overall", "all 6 = paper", "fill overall"]
        rows = []
        for s in SMOOTHING:
            for m in METRICS:
                ours = percentages(self.reports[s, m, "gaps"])
                paper = PAPER_TABLE_II[s, m]
                same = "yes" if ours == paper else "no: " + " ".join(f"{v:.2f}" for v in paper)
                fill = percentages(self.reports[s, m, "fill"])[-1]
                rows.append([s, m.upper(), *(f"{v:.2f}" for v in ours), f"{paper[-1]:.2f}", same, f"{fill:.2f}"])
        widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
        line = lambda r: "  ".join(str(c).rjust(w) if i > 1 else str(c).ljust(w) for i, (c, w) in enumerate(zip(r, widths)))
        verdict = "matches the paper's Table II to every digit" if self.matches_paper() else "DIFFERS from the paper's Table II"
        title = f"Table II, table setting (full task {TASK[-10:]}), gaps assignment (Algorithm 1), accuracy %:"
        if not self.paper_channels:
            verdict = "the paper's numbers (position only) are shown for comparison"
            scales = ", ".join(f"{c} /{v:.4g}" for c, v in self.scales.get("raw", {}).items())
            title = (
                f"Table setting (full task {TASK[-10:]}), channels {', '.join(self.channels)} combined by the spread "
                f"rule (raw scales: {scales}), gaps assignment (Algorithm 1), accuracy %:"
            )
        return "\n".join(
            [
                title,
                line(head),
                *(line(r) for r in rows),
                f"-> {verdict}.",
                "   'fill overall' is the argmax labelling of the authors' public code, for comparison.",
            ]
        )

    def to_dict(self) -> dict:
        return {
            f"{s}/{m}/{mode}": {"percent": percentages(r), **r.to_dict()}
            for (s, m, mode), r in self.reports.items()
        }


def _channel_names(channels: Union[None, str, Sequence[str]]) -> Tuple[str, ...]:
    return ("position",) if channels is None else tuple(io._channel_list(channels))


def _smooth(demo: "_channels.Demonstration") -> "_channels.Demonstration":
    return _channels.Demonstration({c: preprocess.savgol(a, **SAVGOL) for c, a in demo.items()}, demo.time)


def reproduce(
    data_dir: Optional[str] = None, channels: Union[None, str, Sequence[str]] = None
) -> TableSettingResult:
    """Run CCS, SSE and COS, raw and smoothed, gaps and fill, on the labelled full task.

    `channels` (default: position only, the paper's experiment and its numbers): the
    channels of the raw recordings to segment, e.g. ``("position", "gripper_closed")``
    (see :func:`pfcs.io.load_channels`); each is smoothed like the positions, then the
    demonstration and the templates are combined by :func:`pfcs.channels.combine`.
    """
    names = _channel_names(channels)
    data = io.load_table_setting(data_dir)
    truth_info = data.ground_truth[TASK]
    truth = truth_info.labels(data.classes)
    scales: Dict[str, Dict[str, float]] = {}
    columns: Dict[str, slice] = {}
    if names == ("position",):
        raw_templates = {c: data.subtasks[data.representatives[c]] for c in data.classes}
        demos = {"raw": data.full_tasks[TASK]}
        templates = {"raw": raw_templates}
        demos["smoothed"] = preprocess.savgol(demos["raw"], **SAVGOL)
        templates["smoothed"] = {c: preprocess.savgol(y, **SAVGOL) for c, y in raw_templates.items()}
    else:
        inputs = {"raw": (data.channels(TASK, names), {c: data.channels(data.representatives[c], names) for c in data.classes})}
        inputs["smoothed"] = (_smooth(inputs["raw"][0]), {c: _smooth(y) for c, y in inputs["raw"][1].items()})
        demos, templates = {}, {}
        for s, (demo, subs) in inputs.items():
            demos[s], templates[s], scales[s] = _channels.combine(demo, subs)
        columns = _channels.column_slices(inputs["raw"][0])
    reports, segmentations = {}, {}
    for s in SMOOTHING:
        for m in METRICS:
            for mode in ("gaps", "fill"):
                seg = segment(demos[s], templates[s], metric=m, mode=mode)
                segmentations[s, m, mode] = seg
                reports[s, m, mode] = evaluate.accuracy(seg.labels, truth, data.classes)
    return TableSettingResult(tuple(data.classes), reports, segmentations, demos, templates, truth, names, scales, columns)


def figures(result: TableSettingResult, out_dir) -> list:
    """The paper's Fig. 4 and Fig. 5 for this run, as PNG and PDF files in `out_dir`.

    - ``timeline.*``: x, y, z over time with the smoothed-COS segments and the ground truth;
    - ``cos-raw.*``, ``cos-smoothed.*``: the COS segmentation of the full task, the
      representative sub-tasks drawn above it (Fig. 5);
    - ``curves.*``: the smoothed-COS similarity curves and Q.
    """
    from pathlib import Path

    from .. import plot

    out = Path(out_dir)
    truth_starts = io.TABLE_SETTING_GROUND_TRUTH[TASK].starts
    made = []
    best = result.segmentations["smoothed", "cos", "gaps"]
    demos, templates = result.demos, result.templates
    if "position" in result.columns:  # several channels: draw the positions, in metres
        cols = result.columns["position"]
        back = lambda X, s: X[:, cols] * result.scales[s]["position"]  # noqa: E731
        demos = {s: back(X, s) for s, X in demos.items()}
        templates = {s: {c: back(y, s) for c, y in ys.items()} for s, ys in templates.items()}
    figs = {
        "timeline": plot.timeline(demos["smoothed"], best, truth_labels=result.truth, names=result.classes,
                                  title="Smoothed COS (gaps) against the ground truth"),
        "curves": plot.curves(best, title="Smoothed COS: similarity curves and Q"),
    }
    for s in SMOOTHING:
        figs[f"cos-{s}"] = plot.trajectory(
            demos[s], result.segmentations[s, "cos", "gaps"], subtasks=templates[s],
            truth=list(truth_starts), title=f"COS segmentation, {s} data (gaps)",
        )
    for name, fig in figs.items():
        for suffix in (".png", ".pdf"):
            made.append(plot.save(fig, out / f"{name}{suffix}"))
    return made
