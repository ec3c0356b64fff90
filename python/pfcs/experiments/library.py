"""A library of recorded sub-tasks larger than one task (issue 16): every demonstration of
the table-setting data under its own name, and a task of 20 sub-tasks made by playing the
four full recordings one after another.

Why: real libraries hold more sub-tasks than one recording performs, and real tasks have
more steps than five. Each of the 20 named sub-tasks occurs once in the chained task (the
same class four times, by four different demonstrations), so the chain is searched by the
relaxation (above 12 sub-tasks) on real motion. Ground truth: the labels of
:func:`pfcs.experiments.gripper_labels.all_truth` (the published labels for 1730997119,
the gripper-derived ones for the other three).
"""

from __future__ import annotations

from typing import Dict, Sequence, Tuple

import numpy as np

from .. import io
from . import gripper_labels

#: What the sub-tasks and the tasks are compared by: positions and the gripper.
CHANNELS = ("position", "gripper_log")
#: The three orders of the four recordings (indices into their sorted names) reported.
ORDERS = ((0, 1, 2, 3), (3, 2, 1, 0), (1, 3, 0, 2))


def named(data: io.TableSetting, per_class: int = 4) -> Dict[str, Dict[str, np.ndarray]]:
    """The first ``per_class`` demonstrations of each class (sorted by name), each its own
    sub-task named ``"CLASS#i"``: channel name -> array, for :func:`pfcs.segment`."""
    return {
        f"{c}#{i}": data.channels(stem, CHANNELS)
        for c in data.classes
        for i, stem in enumerate(sorted(data.subtasks_of(c))[:per_class])
    }


def chained(data: io.TableSetting, order: Sequence[int]) -> Tuple[Dict[str, np.ndarray], np.ndarray]:
    """The four full recordings in ``order`` (indices into their sorted names), each one's
    positions moved to start where the one before ends (the gripper as recorded): the
    demonstration (channel -> array) and per sample its class index in ``data.classes``."""
    truths = gripper_labels.all_truth(data)
    tasks = sorted(truths)
    parts = [data.channels(tasks[i], CHANNELS) for i in order]
    pos = [parts[0]["position"]]
    for q in parts[1:]:
        pos.append(q["position"] - q["position"][0] + pos[-1][-1])
    demo = {"position": np.concatenate(pos), "gripper_log": np.concatenate([q["gripper_log"] for q in parts])}
    truth = np.concatenate([truths[tasks[i]].labels(data.classes) for i in order])
    return demo, truth


def by_class(seg, classes: Sequence[str]) -> np.ndarray:
    """Per sample the class index of the named sub-task ``seg`` labels it with."""
    return np.array([list(classes).index(seg.names[i].split("#")[0]) for i in seg.labels])
