"""The leader (the paper's main target): a unicycle with a square body, section V.

The paper grants every follower the leader's velocities ``(v_MT, omega_MT)`` and its
orientation at each sample; only the leader's *position* has to be estimated from range data
(sections II-A and IV). The leader is driven by a commanded profile: keyframes
``(t, v, omega)`` joined by straight lines, held constant over each sample (zero-order hold)
and integrated with the exact arc of eq. (2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate as check
from .kinematics import unicycle_step


@dataclass(frozen=True)
class LeaderProfile:
    """Commanded velocities of the leader, piecewise linear between keyframes.

    Attributes
    ----------
    keyframes : tuple of (t, v, omega)
        Times [s] strictly increasing from 0, linear velocity [m/s] and angular velocity
        [rad/s]. Before the first and after the last keyframe the commands are held.
    """

    keyframes: tuple[tuple[float, float, float], ...]

    def __post_init__(self):
        usage = "keyframes must be a non-empty sequence of (t [s], v [m/s], omega [rad/s])"
        rows = self.keyframes
        if not isinstance(rows, list | tuple | np.ndarray) or len(rows) < 1:
            raise ValueError(f"{usage}, got {rows!r}")
        if any(not isinstance(row, list | tuple | np.ndarray) or len(row) != 3 for row in rows):
            raise ValueError(f"{usage}, got {rows!r}")
        kf = tuple(tuple(check.finite("keyframes", x) for x in row) for row in rows)
        times = [row[0] for row in kf]
        if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"keyframes times must start at 0 and increase strictly, got {times}")
        if any(row[1] < 0.0 for row in kf):
            raise ValueError("keyframes v must be >= 0 (the leader drives forwards)")
        object.__setattr__(self, "keyframes", kf)

    def commands(self, t):
        """Commanded ``(v, omega)`` at time(s) ``t`` [s]."""
        t = check.real_array("t", t)
        kf = np.asarray(self.keyframes)
        return np.interp(t, kf[:, 0], kf[:, 1]), np.interp(t, kf[:, 0], kf[:, 2])

    def rates(self, t):
        """Time derivatives ``(dv/dt, domega/dt)`` at ``t`` (right-hand slope of the profile)."""
        kf = np.asarray(self.keyframes)
        t = np.atleast_1d(check.real_array("t", t))
        if len(kf) == 1:
            z = np.zeros_like(t)
            return z, z
        seg = np.clip(np.searchsorted(kf[:, 0], t, side="right") - 1, 0, len(kf) - 2)
        inside = (t >= kf[0, 0]) & (t < kf[-1, 0])
        span = kf[seg + 1, 0] - kf[seg, 0]
        dv = np.where(inside, (kf[seg + 1, 1] - kf[seg, 1]) / span, 0.0)
        dw = np.where(inside, (kf[seg + 1, 2] - kf[seg, 2]) / span, 0.0)
        return dv, dw


@dataclass(frozen=True)
class LeaderTrajectory:
    """The leader's sampled motion: what the simulation and the followers share.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Sample times [s].
    pose : ndarray, shape (T, 3)
        World pose ``(x, y, theta)`` of the square's centre [m, m, rad].
    v, omega : ndarray, shape (T,)
        Commands held from ``t[k]`` to ``t[k+1]`` [m/s, rad/s].
    dv, domega : ndarray, shape (T,)
        Their time derivatives [m/s^2, rad/s^2], for the closed-form omega_S.
    """

    t: np.ndarray
    pose: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    dv: np.ndarray
    domega: np.ndarray


def leader_trajectory(profile: LeaderProfile, start_pose, dt: float, steps: int) -> LeaderTrajectory:
    """Integrate the leader's commands over ``steps`` samples of ``dt`` (eq. 2, exact arc).

    Parameters
    ----------
    profile : LeaderProfile
    start_pose : array_like, shape (3,)
        ``(x, y, theta)`` at t = 0 [m, m, rad].
    dt : float
        Sample time [s], > 0.
    steps : int
        Number of samples after t = 0, >= 0.
    """
    check.instance("profile", profile, LeaderProfile)
    start_pose = check.real_array("start_pose", start_pose, shape=(3,), what="(3,) = (x, y, theta)")
    dt = check.positive("dt", dt)
    steps = check.integer("steps", steps, minimum=0)
    t = np.arange(steps + 1) * dt
    v, omega = profile.commands(t)
    dv, domega = profile.rates(t)
    pose = np.empty((steps + 1, 3))
    pose[0] = np.asarray(start_pose, dtype=float)
    # Exact arc per step: a cumulative loop keeps rounding identical to a step-by-step robot.
    for k in range(steps):
        pose[k + 1] = unicycle_step(pose[k], v[k], omega[k], dt)
    return LeaderTrajectory(t=t, pose=pose, v=v, omega=omega, dv=dv, domega=domega)


def square_corners(pose, side: float) -> np.ndarray:
    """World corners, shape (4, 2), of the leader's square body of side ``side`` [m] at ``pose``."""
    pose = check.real_array("pose", pose, shape=(3,), what="(3,) = (x, y, theta)")
    h = 0.5 * check.positive("side", side)
    local = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
    c, s = np.cos(pose[2]), np.sin(pose[2])
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.asarray(pose[:2])
