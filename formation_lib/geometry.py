"""Ellipses as the kernels pass them, and the one way a point is placed in an ellipse's frame.

An ellipse of eq. (20), rotated, travels through the compiled loop as a row of five floats
``(h, k, a, b, angle)``; :data:`H`, :data:`K`, :data:`A`, :data:`B` and :data:`ANGLE` name
its fields. :func:`ellipse_frame` gives a point in the frame of an ellipse (its centre, its
major axis along x), and :func:`ellipse_level` says where a point lies: below 1 inside.
"""

from __future__ import annotations

import math

from .jit import kernel
from .kinematics import rotate_into

#: The fields of an ellipse row: centre (h, k) [m], semi-axes a >= b [m], major axis angle [rad].
H, K, A, B, ANGLE = range(5)


@kernel
def ellipse_frame(x, y, h, k, angle):
    """The point ``(x, y)`` in the frame of an ellipse of centre ``(h, k)`` and axis ``angle``."""
    return rotate_into(x - h, y - k, math.cos(angle), math.sin(angle))


@kernel
def ellipse_level(x, y, ell, grow_by):
    """``(x'/(a + g))^2 + (y'/(b + g))^2`` of ``(x, y)`` for the ellipse row ``ell`` with both
    semi-axes grown by ``g = grow_by`` [m]: at most 1 on or inside it."""
    u, v = ellipse_frame(x, y, ell[H], ell[K], ell[ANGLE])
    u = u / (ell[A] + grow_by)
    v = v / (ell[B] + grow_by)
    return u * u + v * v
