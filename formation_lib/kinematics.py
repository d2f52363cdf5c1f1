"""Unicycle kinematics, eq. (2), and the planar rigid-motion helpers used everywhere.

The pose of a unicycle is ``(x, y, theta)`` in metres and radians. Eq. (2) is integrated
with the *exact arc*: over one sample the commands ``(v, omega)`` are held (zero-order hold,
as a robot's controller applies them), and the unicycle then moves exactly along a circular
arc of radius ``v / omega`` (a straight segment when ``omega = 0``). Unlike Euler's method
this has no integration error for piecewise-constant commands, so a robot driven with the
leader's commands retraces the leader's path to rounding error.
"""

from __future__ import annotations

import numpy as np

from . import _validate as check

_SMALL_TURN = 1e-6  # [rad] below this turn per step the arc formula uses its series


def wrap_angle(angle):
    """Wrap angles to the interval [-pi, pi).

    Parameters
    ----------
    angle : float or array_like
        Angle(s) in radians.

    Returns
    -------
    float or ndarray
        ``angle`` shifted by a multiple of 2 pi into [-pi, pi).
    """
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def arc_displacement(theta, v, omega, dt):
    """Displacement of a unicycle over one step of the exact arc, eq. (2).

    Parameters
    ----------
    theta : float or ndarray
        Heading at the start of the step [rad].
    v, omega : float or ndarray
        Linear [m/s] and angular [rad/s] velocity held over the step.
    dt : float
        Step length [s].

    Returns
    -------
    dx, dy, dtheta : ndarray
        World-frame displacement [m] and heading change [rad].
    """
    theta = np.asarray(theta, dtype=float)
    v = np.asarray(v, dtype=float)
    dtheta = np.asarray(omega, dtype=float) * dt
    # Chord length of the arc, written through sinc so that omega -> 0 is exact and smooth:
    # |chord| = v dt * sin(dtheta/2) / (dtheta/2), along the mid-step heading.
    half = 0.5 * dtheta
    small = np.abs(half) < _SMALL_TURN
    safe = np.where(small, 1.0, half)
    ratio = np.where(small, 1.0 - half * half / 6.0, np.sin(safe) / safe)
    chord = v * dt * ratio
    mid = theta + half
    return chord * np.cos(mid), chord * np.sin(mid), dtheta


def unicycle_step(pose, v, omega, dt):
    """Advance unicycle pose(s) by one sample of eq. (2) with the exact arc.

    Parameters
    ----------
    pose : array_like, shape (..., 3)
        ``(x, y, theta)`` [m, m, rad].
    v, omega : float or array_like, shape (...)
        Commands held over the step [m/s, rad/s].
    dt : float
        Step length [s].

    Returns
    -------
    ndarray, shape (..., 3)
        The pose after the step, heading wrapped to [-pi, pi).
    """
    pose = check.real_array("pose", pose, trailing=(3,), what="(..., 3) = (x, y, theta)")
    v, omega = check.real_array("v", v), check.real_array("omega", omega)
    dt = check.positive("dt", dt)
    dx, dy, dth = arc_displacement(pose[..., 2], v, omega, dt)
    out = np.empty(np.broadcast_shapes(pose.shape, np.shape(dx) + (3,)))
    out[..., 0] = pose[..., 0] + dx
    out[..., 1] = pose[..., 1] + dy
    out[..., 2] = wrap_angle(pose[..., 2] + dth)
    return out


def rotation(angle: float) -> np.ndarray:
    """2x2 rotation matrix of ``angle`` radians (counter-clockwise)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def to_local(points, pose) -> np.ndarray:
    """Express world points in the local reference frame (LRF) of a robot at ``pose``.

    The LRF has its origin at the robot and its x axis along the heading; it is the frame
    in which the paper writes the controller (theta_i = 0, Fig. 4).
    """
    pose = check.real_array("pose", pose, shape=(3,), what="(3,) = (x, y, theta)")
    p = check.real_array("points", points, trailing=(2,), what="(..., 2)") - pose[:2]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return np.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]], axis=-1)


def to_world(points, pose) -> np.ndarray:
    """Inverse of :func:`to_local`: points given in the LRF of ``pose`` to the world frame."""
    pose = check.real_array("pose", pose, shape=(3,), what="(3,) = (x, y, theta)")
    p = check.real_array("points", points, trailing=(2,), what="(..., 2)")
    c, s = np.cos(pose[2]), np.sin(pose[2])
    x = c * p[..., 0] - s * p[..., 1] + pose[0]
    y = s * p[..., 0] + c * p[..., 1] + pose[1]
    return np.stack([x, y], axis=-1)
