"""Attraction-to-dynamical-target controller: set-point, eqs. (14)-(15), and law, eqs. (16)-(19).

Everything here is written in the robot's local reference frame (theta_i = 0, Fig. 4): the
robot needs only the target's position relative to itself and the target's speed and heading
relative to its own heading. This is the paper's central point, and it is what makes the
simulation invariant under any rigid motion of the world (tested).
"""

from __future__ import annotations

import math

import numpy as np

from . import _validate as check
from .jit import kernel
from .kinematics import wrap

#: [m] below this distance the bearing gamma to the target is undefined; the set-point then
#: takes its limit for d_S -> 0, the target's own heading (eq. 14 with v = v_S, gamma = theta_S).
D_S_MIN = 1e-9


@kernel
def speed(d_s, v_s, v_max, sigma):
    """Eq. (16): ``v = v_max - (v_max - v_S) exp(-d_S^2 / sigma^2)``, full speed far from the
    target, blending to the target's own speed as ``d_S -> 0`` [m/s]."""
    return v_max - (v_max - v_s) * math.exp(-(d_s * d_s) / (sigma * sigma))


@kernel
def setpoint(tx, ty, v_s, theta_s, v):
    """Eq. (14) in the robot's local frame (theta_i = 0): the set-point angle and whether it saturated.

    ``theta_SP = gamma + arcsin((v_S / v) sin(theta_S - gamma))``, the heading that keeps the
    line of sight to the target ``(tx, ty)`` [m] at a constant bearing ``gamma`` (eq. 13), for
    a target moving at ``v_S`` [m/s] with heading ``theta_S`` [rad] and a robot at ``v`` [m/s].
    Returns ``theta_SP`` wrapped to [-pi, pi) and whether ``|(v_S/v) sin(theta_S - gamma)| > 1``
    (the target runs faster across the line of sight than the robot can; the argument is then
    clipped, so the robot heads at right angles to the line of sight, the best it can do).
    Below ``D_S_MIN`` the bearing is undefined and ``theta_SP = theta_S``, the limit of eq. (14)
    as the robot reaches its target.
    """
    d = math.hypot(tx, ty)
    gamma = math.atan2(ty, tx)
    if v_s > 0.0:
        ratio = v_s / v if v > 0.0 else np.inf
    else:
        ratio = 0.0
    arg = ratio * math.sin(theta_s - gamma)
    if d < D_S_MIN:
        return wrap(theta_s), False
    clipped = 1.0 if arg > 1.0 else (-1.0 if arg < -1.0 else arg)
    return wrap(gamma + math.asin(clipped)), abs(arg) > 1.0


@kernel
def turn_rate(theta_sp, theta_sp_prev, omega_prev, dt, k_p):
    """Eqs. (17)-(19) from local quantities only: ``omega = omega_S + K_p theta_tilde``.

    ``theta_tilde = theta_SP`` (eq. 18, local frame) and ``omega_S = d theta_SP / dt``
    (eq. 19), the rate of the set-point in the world frame. That rate is a backward
    difference over the last sample: the set-point moved by ``theta_SP[k] - theta_SP[k-1]``
    relative to the robot, and the robot itself turned by ``omega[k-1] dt`` (its own
    odometry), so no global quantity is needed. ``theta_sp_prev`` is NaN on the first
    sample, where the feed-forward is taken as zero.
    """
    if math.isnan(theta_sp_prev):
        omega_s = 0.0
    else:
        omega_s = wrap((theta_sp - theta_sp_prev) + omega_prev * dt) / dt
    return omega_s + k_p * theta_sp


@kernel
def facing_speed(v, theta_tilde):
    """Eq. (16)'s speed given up as the robot faces away from its set-point: ``v max(0, cos theta_tilde)``.

    A robot drives forward only as far as it faces where it should head: the projection of
    its heading on the set-point direction of eq. (14). This is the speed law of Aicardi,
    Casalino, Bicchi and Balestrino ("Closed loop steering of unicycle-like vehicles via
    Lyapunov techniques", IEEE Robotics & Automation Magazine 2(1), 1995: ``u = gamma e cos
    alpha``), cut at zero so that a robot turned away stops and turns rather than backs up.
    The paper leaves it open: its unicycle turns as fast as eq. (19) asks, so ``theta_tilde``
    stays near zero and the factor near one. On wheels with a top turn rate the set-point can
    swing faster than the robot turns (a robot passing within a sample's step of its node), and
    the heading error left then closes at ``K_p`` alone; driving on at ``v`` meanwhile carries
    the robot off its node (the drive study). The set-point itself is computed with the
    speed of eq. (16), ``v``; only the speed driven is scaled.
    """
    return v * max(0.0, math.cos(theta_tilde))


_speed = np.vectorize(speed, otypes=[float])
_setpoint = np.vectorize(setpoint, otypes=[float, bool])
_turn_rate = np.vectorize(turn_rate, otypes=[float])


def linear_velocity(d_s, v_s, v_max, sigma):
    """Linear velocity of the control law, eq. (16) (:func:`speed` on arrays).

    Parameters
    ----------
    d_s : float or ndarray
        Distance to the target [m], >= 0.
    v_s : float or ndarray
        Target speed [m/s], >= 0.
    v_max, sigma : float
        Maximum speed [m/s] and blend width [m], both > 0 (section III-B).
    """
    d_s = check.real_array("d_s", d_s, low=0.0)
    v_s = check.real_array("v_s", v_s, low=0.0)
    return _speed(d_s, v_s, check.positive("v_max", v_max), check.positive("sigma", sigma))


def setpoint_angle(target_xy, v_s, theta_s, v):
    """Set-point angle in the robot's local frame, eqs. (14)-(15) at theta_i = 0 (:func:`setpoint`).

    Parameters
    ----------
    target_xy : array_like, shape (..., 2)
        Target position in the robot's local frame [m]; its polar angle is ``gamma_i``.
    v_s : float or ndarray
        Target speed [m/s].
    theta_s : float or ndarray
        Target heading in the robot's local frame [rad].
    v : float or ndarray
        Robot speed from eq. (16) [m/s].

    Returns
    -------
    theta_sp : ndarray
        Set-point angle relative to the robot's heading, wrapped to [-pi, pi) [rad].
    saturated : ndarray of bool
        Where the arcsin argument left [-1, 1] and was clipped (only possible when
        ``v_S > v``); see :func:`setpoint`.
    """
    xy = check.real_array("target_xy", target_xy, trailing=(2,), what="(..., 2)")
    v_s = check.real_array("v_s", v_s, low=0.0)
    theta_s = check.real_array("theta_s", theta_s)
    v = check.real_array("v", v, low=0.0)
    return _setpoint(xy[..., 0], xy[..., 1], v_s, theta_s, v)


def angular_velocity(theta_sp, theta_sp_prev, omega_prev, dt, k_p):
    """Angular velocity of the control law, eqs. (17)-(19) (:func:`turn_rate` on arrays).

    Parameters
    ----------
    theta_sp, theta_sp_prev : ndarray
        Local set-point now and one sample ago [rad]; ``theta_sp_prev`` NaN on the first
        sample, where the feed-forward is taken as zero.
    omega_prev : ndarray
        The robot's angular velocity over the last sample [rad/s].
    dt, k_p : float
        Sample time [s] and proportional gain [1/s], both > 0.
    """
    theta_sp = check.real_array("theta_sp", theta_sp)
    theta_sp_prev = check.real_array("theta_sp_prev", theta_sp_prev, allow_nan=True)
    omega_prev = check.real_array("omega_prev", omega_prev)
    dt, k_p = check.positive("dt", dt), check.positive("k_p", k_p)
    return _turn_rate(theta_sp, theta_sp_prev, omega_prev, dt, k_p)
