"""The paper's claims (section V), as tests on the simulated runs.

"Steady-state error" is the distance error d_S averaged over the last 10 % of the run, for
the worse of the robots. The paper's single runs are checked first; then each claim as a
distribution over random starts (formation_lib.claims), where it holds and where not.
"""

import numpy as np
import pytest

from formation_lib import claims, heuristic_ellipse, scenarios, simulate_many
from formation_lib.sensing import cast_rays
from formation_lib.studies.montecarlo import random_scenarios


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


def test_c2_holds_for_both_robots_on_the_paper_run(paper_results):
    """Neither robot locates the leader on its own (notebook 04): each is at least twice as
    far off as with pooled data (the formation's worse robot more than 3 mm, above)."""
    errors = {mode: paper_results[mode].steady_state_error(0.1) for mode in paper_results}
    c = claims.evaluate(errors["exact"], errors["separate"], errors["cooperative"])
    assert c.c2_both
    assert errors["separate"].min() > 5e-4  # [m] half a millimetre: visibly off, not rounding


def test_c3_cooperative_detection_converges(paper_results):
    assert steady(paper_results["cooperative"]) < 0.01  # 1 cm


def test_c3_error_falls_quickly_after_the_abrupt_change(paper_results):
    r = paper_results["cooperative"]
    t_c = r.change_time()
    turn = r.scenario.leader.profile.keyframes[1][0]  # [s] the leader starts turning
    assert turn <= t_c <= turn + 0.5  # the abrupt change comes as the turn begins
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


# --------------------------------------------------------------------------- distributions

#: Random starts of the claims' distributions: the Monte Carlo study's initial conditions
#: (formation_lib.studies.montecarlo.InitialConditions), the same draws in every mode.
STARTS = 200


@pytest.fixture(scope="module")
def claims_over_starts():
    base = random_scenarios(STARTS, base=scenarios.paper("cooperative"))
    errors = {
        mode: simulate_many([sc.replace(mode=mode) for sc in base], warn=False, reduce=_steady)
        for mode in ("exact", "separate", "cooperative")
    }
    return [
        claims.evaluate(errors["exact"][k], errors["separate"][k], errors["cooperative"][k])
        for k in range(STARTS)
    ]


def _steady(result):
    return result.steady_state_error()


def _share(cs, name):
    return float(np.mean([getattr(c, name) for c in cs]))


def test_c1_holds_from_every_start(claims_over_starts):
    assert _share(claims_over_starts, "c1") == 1.0  # measured: 200 of 200
    assert max(max(c.exact) for c in claims_over_starts) < 0.002  # [m]; measured: at most 0.6 mm


def test_c2_holds_for_the_worse_robot_not_for_both(claims_over_starts):
    """Separate detection leaves the formation off its nodes: the worse robot is at least twice
    as far off as with pooled data in 96 % of starts (192 of 200); for every robot, in 69 % only
    (138 of 200: from the other starts one robot locates the leader alone)."""
    assert _share(claims_over_starts, "c2_worse") >= 0.95
    assert 0.55 <= _share(claims_over_starts, "c2_both") <= 0.85


def test_c3_holds_from_almost_every_start(claims_over_starts):
    assert _share(claims_over_starts, "c3") >= 0.97  # measured: 199 of 200
    worst = sorted(max(c.cooperative) for c in claims_over_starts)
    assert worst[int(0.9 * STARTS)] < 0.002  # [m]; measured: 90 % under 0.9 mm
