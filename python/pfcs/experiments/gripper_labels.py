"""Ground truth for the table-setting tasks without a published one, from the gripper signal.

The authors published the segmentation of one full task (1730997119). The other three
(1730997530, 1730997735, 1730997956) are labelled here by a rule that reads only the
recorded gripper and the end-effector path, never a segmentation method's output:

1. **Cycles.** A grasp-release cycle is a maximal run of samples with the gripper aperture
   below :data:`pfcs.io.GRIPPER_CLOSED_THRESHOLD` (not fully open). A cycle that carries
   the gripper less than :data:`MIN_CARRY` metres from grasp to release is a re-grasp (the
   object was not moved) and belongs to the next cycle's sub-task.
2. **Boundaries.** A sub-task ends between the release (the aperture fully open again) and
   the arm's departure from the release point (the first sample :data:`DEPARTURE` metres
   away from it): the boundary is their midpoint. The first sub-task starts at sample 0,
   the last runs to the end. On 1730997119 this rule agrees with the published boundaries
   on 98.9% of the samples (the release alone: 97.5%, the departure alone: 98.0%).
3. **Classes.** Each cycle is described by its grasp width (log of the median aperture
   while closed) and the displacement it carries the object in the table plane (x, y from
   grasp to release). The 20 sub-task recordings are one cycle each with a known class;
   every feature is divided by its spread over them, and each cycle of a full task is
   assigned a class by the one-to-one assignment (each class once, as the task places
   five objects) with the least total distance to the class means (Hungarian algorithm).
   These two features classify all 20 sub-task cycles right when each is left out in turn
   (nearest class mean); grasp width alone 11 of 20, width and grasp height 18 of 20.

The labels are shipped as data (``table_setting_labels.json`` beside this module, with
each cycle's evidence and the margin of the assignment); :func:`derive` recomputes them
from the recordings and a test checks that they are the same.

``python -m pfcs.experiments.gripper_labels [--data DIR] [--json FILE]`` prints them.
"""

from __future__ import annotations

import argparse
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .. import io

#: A cycle carrying the gripper less than this (metres) from grasp to release is a re-grasp.
MIN_CARRY = 0.05
#: The arm has left the release point once it is this far (metres) from it.
DEPARTURE = 0.005
#: The shipped labels.
LABELS_FILE = Path(__file__).with_name("table_setting_labels.json")
#: Full tasks labelled by this rule (the fourth has the authors' published ground truth).
DERIVED_TASKS = (
    "fetch_recorded_demo_1730997530",
    "fetch_recorded_demo_1730997735",
    "fetch_recorded_demo_1730997956",
)


@dataclass(frozen=True)
class Cycle:
    """One grasp-release cycle: closed over ``grasp .. release - 1``."""

    grasp: int
    release: int
    width: float  # median aperture while closed, metres
    carry: Tuple[float, float, float]  # end-effector displacement grasp -> release, metres

    def features(self) -> np.ndarray:
        return np.array([np.log(max(self.width, io.GRIPPER_LOG_FLOOR)), self.carry[0], self.carry[1]])


def cycles(position: np.ndarray, aperture: np.ndarray) -> List[Cycle]:
    """Every grasp-release cycle of a recording, re-grasps included."""
    closed = np.asarray(aperture).ravel() < io.GRIPPER_CLOSED_THRESHOLD
    edges = np.flatnonzero(np.diff(closed.astype(np.int8))) + 1
    bounds = np.r_[0, edges, len(closed)]
    out = []
    for a, z in zip(bounds[:-1], bounds[1:]):
        if closed[a]:
            carry = position[z - 1] - position[a]
            out.append(Cycle(int(a), int(z), float(np.median(aperture[a:z])), tuple(float(c) for c in carry)))
    return out


def moved(cs: Sequence[Cycle]) -> List[Cycle]:
    """The cycles that moved an object (re-grasps dropped)."""
    return [c for c in cs if float(np.linalg.norm(c.carry)) >= MIN_CARRY]


def boundary(position: np.ndarray, release: int) -> int:
    """Midpoint of the release and the arm's departure from the release point."""
    away = np.linalg.norm(position[release:] - position[release], axis=1) > DEPARTURE
    depart = release + int(np.argmax(away)) if away.any() else len(position)
    return (release + depart) // 2


def _load(data: io.TableSetting, stem: str) -> Tuple[np.ndarray, np.ndarray]:
    d = io.load_channels(data.data_dir / "h5" / f"{stem}.h5", ["position", "gripper"])
    return np.asarray(d["position"]), np.asarray(d["gripper"])[:, 0]


def class_means(data: io.TableSetting) -> Tuple[Dict[str, np.ndarray], np.ndarray]:
    """Per class the mean cycle features of its sub-task recordings, and the features' spread."""
    feats: Dict[str, List[np.ndarray]] = {c: [] for c in data.classes}
    for stem, cls in data.subtask_class.items():
        cs = moved(cycles(*_load(data, stem)))
        if len(cs) != 1:
            raise ValueError(f"sub-task {stem} has {len(cs)} grasp-release cycles, expected 1")
        feats[cls].append(cs[0].features())
    every = np.array([f for fs in feats.values() for f in fs])
    return {c: np.mean(fs, axis=0) for c, fs in feats.items()}, every.std(axis=0)


def derive(data: Optional[io.TableSetting] = None, stems: Sequence[str] = DERIVED_TASKS) -> dict:
    """The labels of ``stems`` by the rule above, with their evidence (a JSON-ready dict)."""
    from scipy.optimize import linear_sum_assignment

    data = data or io.load_table_setting()
    means, spread = class_means(data)
    classes = list(data.classes)
    out = {}
    for stem in stems:
        position, aperture = _load(data, stem)
        cs = moved(cycles(position, aperture))
        if len(cs) != len(classes):
            raise ValueError(f"{stem} has {len(cs)} object-moving cycles, expected {len(classes)}")
        cost = np.array([[np.linalg.norm((c.features() - means[k]) / spread) for k in classes] for c in cs])
        rows, cols = linear_sum_assignment(cost)
        totals = sorted(float(sum(cost[i, j] for i, j in enumerate(p))) for p in itertools.permutations(range(len(classes))))
        starts = [0] + [boundary(position, c.release) for c in cs[:-1]]
        out[stem] = {
            "n_samples": int(len(position)),
            "starts": starts,
            "classes": [classes[j] for j in cols],
            "assignment_cost": round(totals[0], 4),
            "runner_up_cost": round(totals[1], 4),
            "cycles": [
                {
                    "grasp": c.grasp,
                    "release": c.release,
                    "width_mm": round(1e3 * c.width, 4),
                    "carry_m": [round(v, 4) for v in c.carry],
                    "class": classes[j],
                    "distance": {k: round(float(cost[i, n]), 3) for n, k in enumerate(classes)},
                }
                for i, (c, j) in enumerate(zip(cs, cols))
            ],
        }
    return out


def shipped() -> Dict[str, io.GroundTruth]:
    """The shipped labels as :class:`pfcs.io.GroundTruth` per full-task stem."""
    raw = json.loads(LABELS_FILE.read_text())["tasks"]
    return {stem: io.GroundTruth(tuple(v["starts"]), tuple(v["classes"]), v["n_samples"]) for stem, v in raw.items()}


def all_truth(data: io.TableSetting) -> Dict[str, io.GroundTruth]:
    """Every full task's ground truth: the authors' where published, else the shipped labels."""
    return {**shipped(), **data.ground_truth}


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m pfcs.experiments.gripper_labels", description=__doc__.split("\n\n")[0])
    p.add_argument("--data", default=None, help="the data/table-setting directory (default: found as load_table_setting does)")
    p.add_argument("--json", default=None, help="write the labels with their evidence to this file")
    args = p.parse_args(argv)
    data = io.load_table_setting(args.data)
    labels = derive(data)
    for stem, v in labels.items():
        print(stem, " ".join(f"{c}@{s}" for c, s in zip(v["classes"], v["starts"])),
              f"(assignment cost {v['assignment_cost']}, next best {v['runner_up_cost']})")
    if args.json:
        doc = {
            "provenance": "python -m pfcs.experiments.gripper_labels --json FILE; rule: "
            "pfcs/experiments/gripper_labels.py (grasp-release cycles of the recorded gripper, "
            "boundaries midway between release and departure, classes by grasp width and carried "
            "x-y displacement against the 20 sub-task recordings, one-to-one assignment)",
            "tasks": labels,
        }
        Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
