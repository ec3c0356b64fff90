"""Study 2: one-stage DTW (research/dtw.py) over channel sets.

Channels are scaled by their RMS spread around their mean, pooled over the templates
given (one number per channel, so a channel in other units changes nothing).

    python research/study_dtw.py CHANNELS [PREP] [subset]
    e.g. python research/study_dtw.py position raw all
"""
import sys, time
sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np
import common as C, methods as M, dtw
import pfcs.io as io

DIMS = dict(velocity=3, position=3, orientation=9, joint_positions=7, gripper=1)


def quantile(X, Ys, o, n):
    """Replace each column by its empirical CDF over the pooled template samples:
    invariant to any increasing transform of the channel (units, offset, scale)."""
    for c in range(o, o + n):
        ref = np.sort(np.concatenate([y[:, c] for y in Ys]))
        f = lambda v: np.searchsorted(ref, v, side="right") / len(ref)
        X[:, c] = f(X[:, c])
        for y in Ys: y[:, c] = f(y[:, c])


def scale(X, Ys, channels):
    """Divide each channel's columns by its pooled RMS spread in the templates
    (suffix ':q' instead: per-column quantile transform)."""
    X = X.copy(); Ys = [y.copy() for y in Ys]
    o = 0
    for ch in channels:
        ch, _, how = ch.partition(":")
        n = DIMS[ch]
        if how == "q":
            quantile(X, Ys, o, n); o += n; continue
        Yc = np.vstack([y[:, o:o + n] for y in Ys])
        s = np.sqrt(((Yc - Yc.mean(0)) ** 2).sum(1).mean())
        X[:, o:o + n] /= s
        for y in Ys: y[:, o:o + n] /= s
        o += n
    return X, Ys


def run(channels, pname="raw", subset="all"):
    chs = channels.split(",")
    X, Yd = M.signals(pname, ",".join(c.partition(":")[0] for c in chs))
    choices = {"all": C.CHOICES, "tune": C.TUNE, "held": C.HELD}[subset]
    accs, pcs = {}, {}
    t0 = time.time()
    for ch in list(choices) + [None]:
        keys = [(c, i) for ci, c in enumerate(C.CLASSES) for i in (range(4) if ch is None else [ch[ci]])]
        Xs, Ys = scale(X, [Yd[k] for k in keys], chs)
        segs, _ = dtw.onestage(Xs, Ys)
        Z = dtw.labels_from(segs, C.T, [C.CLASSES.index(k[0]) for k in keys])
        accs[ch] = C.overall(Z); pcs[ch] = C.per_class(Z)
    return accs, pcs, time.time() - t0


if __name__ == "__main__":
    channels = sys.argv[1]; pname = sys.argv[2] if len(sys.argv) > 2 else "raw"
    subset = sys.argv[3] if len(sys.argv) > 3 else "all"
    accs, pcs, dt = run(channels, pname, subset)
    keys = [k for k in accs if k is not None]
    pc = 100 * np.mean([pcs[k] for k in keys], 0)
    a = 100 * np.array([accs[k] for k in keys])
    msg = f"dtw {pname} {channels:<40} {subset}: mean {a.mean():6.2f} min {a.min():6.2f} max {a.max():6.2f} | all-demos {100*accs[None]:6.2f} | per-class mean " + " ".join(f"{v:5.1f}" for v in pc) + f" | {dt:.0f}s"
    if subset == "all":
        s = C.summarize(accs)
        msg += "\n    " + C.fmt_row(f"dtw {pname} {channels}", s, accs[None])
    print(msg, flush=True)
