"""The heuristic of section IV-A taken apart, for explaining it step by step (Figs. 5-6).

:func:`heuristic_steps` returns every intermediate quantity of the heuristic: the farthest
pair and its distance ``d_max``, the centre ``C_O`` and ``a_1 = d_max / 2``, the angle
``Omega`` and the points in the pair's frame, eq. (21), each point's ``b_i`` from eq. (20),
``a_2 = max b_i`` and the ellipse of eq. (22). The pair and the ellipse come from
:mod:`formation_lib.ellipse` itself, so the steps shown are those the detector takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as check
from ..ellipse import Ellipse, ellipse_from_pair, farthest_pair, semi_axes_through
from ..parameters import EPS


@dataclass(frozen=True)
class HeuristicSteps:
    """Every intermediate result of the heuristic for one point set.

    Attributes
    ----------
    points : (n, 2) the data [m]
    pair : (i, j) indices of the farthest pair
    d_max : float, their distance [m]
    center : (2,) C_O, the pair's midpoint [m]
    a1 : float, d_max / 2 [m]
    omega : float, Omega, direction from point i to point j [rad]
    rotated : (n, 2) P'_i of eq. (21) [m]
    b : (n,) b_i of eq. (20) through P'_i with semi-axis a1 [m]; NaN where |y'_i| <= eps
    a2 : float, max b_i (0 if every point is on the axis) [m]
    ellipse : Ellipse, eq. (22), from :func:`formation_lib.ellipse.ellipse_from_pair`
    eps : float, the threshold of section IV-A [m]
    """

    points: np.ndarray
    pair: tuple[int, int]
    d_max: float
    center: np.ndarray
    a1: float
    omega: float
    rotated: np.ndarray
    b: np.ndarray
    a2: float
    ellipse: Ellipse
    eps: float


def heuristic_steps(points, eps: float = EPS) -> HeuristicSteps:
    """Take the heuristic of section IV-A apart; see :class:`HeuristicSteps`.

    Parameters
    ----------
    points : array_like, shape (n, 2), n >= 3
    eps : float
        Collinearity threshold [m].
    """
    p = check.points_array("points", points, min_points=3)
    eps = check.positive("eps", eps)
    i, j = farthest_pair(p)
    d_max = float(np.hypot(*(p[j] - p[i])))
    center = 0.5 * (p[i] + p[j])
    a1 = 0.5 * d_max
    omega = float(np.arctan2(*(p[j] - p[i])[::-1]))
    c, s = np.cos(omega), np.sin(omega)
    rot = np.array([[c, s], [-s, c]])  # eq. (21)
    rotated = (p - center) @ rot.T
    xr, yr = rotated[:, 0], rotated[:, 1]
    off_axis = np.abs(yr) > eps
    b = np.full(len(p), np.nan)  # no b_i for the points on the axis (|y'| <= eps)
    b[off_axis] = semi_axes_through(xr[off_axis], yr[off_axis], a1)
    a2 = float(np.nanmax(b)) if off_axis.any() else 0.0
    return HeuristicSteps(
        points=p,
        pair=(int(i), int(j)),
        d_max=d_max,
        center=center,
        a1=a1,
        omega=omega,
        rotated=rotated,
        b=b,
        a2=a2,
        ellipse=ellipse_from_pair(p, i, j, eps),
        eps=eps,
    )
