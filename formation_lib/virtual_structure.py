"""The dynamical virtual structure: secondary targets around the main target, eq. (1).

Node ``i`` of the structure, the secondary target ``T_i``, sits at distance ``D_i`` and angle
``Phi_i`` from the main target (the leader), measured from the leader's heading. Because the
node is rigidly attached to the leader, its velocity follows from the leader's
``(v_MT, omega_MT)`` in closed form; the paper only says it is "computed from (1)", and the
derivation is checked symbolically in ``notebooks/01_setpoint_derivation.ipynb``.
"""

from __future__ import annotations

import math

import numpy as np

from . import _validate as check
from .jit import kernel


@kernel
def node_position(x_mt, y_mt, theta_mt, D, phi):
    """Eq. (1): the secondary target at distance ``D`` [m] and angle ``phi`` [rad] from the main
    target ``(x_MT, y_MT, theta_MT)``, in the frame the main target is given in."""
    ang = theta_mt + phi
    return x_mt + D * math.cos(ang), y_mt + D * math.sin(ang)


@kernel
def node_motion(v_mt, omega_mt, D, phi, dv_mt, domega_mt):
    """Speed ``v_S``, heading ``beta`` and turn rate ``omega_S`` of a node, from eq. (1).

    Differentiating eq. (1) with ``d theta_MT/dt = omega_MT`` gives the node's velocity in the
    main target's frame::

        u = v_MT - D omega_MT sin(Phi),   w = D omega_MT cos(Phi)
        v_S = sqrt(u^2 + w^2),            beta = atan2(w, u)

    and its heading in any frame is ``theta_MT + beta``. Differentiating once more::

        omega_S = omega_MT + (u dw/dt - w du/dt) / v_S^2,

    ``omega_MT`` for a node at rest (``v_S = 0``, where beta is 0).
    """
    s, c = math.sin(phi), math.cos(phi)
    u = v_mt - D * omega_mt * s
    w = D * omega_mt * c
    du = dv_mt - D * domega_mt * s
    dw = D * domega_mt * c
    v_s = math.hypot(u, w)
    beta = math.atan2(w, u)
    omega_s = omega_mt + (u * dw - w * du) / (v_s * v_s) if v_s > 0.0 else omega_mt
    return v_s, beta, omega_s


_position = np.vectorize(node_position, otypes=[float, float])
_motion = np.vectorize(node_motion, otypes=[float, float, float])


def _distances(D):
    D = check.real_array("D", D)
    if np.any(D <= 0.0):
        raise ValueError(f"D must be > 0, got {float(D.min())!r}")
    return D


def secondary_target(main_target, D, phi):
    """Position of the secondary target, eq. (1) (:func:`node_position` on arrays).

    Parameters
    ----------
    main_target : array_like, shape (..., 3)
        ``(x_MT, y_MT, theta_MT)`` of the main target in the frame of interest (in the paper
        the local frame of robot i) [m, m, rad].
    D, phi : float or array_like
        Distance [m], > 0, and angle [rad] of the node from the main target.

    Returns
    -------
    ndarray, shape (..., 2)
        ``(x_S, y_S)`` in the same frame.
    """
    mt = check.real_array("main_target", main_target, trailing=(3,), what="(..., 3) = (x, y, theta)")
    D, phi = _distances(D), check.real_array("phi", phi)
    return np.stack(_position(mt[..., 0], mt[..., 1], mt[..., 2], D, phi), axis=-1)


def secondary_target_velocity(v_mt, omega_mt, D, phi, dv_mt=0.0, domega_mt=0.0):
    """Speed, heading and turn rate of a secondary target (:func:`node_motion` on arrays).

    Parameters
    ----------
    v_mt, omega_mt : float or ndarray
        Main target's linear [m/s] and angular [rad/s] velocity.
    D, phi : float or ndarray
        Node distance [m], > 0, and angle [rad].
    dv_mt, domega_mt : float or ndarray
        Their time derivatives [m/s^2, rad/s^2]; zero for constant commands.

    Returns
    -------
    v_S : ndarray
        Node speed [m/s] (eq. 3's ``v_S``).
    beta : ndarray
        Node heading relative to the main target's heading [rad]; 0 when ``v_S = 0``.
    omega_S : ndarray
        Rate of the node's heading [rad/s]; ``omega_MT`` when ``v_S = 0``.
    """
    args = [check.real_array(n, a) for n, a in (("v_mt", v_mt), ("omega_mt", omega_mt))]
    args += [_distances(D), check.real_array("phi", phi)]
    args += [check.real_array(n, a) for n, a in (("dv_mt", dv_mt), ("domega_mt", domega_mt))]
    return _motion(*args)


@kernel
def node_track(v_mt, omega_mt, D, phi):
    """Speed v_S [m/s] and heading beta [rad] of every node (N) at every sample (T), each (T, N):
    :func:`node_motion` for commands held over each sample."""
    T, N = v_mt.shape[0], D.shape[0]
    v_s = np.empty((T, N))
    beta = np.empty((T, N))
    for k in range(T):
        for i in range(N):
            v_s[k, i], beta[k, i], _ = node_motion(v_mt[k], omega_mt[k], D[i], phi[i], 0.0, 0.0)
    return v_s, beta
