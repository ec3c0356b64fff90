"""The `pfcs` command line: segment recordings, reproduce the paper, run the demo."""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path
from typing import List, Optional, Sequence

import numpy as np

from .features import FEATURES
from .segment import ALL_METRICS, METHODS, MODES, WARP_MODES, Segmentation, segment


def _subtask_arg(text: str) -> tuple[str, str]:
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"expected NAME=FILE, got {text!r} (e.g. --subtask cup=cup.txt)")
    return name, path


def _columns_arg(text: str) -> list:
    return [int(c) if c.lstrip("-").isdigit() else c for c in text.split(",") if c]


def _segments_table(seg: Segmentation) -> str:
    warp = seg.metric == "warp"
    rows = [("label", "name", "start", "stop", "samples", "score") + (("confidence",) if warp else ())]
    for s, c in zip(seg.segments, seg.confidence or [float("nan")] * len(seg.segments)):
        score = "" if s.label < 0 else f"{s.score:.6g}"
        row = (str(s.label), s.name or "-", str(s.start), str(s.stop), str(s.stop - s.start), score)
        rows.append(row + ((f"{c:.2f}",) if warp else ()))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.rjust(w) if i != 1 else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))) for r in rows)


def _gap_note(seg: Segmentation) -> Optional[str]:
    """What to say where the chain may not be the optimum (``seg.gap`` above 0)."""
    if not seg.gap > 0:  # 0, or nan for the paper's metrics
        return None
    return (f"the chain's cost may be up to {100 * seg.gap:.2g}% above the optimum (the search above 12 "
            "sub-tasks did not certify it); --order A,B,... solves the chain in that order exactly")


def _write_result(seg: Segmentation, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".json":
        out = seg.to_dict()
        out["labels"] = seg.labels.tolist()
        path.write_text(json.dumps(out, indent=1))
    elif path.suffix.lower() == ".csv":
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["label", "name", "start", "stop", "score"])
            for s in seg.segments:
                w.writerow([s.label, s.name or "", s.start, s.stop, "" if s.label < 0 else repr(s.score)])
    else:
        raise SystemExit(f"pfcs: --out {path}: use a .json or .csv file name")


def _recording_options(args: argparse.Namespace, paths: Sequence[str]):
    """The --topic/--frame/--field/--joints keyword arguments, for the files that are recordings."""
    from .io import _is_bag_path

    given = {k: getattr(args, k, None) for k in ("topic", "frame", "field", "joints")}
    given = {k: v for k, v in given.items() if v is not None}
    if given and not any(_is_bag_path(p) for p in paths):
        flags = ", ".join("--" + k for k in given)
        raise ValueError(f"{flags} only apply to robot recordings (.bag, .mcap, a ROS 2 bag directory)")

    def options(path: str) -> dict:
        return dict(given) if _is_bag_path(path) else {}

    return options


def _add_recording_options(s: argparse.ArgumentParser) -> None:
    g = s.add_argument_group("robot recordings (.bag, .mcap, ROS 2 bag directory; needs pfcs[ros])")
    g.add_argument("--topic", metavar="TOPIC", help="the topic to read, e.g. /tf, /joint_states (optional if one topic has a supported type)")
    g.add_argument("--frame", metavar="FRAME", help="/tf topics: the child frame, e.g. gripper_link")
    g.add_argument("--field", metavar="FIELD", help="position (default), orientation, pose, velocity, effort, linear, angular, twist, or an attribute path")
    g.add_argument("--joints", type=lambda t: [j for j in t.split(",") if j], metavar="J1,J2", help="JointState topics: the joints to read, in this order")


def _max_advance_arg(text: str):
    if text.strip().lower() in ("inf", "infinity"):
        return math.inf
    if not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer or inf, got {text!r} (e.g. --max-advance 2)")
    return int(text)


def _names(text: str, what: str, example: str) -> List[str]:
    """Comma-separated names, at least one."""
    names = [c.strip() for c in text.split(",") if c.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"expected {what} names separated by commas, got {text!r} (e.g. {example})")
    return names


def _order_arg(text: str) -> List[str]:
    return _names(text, "sub-task", "--order plate,cup")


def _channels_arg(text: str) -> List[str]:
    return _names(text, "channel", "--channels position,gripper")


#: What `pfcs demo` scores: pfcs's default method first, then the paper's metrics.
DEMO_METRICS = ("warp", "ccs", "sse", "cos")

#: What `pfcs segment` uses for Fetch .h5 inputs without --channels (metric warp).
RECOMMENDED_CHANNELS = ("position", "gripper_log")


def _has_gripper(path: str) -> bool:
    """Whether an .h5 file has the gripper data set (else position only is the default)."""
    try:
        import h5py

        with h5py.File(path, "r") as h:
            return "gripper_info/gripper_position" in h
    except (ImportError, OSError):
        return False


def _channel_inputs(args: argparse.Namespace, paths: Sequence[str]):
    """--channels: a loader of multi-channel .h5 inputs and a combiner, or None for plain
    arrays. Without the option, Fetch .h5 inputs segmented by warp use the recommended
    channels, position + gripper_log (recorded by such a robot anyway; docs/beyond.md)."""
    from . import io

    channels = getattr(args, "channels", None)
    if channels is None:
        all_h5 = all(Path(p).suffix.lower() in io._HDF5_SUFFIXES for p in paths)
        metric = getattr(args, "metric", None)
        warp = metric == "warp" or (metric is None and getattr(args, "mode", None) not in MODES)
        if not (all_h5 and warp and getattr(args, "columns", None) is None
                and all(_has_gripper(p) for p in paths)):
            return None
        channels = RECOMMENDED_CHANNELS
        print(f"channels {','.join(channels)} (the default for Fetch .h5 recordings; choose others with --channels)")
    from .channels import Demonstration, column_slices, combine

    io._channel_list(channels)  # unknown names fail before any file is read
    other = [p for p in paths if Path(p).suffix.lower() not in io._HDF5_SUFFIXES]
    if other:
        raise ValueError(
            f"--channels only applies to Fetch recorder .h5 files, but {', '.join(other)} "
            f"{'is' if len(other) == 1 else 'are'} not; give every input as .h5 or drop --channels"
        )
    if getattr(args, "columns", None) is not None:
        raise ValueError("--channels and --columns cannot be combined; choose the data by --channels")

    def load(path: str, smooth) -> Demonstration:
        d = io.load_channels(path, channels)
        if smooth.kind == "none":
            return d
        return Demonstration({c: smooth(a) for c, a in d.items()}, d.time)

    def join(demo: Demonstration, subtasks: dict):
        X, subs, scales = combine(demo, subtasks)
        print("channels " + ", ".join(f"{c} (divided by {v:.6g})" for c, v in scales.items()) + ", combined by their spread in the sub-tasks")
        cols = column_slices(demo).get("position")
        if cols is None:
            return X, subs, lambda A: A
        return X, subs, lambda A: A[:, cols] * scales["position"]  # plots show the positions, in metres

    return load, join


def _load_inputs(args: argparse.Namespace):
    """The inputs of `pfcs segment` (also `pfcs bench` on files): (demo, subtasks) as
    segment() takes them (channels stay channels), the arrays plotted, and what --plot
    draws of an array."""
    from . import io
    from .preprocess import parse_smoothing

    smooth = parse_smoothing(args.smooth)

    recording = _recording_options(args, [args.demo] + [f for _, f in args.subtask])
    multi = _channel_inputs(args, [args.demo] + [f for _, f in args.subtask])
    view = lambda A: A  # noqa: E731 - what --plot draws of a segmented array

    def load(path: str):
        if multi is not None:
            return multi[0](path, smooth)
        data = io.load(path, columns=args.columns, **recording(path))
        bad = np.argwhere(~np.isfinite(data))
        if bad.size:
            row, col = bad[0]
            raise ValueError(
                f"{path}: {len(bad)} non-finite value(s) (NaN or inf), the first {data[row, col]} at row {row}, "
                f"column {col}; remove or interpolate them first"
            )
        return data if smooth.kind == "none" else smooth(data)

    demo = load(args.demo)
    # A NAME given more than once: several demonstrations of that sub-task, all used.
    subtasks: dict = {}
    for name, path in args.subtask:
        subtasks.setdefault(name, []).append(load(path))
    subtasks = {n: v[0] if len(v) == 1 else v for n, v in subtasks.items()}
    given = (demo, subtasks)  # channels stay channels: segment() decides per channel what it compares
    if multi is not None:
        demo, subtasks, view = multi[1](demo, subtasks)
    return given, (demo, subtasks), view, smooth


def cmd_segment(args: argparse.Namespace) -> int:
    given, (demo, subtasks), view, smooth = _load_inputs(args)
    # the warp's options only where given: the paper's metrics refuse them by name
    warp_options = {k: getattr(args, k, None) for k in ("features", "order", "max_advance")}
    seg = segment(*given, metric=args.metric, mode=args.mode, method=args.method,
                  **{k: v for k, v in warp_options.items() if v is not None})
    print(f"{args.demo}: {len(demo)} samples x {demo.shape[1]} dims, metric {seg.metric}, mode {seg.mode}, smoothing {smooth.spec}")
    print(_segments_table(seg))
    if seg.unused:
        print(f"not performed (no samples): {', '.join(seg.unused)}")
    note = _gap_note(seg)
    if note:
        print(note)
    if args.out:
        _write_result(seg, Path(args.out))
        print(f"wrote {args.out}")
    if args.plot:
        from . import plot

        first = {n: y[0] if isinstance(y, list) else y for n, y in subtasks.items()}
        plot.save(plot.trajectory(view(demo), seg, subtasks={n: view(y) for n, y in first.items()}, title=Path(args.demo).name), args.plot)
        print(f"wrote {args.plot}")
    if getattr(args, "report", None):
        from .report import write_report

        print(f"wrote {write_report(args.report, given[0], seg, given[1], title=Path(args.demo).name)}")
    return 0


def cmd_batch(args: argparse.Namespace) -> int:
    from .batch import expand_demos, segment_many
    from .preprocess import parse_smoothing

    smooth = parse_smoothing(args.smooth)
    names = [name for name, _ in args.subtask]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(
            f"duplicate sub-task name(s) {', '.join(map(repr, twice))}; give each --subtask a distinct NAME"
        )
    paths = expand_demos(args.demos)
    sub_files = {str(Path(f).resolve()) for _, f in args.subtask}
    paths = [p for p in paths if str(Path(p).resolve()) not in sub_files]  # a sub-task is not a demo
    if not paths:
        raise ValueError(f"no demonstrations in {' '.join(args.demos)} (besides the sub-task files)")
    _recording_options(args, paths + [f for _, f in args.subtask])  # checks --topic & co. apply
    options = {k: getattr(args, k) for k in ("topic", "frame", "field", "joints") if getattr(args, k) is not None}
    if args.columns is not None:
        options["columns"] = args.columns
    from . import io
    from .batch import _options_for

    multi = _channel_inputs(args, paths + [f for _, f in args.subtask])  # --channels, as for pfcs segment
    subtasks = {}
    for name, f in args.subtask:
        if multi is not None:
            subtasks[name] = multi[0](f, smooth)
            continue
        data = io.load(f, **_options_for(f, options))
        subtasks[name] = data if smooth.kind == "none" else smooth(data)
    result = segment_many(
        paths, subtasks, metric=args.metric, mode=args.mode, method=args.method,
        progress=not args.no_progress, client=args.scheduler, load_options=options,
        preprocess=None if smooth.kind == "none" else smooth,
        on_error="record" if args.keep_going else "raise",
        channels=None if multi is None else (args.channels or RECOMMENDED_CHANNELS),
        order=args.order, max_advance=args.max_advance, features=args.features,
    )
    print(result)
    for name, err in result.errors.items():
        print(f"pfcs: {name}: {err}", file=sys.stderr)
    if args.out:
        result.write(args.out)
        print(f"wrote {args.out}")
    if args.summary:
        result.write(args.summary, table="summary")
        print(f"wrote {args.summary}")
    return 1 if result.errors else 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .experiments import table_setting

    if args.experiment == "choices":
        from .experiments import choices

        results = choices.run(choices.DEFAULT_METHODS, args.data, progress=lambda line: print(line, flush=True))
        print()
        print(choices.format_table(results))
        if args.json:
            Path(args.json).write_text(json.dumps(choices.to_dict(results), indent=1))
            print(f"wrote {args.json}")
        if args.figures:
            Path(args.figures).mkdir(parents=True, exist_ok=True)
            print("wrote", choices.figure(results, Path(args.figures) / "choices.png"))
        return 0
    channels = getattr(args, "channels", None)
    result = table_setting.reproduce(args.data, channels=channels)
    print(result)
    if args.json:
        Path(args.json).write_text(json.dumps(result.to_dict(), indent=1))
        print(f"wrote {args.json}")
    if args.figures:
        for path in table_setting.figures(result, args.figures):
            print(f"wrote {path}")
    return 0 if result.matches_paper() or not result.paper_channels else 1


def cmd_demo(args: argparse.Namespace) -> int:
    from .experiments import handwriting

    if getattr(args, "speed", False):  # each shape at its own speed: COS vs warp (no figure)
        print(handwriting.speed_run(n_words=args.words, seed=args.seed, connect=args.connect))
        return 0
    # pfcs's default (warp) first, beside the paper's three metrics, each scored on the same words
    result = handwriting.run(n_words=args.words, seed=args.seed, metrics=DEMO_METRICS)
    print(result)
    if args.figure:
        path = handwriting.figure(result, args.figure)
        print(f"wrote {path}")
    return 0


def _floats_list(text: str) -> List[int]:
    try:
        out = [int(float(x)) for x in text.split(",") if x.strip()]
    except ValueError:
        out = []
    if not out or min(out) < 1:
        raise argparse.ArgumentTypeError(f"expected sizes separated by commas, e.g. 1e4,1e5,1e6, got {text!r}")
    return out


def _methods_list(text: str) -> List[str]:
    from .bench import parse_method

    names = [m.strip() for m in text.split(",") if m.strip()]
    try:
        for m in names:
            parse_method(m)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if not names:
        raise argparse.ArgumentTypeError("give at least one method, e.g. warp,cos-gaps")
    return names


def cmd_bench(args: argparse.Namespace) -> int:
    """``pfcs bench``: run, print the table, write --out."""
    import shlex

    from .bench import FULL, QUICK, run

    command = "pfcs bench " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if sys.argv[1:2] == ["bench"] else "pfcs bench"
    preset = QUICK if args.quick else FULL
    repeats = args.repeats if args.repeats is not None else preset["repeats"]
    threads = None if args.threads == 0 else args.threads
    inputs, name = None, ""
    if args.demo is not None:
        if not args.subtask:
            raise ValueError("pfcs bench DEMO needs the sub-tasks too: -s NAME=FILE (once per sub-task)")
        if args.T is not None:
            raise ValueError("--T applies to generated data; with DEMO the file's length is timed")
        args.metric, args.mode = None, None  # the inputs of the default method (channels for Fetch .h5)
        given, _, _, _ = _load_inputs(args)
        inputs, name = given, args.demo
    elif args.subtask:
        raise ValueError("-s applies with a DEMO file; without one pfcs bench times generated data")
    print(f"pfcs bench: {', '.join(args.methods)}; {threads or 'all'} thread(s) per call, {repeats} repeats, "
          "each case in its own process", flush=True)
    result = run(args.methods, T=args.T or preset["T"], d=args.d, M=args.M, t=args.t, seed=args.seed, repeats=repeats,
                 threads=threads, inputs=inputs, demo_name=name, memory=not args.no_memory,
                 max_seconds=args.max_seconds, command=command, progress=lambda line: print(line, flush=True))
    print()
    print(result)
    slopes = {m: s for m, s in result.slopes().items() if not math.isnan(s)}
    if slopes:
        print("\nlog-log slope of time against T: " + ", ".join(f"{m} {s:.2f}" for m, s in slopes.items()))
    if args.out:
        for p in result.write(args.out):
            print(f"wrote {p}")
    return 0 if result.records else 1


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pfcs",
        description="Parameter-free segmentation of demonstrations by similarity correlation.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser("segment", help="segment a recording into sub-tasks", description=(
        "Segment DEMO by the given sub-task demonstrations and print the segments. "
        "Files: .txt (whitespace), .csv, .npy, .npz, .h5 (Fetch recorder), and robot recordings: "
        ".bag (ROS 1), .mcap, a ROS 2 bag directory (with --topic/--frame)."))
    s.add_argument("demo", help="the full-task demonstration file")
    s.add_argument("--subtask", "-s", action="append", type=_subtask_arg, required=True, metavar="NAME=FILE",
                   help="a sub-task demonstration (repeat for each sub-task; a NAME given again adds another "
                        "demonstration of that sub-task)")
    s.add_argument("--metric", choices=ALL_METRICS, default=None,
                   help="warp: one-stage time warping of whole sub-tasks (default, pfcs's method); "
                        "cos, sse, ccs: the paper's sliding-window metrics")
    s.add_argument("--mode", choices=MODES + WARP_MODES, default=None,
                   help="warp: subset (default; each sub-task at most once, unused ones take no samples), once (each exactly once) "
                        "or repeat; the paper's metrics: "
                        "fill (default; label every sample) or gaps (each sub-task at most once)")
    s.add_argument("--method", choices=METHODS, default="auto", help="how curves are computed; same numbers to rounding (default: auto)")
    s.add_argument("--features", choices=FEATURES, default=None,
                   help="metric warp: auto (default; per channel from the templates: a gripper keeps its level, "
                        "a position is compared by its changes, so where a sub-task was recorded does not matter) "
                        "or raw (the values as given)")
    s.add_argument("--order", type=_order_arg, default=None, metavar="A,B,...",
                   help="metric warp, modes subset and once: the sub-tasks in the order they are performed, if known "
                        "(exact and linear in the sub-tasks; default: the order is found)")
    s.add_argument("--max-advance", dest="max_advance", type=_max_advance_arg, default=None, metavar="N",
                   help="metric warp: the most template frames one block may advance, a positive integer or inf "
                        "(default: where the chain is solved exactly each template at its own pace, at most twice "
                        "as fast where it moves and faster where it idles; 2 above 12 sub-tasks with the order "
                        "unknown; 2 is the classic step pattern, inf any speed)")
    s.add_argument("--smooth", default="none", metavar="SPEC", help="preprocessing: none, savgol:WINDOW:ORDER, spline[:NUM[:S]] (default: none)")
    s.add_argument("--columns", type=_columns_arg, default=None, metavar="COLS", help="columns to use, e.g. 0,1,2 or x,y,z (default: all)")
    s.add_argument("--out", metavar="FILE", help="write the result to .json (segments and labels) or .csv (segments)")
    s.add_argument("--plot", metavar="FILE", help="write a trajectory figure (.png or .pdf)")
    s.add_argument("--report", metavar="FILE", help="write an interactive HTML report (one self-contained file: channels, "
                   "segments and their confidence, the trajectory, the sub-tasks; zoomable)")
    s.add_argument("--channels", type=_channels_arg, default=None, metavar="C1,C2",
                   help="Fetch .h5 inputs: channels to segment together, e.g. position,gripper (resampled onto the "
                        "position clock, each divided by its spread in the sub-tasks); see pfcs.io.load_channels")
    _add_recording_options(s)
    s.set_defaults(func=cmd_segment)

    b = sub.add_parser("batch", help="segment many recordings into one table", description=(
        "Segment every demonstration in DIR_OR_GLOB (directories, glob patterns such as 'runs/*.bag' "
        "or files) by the same sub-tasks; print a summary per demonstration and write one table. "
        "With --scheduler the work runs on a Dask cluster (the workers must see the files)."))
    b.add_argument("demos", nargs="+", metavar="DIR_OR_GLOB", help="directories, glob patterns (quote them) or files")
    b.add_argument("--subtask", "-s", action="append", type=_subtask_arg, required=True, metavar="NAME=FILE",
                   help="a sub-task demonstration (repeat for each sub-task)")
    b.add_argument("--metric", choices=ALL_METRICS, default=None, help="warp (default) or the paper's cos, sse, ccs")
    b.add_argument("--mode", choices=MODES + WARP_MODES, default=None,
                   help="warp: subset (default), once or repeat; the paper's metrics: fill (default) or gaps")
    b.add_argument("--method", choices=METHODS, default="auto", help="how curves are computed (default: auto)")
    b.add_argument("--features", choices=FEATURES, default=None, help="metric warp: auto (default) or raw, as for pfcs segment")
    b.add_argument("--order", type=_order_arg, default=None, metavar="A,B,...",
                   help="metric warp, modes subset and once: the order the sub-tasks are performed in, the same in "
                        "every demonstration (default: found per demonstration)")
    b.add_argument("--max-advance", dest="max_advance", type=_max_advance_arg, default=None, metavar="N",
                   help="metric warp: the most template frames one block may advance, a positive integer or inf, as "
                        "for pfcs segment")
    b.add_argument("--smooth", default="none", metavar="SPEC", help="preprocessing: none, savgol:WINDOW:ORDER, spline[:NUM[:S]] (default: none)")
    b.add_argument("--columns", type=_columns_arg, default=None, metavar="COLS", help="columns to use, e.g. 0,1,2 or x,y,z (default: all)")
    b.add_argument("--channels", type=_channels_arg, default=None, metavar="C1,C2",
                   help="Fetch .h5 inputs: channels to segment together, as for pfcs segment (default for warp: "
                        "position,gripper_log where the files have a gripper)")
    b.add_argument("--out", metavar="FILE", help="write the segment table: .csv, .json (segments and summary) or .parquet")
    b.add_argument("--summary", metavar="FILE", help="write the per-demonstration summary: .csv, .json or .parquet")
    b.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster, e.g. tcp://host:8786 (needs pfcs[dask])")
    b.add_argument("--keep-going", action="store_true", help="record failing demonstrations and go on (exit status 1 if any failed)")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_recording_options(b)
    b.set_defaults(func=cmd_batch)

    r = sub.add_parser("reproduce", help="reproduce an experiment of the paper", description=(
        "Reproduce the paper's Table II on the Fetch table-setting data: CCS, SSE and COS, raw and "
        "Savitzky-Golay smoothed, gaps assignment, beside the paper's numbers and the fill assignment."))
    r.add_argument("experiment", choices=["table-setting", "choices"],
                   help="table-setting: the paper's Table II; choices: every method on all 4^5 = 1024 choices of "
                        "representative (issue 6's protocol)")
    r.add_argument("--data", metavar="DIR", help="the data/table-setting directory (default: $PFCS_DATA_DIR or ../shared/data/table-setting)")
    r.add_argument("--figures", metavar="DIR", help="also write the paper's figures into DIR")
    r.add_argument("--json", metavar="FILE", help="write all numbers as JSON")
    r.add_argument("--channels", type=_channels_arg, default=None, metavar="C1,C2",
                   help="segment these channels of the raw recordings, e.g. position,gripper_closed (default: position, "
                        "the paper's experiment); combined by their spread in the templates")
    r.set_defaults(func=cmd_reproduce)

    d = sub.add_parser("demo", help="the handwriting experiment on LASA shapes (ships with the package)", description=(
        "The paper's handwriting experiment rebuilt on real human handwriting (LASA): words of several "
        "shapes drawn in one stroke, segmented with separately drawn shapes; Table-I-style accuracy of "
        "pfcs's default method (warp) beside the paper's metrics (CCS, SSE, COS; gaps)."))
    d.add_argument("--words", type=int, default=50, help="number of words (default: 50)")
    d.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    d.add_argument("--figure", metavar="FILE", default="pfcs-demo.png", help="figure path (default: pfcs-demo.png; '' for none)")
    d.add_argument("--speed", action="store_true", help="each shape drawn at its own speed (resampled by U(0.7, 1.4)): "
                   "the paper's COS against warp on velocity, ms per word; no figure (seed 1: tuning, 2 and 3: held out)")
    d.add_argument("--connect", action="store_true", help="with --speed: a connecting stroke (5-15 mm, not scored) between shapes")
    d.set_defaults(func=cmd_demo)

    from . import bench

    b = sub.add_parser("bench", help="time the methods side by side (generated data or your files)", description=(
        "Time pfcs's default method (warp) beside the paper's metrics and a NumPy FFT baseline: median time per call, "
        "samples per second, peak memory (each case in its own process), the log-log slope of time against T. "
        "Without DEMO on generated random walks of each size --T; with DEMO and -s on your files "
        "(the inputs of pfcs segment). --out DIR writes bench.json, bench.md and bench.png."))
    b.add_argument("demo", nargs="?", help="a full-task demonstration file to time on (default: generated data)")
    b.add_argument("--subtask", "-s", action="append", type=_subtask_arg, default=[], metavar="NAME=FILE",
                   help="with DEMO: a sub-task demonstration (as for pfcs segment)")
    b.add_argument("--methods", type=_methods_list, default=list(bench.DEFAULT_METHODS), metavar="M1,M2",
                   help="what to time (default: " + ",".join(bench.DEFAULT_METHODS) + "); warp[-MODE], METRIC[-MODE] "
                        "(ccs, sse, cos; fill or gaps), or a baseline numpy-/scipy-/stumpy-/authors-METRIC[-MODE]")
    b.add_argument("--T", type=_floats_list, default=None, metavar="T1,T2",
                   help="generated demonstration lengths (default 1e4,1e5,1e6,1e7; --quick 1e4,1e5,1e6)")
    b.add_argument("--d", type=int, default=3, help="generated: dimensions (default 3)")
    b.add_argument("--M", type=int, default=5, help="generated: number of sub-tasks (default 5)")
    b.add_argument("--t", type=int, default=2000, help="generated: samples per sub-task (default 2000)")
    b.add_argument("--seed", type=int, default=0, help="generated: random seed (default 0)")
    b.add_argument("--repeats", type=int, default=None, help="timed repeats per case, the median is reported "
                   f"(default {bench.FULL['repeats']}; --quick {bench.QUICK['repeats']})")
    b.add_argument("--threads", type=int, default=1, help="rayon threads per call (default 1; 0: every core)")
    b.add_argument("--max-seconds", type=float, default=30.0, metavar="S",
                   help="skip a case whose predicted time per call exceeds S (default 30)")
    b.add_argument("--no-memory", action="store_true", help="do not measure peak memory (no warm-up call on a slice)")
    b.add_argument("--quick", action="store_true", help="sizes 1e4,1e5,1e6 and 3 repeats: one to two minutes on 2 cores")
    b.add_argument("--out", metavar="DIR", help="write bench.json, bench.md (the table) and bench.png (the plot) into DIR")
    g = b.add_argument_group("with DEMO: how the files are read (as for pfcs segment)")
    g.add_argument("--channels", type=_channels_arg, default=None, metavar="C1,C2",
                   help="Fetch .h5 inputs: channels to segment together (default for warp: position,gripper_log)")
    g.add_argument("--columns", type=_columns_arg, default=None, metavar="COLS", help="columns to use (default: all)")
    g.add_argument("--smooth", default="none", metavar="SPEC", help="preprocessing: none, savgol:WINDOW:ORDER, spline[:NUM[:S]]")
    _add_recording_options(b)
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, FileNotFoundError, ImportError) as e:
        print(f"pfcs: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
