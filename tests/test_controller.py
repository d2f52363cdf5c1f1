import math
import warnings

import numpy as np
import pytest

from formation_lib import (
    FeasibilityWarning,
    LeaderParams,
    LeaderProfile,
    check_feasibility,
    scenarios,
    simulate,
)
from formation_lib.controller import D_S_MIN, facing_speed, setpoint, speed, turn_rate


def test_speed_eq16_limits():
    assert np.isclose(speed(0.0, 0.1, 0.4, 0.05), 0.1)  # at the node: the node's speed
    assert np.isclose(speed(1.0, 0.1, 0.4, 0.05), 0.4)  # far away: v_max


def test_setpoint_keeps_bearing_constant():
    """Eq. (13): with theta = theta_SP the line of sight does not rotate (Gamma' = 0)."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        tgt = rng.uniform(-1, 1, 2)
        v_s, th_s = rng.uniform(0, 0.3), rng.uniform(-np.pi, np.pi)
        v = rng.uniform(0.3, 0.4)
        sp, sat = setpoint(tgt[0], tgt[1], v_s, th_s, v)
        assert not sat
        gamma = np.arctan2(tgt[1], tgt[0])
        rel_vel = v_s * np.array([np.cos(th_s), np.sin(th_s)]) - v * np.array([np.cos(sp), np.sin(sp)])
        # eq. (12): bearing rate is the cross product of line of sight and relative velocity
        assert abs(np.cos(gamma) * rel_vel[1] - np.sin(gamma) * rel_vel[0]) < 1e-12
        # and the robot closes in (eq. 10 negative) since v >= v_s
        assert np.cos(gamma) * rel_vel[0] + np.sin(gamma) * rel_vel[1] <= 1e-12


def test_setpoint_at_the_target_is_the_target_heading():
    sp, sat = setpoint(0.0, D_S_MIN / 10, 0.1, 0.7, 0.1)
    assert np.isclose(sp, 0.7) and not sat


def test_setpoint_saturates_when_target_is_faster():
    sp, sat = setpoint(1.0, 0.0, 0.5, np.pi / 2, 0.4)
    assert sat
    assert np.isclose(sp, np.pi / 2)  # at right angles to the line of sight, the best it can do


def test_setpoint_is_wrapped():
    sp, _ = setpoint(-1.0, -1e-9, 0.0, 0.0, 0.4)
    assert -np.pi <= sp < np.pi


def test_turn_rate_feed_forward_uses_own_rotation():
    # The set-point is fixed in the world; the robot turned by omega_prev dt, so locally the
    # set-point moved by -omega_prev dt: the world-frame rate (eq. 19) is zero.
    w = turn_rate(0.5 - 0.02, 0.5, 2.0, 0.01, 5.0)
    assert np.isclose(w, 5.0 * 0.48)
    first = turn_rate(0.3, np.nan, 0.0, 0.01, 5.0)
    assert np.isclose(first, 1.5)


def test_infeasible_formation_is_reported_and_warned():
    fast = LeaderParams(profile=LeaderProfile(((0.0, 0.5, 0.0),)))
    sc = scenarios.paper("exact", leader=fast, duration=1.0)
    feas = check_feasibility(sc)
    assert not feas.feasible and np.isclose(feas.excess, 0.1)
    with pytest.warns(FeasibilityWarning, match="over v_max"):
        r = simulate(sc)
    # the nodes outrun the robots: they fall behind at about v_S - v_max = 0.1 m/s
    assert np.all(r.d_S[-1] > r.d_S[50] + 0.04)


def test_paper_scenario_is_feasible_and_silent():
    assert check_feasibility(scenarios.paper()).feasible
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(scenarios.paper("exact", duration=1.0))


def test_facing_speed_drives_only_as_far_as_the_robot_faces_its_set_point():
    assert facing_speed(0.2, 0.0) == 0.2
    assert facing_speed(0.2, math.pi / 3) == pytest.approx(0.1)
    assert facing_speed(0.2, 2.0) == 0.0 and facing_speed(0.2, -math.pi) == 0.0  # turned away: stop
