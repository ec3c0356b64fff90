"""Q4: the grasp width of each segment found on the 4 full tasks (exactly once, p+l, s = r100,
the rows of once_q4.csv): the median gripper aperture over the segment's closed samples
(<= 0.0499), in 1e-3 m.   python research/once_q4_width.py   (-> once_q4_width.csv)"""
import csv, re, sys
sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np
import common as C
import pfcs.io as io

with open(__file__.rsplit("/", 1)[0] + "/once_q4.csv") as f:
    rows = [r for r in csv.DictReader(f) if r["algo"] == "once"]
for r in rows:
    g = io.load_fetch_h5(C.H5.format(r["task"]), "gripper")[:, 0]
    widths = []
    for c, a, b in re.findall(r"(\w+)\[(\d+):(\d+)\]", r["segments"]):
        s = g[int(a):int(b)]
        widths.append(f"{c}:{np.median(s[s <= 0.0499]) * 1e3:.2f}")
    print(f"{r['task'][-10:]} closed-median aperture (1e-3) per found segment: {' '.join(widths)}")
