"""LASA words with speed changes: each shape in a word resampled by a random factor
0.7..1.4 (linear interpolation; the word is rebuilt by chaining the resampled pieces).
Compares the paper's COS (gaps, fill) with one-stage DTW on velocity (diff) features.

    python research/lasa_speed.py [n_words] [seed]
"""
import sys, time
sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np
import pfcs, pfcs.evaluate as ev
from pfcs.experiments.handwriting import make_words
import dtw, methods as M

n = int(sys.argv[1]) if len(sys.argv) > 1 else 50
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
rng = np.random.default_rng(1000 + seed)
res = {k: [] for k in ("cos gaps", "cos fill", "dtw pos", "dtw vel", "dtw vel (all 6 other demos)")}
from pfcs.datasets import lasa_demos
t0 = time.time()
for w in make_words(n, 3, seed):
    pieces, truth = [], []
    for ci, (c, a, b) in enumerate(zip(w.classes, w.starts, w.stops)):
        P = w.demo[a:b]
        P = M.resample(P, int(round(len(P) * rng.uniform(0.7, 1.4))))
        if pieces: P = P - P[0] + pieces[-1][-1]
        pieces.append(P); truth += [w.names.index(c)] * len(P)
    X = np.vstack(pieces); truth = np.array(truth)
    Y = w.templates
    for mode in ("gaps", "fill"):
        seg = pfcs.segment(X, Y, metric="cos", mode=mode)
        res[f"cos {mode}"].append(np.mean(seg.labels == truth))
    segs, _ = dtw.onestage(X, list(Y.values()))
    res["dtw pos"].append(np.mean(dtw.labels_from(segs, len(X), range(3)) == truth))
    V = np.diff(X, axis=0, prepend=X[:1]); Vy = [np.diff(y, axis=0, prepend=y[:1]) for y in Y.values()]
    s = np.sqrt(np.mean(np.vstack(Vy) ** 2) * 2)
    segs, _ = dtw.onestage(V / s, [v / s for v in Vy])
    res["dtw vel"].append(np.mean(dtw.labels_from(segs, len(X), range(3)) == truth))
    # all other demos of each class (all but the one in the word)
    allY, cls = [], []
    for ci, c in enumerate(w.names):
        used = w.word_demos[w.classes.index(c)]
        for i, d in enumerate(lasa_demos(c)):
            if i != used:
                allY.append(np.diff(d, axis=0, prepend=d[:1]) / s); cls.append(ci)
    segs, _ = dtw.onestage(V / s, allY)
    res["dtw vel (all 6 other demos)"].append(np.mean(dtw.labels_from(segs, len(X), cls) == truth))
for k, v in res.items():
    v = 100 * np.array(v)
    print(f"{k:<30} mean {v.mean():6.2f} min {v.min():6.2f} max {v.max():6.2f}")
print(f"({time.time()-t0:.0f} s, {n} words, seed {seed})")
