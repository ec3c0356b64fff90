"""pfcs.evaluate: labels from segments, per-class/overall accuracy, confusion, reports."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pfcs import evaluate

NAMES = ["a", "b", "c"]


# ----------------------------------------------------------------------------- labels_from_segments
def test_labels_from_segments_by_hand():
    labels = evaluate.labels_from_segments([0, 2, 5], ["b", "a", "b"], 7, ["a", "b"])
    assert labels.dtype == np.int64
    assert labels.tolist() == [1, 1, 0, 0, 0, 1, 1]


def test_labels_from_segments_with_indices_and_order_not_that_of_names():
    labels = evaluate.labels_from_segments([0, 1, 3], [2, 0, 1], 4, NAMES)
    assert labels.tolist() == [2, 0, 0, 1]


def test_labels_single_segment_and_last_runs_to_end():
    assert evaluate.labels_from_segments([0], ["c"], 3, NAMES).tolist() == [2, 2, 2]
    assert evaluate.labels_from_segments([0, 4], ["a", "c"], 5, NAMES).tolist() == [0, 0, 0, 0, 2]


def test_labels_before_the_first_start_are_not_scored():
    assert evaluate.labels_from_segments([2], ["a"], 4, NAMES).tolist() == [-1, -1, 0, 0]


def test_labels_table_setting_ground_truth():
    names = ["plate", "napkin", "cup", "fork", "spoon"]
    labels = evaluate.labels_from_segments([0, 1125, 2591, 3986, 5666], names, 7338, names)
    np.testing.assert_array_equal(np.bincount(labels), [1125, 1466, 1395, 1680, 1672])
    assert labels[1124] == 0 and labels[1125] == 1 and labels[-1] == 4


@pytest.mark.parametrize(
    "starts, classes, T, match",
    [
        ([0, 2], ["a"], 5, r"2 start\(s\) but 1 class"),
        ([0, 3, 3], ["a", "b", "c"], 5, "strictly increasing"),
        ([0, 3, 2], ["a", "b", "c"], 5, "strictly increasing"),
        ([0, 5], ["a", "b"], 5, r"starts\[1\] = 5 is outside 0..4"),
        ([-1], ["a"], 5, "outside"),
        ([0, 1.5], ["a", "b"], 5, "must be integers"),
        ([0], ["d"], 5, r"classes\[0\] = 'd' is not in class_names \(a, b, c\)"),
        ([0], [3], 5, r"not an index into class_names \(0..2\)"),
        ([0], ["a"], 0, "positive integer"),
        ([], [], 5, "no segments"),
    ],
)
def test_labels_from_segments_errors(starts, classes, T, match):
    with pytest.raises(ValueError, match=match):
        evaluate.labels_from_segments(starts, classes, T, NAMES)


def test_class_names_errors():
    with pytest.raises(ValueError, match="single string"):
        evaluate.labels_from_segments([0], ["a"], 3, "abc")
    with pytest.raises(ValueError, match="duplicates: a"):
        evaluate.labels_from_segments([0], ["a"], 3, ["a", "b", "a"])
    with pytest.raises(ValueError, match="empty"):
        evaluate.accuracy([0], [0], [])


# ----------------------------------------------------------------------------- accuracy
def test_accuracy_hand_worked_example_with_unlabelled_predictions():
    #            a  a  a   b  b  c  c   c  c   (not scored)
    truth = [0, 0, 0, 1, 1, 2, 2, 2, 2, -1]
    pred = [0, 0, -1, 1, 0, 2, 2, -1, 1, 2]
    r = evaluate.accuracy(pred, truth, NAMES)
    assert r.names == ("a", "b", "c")
    assert r.per_class == pytest.approx({"a": 2 / 3, "b": 1 / 2, "c": 2 / 4})
    assert r.overall == pytest.approx(5 / 9)
    assert r.n_scored == 9
    assert r.confusion.dtype == np.int64
    np.testing.assert_array_equal(
        r.confusion,
        [
            # a  b  c  unlabelled
            [2, 0, 0, 1],
            [1, 1, 0, 0],
            [0, 1, 2, 1],
        ],
    )
    assert r.column_names == ("a", "b", "c", "unlabelled")
    assert r.confusion.sum() == r.n_scored


def test_class_never_predicted_scores_zero():
    truth = [0, 0, 1, 1, 2, 2]
    pred = [0, 0, 0, 0, 2, 2]  # "b" never predicted
    r = evaluate.accuracy(pred, truth, NAMES)
    assert r.per_class == {"a": 1.0, "b": 0.0, "c": 1.0}
    assert r.overall == pytest.approx(4 / 6)
    assert r.confusion[:, 1].sum() == 0
    np.testing.assert_array_equal(r.confusion[1], [2, 0, 0, 0])


def test_class_absent_from_truth_is_nan_and_shown_as_na():
    truth = [0, 0, 2]
    pred = [0, 1, 1]  # "b" predicted but never true
    r = evaluate.accuracy(pred, truth, NAMES)
    assert r.per_class["a"] == 0.5 and r.per_class["c"] == 0.0
    assert math.isnan(r.per_class["b"])
    assert r.overall == pytest.approx(1 / 3)
    assert "n/a" in str(r)
    np.testing.assert_array_equal(r.confusion[1], [0, 0, 0, 0])


def test_all_unlabelled_and_all_correct():
    truth = [0, 1, 2, 2]
    r = evaluate.accuracy([-1] * 4, truth, NAMES)
    assert r.overall == 0.0 and set(r.per_class.values()) == {0.0}
    np.testing.assert_array_equal(r.confusion[:, 3], [1, 1, 2])
    r = evaluate.accuracy(truth, truth, NAMES)
    assert r.overall == 1.0 and set(r.per_class.values()) == {1.0}
    np.testing.assert_array_equal(r.confusion[:, :3], np.diag([1, 1, 2]))


def test_accepts_arrays_floats_and_segmentation_like_objects():
    truth = np.array([0, 1, 1], dtype=np.int32)
    pred = np.array([0.0, 1.0, -1.0])
    assert evaluate.accuracy(pred, truth, NAMES).overall == pytest.approx(2 / 3)

    class Seg:
        labels = np.array([0, 1, 1])

    assert evaluate.accuracy(Seg(), truth, NAMES).overall == 1.0


@pytest.mark.parametrize(
    "pred, truth, match",
    [
        ([0, 1], [0, 1, 1], "pred has 2 samples but truth has 3"),
        ([0, 3], [0, 1], r"pred\[1\] = 3 is not a valid label"),
        ([0, -2], [0, 1], r"pred\[1\] = -2"),
        ([0, 1], [0, 5], r"truth\[1\] = 5"),
        ([0, 0.5], [0, 1], "integer labels"),
        ([0, np.nan], [0, 1], "integer labels"),
        (["a", "b"], [0, 1], "integer labels"),
        ([[0, 1]], [[0, 1]], "1-D"),
        ([0, 1], [-1, -1], "no scored samples"),
    ],
)
def test_accuracy_errors(pred, truth, match):
    with pytest.raises(ValueError, match=match):
        evaluate.accuracy(pred, truth, NAMES)


@settings(max_examples=60, deadline=None)
@given(
    data=st.lists(st.tuples(st.integers(-1, 3), st.integers(-1, 3)), min_size=1, max_size=200)
)
def test_accuracy_invariants(data):
    pred = [p for p, _ in data]
    truth = [t for _, t in data]
    names = ["w", "x", "y", "z"]
    if all(t < 0 for t in truth):
        with pytest.raises(ValueError):
            evaluate.accuracy(pred, truth, names)
        return
    r = evaluate.accuracy(pred, truth, names)
    p, t = np.array(pred), np.array(truth)
    scored = t >= 0
    assert r.n_scored == scored.sum() == r.confusion.sum()
    assert r.overall == pytest.approx(np.mean(p[scored] == t[scored]))
    np.testing.assert_array_equal(r.confusion.sum(axis=1), np.bincount(t[scored], minlength=4))
    # overall = per-class accuracies weighted by class support
    support = r.confusion.sum(axis=1)
    weighted = sum(r.per_class[n] * s for n, s in zip(names, support) if s) / support.sum()
    assert r.overall == pytest.approx(weighted)
    for v in r.per_class.values():
        assert math.isnan(v) or 0.0 <= v <= 1.0


# ----------------------------------------------------------------------------- Report
def test_report_is_frozen_and_its_confusion_read_only():
    r = evaluate.accuracy([0, 1], [0, 1], NAMES[:2])
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.overall = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        r.confusion[0, 0] = 7


def test_report_to_dict_is_json_serialisable():
    r = evaluate.accuracy([0, 0, -1, 1], [0, 0, 1, 1], ["a", "b"])
    d = r.to_dict()
    again = json.loads(json.dumps(d))
    assert again == {
        "names": ["a", "b"],
        "per_class": {"a": 1.0, "b": 0.5},
        "overall": 0.75,
        "confusion": [[2, 0, 0], [0, 1, 1]],
        "confusion_columns": ["a", "b", "unlabelled"],
        "n_scored": 4,
    }


def test_report_str_is_an_aligned_percent_table():
    truth = [0, 0, 0, 1, 1, 2, 2, 2, 2, -1]
    pred = [0, 0, -1, 1, 0, 2, 2, -1, 1, 2]
    text = str(evaluate.accuracy(pred, truth, ["plate", "napkin", "cup"]))
    lines = text.splitlines()
    assert len(lines) == 2
    header, row = lines
    assert header.split() == ["plate", "napkin", "cup", "overall"]
    assert row.split() == ["accuracy", "66.67", "50.00", "50.00", "55.56"]
    assert len(header) == len(row)
    # right-aligned: every value ends where its column heading ends
    for name, value in zip(["plate", "napkin", "cup", "overall"], ["66.67", "50.00", "50.00", "55.56"]):
        end = header.index(name) + len(name)
        assert row[end - len(value): end] == value


def test_format_table_several_rows_like_the_papers_table():
    names = ["plate", "napkin"]
    good = evaluate.accuracy([0, 1, 1, 1], [0, 1, 1, 1], names)
    half = evaluate.accuracy([1, 1, -1, 1], [0, 1, 1, 1], names)
    text = evaluate.format_table({"raw COS": half, "smoothed COS": good}, label="data")
    assert text.splitlines() == [
        "data           plate  napkin  overall",
        "raw COS         0.00   66.67    50.00",
        "smoothed COS  100.00  100.00   100.00",
    ]
    with pytest.raises(ValueError, match="has classes"):
        evaluate.format_table({"x": good, "y": evaluate.accuracy([0], [0], ["a"])})
    with pytest.raises(ValueError, match="no reports"):
        evaluate.format_table({})


def test_repr_is_short():
    r = evaluate.accuracy([0, 1], [0, 0], ["a", "b"])
    assert repr(r) == "Report(overall=50.00, a=50.00, b=n/a)"


# ----------------------------------------------------------------------------- with the shared data
PAPER_TABLE_II = {
    # (smoothing, metric): plate, napkin, cup, fork, spoon, overall (%)
    ("none", "ccs"): (0.00, 89.15, 0.00, 72.20, 0.00, 34.34),
    ("none", "sse"): (89.51, 26.33, 79.50, 83.81, 0.00, 53.28),
    ("none", "cos"): (71.82, 100.00, 0.00, 94.82, 95.63, 74.49),
    ("savgol:301:2", "ccs"): (0.00, 87.79, 0.00, 71.01, 0.00, 33.80),
    ("savgol:301:2", "sse"): (89.51, 26.94, 79.57, 83.87, 0.00, 53.43),
    ("savgol:301:2", "cos"): (72.62, 96.25, 95.05, 94.52, 95.33, 91.80),
}


@pytest.mark.parametrize("smoothing, metric", list(PAPER_TABLE_II))
def test_reproduces_the_papers_table_ii(shared_dir, smoothing, metric):
    """End to end: io + preprocess + segment (gaps) + evaluate give the paper's numbers."""
    import pfcs
    from pfcs import io, preprocess

    if not hasattr(pfcs, "segment"):
        pytest.skip("pfcs.segment is not available")
    ts = io.load_table_setting(shared_dir / "data" / "table-setting")
    stem = "fetch_recorded_demo_1730997119"
    smooth = preprocess.parse_smoothing(smoothing)
    X = smooth(ts.full_tasks[stem])
    templates = {c: smooth(ts.subtasks[ts.representatives[c]]) for c in ts.classes}
    seg = pfcs.segment(X, templates, metric=metric, mode="gaps")
    truth = ts.ground_truth[stem].labels(ts.classes)
    r = evaluate.accuracy(seg.labels, truth, ts.classes)
    got = tuple(round(100 * r.per_class[c], 2) for c in ts.classes) + (round(100 * r.overall, 2),)
    assert got == PAPER_TABLE_II[(smoothing, metric)]
