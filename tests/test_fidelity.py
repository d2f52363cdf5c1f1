"""Honest information and physical limits: what a robot knows, what its wheels can do, and
where bodies overlap (none of which the paper's ideal model says)."""

import math
import warnings

import numpy as np
import pytest

from formation_lib import (
    CollisionWarning,
    DetectionParams,
    Formation,
    InformationWarning,
    RobotParams,
    scenarios,
    simulate,
)
from formation_lib.bodies import WITH_LEADER, WITH_ROBOT, disc_box_overlap, discs_overlap
from formation_lib.closed_loop import DETECTION, GUESS, TRUTH
from formation_lib.kinematics import wheel_limits
from formation_lib.parameters import GUESS_RADIUS, default_initial_guess

R_R = 0.065  # [m]


def quiet(sc):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(sc)


# --------------------------------------------------------------------------- information


def test_the_default_guess_is_not_the_truth_and_is_seeded():
    sc = scenarios.paper("cooperative")
    g = default_initial_guess(sc)
    off = np.hypot(*(g - np.asarray(sc.leader.start_pose[:2])).T)
    assert np.all((off > 0.0) & (off <= GUESS_RADIUS))
    assert np.array_equal(g, default_initial_guess(sc))  # the same seed: the same guess
    assert not np.array_equal(g, default_initial_guess(sc.replace(seed=1)))
    assert np.array_equal(quiet(sc).guess, g)  # the result records the guess it used


def test_a_robot_that_never_detects_warns_and_differs_from_exact():
    """D = 8 R_R: from its node the leader is out of its beams' reach."""
    far = Formation(D=(8 * R_R, 8 * R_R), phi_deg=(-120.0, 120.0))
    exact = quiet(scenarios.paper("exact", formation=far))
    with pytest.warns(InformationWarning, match=r"robot \d (never detected|saw the leader last)"):
        sep = simulate(scenarios.paper("separate", formation=far))
    assert np.abs(sep.steady_state_error() - exact.steady_state_error()).max() > 1e-3  # [m]
    assert np.isnan(sep.first_detection()).any() or (sep.seen_fraction() == 0.0).any()


def test_current_memory_never_detects_and_says_so():
    """At most two hits a sample in separate mode: n_data >= 3 is never reached."""
    sc = scenarios.paper("separate", duration=10.0, detection=DetectionParams(memory="current"))
    with pytest.warns(InformationWarning, match="never detected the leader"):
        r = simulate(sc)
    assert (r.source == GUESS).all()
    exact = quiet(scenarios.paper("exact", duration=10.0))
    assert not np.array_equal(r.pose, exact.pose)


def test_sources_and_first_detection_are_logged(paper_results):
    assert (paper_results["exact"].source == TRUTH).all()
    r = paper_results["cooperative"]
    first = r.first_detection()
    assert np.all((first > 0.0) & (first < 5.0))  # [s]
    for i in range(r.scenario.n_robots):
        k = int(np.searchsorted(r.t, first[i]))
        assert (r.source[:k, i] == GUESS).all() and (r.source[k:, i] == DETECTION).all()
    assert np.all(r.seen_fraction() == 1.0)


# --------------------------------------------------------------------------- wheels


def test_wheel_limits_cut_each_wheel():
    b, top = 0.0916, 0.405
    assert wheel_limits(0.2, 1.0, b, top) == (0.2, 1.0, False)  # both wheels within reach
    v, w, cut = wheel_limits(0.4, 5.0, b, top)  # the right wheel asks 0.629 m/s, the left 0.171
    assert cut and v < 0.4 and w < 5.0
    assert math.isclose(v + w * b / 2, top) and math.isclose(v - w * b / 2, 0.4 - 5.0 * b / 2)
    assert abs(wheel_limits(0.0, 1e3, b, top)[1]) <= 2 * top / b + 1e-12


def test_paper_runs_turn_within_the_wheel_limit(paper_results):
    for mode, r in paper_results.items():
        bound = r.scenario.robot.max_turn_rate  # 8.84 rad/s for the Khepera III's wheels
        assert np.abs(r.omega).max() <= bound * (1 + 1e-12), mode
        assert r.v.max() <= r.scenario.robot.v_max + 1e-12, mode


def test_the_unicycle_is_kept_and_is_unbounded():
    sc = scenarios.paper("separate")
    r = quiet(sc.replace(robot=RobotParams(drive="unicycle")))
    assert not r.limited.any()
    assert np.abs(r.omega).max() > 5 * sc.robot.max_turn_rate  # estimate jumps: a one-sample spike


# --------------------------------------------------------------------------- bodies


def test_overlap_tests():
    assert discs_overlap(0.0, 0.0, 0.129, 0.0, R_R) and not discs_overlap(0.0, 0.0, 0.131, 0.0, R_R)
    # a disc beside the square's side, and beyond its corner
    assert disc_box_overlap(0.065 + 0.064, 0.0, R_R, 0.0, 0.0, 0.0, 0.065, 0.065)
    assert not disc_box_overlap(0.065 + 0.066, 0.0, R_R, 0.0, 0.0, 0.0, 0.065, 0.065)
    d = 0.064 / math.sqrt(2)
    assert disc_box_overlap(0.065 + d, 0.065 + d, R_R, 0.0, 0.0, 0.0, 0.065, 0.065)
    assert not disc_box_overlap(0.065 + 0.05, 0.065 + 0.05, R_R, 0.0, 0.0, 0.0, 0.065, 0.065)


def test_two_robots_on_one_node_collide_and_say_so():
    sc = scenarios.paper("cooperative", formation=Formation(phi_deg=(120.0, 120.0)))
    with pytest.warns(CollisionWarning, match="overlaps another robot"):
        r = simulate(sc)
    assert (r.collision[-1] & WITH_ROBOT).all()
    table = r.collisions()
    assert set(table["other"]) == {"robot"} and table["last_t"].max() == r.t[-1]


def test_a_robot_through_the_leader_collides(paper_results):
    sc = scenarios.paper("exact", formation=Formation(phi_deg=(60.0, 120.0)))
    with pytest.warns(CollisionWarning, match="overlaps the leader"):
        r = simulate(sc)
    assert (r.collision[:, 0] & WITH_LEADER).any()
    for mode, p in paper_results.items():
        assert not p.collision.any() and p.collisions().empty, mode
