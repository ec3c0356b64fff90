"""Every choice of representative on every full task (issue 16's protocol): ground truth is
the authors' for 1730997119 and the gripper-derived labels for the other three; the figure
that leads is the mean over the tasks the earlier defaults were not chosen on."""

from __future__ import annotations

import pytest

pytest.importorskip("h5py")
pytest.importorskip("scipy")

from pfcs.experiments import choices  # noqa: E402

DEFAULT = "pfcs: default, position + gripper_log"
OLD = "pfcs: warp once, raw position + gripper_log"
PAPER = "paper: savgol301 COS gaps"


@pytest.fixture(scope="module")
def results(shared_dir):
    data = shared_dir / "data" / "table-setting"
    # every 4th choice: 256 of the 1024 per task, four tasks
    return {(r.method, r.task): r for r in choices.run([PAPER, OLD, DEFAULT], data, limit=4)}


@pytest.mark.requires_shared
def test_the_default_carries_over_to_recordings_it_was_not_chosen_on(results):
    tasks = sorted({t for _, t in results})
    assert len(tasks) == 4 and choices.CHOSEN_ON in tasks
    assert all(len(results[DEFAULT, t].overall) == 256 for t in tasks)
    rows = [results[DEFAULT, t] for t in tasks]
    # all four demonstrations of every class: >= 95% on each task, >= 97% on average (98.3-99.0)
    assert min(100 * r.all_demos for r in rows) >= 95.0
    all_demos, one_demo = choices.held_out(rows)
    assert all_demos >= 97.0
    # one demonstration per class, issue 16's >= 90: 91.9 held out on these 256 choices
    # (94.2 on all 1024; 93.2 over the four tasks); 82.7 before the distance held joined
    # the features, 86.6 with the classic step pattern (the default until 2026-12-21)
    assert one_demo >= 90.0
    assert sum(100 * sum(r.overall.values()) / len(r.overall) for r in rows) / len(rows) >= 90.0
    # the earlier default (raw positions) fails where objects moved: the reason for the change
    old_all, old_one = choices.held_out([results[OLD, t] for t in tasks])
    assert old_all < 75.0 and all_demos > old_all + 20
    # the paper's best: about 50% on the task its representatives were chosen for, far less elsewhere
    paper = results[PAPER, choices.CHOSEN_ON]
    assert 85 < 100 * paper.all_demos < 95
    assert choices.held_out([results[PAPER, t] for t in tasks])[1] < 40


@pytest.mark.requires_shared
def test_table_and_json(results):
    rs = list(results.values())
    text = choices.format_table(rs)
    assert f"| {DEFAULT} |" in text and "(chosen on)" in text and text.count("\n") == 4
    d = choices.to_dict(rs)
    assert set(d) == {PAPER, OLD, DEFAULT}
    assert d[DEFAULT][choices.CHOSEN_ON]["chosen_on"] is True
    one = d[DEFAULT]["fetch_recorded_demo_1730997735"]["one_demo"]
    assert one["min"] <= one["mean"] <= one["max"] <= 100
