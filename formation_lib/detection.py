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
from typing import NamedTuple

import numpy as np

from . import _validate as check
from .communication import pool_own, receive, send, tally
from .ellipse import EPS, Ellipse, as_ellipse
from .enclosing import METHODS, enclose
from .geometry import ANGLE, H, K
from .hull import monotone_chain, sorted_union, still_the_hull
from .jit import kernel, phase
from .parameters import MAX_MIN_POINTS, MEMORIES
from .tracking import carry_particles, posterior, track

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


class Stores(NamedTuple):
    """Point stores, one row each: a robot's (or the pooled group's) points on one object.

    Each row holds the store's convex hull, or every point for an enclosing method that is
    not hull-invariant; the arrays grow (a new record) when a store needs more room.
    """

    x: np.ndarray  # (stores, capacity) [m] the points
    y: np.ndarray
    n: np.ndarray  # (stores,) how many points are stored
    split: np.ndarray  # (stores,) where the hull's lower chain ends (hull.monotone_chain)
    gathered: np.ndarray  # (stores,) the points gathered, n_data
    ws: np.ndarray  # (6, capacity) scratch


def new_stores(count: int, capacity: int = _CAPACITY) -> Stores:
    """``count`` empty stores with room for ``capacity`` points each."""
    return Stores(
        np.empty((count, capacity)),
        np.empty((count, capacity)),
        np.zeros(count, dtype=np.int64),
        np.zeros(count, dtype=np.int64),
        np.zeros(count, dtype=np.int64),
        np.empty((6, capacity)),
    )


class Pool(NamedTuple):
    """One sample's points of a store group, shared between its robots; allocated once a run.

    The "share" phase fills ``x, y`` with the group's hits and ``owner``, ``truth`` with the
    robot behind each and what it really hit (ground truth, to score the segmentation only);
    ``seen`` and ``wrong`` count, per robot, its readings of the leader and its mislabelled
    points of the sample (logged). The rest is the segmentation's scratch.
    """

    x: np.ndarray  # (N m,) [m]
    y: np.ndarray
    owner: np.ndarray  # (N m,) the robot behind each point
    truth: np.ndarray  # (N m,) what it hit: sensing's labels
    cluster: np.ndarray  # (N m,) scratch of the segmentation
    parent: np.ndarray
    theirs: np.ndarray  # (N m,) bool: the leader's
    seen: np.ndarray  # (N,) each robot's readings of the leader
    wrong: np.ndarray  # (N,) each robot's mislabelled points


def new_pool(robots: int, beams: int) -> Pool:
    """Room for the points of ``robots`` robots with ``beams`` beams each."""
    size = robots * beams
    ints = [np.empty(size, dtype=np.int64) for _ in range(4)]
    return Pool(
        np.empty(size), np.empty(size), *ints, np.zeros(size, dtype=np.bool_),
        np.zeros(robots, dtype=np.int64), np.zeros(robots, dtype=np.int64),
    )  # fmt: skip


@phase
def count_readings(ranges, labels, counts, struck):
    """Each robot's readings of the sample (``ranges`` (N, m), NaN = none) into ``counts[0]``
    (``counts[1]``, its mislabelled points, cleared), and the beams that hit each true obstacle
    (``labels``, ground truth) added to ``struck``. ``counts`` = (pool.seen, pool.wrong)."""
    seen, wrong = counts
    N, M = ranges.shape
    for i in range(N):
        seen[i] = 0
        wrong[i] = 0
        for j in range(M):
            seen[i] += 0 if math.isnan(ranges[i, j]) else 1
            if labels[i, j] > 0:
                struck[labels[i, j] - 1] += 1


@phase
def share(readings, st, pooled, into):
    """The "share" phase: the points store ``st`` gets this sample; how many.

    ``readings`` = (ranges, points, labels) of every robot; ``into`` = (x, y, owner, truth) of
    the pool. Pooled (cooperative mode) every robot's hits; else robot ``st``'s own. The
    paper's robots exchange their points at once and without loss."""
    m = 0
    for i in range(readings[0].shape[0]):
        if pooled or i == st:
            m = pool_own(i, readings, into, m)
    return m


@kernel
def transmit(k, readings, pooled, messenger, inbox):
    """The "send" phase at sample ``k``: through the channel
    (:func:`formation_lib.communication.send`), or over the ideal one the tally of what the
    group shares at once (:func:`formation_lib.communication.tally`)."""
    if messenger.active:
        send(k, readings, messenger, inbox)
    else:
        tally(k, readings[0], pooled, inbox.heard)


@kernel
def gather(k, st, readings, pooled, messenger, inbox, into):
    """The "share" phase of store ``st`` at sample ``k``: what reached it through the channel
    (:func:`formation_lib.communication.receive`), or over the ideal one the paper's
    sharing (:func:`share`); how many points."""
    if messenger.active:
        return receive(k, st, readings, messenger, inbox, into)
    return share(readings, st, pooled, into)


class Detector(NamedTuple):
    """How the robots detect the leader, as the loop takes it (built once from ``DetectionParams``)."""

    method: int  # the row of enclosing.METHODS
    eps: float  # [m] threshold of section IV-A
    min_points: int  # n_data before the first detection
    current: bool  # memory="current": only the latest sample's points are kept
    keep_all: bool  # the method needs every point, not only the hull


@kernel
def _update(stores, s, nx, ny, m, current):
    """One sample's points ``nx, ny`` (m of them) into the hull of store s; whether it changed.

    The arrays must have room for n[s] + m rows.
    """
    hx, hy, hn, hs, gathered, ws = stores  # once: each attribute read counts references
    n_old = hn[s]
    if current:
        changed = m > 0 or n_old > 0
        gathered[s] = m
        if m == 0:
            hn[s] = 0
            return changed
        u = sorted_union(hx[s], hy[s], 0, 0, nx, ny, m, ws[0], ws[1], ws[2], ws[3], ws[4], ws[5])
        hn[s], hs[s] = monotone_chain(ws[4], ws[5], u, hx[s], hy[s], ws[0], ws[1])
        return changed
    if m == 0:
        return False
    gathered[s] += m
    if still_the_hull(hx[s], hy[s], n_old, hs[s], nx, ny, m):
        return False  # about half the samples with hits: no union, no chain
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
def _append(stores, s, nx, ny, m, current):
    """One sample's points into store s, which keeps every point; whether the set changed."""
    hn = stores.n
    changed = m > 0 or (current and hn[s] > 0)
    if current:
        hn[s] = 0
    for q in range(m):
        stores.x[s, hn[s] + q], stores.y[s, hn[s] + q] = nx[q], ny[q]
    hn[s] += m
    stores.gathered[s] = hn[s]
    return changed


@phase
def store_add(stores, s, nx, ny, m, current, keep_all, min_points):
    """Add one sample's hits ``nx, ny`` (m of them) to store s; returns ``(stores, due)``.

    The store keeps its convex hull, or every point when ``keep_all``; the record grows when
    needed, hence the return. ``due``: the ellipse is due, because the stored set changed or
    the store has just reached ``min_points`` (points inside an unchanged hull still count
    towards n_data; whether nearly collinear points change the hull depends on rounding, so
    the first detection must not wait for it).
    """
    need = stores.n[s] + m
    if need > stores.x.shape[1]:  # the counts stay the same arrays: the loop holds them
        x = grow(stores.x, need)
        ws = grow(stores.ws, x.shape[1])
        stores = Stores(x, grow(stores.y, need), stores.n, stores.split, stores.gathered, ws)
    before = stores.gathered[s]
    if keep_all:
        changed = _append(stores, s, nx, ny, m, current)
    else:
        changed = _update(stores, s, nx, ny, m, current)
    due = (changed or before < min_points) and stores.gathered[s] >= min_points
    return stores, due


@kernel
def store_ellipse(stores, s, method, eps, out):
    """The enclosing ellipse (method code ``method``) of store s into ``out`` (h, k, a, b, angle)."""
    enclose(method, stores.x[s], stores.y[s], stores.n[s], eps, out, stores.ws)


@phase
def store_carry(stores, s, centre, dx, dy, dth):
    """Move store s's points with the leader's rigid motion over one sample.

    ``p <- c + (dx, dy) + R(dth) (p - c)``: rotation by the leader's turn ``dth`` about the
    current estimate ``c = centre`` (2,) of its centre, then its exact-arc displacement.
    """
    n = stores.n[s]
    if n == 0:
        return
    hx, hy = stores.x, stores.y
    cx, cy = centre[0], centre[1]
    c, sn = math.cos(dth), math.sin(dth)
    for i in range(n):
        rx = hx[s, i] - cx
        ry = hy[s, i] - cy
        hx[s, i] = (c * rx - sn * ry + cx) + dx
        hy[s, i] = (sn * rx + c * ry + cy) + dy


@kernel
def carry_estimate(est, ell, st, dx, dy, dth):
    """Carry store ``st``'s estimate ``est[st]`` (2,) and its ellipse ``ell[st]`` (h, k, a, b,
    angle) with the leader's motion over one sample: both shift by ``(dx, dy)`` (the rotation is
    about the estimate itself), the ellipse's axis turns by ``dth``. (Indexed here rather than
    handed the rows: a row is a view, counted in and out each time.)"""
    est[st, 0] = est[st, 0] + dx
    est[st, 1] = est[st, 1] + dy
    ell[st, H] = ell[st, H] + dx
    ell[st, K] = ell[st, K] + dy
    ell[st, ANGLE] = (ell[st, ANGLE] + dth + 0.5 * np.pi) % np.pi - 0.5 * np.pi


@phase
def detect(st, rules, stores, parts, hits, beams, leader, estimate):
    """The "detect" phase of store ``st``: its sample's ``hits`` = (x, y, m) into the enclosing
    ellipse of its points (:func:`store_add`, :func:`store_ellipse`), or, with a tracker, into
    its particle filter (:func:`formation_lib.tracking.track`, also weighing the free space of
    ``beams``); once it has ``min_points`` points, its estimate of the leader's centre.

    ``rules`` = (detector, tracker, box) of the run plan; ``leader`` its pose (the heading is
    known to the robots); ``estimate`` = (est, ell) of every store. Returns ``stores`` (they
    may have grown).
    """
    det, tracker, box = rules
    est, ell = estimate
    if tracker.active:
        stores.gathered[st] += hits[2]  # n_data: the tracker keeps no point
        track(st, tracker, parts, hits, beams, (math.cos(leader[2]), math.sin(leader[2])), box)
        if stores.gathered[st] >= det.min_points:
            posterior(parts, st, ell[st])
            est[st, 0], est[st, 1] = ell[st, H], ell[st, K]
        return stores
    stores, due = store_add(stores, st, hits[0], hits[1], hits[2], det.current, det.keep_all, det.min_points)
    if due:
        store_ellipse(stores, st, det.method, det.eps, ell[st])
        est[st, 0], est[st, 1] = ell[st, H], ell[st, K]
    return stores


@phase
def ride(stores, parts, tracker, estimate, motion):
    """Every store's points, estimate, ellipse and particles ride the leader's known ``motion``
    = (dx, dy, dtheta) over one sample (:func:`store_carry`, :func:`carry_estimate`,
    :func:`formation_lib.tracking.carry_particles`); ``estimate`` = (est, ell)."""
    est, ell = estimate
    dx, dy, dth = motion
    for st in range(est.shape[0]):
        store_carry(stores, st, (est[st, 0], est[st, 1]), dx, dy, dth)
        carry_estimate(est, ell, st, dx, dy, dth)
        if tracker.active:
            carry_particles(parts, st, dx, dy)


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
        self.method = check.choice("method", method, tuple(METHODS))
        self._code = METHODS[method].code
        self._stores = new_stores(1)

    @property
    def points(self) -> np.ndarray:
        """The stored points (n, 2): the hull for a hull-invariant method, else all points."""
        n = int(self._stores.n[0])
        return np.column_stack([self._stores.x[0, :n], self._stores.y[0, :n]])

    @property
    def n_points(self) -> int:
        """Points gathered so far (n_data); for ``memory="current"``, in the latest sample."""
        return int(self._stores.gathered[0])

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
        self._stores, due = store_add(
            self._stores, 0, np.ascontiguousarray(new[:, 0]), np.ascontiguousarray(new[:, 1]), len(new),
            self.memory == "current", not METHODS[self.method].hull_invariant, self.min_points,
        )  # fmt: skip
        return bool(due)

    def carry(self, center, displacement, dtheta: float) -> None:
        """Move the stored points with the leader's rigid motion over one sample (:func:`store_carry`)."""
        center = check.real_array("center", center, shape=(2,), what="(2,)")
        displacement = check.real_array("displacement", displacement, shape=(2,), what="(2,)")
        store_carry(self._stores, 0, center, *displacement, check.finite("dtheta", dtheta))

    def ellipse(self) -> Ellipse:
        """The enclosing ellipse of the stored points (requires :attr:`ready`)."""
        if not self.ready:
            raise ValueError(
                f"points: need at least {self.min_points} points to detect, have {self.n_points}"
            )
        out = np.empty(5)
        store_ellipse(self._stores, 0, self._code, self.eps, out)
        return as_ellipse(out)
