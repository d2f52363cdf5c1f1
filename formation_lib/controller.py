"""Attraction-to-dynamical-target controller: set-point, eqs. (14)-(15), and law, eqs. (16)-(19).

Everything here is written in the robot's local reference frame (theta_i = 0, Fig. 4): the
robot needs only the target's position relative to itself and the target's speed and heading
relative to its own heading. This is the paper's central point, and it is what makes the
simulation invariant under any rigid motion of the world (tested).
"""

from __future__ import annotations

import numpy as np

from . import _validate as check
from .kinematics import wrap_angle

#: [m] below this distance the bearing gamma to the target is undefined; the set-point then
#: takes its limit for d_S -> 0, the target's own heading (eq. 14 with v = v_S, gamma = theta_S).
D_S_MIN = 1e-9


def linear_velocity(d_s, v_s, v_max, sigma):
    """Linear velocity of the control law, eq. (16).

    ``v = v_max - (v_max - v_S) exp(-d_S^2 / sigma^2)``: full speed far from the target,
    blending to the target's own speed as ``d_S -> 0``.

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
    v_max = check.positive("v_max", v_max)
    sigma = check.positive("sigma", sigma)
    return v_max - (v_max - v_s) * np.exp(-(d_s * d_s) / (sigma * sigma))


def setpoint_angle(target_xy, v_s, theta_s, v):
    """Set-point angle in the robot's local frame, eqs. (14)-(15) at theta_i = 0.

    ``theta_SP = gamma + arcsin((v_S / v) sin(theta_S - gamma))``, the heading that keeps the
    line of sight to the target at a constant bearing (eq. 13).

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
        True where ``|(v_S/v) sin(theta_S - gamma)| > 1``: the target runs faster across the
        line of sight than the robot can (only possible when ``v_S > v``, i.e. ``v_S > v_max``);
        the argument is clipped to [-1, 1], so the robot heads at right angles to the line of
        sight, the best it can do, and the caller warns.

    Notes
    -----
    When ``d_S < D_S_MIN`` the bearing is undefined and ``theta_sp = theta_S``, the limit of
    eq. (14) as the robot reaches its target.
    """
    xy = check.real_array("target_xy", target_xy, trailing=(2,), what="(..., 2)")
    v_s = check.real_array("v_s", v_s, low=0.0)
    theta_s = check.real_array("theta_s", theta_s)
    v = check.real_array("v", v, low=0.0)
    d = np.hypot(xy[..., 0], xy[..., 1])
    gamma = np.arctan2(xy[..., 1], xy[..., 0])
    ratio = np.where(v_s > 0.0, v_s / np.where(v > 0.0, v, 1.0), 0.0)
    ratio = np.where((v_s > 0.0) & (v <= 0.0), np.inf, ratio)
    arg = ratio * np.sin(theta_s - gamma)
    saturated = np.abs(arg) > 1.0
    theta_sp = gamma + np.arcsin(np.clip(arg, -1.0, 1.0))
    theta_sp = np.where(d < D_S_MIN, theta_s, theta_sp)
    return wrap_angle(theta_sp), saturated & (d >= D_S_MIN)


def angular_velocity(theta_sp, theta_sp_prev, omega_prev, dt, k_p):
    """Angular velocity of the control law, eqs. (17)-(19), from local quantities only.

    ``omega = omega_S + K_p theta_tilde`` with ``theta_tilde = theta_SP`` (eq. 18, local frame)
    and ``omega_S = d theta_SP / dt`` (eq. 19), the rate of the set-point in the world frame.
    That rate is taken as a backward difference over the last sample: the set-point moved by
    ``theta_SP[k] - theta_SP[k-1]`` relative to the robot, and the robot itself turned by
    ``omega[k-1] dt`` (its own odometry), so no global quantity is needed.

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
    dt = check.positive("dt", dt)
    k_p = check.positive("k_p", k_p)
    first = np.isnan(theta_sp_prev)
    delta = wrap_angle(np.where(first, 0.0, theta_sp - theta_sp_prev) + omega_prev * dt)
    omega_s = np.where(first, 0.0, delta / dt)
    return omega_s + k_p * theta_sp
