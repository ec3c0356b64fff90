"""Issue 16's measurements of the default method beyond the recording it was chosen on.

    python research/generalisation.py handwriting [--seeds 2 3] [--words 40] [--mode once] [--breakdown] [--paths any same]
    python research/generalisation.py strides     [--mode once]
    python research/generalisation.py library     [--max-advance N] [--one] [--why]
    python research/generalisation.py named       [--max-advance N]
    python research/generalisation.py long        [--seeds 2 3] [--words 8] [--shapes 6 9 16 24] [--time]
    python research/generalisation.py chained     [--max-advance N]

handwriting: LASA words of 3 shapes (pfcs.experiments.handwriting.speed_words with
connecting strokes: every shape at its own speed, U(0.7, 1.4)), templates as recorded
elsewhere on the page (another demonstration of each shape), plus one template of a shape
the word does not contain; `pfcs.segment(word, templates)` with its defaults (or --mode).
Prints the mean and minimum fraction of the shapes' samples labelled right (connecting
strokes are not scored). Seed 1 was used by earlier sessions to choose; 2 and 3 are held
out. Each seed twice: templates any other demonstration of their shape (`--paths any`, the
test as filed) and on the path the word draws (`same`: LASA's four Multi_Models shapes are
drawn along two or three paths, pfcs.datasets.lasa_paths, and a template on another path is
a recording of another motion). --breakdown also prints the words holding one of LASA's Multi_Models shapes (whose seven
demonstrations follow two or three different paths, so a template may be another path than
the word's) apart from the others, and the same words with the writing order given, and the word's own templates alone (the
class set known) with the order unknown, at the default's advance and the classic pattern.

strides: the table-setting tasks with all four demonstrations per class, the default at
every stride 2..40 against the automatic one; prints the strides more than 2 points away.

library: a sub-task library with a template the task does not use, on the real recordings:
each recording with one sub-task's samples (its gripper-derived ground truth) cut out, the
positions after the cut moved back by the jump so the path stays continuous, segmented by
the templates of all five classes (all demonstrations, or with --one every 97th choice of
one per class). Prints per recording and cut class the accuracy over the samples left and
(all demos) how many samples the cut class's templates took, which should be 0. --why
(all demos) also prints, for every cut where they took samples, the cost of the chain found
against the cheapest chain in the true order (`order=[...]`), and which true segment the cut
class's templates took.

named: a library in which every demonstration is a sub-task of its own name ("plate#0",
"plate#1", ...), as a library of sub-tasks would hold look-alike sub-tasks: the first k
demonstrations of each class for k = 1..4 (5, 10, 15, 20 sub-tasks; above 12 the order is
found by the relaxation), segmented by the default (and with `order="exact"` where that
runs); a label is right where its sub-task's class is the sample's. Against the same
templates given as one list per class (98.4 / 98.3 / 98.4 / 99.0 with all four).

long: longer handwriting words and a larger library: words of 6, 9, 16, 24 shapes (with
connecting strokes and speed changes, as above), templates on the word's path, and three
templates of shapes the word does not contain (unused_template_words(..., shapes_per_word=n,
unused=3)); so 9, 12, 19, 27 sub-tasks (above 12 the relaxation). Prints the default's mean
fraction right, the same with the writing order given (order=...), and with order="exact"
where that runs; and for the words below 0.97 how many of the chains found cost no more than
the cheapest chain in the true order at the same advance (the objective, not the search,
is then what goes wrong).

chained: a task of 20 sub-tasks on real recordings: the four table-setting recordings one
after another (each one's positions moved to start where the one before ends; their
gripper-derived ground truth), in three orders of the recordings, segmented by a library of
20 sub-tasks, every demonstration one of its own name ("plate#0", ...; each used once, each
class four times; above 12 sub-tasks: the relaxation). A label is right where its
sub-task's class is the sample's.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import pfcs


def handwriting(seeds, n_words, mode, breakdown=False, paths=("any", "same")):
    for p in paths:
        for seed in seeds:
            _handwriting(seed, n_words, mode, breakdown, p)


def _handwriting(seed, n_words, mode, breakdown, paths):
    from pfcs.experiments.handwriting import shapes_right, unused_template_words

    accs, given, multi, exact, known = [], [], [], [], []
    for w, templates in unused_template_words(n_words, seed, paths=paths):
        kw = {} if mode is None else {"mode": mode}
        accs.append(shapes_right(w, pfcs.segment(w.demo, templates, **kw)))
        if breakdown:
            given.append(shapes_right(w, pfcs.segment(w.demo, templates, order=list(w.classes), **kw)))
            multi.append(_path(w))
            # the word's own templates in the writing order, each exactly once: what is
            # left once nothing is to be found, at any speed and with the classic pattern
            own = {c: templates[c] for c in w.classes}
            exact.append([shapes_right(w, pfcs.segment(w.demo, own, mode="once", order=list(w.classes),
                                                       max_advance=j))
                          for j in (None, 2)])
            # the same with the order unknown: what is left once the class set is right
            known.append([shapes_right(w, pfcs.segment(w.demo, own, mode="once", max_advance=j)) for j in (None, 2)])
    print(f"handwriting seed {seed}, {n_words} words, templates on {paths} path, mode {mode or 'default'}: "
          f"mean {np.mean(accs):.4f} min {np.min(accs):.4f}")
    if breakdown:
        a, g, p, e = np.array(accs), np.array(given), np.array(multi), np.array(exact)
        for what, k in (("no Multi_Models shape", 0), ("a Multi_Models shape, its template on the word's path", 1),
                        ("a Multi_Models template on another path", 2)):
            sel = p == k
            if not sel.any():
                continue
            print(f"  {sel.sum():2d} words with {what}: mean {a[sel].mean():.4f} "
                  f"(order given: {g[sel].mean():.4f}; the word's own templates in its order, once: "
                  f"{e[sel, 0].mean():.4f}, with max_advance=2 {e[sel, 1].mean():.4f})")
        print(f"  with the writing order given (order=...): mean {g.mean():.4f} min {g.min():.4f}")
        k = np.array(known)
        print(f"  the word's own templates, order unknown, once: mean {k[:, 0].mean():.4f} "
              f"(min {k[:, 0].min():.4f}), with max_advance=2 {k[:, 1].mean():.4f} (min {k[:, 1].min():.4f})")


def _path(w):
    """0: the word holds no Multi_Models shape; 1: it does, and each such template follows the
    word's path; 2: some template follows another of the shape's paths (its first sample more
    than 10 mm from that of the word's drawing: the paths of a Multi_Models shape start
    23-52 mm apart, the demonstrations of one path within 6 mm of each other)."""
    from pfcs.datasets import lasa_demos

    multi = [c for c in w.classes if c.startswith("Multi_Models")]
    if not multi:
        return 0
    for c in multi:
        demos = lasa_demos(c)
        drawn, template = demos[w.word_demos[w.classes.index(c)]], demos[w.template_demos[c]]
        if np.linalg.norm(drawn[0] - template[0]) > 10:
            return 2
    return 1


def strides(mode):
    from pfcs import evaluate, io
    from pfcs.experiments import gripper_labels

    data = io.load_table_setting()
    truths = gripper_labels.all_truth(data)
    chans = ("position", "gripper_log")
    subs = {c: [data.channels(s, chans) for s in sorted(data.subtasks_of(c))] for c in data.classes}
    kw = {} if mode is None else {"mode": mode}
    for task in sorted(truths):
        demo = data.channels(task, chans)
        truth = truths[task].labels(data.classes)
        acc = lambda seg: 100 * evaluate.accuracy(seg.labels, truth, data.classes).overall  # noqa: E731
        auto = acc(pfcs.segment(demo, subs, **kw))
        off = [(s, round(a, 1)) for s in range(2, 41) if abs((a := acc(pfcs.segment(demo, subs, stride=s, **kw))) - auto) > 2]
        print(f"{task}: automatic {auto:.1f}; strides 2..40 more than 2 points away: {off or 'none'}")


def library(max_advance=None, one=False, why=False):
    import itertools

    from pfcs import evaluate, io
    from pfcs.experiments import gripper_labels

    data = io.load_table_setting()
    truths = gripper_labels.all_truth(data)
    chans = ("position", "gripper_log")
    stems = {c: sorted(data.subtasks_of(c)) for c in data.classes}
    kw = {} if max_advance is None else {"max_advance": max_advance}
    every = [{c: [data.channels(s, chans) for s in stems[c]] for c in data.classes}]
    if one:
        every = [{c: data.channels(s, chans) for c, s in zip(data.classes, ch)}
                 for ch in list(itertools.product(*[stems[c] for c in data.classes]))[::97]]
    means, whys = [], []
    for task in sorted(truths):
        demo, labels = data.channels(task, chans), truths[task].labels(data.classes)
        row = []
        for ci, c in enumerate(data.classes):
            keep = labels != ci
            cut = np.flatnonzero(~keep)
            d = {k: v[keep].copy() for k, v in demo.items()}
            if cut.size and 0 < cut[0] and cut[-1] + 1 < len(keep):
                d["position"][cut[0]:] -= demo["position"][cut[-1] + 1] - demo["position"][cut[0] - 1]
            accs, took = [], []
            for subs in every:
                seg = pfcs.segment(d, subs, **kw)
                accs.append(100 * evaluate.accuracy(seg.labels, labels[keep], data.classes).overall)
                took.append(int(np.sum(seg.labels == ci)))
            means.append(np.mean(accs))
            row.append(f"{c} {np.mean(accs):.1f}" + ("" if one else f" ({took[0]} taken)"))
            if why and not one and took[0]:  # all demos: `seg` is the one segmentation
                whys.append(_why(task, c, d, labels[keep], subs, data.classes, kw, seg))
        print(f"{task} without: " + ", ".join(row), flush=True)
    print(f"mean {np.mean(means):.1f} over {len(means)} cuts")
    for line in whys:
        print(line)


def _why(task, cut, demo, truth, subs, classes, kw, seg):
    """What the cut class's templates took in `demo` (segmented as `seg`), and what that
    chain costs against the cheapest chain in the true order (the costs are the warped sums
    of squared distances)."""
    order = [classes[truth[0]]] + [classes[b] for a, b in zip(truth, truth[1:]) if a != b]
    best = pfcs.segment(demo, subs, order=order, **kw)
    cost = lambda g: -sum(s.score for s in g.segments)  # noqa: E731
    taken = [s for s in seg.segments if s.name == cut]
    where = ", ".join(
        f"{s.start}-{s.stop} within the true "
        + "/".join(dict.fromkeys(classes[k] for k in truth[s.start:s.stop]))
        for s in taken
    )
    return (f"{task} without {cut}: its templates take {where}; the chain found costs {cost(seg):.2f}, "
            f"the cheapest in the true order {cost(best):.2f} (" + ", ".join(
                f"{s.name} {-s.score:.2f}" for s in best.segments) + ")")


def named(max_advance=None):
    from pfcs import evaluate, io
    from pfcs.experiments import gripper_labels, library

    data = io.load_table_setting()
    truths = gripper_labels.all_truth(data)
    kw = {} if max_advance is None else {"max_advance": max_advance}
    for k in range(1, 5):
        lib = library.named(data, k)
        for extra in ({}, {"order": "exact"}) if len(lib) <= 12 else ({},):
            accs, gaps = [], []
            for task in sorted(truths):
                demo, truth = data.channels(task, library.CHANNELS), truths[task].labels(data.classes)
                seg = pfcs.segment(demo, lib, **kw, **extra)
                accs.append(100 * evaluate.accuracy(library.by_class(seg, data.classes), truth, data.classes).overall)
                gaps.append(seg.gap)
            how = "order='exact'" if extra else "default"
            print(f"{len(lib)} sub-tasks (the first {k} demonstrations of each class), {how}: "
                  + " / ".join(f"{a:.1f}" for a in accs) + f", mean {np.mean(accs):.1f}; gaps "
                  + " / ".join(f"{g:.4f}" for g in gaps), flush=True)


def long(seeds, n_words, sizes, timed=False):
    """With `timed`, also each word's default call against the paper's COS gaps on the same
    input (one call each, back to back; run with RAYON_NUM_THREADS=1): the median ratio."""
    import time

    from pfcs.experiments.handwriting import shapes_right, unused_template_words

    cost = lambda g: -sum(s.score for s in g.segments)  # noqa: E731
    for n in sizes:
        exact = n + 3 <= 12
        # the advance the default's chain runs at: each template's pace where the chain is
        # exact, 2 where the relaxation searches (the true order's chain compared at it)
        at = {} if exact else {"max_advance": 2}
        for seed in seeds:
            accs, given, alone, cheaper, wrong, less, gaps = [], [], [], 0, 0, [], []
            ratios = []
            for w, t in unused_template_words(n_words, seed, paths="same", shapes_per_word=n, unused=3):
                t0 = time.perf_counter()
                seg = pfcs.segment(w.demo, t)
                t1 = time.perf_counter()
                if timed:
                    pfcs.segment(w.demo, t, metric="cos", mode="gaps")
                    ratios.append((t1 - t0) / (time.perf_counter() - t1))
                gaps.append(seg.gap)
                true = pfcs.segment(w.demo, t, order=list(w.classes), **at)
                accs.append(shapes_right(w, seg))
                # the order given at the default's own advance (the paces): `true` where exact
                given.append(shapes_right(w, pfcs.segment(w.demo, t, order=list(w.classes)) if at else true))
                if exact:
                    alone.append(shapes_right(w, pfcs.segment(w.demo, t, order="exact")))
                if accs[-1] < 0.97:
                    wrong += 1
                    cheaper += cost(seg) <= cost(true) * (1 + 1e-9)
                    less.append(cost(seg) / cost(true))
            print(f"{n} shapes + 3 unused ({n + 3} sub-tasks), seed {seed}, {n_words} words: default "
                  f"{np.mean(accs):.3f} (min {np.min(accs):.3f}), order given {np.mean(given):.3f}"
                  + (f", order='exact' {np.mean(alone):.3f}" if exact else "")
                  + f"; {wrong} words below 0.97, {cheaper} of them with the chain found no dearer "
                    "than the true order's" + (f" (found / true order's cost {min(less):.3f}-{max(less):.3f})" if less else "")
                  + f"; {sum(g == 0 for g in gaps)} of {len(gaps)} chains optimal (gap 0), the largest gap {max(gaps):.4f}"
                  + (f"; time {np.median(ratios):.1f}x the paper's COS gaps (median, {min(ratios):.1f}-{max(ratios):.1f}x)"
                     if timed else ""),
                  flush=True)


def chained(max_advance=None):
    from pfcs import evaluate, io
    from pfcs.experiments import gripper_labels, library

    data = io.load_table_setting()
    tasks = sorted(gripper_labels.all_truth(data))
    lib = library.named(data)
    kw = {} if max_advance is None else {"max_advance": max_advance}
    accs = []
    for perm in library.ORDERS:
        demo, truth = library.chained(data, perm)
        seg = pfcs.segment(demo, lib, **kw)
        accs.append(100 * evaluate.accuracy(library.by_class(seg, data.classes), truth, data.classes).overall)
        print(f"recordings {' '.join(tasks[i][-3:] for i in perm)} ({len(truth)} samples): {accs[-1]:.1f}, "
              f"{len(seg.segments)} segments, gap {seg.gap:.4f}", flush=True)
    print(f"mean {np.mean(accs):.1f}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=["handwriting", "strides", "library", "named", "long", "chained"])
    p.add_argument("--seeds", type=int, nargs="+", default=[2, 3])
    p.add_argument("--words", type=int, default=None, help="handwriting: 40, long: 8")
    p.add_argument("--shapes", type=int, nargs="+", default=[6, 9, 16, 24], help="long: shapes per word")
    p.add_argument("--mode", default=None)
    p.add_argument("--paths", choices=["any", "same"], nargs="+", default=["any", "same"],
                   help="handwriting: templates any other demonstration of their shape (the test as filed) "
                        "and/or one on the path the word draws (pfcs.datasets.lasa_paths)")
    p.add_argument("--breakdown", action="store_true",
                   help="handwriting: also words with / without Multi_Models shapes, and the order given")
    p.add_argument("--max-advance", type=lambda v: math.inf if v == "inf" else int(v), default=None,
                   help="library, named, chained: max_advance for pfcs.segment (default: the default's)")
    p.add_argument("--one", action="store_true", help="library: one demonstration per class (every 97th choice)")
    p.add_argument("--time", action="store_true", help="long: also the default's time against the paper's COS gaps")
    p.add_argument("--why", action="store_true", help="library: the costs behind every cut whose class took samples")
    a = p.parse_args()
    if a.what == "handwriting":
        handwriting(a.seeds, a.words or 40, a.mode, a.breakdown, a.paths)
    elif a.what == "long":
        long(a.seeds, a.words or 8, a.shapes, a.time)
    elif a.what == "chained":
        chained(a.max_advance)
    elif a.what == "library":
        library(a.max_advance, a.one, a.why)
    elif a.what == "named":
        named(a.max_advance)
    else:
        strides(a.mode)


if __name__ == "__main__":
    main()
