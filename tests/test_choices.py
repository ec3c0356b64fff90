"""Every choice of representative on the labelled table-setting task (issue 6's protocol):
the paper's smoothed COS with gaps averages about 50% (the data README's figure), pfcs's
recommended method (warp, each sub-task once, position + log gripper aperture) at least 95%."""

from __future__ import annotations

import pytest

pytest.importorskip("h5py")
pytest.importorskip("scipy")

from pfcs.experiments import choices  # noqa: E402


@pytest.mark.requires_shared
def test_paper_and_pfcs_over_all_1024_choices(shared_dir):
    data = shared_dir / "data" / "table-setting"
    paper, ours = choices.run(["paper: savgol301 COS gaps", "pfcs: warp once, position + gripper_log"], data)
    assert len(paper.overall) == len(ours.overall) == 1024
    assert len(paper.tune) == 256
    mean, lo, hi = paper.summary("all")
    assert 49 < mean < 50 and 10 < lo < 11 and 91 < hi < 92  # README: about 50% (min 11, max 92)
    mean, lo, hi = ours.summary("all")
    assert mean >= 95.0
    assert ours.summary("held")[0] >= 95.0  # held-out choices, not looked at when choosing
    assert ours.all_demos >= 0.95  # all four demonstrations of every class together
    assert "| pfcs: warp once, position + gripper_log |" in choices.format_table([paper, ours])
