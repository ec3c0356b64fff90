"""Q4 sanity check: all 20 demos offered (label = demo's class) on the 4 full tasks.
    python research/once_q4.py FEATS ALGO STRIDE"""
import sys; sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np, once, common as C
fs, algo, s = sys.argv[1], sys.argv[2], sys.argv[3]
s = s if s in ("rule", "r100") else int(s)
demos, cls = once.choice_demos(None)
for task in sorted(C.DATA.full_tasks):
    Z, cells, segs = once.run_one(task, demos, cls, fs, algo, s)
    lab = " ".join(f"{C.CLASSES[c]}[{a}:{b}]" for c, a, b in segs)
    acc = f" acc {100*C.overall(Z):.2f}" if task == C.TASK else ""
    print(f"{algo} {fs} s={s} {task[-10:]} T={len(Z)} nseg={len(segs)}: {lab}{acc} | cells {cells/1e6:.1f}M", flush=True)
