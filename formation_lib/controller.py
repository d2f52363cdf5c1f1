"""Attraction-to-dynamical-target controller: set-point, eqs. (14)-(15), and law, eqs. (16)-(19).

Each equation has one name, its kernel: :func:`speed` (eq. 16), :func:`setpoint` (eqs. 14-15),
:func:`turn_rate` (eqs. 17-19) and :func:`facing_speed`. They take numbers, as the loop calls
them; over arrays, ``np.vectorize(setpoint)`` and so on (notebook 01 checks eq. (14) so
against its SymPy derivation). Their inputs are checked where they enter the model, in the
scenario's parameters.

Everything here is written in the robot's local reference frame (theta_i = 0, Fig. 4): the
robot needs only the target's position relative to itself and the target's speed and heading
relative to its own heading. This is the paper's central point, and it is what makes the
simulation invariant under any rigid motion of the world (tested).
"""

from __future__ import annotations

import math

import numpy as np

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
