"""The closed loop of sections II-V: leader, sensing, detection, virtual structure, control.

At every sample ``k`` (period ``dt``) each follower

1. casts its beams against the leader's body and turns the hits into common-frame points
   (not in ``exact`` mode);
2. updates its estimate of the leader's position: the true position (``exact``), the centre
   of the heuristic ellipse of its own points (``separate``) or of everybody's points pooled
   (``cooperative``), or, until ``n_data >= 3``, its initial guess carried along with the
   leader's known motion;
3. places its secondary target with eq. (1) in its local frame, from that estimate and the
   leader's orientation, and takes the target's speed and heading in closed form;
4. applies eqs. (14)-(19) for ``(v, omega)``, held over the sample (exact arc of eq. 2).

Then the leader moves, and every store of points is carried with the leader's known motion
(:mod:`formation_lib.detection`).

The loop below, in NumPy, is the reference. :func:`simulate` runs it compiled by default
(:mod:`formation_lib.engine`, the same steps, about 200 times faster) and keeps this one for
``engine="reference"`` and for what the compiled one does not cover.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import _validate as check
from .controller import angular_velocity, linear_velocity, setpoint_angle
from .detection import PointStore
from .kinematics import arc_displacement, to_local, unicycle_step, wrap_angle
from .leader import LeaderTrajectory, leader_trajectory
from .parameters import Scenario
from .sensing import cast_rays
from .virtual_structure import secondary_target, secondary_target_velocity


class FeasibilityWarning(UserWarning):
    """A secondary target needs more speed than v_max somewhere on the leader's path."""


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
        leader = leader_trajectory(
            scenario.leader.profile, scenario.leader.start_pose, scenario.dt, scenario.steps
        )
    D = np.asarray(scenario.formation.D)[None, :]
    phi = scenario.formation.phi[None, :]
    v_s, _, _ = secondary_target_velocity(leader.v[:, None], leader.omega[:, None], D, phi)
    return v_s


def check_feasibility(scenario: Scenario, leader: LeaderTrajectory | None = None) -> Feasibility:
    """Check, before a run, that every node stays within v_max along the leader's path.

    ``leader`` is the scenario's leader trajectory if already computed.
    """
    check.instance("scenario", scenario, Scenario)
    if leader is not None:
        check.instance("leader", leader, LeaderTrajectory)
    if leader is None:
        leader = leader_trajectory(
            scenario.leader.profile, scenario.leader.start_pose, scenario.dt, scenario.steps
        )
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


@dataclass(frozen=True)
class SimResult:
    """Everything a run produced, sampled at ``t`` (T+1 samples, N robots).

    Arrays are indexed ``[k]`` or ``[k, i]`` (sample, robot). Positions are world [m],
    angles [rad]. Quantities that do not exist yet are NaN (the ellipse before detection).

    Attributes
    ----------
    scenario : Scenario
    t : (T+1,) sample times [s]
    leader : (T+1, 3) the leader's true pose
    pose : (T+1, N, 3) the followers' poses
    target : (T+1, N, 2) the true secondary targets (eq. 1 with the true leader)
    estimate : (T+1, N, 2) each robot's estimate of the leader's position
    d_S : (T+1, N) distance error, robot to its true secondary target
    e_theta : (T+1, N) orientation error, robot heading minus its node's heading, wrapped
    theta_tilde : (T+1, N) heading error to the set-point, eq. (18)
    v, omega : (T+1, N) commands, eqs. (16)-(17)
    ellipse : (T+1, N, 5) ``(h, k, a, b, angle)`` of the ellipse each robot uses
    n_points : (T+1, N) range points n_data behind that ellipse
    saturated : (T+1, N) whether the set-point's arcsin argument was clipped
    """

    scenario: Scenario
    t: np.ndarray
    leader: np.ndarray
    pose: np.ndarray
    target: np.ndarray
    estimate: np.ndarray
    d_S: np.ndarray
    e_theta: np.ndarray
    theta_tilde: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    ellipse: np.ndarray
    n_points: np.ndarray
    saturated: np.ndarray

    @property
    def estimate_error(self) -> np.ndarray:
        """Distance of each robot's leader estimate from the true leader, (T+1, N) [m]."""
        return np.hypot(*(self.estimate - self.leader[:, None, :2]).transpose(2, 0, 1))

    def steady_state_error(self, fraction: float = 0.1) -> np.ndarray:
        """Mean distance error d_S over the last ``fraction`` of the run, per robot [m]."""
        if not 0.0 < check.finite("fraction", fraction) <= 1.0:
            raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
        start = int(np.floor(len(self.t) * (1.0 - fraction)))
        return self.d_S[start:].mean(axis=0)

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
        rep = lambda a: np.repeat(a, N)  # noqa: E731  per-sample value for every robot
        frame = {
            "t": rep(self.t),
            "robot": np.tile(np.arange(N), T),
            "x": self.pose[..., 0].ravel(),
            "y": self.pose[..., 1].ravel(),
            "theta": self.pose[..., 2].ravel(),
            "target_x": self.target[..., 0].ravel(),
            "target_y": self.target[..., 1].ravel(),
            "d_S": self.d_S.ravel(),
            "e_theta": self.e_theta.ravel(),
            "theta_tilde": self.theta_tilde.ravel(),
            "v": self.v.ravel(),
            "omega": self.omega.ravel(),
            "leader_x": rep(self.leader[:, 0]),
            "leader_y": rep(self.leader[:, 1]),
            "leader_theta": rep(self.leader[:, 2]),
            "estimate_x": self.estimate[..., 0].ravel(),
            "estimate_y": self.estimate[..., 1].ravel(),
            "estimate_error": self.estimate_error.ravel(),
            "ellipse_h": self.ellipse[..., 0].ravel(),
            "ellipse_k": self.ellipse[..., 1].ravel(),
            "ellipse_a": self.ellipse[..., 2].ravel(),
            "ellipse_b": self.ellipse[..., 3].ravel(),
            "ellipse_angle": self.ellipse[..., 4].ravel(),
            "n_points": self.n_points.ravel(),
            "saturated": self.saturated.ravel(),
        }
        return pd.DataFrame(frame)


def simulate(scenario: Scenario, *, warn: bool = True, engine: str = "auto") -> SimResult:
    """Run one scenario of the paper's closed loop; see the module notes.

    Parameters
    ----------
    scenario : Scenario
        All parameters; :func:`formation_lib.scenarios.paper` gives the paper's.
    warn : bool
        Issue a :class:`FeasibilityWarning` if a node needs more than v_max somewhere.
    engine : {"auto", "fast", "reference"}
        ``"reference"``: the loop below, in NumPy, step by step. ``"fast"``: the same loop
        compiled (:mod:`formation_lib.engine`, about 200 times faster); a ValueError
        says why if it cannot run the scenario. ``"auto"`` (default): the fast engine when it
        can run the scenario, the reference otherwise. Both give the same results to
        rounding (tested to 1e-9 m); each gives the same bits on every run.

    Returns
    -------
    SimResult
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    from . import engine as fast

    sc = scenario
    use = fast.choose(sc, engine)
    if use == "fast":
        prepared = fast.prepare(sc)
        leader, v_s = prepared.leader, prepared.v_s
    else:
        leader = leader_trajectory(sc.leader.profile, sc.leader.start_pose, sc.dt, sc.steps)
        v_s = node_speeds(sc, leader) if warn else None
    if warn:
        feas = _feasibility(v_s, leader.t, sc.robot.v_max)
        if not feas.feasible:
            warnings.warn(FeasibilityWarning(feas.message(sc.robot.v_max)), stacklevel=2)
    if use == "fast":
        return SimResult(scenario=sc, t=leader.t, leader=leader.pose, **fast.run(sc, prepared))
    return SimResult(scenario=sc, t=leader.t, leader=leader.pose, **_reference_loop(sc, leader))


def empty_outputs(T: int, n: int) -> dict:
    """Arrays, to be filled, of the per-sample fields of :class:`SimResult` but ``target``."""
    return {
        "pose": np.empty((T, n, 3)),
        "estimate": np.empty((T, n, 2)),
        "d_S": np.empty((T, n)),
        "e_theta": np.empty((T, n)),
        "theta_tilde": np.empty((T, n)),
        "v": np.empty((T, n)),
        "omega": np.empty((T, n)),
        "ellipse": np.empty((T, n, 5)),
        "n_points": np.empty((T, n), dtype=np.int64),
        "saturated": np.empty((T, n), dtype=bool),
    }


def _reference_loop(sc: Scenario, leader: LeaderTrajectory) -> dict:
    """The closed loop in NumPy, sample by sample: the fields of :class:`SimResult`."""
    dt, steps, n = sc.dt, sc.steps, sc.n_robots
    D = np.asarray(sc.formation.D)
    phi = sc.formation.phi
    v_max, sigma, k_p = sc.robot.v_max, sc.controller.sigma, sc.controller.k_p
    directions = sc.sensors.directions
    cooperative = sc.mode == "cooperative"
    sensing = sc.mode != "exact"
    rng = np.random.default_rng(sc.seed)
    noise = None if sc.sensors.noiseless else (rng, sc.sensors.noise_std, sc.sensors.outlier_prob)

    n_stores = 1 if cooperative else n
    det = sc.detection
    stores = [PointStore(det.memory, det.eps, det.method, det.min_points) for _ in range(n_stores)]
    store_of = [0] * n if cooperative else list(range(n))
    if sc.initial_guess is None:
        guesses = np.tile(leader.pose[0, :2], (n, 1))
    else:
        guesses = np.asarray(sc.initial_guess, dtype=float)
    # Pooling robots share one estimate; their first guess is the mean of their guesses.
    est = guesses.mean(axis=0, keepdims=True) if cooperative else guesses.copy()
    ell = np.full((n_stores, 5), np.nan)

    pose = np.asarray(sc.initial_poses, dtype=float).copy()
    sp_prev = np.full(n, np.nan)
    omega_prev = np.zeros(n)

    T = steps + 1
    out = empty_outputs(T, n)
    out["target"] = np.empty((T, n, 2))

    for k in range(T):
        lp = leader.pose[k]
        v_l, w_l = leader.v[k], leader.omega[k]

        if sensing:
            hits, _ = cast_rays(
                pose, sc.robot.radius, directions, sc.sensors.max_range, lp, sc.leader.side, noise
            )
            for s, store in enumerate(stores):
                new = hits.reshape(-1, 2) if cooperative else hits[s]
                if store.add(new) and store.ready:
                    e = store.ellipse()
                    ell[s] = (*e.center, e.a, e.b, e.angle)
                    est[s] = e.center
            robot_est = est[store_of]
            robot_ell = ell[store_of]
        else:
            robot_est = np.broadcast_to(lp[:2], (n, 2))
            robot_ell = np.full((n, 5), np.nan)

        # Controller, in each robot's local frame (theta_i = 0).
        rel = np.stack([to_local(robot_est[i], pose[i]) for i in range(n)])
        rel_heading = wrap_angle(lp[2] - pose[:, 2])
        tgt_local = secondary_target(np.column_stack([rel, rel_heading]), D, phi)
        v_s, beta, _ = secondary_target_velocity(v_l, w_l, D, phi)
        theta_s_local = rel_heading + beta
        d_est = np.hypot(tgt_local[:, 0], tgt_local[:, 1])
        v = linear_velocity(d_est, v_s, v_max, sigma)
        sp, sat = setpoint_angle(tgt_local, v_s, theta_s_local, v)
        w = angular_velocity(sp, sp_prev, omega_prev, dt, k_p)

        true_target = secondary_target(np.broadcast_to(lp, (n, 3)), D, phi)
        out["pose"][k] = pose
        out["target"][k] = true_target
        out["estimate"][k] = robot_est
        out["d_S"][k] = np.hypot(*(true_target - pose[:, :2]).T)
        out["e_theta"][k] = wrap_angle(pose[:, 2] - (lp[2] + beta))
        out["theta_tilde"][k] = sp
        out["v"][k] = v
        out["omega"][k] = w
        out["ellipse"][k] = robot_ell
        out["n_points"][k] = [stores[store_of[i]].n_points for i in range(n)] if sensing else 0
        out["saturated"][k] = sat
        if k == steps:
            break

        pose = unicycle_step(pose, v, w, dt)
        sp_prev, omega_prev = sp, w
        if sensing:
            # Carry the data and the estimates with the leader's known motion (speed, turn
            # rate, orientation), rotating about each store's current estimate.
            dx, dy, dth = arc_displacement(lp[2], v_l, w_l, dt)
            for s, store in enumerate(stores):
                store.carry(est[s], (dx, dy), float(dth))
            est = est + np.array([dx, dy])
            ell[:, :2] += np.array([dx, dy])
            ell[:, 4] = (ell[:, 4] + dth + 0.5 * np.pi) % np.pi - 0.5 * np.pi

    return out
