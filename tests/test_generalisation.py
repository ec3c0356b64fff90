"""The default method beyond the recording it was chosen on (issue 16): templates recorded
elsewhere with a sub-task the task does not contain, and answers that do not flip with the
warping resolution."""

from __future__ import annotations

import numpy as np
import pytest

import pfcs


def test_handwriting_recorded_elsewhere_with_an_unused_template():
    """LASA words (speed changes, connecting strokes), templates as drawn elsewhere on the
    page plus one shape the word lacks: the default (changes, each shape at most once, each
    template at its own pace) against positions, against forcing every template in, and
    against unbounded advances."""
    import math

    from pfcs.experiments.handwriting import shapes_right as _score, unused_template_words

    default, raw, once, unbounded = [], [], [], []
    for w, templates in unused_template_words(12, 2, paths="same"):
        default.append(_score(w, pfcs.segment(w.demo, templates)))
        raw.append(_score(w, pfcs.segment(w.demo, templates, features="raw")))
        once.append(_score(w, pfcs.segment(w.demo, templates, mode="once")))
        unbounded.append(_score(w, pfcs.segment(w.demo, templates, max_advance=math.inf)))
    assert np.mean(default) > 0.985  # 0.993 (0.9925 over 40 words, research/generalisation.py)
    assert np.mean(default) > np.mean(raw) + 0.3  # positions of templates drawn elsewhere
    # the unused shape forced into the word takes samples of it: LASA shapes move
    # throughout, so their pace is the classic pattern's, at most twice as fast
    assert np.mean(default) > np.mean(once) + 0.1
    # unbounded advances let the unused template be run through at a joint (0.989)
    assert np.mean(default) > np.mean(unbounded)


def test_a_template_of_another_path_is_what_the_handwriting_test_loses():
    """The same words with each Multi_Models template drawn from the path the word draws
    (pfcs.datasets.lasa_paths): the default gains where a template was another motion."""
    from pfcs.experiments.handwriting import shapes_right as _score, unused_template_words

    acc = {p: np.mean([_score(w, pfcs.segment(w.demo, t)) for w, t in unused_template_words(12, 2, paths=p)])
           for p in ("any", "same")}
    assert acc["same"] > 0.98  # 0.989 (0.949 with any path)
    assert acc["same"] > acc["any"] + 0.03


@pytest.mark.requires_shared
def test_a_task_of_twenty_recorded_sub_tasks_from_a_library_of_twenty(shared_dir):
    """The four recordings played one after another, the library every demonstration under
    its own name (20 sub-tasks, each once: the relaxation searches the chain). With a fixed
    40 rounds the second order's search stopped at 80.3% with a gap of 0.079; going on while
    it finds better chains gives 97.5 / 98.1 / 98.0 (research/generalisation.py chained)."""
    from pfcs import evaluate, io
    from pfcs.experiments import library

    data = io.load_table_setting(shared_dir / "data" / "table-setting")
    lib = library.named(data)
    assert len(lib) == 20
    for order in library.ORDERS:
        demo, truth = library.chained(data, order)
        seg = pfcs.segment(demo, lib)
        acc = evaluate.accuracy(library.by_class(seg, data.classes), truth, data.classes).overall
        assert acc > 0.97, (order, acc)
        assert 0 <= seg.gap < 0.02, (order, seg.gap)
        assert sorted(s.name for s in seg.segments) == sorted(lib)  # each sub-task once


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
    # with the classic step pattern the optimum at one stride alone still swaps them at 31,
    # 34 and 39 (at 4 and 21 no longer, since the distance held joined the features): the
    # vote keeps the order (with the default's unbounded advances it gives 98.7 there)
    assert acc(pfcs.segment(demo, subs, stride=31, order="exact", max_advance=2)) < 0.6


@pytest.mark.requires_shared
def test_the_answer_does_not_move_with_the_stride(shared_dir):
    """Every stride 2..40 on a recording not chosen on (labels from the gripper): the same
    chain and boundaries within one automatic block, so within 2 points. A single warp in
    the same order at stride 29 with the classic step pattern moves a boundary (94.8% vs
    98.1%; with unbounded advances 97.1% vs 98.3%; before the distance held
    joined the features, stride 28 on 1730997735 gave 93.6% vs 98.5%): the default keeps
    the automatic resolution's chain and only refines below it."""
    from pfcs import evaluate, io
    from pfcs.experiments import gripper_labels

    data = io.load_table_setting(shared_dir / "data" / "table-setting")
    task = "fetch_recorded_demo_1730997530"
    chans = ("position", "gripper_log")
    demo = data.channels(task, chans)
    subs = {c: [data.channels(s, chans) for s in sorted(data.subtasks_of(c))] for c in data.classes}
    truth = gripper_labels.all_truth(data)[task].labels(data.classes)
    acc = lambda seg: evaluate.accuracy(seg.labels, truth, data.classes).overall  # noqa: E731
    base = pfcs.segment(demo, subs)
    auto, order = acc(base), [g.name for g in base.segments]
    s0 = pfcs.WarpStream(subs).stride  # the automatic stride (the core's rule)
    assert auto > 0.97
    assert acc(pfcs.segment(demo, subs, stride=29, order=order, max_advance=2)) < auto - 0.03
    for s in range(2, 41):
        seg = pfcs.segment(demo, subs, stride=s)
        assert [g.name for g in seg.segments] == order, s
        assert abs(acc(seg) - auto) <= 0.02, s
        for g, b in zip(seg.segments, base.segments):
            assert abs(g.start - b.start) <= s0, (s, g, b)
        if s >= s0:  # a coarser stride changes nothing
            assert np.array_equal(seg.labels, base.labels), s
        else:  # a finer one places the boundaries on its own grid
            assert all((g.start - seg.segments[i - 1].start) % s == 0 for i, g in enumerate(seg.segments) if i), s


def test_the_default_refuses_a_huge_demonstration_at_once():
    """2^40 rows (a broadcast view): the features and the chain would need about 100 TiB, so
    the default fails with a MemoryError stating the size before reading any of it."""
    import time

    Y = np.cumsum(np.random.default_rng(0).standard_normal((50, 3)), axis=0)
    t0 = time.perf_counter()
    with pytest.raises(MemoryError, match="warping needs .* bytes"):
        pfcs.segment(np.broadcast_to(np.float64(0.5), (1 << 40, 3)), [Y])
    assert time.perf_counter() - t0 < 1.0


def test_the_default_is_the_exact_chain_at_the_automatic_stride_and_the_stream_gives_it():
    """No vote over resolutions (warp_segmenter's module docs: the vote's resolutions were
    chosen on one recording and lose held out): the default's chain is `order="exact"` at
    the automatic stride, and the stream, pushed the word in pieces, returns the same
    segments. Word 26 is one where the old vote put WShape first, the exact chain LShape."""
    from pfcs.experiments.handwriting import unused_template_words

    key = lambda segs: [(s.name, s.start, s.stop) for s in segs]  # noqa: E731
    for w, t in unused_template_words(30, 4, paths="same")[20:30]:
        default = key(pfcs.segment(w.demo, t).segments)
        assert default == key(pfcs.segment(w.demo, t, order="exact").segments)
        stream = pfcs.WarpStream(t)
        online = [s for k in range(0, len(w.demo), 97) for s in stream.push(w.demo[k:k + 97])]
        assert default == key(online + stream.finish())
