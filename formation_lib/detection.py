"""On-line leader detection from sequential range data, section IV.

The robots keep the range points they have seen and fit the heuristic ellipse of
:mod:`formation_lib.ellipse` to them; the ellipse's centre is their estimate of the leader's
position. Two facts make this cheap and exact:

* **The hull suffices.** The farthest pair of a set is a pair of its convex-hull vertices,
  and each ``b_i`` of eq. (20) is a quasi-convex function of the point (its sub-level sets
  are ellipses), so its maximum over the set is attained at a hull vertex too. The heuristic
  ellipse of the hull is therefore the heuristic ellipse of all the points, and the store
  keeps only the hull (tested against the all-pairs method on random sets).
* **The data ride on the leader.** The paper accumulates points while the leader moves. The
  followers know the leader's velocities and orientation at every sample, so between two
  samples they move the stored points with the leader's known rigid motion: the exact-arc
  translation of the leader (from its speed and heading, exact) and its rotation
  ``omega_MT dt`` about the robots' current estimate of its centre (the only centre they
  have). On straight stretches this keeps the points on the leader's body exactly; on a
  curve a centre error ``e`` displaces them by about ``|e| omega_MT dt`` a sample.

The store's kernels (:func:`store_add`, :func:`store_ellipse`, :func:`store_carry`,
:func:`carry_estimate`) work on the stores of a whole run at once (arrays indexed by store)
and are what the closed loop runs; :class:`PointStore` is one such store for use from Python.
For an enclosing method that is not hull-invariant (:mod:`formation_lib.enclosing`) a store
keeps every point instead of the hull.
"""

from __future__ import annotations

import math

import numpy as np

from . import _validate as check
from .ellipse import Ellipse, as_ellipse
from .enclosing import HULL_INVARIANT, enclose
from .hull import monotone_chain, sorted_union
from .jit import kernel
from .parameters import EPS, MAX_MIN_POINTS, MEMORIES, METHODS

_CAPACITY = 64  # points a new store has room for; it grows by doubling


@kernel
def grow(a, size):
    """``a`` with room for ``size`` entries along its last axis (a copy at least twice as large)."""
    if a.shape[-1] >= size:
        return a
    cap = max(size, 2 * a.shape[-1])
    b = np.empty(a.shape[:-1] + (cap,))
    b[..., : a.shape[-1]] = a
    return b


@kernel
def _update(s, hx, hy, hn, hs, npts, nx, ny, m, current, ws):
    """One sample's points ``nx, ny`` (m of them) into the hull of store s.

    ``hx, hy`` (stores, cap) hold the hulls, ``hn`` their sizes and ``hs`` the index of
    their largest vertex (see :func:`_chain`), ``npts`` the points gathered (n_data); ``ws``
    (6, cap) is scratch space. The arrays must have room for hn[s] + m rows. Returns whether
    the stored hull changed.
    """
    n_old = hn[s]
    if current:
        changed = m > 0 or n_old > 0
        npts[s] = m
        if m == 0:
            hn[s] = 0
            return changed
        u = sorted_union(hx[s], hy[s], 0, 0, nx, ny, m, ws[0], ws[1], ws[2], ws[3], ws[4], ws[5])
        hn[s], hs[s] = monotone_chain(ws[4], ws[5], u, hx[s], hy[s], ws[0], ws[1])
        return changed
    if m == 0:
        return False
    npts[s] += m
    u = sorted_union(hx[s], hy[s], n_old, hs[s], nx, ny, m, ws[0], ws[1], ws[2], ws[3], ws[4], ws[5])
    h, split = monotone_chain(ws[4], ws[5], u, ws[2], ws[3], ws[0], ws[1])
    changed = h != n_old
    if not changed:
        for i in range(h):
            if ws[2, i] != hx[s, i] or ws[3, i] != hy[s, i]:
                changed = True
                break
    if changed:
        for i in range(h):
            hx[s, i], hy[s, i] = ws[2, i], ws[3, i]
        hn[s], hs[s] = h, split
    return changed


@kernel
def _append(s, hx, hy, hn, npts, nx, ny, m, current):
    """One sample's points into store s, which keeps every point; whether the set changed."""
    changed = m > 0 or (current and hn[s] > 0)
    if current:
        hn[s] = 0
    for q in range(m):
        hx[s, hn[s] + q], hy[s, hn[s] + q] = nx[q], ny[q]
    hn[s] += m
    npts[s] = hn[s]
    return changed


@kernel
def store_add(s, hx, hy, hn, hs, npts, nx, ny, m, current, keep_all, min_points, ws):
    """Add one sample's hits ``nx, ny`` (m of them) to store s; returns ``(hx, hy, ws, due)``.

    ``hx, hy`` (stores, capacity) hold each store's points (its convex hull, or every point
    when ``keep_all``), ``hn`` how many, ``hs`` where the hull's lower chain ends, ``npts`` the
    points gathered (n_data); ``ws`` is scratch space. The arrays grow when needed, hence the
    return. ``due``: the ellipse is due, because the stored set changed or the store has just
    reached ``min_points`` (points inside an unchanged hull still count towards n_data;
    whether nearly collinear points change the hull depends on rounding, so the first
    detection must not wait for it).
    """
    need = hn[s] + m
    if need > hx.shape[1]:
        hx = grow(hx, need)
        hy = grow(hy, need)
    if ws.shape[1] < hx.shape[1]:
        ws = grow(ws, hx.shape[1])
    before = npts[s]
    if keep_all:
        changed = _append(s, hx, hy, hn, npts, nx, ny, m, current)
    else:
        changed = _update(s, hx, hy, hn, hs, npts, nx, ny, m, current, ws)
    due = (changed or before < min_points) and npts[s] >= min_points
    return hx, hy, ws, due


@kernel
def store_ellipse(s, hx, hy, hn, method, eps, out, ws):
    """The enclosing ellipse (method code ``method``) of store s into ``out`` (h, k, a, b, angle)."""
    enclose(method, hx[s], hy[s], hn[s], eps, out, ws)


@kernel
def store_carry(s, hx, hy, hn, cx, cy, dx, dy, dth):
    """Move store s's points with the leader's rigid motion over one sample.

    ``p <- c + (dx, dy) + R(dth) (p - c)``: rotation by the leader's turn ``dth`` about the
    current estimate ``c = (cx, cy)`` of its centre, then its exact-arc displacement.
    """
    n = hn[s]
    if n == 0:
        return
    c, sn = math.cos(dth), math.sin(dth)
    for i in range(n):
        rx = hx[s, i] - cx
        ry = hy[s, i] - cy
        hx[s, i] = (c * rx - sn * ry + cx) + dx
        hy[s, i] = (sn * rx + c * ry + cy) + dy


@kernel
def carry_estimate(est, ell, dx, dy, dth):
    """Carry an estimate ``est`` (2,) and its ellipse ``ell`` (h, k, a, b, angle) with the leader's
    motion over one sample: both shift by ``(dx, dy)`` (the rotation is about the estimate
    itself), the ellipse's axis turns by ``dth``."""
    est[0] = est[0] + dx
    est[1] = est[1] + dy
    ell[0] = ell[0] + dx
    ell[1] = ell[1] + dy
    ell[4] = (ell[4] + dth + 0.5 * np.pi) % np.pi - 0.5 * np.pi


class PointStore:
    """The range points one robot (or, pooled, the whole group) has gathered on the leader.

    The very kernels of the closed loop on a single store, for use from Python (tests, the
    benchmark, teaching).

    Parameters
    ----------
    memory : {"sequential", "current"}
        ``"sequential"`` keeps every point ever seen, as the paper does; ``"current"`` keeps
        only the latest sample's points, for comparison.
    eps : float
        Threshold of the heuristic [m].
    method : str
        Enclosing method of :mod:`formation_lib.enclosing`. For a hull-invariant method
        (the paper's heuristic) only the convex hull of the points is kept.
    min_points : int
        Points needed before the first detection (the paper's n_data >= 3).
    """

    def __init__(
        self, memory: str = "sequential", eps: float = EPS, method: str = "heuristic", min_points: int = 3
    ):
        self.memory = check.choice("memory", memory, MEMORIES)
        self.min_points = check.integer("min_points", min_points, minimum=3, maximum=MAX_MIN_POINTS)
        self.eps = check.positive("eps", eps)
        self.method = check.choice("method", method, METHODS)
        self._code = METHODS.index(method)
        self._x, self._y = np.empty((1, _CAPACITY)), np.empty((1, _CAPACITY))
        self._n, self._split, self._gathered = (np.zeros(1, dtype=np.int64) for _ in range(3))
        self._ws = np.empty((6, _CAPACITY))

    @property
    def points(self) -> np.ndarray:
        """The stored points (n, 2): the hull for a hull-invariant method, else all points."""
        n = int(self._n[0])
        return np.column_stack([self._x[0, :n], self._y[0, :n]])

    @property
    def n_points(self) -> int:
        """Points gathered so far (n_data); for ``memory="current"``, in the latest sample."""
        return int(self._gathered[0])

    @property
    def ready(self) -> bool:
        """Whether there are enough data to detect (the paper's n_data >= 3)."""
        return self.n_points >= self.min_points

    def add(self, points) -> bool:
        """Add one sample's hits (rows with NaN are misses); whether the ellipse is due.

        See :func:`store_add`.
        """
        new = check.real_array("points", points, trailing=(2,), allow_nan=True, what="(..., 2)").reshape(
            -1, 2
        )
        new = new[np.isfinite(new).all(axis=1)]
        self._x, self._y, self._ws, due = store_add(
            0, self._x, self._y, self._n, self._split, self._gathered,
            np.ascontiguousarray(new[:, 0]), np.ascontiguousarray(new[:, 1]), len(new),
            self.memory == "current", not HULL_INVARIANT[self._code], self.min_points, self._ws,
        )  # fmt: skip
        return bool(due)

    def carry(self, center, displacement, dtheta: float) -> None:
        """Move the stored points with the leader's rigid motion over one sample (:func:`store_carry`)."""
        center = check.real_array("center", center, shape=(2,), what="(2,)")
        displacement = check.real_array("displacement", displacement, shape=(2,), what="(2,)")
        store_carry(0, self._x, self._y, self._n, *center, *displacement, check.finite("dtheta", dtheta))

    def ellipse(self) -> Ellipse:
        """The enclosing ellipse of the stored points (requires :attr:`ready`)."""
        if not self.ready:
            raise ValueError(
                f"points: need at least {self.min_points} points to detect, have {self.n_points}"
            )
        out = np.empty(5)
        store_ellipse(0, self._x, self._y, self._n, self._code, self.eps, out, self._ws)
        return as_ellipse(out)
