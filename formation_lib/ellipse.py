"""Enclosing range data with an ellipse: the heuristic approach of section IV-A, eqs. (20)-(22).

The heuristic takes the farthest pair of points: their midpoint is the centre ``C_O``, half
their distance the first semi-axis ``a_1``, and their direction the angle ``Omega``. Every
point is rotated into that pair's frame, eq. (21); each point off the axis (``|y'| > eps``)
gives the semi-axis ``b_i`` of the ellipse (20) with semi-axis ``a_1`` that passes through
it, and the second semi-axis is ``a_2 = max b_i``. Eq. (22) orders them, ``a >= b``.

Results for degenerate data are documented rather than raised: points that are all
collinear give a flat ellipse (``b = 0``, the segment between the farthest pair), and points
that all coincide give ``a = b = 0`` at that point. Both enclose their data.

**Ties.** The paper does not say which pair to take when several are (nearly) the farthest,
as for data that are symmetric about a line: the paper's own formation is symmetric, so the
pooled data of its two robots are mirror images while the leader drives straight. A rule that
looked at world coordinates (say, the lexicographically smallest pair) would make the result
depend on the choice of world frame, which the paper's local-frame design forbids: with it,
the first 5 s of the paper's cooperative run took the other mirror image in a rotated world,
and the distance errors of the two runs differed by up to 0.6 m. Pairs within a relative
``TIE_RTOL`` of the largest distance count as tied, and among them the pair is chosen
(:func:`_choose`) by

1. its chirality (:func:`_chirality`), a property of the set seen from the pair that is
   invariant under rotations and translations but changes sign under a reflection, so
   mirror-image candidates are told apart the same way in every frame;
2. then its length, so that the pair is one of hull vertices and the convex hull of the
   points gives the same choice as the points themselves;
3. then, only for sets with a rotational symmetry (an equilateral triangle), which no
   frame-free rule can split, the lexicographic order of the pair's coordinates.

The chosen pair's ``a_1`` is widened to cover every point's projection
(:func:`ellipse_from_pair`), so a tied pair a hair shorter than the farthest still encloses
the data. Where there is a single farthest pair, none of this changes the paper's ellipse.

**Conditioning.** ``b_i`` grows as ``1 / sqrt(a_1 - |x'|)`` for a point off the axis next
to an end of the pair, so for such sets (a thin triangle, say) the ellipse's second axis
responds strongly to a rounding of the coordinates; it still encloses the points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate as check

#: [m] default threshold eps of section IV-A: points closer than this to the farthest pair's
#: axis are treated as collinear with it (they lie on the axis, inside the ellipse, to eps).
EPS = 1e-9

#: [-] pairs whose distance is within this fraction of the largest count as tied. choice: 1e-8,
#: above the rounding that a change of world frame leaves in range data carried over hundreds
#: of samples (measured 3e-10 of the pair distance at 700 m from the origin, so mirror-image
#: pairs stay tied up to about a kilometre), and for the paper's leader (0.18 m across) about
#: eps, below any difference the range data resolve.
TIE_RTOL = 1e-8

#: [-] relative rounding allowance of :meth:`Ellipse.contains`, times the ellipse's size plus
#: its distance from the origin: 16 unit round-offs. Coordinates of magnitude M carry rounding
#: of about 1e-16 M, so no absolute tolerance can hold for data far from the origin.
ROUNDING = 16 * np.finfo(float).eps / 2

_BLOCK = 2048  # rows per block of the pairwise search, to bound its memory
_MAX_TIED = 4096  # tied pairs beyond this skip the chirality rule (degenerate, clustered data)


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
        c = check.real_array("center", self.center, shape=(2,), what="(2,) = (h, k)")
        a = check.non_negative("a", self.a)
        b = check.non_negative("b", self.b)
        if b > a:
            raise ValueError(f"a must be >= b (eq. 22), got a={a!r}, b={b!r}")
        object.__setattr__(self, "center", (float(c[0]), float(c[1])))
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "angle", check.finite("angle", self.angle))

    @property
    def area(self) -> float:
        """Area pi a b [m^2]."""
        return float(np.pi * self.a * self.b)

    @staticmethod
    def _points(points) -> np.ndarray:
        return check.real_array("points", points, trailing=(2,), what="(n, 2) or (2,)")

    def to_axes(self, points) -> np.ndarray:
        """Points in the ellipse's own frame: origin at the centre, x along the major axis."""
        p = self._points(points) - np.asarray(self.center)
        c, s = np.cos(self.angle), np.sin(self.angle)
        return np.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]], axis=-1)

    def distance_outside(self, points) -> np.ndarray:
        """Euclidean distance of each point to the ellipse region (0 inside) [m]."""
        q = np.abs(self.to_axes(points))
        a, b = self.a, self.b
        if b == 0.0:  # a segment [-a, a] on the x axis (or a point when a = 0)
            return np.hypot(np.maximum(q[..., 0] - a, 0.0), q[..., 1])
        # In units of a, so that neither tiny nor huge ellipses under- or overflow.
        x, y, r = q[..., 0] / a, q[..., 1] / a, b / a
        inside = x * x + (y / r) ** 2 <= 1.0
        # Closest boundary point (x / (t + 1), r^2 y / (t + r^2)) with t >= 0 the root of
        # F(t) = (x / (t + 1))^2 + (r y / (t + r^2))^2 - 1, found by bisection.
        lo = np.zeros(x.shape)
        hi = np.maximum(x, r * y) + 1.0  # F(hi) <= 0
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            f = (x / (mid + 1.0)) ** 2 + (r * y / (mid + r * r)) ** 2 - 1.0
            lo = np.where(f > 0.0, mid, lo)
            hi = np.where(f > 0.0, hi, mid)
        t = 0.5 * (lo + hi)
        px, py = x / (t + 1.0), r * r * y / (t + r * r)
        return np.where(inside, 0.0, a * np.hypot(x - px, y - py))

    def contains(self, points, tol: float = EPS) -> np.ndarray:
        """Whether each point lies in the ellipse, or within ``tol`` [m] of it.

        Parameters
        ----------
        points : array_like, shape (n, 2) or (2,)
        tol : float
            Distance allowed outside [m]; the heuristic guarantees its points to ``eps``.
            Rounding is allowed on top: ``ROUNDING`` (16 unit round-offs, 1.8e-15) times
            ``a + max(|h|, |k|)``, since coordinates of that size are only that precise.

        Returns
        -------
        ndarray of bool, shape (n,) (or a bool for a single point)
        """
        tol = check.non_negative("tol", tol)
        slack = ROUNDING * (self.a + max(abs(self.center[0]), abs(self.center[1])))
        return self.distance_outside(points) <= tol + slack


def _pair_distances(p, blk):
    return (blk[:, None, 0] - p[None, :, 0]) ** 2 + (blk[:, None, 1] - p[None, :, 1]) ** 2


def farthest_pair(points) -> tuple[int, int]:
    """Indices ``(i, j)`` of the two points at the largest distance: all pairs, O(n^2).

    Pairs within a relative ``TIE_RTOL`` of the largest distance are tied; the choice among
    them depends neither on the order of the points nor on the frame they are given in (see
    the module notes), except for rotationally symmetric sets, which fall back to the
    lexicographic order of the pair's coordinates.

    Parameters
    ----------
    points : array_like, shape (n, 2), n >= 1

    Returns
    -------
    (i, j) : tuple of int
        With ``points[i]`` lexicographically before ``points[j]``; ``(i, i)`` if all coincide.
    """
    p = check.points_array("points", points, min_points=1)
    n = len(p)
    # Squared distances of coordinates shifted to >= 0 and scaled by a power of two to below
    # 1 (exact), so that neither tiny nor huge sets under- or overflow.
    q = p - p.min(axis=0)
    q = np.ldexp(q, -int(np.frexp(q.max())[1])) if q.max() > 0.0 else q
    best, found = 0.0, []
    keep = 1.0 - 2.0 * TIE_RTOL  # on squared distances
    for start in range(0, n, _BLOCK):
        blk = q[start : start + _BLOCK]
        d2 = _pair_distances(q, blk)
        best = max(best, float(d2.max()))
        if best == 0.0:
            continue
        ii, jj = np.nonzero(d2 >= best * keep)
        ii = ii + start
        upper = ii < jj
        found.append((ii[upper], jj[upper], d2[ii[upper] - start, jj[upper]]))
    if best == 0.0:  # all points coincide
        return 0, 0
    ii = np.concatenate([f[0] for f in found])
    jj = np.concatenate([f[1] for f in found])
    d2 = np.concatenate([f[2] for f in found])
    tied = d2 >= best * keep
    return _choose(p, ii[tied], jj[tied])


def _chirality(p, ii, jj) -> np.ndarray:
    """For each candidate pair, the set's width along the pair's axis turned +45 deg, minus -45 deg.

    A width is ``max - min`` of the projections, so it depends on the convex hull only and
    is the same for all points or for their hull. Reversing the pair's direction leaves the
    value unchanged, a rotation or translation of the set leaves it unchanged, and a
    reflection changes its sign: mirror-image candidates get opposite values.
    """
    e = p[jj] - p[ii]
    e = e / np.hypot(e[:, 0], e[:, 1])[:, None]
    n = np.column_stack([-e[:, 1], e[:, 0]])
    plus, minus = (e + n) / np.sqrt(2.0), (e - n) / np.sqrt(2.0)
    w_plus = p @ plus.T
    w_minus = p @ minus.T
    return np.ptp(w_plus, axis=0) - np.ptp(w_minus, axis=0)


def _choose(p, ii, jj) -> tuple[int, int]:
    """The canonical pair among the tied candidates ``(ii[k], jj[k])``.

    The largest chirality (to ``4 TIE_RTOL d_max``, the most that moving an end of a pair by
    ``TIE_RTOL d_max`` can change it), then the longest pair (a pair of hull vertices, so that
    the hull gives the same choice as all the points), then the lexicographic order.
    """
    if len(ii) > 1:
        d = np.hypot(*(p[jj] - p[ii]).T)
        if len(ii) <= _MAX_TIED:
            chi = _chirality(p, ii, jj)
            keep = chi >= chi.max() - 4.0 * TIE_RTOL * d.max()
            ii, jj, d = ii[keep], jj[keep], d[keep]
        longest = d == d.max()
        ii, jj = ii[longest], jj[longest]
    if len(ii) > 1:  # lexicographic order of (smaller point, larger point)
        a, b = p[ii], p[jj]
        swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] > b[:, 1]))
        lo, hi = np.where(swap[:, None], b, a), np.where(swap[:, None], a, b)
        k = np.lexsort((hi[:, 1], hi[:, 0], lo[:, 1], lo[:, 0]))[0]
        ii, jj = ii[k : k + 1], jj[k : k + 1]
    i, j = int(ii[0]), int(jj[0])
    return (i, j) if tuple(p[i]) <= tuple(p[j]) else (j, i)


def semi_axes_through(x, y, a1: float) -> np.ndarray:
    """The b_i of eq. (20): the second semi-axis of the ellipse with semi-axis ``a1`` along x'
    that passes through each point ``(x', y')`` of the pair's frame, eq. (21).

    ``b_i^2 = y'^2 a1^2 / (a1^2 - x'^2)``. A point within 2 a1 of both ends of the pair has
    ``y'^2 <= (a1 - |x'|)(3 a1 + |x'|) <= 3 (a1^2 - x'^2)``, so ``b_i <= sqrt(3) a1``; the
    denominator is floored at that bound, which only guards rounding at the pair's ends.
    Computed in units of ``a1``, so tiny coordinates do not underflow.
    """
    xk, yk = np.abs(np.asarray(x, dtype=float)) / a1, np.abs(np.asarray(y, dtype=float)) / a1
    den = np.maximum((1.0 - xk) * (1.0 + xk), yk * yk / 3.0)
    return yk / np.sqrt(den) * a1


def ellipse_from_pair(points, i: int, j: int, eps: float = EPS) -> Ellipse:
    """The heuristic ellipse given the farthest pair ``(i, j)``: eqs. (21), (20), (22).

    ``a_1`` is half the pair's distance, widened where needed so that every point projects
    inside ``[-a_1, a_1]``: if every point lies within ``D`` of both ends, its projection is
    at most ``D - d/2`` from the centre (``d`` the pair's distance). For the farthest pair
    ``D = d`` and this is the paper's ``a_1 = d_max / 2``; for a tied pair a hair shorter
    than the farthest, it covers the difference, so the ellipse encloses the data for any pair.
    """
    p = check.points_array("points", points, min_points=1)
    i = check.integer("i", i, minimum=0)
    j = check.integer("j", j, minimum=0)
    if max(i, j) >= len(p):
        raise ValueError(f"i and j must be indices of points (< {len(p)}), got {i} and {j}")
    eps = check.positive("eps", eps)
    pa, pb = p[i], p[j]
    center = 0.5 * (pa + pb)
    half = 0.5 * float(np.hypot(*(pb - pa)))
    reach = max(float(np.max(np.hypot(*(p - pa).T))), float(np.max(np.hypot(*(p - pb).T))))
    a1 = max(half, reach - half)
    if a1 == 0.0:  # all points coincide
        return Ellipse(center=(float(center[0]), float(center[1])), a=0.0, b=0.0, angle=0.0)
    omega = float(np.arctan2(pb[1] - pa[1], pb[0] - pa[0]))
    c, s = np.cos(omega), np.sin(omega)
    rel = p - center
    x = c * rel[:, 0] + s * rel[:, 1]  # eq. (21)
    y = -s * rel[:, 0] + c * rel[:, 1]
    keep = np.abs(y) > eps
    a2 = float(np.max(semi_axes_through(x[keep], y[keep], a1))) if np.any(keep) else 0.0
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
        every point: ``Ellipse.contains(points, tol=eps)`` holds for all of them (those with
        ``|y'| > eps`` are inside, the others within ``eps`` of the axis), whatever their
        number, scale, position or order. The same points in any order give the same
        ellipse; moved rigidly or scaled, they give the ellipse moved or scaled alike (to
        rounding, and up to the choice among tied farthest pairs, see the module notes).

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
