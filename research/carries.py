"""Per class and recording: grip width, grasp and release points, carry (release - grasp)
and reach (grasp - segment start), from the gripper signal and the labels; the evidence
behind the distance held (docs/beyond.md).

    python research/carries.py
"""
import numpy as np, pfcs
from pfcs import io
from pfcs.experiments import gripper_labels
data = io.load_table_setting()
truths = gripper_labels.all_truth(data)
chans = ("position", "gripper_log")
def summary(d):
    p = d["position"] if isinstance(d, dict) else None
    return p
def arr(demo, name):
    return np.asarray(demo.channels[name]) if hasattr(demo, "channels") else np.asarray(demo[name])
def events(pos, g):
    closed = g < np.log(0.0499) if g.min() < 0 else g < 0.0499
    idx = np.flatnonzero(closed)
    if not len(idx): return None
    a, b = idx[0], idx[-1]
    return pos[0], pos[a], pos[b], pos[-1], float(np.exp(np.median(g[a:b+1])) if g.min()<0 else np.median(g[a:b+1])), len(pos)
rows = []
for c in data.classes:
    for s in sorted(data.subtasks_of(c)):
        d = data.channels(s, chans)
        rows.append(("tmpl", s[-4:], c) + events(arr(d,"position"), arr(d,"gripper_log")[:,0]))
for task in sorted(truths):
    d = data.channels(task, chans)
    gt = truths[task]
    P, G = arr(d,"position"), arr(d,"gripper_log")[:,0]
    st = list(gt.starts) + [gt.n_samples]
    for j, c in enumerate(gt.classes):
        rows.append((task[-4:], "", c) + events(P[st[j]:st[j+1]], G[st[j]:st[j+1]]))
np.set_printoptions(precision=2, suppress=True)
for r in rows:
    src, s, c, p0, pg, pr, p1, w, n = r
    print(f"{src:5s} {s:4s} {c:6s} n={n:5d} grip={w*1000:5.1f}mm grasp={pg} release={pr} carry={pr-pg} reach={pg-p0} |carry|={np.linalg.norm(pr-pg):.2f} |reach|={np.linalg.norm(pg-p0):.2f}")
