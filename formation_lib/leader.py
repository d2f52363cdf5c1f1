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
from .jit import kernel
from .kinematics import arc, to_world, wrap
from .parameters import LeaderProfile

__all__ = ["LeaderProfile", "LeaderTrajectory", "leader_poses", "leader_trajectory", "square_corners"]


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


@kernel
def leader_poses(start, v, omega, dt):
    """The leader's world poses, shape (T, 3): eq. (2), exact arc, from ``start`` (3,) under the
    commands ``v, omega`` (T,) held over each sample of ``dt``."""
    T = v.shape[0]
    pose = np.empty((T, 3))
    pose[0, 0], pose[0, 1], pose[0, 2] = start[0], start[1], start[2]
    for k in range(T - 1):
        dx, dy, dth = arc(pose[k, 2], v[k], omega[k], dt)
        pose[k + 1, 0] = pose[k, 0] + dx
        pose[k + 1, 1] = pose[k, 1] + dy
        pose[k + 1, 2] = wrap(pose[k, 2] + dth)
    return pose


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
    pose = leader_poses(np.asarray(start_pose, dtype=float), v, omega, dt)
    return LeaderTrajectory(t=t, pose=pose, v=v, omega=omega, dv=dv, domega=domega)


def square_corners(pose, side: float) -> np.ndarray:
    """World corners, shape (4, 2), of the leader's square body of side ``side`` [m] at ``pose``."""
    pose = check.real_array("pose", pose, shape=(3,), what="(3,) = (x, y, theta)")
    h = 0.5 * check.positive("side", side)
    return to_world(np.array([[h, h], [-h, h], [-h, -h], [h, -h]]), pose)
