"""What ``metric="warp"`` compares by default: features that do not depend on where a
sub-task was performed, decided from the sub-task templates alone.

Why: between recordings the objects a robot handles, and their places, move (by up to
0.25 m in the table-setting data); handwriting templates are drawn elsewhere on the page.
Absolute positions then say more about *where* a sub-task was recorded than *which* it
is. Its changes (velocity) do not.

**The rule** (per channel; a plain array is one channel):

* a channel in which every template *starts and ends in the same state* -- a gripper that
  is open before every grasp and after every release -- keeps its **level**: where it is
  (how far the gripper closes) is what tells sub-tasks apart;
* any other channel -- a position, whose templates start wherever the previous motion
  ended -- is compared by its **change** from one sample to the next (first differences,
  the first row zero), which is the same wherever the sub-task is performed.

"The same state" means that the spread of the templates' first samples, the spread of
their last samples (root mean square distance to their mean) and the median distance of a
template's last sample to its first are each at most :data:`SAME_START` of the channel's
typical extent within a template (the median over templates of the norm of its per-column
range). The gap this threshold sits in is wide: on the table-setting templates the largest
of the three ratios is 0.0001 for ``gripper_log`` and 0.50 for the position; over the LASA
handwriting shapes 0.53. With a single template nothing can be compared and the channel
is differenced. Positions of templates that all start and end at one home pose keep their
level (the templates then show that where the arm is is consistent).

Each channel is then divided by its spread in the (transformed) templates, as
:func:`pfcs.channels.combine` does, so no weight is chosen. The demonstration being
segmented never enters a decision.
"""

from __future__ import annotations

from typing import List, Sequence, Tuple

import numpy as np

#: A channel whose templates start and end in one state, to this fraction of the
#: channel's extent within a template, keeps its level (see the module docstring).
SAME_START = 0.1
#: The choices of ``segment(..., features=...)`` for ``metric="warp"``.
FEATURES = ("auto", "raw")
LEVEL, CHANGE = "level", "change"


def channel_kind(templates: Sequence[np.ndarray]) -> str:
    """``"level"`` or ``"change"`` for one channel, from its templates alone."""
    templates = [y for y in templates if len(y)]
    if len(templates) < 2:
        return CHANGE
    extents = []
    for y in templates:
        cols = np.ascontiguousarray(y.T)  # reductions along rows of a narrow array are slow in NumPy
        extents.append(float(np.sqrt(((cols.max(axis=1) - cols.min(axis=1)) ** 2).sum())))
    starts = np.array([y[0] for y in templates])
    ends = np.array([y[-1] for y in templates])
    returns = np.sqrt(((ends - starts) ** 2).sum(axis=1))
    same = max(_rms(starts), _rms(ends), _median(returns)) <= SAME_START * _median(np.array(extents))
    return LEVEL if same else CHANGE


def changes(x: np.ndarray) -> np.ndarray:
    """First differences of the rows, the first row zero (the length is kept).

    A NaN or inf at row ``k`` makes row ``k`` non-finite (row 0 too), so the core's error
    still names the row where the bad value is."""
    out = np.empty_like(x)
    if len(x) == 0:
        return out
    out[0] = x[0] - x[0]
    np.subtract(x[1:], x[:-1], out=out[1:])
    return out


def _median(v: np.ndarray) -> float:
    v = sorted(v.tolist())
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def _rms(rows: np.ndarray) -> float:
    """Root mean square distance of the rows to their mean."""
    cols = np.ascontiguousarray(rows.T)
    cols -= cols.mean(axis=1, keepdims=True)
    return float(np.sqrt(np.einsum("ij,ij->", cols, cols) / max(rows.shape[0], 1)))


def _spread(parts: Sequence[np.ndarray]) -> float:
    """:func:`_rms` of the pooled rows, the scale a channel is divided by (1 where it is 0)."""
    s = _rms(np.concatenate(parts))
    return s if s > 0 and np.isfinite(s) else 1.0


def invariant(
    demo: np.ndarray, templates: Sequence[np.ndarray], groups: Sequence[slice]
) -> Tuple[np.ndarray, List[np.ndarray], Tuple[str, ...]]:
    """The demonstration and templates as :func:`channel_kind` decides, channel by channel.

    ``groups`` are the column slices of the channels (one slice covering every column for
    a plain array). Returns the transformed demonstration, templates and each channel's
    kind. With several channels each is divided by its spread in the transformed templates.
    """
    arrays = [demo, *templates]
    if any(a.ndim != 2 or a.shape[1] != demo.shape[1] for a in arrays):
        return demo, list(templates), ()  # the core names what is wrong
    kinds = tuple(channel_kind([y[:, g] for y in templates]) for g in groups)
    if len(groups) == 1 and kinds[0] == CHANGE:
        return changes(demo), [changes(y) for y in templates], kinds
    x_parts, y_parts = [], [[] for _ in templates]
    for g, kind in zip(groups, kinds):
        f = changes if kind == CHANGE else (lambda a: a)
        ys = [f(y[:, g]) for y in templates]
        scale = _spread(ys) if len(groups) > 1 else 1.0
        x_parts.append(f(demo[:, g]) / scale)
        for parts, y in zip(y_parts, ys):
            parts.append(y / scale)
    return np.hstack(x_parts), [np.hstack(p) for p in y_parts], kinds
