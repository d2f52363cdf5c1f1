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
(:func:`choose_pair`) by

1. its chirality (:func:`chirality`), a property of the set seen from the pair that is
   invariant under rotations and translations but changes sign under a reflection, so
   mirror-image candidates are told apart the same way in every frame;
2. then its length (rounded: a vertex and a point an ulp inside an edge next to it can
   measure the same, so the candidates are pairs of hull vertices, of the exact hull of
   :mod:`formation_lib.hull`, and the hull gives the same choice as all the points);
3. then, only for sets with a rotational symmetry (an equilateral triangle), which no
   frame-free rule can split, the lexicographic order of the pair's coordinates.

The chosen pair's ``a_1`` is widened to cover every point's projection
(:func:`ellipse_from_pair`), so a tied pair a hair shorter than the farthest still encloses
the data. Where there is a single farthest pair, none of this changes the paper's ellipse.

**Cost.** The farthest pair and the largest ``b_i`` both lie on the convex hull
(:mod:`formation_lib.detection`), so :func:`heuristic_ellipse` takes the hull first
(:mod:`formation_lib.hull`, O(n log n)) and finds the farthest pair of the hull by rotating
calipers; only vertices that can end a tied pair are paired. The all-pairs search the paper
describes is the test oracle of this one (``tests/oracle.py``).

**Conditioning.** ``b_i`` grows as ``1 / sqrt(a_1 - |x'|)`` for a point off the axis next
to an end of the pair, so for such sets (a thin triangle, say) the ellipse's second axis
responds strongly to a rounding of the coordinates; it still encloses the points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _validate as check
from .hull import diameter, hull_of, lex_less
from .jit import kernel

#: [m] default threshold eps of section IV-A: points closer than this to the farthest pair's
#: axis are treated as collinear with it (they lie on the axis, inside the ellipse, to eps).
#: choice: 1 nm; the threshold only keeps the farthest pair's own points (y' = 0) out of the
#: b_i, so it stays at the level of rounding and costs nothing else.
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

_MAX_TIED = 4096  # tied pairs beyond this skip the chirality rule (degenerate, clustered data)
_BRUTE_MAX = 24  # hulls up to this size: all pairs (cheaper than calipers)
_WINDOWS_MIN = 200  # and above this, only vertices in angular windows (see hull_farthest_pair)
_WINDOW_SLACK = 1e-7  # [rad] margin of the angular windows of hull_farthest_pair, far above rounding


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


@kernel
def b_ratio(xq, yq, a1):
    """``b_i / a_1`` of eq. (20): the ellipse with semi-axis ``a1`` along x' through ``(x', y')``.

    ``b_i^2 = y'^2 a1^2 / (a1^2 - x'^2)``. A point within 2 a1 of both ends of the pair has
    ``y'^2 <= (a1 - |x'|)(3 a1 + |x'|) <= 3 (a1^2 - x'^2)``, so ``b_i <= sqrt(3) a1``; the
    denominator is floored at that bound, which only guards rounding at the pair's ends.
    Computed in units of ``a1``, so tiny coordinates do not underflow.
    """
    xk = abs(xq) / a1
    yk = abs(yq) / a1
    den = max((1.0 - xk) * (1.0 + xk), yk * yk / 3.0)
    return yk / math.sqrt(den)


@kernel
def chirality(x, y, n, i, j):
    """The set's width along the pair's axis turned +45 deg, minus its width along -45 deg.

    A width is ``max - min`` of the projections, so it depends on the convex hull only and
    is the same for all points or for their hull. Reversing the pair's direction leaves the
    value unchanged, a rotation or translation of the set leaves it unchanged, and a
    reflection changes its sign: mirror-image candidates get opposite values.
    """
    ex = x[j] - x[i]
    ey = y[j] - y[i]
    length = math.hypot(ex, ey)
    ex, ey = ex / length, ey / length
    r2 = math.sqrt(2.0)
    ppx, ppy = (ex - ey) / r2, (ey + ex) / r2  # e + n, n = e turned +90 deg
    pmx, pmy = (ex + ey) / r2, (ey - ex) / r2  # e - n
    lo_p = hi_p = x[0] * ppx + y[0] * ppy
    lo_m = hi_m = x[0] * pmx + y[0] * pmy
    for k in range(1, n):
        wp = x[k] * ppx + y[k] * ppy
        wm = x[k] * pmx + y[k] * pmy
        lo_p, hi_p = min(lo_p, wp), max(hi_p, wp)
        lo_m, hi_m = min(lo_m, wm), max(hi_m, wm)
    return (hi_p - lo_p) - (hi_m - lo_m)


@kernel
def ordered(x, y, i, j):
    """The pair ``(i, j)`` with the lexicographically smaller point first."""
    return (j, i) if lex_less(x[j], y[j], x[i], y[i]) else (i, j)


@kernel
def pair_before(x, y, i, j, p, q):
    """Whether the ordered pair ``(i, j)`` comes before ``(p, q)``: by the smaller point, then
    by the larger one (lexicographically)."""
    if x[i] == x[p] and y[i] == y[p]:
        return lex_less(x[j], y[j], x[q], y[q])
    return lex_less(x[i], y[i], x[p], y[p])


@kernel
def pair_lengths(x, y, ii, jj):
    """The length (hypot) of every candidate pair, and the largest."""
    d = np.empty(ii.shape[0])
    dmax = 0.0
    for c in range(ii.shape[0]):
        d[c] = math.hypot(x[jj[c]] - x[ii[c]], y[jj[c]] - y[ii[c]])
        dmax = max(dmax, d[c])
    return d, dmax


@kernel
def most_chiral(x, y, n, ii, jj, dmax):
    """Which candidates have the largest :func:`chirality`, to ``4 TIE_RTOL dmax``."""
    count = ii.shape[0]
    chi = np.empty(count)
    top = -np.inf
    for c in range(count):
        chi[c] = chirality(x, y, n, ii[c], jj[c])
        top = max(top, chi[c])
    return chi >= top - 4.0 * TIE_RTOL * dmax


@kernel
def choose_pair(x, y, n, ii, jj):
    """The canonical pair among the tied candidates ``(ii[k], jj[k])`` of the set ``x, y``.

    The largest :func:`chirality` (to ``4 TIE_RTOL d_max``, the most that moving an end of a
    pair by ``TIE_RTOL d_max`` can change it), then the longest pair, then the lexicographic
    order of (smaller point, larger point). Returned smaller point first. The candidates are
    pairs of hull vertices (see the module notes, "Ties").
    """
    count = ii.shape[0]
    d, dmax = pair_lengths(x, y, ii, jj)
    if 1 < count <= _MAX_TIED:
        keep = most_chiral(x, y, n, ii, jj, dmax)
    else:
        keep = np.ones(count, dtype=np.bool_)
    longest = 0.0
    for c in range(count):
        if keep[c]:
            longest = max(longest, d[c])
    bi, bj = -1, -1
    for c in range(count):
        if keep[c] and d[c] == longest:
            i, j = ordered(x, y, ii[c], jj[c])
            if bi < 0 or pair_before(x, y, i, j, bi, bj):
                bi, bj = i, j
    return bi, bj


# The candidate pairs of hull_farthest_pair. ws (6, n) holds, row by row: the scaled
# coordinates qx, qy; the m selected vertices; their angles about the centre (increasing
# along the polygon); each selected vertex's window of partners, its start and its length
# (negative: every vertex). Without windows, the selected vertices are paired among
# themselves. Each kernel below goes through the same pairs (i < j), in the same order.


@kernel
def partner_run(ws, n, m, windowed, a):
    """The partners of the a-th selected vertex: ``(k0, steps)``, the vertices ``k0 + t``
    (mod n) for t < steps if windowed, else the selected vertices ``ws[2, t]``.

    A window's vertices are a run of the (angle-sorted) polygon: its ends are found once, by
    bisection, with the slack and two vertices more on either side.
    """
    if not windowed:
        return 0, m
    phi, lo, wl = ws[3, :n], ws[4], ws[5]
    if wl[a] < 0.0:
        return 0, n
    two_pi = 2.0 * np.pi
    k0 = np.searchsorted(phi, lo[a] - _WINDOW_SLACK)
    end = lo[a] + wl[a] + _WINDOW_SLACK
    if end < two_pi:
        span = np.searchsorted(phi, end, side="right") - k0
    else:
        span = n - k0 + np.searchsorted(phi, end - two_pi, side="right")
    return k0 - 2, min(span + 4, n)


@kernel
def partner(ws, n, windowed, k0, t):
    """The t-th partner of a run from :func:`partner_run`."""
    return (k0 + t) % n if windowed else int(ws[2, t])


@kernel
def squared_distance(ws, i, j):
    """The squared distance of vertices i and j in the scaled coordinates ``ws[0], ws[1]``."""
    dx = ws[0, i] - ws[0, j]
    dy = ws[1, i] - ws[1, j]
    return dx * dx + dy * dy


@kernel
def largest_squared_distance(ws, n, m, windowed):
    """The largest squared distance of the candidate pairs."""
    best = 0.0
    for a in range(m):
        i = int(ws[2, a])
        k0, steps = partner_run(ws, n, m, windowed, a)
        for t in range(steps):
            j = partner(ws, n, windowed, k0, t)
            if j > i:
                best = max(best, squared_distance(ws, i, j))
    return best


@kernel
def count_tied(ws, n, m, windowed, thr):
    """The number of candidate pairs at squared distance ``thr`` or more, and the last of them."""
    count, bi, bj = 0, 0, 0
    for a in range(m):
        i = int(ws[2, a])
        k0, steps = partner_run(ws, n, m, windowed, a)
        for t in range(steps):
            j = partner(ws, n, windowed, k0, t)
            if j > i and squared_distance(ws, i, j) >= thr:
                count, bi, bj = count + 1, i, j
    return count, bi, bj


@kernel
def store_tied(ws, n, m, windowed, thr, ii, jj):
    """The candidate pairs at squared distance ``thr`` or more into ``ii, jj``."""
    count = 0
    for a in range(m):
        i = int(ws[2, a])
        k0, steps = partner_run(ws, n, m, windowed, a)
        for t in range(steps):
            j = partner(ws, n, windowed, k0, t)
            if j > i and squared_distance(ws, i, j) >= thr:
                ii[count], jj[count] = i, j
                count += 1


@kernel
def longest_tied(x, y, ws, n, m, windowed, thr):
    """Of the candidate pairs at squared distance ``thr`` or more, the longest in the original
    coordinates ``x, y`` (ties to :func:`pair_before`), smaller point first: what
    :func:`choose_pair` picks among more than ``_MAX_TIED`` candidates, without storing them.
    """
    best, bi, bj = 0.0, -1, -1
    for a in range(m):
        i = int(ws[2, a])
        k0, steps = partner_run(ws, n, m, windowed, a)
        for t in range(steps):
            j = partner(ws, n, windowed, k0, t)
            if j <= i or squared_distance(ws, i, j) < thr:
                continue
            lo_, hi_ = ordered(x, y, i, j)
            d = math.hypot(x[j] - x[i], y[j] - y[i])
            if bi < 0 or d > best or (d == best and pair_before(x, y, lo_, hi_, bi, bj)):
                best, bi, bj = d, lo_, hi_
    return bi, bj


@kernel
def scaled_coordinates(x, y, n, ws):
    """``x, y`` shifted to >= 0 and scaled by a power of two to below 1 (exact), into
    ``ws[0], ws[1]``; False if all points coincide."""
    qx, qy = ws[0], ws[1]
    xmin, ymin = x[0], y[0]
    for i in range(1, n):
        xmin = min(xmin, x[i])
        ymin = min(ymin, y[i])
    qmax = 0.0
    for i in range(n):
        qx[i] = x[i] - xmin
        qy[i] = y[i] - ymin
        qmax = max(qmax, qx[i], qy[i])
    if qmax == 0.0:
        return False
    scale = math.ldexp(1.0, -math.frexp(qmax)[1])  # a power of two: exact, as np.ldexp
    for i in range(n):
        qx[i] = qx[i] * scale
        qy[i] = qy[i] * scale
    return True


@kernel
def radii_about(ws, n, cx, cy):
    """Squared radii of the vertices about ``(cx, cy)`` into ``ws[4]``; returns the largest."""
    qx, qy, r2 = ws[0], ws[1], ws[4]
    big_r2 = 0.0
    for i in range(n):
        r2[i] = (qx[i] - cx) ** 2 + (qy[i] - cy) ** 2
        big_r2 = max(big_r2, r2[i])
    return big_r2


@kernel
def angles_about(ws, n, cx, cy):
    """Angles of the vertices about ``(cx, cy)`` from vertex 0's, in [0, 2 pi), into ``ws[3]``;
    returns whether they increase along the polygon (False: a centre on its boundary)."""
    qx, qy, phi = ws[0], ws[1], ws[3]
    for i in range(n):
        phi[i] = math.atan2(qy[i] - cy, qx[i] - cx)
    for i in range(n - 1, -1, -1):
        phi[i] = (phi[i] - phi[0]) % (2.0 * np.pi)
    for i in range(1, n):
        if phi[i] < phi[i - 1]:
            return False
    return True


@kernel
def window(ws, i, m, big_r, length):
    """The window of partners of vertex i (the m-th selected) into ``ws[4, m], ws[5, m]``:
    the angles with cos D <= (r_i^2 + R^2 - L^2) / (2 r_i R), or every vertex (length -1)."""
    r = math.sqrt(ws[4, i])
    c = (r * r + big_r * big_r - length * length) / (2.0 * r * big_r) if r > 0.0 else 2.0
    half = math.acos(min(c, 1.0)) - _WINDOW_SLACK if c < 1.0 else -1.0
    if half > 0.0:
        ws[4, m] = (ws[3, i] + half) % (2.0 * np.pi)
        ws[5, m] = 2.0 * np.pi - 2.0 * half
    else:
        ws[5, m] = -1.0


@kernel
def select_all(ws, n):
    """Every vertex is a candidate end (small polygons): returns (m, windowed)."""
    for i in range(n):
        ws[2, i] = i
    return n, False


@kernel
def select_ends(ws, n):
    """The vertices that can end a tied pair, with their windows above ``_WINDOWS_MIN``
    vertices (see :func:`hull_farthest_pair`): returns (m, windowed)."""
    top, p, q = diameter(ws[0], ws[1], n)
    # The centre: the middle of the longest pair (tight windows for round sets); if the
    # angles about it do not increase along the polygon (a centre on its boundary), the
    # windows are given up: the bound on radii holds about any centre.
    cx = 0.5 * (ws[0, p] + ws[0, q])
    cy = 0.5 * (ws[1, p] + ws[1, q])
    big_r2 = radii_about(ws, n, cx, cy)
    windowed = n > _WINDOWS_MIN and angles_about(ws, n, cx, cy)
    big_r = math.sqrt(big_r2) * (1.0 + 1e-9)
    length = math.sqrt((1.0 - 2.0 * TIE_RTOL) * top) * (1.0 - 1e-9)  # a tied pair is at least this long
    # an end of a tied pair has r + big_r >= length; r^2 is compared, with the same margins
    least = max(length - big_r, 0.0) * (1.0 - 1e-9)
    least2 = least * least
    m = 0
    for i in range(n):
        if ws[4, i] < least2:
            continue
        ws[2, m] = i  # m <= i: the slots overwrite squared radii already used
        if windowed:
            window(ws, i, m, big_r, length)
        m += 1
    return m, windowed


@kernel
def hull_farthest_pair(x, y, n, ws):
    """The farthest pair of a convex polygon (CCW vertices ``x, y``, n of them), with the tie rule.

    Squared distances are taken in coordinates shifted to >= 0 and scaled by a power of two
    to below 1 (exact), so that neither tiny nor huge sets under- or overflow. The pairs
    within ``TIE_RTOL`` of the largest distance are tied; one is the answer (smaller point
    first), several go to :func:`choose_pair`. Small polygons (``_BRUTE_MAX``) try all
    pairs. Larger ones take the largest distance from rotating calipers and then pair only
    what can be tied. About a centre (the
    middle of the longest pair), a vertex at radius r_i and one at r_j <= R at an angle D
    apart are sqrt(r_i^2 + r_j^2 - 2 r_i r_j cos D) apart, so an end of a tied pair (at
    least L long) has r_i + R >= L, and only such vertices are paired. Above
    ``_WINDOWS_MIN`` vertices (round sets, where most pass that test) the partners are also
    restricted to cos D <= (r_i^2 + R^2 - L^2) / (2 r_i R), a window of angles opposite
    each vertex, found by bisection (the angles increase along the polygon; if they do not,
    the centre lies on the boundary and the windows are given up). ``ws`` is scratch space
    of at least (6, n).
    """
    if n == 1 or not scaled_coordinates(x, y, n, ws):
        return 0, 0
    m, windowed = select_all(ws, n) if n <= _BRUTE_MAX else select_ends(ws, n)
    thr = largest_squared_distance(ws, n, m, windowed) * (1.0 - 2.0 * TIE_RTOL)
    count, bi, bj = count_tied(ws, n, m, windowed, thr)
    if count > _MAX_TIED:  # the tie rule without its chirality step: no need to store the pairs
        return longest_tied(x, y, ws, n, m, windowed, thr)
    if count > 1:
        ii = np.empty(count, dtype=np.int64)
        jj = np.empty(count, dtype=np.int64)
        store_tied(ws, n, m, windowed, thr, ii, jj)
        return choose_pair(x, y, n, ii, jj)
    return ordered(x, y, bi, bj)


@kernel
def reach(x, y, n, pax, pay, pbx, pby):
    """The largest distance (hypot) of any vertex from either end of the pair.

    Squared distances find the few candidates (within a relative 1e-12 of the largest, far
    above rounding); only those are measured with hypot, as the reference measures all.
    """
    top = 0.0
    for q in range(n):
        top = max(top, (x[q] - pax) ** 2 + (y[q] - pay) ** 2, (x[q] - pbx) ** 2 + (y[q] - pby) ** 2)
    low = top * (1.0 - 1e-12)
    reach = 0.0
    for q in range(n):
        if (x[q] - pax) ** 2 + (y[q] - pay) ** 2 >= low:
            reach = max(reach, math.hypot(x[q] - pax, y[q] - pay))
        if (x[q] - pbx) ** 2 + (y[q] - pby) ** 2 >= low:
            reach = max(reach, math.hypot(x[q] - pbx, y[q] - pby))
    return reach


@kernel
def pair_ellipse(x, y, n, i, j, eps, out):
    """Eqs. (21), (20), (22) given the farthest pair ``(i, j)`` of ``x, y``: writes ``(h, k, a, b, angle)``.

    The centre ``C_O`` is the pair's midpoint and ``a_1`` half its distance, widened where
    needed so that every point projects inside ``[-a_1, a_1]``: if every point lies within
    ``D`` of both ends, its projection is at most ``D - d/2`` from the centre (``d`` the
    pair's distance). For the farthest pair ``D = d`` and this is the paper's
    ``a_1 = d_max / 2``; for a tied pair a hair shorter than the farthest, it covers the
    difference, so the ellipse encloses the data for any pair. Each point off the axis
    (``|y'| > eps`` in the pair's frame, eq. 21) gives its ``b_i`` (:func:`b_ratio`), and
    ``a_2 = max b_i``; eq. (22) orders the semi-axes.
    """
    pax, pay, pbx, pby = x[i], y[i], x[j], y[j]
    cx = 0.5 * (pax + pbx)
    cy = 0.5 * (pay + pby)
    half = 0.5 * math.hypot(pbx - pax, pby - pay)
    a1 = max(half, reach(x, y, n, pax, pay, pbx, pby) - half)
    if a1 == 0.0:
        out[0], out[1], out[2], out[3], out[4] = cx, cy, 0.0, 0.0, 0.0
        return
    omega = math.atan2(pby - pay, pbx - pax)
    c, s = math.cos(omega), math.sin(omega)
    top = -1.0
    for q in range(n):
        rx = x[q] - cx
        ry = y[q] - cy
        xq = c * rx + s * ry  # eq. (21)
        yq = -s * rx + c * ry
        if abs(yq) > eps:
            top = max(top, b_ratio(xq, yq, a1))
    a2 = top * a1 if top >= 0.0 else 0.0
    if a1 >= a2:
        a, b, angle = a1, a2, omega
    else:
        a, b, angle = a2, a1, omega + 0.5 * np.pi
    out[0], out[1], out[2], out[3] = cx, cy, a, b
    out[4] = (angle + 0.5 * np.pi) % np.pi - 0.5 * np.pi


@kernel
def hull_ellipse(x, y, n, eps, out, ws):
    """The heuristic ellipse of the points whose convex hull is the polygon ``x, y`` (n vertices,
    counter-clockwise) into ``out`` = (h, k, a, b, angle); ``ws`` is scratch of at least (6, n)."""
    i, j = hull_farthest_pair(x, y, n, ws)
    pair_ellipse(x, y, n, i, j, eps, out)


@kernel
def heuristic(points, eps):
    """The heuristic ellipse of section IV-A of any point set (n, 2), n >= 1: (h, k, a, b, angle)."""
    hull = hull_of(points)
    n = hull.shape[0]
    x = np.ascontiguousarray(hull[:, 0])
    y = np.ascontiguousarray(hull[:, 1])
    out = np.empty(5)
    hull_ellipse(x, y, n, eps, out, np.empty((6, n)))
    return out


def as_ellipse(e) -> Ellipse:
    return Ellipse(center=(float(e[0]), float(e[1])), a=float(e[2]), b=float(e[3]), angle=float(e[4]))


def semi_axes_through(x, y, a1: float) -> np.ndarray:
    """The b_i of eq. (20) for points ``(x', y')`` of the pair's frame, eq. (21) (:func:`b_ratio`)."""
    a1 = check.positive("a1", a1)
    x, y = check.real_array("x", x), check.real_array("y", y)
    return np.vectorize(b_ratio, otypes=[float])(x, y, a1) * a1


def farthest_pair(points) -> tuple[int, int]:
    """Indices ``(i, j)`` of the two points at the largest distance, with the tie rule.

    The convex hull, then rotating calipers (:func:`hull_farthest_pair`), O(n log n). Pairs
    within a relative ``TIE_RTOL`` of the largest distance are tied; the choice among them
    depends neither on the order of the points nor on the frame they are given in (see the
    module notes), except for rotationally symmetric sets, which fall back to the
    lexicographic order of the pair's coordinates.

    Parameters
    ----------
    points : array_like, shape (n, 2), n >= 1

    Returns
    -------
    (i, j) : tuple of int
        With ``points[i]`` lexicographically before ``points[j]`` (the first of equal
        points); ``(i, i)`` if all coincide.
    """
    p = check.points_array("points", points, min_points=1)
    hull = hull_of(np.ascontiguousarray(p))
    n = len(hull)
    a, b = hull_farthest_pair(
        np.ascontiguousarray(hull[:, 0]), np.ascontiguousarray(hull[:, 1]), n, np.empty((6, n))
    )
    first = [int(np.flatnonzero((p == hull[v]).all(axis=1))[0]) for v in (a, b)]
    return first[0], first[1]


def ellipse_from_pair(points, i: int, j: int, eps: float = EPS) -> Ellipse:
    """The heuristic ellipse given the farthest pair ``(i, j)`` of ``points``: eqs. (21), (20), (22)
    (:func:`pair_ellipse`)."""
    p = check.points_array("points", points, min_points=1)
    i = check.integer("i", i, minimum=0)
    j = check.integer("j", j, minimum=0)
    if max(i, j) >= len(p):
        raise ValueError(f"i and j must be indices of points (< {len(p)}), got {i} and {j}")
    eps = check.positive("eps", eps)
    out = np.empty(5)
    pair_ellipse(np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]), len(p), i, j, eps, out)
    return as_ellipse(out)


def heuristic_ellipse(points, eps: float = EPS) -> Ellipse:
    """Enclosing ellipse of a point set by the heuristic of section IV-A (:func:`heuristic`).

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
        O(n log n): the hull, then rotating calipers.

    Raises
    ------
    ValueError
        If ``points`` is not of shape (n, 2), holds NaN or inf, has fewer than 3 points, or
        ``eps`` is not > 0.
    """
    p = check.points_array("points", points, min_points=3)
    eps = check.positive("eps", eps)
    return as_ellipse(heuristic(np.ascontiguousarray(p), eps))
