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

**The distance held**: where a level channel leaves its rest within the templates (a
gripper closing on an object, further from the mean of the templates' first and last
samples than :data:`SAME_START` of its extent), each changed channel gains one column: its
distance from where it was when that began, 0 at rest -- how far the held object has been
carried, which changes alone do not say (a warp may linger on a moving stretch). It weighs
as one more column of its channel. :func:`invariant` then returns more columns than it was
given.

Each channel is then divided by its spread in the (transformed) templates, as
:func:`pfcs.channels.combine` does, so no weight is chosen. The demonstration being
segmented never enters a decision. The rule is computed by the core
(``pfcs_core::invariant``, ``crates/pfcs-core/src/features.rs``), so Rust programs get the
same default (``pfcs_core::WarpSegmenter``).
"""

from __future__ import annotations

from typing import List, Sequence, Tuple

import numpy as np

from . import _pfcs

#: A channel whose templates start and end in one state, to this fraction of the
#: channel's extent within a template, keeps its level (see the module docstring;
#: ``pfcs_core::SAME_STATE``).
SAME_START = 0.1
#: The choices of ``segment(..., features=...)`` for ``metric="warp"``.
FEATURES = ("auto", "raw")
LEVEL, CHANGE = "level", "change"


def channel_kind(templates: Sequence[np.ndarray]) -> str:
    """``"level"`` or ``"change"`` for one channel (``(t, d)`` arrays), from its templates alone."""
    templates = [np.asarray(y, dtype=np.float64) for y in templates]
    if not templates:
        return CHANGE
    return invariant(templates[0], templates, [slice(0, templates[0].shape[1])])[2][0]


def changes(x: np.ndarray) -> np.ndarray:
    """First differences of the rows, the first row ``x[0] - x[0]`` (zero, or NaN where
    ``x[0]`` is not finite, so a bad value's row stays bad); the length is kept."""
    out = np.empty_like(x)
    if len(x):
        out[0] = x[0] - x[0]
        np.subtract(x[1:], x[:-1], out=out[1:])
    return out


def invariant(
    demo: np.ndarray, templates: Sequence[np.ndarray], groups: Sequence[slice]
) -> Tuple[np.ndarray, List[np.ndarray], Tuple[str, ...]]:
    """The demonstration and templates as the rule decides, channel by channel (the core's
    ``pfcs_core::invariant``, which :func:`pfcs.segment` uses).

    ``groups`` are the column slices of the channels (one slice covering every column for
    a plain array). Returns the transformed demonstration, templates and each channel's
    kind. With several channels each is divided by its spread in the transformed templates,
    and where one keeps its level and leaves its rest in the templates, each changed channel
    is followed by one more column, its distance held (see the module docstring).
    """
    x, ys, kinds = _pfcs.invariant(demo, list(templates), [(g.start, g.stop) for g in groups])
    return x, ys, tuple(kinds)
