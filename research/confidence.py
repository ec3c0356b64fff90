"""Does Segmentation.confidence flag the wrong segments? Warp once, position + gripper_log,
all 1024 choices of representative on the labelled task: a segment is right when its label
is the true class of most of its samples.   python research/confidence.py"""
import itertools

import numpy as np

import pfcs
from pfcs.channels import combine
from pfcs.experiments.table_setting import TASK
from pfcs.io import load_table_setting

ts = load_table_setting()
ch = ("position", "gripper_log")
demo = ts.channels(TASK, ch)
subs = {s: ts.channels(s, ch) for s in ts.subtasks}
truth = ts.ground_truth[TASK].labels(ts.classes)
stems = {c: sorted(ts.subtasks_of(c)) for c in ts.classes}
right, wrong = [], []
for choice in itertools.product(*(stems[c] for c in ts.classes)):
    seg = pfcs.segment(demo, {c: subs[s] for c, s in zip(ts.classes, choice)})
    for s, conf in zip(seg.segments, seg.confidence):
        major = np.bincount(truth[s.start:s.stop], minlength=len(ts.classes)).argmax()
        (right if major == s.label else wrong).append(conf)
right, wrong = np.array(right), np.array(wrong)
print(f"segments: {len(right)} right, {len(wrong)} wrong")
print(f"confidence, right: median {np.median(right):.2f}, 10th percentile {np.percentile(right, 10):.2f}")
if len(wrong):
    print(f"confidence, wrong: median {np.median(wrong):.2f}, max {wrong.max():.2f}")
for thr in (0.05, 0.1, 0.2):
    flagged_wrong = np.mean(wrong < thr) if len(wrong) else float("nan")
    print(f"confidence < {thr}: {np.mean(right < thr) * 100:.1f}% of right segments, {flagged_wrong * 100:.1f}% of wrong ones")
