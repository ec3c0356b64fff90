"""The default method beyond the recording it was chosen on (issue 16): templates recorded
elsewhere with a sub-task the task does not contain, and answers that do not flip with the
warping resolution."""

from __future__ import annotations

import numpy as np
import pytest

import pfcs


def _words_with_an_unused_template(seed, n):
    from pfcs.datasets import lasa_demos, lasa_shapes
    from pfcs.experiments.handwriting import speed_words

    rng = np.random.default_rng(seed)
    shapes = lasa_shapes()
    for w in speed_words(n, seed=seed, connect=True):
        templates = dict(w.templates)
        pool = [s for s in shapes if s not in templates]
        extra = pool[rng.integers(0, len(pool))]
        templates[extra] = lasa_demos(extra)[rng.integers(0, 7)]
        yield w, templates


def _score(w, seg):
    names = list(seg.names)
    label = np.array([list(w.names).index(names[k]) if names[k] in w.names else -2 for k in seg.labels])
    truth = w.truth()
    return float(np.mean(label[truth >= 0] == truth[truth >= 0]))


def test_handwriting_recorded_elsewhere_with_an_unused_template():
    """LASA words (speed changes, connecting strokes), templates as drawn elsewhere on the
    page plus one shape the word lacks: the default (changes, each shape at most once)
    against positions and against forcing every template in."""
    default, raw, once = [], [], []
    for w, templates in _words_with_an_unused_template(2, 12):
        default.append(_score(w, pfcs.segment(w.demo, templates)))
        raw.append(_score(w, pfcs.segment(w.demo, templates, features="raw")))
        once.append(_score(w, pfcs.segment(w.demo, templates, mode="once")))
    assert np.mean(default) > 0.9  # 0.93 over 40 words (research/generalisation.py)
    assert np.mean(default) > np.mean(raw) + 0.3  # positions of templates drawn elsewhere
    assert np.mean(default) > np.mean(once) + 0.05  # the unused shape forced into the word


@pytest.mark.requires_shared
def test_the_order_does_not_flip_with_the_stride(shared_dir):
    from pfcs import evaluate, io

    data = io.load_table_setting(shared_dir / "data" / "table-setting")
    task = "fetch_recorded_demo_1730997119"
    chans = ("position", "gripper_log")
    demo = data.channels(task, chans)
    subs = {c: [data.channels(s, chans) for s in sorted(data.subtasks_of(c))] for c in data.classes}
    truth = data.ground_truth[task].labels(data.classes)
    acc = lambda seg: evaluate.accuracy(seg.labels, truth, data.classes).overall  # noqa: E731
    auto = acc(pfcs.segment(demo, subs))
    assert auto > 0.96
    # these strides swapped two sub-tasks (35-58%) before the order was voted on
    for s in (4, 21, 31, 34, 39):
        assert abs(acc(pfcs.segment(demo, subs, stride=s)) - auto) < 0.03, s
    # the optimum at one stride alone still swaps them: the vote is what keeps the order
    assert acc(pfcs.segment(demo, subs, stride=4, order="exact")) < 0.6


def test_the_default_refuses_a_huge_demonstration_at_once():
    """2^40 rows (a broadcast view): the features and the chain would need about 100 TiB, so
    the default fails with a MemoryError stating the size before reading any of it."""
    import time

    Y = np.cumsum(np.random.default_rng(0).standard_normal((50, 3)), axis=0)
    t0 = time.perf_counter()
    with pytest.raises(MemoryError, match="warping needs .* bytes"):
        pfcs.segment(np.broadcast_to(np.float64(0.5), (1 << 40, 3)), [Y])
    assert time.perf_counter() - t0 < 1.0
