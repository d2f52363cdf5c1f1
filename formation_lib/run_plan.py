"""A run planned once: everything the closed loop needs of a scenario, as named records.

:func:`plan_run` turns a :class:`~formation_lib.parameters.Scenario` into a :class:`RunPlan`
(the leader's track and its nodes' speeds and headings, computed from its known commands for
the whole run; the followers' initial poses and guesses; one specification record per idea:
controller, sensor, detector, segmentation, avoidance, drive), and :func:`new_run` allocates
what the loop writes into. This is the one place where a scenario's choices become the
codes and numbers of the compiled loop (:mod:`formation_lib.closed_loop`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .avoidance import CYCLES, Avoider, new_selection
from .bodies import Box, Obstacles
from .closed_loop import Robots, State, new_log
from .communication import Messenger, messenger_of, new_inbox
from .detection import Detector, new_pool, new_stores
from .drives import DRIVES, Wheels
from .enclosing import METHODS
from .leader import LeaderTrajectory, leader_trajectory
from .localisation import Locator, locator_of
from .parameters import GUESS_RADIUS, Scenario, default_initial_guess
from .segmentation import Segmenter, new_objects
from .sensing import SENSOR_MODELS, Sensor, half_sides, new_readings, obstacle_arrays, sensor_of
from .tracking import Tracker, new_particles, tracker_of
from .virtual_structure import node_track


class Track(NamedTuple):
    """The leader's motion and its nodes', known to every robot (T samples, N robots)."""

    leader_pose: np.ndarray  # (T, 3) the leader's true poses
    leader_v: np.ndarray  # (T,) its commands, held from each sample to the next [m/s]
    leader_omega: np.ndarray  # (T,) [rad/s]
    node_v: np.ndarray  # (T, N) the nodes' speeds v_S [m/s], eq. (1) differentiated
    node_beta: np.ndarray  # (T, N) their headings relative to the leader's [rad]


class Follower(NamedTuple):
    """The followers' controller, eqs. (14)-(19), and the formation, eq. (1)."""

    dt: float  # [s] sample time
    radius: float  # [m] R_R, the body radius
    v_max: float  # [m/s] eq. (16)
    sigma: float  # [m] eq. (16)
    k_p: float  # [1/s] eq. (17)
    D: np.ndarray  # (N,) [m] node distances, eq. (1)
    phi: np.ndarray  # (N,) [rad] node angles, eq. (1)


class RunPlan(NamedTuple):
    """Everything the loop needs of a scenario, built once by :func:`plan_run`."""

    track: Track
    pose0: np.ndarray  # (N, 3) the followers' initial poses
    guess: np.ndarray  # (S, 2) each store's initial estimate of the leader's position
    follower: Follower
    box: Box  # the leader's body
    sensor: Sensor
    obstacles: Obstacles
    detector: Detector
    tracker: Tracker  # the particle filter, when it replaces the enclosing ellipse
    segmenter: Segmenter
    avoider: Avoider
    wheels: Wheels
    locator: Locator  # where each robot believes it is
    messenger: Messenger  # the radio between them (cooperative mode)
    detects: bool  # the robots estimate the leader from range data (not in exact mode)
    pooled: bool  # one estimate from everybody's data (cooperative mode)
    senses: bool  # the robots read their sensors: they detect, or there are obstacles


def leader_motion(scenario: Scenario) -> LeaderTrajectory:
    """The leader's motion in ``scenario``: its poses (T+1, 3) and commands, as the run uses them."""
    return leader_trajectory(scenario.leader.profile, scenario.leader.start_pose, scenario.dt, scenario.steps)


def nodes_of(scenario: Scenario, leader: LeaderTrajectory):
    """``(v_S, beta)`` of every node at every sample (T+1, N), from the leader's commands."""
    D = np.asarray(scenario.formation.D, dtype=float)
    return node_track(leader.v, leader.omega, D, np.ascontiguousarray(scenario.formation.phi))


def guesses_of(scenario: Scenario) -> np.ndarray:
    """Each robot's initial guess of the leader's position (N, 2) [m], as the run uses them."""
    if scenario.initial_guess is None:
        return default_initial_guess(scenario)
    return np.asarray(scenario.initial_guess, dtype=float)


def store_guesses(scenario: Scenario, guesses: np.ndarray) -> np.ndarray:
    """Each store's first estimate: the robots' guesses, or, pooled, their mean (one store;
    one a robot behind a channel other than the ideal one, each at the mean).

    choice: robots that pool their data share one estimate, and start it at the mean of
    their guesses, the one guess they can agree on without knowing better.
    """
    if not scenario.pooled:
        return np.ascontiguousarray(guesses)
    mean = guesses.mean(axis=0, keepdims=True)
    stores = 1 if scenario.communication.channel == "ideal" else guesses.shape[0]
    return np.ascontiguousarray(np.repeat(mean, stores, axis=0))


def _specifications(sc: Scenario, obstacles: Obstacles) -> dict:
    av = sc.avoidance
    method = METHODS[sc.detection.method]
    box = Box(*half_sides(sc.leader.side))
    return {
        "follower": Follower(
            dt=float(sc.dt),
            radius=float(sc.robot.radius),
            v_max=float(sc.robot.v_max),
            sigma=float(sc.controller.sigma),
            k_p=float(sc.controller.k_p),
            D=np.asarray(sc.formation.D, dtype=float),
            phi=np.ascontiguousarray(sc.formation.phi, dtype=float),
        ),
        "box": box,
        "sensor": sensor_of(sc.sensors, sc.robot.radius),
        "obstacles": obstacles,
        "detector": Detector(
            method=method.code,
            eps=float(sc.detection.eps),
            min_points=int(sc.detection.min_points),
            current=sc.detection.memory == "current",
            keep_all=not method.hull_invariant,
        ),
        "tracker": tracker_of(sc.detection, SENSOR_MODELS[sc.sensors.model], sc.sensors, box, sc.seed),
        "segmenter": Segmenter(
            gap=float(av.gap),
            gate=float(av.gate),
            many=av.ellipses == "many",
            eps=float(sc.detection.eps),
            clearance=float(sc.robot.radius + av.margin),
            thickness=float(av.thickness),
        ),
        "avoider": Avoider(
            circular=CYCLES.index(av.cycle) == 1,
            clearance=float(sc.robot.radius + av.margin),
            influence=float(av.influence),
            hysteresis=float(av.hysteresis),
            mu=float(av.mu),
            gate=float(av.gate),
        ),
        "wheels": Wheels(
            code=list(DRIVES).index(sc.robot.drive),
            wheel_base=float(sc.robot.wheel_base),
            wheel_speed_max=float(sc.robot.wheel_speed_max),
        ),
        "locator": locator_of(
            sc.localisation, sc.steps + 1, sc.n_robots, float(sc.dt), float(sc.robot.wheel_base), sc.seed
        ),
        "messenger": messenger_of(
            sc.communication, sc.steps + 1, sc.n_robots, len(sc.sensors.directions_deg), sc.pooled, sc.seed
        ),
    }


def plan_run(scenario: Scenario, leader: LeaderTrajectory | None = None, node=None, guesses=None) -> RunPlan:
    """The :class:`RunPlan` of ``scenario`` (``leader``, ``node`` = (v_S, beta) and the robots'
    ``guesses`` (N, 2) if already computed)."""
    sc = scenario
    leader = leader_motion(sc) if leader is None else leader
    node_v, node_beta = nodes_of(sc, leader) if node is None else node
    obstacles = obstacle_arrays(sc.world)
    return RunPlan(
        track=Track(leader.pose, leader.v, leader.omega, node_v, node_beta),
        pose0=np.asarray(sc.initial_poses, dtype=float),
        guess=store_guesses(sc, guesses_of(sc) if guesses is None else guesses),
        detects=sc.detects,
        pooled=sc.pooled,
        senses=sc.detects or len(obstacles.bounds) > 0,
        **_specifications(sc, obstacles),
    )


def world_of(plan: RunPlan) -> Obstacles | None:
    """The loop's ``world`` argument: the plan's obstacles, or None in an empty world.

    choice: the loop is told an empty world by the type of an argument, not by a value. Its
    phases of a cluttered world (segment, remember, select, steer, brake) stand behind ``world
    is not None``, a branch numba settles from the argument's type before it compiles; a run in
    an empty world, the paper's, compiles none of them (about a third of its first compile).
    """
    return plan.obstacles if len(plan.obstacles.bounds) else None


def new_run(plan: RunPlan):
    """What the loop writes into: ``(state, stores, objects, log)`` for ``plan`` (``log`` a log table)."""
    N, M = plan.pose0.shape[0], plan.sensor.directions.shape[0]
    S = plan.guess.shape[0]
    pose = plan.pose0.copy()
    robots = Robots(
        pose=pose,
        believed=pose.copy() if plan.locator.active else pose,  # one array for both: the truth
        est=plan.guess.copy(),
        ell=np.full((S, 5), np.nan),
        sp_prev=np.full(N, np.nan),
        w_prev=np.zeros(N),
        touching=np.zeros(N, dtype=np.int8),
        gap=np.empty(N),
    )
    inbox = new_inbox(plan.messenger, N, M)
    particles = new_particles(plan.tracker, plan.guess, GUESS_RADIUS, N * M)
    state = State(robots, new_readings(N, M), new_pool(N, M), new_selection(N), inbox, particles)
    objects = new_objects(S, len(plan.obstacles.bounds), plan.segmenter.many)
    return state, new_stores(S), objects, new_log(plan.track.leader_pose.shape[0], N)
