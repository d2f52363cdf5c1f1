"""Unicycle kinematics, eq. (2), and the change to a robot's local frame.

The pose of a unicycle is ``(x, y, theta)`` in metres and radians. Eq. (2) is integrated
with the *exact arc*: over one sample the commands ``(v, omega)`` are held (zero-order hold,
as a robot's controller applies them), and the unicycle then moves exactly along a circular
arc of radius ``v / omega`` (a straight segment when ``omega = 0``). Unlike Euler's method
this has no integration error for piecewise-constant commands, so a robot driven with the
leader's commands retraces the leader's path to rounding error.

The kernels (:func:`wrap`, :func:`arc`, :func:`local_point`) are what the closed loop runs;
the functions below them validate their input and apply the kernels to arrays.
"""

from __future__ import annotations

import math

import numpy as np

from . import _validate as check
from .jit import kernel

_SMALL_TURN = 1e-6  # [rad] below this half-turn per step the arc's chord uses its series


@kernel
def wrap(a):
    """An angle (or an array of them) wrapped to [-pi, pi) [rad]."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@kernel
def arc(theta, v, omega, dt):
    """Eq. (2) over one sample with the commands held: the exact arc.

    Returns the world displacement ``(dx, dy)`` [m] and the heading change ``dtheta``
    [rad] of a unicycle heading ``theta`` that drives at ``v`` [m/s] and turns at ``omega``
    [rad/s] for ``dt`` [s]. The chord of the arc, ``v dt sin(dtheta/2) / (dtheta/2)``, lies
    along the mid-step heading; its series is used below ``_SMALL_TURN`` so that
    ``omega -> 0`` is exact and smooth.
    """
    dtheta = omega * dt
    half = 0.5 * dtheta
    if abs(half) < _SMALL_TURN:
        ratio = 1.0 - half * half / 6.0
    else:
        ratio = math.sin(half) / half
    chord = v * dt * ratio
    mid = theta + half
    return chord * math.cos(mid), chord * math.sin(mid), dtheta


@kernel
def rotate_into(qx, qy, c, s):
    """A vector ``(qx, qy)`` in a frame turned by the angle of cosine ``c`` and sine ``s``."""
    return c * qx + s * qy, -s * qx + c * qy


@kernel
def local_point(px, py, x, y, theta):
    """A world point ``(px, py)`` in the local reference frame of a robot at ``(x, y, theta)``.

    The local frame (LRF) has its origin at the robot and its x axis along the heading; it is
    the frame in which the paper writes the controller (theta_i = 0, Fig. 4).
    """
    return rotate_into(px - x, py - y, math.cos(theta), math.sin(theta))


@kernel
def world_point(lx, ly, x, y, theta):
    """Inverse of :func:`local_point`: a point of the LRF of ``(x, y, theta)`` in the world."""
    c, s = math.cos(theta), math.sin(theta)
    return c * lx - s * ly + x, s * lx + c * ly + y


@kernel
def wheel_limits(v, omega, wheel_base, wheel_speed_max):
    """The commands a differential-drive robot executes for ``(v, omega)``, and whether they changed.

    Each wheel runs at ``v -/+ omega b/2`` (``b`` the wheel base) and is clipped to
    ``+/- wheel_speed_max`` on its own; the robot then drives at the mean of the wheel speeds
    and turns at their difference over ``b``.
    """
    half = 0.5 * wheel_base
    left = v - omega * half
    right = v + omega * half
    top = wheel_speed_max
    cl = min(max(left, -top), top)
    cr = min(max(right, -top), top)
    if cl == left and cr == right:
        return v, omega, False
    return 0.5 * (cl + cr), (cr - cl) / wheel_base, True


_arc = np.vectorize(arc, otypes=[float, float, float])
_local = np.vectorize(local_point, otypes=[float, float])
_world = np.vectorize(world_point, otypes=[float, float])


def wrap_angle(angle):
    """Wrap angles to the interval [-pi, pi), :func:`wrap` for any array.

    Parameters
    ----------
    angle : float or array_like
        Angle(s) in radians.

    Returns
    -------
    float or ndarray
        ``angle`` shifted by a multiple of 2 pi into [-pi, pi).
    """
    return wrap(np.asarray(check.real_array("angle", angle, allow_nan=True), dtype=float))


def arc_displacement(theta, v, omega, dt):
    """Displacement of a unicycle over one step of the exact arc, eq. (2) (:func:`arc`).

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
    theta, v, omega = (check.real_array(n, a) for n, a in (("theta", theta), ("v", v), ("omega", omega)))
    return _arc(theta, v, omega, check.positive("dt", dt))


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
    dx, dy, dth = arc_displacement(pose[..., 2], v, omega, dt)
    out = np.empty(np.broadcast_shapes(pose.shape, np.shape(dx) + (3,)))
    out[..., 0] = pose[..., 0] + dx
    out[..., 1] = pose[..., 1] + dy
    out[..., 2] = wrap(pose[..., 2] + dth)
    return out


def to_local(points, pose) -> np.ndarray:
    """World points, shape (..., 2), in the local frame of a robot at ``pose`` (:func:`local_point`)."""
    pose = check.real_array("pose", pose, shape=(3,), what="(3,) = (x, y, theta)")
    p = check.real_array("points", points, trailing=(2,), what="(..., 2)")
    return np.stack(_local(p[..., 0], p[..., 1], *pose), axis=-1)


def to_world(points, pose) -> np.ndarray:
    """Inverse of :func:`to_local`: points given in the LRF of ``pose`` to the world frame."""
    pose = check.real_array("pose", pose, shape=(3,), what="(3,) = (x, y, theta)")
    p = check.real_array("points", points, trailing=(2,), what="(..., 2)")
    return np.stack(_world(p[..., 0], p[..., 1], *pose), axis=-1)
