"""The fast engine (formation_lib.engine) gives the reference loop's results, and its parts
(hull, heuristic ellipse, leader, batch runs) those of their reference twins.

The engines differ only where the compiled code calls the C library's exp, atan2, asin and
hypot while NumPy uses its own vectorised versions, a few units in the last place; the
closed loop must not amplify that. Tolerance: ``TOL`` = 1e-9 on every logged quantity, in
metres or radians (angles compared modulo their period), and on the commands as what they do
over one sample (v dt [m], omega dt [rad]); counts and flags exactly.
"""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from formation_lib import (
    DetectionParams,
    FeasibilityWarning,
    Formation,
    LeaderParams,
    RobotParams,
    SensorParams,
    enclosing,
    engine,
    heuristic_ellipse,
    scenarios,
    simulate,
    simulate_many,
)
from formation_lib import _fast as kernels
from formation_lib.detection import convex_hull
from formation_lib.leader import leader_trajectory

TOL = 1e-9  # [m] or [rad]
FIELDS = ("t", "leader", "pose", "target", "estimate", "d_S", "e_theta", "theta_tilde", "v", "omega")
FIELDS += ("ellipse", "n_points", "saturated")


def assert_same_run(ref, fast):
    dt = ref.scenario.dt
    for name in FIELDS:
        a, b = getattr(ref, name), getattr(fast, name)
        assert a.shape == b.shape and a.dtype == b.dtype, name
        if a.dtype.kind in "bi":
            assert np.array_equal(a, b), name
            continue
        assert np.array_equal(np.isnan(a), np.isnan(b)), f"{name}: NaN in different places"
        diff = np.nan_to_num(b - a)
        if name in ("e_theta", "theta_tilde"):  # wrapped to [-pi, pi)
            diff = (diff + np.pi) % (2 * np.pi) - np.pi
        elif name in ("leader", "pose"):
            diff[..., 2] = (diff[..., 2] + np.pi) % (2 * np.pi) - np.pi
        elif name == "ellipse":  # the major axis's direction, modulo pi
            diff[..., 4] = (diff[..., 4] + 0.5 * np.pi) % np.pi - 0.5 * np.pi
        elif name in ("v", "omega"):
            diff = diff * dt
        worst = float(np.abs(diff).max())
        assert worst <= TOL, f"{name}: engines differ by {worst:.3g}"


def random_poses(seed, n):
    rng = np.random.default_rng(seed)
    poses = np.column_stack(
        [rng.uniform(-0.9, -0.3, n), rng.uniform(-0.6, 0.6, n), rng.uniform(-0.5, 0.5, n)]
    )
    guess = rng.normal(0.0, 0.02, (n, 2))
    return tuple(map(tuple, poses)), tuple(map(tuple, guess))


THREE = Formation(D=(0.325, 0.325, 0.325), phi_deg=(-120.0, 120.0, 180.0))
NOISY = SensorParams(noise_std=0.003, outlier_prob=0.02)
CASES = {
    "exact": scenarios.paper("exact"),
    "separate": scenarios.paper("separate"),
    "cooperative": scenarios.paper("cooperative"),
    "current memory": scenarios.paper(
        "cooperative", duration=10.0, detection=DetectionParams(memory="current")
    ),
    "noise, cooperative": scenarios.paper("cooperative", duration=10.0, sensors=NOISY, seed=3),
    "noise, separate": scenarios.paper("separate", duration=10.0, sensors=NOISY, seed=4),
    "N=3, cooperative": scenarios.paper("cooperative", duration=12.0, formation=THREE),
    "N=3, separate": scenarios.paper("separate", duration=12.0, formation=THREE),
}
# Random starts: seeds whose runs are well conditioned (see test_cases_are_well_conditioned).
# Some starts are not: for seed 1, moving the whole world by 1e-15 m moves the robots by 9 mm
# (an early, nearly tied choice of the farthest pair decides the approach), so no two
# floating-point implementations can agree on it to 1e-9 m, nor the reference with itself.
for _seed in (0, 3, 4):
    _poses, _guess = random_poses(_seed, 2)
    CASES[f"random start {_seed}"] = scenarios.paper(
        "cooperative", duration=10.0, initial_poses=_poses, initial_guess=_guess, seed=_seed
    )


@pytest.mark.parametrize("case", list(CASES))
def test_fast_engine_gives_the_reference_results(case):
    sc = CASES[case]
    assert engine.choose(sc, "auto") == "fast"
    assert_same_run(simulate(sc, engine="reference", warn=False), simulate(sc, engine="fast", warn=False))


@pytest.mark.parametrize("case", [c for c in CASES if c.startswith("random")])
def test_cases_are_well_conditioned(case):
    """A rigid shift of the world by 1e-15 m moves the run by far less than TOL."""
    sc = CASES[case]
    lead = sc.leader
    shifted = sc.replace(
        leader=LeaderParams(side=lead.side, start_pose=(1e-15, 0.0, 0.0), profile=lead.profile),
        initial_poses=tuple((x + 1e-15, y, th) for x, y, th in sc.initial_poses),
        initial_guess=tuple((x + 1e-15, y) for x, y in sc.initial_guess),
    )
    a, b = simulate(sc, warn=False), simulate(shifted, warn=False)
    assert np.abs(b.pose[..., :2] - a.pose[..., :2] - [1e-15, 0.0]).max() <= 0.01 * TOL


def test_same_scenario_same_bits():
    sc = scenarios.paper("cooperative", sensors=NOISY, duration=5.0, seed=11)
    a, b = simulate(sc), simulate(sc)
    for name in FIELDS:
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name


def test_default_is_fast_and_falls_back_to_the_reference(monkeypatch):
    copy = enclosing.METHODS["heuristic"]
    monkeypatch.setitem(enclosing.METHODS, "heuristic-copy", copy.__class__(**{**copy.__dict__, "name": "x"}))
    sc = scenarios.paper("cooperative", duration=1.0, detection=DetectionParams(method="heuristic-copy"))
    assert engine.choose(scenarios.paper("cooperative"), "auto") == "fast"
    assert engine.choose(sc, "auto") == "reference"
    with pytest.raises(ValueError, match="engine 'fast' cannot run this scenario: enclosing method"):
        simulate(sc, engine="fast")
    auto, ref = simulate(sc), simulate(sc, engine="reference")
    for name in FIELDS:
        assert getattr(auto, name).tobytes() == getattr(ref, name).tobytes(), name


def test_without_numba_the_reference_runs_and_says_so(monkeypatch):
    monkeypatch.setattr(engine, "_kernels", False)  # as if numba were not installed
    monkeypatch.setattr(engine, "_told", False)
    sc = scenarios.paper("cooperative", duration=0.5)
    with pytest.warns(RuntimeWarning, match="numba is not installed"):
        r = simulate(sc)
    assert r.pose.tobytes() == simulate(sc, engine="reference").pose.tobytes()
    with pytest.raises(ValueError, match="numba is not installed"):
        simulate(sc, engine="fast")


def test_bad_engine_is_named():
    with pytest.raises(ValueError, match="engine must be one of 'auto', 'fast', 'reference'"):
        simulate(scenarios.paper("exact", duration=0.1), engine="numba")


def test_leader_twin():
    sc = scenarios.paper("cooperative")
    ref = leader_trajectory(sc.leader.profile, sc.leader.start_pose, sc.dt, sc.steps)
    fast = engine.leader_trajectory(sc)
    assert np.allclose(fast.pose, ref.pose, rtol=0.0, atol=1e-12)
    for name in ("t", "v", "omega", "dv", "domega"):
        assert np.array_equal(getattr(fast, name), getattr(ref, name)), name


def test_replayed_detection_is_the_runs_detection():
    """The detection that the benchmark times (P2) is the one inside the closed loop."""
    r = simulate(scenarios.paper("cooperative"))
    replay = engine.DetectionReplay(r.scenario, r.estimate[0, 0])
    est = replay.run(engine.recorded_hits(r), engine.carry_of(engine.leader_trajectory(r.scenario), 0.01))
    assert np.abs(est - r.estimate[:, 0]).max() <= 1e-12  # [m]
    assert replay.hull_size < 200 < r.n_points[-1, 0]  # the store is a small hull of many points


# --------------------------------------------------------------------------- hull and ellipse

coordinates = st.floats(-1.0, 1.0, allow_subnormal=False).map(lambda x: 0.0 if abs(x) < 1e-30 else x)


@st.composite
def point_sets(draw):
    """Random, rounded (ties, duplicates, collinear runs) or on a circle (a large hull)."""
    n = draw(st.integers(3, 120))
    kind = draw(st.sampled_from(["random", "grid", "circle", "square"]))
    if kind == "random":
        p = draw(arrays(np.float64, (n, 2), elements=coordinates))
    elif kind == "grid":
        p = draw(arrays(np.float64, (n, 2), elements=st.integers(-3, 3).map(float)))
    elif kind == "circle":
        th = draw(arrays(np.float64, n, elements=st.floats(0.0, 2 * np.pi, allow_subnormal=False)))
        p = np.column_stack([np.cos(th), np.sin(th)])
    else:  # points on a square's sides, as the robots see the leader
        t = draw(arrays(np.float64, n, elements=coordinates))
        side = draw(arrays(np.int64, n, elements=st.integers(0, 3)))
        p = np.where((side % 2 == 0)[:, None], np.column_stack([t, 1.0 - 2.0 * (side == 2)]), 0.0)
        p = np.where((side % 2 == 1)[:, None], np.column_stack([1.0 - 2.0 * (side == 3), t]), p)
    scale = 10.0 ** draw(st.integers(-3, 3))
    offset = draw(st.sampled_from([0.0, 1.0, 1e3]))
    return p * scale + offset


@settings(max_examples=150, deadline=None)
@given(point_sets())
def test_hull_twin(points):
    assert np.array_equal(kernels.convex_hull(np.ascontiguousarray(points)), convex_hull(points))


@settings(max_examples=150, deadline=None)
@given(point_sets())
def test_hull_and_calipers_give_the_pairwise_ellipse(points):
    """The hull reduction, in O(n log n), against the all-pairs heuristic of section IV-A."""
    ref = heuristic_ellipse(points)
    fast = engine.heuristic_ellipse(points)
    size = ref.a + np.abs(points).max()
    assert np.allclose(fast.center, ref.center, rtol=0.0, atol=1e-12 * size)  # the same pair
    assert np.isclose(fast.a, ref.a, rtol=1e-9, atol=1e-15 * size)
    assert np.isclose(fast.b, ref.b, rtol=1e-9, atol=1e-15 * size)
    turn = (fast.angle - ref.angle + 0.5 * np.pi) % np.pi - 0.5 * np.pi
    assert abs(turn) <= 1e-9 or ref.a - ref.b <= 1e-9 * ref.a  # a circle has no axis


@pytest.mark.parametrize("n", [4, 30, 101, 1000])
def test_symmetric_sets_take_the_reference_tie_rule(n):
    """Regular polygons: every diagonal ties; the choice goes to the reference's rule."""
    th = 2 * np.pi * np.arange(n) / n + 0.3
    p = np.column_stack([np.cos(th), np.sin(th)]) * 0.1 + [2.0, -1.0]
    assert engine.heuristic_ellipse(p).center == heuristic_ellipse(p).center


# --------------------------------------------------------------------------- many runs


def _short(i):
    poses, guess = random_poses(100 + i, 2)
    return scenarios.paper("cooperative", duration=2.0, initial_poses=poses, initial_guess=guess, seed=i)


def _final_pose(result):
    return result.pose[-1]


def test_simulate_many_keeps_the_order_on_any_executor():
    runs = [_short(i) for i in range(6)]
    alone = [simulate(sc) for sc in runs]
    default = simulate_many(runs, chunksize=2)  # threads: the fast engine
    with ThreadPoolExecutor(2) as pool:
        threads = simulate_many(runs, executor=pool, chunksize=1)
    reduced = simulate_many(runs, chunksize=4, reduce=_final_pose)
    for a, b, c, d in zip(alone, default, threads, reduced):
        assert a.pose.tobytes() == b.pose.tobytes() == c.pose.tobytes()
        assert np.array_equal(d, a.pose[-1])
    assert [r.scenario for r in default] == runs
    few = [sc.replace(duration=0.5) for sc in runs[:4]]  # the reference loop: local processes
    for a, b in zip(simulate_many(few, chunksize=2, engine="reference"), few):
        assert a.pose.tobytes() == simulate(b, engine="reference").pose.tobytes()


def test_simulate_many_reports_bad_input_and_warns_once():
    with pytest.raises(ValueError, match=r"scenarios\[1\] must be a Scenario"):
        simulate_many([_short(0), "run"])
    with pytest.raises(ValueError, match="chunksize must be a positive integer"):
        simulate_many([_short(0)], chunksize=0)
    slow = scenarios.paper("exact", duration=12.0, robot=RobotParams(v_max=0.12))  # the turn needs 0.16
    with pytest.warns(FeasibilityWarning) as caught:
        with ThreadPoolExecutor(1) as pool:
            simulate_many([slow, slow, slow], executor=pool)
    assert len([w for w in caught if issubclass(w.category, FeasibilityWarning)]) == 1
    assert simulate_many([]) == []
