"""Enclosing range data with an ellipse: the heuristic approach of section IV-A, eqs. (20)-(22).

The heuristic takes the farthest pair of points: their midpoint is the centre ``C_O``, half
their distance the first semi-axis ``a_1``, and their direction the angle ``Omega``. Every
point is rotated into that pair's frame, eq. (21); each point off the axis (``|y'| > eps``)
gives the semi-axis ``b_i`` of the ellipse (20) with semi-axis ``a_1`` that passes through
it, and the second semi-axis is ``a_2 = max b_i``. Eq. (22) orders them, ``a >= b``.

Results for degenerate data are documented rather than raised: points that are all
collinear give a flat ellipse (``b = 0``, the segment between the farthest pair), and points
that all coincide give ``a = b = 0`` at that point. Both enclose their data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate as check

#: [m] default threshold eps of section IV-A: points closer than this to the farthest pair's
#: axis are treated as collinear with it (they lie on the axis, inside the ellipse, to eps).
EPS = 1e-9

_BLOCK = 2048  # rows per block of the pairwise search, to bound its memory


@dataclass(frozen=True)
class Ellipse:
    """An ellipse, eq. (20), rotated by ``angle``.

    Attributes
    ----------
    center : tuple of float
        ``(h, k)``, the centre [m].
    a, b : float
        Semi-major and semi-minor axes, ``a >= b >= 0`` [m].
    angle : float
        Direction of the major axis, in [-pi/2, pi/2) [rad].
    """

    center: tuple[float, float]
    a: float
    b: float
    angle: float

    def __post_init__(self):
        c = tuple(check.finite("center", x) for x in np.asarray(self.center, dtype=float).ravel())
        if len(c) != 2:
            raise ValueError(f"center must have two coordinates, got {len(c)}")
        a = check.non_negative("a", self.a)
        b = check.non_negative("b", self.b)
        if b > a:
            raise ValueError(f"a must be >= b (eq. 22), got a={a!r}, b={b!r}")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "angle", check.finite("angle", self.angle))

    @property
    def area(self) -> float:
        """Area pi a b [m^2]."""
        return float(np.pi * self.a * self.b)

    def to_axes(self, points) -> np.ndarray:
        """Points in the ellipse's own frame: origin at the centre, x along the major axis."""
        p = np.asarray(points, dtype=float) - np.asarray(self.center)
        c, s = np.cos(self.angle), np.sin(self.angle)
        return np.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]], axis=-1)

    def distance_outside(self, points) -> np.ndarray:
        """Euclidean distance of each point to the ellipse region (0 inside) [m]."""
        q = np.abs(self.to_axes(points))
        x, y = q[..., 0], q[..., 1]
        a, b = self.a, self.b
        out = np.zeros(x.shape)
        if b == 0.0:  # a segment [-a, a] on the x axis (or a point when a = 0)
            return np.hypot(np.maximum(x - a, 0.0), y)
        inside = (x / a) ** 2 + (y / b) ** 2 <= 1.0
        # Closest boundary point (a^2 x / (t + a^2), b^2 y / (t + b^2)) with t >= 0 the root
        # of F(t) = (a x / (t + a^2))^2 + (b y / (t + b^2))^2 - 1, found by bisection.
        lo = np.zeros(x.shape)
        hi = np.maximum(a * x, b * y) + a * a  # F(hi) <= 0
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            f = (a * x / (mid + a * a)) ** 2 + (b * y / (mid + b * b)) ** 2 - 1.0
            lo = np.where(f > 0.0, mid, lo)
            hi = np.where(f > 0.0, hi, mid)
        t = 0.5 * (lo + hi)
        px, py = a * a * x / (t + a * a), b * b * y / (t + b * b)
        out = np.where(inside, 0.0, np.hypot(x - px, y - py))
        return out

    def contains(self, points, tol: float = EPS) -> np.ndarray:
        """Whether each point lies in the ellipse, or within ``tol`` [m] of it.

        Parameters
        ----------
        points : array_like, shape (n, 2) or (2,)
        tol : float
            Distance allowed outside [m]; the heuristic guarantees its points to ``eps``.

        Returns
        -------
        ndarray of bool, shape (n,) (or a bool for a single point)
        """
        tol = check.non_negative("tol", tol)
        return self.distance_outside(points) <= tol


def farthest_pair(points) -> tuple[int, int]:
    """Indices ``(i, j)`` of the two points at the largest distance: all pairs, O(n^2).

    Ties are broken by the lexicographic order of the pair's coordinates, so the answer does
    not depend on the order of the points.
    """
    p = np.asarray(points, dtype=float)
    n = len(p)
    best, pairs = -1.0, []
    for start in range(0, n, _BLOCK):
        blk = p[start : start + _BLOCK]
        d2 = (blk[:, None, 0] - p[None, :, 0]) ** 2 + (blk[:, None, 1] - p[None, :, 1]) ** 2
        m = float(d2.max())
        if m > best:
            best, pairs = m, []
        if m == best:
            ii, jj = np.nonzero(d2 == m)
            pairs.extend(zip((ii + start).tolist(), jj.tolist()))
    return _tie_break(p, pairs)


def _tie_break(p, pairs) -> tuple[int, int]:
    """The pair whose (smaller point, larger point) comes first lexicographically."""

    def key(ij):
        u, v = sorted((tuple(p[ij[0]]), tuple(p[ij[1]])))
        return u + v

    i, j = min(pairs, key=key)
    return (i, j) if tuple(p[i]) <= tuple(p[j]) else (j, i)


def ellipse_from_pair(points, i: int, j: int, eps: float = EPS) -> Ellipse:
    """The heuristic ellipse given the farthest pair ``(i, j)``: eqs. (21), (20), (22)."""
    p = np.asarray(points, dtype=float)
    pa, pb = p[i], p[j]
    center = 0.5 * (pa + pb)
    a1 = 0.5 * float(np.hypot(*(pb - pa)))
    if a1 == 0.0:  # all points coincide
        return Ellipse(center=tuple(center), a=0.0, b=0.0, angle=0.0)
    omega = float(np.arctan2(pb[1] - pa[1], pb[0] - pa[0]))
    c, s = np.cos(omega), np.sin(omega)
    rel = p - center
    x = c * rel[:, 0] + s * rel[:, 1]  # eq. (21)
    y = -s * rel[:, 0] + c * rel[:, 1]
    keep = np.abs(y) > eps
    if np.any(keep):
        xk, yk = np.abs(x[keep]), y[keep]
        # b_i from eq. (20) through (x', y'): b_i^2 = y'^2 a1^2 / (a1^2 - x'^2). A point within
        # d_max of both ends of the pair has y'^2 <= (a1 - |x'|)(3 a1 + |x'|) <= 3 (a1^2 - x'^2),
        # so b_i <= sqrt(3) a1; the floor is that bound and only guards rounding at the ends.
        den = np.maximum((a1 - xk) * (a1 + xk), yk * yk / 3.0)
        a2 = float(np.max(np.abs(yk) * a1 / np.sqrt(den)))
    else:
        a2 = 0.0
    if a1 >= a2:  # eq. (22)
        a, b, angle = a1, a2, omega
    else:
        a, b, angle = a2, a1, omega + 0.5 * np.pi
    angle = float((angle + 0.5 * np.pi) % np.pi - 0.5 * np.pi)
    return Ellipse(center=(float(center[0]), float(center[1])), a=a, b=b, angle=angle)


def heuristic_ellipse(points, eps: float = EPS) -> Ellipse:
    """Enclosing ellipse of a point set by the heuristic of section IV-A.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The range points, ``n >= 3`` (the paper waits for ``n_data >= 3``).
    eps : float
        Threshold of section IV-A [m]: points with ``|y'| <= eps`` in the frame of eq. (21)
        count as collinear with the farthest pair and give no ``b_i``.

    Returns
    -------
    Ellipse
        Centre ``C_O``, semi-axes ``a >= b`` (eq. 22) and the major axis's angle. It encloses
        every point: those with ``|y'| > eps`` exactly, the others to within ``eps``.

    Raises
    ------
    ValueError
        If ``points`` is not of shape (n, 2), holds NaN or inf, has fewer than 3 points, or
        ``eps`` is not > 0.
    """
    p = check.points_array("points", points, min_points=3)
    eps = check.positive("eps", eps)
    i, j = farthest_pair(p)
    return ellipse_from_pair(p, i, j, eps)
