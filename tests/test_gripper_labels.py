"""The gripper-derived ground truth of the three unlabelled table-setting tasks: the shipped
labels are what the documented rule computes from the recordings, and the rule agrees with
the authors' published segmentation of the fourth task."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("h5py")
pytest.importorskip("scipy")

from pfcs import io  # noqa: E402
from pfcs.experiments import gripper_labels as gl  # noqa: E402


@pytest.mark.requires_shared
def test_shipped_labels_are_the_rule_applied_to_the_recordings(shared_dir):
    data = io.load_table_setting(shared_dir / "data" / "table-setting")
    shipped = json.loads(gl.LABELS_FILE.read_text())["tasks"]
    assert set(shipped) == set(gl.DERIVED_TASKS)
    assert gl.derive(data) == shipped
    for stem, v in shipped.items():
        assert sorted(v["classes"]) == sorted(data.classes)  # each class once
        assert v["starts"][0] == 0 and v["starts"] == sorted(v["starts"])
        assert v["n_samples"] == len(data.full_tasks[stem])
        assert v["runner_up_cost"] > v["assignment_cost"]


@pytest.mark.requires_shared
def test_the_rule_agrees_with_the_published_truth(shared_dir):
    data = io.load_table_setting(shared_dir / "data" / "table-setting")
    task = "fetch_recorded_demo_1730997119"
    mine = gl.derive(data, [task])[task]
    assert tuple(mine["classes"]) == data.ground_truth[task].classes
    derived = io.GroundTruth(tuple(mine["starts"]), tuple(mine["classes"]), mine["n_samples"])
    agree = float(np.mean(derived.labels() == data.ground_truth[task].labels()))
    assert agree > 0.985  # 98.9%: the boundaries lie a few dozen samples apart
    truth = gl.all_truth(data)
    assert set(truth) == set(data.full_tasks) and truth[task] == data.ground_truth[task]


def test_cycles_and_regrasps():
    t = np.arange(100.0)
    position = np.c_[t / 100, 0 * t, 0 * t]
    aperture = np.full(100, 0.05)
    aperture[10:20] = 0.001  # carries 0.09 m: a cycle
    aperture[40:45] = 0.0005  # carries 0.04 m: a re-grasp
    cs = gl.cycles(position, aperture)
    assert [(c.grasp, c.release) for c in cs] == [(10, 20), (40, 45)]
    assert [(c.grasp, c.release) for c in gl.moved(cs)] == [(10, 20)]
    assert abs(cs[0].width - 0.001) < 1e-12
    # the arm leaves the release point (5 mm) one sample later: the boundary is midway
    assert gl.boundary(position, 20) == 20
    still = position.copy()
    still[20:30] = still[20]
    assert gl.boundary(still, 20) == (20 + 30) // 2
