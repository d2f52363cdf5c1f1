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
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .ellipse import Ellipse


@dataclass(frozen=True)
class EnclosingMethod:
    """A detector: ``fit(points, eps) -> Ellipse``."""

    name: str
    fit: Callable[[np.ndarray, float], Ellipse]
    hull_invariant: bool
    description: str


def _heuristic(points, eps):
    from .detection import convex_hull, hull_ellipse  # the hull gives the same ellipse, faster

    return hull_ellipse(convex_hull(points), eps)


def _from_shape(center, shape) -> Ellipse:
    """The ellipse ``{x : (x - c)^T shape^-1 (x - c) <= 1}`` for a 2x2 PSD ``shape`` [m^2]."""
    w, v = np.linalg.eigh(0.5 * (shape + shape.T))  # ascending eigenvalues
    w = np.maximum(w, 0.0)
    a, b = float(np.sqrt(w[1])), float(np.sqrt(w[0]))
    angle = float(np.arctan2(v[1, 1], v[0, 1]))
    angle = float((angle + 0.5 * np.pi) % np.pi - 0.5 * np.pi)
    return Ellipse(center=(float(center[0]), float(center[1])), a=a, b=min(b, a), angle=angle)


#: [-] relative tolerance of Khachiyan's algorithm: stop when every point's normalised
#: Mahalanobis distance is within (1 + MVEE_TOL) of d + 1 = 3, i.e. the ellipse's area is
#: within about 1e-7 of the minimum; the result is then scaled to enclose every point exactly.
MVEE_TOL = 1e-7
MVEE_MAX_ITER = 20_000  # safeguard; the away steps converge linearly, in a few hundred at most


def mvee(points, tol: float = MVEE_TOL) -> Ellipse:
    """Minimum-volume enclosing ellipse, Khachiyan's algorithm with away steps.

    Khachiyan's barycentric coordinate ascent on the dual of the MVEE problem: weights ``u``
    on the points, lifted to ``q_i = (x_i, 1)``; ``X(u) = sum u_i q_i q_i^T``; each step
    moves weight towards the point of largest ``M_i = q_i^T X^-1 q_i`` (Khachiyan 1996), or
    away from the weighted point of smallest ``M_i`` (Todd and Yildirim 2007), whichever
    gains more. At the optimum ``max M_i = d + 1``.

    Parameters
    ----------
    points : ndarray, shape (n, 2)
    tol : float
        Relative optimality tolerance on ``max M_i / (d + 1) - 1``.

    Returns
    -------
    Ellipse
        Encloses every point (the shape is scaled by the largest Mahalanobis distance).
        Collinear points give a flat ellipse around their segment, coincident ones a point.
    """
    p = np.asarray(points, dtype=float)
    center0 = p.mean(axis=0)
    x = p - center0  # centred for conditioning
    u0, s0, vt = np.linalg.svd(x, full_matrices=False)
    if s0[0] <= 1e-12 * max(1.0, float(np.abs(p).max())):  # all points coincide
        return Ellipse(center=tuple(center0), a=0.0, b=0.0, angle=0.0)
    if s0[1] <= 1e-9 * s0[0]:  # collinear: the segment itself
        t = x @ vt[0]
        mid = 0.5 * (t.min() + t.max())
        c = center0 + mid * vt[0]
        angle = float(np.arctan2(vt[0, 1], vt[0, 0]))
        angle = float((angle + 0.5 * np.pi) % np.pi - 0.5 * np.pi)
        # built directly: an eigen-decomposition of the rank-1 shape would leave b ~ sqrt(rounding)
        return Ellipse(
            center=(float(c[0]), float(c[1])), a=0.5 * float(t.max() - t.min()), b=0.0, angle=angle
        )
    n, d = len(x), 2
    q = np.vstack([x.T, np.ones(n)])  # (3, n)
    u = np.full(n, 1.0 / n)
    for _ in range(MVEE_MAX_ITER):
        X = (q * u) @ q.T
        m = np.einsum("in,in->n", q, np.linalg.solve(X, q))
        j = int(np.argmax(m))
        mj = m[j]
        weighted = u > 0.0
        k = int(np.flatnonzero(weighted)[np.argmin(m[weighted])])
        mk = m[k]
        if mj <= (1.0 + tol) * (d + 1):
            break
        if mj - (d + 1) >= (d + 1) - mk:  # toward step (Khachiyan)
            step = (mj - d - 1) / ((d + 1) * (mj - 1.0))
            u *= 1.0 - step
            u[j] += step
        else:  # away step (Todd-Yildirim), bounded so that u_k stays >= 0
            step = min((d + 1 - mk) / ((d + 1) * (mk - 1.0)), u[k] / (1.0 - u[k]))
            u *= 1.0 + step
            u[k] -= step
            u[k] = max(u[k], 0.0)
    c = x.T @ u
    cov = (x.T * u) @ x - np.outer(c, c)
    shape = d * cov  # the ellipse {z : (z - c)^T (d cov)^-1 (z - c) <= 1}
    inv = np.linalg.inv(shape)
    rel = x - c
    scale = float(np.max(np.einsum("ni,ij,nj->n", rel, inv, rel)))
    return _from_shape(c + center0, shape * max(scale, 1.0))


#: [-] semi-axes of the PCA ellipse in standard deviations. choice: 2, so that a uniformly
#: filled ellipse gives back itself (a uniform disc of semi-axis a has standard deviation a/2
#: along it); the PCA ellipse is a description of the data's spread, not a bound.
PCA_SIGMAS = 2.0


def pca_ellipse(points, n_sigma: float = PCA_SIGMAS) -> Ellipse:
    """Covariance (PCA) ellipse: mean centre, principal axes ``n_sigma`` standard deviations."""
    p = np.asarray(points, dtype=float)
    c = p.mean(axis=0)
    rel = p - c
    cov = rel.T @ rel / len(p)
    return _from_shape(c, cov * n_sigma**2)


def _circle_two(a, b):
    c = 0.5 * (a + b)
    return c, float(np.hypot(*(a - c)))


def _circle_three(a, b, c):
    bx, by = b - a
    cx, cy = c - a
    den = 2.0 * (bx * cy - by * cx)
    if abs(den) < 1e-300:  # collinear: the circle on the farthest two
        pairs = [_circle_two(a, b), _circle_two(a, c), _circle_two(b, c)]
        return max(pairs, key=lambda cr: cr[1])
    b2, c2 = bx * bx + by * by, cx * cx + cy * cy
    ux = (cy * b2 - by * c2) / den
    uy = (bx * c2 - cx * b2) / den
    center = a + np.array([ux, uy])
    return center, float(np.hypot(ux, uy))


#: seed of the shuffle in Welzl's algorithm. The smallest enclosing circle is unique, so the
#: order only changes the running time (expected linear after a random shuffle); a fixed seed
#: keeps the detector deterministic to the last bit.
WELZL_SEED = 19


def smallest_enclosing_circle(points) -> Ellipse:
    """Smallest enclosing circle, Welzl's randomised incremental algorithm (ref. [19]).

    Returned as an :class:`~formation_lib.ellipse.Ellipse` with ``a = b`` (``angle = 0``).
    """
    p = np.asarray(points, dtype=float)
    p = p[np.random.default_rng(WELZL_SEED).permutation(len(p))]
    slack = 1e-12 * max(1.0, float(np.abs(p).max()))

    def inside(center, r, q):
        return np.hypot(*(q - center)) <= r + slack

    center, r = p[0], 0.0
    for i in range(1, len(p)):
        if inside(center, r, p[i]):
            continue
        center, r = p[i], 0.0  # p[i] is on the boundary of the circle of p[:i+1]
        for j in range(i):
            if inside(center, r, p[j]):
                continue
            center, r = _circle_two(p[i], p[j])  # p[i] and p[j] both on it
            for k in range(j):
                if not inside(center, r, p[k]):
                    center, r = _circle_three(p[i], p[j], p[k])
    return Ellipse(center=(float(center[0]), float(center[1])), a=r, b=r, angle=0.0)


#: [m] cell size of the consensus test of the robust method. choice: 1 cm, a few times the
#: range noise of a good infrared sensor and under a tenth of the leader's side, so the
#: leader's outline spans dozens of cells while a stray reading sits alone in its cell.
CONSENSUS_CELL = 0.01
#: [-] points a cell needs for its points to count as confirmed. choice: 3, see CONSENSUS_CELL.
CONSENSUS_MIN = 3


def consensus_mask(points, cell: float = CONSENSUS_CELL, min_count: int = CONSENSUS_MIN) -> np.ndarray:
    """Boolean mask of the points confirmed by others: at least ``min_count`` in their grid cell."""
    p = np.asarray(points, dtype=float)
    keys = np.floor(p / cell).astype(np.int64)
    key = (keys[:, 0] << 32) + keys[:, 1]
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    return counts[inverse] >= min_count


def _hull(points):
    """Convex hull vertices; the fast Qhull when SciPy is there (many points), else the library's."""
    from .detection import convex_hull

    if len(points) < 64:
        return convex_hull(points)
    try:
        from scipy.spatial import ConvexHull, QhullError
    except ImportError:  # pragma: no cover - SciPy is in the pinned requirements
        return convex_hull(points)
    try:
        return points[ConvexHull(points).vertices]
    except QhullError:  # degenerate (collinear) sets
        return convex_hull(points)


def consensus_ellipse(points, eps) -> Ellipse:
    """The heuristic ellipse of the points kept by :func:`consensus_mask` (all, if < 3 kept)."""
    from .detection import hull_ellipse

    p = np.asarray(points, dtype=float)
    keep = consensus_mask(p)
    kept = p[keep] if np.count_nonzero(keep) >= 3 else p
    return hull_ellipse(_hull(kept), eps)


def _mvee(points, eps):
    return mvee(points)


def _pca(points, eps):
    return pca_ellipse(points)


def _circle(points, eps):
    return smallest_enclosing_circle(points)


METHODS: dict[str, EnclosingMethod] = {
    "heuristic": EnclosingMethod(
        "heuristic", _heuristic, True, "farthest pair and largest b_i, section IV-A (the paper's)"
    ),
    "mvee": EnclosingMethod("mvee", _mvee, True, "minimum-volume enclosing ellipse, Khachiyan's algorithm"),
    "pca": EnclosingMethod("pca", _pca, False, f"covariance ellipse, mean centre, {PCA_SIGMAS:g} sigma"),
    "circle": EnclosingMethod("circle", _circle, True, "smallest enclosing circle, Welzl [19]"),
    "consensus": EnclosingMethod(
        "consensus",
        consensus_ellipse,
        False,
        f"heuristic on the points with >= {CONSENSUS_MIN} in their {CONSENSUS_CELL * 100:g} cm cell",
    ),
}


def get_method(name: str) -> EnclosingMethod:
    """The registered method ``name``; ValueError naming the allowed ones otherwise."""
    if not isinstance(name, str) or name not in METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {name!r}")
    return METHODS[name]
