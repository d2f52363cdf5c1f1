"""Bad input gets a ValueError naming the parameter and what is allowed; logs and the command
line report a user's mistake in one line.

Every public dataclass and function of the library is called here with the kinds of wrong
values a user makes: zero and negative where a quantity must be positive, NaN and inf, a
bool or a string where a number belongs (``True`` is an ``int`` in Python, ``"0.4"`` is not
a number), arrays of the wrong shape, unknown modes and fields, nested parameters of the
wrong type. Each case checks the message.
"""

import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

from formation_lib import (
    ControllerParams,
    DetectionParams,
    Ellipse,
    FeasibilityWarning,
    Formation,
    LeaderParams,
    LeaderProfile,
    RobotParams,
    Scenario,
    SensorParams,
    check_feasibility,
    heuristic_ellipse,
    scenarios,
    simulate,
    simulate_many,
)
from formation_lib.cli import main
from formation_lib.detection import PointStore
from formation_lib.ellipse import ellipse_from_pair, farthest_pair
from formation_lib.enclosing import get_method
from formation_lib.hull import convex_hull
from formation_lib.kinematics import to_local, to_world, unicycle_step
from formation_lib.leader import leader_trajectory, square_corners
from formation_lib.sensing import cast_rays, corrupt_ranges
from formation_lib.virtual_structure import secondary_target, secondary_target_velocity

NAN, INF = float("nan"), float("inf")
TRI = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
PROFILE = LeaderProfile(((0.0, 0.1, 0.0),))
RNG = np.random.default_rng(0)
DIRS = np.deg2rad([-45.0, 45.0])


def case(call, match, id):
    return pytest.param(call, match, id=id)


PARAMETERS = [
    # RobotParams: R_R and v_max, section V
    case(lambda: RobotParams(radius=0.0), r"radius must be > 0, got 0\.0", "radius-zero"),
    case(lambda: RobotParams(v_max=-0.4), r"v_max must be > 0, got -0\.4", "v_max-negative"),
    case(lambda: RobotParams(v_max=0), r"v_max must be > 0, got 0", "v_max-zero"),
    case(lambda: RobotParams(v_max=True), r"v_max must be a finite number, got True \(bool\)", "v_max-bool"),
    case(lambda: RobotParams(v_max="0.4"), r"v_max must be a finite number, got '0\.4' \(str\)", "v_max-str"),
    case(lambda: RobotParams(v_max=NAN), r"v_max must be a finite number, got nan", "v_max-nan"),
    case(lambda: RobotParams(v_max=INF), r"v_max must be a finite number, got inf", "v_max-inf"),
    case(lambda: RobotParams(v_max=None), r"v_max must be a finite number, got None", "v_max-none"),
    case(
        lambda: RobotParams(v_max=[0.4]),
        r"v_max must be a finite number, got \[0\.4\] \(list\)",
        "v_max-list",
    ),
    # ControllerParams: sigma and K_p > 0, eqs. (16)-(17)
    case(lambda: ControllerParams(sigma=0.0), r"sigma must be > 0", "sigma-zero"),
    case(lambda: ControllerParams(sigma=-0.05), r"sigma must be > 0, got -0\.05", "sigma-negative"),
    case(lambda: ControllerParams(sigma=NAN), r"sigma must be a finite number", "sigma-nan"),
    case(lambda: ControllerParams(k_p=0.0), r"k_p must be > 0", "k_p-zero"),
    case(lambda: ControllerParams(k_p=-5), r"k_p must be > 0, got -5", "k_p-negative"),
    case(lambda: ControllerParams(k_p=False), r"k_p must be a finite number, got False \(bool\)", "k_p-bool"),
    # SensorParams
    case(lambda: SensorParams(directions_deg=()), r"directions_deg must hold at least 1", "no-beams"),
    case(
        lambda: SensorParams(directions_deg=("a", 0.0)), r"directions_deg must be a finite number", "beam-str"
    ),
    case(
        lambda: SensorParams(directions_deg="abc"),
        r"directions_deg must be a number or a flat sequence",
        "beams-str",
    ),
    case(lambda: SensorParams(max_range=0.0), r"max_range must be > 0", "max_range-zero"),
    case(lambda: SensorParams(noise_std=-0.01), r"noise_std must be >= 0", "noise-negative"),
    case(
        lambda: SensorParams(outlier_prob=1.5), r"outlier_prob must be in \[0, 1\], got 1\.5", "outlier-prob"
    ),
    # Formation: D_i > 0 and one Phi_i per robot, eq. (1)
    case(lambda: Formation(D=(0.325, 0.0)), r"D must be > 0, got 0\.0", "D-zero"),
    case(lambda: Formation(D=(0.325, -0.1)), r"D must be > 0, got -0\.1", "D-negative"),
    case(lambda: Formation(D=(True, 0.3)), r"D must be a finite number, got True \(bool\)", "D-bool"),
    case(
        lambda: Formation(D=(0.3,), phi_deg=(0.0, 1.0)), r"one entry per robot, got 1 and 2", "D-phi-lengths"
    ),
    case(lambda: Formation(phi_deg=(NAN, 120.0)), r"phi_deg must be a finite number", "phi-nan"),
    case(lambda: Formation(D=()), r"D must hold at least 1", "no-robots"),
    # LeaderParams and LeaderProfile
    case(lambda: LeaderParams(side=0.0), r"side must be > 0", "side-zero"),
    case(lambda: LeaderParams(start_pose=(0.0, 0.0)), r"start_pose must have shape \(3,\)", "start-shape"),
    case(lambda: LeaderParams(start_pose=(0.0, 0.0, NAN)), r"start_pose must be finite", "start-nan"),
    case(lambda: LeaderParams(start_pose=5.0), r"start_pose must have shape \(3,\)", "start-scalar"),
    case(
        lambda: LeaderParams(profile="straight"), r"profile must be a LeaderProfile, got str", "profile-type"
    ),
    case(
        lambda: LeaderProfile(()), r"keyframes must be a non-empty sequence of \(t \[s\]", "keyframes-empty"
    ),
    case(lambda: LeaderProfile(5), r"keyframes must be a non-empty sequence", "keyframes-scalar"),
    case(
        lambda: LeaderProfile(((0.0, 0.1),)),
        r"keyframes must be a non-empty sequence of \(t",
        "keyframe-short",
    ),
    case(lambda: LeaderProfile(((1.0, 0.1, 0.0),)), r"times must start at 0 and increase", "keyframes-start"),
    case(lambda: LeaderProfile(((0.0, 0.1, 0), (0.0, 0.1, 0))), r"increase strictly", "keyframes-order"),
    case(lambda: LeaderProfile(((0.0, -0.1, 0.0),)), r"keyframes v must be >= 0", "keyframes-reverse"),
    case(lambda: LeaderProfile(((0.0, "0.1", 0.0),)), r"keyframes must be a finite number", "keyframes-str"),
    # DetectionParams, section IV
    case(
        lambda: DetectionParams(memory="forever"), r"memory must be one of 'sequential', 'current'", "memory"
    ),
    case(lambda: DetectionParams(eps=0.0), r"eps must be > 0", "eps-zero"),
    case(
        lambda: DetectionParams(min_points=2),
        r"min_points must be an integer >= 3 and <= 1,000,000,000, got 2",
        "n_data-2",
    ),
    case(
        lambda: DetectionParams(min_points=3.0),
        r"min_points must be an integer >= 3 and <= 1,000,000,000, got 3\.0",
        "n_data-float",
    ),
    case(
        lambda: DetectionParams(min_points=True),
        r"min_points must be an integer >= 3 and <= 1,000,000,000, got True",
        "n_data-bool",
    ),
    case(lambda: DetectionParams(method="magic"), r"method must be one of 'heuristic'", "method-unknown"),
    case(
        lambda: DetectionParams(method=["heuristic"]),
        r"method must be one of .heuristic., .mvee.*got \[.heuristic.\] \(list\)",
        "method-list",
    ),
    # Scenario
    case(lambda: Scenario(mode="psychic"), r"mode must be one of 'exact', 'separate', 'cooperative'", "mode"),
    case(lambda: Scenario(mode=1), r"mode must be one of .*; got 1 \(int\)", "mode-int"),
    case(lambda: Scenario(dt=0.0), r"dt must be > 0", "dt-zero"),
    case(lambda: Scenario(dt=-0.01), r"dt must be > 0, got -0\.01", "dt-negative"),
    case(lambda: Scenario(dt=NAN), r"dt must be a finite number", "dt-nan"),
    case(lambda: Scenario(duration=0.0), r"duration must be > 0", "duration-zero"),
    case(lambda: Scenario(duration=0.005), r"duration must be >= dt", "duration-short"),
    case(lambda: Scenario(duration=0.015), r"duration must be a whole number of samples dt", "duration-part"),
    case(lambda: Scenario(duration=1e9), r"duration / dt must be at most 1,000,000 samples", "duration-huge"),
    case(lambda: Scenario(seed=-1), r"seed must be an integer >= 0 and <= [0-9,]+, got -1", "seed-negative"),
    case(lambda: Scenario(seed=1.5), r"seed must be an integer >= 0 and <= [0-9,]+, got 1\.5", "seed-float"),
    case(
        lambda: Scenario(seed=True),
        r"seed must be an integer >= 0 and <= [0-9,]+, got True \(bool\)",
        "seed-bool",
    ),
    case(
        lambda: Scenario(robot=ControllerParams()),
        r"robot must be a RobotParams, got ControllerParams",
        "nested",
    ),
    case(
        lambda: Scenario(controller={"sigma": 0.05}),
        r"controller must be a ControllerParams, got dict",
        "dict",
    ),
    case(
        lambda: Scenario(initial_poses=((0, 0, 0),)), r"initial_poses must have shape \(2, 3\)", "poses-rows"
    ),
    case(
        lambda: Scenario(initial_poses=((0, 0), (1, 1))),
        r"initial_poses must have shape \(2, 3\)",
        "poses-cols",
    ),
    case(
        lambda: Scenario(initial_poses=((0, 0, "a"), (1, 1, 0))),
        r"initial_poses must be an array of numbers",
        "p",
    ),
    case(lambda: Scenario(initial_guess=((0, NAN), (0, 0))), r"initial_guess must be finite", "guess-nan"),
    case(lambda: Scenario().replace(colour="red"), r"unknown scenario field\(s\) \['colour'\]", "replace"),
    case(lambda: scenarios.paper("psychic"), r"mode must be one of", "paper-mode"),
    case(
        lambda: scenarios.paper("exact", colour=1), r"unknown scenario field\(s\) \['colour'\]", "paper-field"
    ),
    case(lambda: Scenario.from_dict([]), r"scenario must be a mapping, got list", "from_dict-type"),
    case(
        lambda: Scenario.from_dict({"mode": "exact", "x": 1}),
        r"scenario: unknown field\(s\) \['x'\]",
        "from_dict",
    ),
    case(
        lambda: Scenario.from_dict({"robot": {"v_max": "fast"}}),
        r"v_max must be a finite number",
        "from_dict-v",
    ),
]

FUNCTIONS = [
    # the heuristic ellipse, section IV-A
    case(lambda: heuristic_ellipse(np.zeros((2, 2))), r"points needs at least 3 points, got 2", "ellipse-2"),
    case(
        lambda: heuristic_ellipse(np.zeros((4, 3))),
        r"points must have shape \(n, 2\), got shape \(4, 3\)",
        "3d",
    ),
    case(lambda: heuristic_ellipse([[0, 0], [1, NAN], [2, 2]]), r"points must be finite; 1 row\(s\)", "nan"),
    case(lambda: heuristic_ellipse([[0, 0], [1, INF], [2, 2]]), r"points must be finite", "ellipse-inf"),
    case(
        lambda: heuristic_ellipse([["a", "b"]] * 3), r"points must be an array of numbers .* got 'a'", "str"
    ),
    case(
        lambda: heuristic_ellipse([[True, 0], [1, 0], [0, 1]]), r"points must be an array .* got True", "bool"
    ),
    case(lambda: heuristic_ellipse(TRI, eps=0.0), r"eps must be > 0", "ellipse-eps"),
    case(lambda: heuristic_ellipse(TRI, eps="1e-9"), r"eps must be a finite number", "ellipse-eps-str"),
    case(lambda: Ellipse(center=(0.0,), a=1, b=1, angle=0), r"center must have shape \(2,\)", "center"),
    case(lambda: Ellipse(center=(0, 0), a=-1, b=0, angle=0), r"a must be >= 0", "a-negative"),
    case(lambda: Ellipse(center=(0, 0), a=1, b=2, angle=0), r"a must be >= b \(eq\. 22\)", "a-b"),
    case(lambda: Ellipse(center=(0, 0), a=1, b=0, angle=NAN), r"angle must be a finite number", "angle"),
    case(
        lambda: heuristic_ellipse(TRI).contains(np.zeros((3, 3))), r"points must have shape \(n, 2\) or", "c"
    ),
    case(lambda: heuristic_ellipse(TRI).contains(TRI, tol=-1.0), r"tol must be >= 0", "contains-tol"),
    case(lambda: farthest_pair(np.zeros((0, 2))), r"points needs at least 1 points", "pair-empty"),
    case(lambda: ellipse_from_pair(TRI, 0, 5), r"i and j must be indices of points \(< 3\)", "pair-index"),
    case(lambda: ellipse_from_pair(TRI, True, 1), r"i must be an integer >= 0, got True", "pair-bool"),
    # detection, section IV
    case(lambda: convex_hull(np.zeros((3, 3))), r"points must have shape \(\.\.\., 2\)", "hull-shape"),
    case(
        lambda: get_method("mvee").fit(np.zeros((0, 2)), 1e-9), r"points needs at least 1 points", "fit-empty"
    ),
    case(lambda: get_method("circle").fit(TRI, -1.0), r"eps must be > 0", "fit-eps"),
    case(lambda: PointStore(memory="all"), r"memory must be one of", "store-memory"),
    case(lambda: PointStore(min_points=2), r"min_points must be an integer >= 3", "store-n_data"),
    case(lambda: PointStore(eps=0.0), r"eps must be > 0", "store-eps"),
    case(lambda: PointStore(method=["x"]), r"method must be one of", "store-method"),
    case(lambda: PointStore().add([[0.0, "a"]]), r"points must be an array of numbers", "store-add"),
    case(lambda: PointStore().add([[0.0, INF]]), r"points must be finite", "store-add-inf"),
    case(lambda: PointStore().carry((0.0,), (0, 0), 0.1), r"center must have shape \(2,\)", "carry-center"),
    case(lambda: PointStore().carry((0, 0), (0, 0), NAN), r"dtheta must be a finite number", "carry-turn"),
    case(lambda: get_method(["heuristic"]), r"method must be one of 'heuristic'", "get_method"),
    # kinematics, eq. (2)
    case(
        lambda: unicycle_step(np.zeros(2), 0.1, 0.0, 0.01), r"pose must have shape \(\.\.\., 3\)", "step-pose"
    ),
    case(lambda: unicycle_step(np.zeros(3), 0.1, 0.0, 0.0), r"dt must be > 0", "step-dt"),
    case(lambda: unicycle_step(np.zeros(3), NAN, 0.0, 0.01), r"v must be finite", "step-v"),
    case(
        lambda: unicycle_step(np.zeros(3), 0.1, "left", 0.01), r"omega must be an array of numbers", "step-w"
    ),
    case(lambda: to_local(TRI, (0.0, 0.0)), r"pose must have shape \(3,\)", "to_local"),
    case(lambda: to_world(np.zeros(3), (0.0, 0.0, 0.0)), r"points must have shape \(\.\.\., 2\)", "to_world"),
    # the virtual structure, eq. (1)
    case(lambda: secondary_target(np.zeros(2), 0.3, 0.0), r"main_target must have shape \(\.\.\., 3\)", "st"),
    case(lambda: secondary_target(np.zeros(3), 0.0, 0.0), r"D must be > 0, got 0\.0", "st-D"),
    case(lambda: secondary_target(np.zeros(3), 0.3, NAN), r"phi must be finite", "st-phi"),
    case(lambda: secondary_target_velocity(0.1, 0.0, -0.3, 0.0), r"D must be > 0, got -0\.3", "stv-D"),
    case(
        lambda: secondary_target_velocity("fast", 0.0, 0.3, 0.0), r"v_mt must be an array of numbers", "stv"
    ),
    # the leader, section V
    case(lambda: leader_trajectory(PROFILE, (0, 0, 0), 0.0, 10), r"dt must be > 0", "leader-dt"),
    case(
        lambda: leader_trajectory(PROFILE, (0, 0, 0), 0.01, -1), r"steps must be an integer >= 0", "leader-n"
    ),
    case(
        lambda: leader_trajectory(PROFILE, (0, 0, 0), 0.01, 2.5), r"steps must be an integer >= 0", "leader-k"
    ),
    case(
        lambda: leader_trajectory("line", (0, 0, 0), 0.01, 5), r"profile must be a LeaderProfile", "leader-p"
    ),
    case(
        lambda: leader_trajectory(PROFILE, (0, 0), 0.01, 5), r"start_pose must have shape \(3,\)", "leader-s"
    ),
    case(lambda: PROFILE.commands("now"), r"t must be an array of numbers", "commands"),
    case(lambda: square_corners((0, 0, 0), 0.0), r"side must be > 0", "corners"),
    # sensing, Fig. 5
    case(
        lambda: cast_rays(np.zeros((2, 2)), 0.065, DIRS, 0.3, (0, 0, 0), 0.13),
        r"robot_poses must have shape",
        "rp",
    ),
    case(
        lambda: cast_rays(np.zeros((1, 3)), 0.065, DIRS, 0.0, (0, 0, 0), 0.13),
        r"max_range must be > 0",
        "range",
    ),
    case(
        lambda: cast_rays(np.zeros((1, 3)), -1.0, DIRS, 0.3, (0, 0, 0), 0.13),
        r"radius must be >= 0",
        "radius",
    ),
    case(
        lambda: cast_rays(np.zeros((1, 3)), 0.065, DIRS, 0.3, (0, 0), 0.13),
        r"leader_pose must have shape",
        "lp",
    ),
    case(
        lambda: cast_rays(np.zeros((1, 3)), 0.065, DIRS, 0.3, (0, 0, 0), -0.1),
        r"side must be a length > 0",
        "s",
    ),
    case(
        lambda: cast_rays(np.zeros((1, 3)), 0.065, DIRS, 0.3, (0, 0, 0), 0.1, "loud"),
        r"noise must be None",
        "n",
    ),
    case(
        lambda: cast_rays(np.zeros((1, 3)), 0.065, [[0.0]], 0.3, (0, 0, 0), 0.1),
        r"directions must have shape",
        "d",
    ),
    case(lambda: corrupt_ranges(np.ones(3), 0.3, 42, 0.01, 0.0), r"rng must be a Generator, got int", "rng"),
    case(lambda: corrupt_ranges(np.ones(3), 0.3, RNG, -0.01, 0.0), r"noise_std must be >= 0", "noise_std"),
    case(
        lambda: corrupt_ranges(np.ones(3), 0.3, RNG, 0.01, 2.0),
        r"outlier_prob must be in \[0, 1\]",
        "outliers",
    ),
    # simulation
    case(lambda: simulate("paper"), r"scenario must be a Scenario, got str", "simulate"),
    case(lambda: check_feasibility(None), r"scenario must be a Scenario, got NoneType", "feasibility"),
    case(lambda: simulate_many([Scenario(), "x"]), r"scenarios\[1\] must be a Scenario, got str", "many"),
    case(
        lambda: simulate_many(Scenario()),
        r"^scenarios must be an iterable of Scenario, got one Scenario; pass \[scenario\]$",
        "many-one",
    ),
    case(
        lambda: simulate_many(5),
        r"^scenarios must be an iterable of Scenario \(a list, tuple or generator\), got 5$",
        "many-int",
    ),
    case(
        lambda: simulate_many(None),
        r"^scenarios must be an iterable of Scenario \(a list, tuple or generator\), got None \(NoneType\)$",
        "many-none",
    ),
    case(
        lambda: simulate_many({"a": Scenario()}),
        r"^scenarios must be an iterable of Scenario \(a list, tuple or generator\), got \{'a': Scenario",
        "many-dict",
    ),
    case(
        lambda: Scenario(duration=1e308),
        r"^duration / dt must be at most 1,000,000 samples, got inf$",
        "huge",
    ),
    case(
        lambda: Scenario(dt=1e-320), r"^duration / dt must be at most 1,000,000 samples, got inf$", "tiny-dt"
    ),
    # the classes of bad input found by an adversarial pass (the class, not only the example)
    case(
        lambda: SensorParams(directions_deg=[[0.0, 10.0]]),
        r"directions_deg must be a number or a flat",
        "2d-dirs",
    ),
    case(
        lambda: SensorParams(directions_deg=np.zeros((2, 2))),
        r"directions_deg must be a number or a flat",
        "2d-arr",
    ),
    case(
        lambda: Formation(D=np.full((1, 2), 0.3), phi_deg=(0.0, 1.0)), r"D must be a number or a flat", "2d-D"
    ),
    case(
        lambda: Formation(D=(0.3, 0.3), phi_deg=[[0.0], [1.0]]),
        r"phi_deg must be a number or a flat",
        "2d-phi",
    ),
    case(
        lambda: simulate(Scenario(duration=0.1), warn="yes"), r"warn must be True or False, got 'yes'", "warn"
    ),
    case(
        lambda: simulate_many([Scenario(duration=0.1)], progress="yes"),
        r"progress must be True, False or a",
        "prog",
    ),
    case(
        lambda: simulate_many([Scenario(duration=0.1)], chunksize=True),
        r"chunksize must be an integer",
        "chunk",
    ),
    case(
        lambda: simulate_many([Scenario(duration=0.1)], executor="threads"),
        r"executor must be a concurrent",
        "ex",
    ),
    case(
        lambda: simulate_many([Scenario(duration=0.1)], reduce=3),
        r"reduce must be a callable or None",
        "reduce",
    ),
    case(lambda: Scenario(duration=5000.004), r"duration must be a whole number of samples", "duration-frac"),
    case(lambda: Scenario(duration=9999.995), r"duration must be a whole number of samples", "duration-half"),
    case(lambda: Scenario(controller=ControllerParams(k_p=250.0)), r"k_p \* dt must be < 2", "kp-dt"),
    case(
        lambda: RobotParams(radius=10**400),
        r"radius must be a finite number, got an integer of 401",
        "big-int",
    ),
    case(
        lambda: RobotParams(drive="tracks"),
        r"drive must be one of 'differential', 'curvature', 'wheel-clipped', 'unicycle'",
        "drive",
    ),
    case(lambda: RobotParams(wheel_base=0.0), r"wheel_base must be > 0", "wheel-base"),
    case(
        lambda: heuristic_ellipse(np.ma.masked_array(TRI)),
        r"points must be a plain array of numbers",
        "masked",
    ),
    case(
        lambda: heuristic_ellipse(np.matrix(TRI)),
        r"points must be a plain array of numbers, got a matrix",
        "matrix",
    ),
    case(
        lambda: DetectionParams(min_points=2**64),
        r"min_points must be an integer >= 3 and <= 1,000,000,000",
        "n64",
    ),
    case(
        lambda: PointStore(min_points=2**64),
        r"min_points must be an integer >= 3 and <= 1,000,000,000",
        "s64",
    ),
    case(lambda: Scenario(seed=2**64), r"seed must be an integer >= 0 and <= ", "seed64"),
    case(
        lambda: heuristic_ellipse(TRI * 1e308),
        r"points must have coordinates of magnitude at most 1e\+150",
        "huge",
    ),
    case(
        lambda: get_method("mvee").fit(TRI * 1e200, 1e-9),
        r"points must have coordinates of magnitude",
        "fit-huge",
    ),
    case(
        lambda: simulate(
            Scenario(duration=100.0, formation=Formation(D=(0.3,) * 50, phi_deg=tuple(range(50))), dt=0.0001)
        ),
        r"duration: the run would log [\d.]+ GiB",
        "memory",
    ),
]


@pytest.mark.parametrize("call, match", PARAMETERS + FUNCTIONS)
def test_bad_input_is_named_in_a_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_valid_edge_cases_are_accepted():
    assert PointStore(min_points=np.int64(3)).min_points == 3
    r = simulate(scenarios.paper("exact", duration=0.5))
    assert np.array_equal(r.steady_state_error(1e-300), r.d_S[-1])  # at least the last sample
    assert np.isfinite(r.steady_state_error(1.0)).all()


def test_messages_are_one_line():
    for param in PARAMETERS + FUNCTIONS:
        call = param.values[0]
        with pytest.raises(ValueError) as info:
            call()
        assert "\n" not in str(info.value), param.id


@pytest.fixture(scope="module")
def short_result():
    return simulate(scenarios.paper("exact", duration=1.0))


@pytest.mark.parametrize(
    "method, arg, match",
    [
        ("steady_state_error", 0.0, r"fraction must be in \(0, 1\]"),
        ("steady_state_error", 1.5, r"fraction must be in \(0, 1\]"),
        ("steady_state_error", "last", r"fraction must be a finite number"),
        ("change_time", 0.0, r"threshold must be > 0"),
        ("change_time", NAN, r"threshold must be a finite number"),
    ],
)
def test_result_methods_check_their_arguments(short_result, method, arg, match):
    with pytest.raises(ValueError, match=match):
        getattr(short_result, method)(arg)


def test_valid_values_still_pass():
    """The checks refuse the wrong kinds only: numpy numbers and scalars stand for numbers."""
    assert RobotParams(v_max=np.float32(0.3)).v_max == pytest.approx(0.3)
    assert Scenario(seed=np.int64(3)).seed == 3
    assert Formation(D=0.3, phi_deg=90).n_robots == 1
    assert DetectionParams(min_points=np.int32(4)).min_points == 4
    assert SensorParams(directions_deg=np.array([0.0, 30.0])).directions_deg == (0.0, 30.0)


# --------------------------------------------------------------------------- feasibility


def test_infeasible_formation_is_reported_before_the_run_with_robot_time_and_excess():
    """A node that would need more than v_max is named, with when and by how much.

    The leader turns ever faster from t = 1 s to 2 s and then holds 1.5 rad/s. The node of
    robot 1 (Phi = -120 deg, on the outside of the left turn) then moves at v_S of eq. (1)'s
    derivative, which the test computes in closed form.
    """
    profile = LeaderProfile(((0.0, 0.1, 0.0), (1.0, 0.1, 0.0), (2.0, 0.1, 1.5)))
    sc = scenarios.paper("exact", duration=3.0, leader=LeaderParams(profile=profile))
    D, phi, v, w, v_max = 0.325, math.radians(-120.0), 0.1, 1.5, sc.robot.v_max
    v_s = math.hypot(v - D * w * math.sin(phi), D * w * math.cos(phi))
    feas = check_feasibility(sc)
    assert not feas.feasible and feas.worst_robot == 0
    assert feas.worst_time == pytest.approx(2.0)
    assert feas.excess == pytest.approx(v_s - v_max, abs=1e-12)
    with pytest.warns(FeasibilityWarning) as caught:
        simulate(sc)
    (message,) = [str(w.message) for w in caught]
    assert message.startswith("robot 1's secondary target")  # robots count from 1, as in the figures
    assert f"needs {v_s:.3f} m/s" in message
    assert "at t = 2.00 s" in message
    assert f"{v_s - v_max:.3f} m/s over v_max = 0.4 m/s" in message
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(sc, warn=False)  # asked not to warn


# --------------------------------------------------------------------------- command line


@pytest.mark.parametrize(
    "argv, match",
    [
        (["simulate", "--mode", "exact", "--out", "x.csv", "--duration", "0"], "duration must be > 0"),
        (
            ["simulate", "--mode", "exact", "--out", "x.csv", "--duration", "nan"],
            "duration must be a finite number",
        ),
        (["simulate", "--mode", "exact", "--out", "x.csv", "--duration", "0.015"], "whole number of samples"),
        (["simulate", "--mode", "exact", "--out", "x.csv", "--kp", "0"], "k_p must be > 0"),
        (["simulate", "--mode", "exact", "--out", "x.csv", "--seed", "-2"], "seed must be an integer >= 0"),
        (["simulate", "--mode", "exact", "--out", "x.csv", "--seed", "1.5"], "invalid int value"),
        (["simulate", "--mode", "exact"], "the following arguments are required: --out"),
        (
            ["simulate", "--mode", "exact", "--out", "x.csv", "--speed", "3"],
            "unrecognized arguments: --speed",
        ),
        ([], "the following arguments are required: command"),
        (["show"], "the following arguments are required: log"),
        (["show", "missing.csv"], "missing.csv: cannot read the log (No such file or directory)"),
        (["simulate", "--mode", "exact", "--out", "x.csv", "--kp", "1e308"], "k_p * dt must be < 2"),
        (["show", "bad\nname.csv"], "bad\\nname.csv: cannot read the log"),
        (["show", "notes.txt"], "log path must end in .csv"),
    ],
)
def test_cli_user_errors_get_one_line_and_status_2(argv, match, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and err.startswith("formation-lab: error: ") and match in err
    assert "Traceback" not in err and out == ""
    assert not list(tmp_path.iterdir())  # nothing written


def test_cli_show_checks_a_log_and_reports_a_damaged_one(tmp_path, capsys):
    out = tmp_path / "run.csv"
    assert main(["simulate", "--mode", "separate", "--out", str(out), "--duration", "1", "--seed", "3"]) == 0
    capsys.readouterr()
    assert main(["show", str(out)]) == 0
    text = capsys.readouterr().out
    assert "separate mode, 1 s at dt = 0.01 s, 2 robots, seed 3, 202 rows" in text
    assert "steady_state_error_m" in text
    out.write_bytes(out.read_bytes()[:-10])
    assert main(["show", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "run.csv: contents differ" in err and "truncated or edited" in err


def test_cli_unreadable_log_in_a_fresh_process(tmp_path):
    """Through ``python -m formation_lib``: exit status 2, one line, no traceback."""
    (tmp_path / "dir.csv").mkdir()  # a folder where the log should be
    for target in ("dir.csv", "absent.csv"):
        p = subprocess.run(
            [sys.executable, "-m", "formation_lib", "show", str(tmp_path / target)],
            capture_output=True,
            text=True,
        )
        assert p.returncode == 2 and "Traceback" not in p.stderr
        assert len(p.stderr.splitlines()) == 1
        assert "cannot read the log" in p.stderr or "not a regular file" in p.stderr


def places(value, where=()):
    """Every place in ``value`` (a scenario's plain data): the path of keys and indices to it."""
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        yield (*where, key)
        yield from places(item, (*where, key))


#: A value of every JSON type a crafted file may hold, extremes included.
JSON_VALUES = [
    [],
    {},
    ["circle"],
    {"type": "circle"},
    None,
    True,
    False,
    0,
    -1,
    1.0,
    1e308,
    10**400,
    "x",
    [[1]],
]


@pytest.mark.parametrize("value", JSON_VALUES, ids=lambda v: repr(v)[:12])
def test_any_field_of_a_scenario_read_from_a_file_is_refused_in_one_line_naming_it(value):
    """What a log's header holds as its scenario, each place in turn replaced by ``value``: it
    reads, or a one-line ValueError names the field (no TypeError, OverflowError or other); a
    float or a bool where an integer stands (a seed, a count, a version) is refused."""
    import json

    from formation_lib.world import Circle, Polygon, Rectangle, World

    world = World((Circle(5, 5, 0.1), Rectangle(6, 6, 1, 1, 0.2), Polygon(((10, 10), (11, 10), (10, 11)))))
    scenario = scenarios.paper("cooperative", duration=1.0).replace(world=world)
    data = json.loads(json.dumps(scenario.to_dict()))
    every = list(places(data))
    assert len(every) > 100
    integers = 0
    for where in every:
        crafted = json.loads(json.dumps(data))
        inner = crafted
        for key in where[:-1]:
            inner = inner[key]
        integer = type(inner[where[-1]]) is int
        integers += integer
        inner[where[-1]] = value
        try:
            Scenario.from_dict(crafted)
        except ValueError as exc:
            field = [k for k in where if isinstance(k, str)][-1]
            assert "\n" not in str(exc) and field in str(exc), (where, str(exc))
        else:
            assert not (integer and isinstance(value, float | bool)), f"{where} = {value!r} accepted"
    assert integers >= 3  # the seed, the detection's counts, the world's version
