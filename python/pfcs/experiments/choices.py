"""Every choice of representative: how each method fares when the user picks the templates.

The paper reports one choice of one demonstration per class. The shared data has four
demonstrations of each of the five classes, so there are 4^5 = 1024 choices; this runs a
method on all of them (full task 1730997119, its published ground truth) and reports the
mean, minimum and maximum overall accuracy and the mean per class, not the best case.

Honest protocol (issue 6): the 1024 choices are split into a **tuning** part (napkin and
fork representatives among the first two demonstrations of their class: 256 choices) and
the **held-out** rest (768). Defaults were chosen by looking at the tuning part only; both
parts are reported. ``all-demos`` is one more run with all four demonstrations of every
class given together (a list per class), which pfcs's methods accept.

``python -m pfcs.experiments.choices`` (or ``pfcs reproduce choices``) prints the table.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .. import evaluate, io, preprocess
from .. import channels as _channels
from ..segment import segment
from .table_setting import SAVGOL, TASK

#: Methods by name: (channels, preprocessing, metric, mode). "paper" rows are the paper's
#: metrics and modes as published; "pfcs" rows are this library's method.
METHODS: Dict[str, Tuple[Tuple[str, ...], str, str, str]] = {
    "paper: savgol301 COS gaps": (("position",), "savgol", "cos", "gaps"),
    "paper: savgol301 COS fill": (("position",), "savgol", "cos", "fill"),
    "paper: gcv COS gaps": (("position",), "gcv", "cos", "gaps"),
    "paper: raw SSE gaps": (("position",), "raw", "sse", "gaps"),
    "paper: raw COS gaps": (("position",), "raw", "cos", "gaps"),
    "paper: raw CCS gaps": (("position",), "raw", "ccs", "gaps"),
    "pfcs: warp once, position": (("position",), "raw", "warp", "once"),
    "pfcs: warp repeat, position": (("position",), "raw", "warp", "repeat"),
    "pfcs: warp once, position + gripper": (("position", "gripper"), "raw", "warp", "once"),
    "pfcs: warp once, position + gripper_closed": (("position", "gripper_closed"), "raw", "warp", "once"),
    "pfcs: warp once, position + gripper_log": (("position", "gripper_log"), "raw", "warp", "once"),
    "pfcs: warp repeat, position + gripper_log": (("position", "gripper_log"), "raw", "warp", "repeat"),
    "pfcs: warp once, position + joints": (("position", "joint_positions"), "raw", "warp", "once"),
    "pfcs: warp once, position + joints + gripper_log": (("position", "joint_positions", "gripper_log"), "raw", "warp", "once"),
    "pfcs: warp once, gripper_log": (("gripper_log",), "raw", "warp", "once"),
}
#: The methods `run` uses by default (the full list takes a few minutes).
DEFAULT_METHODS = (
    "paper: savgol301 COS gaps",
    "paper: raw SSE gaps",
    "pfcs: warp once, position",
    "pfcs: warp repeat, position",
    "pfcs: warp once, position + gripper_log",
)


@dataclass
class ChoiceResult:
    """One method over every choice of representative."""

    method: str
    #: Per choice (tuple of sub-task stems, in class order): overall accuracy in [0, 1].
    overall: Dict[Tuple[str, ...], float]
    #: Per choice: per-class accuracy in [0, 1], in class order.
    per_class: Dict[Tuple[str, ...], Tuple[float, ...]]
    #: Overall accuracy with all demonstrations of every class given together.
    all_demos: float
    tune: frozenset
    seconds_per_call: float
    classes: Tuple[str, ...] = field(default=())

    def summary(self, part: str = "all") -> Tuple[float, float, float]:
        """(mean, min, max) overall accuracy in percent over `part`: all, tune or held."""
        keys = [k for k in self.overall if part == "all" or (k in self.tune) == (part == "tune")]
        v = 100 * np.array([self.overall[k] for k in keys])
        return float(v.mean()), float(v.min()), float(v.max())

    def class_means(self) -> Tuple[float, ...]:
        return tuple(float(x) for x in 100 * np.mean(list(self.per_class.values()), axis=0))


def _inputs(data: io.TableSetting, channels: Tuple[str, ...], prep: str):
    """(demo, stem -> template): plain arrays for position, Demonstrations otherwise."""
    if channels == ("position",):
        demo = data.full_tasks[TASK]
        subs = dict(data.subtasks)
    else:
        demo = data.channels(TASK, channels)
        subs = {s: data.channels(s, channels) for s in data.subtasks}
    if prep in ("savgol", "gcv"):
        smooth = (lambda a: preprocess.savgol(a, **SAVGOL)) if prep == "savgol" else preprocess.gcv
        if isinstance(demo, np.ndarray):
            demo, subs = smooth(demo), {s: smooth(y) for s, y in subs.items()}
        else:
            demo = _channels.Demonstration({c: smooth(a) for c, a in demo.items()})
            subs = {s: _channels.Demonstration({c: smooth(a) for c, a in y.items()}) for s, y in subs.items()}
    return demo, subs


def run(
    methods: Sequence[str] = DEFAULT_METHODS,
    data_dir: Optional[str] = None,
    limit: Optional[int] = None,
    progress: Optional[Callable[[str], None]] = None,
) -> List[ChoiceResult]:
    """Evaluate `methods` (names of :data:`METHODS`) on every choice of representative.

    `limit` keeps only every k-th choice (for a quick look; the reported tables use all).
    """
    data = io.load_table_setting(data_dir)
    classes = tuple(data.classes)
    truth = data.ground_truth[TASK].labels(classes)
    stems = {c: sorted(data.subtasks_of(c)) for c in classes}
    choices = list(itertools.product(*(stems[c] for c in classes)))
    tune = frozenset(
        ch for ch in choices
        if ch[classes.index("napkin")] in stems["napkin"][:2] and ch[classes.index("fork")] in stems["fork"][:2]
    )
    if limit:
        choices = choices[::limit]
    out = []
    for name in methods:
        chans, prep, metric, mode = METHODS[name]
        demo, subs = _inputs(data, chans, prep)
        overall, per_class = {}, {}
        t0 = time.perf_counter()
        for ch in choices:
            seg = segment(demo, {c: subs[s] for c, s in zip(classes, ch)}, metric=metric, mode=mode)
            rep = evaluate.accuracy(seg.labels, truth, classes)
            overall[ch] = rep.overall
            per_class[ch] = tuple(rep.per_class[c] for c in classes)
        per_call = (time.perf_counter() - t0) / len(choices)
        every = segment(demo, {c: [subs[s] for s in stems[c]] for c in classes}, metric=metric, mode=mode)
        all_demos = evaluate.accuracy(every.labels, truth, classes).overall
        out.append(ChoiceResult(name, overall, per_class, all_demos, tune, per_call, classes))
        if progress:
            progress(format_table(out[-1:], header=False))
    return out


def format_table(results: Sequence[ChoiceResult], header: bool = True) -> str:
    """Markdown table: mean / min / max overall accuracy (%) over all, tune and held-out
    choices, all demonstrations together, per-class means, time per call."""
    lines = []
    if header:
        cls = " / ".join(results[0].classes) if results else ""
        lines += [
            f"| method | all: mean / min / max | tune (256) | held-out (768) | all demos | per class ({cls}) | ms/call |",
            "|---|---|---|---|---|---|---|",
        ]
    for r in results:
        cells = []
        for part in ("all", "tune", "held"):
            keys = [k for k in r.overall if part == "all" or (k in r.tune) == (part == "tune")]
            cells.append("%.1f / %.1f / %.1f" % r.summary(part) if keys else "-")
        pc = " ".join("%.1f" % v for v in r.class_means())
        lines.append(f"| {r.method} | {cells[0]} | {cells[1]} | {cells[2]} | {100 * r.all_demos:.1f} | {pc} | {1e3 * r.seconds_per_call:.2f} |")
    return "\n".join(lines)


def figure(results: Sequence[ChoiceResult], path) -> str:
    """Histogram of overall accuracy over the choices, one panel per method."""
    from ..plot import _mpl, _new_figure, save

    _mpl()
    fig = _new_figure(None, (7.0, 1.5 * len(results) + 0.6))
    bins = np.linspace(0, 100, 51)
    for i, r in enumerate(results):
        ax = fig.add_subplot(len(results), 1, i + 1)
        v = 100 * np.array(list(r.overall.values()))
        ax.hist(v, bins=bins, color="#4477aa" if r.method.startswith("pfcs") else "#cc6677")
        mean, lo, hi = r.summary("all")
        ax.set_title(f"{r.method}: mean {mean:.1f}%, min {lo:.1f}%, max {hi:.1f}%", fontsize=8, loc="left")
        ax.set_yticks([])
        ax.tick_params(labelsize=7)
        if i < len(results) - 1:
            ax.set_xticklabels([])
    ax.set_xlabel(f"overall accuracy (%) over the {len(results[0].overall)} choices of representative", fontsize=8)
    fig.tight_layout()
    save(fig, path)
    return str(path)


def to_dict(results: Sequence[ChoiceResult]) -> dict:
    """JSON-ready numbers of every result."""
    return {
        r.method: {
            "all": r.summary("all"), "tune": r.summary("tune"), "held": r.summary("held"),
            "all_demos": r.all_demos, "per_class": dict(zip(r.classes, r.class_means())),
            "seconds_per_call": r.seconds_per_call,
        }
        for r in results
    }


def main(argv: Optional[Sequence[str]] = None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="python -m pfcs.experiments.choices", description=__doc__.splitlines()[0])
    p.add_argument("--methods", default=";".join(DEFAULT_METHODS), help="names separated by semicolons, or 'all'")
    p.add_argument("--data", default=None, help="table-setting data directory (default: found upward)")
    p.add_argument("--limit", type=int, default=None, help="every k-th choice only (quick look)")
    p.add_argument("--json", default=None, help="write the numbers as JSON")
    p.add_argument("--figure", default=None, help="write a histogram figure (.png or .pdf)")
    a = p.parse_args(argv)
    names = list(METHODS) if a.methods == "all" else [m.strip() for m in a.methods.split(";")]
    unknown = [m for m in names if m not in METHODS]
    if unknown:
        p.error(f"unknown method(s) {unknown}; known: {list(METHODS)}")
    results = run(names, a.data, a.limit, progress=lambda line: print(line, flush=True))
    print()
    print(format_table(results))
    if a.json:
        import json

        with open(a.json, "w") as f:
            json.dump(to_dict(results), f, indent=1)
    if a.figure:
        print("wrote", figure(results, a.figure))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
