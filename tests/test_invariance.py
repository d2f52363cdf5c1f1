"""Frame invariance, the paper's central point (sections II-A and III).

Each robot computes its commands in its own local frame from local quantities, and the
detector is equivariant under rigid motions, so rotating and translating the whole world
(the leader's start, the robots' initial poses, their initial guesses) must leave the
distance and orientation errors unchanged, in every detection mode. The runs are 4 s long,
on the paper's straight start and on a leader that begins to turn after 2 s.

The bound is 1e-9 (m and rad) for any rotation, with translations up to 1 km when the
controllers get the exact leader position and up to 2 m (the size of the experiment) when
they detect it. The detecting loop amplifies rounding: an extra range point that lengthens
the farthest pair moves the estimate, the set-point jumps by that over d_S, the feed-forward
of eq. (19) turns the robot by the whole jump in one sample, and the next hit, 0.3 m away,
lands range x angle off, a gain of about range / (2 d_S) ~ 7 per new extreme point. World
coordinates carry rounding of 1e-16 of their size, so the differences grow with the
translation: measured up to 3e-11 for 1 m, 3e-10 for 10 m, 2e-9 for 100 m, the same as
moving a robot's start by 1e-13 m does in the original frame: rounding amplified, not a
dependence on the frame (a frame-dependent rule, such as the lexicographic tie-break the
detector once had, gives differences of 0.6 m here).

Hypothesis draws 10 rigid motions per case (no shrinking: each example costs two runs).
"""

import inspect
import math

import numpy as np
import pytest
from hypothesis import Phase, example, given, settings
from hypothesis import strategies as st

from formation_lib import (
    DetectionParams,
    Formation,
    LeaderParams,
    LeaderProfile,
    SensorParams,
    scenarios,
    simulate,
)
from formation_lib.parameters import default_initial_guess

TOL = 1e-9  # [m] and [rad]
DURATION = 4.0  # [s]

#: The leader drives straight for 2 s, then ramps into a 0.2 rad/s left turn over 1 s.
TURNING = LeaderProfile(((0.0, 0.1, 0.0), (2.0, 0.1, 0.0), (3.0, 0.1, 0.2)))
PROFILES = {"straight": None, "turning": TURNING}

#: The reference engine is named when simulate() offers a choice of engines, so that both the
#: default engine and the reference are held to the same bound.
ENGINES = ["default"] + (["reference"] if "engine" in inspect.signature(simulate).parameters else [])


def base_scenario(mode, profile):
    # the documented initial guess, the leader's true start, given explicitly so that it moves
    changes = {"duration": DURATION, "initial_guess": ((0.0, 0.0), (0.0, 0.0))}
    if PROFILES[profile] is not None:
        changes["leader"] = LeaderParams(profile=PROFILES[profile])
    return scenarios.paper(mode, **changes)


def moved(scenario, angle, tx, ty):
    """The same scenario in a world rotated by ``angle`` and translated by (tx, ty)."""
    c, s = math.cos(angle), math.sin(angle)

    def point(x, y):
        return (c * x - s * y + tx, s * x + c * y + ty)

    lx, ly, lth = scenario.leader.start_pose
    leader = LeaderParams(
        side=scenario.leader.side, start_pose=(*point(lx, ly), lth + angle), profile=scenario.leader.profile
    )
    poses = tuple((*point(x, y), th + angle) for x, y, th in scenario.initial_poses)
    guesses = tuple(point(x, y) for x, y in scenario.initial_guess)
    return scenario.replace(leader=leader, initial_poses=poses, initial_guess=guesses)


def run(scenario, engine):
    return simulate(scenario) if engine == "default" else simulate(scenario, engine=engine)


_base_runs = {}


def base_run(mode, profile, engine):
    key = (mode, profile, engine)
    if key not in _base_runs:
        _base_runs[key] = run(base_scenario(mode, profile), engine)
    return _base_runs[key]


def angle_difference(a, b):
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi)


def check_invariance(mode, profile, engine, angle, tx, ty):
    ref = base_run(mode, profile, engine)
    other = run(moved(ref.scenario, angle, tx, ty), engine)
    assert np.abs(other.d_S - ref.d_S).max() <= TOL
    assert angle_difference(other.e_theta, ref.e_theta).max() <= TOL
    # the world quantities moved with the world
    c, s = math.cos(angle), math.sin(angle)
    x, y = ref.pose[..., 0], ref.pose[..., 1]
    assert np.allclose(other.pose[..., 0], c * x - s * y + tx, rtol=0, atol=1e-8)
    assert np.allclose(other.pose[..., 1], s * x + c * y + ty, rtol=0, atol=1e-8)


expensive = settings(max_examples=10, phases=(Phase.explicit, Phase.reuse, Phase.generate))


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("profile", PROFILES)
@expensive
@given(angle=st.floats(-math.pi, math.pi), tx=st.floats(-1e3, 1e3), ty=st.floats(-1e3, 1e3))
@example(angle=math.pi, tx=0.0, ty=0.0)
def test_exact_mode_is_invariant_under_any_rigid_motion(profile, engine, angle, tx, ty):
    check_invariance("exact", profile, engine, angle, tx, ty)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("mode", ["separate", "cooperative"])
@expensive
@given(angle=st.floats(-math.pi, math.pi), tx=st.floats(-2.0, 2.0), ty=st.floats(-2.0, 2.0))
@example(angle=math.pi / 2, tx=1.0, ty=-1.0)
def test_detection_modes_are_invariant_under_rigid_motions(mode, profile, engine, angle, tx, ty):
    check_invariance(mode, profile, engine, angle, tx, ty)


def test_the_runs_reach_the_cases_that_matter():
    """The 4 s runs detect the leader from range data and, on the turning leader, turn."""
    for mode in ("separate", "cooperative"):
        r = base_run(mode, "turning", "default")
        assert r.n_points[-1].min() >= 10  # range points gathered by every robot
        assert np.isfinite(r.ellipse[-1, :, 0]).all()
    r = base_run("exact", "turning", "default")
    assert abs(r.leader[-1, 2]) > 0.1  # [rad] the leader has begun its turn


#: Cases beyond the 4 s window, each with the bound it meets (measured over five random
#: motions, translations within 1 m: cooperative 30 s 2.4e-13 m, noise 2.4e-13 m, N = 3 30 s
#: 1e-11 m over 20 motions (with symmetric guesses, see the mirror test below), current memory
#: 1.9e-9 m, separate 30 s 2.3e-4 m with the default drive, 2e-6 m with the wheel-clipped one.
#: In the separate run the loop amplifies rounding while robot 1's own sparse data give its
#: first ellipses, smoothly, from 4e-12 m at t = 2.5 s to 3e-6 m at 6-10 s (robot 2 stays
#: within 1e-12 m); then, as the leader's turn begins (t = 10.1 s), one of robot 1's beams
#: grazes the leader's corner and hits it in one frame and misses it in the other: one reading
#: more or less, a discrete event, moves its estimate by 0.2 mm. No rule of the model depends
#: on the frame; the bound of this case allows one such grazing beam.
WIDER = {
    "cooperative, 30 s": (dict(mode="cooperative"), 1e-9),
    "noise, 10 s": (
        dict(mode="cooperative", duration=10.0, sensors=SensorParams(noise_std=0.003), seed=2),
        1e-9,
    ),
    "N = 3, 30 s": (
        dict(
            mode="cooperative",
            duration=30.0,
            formation=Formation(D=(0.325,) * 3, phi_deg=(-120.0, 120.0, 180.0)),
        ),
        1e-9,
    ),
    "current memory, 10 s": (
        dict(mode="cooperative", duration=10.0, detection=DetectionParams(memory="current")),
        1e-7,
    ),
    "separate, 30 s": (dict(mode="separate"), 1e-3),
}


@pytest.mark.parametrize("case", list(WIDER))
def test_wider_cases_meet_their_stated_bounds(case):
    changes, bound = WIDER[case]
    mode = changes.pop("mode")
    sc = scenarios.paper(mode, **changes)
    sc = sc.replace(initial_guess=tuple(map(tuple, default_initial_guess(sc))))
    a = simulate(sc, warn=False)
    for angle, tx, ty in ((2.1, 0.7, -0.4), (-1.3, -0.9, 0.8)):
        b = simulate(moved(sc, angle, tx, ty), warn=False)
        assert np.abs(a.d_S - b.d_S).max() <= bound, case  # [m]
        assert np.abs((a.e_theta - b.e_theta + np.pi) % (2 * np.pi) - np.pi).max() <= 100 * bound, (
            case
        )  # [rad]


#: Three robots and their guesses symmetric about the leader's axis: a mirror-symmetric scenario.
SYMMETRIC = dict(
    mode="cooperative",
    duration=9.9,  # the leader drives straight until its turn at 10 s, which is not symmetric
    formation=Formation(D=(0.325,) * 3, phi_deg=(-120.0, 120.0, 180.0)),
    initial_guess=((0.0, 0.0),) * 3,
)
MIRROR_TOL = 1e-12  # [m] and [rad]: rounding of the ~1 m world, amplified a little


def test_a_mirror_symmetric_scenario_runs_as_one_of_its_two_mirror_images():
    """The beams of robots 1 and 2 meet the body at mirror-image points at the same instant and
    rounding decides which reads a hit first: in every frame the run is the base run or its
    mirror image (robots 1 and 2 exchanged, orientation errors negated), never a third run."""
    sc = scenarios.paper(**SYMMETRIC)
    a = simulate(sc, warn=False)
    mirror = [1, 0, 2]
    assert np.abs(a.d_S[:, 0] - a.d_S[:, 1]).max() > 1e-3  # the run itself breaks the symmetry
    seen = set()
    rng = np.random.default_rng(5)
    for _ in range(8):
        angle, tx, ty = rng.uniform(-np.pi, np.pi), *rng.uniform(-1.0, 1.0, 2)
        b = simulate(moved(sc, angle, tx, ty), warn=False)
        same = max(np.abs(a.d_S - b.d_S).max(), np.abs(wrapped(a.e_theta - b.e_theta)).max())
        image = max(
            np.abs(a.d_S[:, mirror] - b.d_S).max(), np.abs(wrapped(a.e_theta[:, mirror] + b.e_theta)).max()
        )
        assert min(same, image) <= MIRROR_TOL, (angle, tx, ty, same, image)
        seen.add("same" if same <= MIRROR_TOL else "image")
    assert seen == {"same", "image"}  # both images occur over these motions (measured: 5 of 8 mirrored)


def wrapped(a):
    return (a + np.pi) % (2 * np.pi) - np.pi
