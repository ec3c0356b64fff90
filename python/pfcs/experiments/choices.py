"""Every choice of representative, on every full task: how each method fares when the
user picks the templates and the task was recorded on another day.

The shared data has four full tasks and four demonstrations of each of the five classes,
so there are 4^5 = 1024 choices of one representative per class. This runs a method on all
of them for every full task and reports, per task, the mean and minimum overall accuracy
and the accuracy with all four demonstrations of every class given together (a list per
class).

Ground truth: the authors' for 1730997119, and for the other three the labels derived
from the recorded gripper by :mod:`pfcs.experiments.gripper_labels` (shipped as data,
never looked at by a method).

Honest protocol (issue 16): pfcs's earlier defaults (position + log gripper aperture,
``once``) were chosen on 1730997119, so that task is marked "chosen on" and the figure that
leads is the mean over the other three. The default features (:mod:`pfcs.features`) are
decided from the templates alone.

``python -m pfcs.experiments.choices`` (or ``pfcs reproduce choices``) prints the table.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import evaluate, io, preprocess
from .. import channels as _channels
from ..segment import segment
from . import gripper_labels
from .table_setting import SAVGOL, TASK

#: Methods by name: (channels, preprocessing, metric, mode, features[, further keywords of
#: :func:`pfcs.segment`]). "paper" rows are the
#: paper's metrics and modes as published; "pfcs" rows are this library's method
#: (``features="raw"``: the values as given; ``None``: the default, :mod:`pfcs.features`).
METHODS: Dict[str, Tuple[Any, ...]] = {
    "paper: savgol301 COS gaps": (("position",), "savgol", "cos", "gaps", None),
    "paper: savgol301 COS fill": (("position",), "savgol", "cos", "fill", None),
    "paper: gcv COS gaps": (("position",), "gcv", "cos", "gaps", None),
    "paper: raw SSE gaps": (("position",), "raw", "sse", "gaps", None),
    "paper: raw COS gaps": (("position",), "raw", "cos", "gaps", None),
    "paper: raw CCS gaps": (("position",), "raw", "ccs", "gaps", None),
    "pfcs: default, position + gripper_log": (("position", "gripper_log"), "raw", "warp", None, None),
    "pfcs: default, position": (("position",), "raw", "warp", None, None),
    "pfcs: default with max_advance=2 (the classic step pattern), position + gripper_log": (("position", "gripper_log"), "raw", "warp", None, None, {"max_advance": 2}),
    "pfcs: default at any speed (max_advance=math.inf), position + gripper_log": (("position", "gripper_log"), "raw", "warp", None, None, {"max_advance": math.inf}),
    "pfcs: warp once, position + gripper_log": (("position", "gripper_log"), "raw", "warp", "once", None),
    "pfcs: warp repeat, position + gripper_log": (("position", "gripper_log"), "raw", "warp", "repeat", None),
    "pfcs: warp subset, position + gripper_log": (("position", "gripper_log"), "raw", "warp", "subset", None),
    "pfcs: warp once, raw position": (("position",), "raw", "warp", "once", "raw"),
    "pfcs: warp once, raw position + gripper_log": (("position", "gripper_log"), "raw", "warp", "once", "raw"),
    "pfcs: warp once, raw position + gripper": (("position", "gripper"), "raw", "warp", "once", "raw"),
    "pfcs: warp once, raw position + joints + gripper_log": (("position", "joint_positions", "gripper_log"), "raw", "warp", "once", "raw"),
}
#: The methods `run` uses by default.
DEFAULT_METHODS = (
    "paper: savgol301 COS gaps",
    "paper: raw SSE gaps",
    "pfcs: warp once, raw position + gripper_log",
    "pfcs: default, position + gripper_log",
)
#: The full task the earlier defaults were chosen on.
CHOSEN_ON = TASK


@dataclass
class ChoiceResult:
    """One method on one full task over every choice of representative."""

    method: str
    task: str
    #: Per choice (tuple of sub-task stems, in class order): overall accuracy in [0, 1].
    overall: Dict[Tuple[str, ...], float]
    #: Per choice: per-class accuracy in [0, 1], in class order.
    per_class: Dict[Tuple[str, ...], Tuple[float, ...]]
    #: Overall accuracy with all demonstrations of every class given together.
    all_demos: float
    seconds_per_call: float
    classes: Tuple[str, ...] = field(default=())

    def summary(self) -> Tuple[float, float, float]:
        """(mean, min, max) overall accuracy in percent over the choices."""
        v = 100 * np.array(list(self.overall.values()))
        return float(v.mean()), float(v.min()), float(v.max())

    def class_means(self) -> Tuple[float, ...]:
        return tuple(float(x) for x in 100 * np.mean(list(self.per_class.values()), axis=0))


def _inputs(data: io.TableSetting, task: str, channels: Tuple[str, ...], prep: str):
    """(demo, stem -> template): plain arrays for position, Demonstrations otherwise."""
    if channels == ("position",):
        demo = data.full_tasks[task]
        subs = dict(data.subtasks)
    else:
        demo = data.channels(task, channels)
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
    tasks: Optional[Sequence[str]] = None,
) -> List[ChoiceResult]:
    """Evaluate `methods` (names of :data:`METHODS`) on every choice of representative and
    every full task (or `tasks`). `limit` keeps only every k-th choice (a quick look; the
    reported tables use all)."""
    data = io.load_table_setting(data_dir)
    classes = tuple(data.classes)
    truths = gripper_labels.all_truth(data)
    tasks = sorted(truths) if tasks is None else list(tasks)
    stems = {c: sorted(data.subtasks_of(c)) for c in classes}
    choices = list(itertools.product(*(stems[c] for c in classes)))
    if limit:
        choices = choices[::limit]
    out = []
    for name in methods:
        chans, prep, metric, mode, features, *more = METHODS[name]
        for task in tasks:
            truth = truths[task].labels(classes)
            demo, subs = _inputs(data, task, chans, prep)
            kw = dict(metric=metric, mode=mode) if features is None else dict(metric=metric, mode=mode, features=features)
            kw.update(*more)
            overall, per_class = {}, {}
            t0 = time.perf_counter()
            for ch in choices:
                seg = segment(demo, {c: subs[s] for c, s in zip(classes, ch)}, **kw)
                rep = evaluate.accuracy(seg.labels, truth, classes)
                overall[ch] = rep.overall
                per_class[ch] = tuple(rep.per_class[c] for c in classes)
            per_call = (time.perf_counter() - t0) / len(choices)
            every = segment(demo, {c: [subs[s] for s in stems[c]] for c in classes}, **kw)
            all_demos = evaluate.accuracy(every.labels, truth, classes).overall
            out.append(ChoiceResult(name, task, overall, per_class, all_demos, per_call, classes))
        if progress:
            progress(format_table([r for r in out if r.method == name], header=False))
    return out


def _by_method(results: Sequence[ChoiceResult]) -> Dict[str, List[ChoiceResult]]:
    groups: Dict[str, List[ChoiceResult]] = {}
    for r in results:
        groups.setdefault(r.method, []).append(r)
    return groups


def held_out(rows: Sequence[ChoiceResult]) -> Tuple[float, float]:
    """(all demos, one demo mean) in percent, averaged over the tasks not chosen on."""
    held = [r for r in rows if r.task != CHOSEN_ON] or list(rows)
    return float(np.mean([100 * r.all_demos for r in held])), float(np.mean([r.summary()[0] for r in held]))


def format_table(results: Sequence[ChoiceResult], header: bool = True) -> str:
    """Markdown table, a row per method: per full task "all demos · one demo mean / min"
    (overall accuracy in %), then the mean over the tasks not chosen on, then ms per call."""
    groups = _by_method(results)
    tasks = [r.task for r in next(iter(groups.values()), [])]
    lines = []
    if header:
        cols = " | ".join(t.rsplit("_", 1)[-1] + (" (chosen on)" if t == CHOSEN_ON else "") for t in tasks)
        lines += [
            f"| method | {cols} | held-out mean: all demos / one demo | ms/call |",
            "|---|" + "---|" * len(tasks) + "---|---|",
        ]
    for name, rows in groups.items():
        cells = ["%.1f · %.1f / %.1f" % (100 * r.all_demos, r.summary()[0], r.summary()[1]) for r in rows]
        ha, ho = held_out(rows)
        ms = 1e3 * float(np.mean([r.seconds_per_call for r in rows]))
        lines.append(f"| {name} | " + " | ".join(cells) + f" | **{ha:.1f} / {ho:.1f}** | {ms:.2f} |")
    return "\n".join(lines)


def figure(results: Sequence[ChoiceResult], path) -> str:
    """Histogram of overall accuracy over the choices and tasks, one panel per method."""
    from ..plot import _mpl, _new_figure, save

    _mpl()
    groups = _by_method(results)
    fig = _new_figure(None, (7.0, 1.5 * len(groups) + 0.6))
    bins = np.linspace(0, 100, 51)
    for i, (name, rows) in enumerate(groups.items()):
        ax = fig.add_subplot(len(groups), 1, i + 1)
        held = [r for r in rows if r.task != CHOSEN_ON] or rows
        v = 100 * np.concatenate([list(r.overall.values()) for r in held])
        ax.hist(v, bins=bins, color="#4477aa" if name.startswith("pfcs") else "#cc6677")
        ax.set_title(f"{name}: held-out tasks, mean {v.mean():.1f}%, min {v.min():.1f}%", fontsize=8, loc="left")
        ax.set_yticks([])
        ax.tick_params(labelsize=7)
        if i < len(groups) - 1:
            ax.set_xticklabels([])
    ax.set_xlabel("overall accuracy (%), one demonstration per class, every choice, the tasks not chosen on", fontsize=8)
    fig.tight_layout()
    save(fig, path)
    return str(path)


def to_dict(results: Sequence[ChoiceResult]) -> dict:
    """JSON-ready numbers of every result: method -> task -> figures."""
    out: dict = {}
    for r in results:
        mean, lo, hi = r.summary()
        out.setdefault(r.method, {})[r.task] = {
            "one_demo": {"mean": mean, "min": lo, "max": hi}, "all_demos": 100 * r.all_demos,
            "per_class": dict(zip(r.classes, r.class_means())), "seconds_per_call": r.seconds_per_call,
            "chosen_on": r.task == CHOSEN_ON,
        }
    return out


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

        import sys

        import shlex

        doc = {"command": "python -m pfcs.experiments.choices " + shlex.join(sys.argv[1:] if argv is None else argv),
               "results": to_dict(results)}
        with open(a.json, "w") as f:
            json.dump(doc, f, indent=1)
    if a.figure:
        print("wrote", figure(results, a.figure))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
