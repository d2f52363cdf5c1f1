"""The library's closed forms against the SymPy derivation of formation_lib.derivation.

The derivation starts from the kinematics, eqs. (2)-(4), and eq. (1); the library's
set-point (eqs. 14-15 in the local frame) and the secondary target's speed, heading and turn
rate must equal the lambdified results on random inputs, to rounding.
"""

import numpy as np
import pytest
import sympy as sp

from formation_lib import derivation as dv
from formation_lib.controller import setpoint
from formation_lib.kinematics import wrap_angle
from formation_lib.virtual_structure import secondary_target_velocity

N = 2000  # random cases per comparison
ATOL = 1e-10  # [rad] or [m/s]: rounding of float64 through a few trigonometric calls


@pytest.fixture
def rng():
    return np.random.default_rng(20240611)


def test_printed_eqs_10_and_12_agree_with_the_derivation():
    assert dv.distance_rate().agrees
    assert dv.bearing_rate().agrees


def test_printed_eq_11_lacks_the_derivative():
    printed, chain_rule, agrees = dv.printed_eq11()
    assert not agrees  # r / (1 + r^2) is not the bearing's rate
    r = dv.r_yx
    assert sp.simplify(chain_rule - r.diff(dv.t) / (1 + r**2)) == 0  # r' / (1 + r^2) is
    assert sp.simplify(printed - r / (1 + r**2)) == 0


def test_approach_law_solves_its_equation():
    a = dv.approach()
    d = a.solution
    assert sp.simplify(d.diff(dv.t) - a.leading_term.subs(dv.d_S, d)) == 0
    assert sp.simplify(d.subs(dv.t, dv.t1) - dv.d1) == 0
    # and the leading term is that of eq. (16) behind the node
    assert sp.simplify(a.leading_term + (dv.v_max - dv.v_S) * dv.d_S**2 / dv.sigma**2) == 0


def test_printed_eqs_14_and_15_agree_with_the_derivation():
    assert dv.derive_setpoint().agrees == (True, True)


def _setpoint_cases(rng):
    xy = rng.uniform(-1.0, 1.0, (N, 2))
    v = rng.uniform(0.05, 0.4, N)
    v_s = v * rng.uniform(0.0, 1.0, N)  # the paper's v_S <= v_i: eq. (14) is defined
    theta_s = rng.uniform(-np.pi, np.pi, N)
    return xy, v_s, theta_s, v


def test_library_setpoint_is_the_derived_one(rng):
    xy, v_s, theta_s, v = _setpoint_cases(rng)
    lib, saturated = np.vectorize(setpoint)(xy[:, 0], xy[:, 1], v_s, theta_s, v)
    sym = dv.setpoint_function()(xy[:, 0], xy[:, 1], v_s, theta_s, v)
    assert not saturated.any()
    assert np.abs(wrap_angle(lib - sym)).max() < ATOL


def test_library_setpoint_holds_the_bearing_and_closes_in(rng):
    """At the library's set-point the derived eq. (12) vanishes and eq. (10) is negative."""
    xy, v_s, theta_s, v = _setpoint_cases(rng)
    sp_lib, _ = np.vectorize(setpoint)(xy[:, 0], xy[:, 1], v_s, theta_s, v)
    args = (xy[:, 0], xy[:, 1], v_s, theta_s, v, sp_lib)
    d = np.hypot(xy[:, 0], xy[:, 1])
    assert np.abs(dv.bearing_rate_function()(*args) * d).max() < ATOL  # [m/s]
    assert dv.distance_rate_function()(*args).max() <= ATOL


def test_secondary_target_velocity_is_the_derived_one(rng):
    v_mt = rng.uniform(0.0, 0.3, N)
    omega_mt = rng.uniform(-1.0, 1.0, N)
    D = rng.uniform(0.05, 1.0, N)
    phi = rng.uniform(-np.pi, np.pi, N)
    dv_mt = rng.uniform(-0.5, 0.5, N)
    domega_mt = rng.uniform(-2.0, 2.0, N)
    theta_mt = rng.uniform(-np.pi, np.pi, N)
    speed, heading, turn = dv.node_motion_functions()
    v_s, beta, omega_s = secondary_target_velocity(v_mt, omega_mt, D, phi, dv_mt, domega_mt)
    moving = speed(v_mt, omega_mt, D, phi) > 1e-3  # the heading is undefined at rest
    assert moving.mean() > 0.99
    assert np.abs(v_s - speed(v_mt, omega_mt, D, phi)).max() < ATOL
    world = heading(v_mt, omega_mt, D, phi, theta_mt)
    assert np.abs(wrap_angle(theta_mt + beta - world)[moving]).max() < ATOL
    rate = turn(v_mt, omega_mt, D, phi, dv_mt, domega_mt)
    # omega_S grows like 1/v_S^2 near rest; compare relative to the rate's size there
    assert np.abs((omega_s - rate) / np.maximum(1.0, np.abs(rate)))[moving].max() < 1e-8


def test_robots_close_in_like_the_derived_approach_law(paper_results):
    """On the first straight stretch d_S follows d_1 / (1 + c d_1 (t - t_1)), c = (v_max - v_S) / sigma^2."""
    r = paper_results["exact"]
    sc = r.scenario
    law = dv.approach_function()
    keyframes = sc.leader.profile.keyframes
    t1, t_end = 3.0, keyframes[1][0]  # settled in heading .. the curve begins
    v_leader, omega_leader = keyframes[0][1:]
    assert omega_leader == 0.0  # a straight stretch
    k1 = int(np.searchsorted(r.t, t1))
    later = (r.t > t1 + 0.5) & (r.t <= t_end)
    for i in range(sc.n_robots):
        v_s, _, _ = secondary_target_velocity(v_leader, 0.0, sc.formation.D[i], sc.formation.phi[i])
        predicted = law(r.t[later], t1, r.d_S[k1, i], sc.robot.v_max, v_s, sc.controller.sigma)
        assert np.abs(r.d_S[later, i] / predicted - 1.0).max() < 0.15  # within 15 %
