"""The drive study on a short grid: the default drive keeps C1 where clipping each wheel does not."""

import numpy as np
import pytest

from formation_lib.claims import C1_BOUND
from formation_lib.studies import drives as dr

#: random starts per cell here (the study's table has dr.STARTS)
STARTS = 25
#: C1 must hold in at least this many of the STARTS in every cell
AT_LEAST = 25


@pytest.fixture(scope="module")
def short_study():
    return dr.drive_study(STARTS, drives=("differential", "wheel-clipped"), seed=dr.SEED + 1000)


def test_the_default_drive_keeps_c1_in_every_cell_and_no_body_overlaps(short_study):
    runs = short_study.runs
    exact = runs[(runs["mode"] == "exact") & (runs["drive"] == "differential")]
    assert len(exact) == STARTS * len(dr.SIGMAS) * len(dr.GAINS)
    held = exact.groupby(["sigma", "k_p"])["error"].apply(lambda e: int((e < C1_BOUND).sum()))
    assert held.min() >= AT_LEAST, held[held < AT_LEAST]
    assert not (exact["robot_overlap"] | exact["leader_overlap"]).any()


def test_the_done_when_check(short_study):
    done = dr.done_when(short_study)
    assert len(done) == len(dr.SIGMAS) * len(dr.GAINS)
    assert done["met"].all(), done[~done["met"]]  # issue 20: every cell, the paper's point among them
    assert not dr.done_when(short_study, "wheel-clipped").loc[(0.02, 1.0), "met"]
    with pytest.raises(ValueError, match="^drive must"):
        dr.done_when(short_study, "unicycle")  # not in this study


def test_clipping_each_wheel_breaks_c1_at_low_gain(short_study):
    runs = short_study.runs
    low = runs[(runs["drive"] == "wheel-clipped") & (runs["mode"] == "exact") & (runs["k_p"] == 1.0)]
    low = low[low["sigma"] == 0.02]
    assert (low["error"] >= C1_BOUND).mean() > 0.3  # robots circle their node, 0.2 m off
    assert low["leader_overlap"].any()  # and drive through the leader


def test_cooperative_mode_at_the_paper_point(short_study):
    coop = short_study.runs[
        (short_study.runs["mode"] == "cooperative") & (short_study.runs["drive"] == "differential")
    ]
    assert len(coop) == STARTS and np.all(coop["error"] < 0.01)  # C3's 1 cm bound


def test_tables():
    study = dr.drive_study(2, drives=("differential", "unicycle"), grid=((0.05,), (5.0,)))
    table = dr.drive_table(study)
    assert list(table.columns) == [
        "differential: C1 [%] (95 % CI)",
        "differential: overlaps",
        "unicycle: C1 [%] (95 % CI)",
        "unicycle: overlaps",
    ]
    assert table.iloc[0, 0] == "100.0 (34.2–100.0)"  # 2 of 2: Wilson's interval
    assert list(dr.paper_point_table(study).index) == ["differential", "unicycle"]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"drives": ("tracks",)}, "drive"),
        ({"starts": 0}, "starts"),
        ({"grid": ((0.05,), (-1.0,))}, "k_p"),
        ({"grid": ((0.0,), (5.0,))}, "sigma"),
        ({"grid": (0.05, 5.0, 1.0)}, "grid"),
    ],
)
def test_bad_input(kwargs, name):
    with pytest.raises(ValueError, match=f"^{name} must"):
        dr.drive_study(**kwargs)
