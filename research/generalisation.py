"""Issue 16's measurements of the default method beyond the recording it was chosen on.

    python research/generalisation.py handwriting [--seeds 2 3] [--words 40] [--mode once]
    python research/generalisation.py strides     [--mode once]

handwriting: LASA words of 3 shapes (pfcs.experiments.handwriting.speed_words with
connecting strokes: every shape at its own speed, U(0.7, 1.4)), templates as recorded
elsewhere on the page (another demonstration of each shape), plus one template of a shape
the word does not contain; `pfcs.segment(word, templates)` with its defaults (or --mode).
Prints the mean and minimum fraction of the shapes' samples labelled right (connecting
strokes are not scored). Seed 1 was used by earlier sessions to choose; 2 and 3 are held
out.

strides: the table-setting tasks with all four demonstrations per class, the default at
every stride 2..40 against the automatic one; prints the strides more than 2 points away.
"""

from __future__ import annotations

import argparse

import numpy as np

import pfcs


def handwriting(seeds, n_words, mode):
    from pfcs.datasets import lasa_demos, lasa_shapes
    from pfcs.experiments.handwriting import speed_words

    shapes = lasa_shapes()
    for seed in seeds:
        rng = np.random.default_rng(seed)
        accs = []
        for w in speed_words(n_words, seed=seed, connect=True):
            templates = dict(w.templates)
            pool = [s for s in shapes if s not in templates]
            extra = pool[rng.integers(0, len(pool))]
            templates[extra] = lasa_demos(extra)[rng.integers(0, 7)]
            seg = pfcs.segment(w.demo, templates, **({} if mode is None else {"mode": mode}))
            names = list(seg.names)
            label = np.array([list(w.names).index(names[k]) if names[k] in w.names else -2 for k in seg.labels])
            truth = w.truth()
            scored = truth >= 0
            accs.append(float(np.mean(label[scored] == truth[scored])))
        print(f"handwriting seed {seed}, {n_words} words, mode {mode or 'default'}: "
              f"mean {np.mean(accs):.4f} min {np.min(accs):.4f}")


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


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=["handwriting", "strides"])
    p.add_argument("--seeds", type=int, nargs="+", default=[2, 3])
    p.add_argument("--words", type=int, default=40)
    p.add_argument("--mode", default=None)
    a = p.parse_args()
    if a.what == "handwriting":
        handwriting(a.seeds, a.words, a.mode)
    else:
        strides(a.mode)


if __name__ == "__main__":
    main()
