"""Per choice, the default call's time on 1730997119 (best of 5 each, the 64 choices of
benches/warp_speed.py), written to a JSON list; compare two builds:

    RAYON_NUM_THREADS=1 python research/speed_per_choice.py new.json
    RAYON_NUM_THREADS=1 PYTHONPATH=<other build>/python python research/speed_per_choice.py old.json
"""
import itertools, time, sys, json, numpy as np, pfcs
from pfcs.io import load_table_setting
ts = load_table_setting(); classes = ts.classes
stems = {c: sorted(ts.subtasks_of(c)) for c in classes}
chans = ("position", "gripper_log")
demo_c = ts.channels("fetch_recorded_demo_1730997119", chans)
subs_c = {s: ts.channels(s, chans) for s in ts.subtasks}
out = []
for ch in list(itertools.product(*(stems[c] for c in classes)))[::16]:
    sub = {c: subs_c[s] for c, s in zip(classes, ch)}
    best = 1e9
    for _ in range(5):
        t = time.perf_counter(); pfcs.segment(demo_c, sub); best = min(best, time.perf_counter() - t)
    out.append(best * 1e3)
json.dump(out, open(sys.argv[1], "w"))
print(np.median(out))
