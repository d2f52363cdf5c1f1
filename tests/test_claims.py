"""The paper's claims (section V), as tests on the simulated runs.

"Steady-state error" is the distance error d_S averaged over the last 10 % of the run, for
the worse of the robots.
"""

import numpy as np

from formation_lib import heuristic_ellipse
from formation_lib.sensing import cast_rays


def steady(result):
    return float(result.steady_state_error(0.1).max())


def window(result, t0, t1):
    return (result.t >= t0) & (result.t <= t1)


def test_c1_exact_leader_converges(paper_results):
    r = paper_results["exact"]
    assert steady(r) < 0.005  # 5 mm


def test_c1_orientation_overshoots_on_the_curve_then_returns(paper_results):
    r = paper_results["exact"]
    kf = r.scenario.leader.profile.keyframes
    curve = window(r, kf[1][0], kf[-1][0] + 1.0)  # turn start to 1 s after it ends
    before = window(r, kf[1][0] - 2.0, kf[1][0])  # settled, straight
    overshoot = np.abs(r.e_theta[curve]).max()
    assert overshoot > 0.02  # rad: a visible overshoot while following the curve
    assert overshoot > 10 * np.abs(r.e_theta[before]).max()
    tail = r.t >= r.t[-1] * 0.9
    assert np.abs(r.e_theta[tail]).max() < 0.005  # rad: back near zero


def test_c2_separate_detection_does_not_converge(paper_results):
    sep, coop = steady(paper_results["separate"]), steady(paper_results["cooperative"])
    assert sep >= 2.0 * coop
    assert sep > 0.003  # 3 mm: the separate robots stay visibly off their nodes


def test_c3_cooperative_detection_converges(paper_results):
    assert steady(paper_results["cooperative"]) < 0.01  # 1 cm


def test_c3_error_falls_quickly_after_the_abrupt_change(paper_results):
    r = paper_results["cooperative"]
    t_c = r.change_time()
    assert 1.0 < t_c < r.t[-1] - 5.0
    k = int(np.searchsorted(r.t, t_c))
    at_change = r.d_S[k - 10 : k].max()  # just before the change
    later = r.d_S[window(r, t_c + 4.0, t_c + 5.0)].max()
    assert later < 0.5 * at_change
    # and the ellipse's centre lands near the true leader after t_c
    assert r.estimate_error[window(r, t_c, t_c + 1.0)].min() < 0.002


def test_c4_heuristic_encloses_the_range_data_of_a_run(paper_results):
    """Every ellipse from real range data encloses every point it was built from."""
    r = paper_results["cooperative"]
    sc = r.scenario
    pts = []
    for k in range(0, 400, 2):  # the approach, while points accumulate
        hits, _ = cast_rays(
            r.pose[k],
            sc.robot.radius,
            sc.sensors.directions,
            sc.sensors.max_range,
            r.leader[k],
            sc.leader.side,
        )
        # express in the leader's frame so the points of different samples share a body
        rel = hits.reshape(-1, 2) - r.leader[k, :2]
        c, s = np.cos(r.leader[k, 2]), np.sin(r.leader[k, 2])
        pts.append(np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]]))
        cloud = np.vstack(pts)
        cloud = cloud[np.isfinite(cloud).all(axis=1)]
        if len(cloud) >= 3:
            e = heuristic_ellipse(cloud)
            assert e.contains(cloud).all()
    assert len(cloud) > 50
    # the body is a square of side 0.13 m: the points lie on its boundary
    h = 0.5 * sc.leader.side
    assert np.all(np.abs(cloud) <= h + 1e-9)
