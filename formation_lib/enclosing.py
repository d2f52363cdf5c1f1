"""Enclosing methods that can serve as the leader detector (``DetectionParams.method``).

The paper's detector is the heuristic of section IV-A. Every method here maps a point set
``(n, 2)`` and the threshold ``eps`` [m] to an :class:`~formation_lib.ellipse.Ellipse` whose
centre is the leader estimate. A method flagged ``hull_invariant`` depends on the points only
through their convex hull, so the point stores may keep the hull alone; other methods get
every stored point.

Beyond the paper's heuristic:

``"mvee"``
    The minimum-volume enclosing ellipse by Khachiyan's algorithm, with the away steps of
    Todd and Yildirim. The smallest ellipse around a set is the smallest around its hull:
    hull-invariant.
``"pca"``
    The covariance (principal-axes) ellipse: centred at the mean, axes along the principal
    directions. It describes the spread of *all* points (not hull-invariant) and need not
    enclose them.
``"circle"``
    The smallest enclosing circle, Welzl's algorithm (the paper's ref. [19]): the circle the
    paper argues an ellipse improves on for elongated objects. Hull-invariant.
``"consensus"``
    A robust variant of the heuristic against outliers: a point counts only if others
    confirm it, at least ``CONSENSUS_MIN`` points in its ``CONSENSUS_CELL`` grid cell; the
    heuristic then encloses the confirmed points. Whether a hull vertex is kept depends on
    the interior points near it: not hull-invariant. A reading on the leader is repeated
    sample after sample (the data ride on the leader), a spurious one lands anywhere along
    its beam; the price is that sparse true points, such as a beam's single sweep across a
    corner, are dropped too.

Only ``"heuristic"``, ``"mvee"`` and ``"circle"`` guarantee to enclose every point; the
``pca`` ellipse and the ``consensus`` one do not, by design.

Every method is one kernel ``fit(x, y, n, eps, out, ws)`` on coordinate arrays ``x, y``
(n points) that writes ``(h, k, a, b, angle)``, and one row of :data:`METHODS`; the row's
position is the method's code inside the compiled loop, and :func:`enclose` dispatches on
it, the one place that does. A new method is a kernel and a row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _validate as check
from .ellipse import Ellipse, as_ellipse, hull_ellipse
from .hull import hull_of
from .jit import kernel

#: [-] relative tolerance of Khachiyan's algorithm: stop when every point's normalised
#: Mahalanobis distance is within (1 + MVEE_TOL) of d + 1 = 3; the result is then scaled to
#: enclose every point exactly. choice: 1e-10, tight enough that the ellipse of a set and that
#: of its hull (different starting weights) agree within the bound tests/test_enclosing.py
#: holds them to, which looser tolerances miss; the leader's hulls are small, so it is cheap.
MVEE_TOL = 1e-10
MVEE_MAX_ITER = 20_000  # safeguard; the away steps converge linearly, in a few hundred at most

#: [-] semi-axes of the PCA ellipse in standard deviations. choice: 2, so that a uniformly
#: filled ellipse gives back itself (a uniform disc of semi-axis a has standard deviation a/2
#: along it); the PCA ellipse is a description of the data's spread, not a bound.
PCA_SIGMAS = 2.0

#: seed of the shuffle in Welzl's algorithm. The smallest enclosing circle is unique, so the
#: order only changes the running time (expected linear after a random shuffle); a fixed seed
#: keeps the detector deterministic to the last bit.
WELZL_SEED = 19

#: [m] cell size of the consensus test of the robust method. choice: 1 cm, a few times the
#: range noise of a good infrared sensor and under a tenth of the leader's side, so the
#: leader's outline spans dozens of cells while a stray reading sits alone in its cell.
CONSENSUS_CELL = 0.01
#: [-] points a cell needs for its points to count as confirmed. choice: 3, see CONSENSUS_CELL.
CONSENSUS_MIN = 3


@kernel
def axes_of_shape(h, k, sxx, sxy, syy, out):
    """The ellipse ``{z : (z - c)^T S^-1 (z - c) <= 1}`` of a 2x2 PSD ``S`` [m^2] into ``out``.

    The eigenvalues of the symmetric ``S`` in closed form: ``(sxx + syy)/2 +- r`` with
    ``r = hypot((sxx - syy)/2, sxy)``; the major axis at ``atan2(2 sxy, sxx - syy) / 2``.
    """
    mean = 0.5 * (sxx + syy)
    r = math.hypot(0.5 * (sxx - syy), sxy)
    a = math.sqrt(max(mean + r, 0.0))
    b = min(math.sqrt(max(mean - r, 0.0)), a)
    angle = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    out[0], out[1], out[2], out[3] = h, k, a, b
    out[4] = (angle + 0.5 * np.pi) % np.pi - 0.5 * np.pi


@kernel
def _mean_and_degenerate(x, y, n, out):
    """The mean ``(cx, cy)`` of the points, and whether they are degenerate: all coincident (a
    point) or collinear (their segment), which is then written into ``out``."""
    cx = 0.0
    cy = 0.0
    big = 1.0
    for q in range(n):
        cx += x[q]
        cy += y[q]
        big = max(big, abs(x[q]), abs(y[q]))
    cx /= n
    cy /= n
    sxx = sxy = syy = 0.0  # scatter of the centred points, for the degenerate cases
    for q in range(n):
        dx, dy = x[q] - cx, y[q] - cy
        sxx += dx * dx
        sxy += dx * dy
        syy += dy * dy
    # Degenerate sets, measured along the principal axis rather than by the scatter's small
    # eigenvalue, which cancellation leaves at about 1e-8 of the large one for a line.
    ang = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    ex, ey = math.cos(ang), math.sin(ang)
    lo = np.inf
    hi = -np.inf
    off = 0.0
    for q in range(n):
        dx, dy = x[q] - cx, y[q] - cy
        t = dx * ex + dy * ey
        lo, hi = min(lo, t), max(hi, t)
        off = max(off, abs(-dx * ey + dy * ex))
    if hi - lo <= 1e-12 * big:  # all points coincide
        out[0], out[1], out[2], out[3], out[4] = cx, cy, 0.0, 0.0, 0.0
        return cx, cy, True
    if off <= 1e-9 * (hi - lo):  # collinear: the segment itself
        mid = 0.5 * (lo + hi)
        out[0], out[1], out[2], out[3] = cx + mid * ex, cy + mid * ey, 0.5 * (hi - lo), 0.0
        out[4] = (ang + 0.5 * np.pi) % np.pi - 0.5 * np.pi
        return cx, cy, True
    return cx, cy, False


@kernel
def _mahalanobis(x, y, n, centre, u, m):
    """``M_i = q_i^T X(u)^-1 q_i`` of every point into ``m``, with ``q_i`` the lifted point about
    ``centre``; returns ``(j, k)``: the point of largest M and the weighted one of smallest."""
    cx, cy = centre
    # X = sum u q q^T over q = (dx, dy, 1), and its inverse by cofactors (symmetric 3x3)
    a11 = a12 = a13 = a22 = a23 = a33 = 0.0
    for q in range(n):
        dx, dy, w = x[q] - cx, y[q] - cy, u[q]
        a11 += w * dx * dx
        a12 += w * dx * dy
        a13 += w * dx
        a22 += w * dy * dy
        a23 += w * dy
        a33 += w
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    det = a11 * c11 + a12 * c12 + a13 * c13
    j = 0
    k = -1
    for q in range(n):
        dx, dy = x[q] - cx, y[q] - cy
        m[q] = (c11 * dx * dx + c22 * dy * dy + c33 + 2.0 * (c12 * dx * dy + c13 * dx + c23 * dy)) / det
        if m[q] > m[j]:
            j = q
        if u[q] > 0.0 and (k < 0 or m[q] < m[k]):
            k = q
    return j, k


@kernel
def _khachiyan(x, y, n, centre, tol):
    """The weights ``u`` of Khachiyan's algorithm with away steps, to ``max M_i <= (1 + tol) 3``."""
    u = np.full(n, 1.0 / n)
    m = np.empty(n)
    for _ in range(MVEE_MAX_ITER):
        j, k = _mahalanobis(x, y, n, centre, u, m)
        mj, mk = m[j], m[k]
        if mj <= (1.0 + tol) * 3.0:
            break
        if mj - 3.0 >= 3.0 - mk:  # toward step (Khachiyan)
            step = (mj - 3.0) / (3.0 * (mj - 1.0))
            for q in range(n):
                u[q] *= 1.0 - step
            u[j] += step
        else:  # away step (Todd-Yildirim), bounded so that u_k stays >= 0
            step = min((3.0 - mk) / (3.0 * (mk - 1.0)), u[k] / (1.0 - u[k]))
            for q in range(n):
                u[q] *= 1.0 + step
            u[k] = max(u[k] - step, 0.0)
    return u


@kernel
def mvee_fit(x, y, n, tol, out):
    """Minimum-volume enclosing ellipse, Khachiyan's algorithm with away steps, into ``out``.

    Khachiyan's barycentric coordinate ascent on the dual of the MVEE problem: weights ``u``
    on the points, lifted to ``q_i = (x_i, y_i, 1)``; ``X(u) = sum u_i q_i q_i^T``; each step
    moves weight towards the point of largest ``M_i = q_i^T X^-1 q_i`` (Khachiyan 1996), or
    away from the weighted point of smallest ``M_i`` (Todd and Yildirim 2007), whichever
    gains more. At the optimum ``max M_i = d + 1 = 3``. The result is scaled by the largest
    Mahalanobis distance, so it encloses every point. Collinear points give a flat ellipse
    around their segment, coincident ones a point.
    """
    cx, cy, done = _mean_and_degenerate(x, y, n, out)
    if done:
        return
    u = _khachiyan(x, y, n, (cx, cy), tol)
    hx = hy = 0.0
    for q in range(n):
        hx += u[q] * (x[q] - cx)
        hy += u[q] * (y[q] - cy)
    vxx = vxy = vyy = 0.0
    for q in range(n):
        dx, dy = x[q] - cx - hx, y[q] - cy - hy
        vxx += u[q] * dx * dx
        vxy += u[q] * dx * dy
        vyy += u[q] * dy * dy
    sxx, sxy, syy = 2.0 * vxx, 2.0 * vxy, 2.0 * vyy  # shape = d cov
    det = sxx * syy - sxy * sxy
    scale = 0.0
    for q in range(n):
        dx, dy = x[q] - cx - hx, y[q] - cy - hy
        scale = max(scale, (syy * dx * dx - 2.0 * sxy * dx * dy + sxx * dy * dy) / det)
    scale = max(scale, 1.0)
    axes_of_shape(cx + hx, cy + hy, sxx * scale, sxy * scale, syy * scale, out)


@kernel
def pca_fit(x, y, n, n_sigma, out):
    """Covariance (PCA) ellipse into ``out``: mean centre, principal axes ``n_sigma`` std apart."""
    cx = 0.0
    cy = 0.0
    for q in range(n):
        cx += x[q]
        cy += y[q]
    cx /= n
    cy /= n
    sxx = sxy = syy = 0.0
    for q in range(n):
        dx, dy = x[q] - cx, y[q] - cy
        sxx += dx * dx
        sxy += dx * dy
        syy += dy * dy
    f = n_sigma * n_sigma / n
    axes_of_shape(cx, cy, sxx * f, sxy * f, syy * f, out)


@kernel
def _circle_three(ax, ay, bx, by, qx, qy):
    """The circle through three points (centre x, y, radius); for collinear ones, that on the farthest two."""
    ux, uy = bx - ax, by - ay
    vx, vy = qx - ax, qy - ay
    den = 2.0 * (ux * vy - uy * vx)
    if abs(den) < 1e-300:
        hx, hy, r = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * math.hypot(bx - ax, by - ay)
        r_aq, r_bq = 0.5 * math.hypot(qx - ax, qy - ay), 0.5 * math.hypot(qx - bx, qy - by)
        if r_aq > r:
            hx, hy, r = 0.5 * (ax + qx), 0.5 * (ay + qy), r_aq
        if r_bq > r:
            hx, hy, r = 0.5 * (bx + qx), 0.5 * (by + qy), r_bq
        return hx, hy, r
    u2, v2 = ux * ux + uy * uy, vx * vx + vy * vy
    ox = (vy * u2 - uy * v2) / den
    oy = (ux * v2 - vx * u2) / den
    return ax + ox, ay + oy, math.hypot(ox, oy)


@kernel
def circle_fit(x, y, n, out):
    """Smallest enclosing circle, Welzl's randomised incremental algorithm (ref. [19]), into ``out``.

    The points are visited in an order shuffled by a fixed-seed generator (Park and Miller's
    minimal standard, from ``WELZL_SEED``): the circle is unique, the order only sets the
    running time.
    """
    order = np.arange(n)
    state = WELZL_SEED
    for i in range(n - 1, 0, -1):  # Fisher-Yates
        state = (48271 * state) % 2147483647
        j = state % (i + 1)
        order[i], order[j] = order[j], order[i]
    big = 1.0
    for q in range(n):
        big = max(big, abs(x[q]), abs(y[q]))
    slack = 1e-12 * big
    p0 = order[0]
    cx, cy, r = x[p0], y[p0], 0.0
    for a in range(1, n):
        i = order[a]
        if math.hypot(x[i] - cx, y[i] - cy) <= r + slack:
            continue
        cx, cy, r = x[i], y[i], 0.0  # point i is on the boundary of the circle of the first a+1
        for b in range(a):
            j = order[b]
            if math.hypot(x[j] - cx, y[j] - cy) <= r + slack:
                continue
            cx, cy = 0.5 * (x[i] + x[j]), 0.5 * (y[i] + y[j])  # i and j both on it
            r = math.hypot(x[i] - cx, y[i] - cy)
            for c in range(b):
                q = order[c]
                if math.hypot(x[q] - cx, y[q] - cy) > r + slack:
                    cx, cy, r = _circle_three(x[i], y[i], x[j], y[j], x[q], y[q])
    out[0], out[1], out[2], out[3], out[4] = cx, cy, r, r, 0.0


@kernel
def consensus_keep(x, y, n, cell, min_count, keep):
    """Mark in ``keep`` the points confirmed by others: at least ``min_count`` in their grid cell.

    Returns how many were kept.
    """
    keys = np.empty(n, dtype=np.int64)
    for q in range(n):
        keys[q] = (np.int64(math.floor(x[q] / cell)) << np.int64(32)) + np.int64(math.floor(y[q] / cell))
    order = np.argsort(keys)
    kept = 0
    start = 0
    while start < n:
        stop = start + 1
        while stop < n and keys[order[stop]] == keys[order[start]]:
            stop += 1
        ok = stop - start >= min_count
        for q in range(start, stop):
            keep[order[q]] = ok
        kept += (stop - start) if ok else 0
        start = stop
    return kept


@kernel
def consensus_fit(x, y, n, eps, out):
    """The heuristic ellipse of the points kept by :func:`consensus_keep` (all, if fewer than 3)."""
    keep = np.empty(n, dtype=np.bool_)
    kept = consensus_keep(x, y, n, CONSENSUS_CELL, CONSENSUS_MIN, keep)
    use = kept >= 3
    pts = np.empty((kept if use else n, 2))
    m = 0
    for q in range(n):
        if keep[q] or not use:
            pts[m, 0], pts[m, 1] = x[q], y[q]
            m += 1
    hull = hull_of(pts)
    h = hull.shape[0]
    hull_ellipse(
        np.ascontiguousarray(hull[:, 0]), np.ascontiguousarray(hull[:, 1]), h, eps, out, np.empty((6, h))
    )


@kernel
def mvee_method(x, y, n, eps, out, ws):
    """The ``"mvee"`` row: :func:`mvee_fit` at ``MVEE_TOL`` (eps and ws unused)."""
    mvee_fit(x, y, n, MVEE_TOL, out)


@kernel
def pca_method(x, y, n, eps, out, ws):
    """The ``"pca"`` row: :func:`pca_fit` at ``PCA_SIGMAS`` (eps and ws unused)."""
    pca_fit(x, y, n, PCA_SIGMAS, out)


@kernel
def circle_method(x, y, n, eps, out, ws):
    """The ``"circle"`` row: :func:`circle_fit` (eps and ws unused)."""
    circle_fit(x, y, n, out)


@kernel
def consensus_method(x, y, n, eps, out, ws):
    """The ``"consensus"`` row: :func:`consensus_fit` (ws unused)."""
    consensus_fit(x, y, n, eps, out)


@dataclass(frozen=True)
class EnclosingMethod:
    """A detector: one kernel ``kernel(x, y, n, eps, out, ws)``, and whether the hull suffices for it."""

    name: str
    kernel: object  # the compiled (or plain) fit, writing (h, k, a, b, angle) into out
    hull_invariant: bool  # the ellipse depends on the points only through their convex hull
    description: str

    @property
    def code(self) -> int:
        """The method's code inside the compiled loop: its row in :data:`METHODS`."""
        return NAMES.index(self.name)

    def fit(self, points, eps: float) -> Ellipse:
        """The ellipse of ``points`` (n, 2), n >= 1, by this method (:func:`enclose`)."""
        p = check.points_array("points", points, min_points=1)
        eps = check.positive("eps", eps)
        if self.hull_invariant:  # the same ellipse from fewer points, none repeated
            p = hull_of(np.ascontiguousarray(p))
        x, y = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])
        out = np.empty(5)
        enclose(self.code, x, y, len(p), eps, out, np.empty((6, len(p))))
        return as_ellipse(out)


#: The enclosing methods, one row each; the paper's heuristic of section IV-A comes first.
METHODS: dict[str, EnclosingMethod] = {
    row.name: row
    for row in (
        EnclosingMethod(
            "heuristic", hull_ellipse, True, "farthest pair and largest b_i, section IV-A (the paper's)"
        ),
        EnclosingMethod("mvee", mvee_method, True, "minimum-volume enclosing ellipse, Khachiyan's algorithm"),
        EnclosingMethod("pca", pca_method, False, f"covariance ellipse, mean centre, {PCA_SIGMAS:g} sigma"),
        EnclosingMethod("circle", circle_method, True, "smallest enclosing circle, Welzl [19]"),
        EnclosingMethod(
            "consensus",
            consensus_method,
            False,
            f"heuristic on the points with >= {CONSENSUS_MIN} in their {CONSENSUS_CELL * 100:g} cm cell",
        ),
    )
}
#: The methods' names, in code order.
NAMES = tuple(METHODS)
#: Whether each method (by code) depends on the points only through their convex hull, so
#: that a point store may keep the hull alone.
HULL_INVARIANT = tuple(row.hull_invariant for row in METHODS.values())
#: Most rows the compiled dispatch of :func:`enclose` reads (a slot each, unused ones empty).
ROWS = 8
if len(METHODS) > ROWS:
    raise ValueError(f"METHODS has {len(METHODS)} rows; enclose dispatches at most ROWS = {ROWS}: raise ROWS")


@kernel
def _no_method(x, y, n, eps, out, ws):
    """An empty slot of the dispatch: no method has this code."""
    for q in range(5):
        out[q] = np.nan


_M0, _M1, _M2, _M3, _M4, _M5, _M6, _M7 = tuple(row.kernel for row in METHODS.values()) + (_no_method,) * (
    ROWS - len(METHODS)
)


@kernel
def enclose(method, x, y, n, eps, out, ws):
    """The enclosing ellipse of ``x, y`` (n points) by the method of code ``method`` into ``out``.

    For the hull-invariant methods ``x, y`` may be the convex hull (counter-clockwise), and
    for the heuristic they must be (:func:`formation_lib.ellipse.hull_ellipse`); ``ws`` is
    scratch of at least (6, n). The slots are the rows of :data:`METHODS`, in order: direct
    calls, which the compiler can inline, where a loop over a tuple of kernels would not.
    """
    if method == 0:
        _M0(x, y, n, eps, out, ws)
    elif method == 1:
        _M1(x, y, n, eps, out, ws)
    elif method == 2:
        _M2(x, y, n, eps, out, ws)
    elif method == 3:
        _M3(x, y, n, eps, out, ws)
    elif method == 4:
        _M4(x, y, n, eps, out, ws)
    elif method == 5:
        _M5(x, y, n, eps, out, ws)
    elif method == 6:
        _M6(x, y, n, eps, out, ws)
    else:
        _M7(x, y, n, eps, out, ws)


def get_method(name: str) -> EnclosingMethod:
    """The registered method ``name``; ValueError naming the allowed ones otherwise."""
    return METHODS[check.choice("method", name, NAMES)]


def mvee(points, tol: float = MVEE_TOL) -> Ellipse:
    """Minimum-volume enclosing ellipse of ``points`` (n, 2) (:func:`mvee_fit`)."""
    p = check.points_array("points", points, min_points=1)
    out = np.empty(5)
    mvee_fit(
        np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]), len(p), check.positive("tol", tol), out
    )
    return as_ellipse(out)


def pca_ellipse(points, n_sigma: float = PCA_SIGMAS) -> Ellipse:
    """Covariance (PCA) ellipse of ``points`` (n, 2) (:func:`pca_fit`)."""
    p = check.points_array("points", points, min_points=1)
    out = np.empty(5)
    pca_fit(
        np.ascontiguousarray(p[:, 0]),
        np.ascontiguousarray(p[:, 1]),
        len(p),
        check.positive("n_sigma", n_sigma),
        out,
    )
    return as_ellipse(out)


def smallest_enclosing_circle(points) -> Ellipse:
    """Smallest enclosing circle of ``points`` (n, 2) as an Ellipse with ``a = b`` (:func:`circle_fit`)."""
    return METHODS["circle"].fit(points, 1.0)


def consensus_mask(points, cell: float = CONSENSUS_CELL, min_count: int = CONSENSUS_MIN) -> np.ndarray:
    """Boolean mask of the points confirmed by others: at least ``min_count`` in their grid cell."""
    p = check.points_array("points", points)
    keep = np.empty(len(p), dtype=bool)
    consensus_keep(
        np.ascontiguousarray(p[:, 0]),
        np.ascontiguousarray(p[:, 1]),
        len(p),
        check.positive("cell", cell),
        check.integer("min_count", min_count, minimum=1),
        keep,
    )
    return keep
