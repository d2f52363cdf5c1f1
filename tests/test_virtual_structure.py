import numpy as np

from formation_lib.leader import LeaderProfile, leader_trajectory
from formation_lib.virtual_structure import secondary_target, secondary_target_velocity


def test_node_position_eq1():
    mt = np.array([0.2, -0.1, 0.4])
    p = secondary_target(mt, 0.325, np.deg2rad(120))
    assert np.isclose(np.hypot(*(p - mt[:2])), 0.325)
    assert np.isclose(np.arctan2(p[1] - mt[1], p[0] - mt[0]), 0.4 + np.deg2rad(120))


def test_closed_form_velocity_matches_differentiated_eq1():
    """v_S, beta and omega_S from the closed form equal finite differences of eq. (1)."""
    prof = LeaderProfile(((0.0, 0.1, 0.0), (2.0, 0.15, 0.3), (4.0, 0.05, -0.2)))
    dt = 1e-4
    tr = leader_trajectory(prof, (0.0, 0.0, 0.3), dt, 40000)
    D, phi = 0.325, np.deg2rad(-120)
    nodes = secondary_target(tr.pose, D, phi)
    vel = np.gradient(nodes, dt, axis=0)
    k = slice(100, -100)
    v_s, beta, omega_s = secondary_target_velocity(tr.v, tr.omega, D, phi, tr.dv, tr.domega)
    assert np.allclose(np.hypot(*vel[k].T), v_s[k], atol=2e-5)
    heading = np.unwrap(np.arctan2(vel[:, 1], vel[:, 0]))
    assert np.allclose(heading[k], np.unwrap(tr.pose[:, 2] + beta)[k], atol=1e-3)
    rate = np.gradient(heading, dt)
    smooth = np.abs(np.diff(tr.domega, prepend=0.0)) == 0  # away from the profile's corners
    smooth &= np.convolve(smooth, np.ones(201), "same") == 201
    assert np.allclose(rate[k][smooth[k]], omega_s[k][smooth[k]], atol=1e-3)


def test_straight_leader_gives_parallel_node():
    v_s, beta, omega_s = secondary_target_velocity(0.1, 0.0, 0.3, 1.0)
    assert np.isclose(v_s, 0.1) and beta == 0.0 and omega_s == 0.0
