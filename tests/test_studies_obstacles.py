"""The obstacle studies: ref. [25]'s claim over seeded cluttered worlds, the segmentation's
score, one ellipse or many on shapes whose answer is known, and the figures at short sizes.

Measured on the study's first 200 worlds (seeds 0-199, the paper's cooperative run, 10
obstacles each), elliptic / circular cycle, one ellipse per object: median extra path per
robot 0.36 / 0.62 mm (over every robot; most never avoid); among the 179 robots that avoided
with both cycles the elliptic path is the shorter for 70 % (medians 33 / 40 mm); worlds
collision-free 100 % / 100 %; no mislabelled point; the object count equals the struck
obstacles' gap groups in 99 % of the worlds; median centre error 9.3 mm. The thresholds below
leave a margin on each."""

import math

import matplotlib.pyplot as plt
import numpy as np
import pytest

from formation_lib import scenarios, simulate
from formation_lib.parameters import GUESS_RADIUS
from formation_lib.studies import SerialExecutor
from formation_lib.studies import obstacles as ob
from formation_lib.studies.figures import StudySizes
from formation_lib.world import Circle, World

WORLDS = 200  # seeded worlds of the headline test (about 8 s on two cores)
# the share of the robots avoiding with both for which the elliptic path is the shorter lies
# in this band: neither cycle is shorter for most (48 % measured; 70 % before the brake)
SHARE_SHORTER = (0.4, 0.6)
SAFE = 0.97  # least elliptic collision-free rate (100 %)
SAFETY_TOLERANCE = 0.02  # elliptic at least circular's rate minus this ("equal safety")
GROUPS_MATCH = 0.93  # worlds whose object count is the gap groups' of the struck obstacles (99 %)
CENTRE = 0.02  # [m] median centre error of a struck obstacle's nearest ellipse (9.3 mm)
DISC_AREA = 1e-3  # relative error of the grid estimate of a grown disc's area (0.07 %)
BAR_GAIN = 0.6  # "many" keeps the whole bar's lost space under this share of one's (0.47)


@pytest.fixture(scope="module")
def study():
    return ob.obstacle_study(WORLDS, variants=(("elliptic", "one"), ("circular", "one")))


def test_elliptic_loses_less_path_at_equal_safety(study):
    row = ob.headline(study).loc["one"]
    assert row["worlds"] == WORLDS
    assert row["elliptic extra path median [mm]"] < row["circular extra path median [mm]"]
    assert row["robots avoiding with both"] >= 0.25 * 2 * WORLDS  # the claim is tested on many robots
    low, high = SHARE_SHORTER
    assert 100.0 * low <= row["elliptic shorter [%]"] <= 100.0 * high
    # and over those robots the elliptic cycle's median extra path is the longer (136 against
    # 82 mm measured), though the median over all robots is the shorter (0.6 against 0.9 mm)
    assert row["elliptic, those [mm]"] > row["circular, those [mm]"]
    ell, cir = row["elliptic collision-free [%]"] / 100.0, row["circular collision-free [%]"] / 100.0
    assert ell >= SAFE
    assert ell >= cir - SAFETY_TOLERANCE
    assert row["holds"]


def test_segmentation_score_in_worlds_clear_of_the_gate(study):
    """Obstacles 0.3 m from the leader's path (the gate, 0.2 m, plus the guess's 0.1 m): the
    segmentation never mistakes an obstacle for the leader nor the leader for an obstacle."""
    assert ob.KEEP_CLEAR >= scenarios.paper().avoidance.gate + GUESS_RADIUS - 1e-12
    runs = study.runs[study.runs["variant"] != ob.FREE]
    assert runs["mislabelled"].sum() == 0
    worlds = study.worlds[study.worlds["variant"] != ob.FREE]
    assert (worlds["struck"] > 0).all()  # every world's obstacles are seen
    assert (worlds["objects"] == worlds["groups"]).mean() >= GROUPS_MATCH
    assert study.centres["centre_error"].median() < CENTRE
    table = ob.obstacle_table(study)
    assert table.loc[ob.FREE, "collision-free [%]"] == 100.0 and table.loc[ob.FREE, "avoided [%]"] == 0.0


def test_an_obstacle_within_the_gate_is_mislabelled():
    """The score can fail: a post 0.16 m beside the leader's path is within the gate."""
    world = World((Circle(0.6, -0.16, 0.03),))
    r = simulate(scenarios.paper("cooperative", duration=12.0, world=world), warn=False)
    assert r.mislabelled.sum() > 0


def test_free_space_of_a_disc_is_exact_to_the_grid():
    disc = (Circle(0.0, 0.0, 0.1),)
    c = 0.095
    ell = ob.object_ellipses(ob.boundary_points(disc), "one", c)
    fs = ob.free_space(ell, disc, c)
    assert abs(fs.grown_object / (math.pi * (0.1 + c) ** 2) - 1.0) < DISC_AREA
    assert fs.lost < DISC_AREA * fs.grown_object and fs.uncovered < DISC_AREA * fs.grown_object


def test_one_or_many_where_the_answer_is_known():
    c = 0.095
    disc = (Circle(0.3, -0.2, 0.1),)
    assert len(ob.object_ellipses(ob.boundary_points(disc), "many", c)) == 1  # a disc is one part
    for kind in ob.OBJECT_KINDS:
        shapes = ob.object_shapes(kind)
        pts = ob.boundary_points(shapes)
        one, many = (ob.free_space(ob.object_ellipses(pts, e, c), shapes, c) for e in ("one", "many"))
        assert many.lost <= one.lost + 1e-9  # many never loses more than one
        assert one.uncovered == 0.0 and many.uncovered == 0.0  # seen whole, every ellipse set encloses it
    bar = ob.object_shapes("bar")
    pts = ob.boundary_points(bar)
    parts = ob.object_ellipses(pts, "many", c)
    assert len(parts) == 2
    assert (
        ob.free_space(parts, bar, c).lost
        < BAR_GAIN * ob.free_space(ob.object_ellipses(pts, "one", c), bar, c).lost
    )
    with pytest.raises(ValueError, match="kind must be one of"):
        ob.object_shapes("T")


def test_the_l_is_one_object_of_two_touching_rectangles():
    shapes = ob.object_shapes("L")
    assert len(shapes) == 2
    assert ob.gap_groups(shapes, scenarios.paper().avoidance.gap) == 1


def test_figures_at_short_sizes():
    sizes = StudySizes.short()
    short = ob.obstacle_study(
        sizes.obstacle_worlds, base=scenarios.paper(duration=sizes.duration), executor=SerialExecutor()
    )
    assert len(short.runs) == sizes.obstacle_worlds * (1 + len(ob.VARIANTS)) * 2
    assert set(short.variants) == {ob.variant_name(*v) for v in ob.VARIANTS}
    fig = ob.plot_obstacle_study(short)
    assert len(fig.axes) == 4
    plt.close(fig)
    many = ob.many_ellipses_study(orientations=ob.ORIENTATIONS[: sizes.many_orientations])
    assert len(many.runs) == len(ob.OBJECT_KINDS) * len(ob.INSETS) * 2
    assert set(ob.many_ellipses_table(many).index.get_level_values("kind")) == set(ob.OBJECT_KINDS)
    fig = ob.plot_many_ellipses(many)
    assert len(fig.axes) == len(ob.OBJECT_KINDS) + 1
    plt.close(fig)
    runs = ob.corridor_runs(variants=(("elliptic", "one"),))
    result = runs["elliptic/one"]
    assert (result.controller == 1).any()  # the corridor's obstacles lie on the node rows
    episodes = ob.avoidance_episodes(result)
    assert len(episodes) and (episodes["end"] >= episodes["start"]).all()
    for fig in (ob.plot_corridor(result), ob.plot_corridor_errors(result)):
        assert fig.axes
        plt.close(fig)
    assert set(ob.corridor_table(runs).index.get_level_values("variant")) == {ob.FREE, "elliptic/one"}


def test_time_to_cross_and_path_in_the_free_run():
    r = simulate(scenarios.paper("cooperative"), warn=False)
    cross = ob.cross_times(r)
    assert np.all(cross < 3.0)  # the approach: within 5 cm of the nodes after 1.6 s, for good
    assert np.all(r.d_S[r.t >= cross.max()] <= ob.NEAR_NODE)
    assert np.all(ob.path_lengths(r) > 3.0)


def test_bad_input():
    with pytest.raises(ValueError, match="n_worlds"):
        ob.obstacle_study(0)
    with pytest.raises(ValueError, match="cycle must be one of"):
        ob.obstacle_study(1, variants=(("square", "one"),))
    with pytest.raises(ValueError, match="variants must be"):
        ob.obstacle_study(1, variants=("elliptic",))


def test_the_hard_worlds_are_scored_for_both_cycles():
    """25 hard worlds (20 obstacles up to 15 cm, 0.2 m from the leader's path), both cycles:
    the tables the study writes, and the goal on these seeds (the full study, 1000 worlds, is
    ``data/study_hard_worlds.md``). Before the brake and the free heading, 3 of the first 25
    worlds (0, 14 and 22) ended in overlaps of up to 61 mm with the elliptic cycle."""
    hard = ob.hard_world_study(25)
    assert len(hard.worlds) == 50 and set(hard.worlds["cycle"]) == {"elliptic", "circular"}
    table = ob.hard_world_table(hard)
    assert (table["worlds"] == 25).all() and (table["CI low [%]"] <= table["collision-free [%]"]).all()
    assert (table["deepest overlap [mm]"] >= 0).all()
    comparison = ob.hard_world_comparison(hard)
    assert comparison["safer"].iloc[0] in ("elliptic", "circular", "neither")
    # the goal: at least 99 % of the worlds collision-free (here at most one of 25 with an
    # overlap, measured: none) and no overlap deeper than 5 mm
    assert (hard.worlds.groupby("cycle")["collision_free"].sum() >= 24).all()
    assert hard.worlds["min_clearance"].min() > -ob.OVERLAP_GOAL
