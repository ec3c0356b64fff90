"""Figure: full task (x, y, z, gripper) with ground truth, and the 20 sub-task demos."""
import sys; sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np, matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
import common as C, pfcs.io as io
fig, ax = plt.subplots(6, 1, figsize=(16, 16))
X = C.X_RAW; g = io.load_fetch_h5(C.H5.format(C.TASK), "gripper")[:, 0]
for d in range(3): ax[0].plot(X[:, d], label="xyz"[d])
ax[0].plot(g * 10 + 0.5, "k", label="grip*10+.5")
for s in C.GT.starts: ax[0].axvline(s, color="r")
ax[0].legend(); ax[0].set_title("full task 1730997119")
for ci, c in enumerate(C.CLASSES):
    off = 0
    for i, d in enumerate(C.DEMOS[c]):
        Y = C.DATA.subtasks[d]; gy = io.load_fetch_h5(C.H5.format(d), "gripper")[:, 0]
        tt = np.arange(len(Y)) + off
        for k in range(3): ax[ci + 1].plot(tt, Y[:, k], color="C%d" % k)
        ax[ci + 1].plot(tt, gy * 10 + 0.5, "k")
        ax[ci + 1].axvline(off, color="gray"); off += len(Y)
    a, b = C.GT.starts[ci], (list(C.GT.starts) + [C.T])[ci + 1]
    tt = np.arange(b - a) + off
    for k in range(3): ax[ci + 1].plot(tt, X[a:b, k], color="C%d" % k, ls="--")
    ax[ci + 1].plot(tt, g[a:b] * 10 + 0.5, "k--"); ax[ci + 1].axvline(off, color="r")
    ax[ci + 1].set_title(f"{c}: 4 demos, then (dashed) the GT segment of the full task")
plt.tight_layout(); plt.savefig(__file__.rsplit("/", 1)[0] + "/look.png", dpi=60)
