"""Running a scenario: :func:`simulate` and its :class:`SimResult`.

One pipeline: the scenario, its run plan built once (:func:`formation_lib.run_plan.plan_run`),
the loop (:func:`formation_lib.closed_loop.closed_loop`), and the result wrapped around what
it logged. Before the run, the formation is checked to be feasible; after it, what the run
should warn about is said (:func:`warnings_of`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import _validate as check
from .bodies import WITH_LEADER, WITH_OBSTACLE, WITH_ROBOT
from .claims import STEADY_FRACTION
from .closed_loop import DETECTION, LOG_FIELDS, Log, as_log, check_log_size, closed_loop
from .jit import entry
from .leader import LeaderTrajectory
from .parameters import MODES, Scenario
from .run_plan import guesses_of, leader_motion, new_run, nodes_of, plan_run, world_of

#: The loop as :func:`simulate` calls it: numba's typing of its records done once per kind
#: of arguments (:func:`formation_lib.jit.entry`).
_run_loop = entry(closed_loop)


class FeasibilityWarning(UserWarning):
    """A secondary target needs more speed than v_max somewhere on the leader's path."""


class InformationWarning(UserWarning):
    """A robot steered by something other than its own detection: it never detected the leader
    (its estimate is its initial guess), or it lost sight of the leader before the end."""


class CollisionWarning(UserWarning):
    """Bodies overlapped: a follower with another follower, the leader or an obstacle."""


@dataclass(frozen=True)
class Detected:
    """What the robots knew of the obstacles at the end of a run (a world with obstacles).

    Attributes
    ----------
    ellipses : tuple of (n, 5) arrays
        Per store group (each robot, or one for the pooling group of ``cooperative`` mode),
        the ellipses (h, k, a, b, angle) enclosing its objects, :mod:`formation_lib.segmentation`.
    objects : tuple of (n,) int arrays
        The object each of those ellipses encloses (with ``ellipses="many"`` an object may
        have several).
    struck : (obstacles,) int array
        Ground truth: the beams that hit each obstacle of the world over the run, in
        :func:`formation_lib.world.pack`'s order.
    """

    ellipses: tuple
    objects: tuple
    struck: np.ndarray

    @classmethod
    def from_loop(cls, objects, groups: int) -> Detected:
        """From the loop's :class:`~formation_lib.segmentation.Objects` of ``groups`` store groups."""
        ellipses, owners = [], []
        for g in range(groups):
            rows, ids = [], []
            for q in range(objects.slots):
                s = g * objects.slots + q
                rows.extend(objects.ell[s, : objects.parts[s]])
                ids.extend([q] * int(objects.parts[s]))
            ellipses.append(np.reshape(np.asarray(rows, dtype=float), (-1, 5)))
            owners.append(np.asarray(ids, dtype=np.int64))
        return cls(tuple(ellipses), tuple(owners), objects.struck.copy())


@dataclass(frozen=True)
class Feasibility:
    """Where, and by how much, the nodes' speed v_S exceeds v_max (eq. 14 asks v_S <= v_i)."""

    feasible: bool
    worst_robot: int  # index (from 0) of the robot whose node is fastest; the message counts from 1
    worst_time: float  # [s] when that happens
    excess: float  # [m/s] max(v_S - v_max) over the run; <= 0 when feasible

    def message(self, v_max: float) -> str:
        """One line for a user."""
        return (
            f"robot {self.worst_robot + 1}'s secondary target needs {v_max + self.excess:.3f} m/s "
            f"at t = {self.worst_time:.2f} s, {self.excess:.3f} m/s over v_max = {v_max} m/s"
        )


def node_speeds(scenario: Scenario, leader: LeaderTrajectory | None = None) -> np.ndarray:
    """Speed v_S of every secondary target at every sample, shape (T+1, N) [m/s]."""
    if leader is None:
        leader = leader_motion(scenario)
    return nodes_of(scenario, leader)[0]


def check_feasibility(scenario: Scenario, leader: LeaderTrajectory | None = None) -> Feasibility:
    """Check, before a run, that every node stays within v_max along the leader's path.

    ``leader`` is the scenario's leader trajectory if already computed.
    """
    check.instance("scenario", scenario, Scenario)
    if leader is not None:
        check.instance("leader", leader, LeaderTrajectory)
    if leader is None:
        leader = leader_motion(scenario)
    return _feasibility(node_speeds(scenario, leader), leader.t, scenario.robot.v_max)


def _feasibility(v_s: np.ndarray, t: np.ndarray, v_max: float) -> Feasibility:
    """Feasibility from the nodes' speeds v_s (T+1, N) at times t."""
    excess = v_s - v_max
    k, i = np.unravel_index(int(np.argmax(excess)), excess.shape)
    return Feasibility(
        feasible=bool(excess[k, i] <= 0.0),
        worst_robot=int(i),
        worst_time=float(t[k]),
        excess=float(excess[k, i]),
    )


def _fields_doc() -> str:
    return "\n".join(
        f"    {name} : (T+1, N{', ' + str(len(c)) if len(c) > 1 else ''}) {what}"
        for name, c, _, what in LOG_FIELDS
    )


@dataclass(frozen=True)
class SimResult:
    """Everything a run produced, sampled at ``t`` (T+1 samples, N robots).

    Arrays are indexed ``[k]`` or ``[k, i]`` (sample, robot). Positions are world [m], angles
    [rad]. Quantities that do not exist yet are NaN (the ellipse before detection). The
    per-robot arrays are the fields of :attr:`log` (``closed_loop.LOG_FIELDS``) and are read
    as attributes, ``result.d_S``.

    Attributes
    ----------
    scenario : Scenario
    t : (T+1,) sample times [s]
    leader : (T+1, 3) the leader's true pose
    guess : (N, 2) each robot's initial guess of the leader's position [m], as used
    log : Log, the arrays below
    detected : Detected or None, the obstacles the robots detected (None in an empty world)
    FIELDS
    """

    scenario: Scenario
    t: np.ndarray
    leader: np.ndarray
    guess: np.ndarray
    log: Log
    detected: Detected | None = None

    def __getattr__(self, name):
        log = self.__dict__.get("log")
        if log is not None and name in Log._fields:
            return getattr(log, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(Log._fields))

    @property
    def estimate_error(self) -> np.ndarray:
        """Distance of each robot's leader estimate from the true leader, (T+1, N) [m]."""
        return np.hypot(*(self.estimate - self.leader[:, None, :2]).transpose(2, 0, 1))

    def steady_state_error(self, fraction: float = STEADY_FRACTION) -> np.ndarray:
        """Mean distance error d_S over the last ``fraction`` of the run, per robot [m]."""
        return self.d_S[self._window(fraction)].mean(axis=0)

    def _window(self, fraction) -> slice:
        """The last ``fraction`` of the samples, at least the last one."""
        if not 0.0 < check.finite("fraction", fraction) <= 1.0:
            raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
        return slice(min(int(np.floor(len(self.t) * (1.0 - fraction))), len(self.t) - 1), None)

    def first_detection(self) -> np.ndarray:
        """Each robot's first sample whose estimate comes from detection, (N,) [s]; NaN if none."""
        detected = self.source == DETECTION
        return np.where(detected.any(axis=0), self.t[np.argmax(detected, axis=0)], np.nan)

    def seen_fraction(self, fraction: float = STEADY_FRACTION) -> np.ndarray:
        """Fraction of the last ``fraction`` of the run in which each robot's beams returned a
        reading, (N,) (0 in ``exact`` mode, where no robot reads its sensors)."""
        return (self.hits[self._window(fraction)] > 0).mean(axis=0)

    def collisions(self) -> pd.DataFrame:
        """Every overlap of a follower's body: robot, the other body, first and last time [s], samples."""
        return pd.DataFrame(
            self.collision_spans(), columns=["robot", "other", "first_t", "last_t", "samples"]
        )

    def collision_spans(self) -> list[tuple[int, str, float, float, int]]:
        """The rows of :meth:`collisions`, as tuples."""
        rows = []
        if not self.collision.any():
            return rows
        for i in range(self.collision.shape[1]):
            for flag, what in ((WITH_ROBOT, "robot"), (WITH_LEADER, "leader"), (WITH_OBSTACLE, "obstacle")):
                ks = np.flatnonzero(self.collision[:, i] & flag)
                if len(ks):
                    rows.append((i, what, float(self.t[ks[0]]), float(self.t[ks[-1]]), len(ks)))
        return rows

    def change_time(self, threshold: float = 5e-4) -> float:
        """t_c: the last abrupt change of the ellipse the robots use [s].

        The ellipse is followed relative to the true leader (its estimate error), so the
        leader's own motion, which the carried data share, does not count. A change is
        abrupt when that error moves by more than ``threshold`` [m] in one sample (default
        0.5 mm, half of what the leader itself travels in a sample at 0.1 m/s); only new
        range data can do that. t_c is the latest such sample of any robot after its first
        detection, NaN if there is none (always in ``exact`` mode). The paper reports
        t_c ~ 10 s for its cooperative run (Figs. 11-12).
        """
        threshold = check.positive("threshold", threshold)
        err = self.estimate - self.leader[:, None, :2]
        detected = np.isfinite(self.ellipse[..., 0])
        jump = np.hypot(*(np.diff(err, axis=0)).transpose(2, 0, 1))
        abrupt = (jump > threshold) & detected[1:] & detected[:-1]
        ks = np.nonzero(abrupt.any(axis=1))[0]
        return float(self.t[ks[-1] + 1]) if len(ks) else float("nan")

    def to_dataframe(self) -> pd.DataFrame:
        """A tidy frame: one row per sample and robot."""
        T, N = self.d_S.shape
        frame = {"t": np.repeat(self.t, N), "robot": np.tile(np.arange(N), T)}
        for (_, columns, _, _), values in zip(LOG_FIELDS, self.log):
            flat = values.reshape(T * N, len(columns))
            frame.update((col, flat[:, c]) for c, col in enumerate(columns))
        for c, col in enumerate(("leader_x", "leader_y", "leader_theta")):
            frame[col] = np.repeat(self.leader[:, c], N)
        frame["estimate_error"] = self.estimate_error.ravel()
        return pd.DataFrame(frame)


SimResult.__doc__ = SimResult.__doc__.replace("    FIELDS\n", _fields_doc() + "\n")


def simulate(scenario: Scenario, *, warn: bool = True) -> SimResult:
    """Run one scenario of the paper's closed loop (:func:`formation_lib.closed_loop.closed_loop`).

    Parameters
    ----------
    scenario : Scenario
        All parameters; :func:`formation_lib.scenarios.paper` gives the paper's.
    warn : bool
        Issue a :class:`FeasibilityWarning` if a node needs more than v_max somewhere.

    Returns
    -------
    SimResult
    """
    check.instance("scenario", scenario, Scenario)
    check.flag("warn", warn)
    sc = scenario
    check_log_size(sc.steps + 1, sc.n_robots)  # before any work
    leader = leader_motion(sc)
    node = nodes_of(sc, leader)
    if warn:
        feas = _feasibility(node[0], leader.t, sc.robot.v_max)
        if not feas.feasible:
            warnings.warn(FeasibilityWarning(feas.message(sc.robot.v_max)), stacklevel=2)
    guesses = guesses_of(sc)
    plan = plan_run(sc, leader, node, guesses)
    state, stores, objects, log = new_run(plan)
    _, objects = _run_loop(plan, world_of(plan), state, stores, objects, np.random.default_rng(sc.seed), log)
    detected = Detected.from_loop(objects, len(plan.guess)) if objects.slots else None
    result = SimResult(
        scenario=sc, t=leader.t, leader=leader.pose, guess=guesses, log=as_log(log), detected=detected
    )
    if warn:
        for category, message in warnings_of(result):
            warnings.warn(category(message), stacklevel=2)
    return result


_OTHER = {"robot": "another robot", "leader": "the leader", "obstacle": "an obstacle"}


def warnings_of(result: SimResult) -> list[tuple[type, str]]:
    """What a run should warn about, as ``(warning class, one-line message)``.

    :class:`InformationWarning` for a robot that never detected the leader (it steered by its
    initial guess, carried with the leader's motion) or whose beams saw nothing in the
    steady-state window; :class:`CollisionWarning` for every overlap of bodies.
    """
    out = []
    if result.scenario.detects:
        first, seen = result.first_detection(), result.seen_fraction()
        off = np.hypot(*(result.estimate[-1] - result.leader[-1, :2]).T)  # the last row of estimate_error
        for i in range(result.scenario.n_robots):
            if np.isnan(first[i]):
                out.append((InformationWarning, (
                    f"robot {i + 1} never detected the leader: it steered by its initial guess, "
                    f"carried with the leader's known motion ({1e3 * off[i]:.1f} mm off at the end)"
                )))  # fmt: skip
            elif seen[i] == 0.0:
                last = np.flatnonzero(result.hits[:, i] > 0)
                if not len(last):  # pooled detection: it steered by the other robots' data alone
                    text = (
                        f"robot {i + 1} never saw the leader itself: it steered by the other robots' "
                        "detections"
                    )
                else:
                    text = (
                        f"robot {i + 1} saw the leader last at t = {result.t[last[-1]]:.2f} s; its estimate "
                        f"is then carried from the data it had"
                    )
                out.append((InformationWarning, f"{text} ({1e3 * off[i]:.1f} mm off at the end)"))
    for robot, other, first_t, last_t, samples in result.collision_spans():
        out.append((CollisionWarning, (
            f"robot {robot + 1} overlaps {_OTHER[other]} "
            f"in {samples} samples from t = {first_t:.2f} s to {last_t:.2f} s"
        )))  # fmt: skip
    return out


def warm_up() -> None:
    """Compile the kernels, or load them from the disk cache: a two-sample run of every mode,
    in an empty world and in one with an obstacle (the loop compiled for each: ``world_of``)."""
    from .ellipse import heuristic_ellipse
    from .world import Circle, World

    for mode in MODES:
        simulate(Scenario(mode=mode, duration=0.02), warn=False)
    simulate(Scenario(duration=0.02, world=World((Circle(1.0, 1.0, 0.05),))), warn=False)
    heuristic_ellipse([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
