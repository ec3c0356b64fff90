"""At which advance the default's vote over resolutions runs (2026-12-23, fourth session).

The default votes on the order of the chain with the exact chains at 1.5, 2 and 2.5 times
the automatic stride, then runs the chain in that order at each template's own pace
(``pfcs_core::moving_advances``). The vote itself runs at the advance asked for, with the
automatic advance: any speed. This script rebuilds the three candidate rules from public
calls (``pfcs.segment(..., order="exact", stride=..., max_advance=...)``, then the chain in
the voted ``order``), which reproduces the core's default to the digit (rule ``main``):

* ``main``:  the vote at any speed, the chain at the paces (the default);
* ``paces``: the vote at the paces too;
* ``none``:  no vote, the exact chain at the automatic stride (at the paces);
* ``auto``:  the order of the exact chain at the automatic stride at any speed, the chain
  in that order at the paces (the vote's resolutions replaced by the automatic one).

    python research/vote_paces.py table [--rules main,paces,none]
    python research/vote_paces.py handwriting --seeds 4 5 6 [--paths same|any] [--rules ...]

``table``: one demonstration per class, every one of the 1024 choices, on the four
table-setting recordings (labels from the gripper, pfcs.experiments.gripper_labels), and
all demonstrations per class. ``handwriting``: issue 16's words with an unused template
(pfcs.experiments.handwriting.unused_template_words, 40 words a seed).
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

import numpy as np

import pfcs

#: The vote's resolutions, finest first (pfcs_core::VOTE_RESOLUTIONS).
RESOLUTIONS = (1.5, 2.0, 2.5)


def _exact_order(demo, subs, stride, max_advance):
    try:
        seg = pfcs.segment(demo, subs, stride=stride, order="exact", max_advance=max_advance)
    except ValueError:  # too coarse for this demonstration: no vote
        return None
    return tuple(s.name for s in seg.segments)


def voted(demo, subs, max_advance):
    """The majority of the exact chains' orders at RESOLUTIONS (a tie to the finest)."""
    s0 = pfcs.WarpStream(subs).stride  # the automatic stride (pfcs_core::auto_stride)
    keys = [_exact_order(demo, subs, max(1, round(s0 * k)), max_advance) for k in RESOLUTIONS]
    keys = [k for k in keys if k is not None]
    if not keys:
        return None
    count = Counter(keys)
    return next(k for k in keys if count[k] == max(count.values()))


RULES = {
    "main": lambda demo, subs: voted(demo, subs, math.inf),
    "paces": lambda demo, subs: voted(demo, subs, None),
    "none": lambda demo, subs: None,
    "auto": lambda demo, subs: _exact_order(demo, subs, None, math.inf),
}


def segment_by(rule):
    """`pfcs.segment` with the order of `rule` (the defaults otherwise)."""
    order_of = RULES[rule]

    def seg(demo, subs, **kw):
        if kw.get("metric", "warp") != "warp" or "order" in kw:
            return pfcs.segment(demo, subs, **kw)
        order = order_of(demo, subs)
        return pfcs.segment(demo, subs, order="exact" if order is None else list(order), **kw)

    return seg


def table(rules):
    import pfcs.experiments.choices as choices

    for rule in rules:
        choices.segment = segment_by(rule)
        res = choices.run(["pfcs: default, position + gripper_log"])
        one = [100 * np.mean(list(r.overall.values())) for r in res]
        every = [100 * r.all_demos for r in res]
        print(f"{rule:6s} one demo per class {' / '.join(f'{v:.1f}' for v in one)} (mean {np.mean(one):.2f}, "
              f"held-out {np.mean(one[1:]):.2f}); all demos {' / '.join(f'{v:.1f}' for v in every)}", flush=True)


def handwriting(rules, seeds, paths):
    from pfcs.experiments.handwriting import shapes_right, unused_template_words

    for rule in rules:
        seg = segment_by(rule)
        per = [np.mean([shapes_right(w, seg(w.demo, t)) for w, t in unused_template_words(40, s, paths=paths)])
               for s in seeds]
        print(f"{rule:6s} paths={paths} mean {np.mean(per):.4f}  " + " ".join(f"{v:.3f}" for v in per), flush=True)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("what", choices=["table", "handwriting"])
    p.add_argument("--rules", default="main,paces,none,auto")
    p.add_argument("--seeds", type=int, nargs="+", default=[4, 5, 6, 7, 8, 9, 10])
    p.add_argument("--paths", choices=["any", "same"], default="same")
    a = p.parse_args()
    rules = a.rules.split(",")
    table(rules) if a.what == "table" else handwriting(rules, a.seeds, a.paths)
