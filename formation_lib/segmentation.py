"""Segmentation of range data into objects, the paper's future work (sections IV and VI).

The paper assumes that every range point belongs to the one object it detects, the leader;
it names "the segmentation method of the set of points ... to the detection of more than
one object at a time" as future work. In a world with obstacles (:mod:`formation_lib.world`)
the robots here do it in three steps each sample, from their readings alone:

1. **Distance-gap clustering** (:func:`gap_clusters`): single linkage, two points closer
   than ``gap`` belong to one object. Choice: ``gap`` is a robot's diameter, 2 R_R = 0.13 m,
   because a robot cannot pass between two bodies closer than that, so treating them as one
   object loses no path; at the sensors' 30 deg spacing two beams on one face 0.25 m away
   land about 0.13 m apart, so one face may first come as two clusters, which step 3 joins
   as soon as the points between them are seen.
2. **The leader's clusters** (:func:`mark_leader`): the robots know the leader's motion and
   carry their estimate of its position with it (:mod:`formation_lib.detection`); a cluster
   with a point within ``gate`` of that prediction is the leader's. Choice: ``gate`` 0.2 m,
   the leader's half-diagonal (0.092 m) plus the radius of the initial guess (0.1 m), so the
   leader's own points always pass before its first detection. Every other cluster is an
   obstacle. A static obstacle closer than ``gate`` to the leader's centre would be taken for
   part of it: the segmentation's limit, scored (``mislabelled``) rather than hidden.
3. **Objects with sequential data** (:func:`add_to_objects`): obstacles are static, so their
   points are kept in the world frame, each object in a store of its own (the leader's are
   carried with its motion instead). A cluster joins the object that has a stored point within
   ``2 (R_R + margin)`` (or ``gap`` if larger) of one of its points, or an ellipse that holds
   one; one that touches several objects joins them into one; one that touches none starts a
   new object. Choice: the test is on the points, as step 1's, and not on the ellipse grown by
   ``gap``: an ellipse covers free space beside what was seen, and grown it reaches out to the
   next obstacle, so in dense clutter objects chained into one whose ellipse spread over free
   space and over the robots driving in it, whose cycle then gave them no protection; and two
   objects a robot cannot pass between with its margin on both sides are one, else it tried to
   squeeze between their overlapping cycles (both seen in the obstacle study's hard worlds).
   Each object is enclosed by the heuristic ellipse (:mod:`formation_lib.ellipse`), or, with
   ``many``, by several (:func:`split_ellipses`): the paper's "one big ellipse or many".
   Choice: an object's ellipses are computed again only when a new point falls outside them
   (or objects join). Ellipses that still enclose every point are all the avoidance needs, and
   the heuristic is at its slowest on the round hulls a robot gathers when it circles an
   obstacle (many tied farthest pairs).

The kernels are what the closed loop runs. The simulator knows what each beam really hit
(:func:`formation_lib.sensing.sense`'s labels); it only scores the segmentation with it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import _validate as check
from .avoidance import cycle_axes
from .detection import Stores, new_stores, store_add
from .ellipse import EPS, heuristic
from .geometry import ANGLE, A, B, H, K, ellipse_level
from .jit import kernel
from .parameters import MIN_THICKNESS, OBJECT_ELLIPSES
from .world import MAX_EXTENT

#: Most ellipses one object is enclosed by with ``many`` (three halvings).
MAX_PARTS = 8
#: Most objects a robot (or, pooled, the group) keeps apart; a cluster beyond that joins the
#: nearest object, so no data is ever dropped.
MAX_OBJECTS = 32
#: A split of an ellipse into two is kept only if the two, grown by the robot's clearance,
#: cover less than this fraction of the one grown alike: the free space it gives back must be
#: worth a second cycle. Choice: 10 % less.
SPLIT_GAIN = 0.9
#: [m] with ``many`` every point is kept, but one within this of a kept point adds nothing:
#: a static object's faces are seen again every sample. Choice: 3 mm, under the sensors'
#: spacing on a face and far under the robots' clearance.
DEDUP = 0.003


@kernel
def gap_clusters(px, py, m, gap, cluster, parent):
    """Single-linkage clusters of the ``m`` points ``px, py``: points closer than ``gap`` [m] are
    linked. Writes each point's cluster (0, 1, ... in order of first appearance) into
    ``cluster`` and returns the number of clusters; ``parent`` (>= m) is scratch space."""
    for a in range(m):
        parent[a] = a
    for a in range(m):
        for b in range(a + 1, m):
            if math.hypot(px[a] - px[b], py[a] - py[b]) < gap:
                ra = a
                while parent[ra] != ra:
                    ra = parent[ra]
                rb = b
                while parent[rb] != rb:
                    rb = parent[rb]
                if ra != rb:
                    parent[max(ra, rb)] = min(ra, rb)
    count = 0
    for a in range(m):  # roots come first in their cluster (parent[r] <= r), so r <= a
        r = a
        while parent[r] != r:
            r = parent[r]
        if r == a:
            cluster[a] = count
            count += 1
        else:
            cluster[a] = cluster[r]
    return count


@kernel
def mark_leader(px, py, m, cluster, centre, gate, leader):
    """Which clusters are the leader's: those with a point within ``gate`` [m] of the predicted
    ``centre`` (cx, cy). Writes a flag per point into ``leader`` (bool, m)."""
    cx, cy = centre[0], centre[1]
    for a in range(m):
        leader[a] = False
    for a in range(m):
        if math.hypot(px[a] - cx, py[a] - cy) <= gate:
            for b in range(m):
                if cluster[b] == cluster[a]:
                    leader[b] = True


@kernel
def in_grown_ellipse(x, y, ell, grow_by):
    """Whether ``(x, y)`` lies in the ellipse ``ell`` (h, k, a, b, angle) grown by ``grow_by`` [m]
    on both semi-axes."""
    return ellipse_level(x, y, ell, grow_by) <= 1.0


@kernel
def object_ellipse(x, y, n, eps, out, thickness=0.0):
    """The heuristic ellipse of an object's ``n`` points (any n >= 1, hull or not) into ``out``,
    at least ``thickness`` [m] across: its semi-axes no less than ``thickness / 2`` (points on a
    line, a face seen from one side, give ``b = 0``; see :class:`Segmenter`)."""
    pts = np.empty((n, 2))
    for i in range(n):
        pts[i, 0], pts[i, 1] = x[i], y[i]
    e = heuristic(pts, eps)
    for q in range(5):
        out[q] = e[q]
    half = 0.5 * thickness
    out[B] = max(out[B], half)
    out[A] = max(out[A], out[B])


@kernel
def _grown_area(ell, clearance):
    """The area over pi of the elliptic cycle about ``ell`` (:func:`formation_lib.avoidance.cycle_axes`)."""
    a_, b_ = cycle_axes(ell[A], ell[B], clearance, False)
    return a_ * b_


@kernel
def _two_means(x, y, n, part, p, ell, bx, by):
    """Split part ``p`` of the points in two by 2-means seeded at the two ends of its ellipse's
    major axis (the farthest pair); returns the sizes (n1, n2), the halves in ``bx, by``
    (first ``n1`` from the start, then ``n2`` from the end) and the side of each point of the
    part in ``part`` (``p`` stays, -1 goes)."""
    c, s = math.cos(ell[ANGLE]), math.sin(ell[ANGLE])
    ax, ay = ell[H] - ell[A] * c, ell[K] - ell[A] * s
    bx0, by0 = ell[H] + ell[A] * c, ell[K] + ell[A] * s
    for _ in range(8):
        sx1 = sy1 = sx2 = sy2 = 0.0
        c1 = c2 = 0
        for i in range(n):
            if part[i] == p or part[i] == -1:
                if (x[i] - ax) ** 2 + (y[i] - ay) ** 2 <= (x[i] - bx0) ** 2 + (y[i] - by0) ** 2:
                    part[i] = p
                    sx1 += x[i]
                    sy1 += y[i]
                    c1 += 1
                else:
                    part[i] = -1
                    sx2 += x[i]
                    sy2 += y[i]
                    c2 += 1
        if c1 == 0 or c2 == 0:
            break
        ax, ay, bx0, by0 = sx1 / c1, sy1 / c1, sx2 / c2, sy2 / c2
    n1 = 0
    n2 = 0
    for i in range(n):
        if part[i] == p:
            bx[n1], by[n1] = x[i], y[i]
            n1 += 1
        elif part[i] == -1:
            n2 += 1
            bx[n - n2], by[n - n2] = x[i], y[i]
    return n1, n2


@kernel
def split_ellipses(x, y, n, eps, clearance, out, thickness=0.0):
    """Enclose ``n`` points by up to ``MAX_PARTS`` ellipses ("many"); returns how many, in ``out``.

    Start from the heuristic ellipse of all the points; split a part in two by 2-means seeded
    at the ends of its ellipse's major axis (the two arms of an L go apart) while the two
    halves' ellipses, grown by ``clearance`` (R_R plus the cycle's margin, what a robot must
    keep away), cover less than ``SPLIT_GAIN`` of the part's grown ellipse (the sum of their
    areas, an upper bound of their union). Every ellipse is at least ``thickness`` [m] across
    (:func:`object_ellipse`). Deterministic.
    """
    part = np.zeros(n, dtype=np.int64)
    bx = np.empty(n)
    by = np.empty(n)
    e1 = np.empty(5)
    e2 = np.empty(5)
    count = 1
    object_ellipse(x, y, n, eps, out[0], thickness)
    p = 0
    while p < count and count < MAX_PARTS:
        n1, n2 = _two_means(x, y, n, part, p, out[p], bx, by)
        if n1 == 0 or n2 == 0:
            for i in range(n):
                if part[i] == -1:
                    part[i] = p
            p += 1
            continue
        object_ellipse(bx, by, n1, eps, e1, thickness)
        object_ellipse(bx[n - n2 :], by[n - n2 :], n2, eps, e2, thickness)
        if _grown_area(e1, clearance) + _grown_area(e2, clearance) < SPLIT_GAIN * _grown_area(
            out[p], clearance
        ):
            for i in range(n):
                if part[i] == -1:
                    part[i] = count
            for q in range(5):
                out[p, q] = e1[q]
                out[count, q] = e2[q]
            count += 1  # try the same part again: its first half may split further
        else:
            for i in range(n):
                if part[i] == -1:
                    part[i] = p
            p += 1
    return count


class Segmenter(NamedTuple):
    """How the robots segment their data, as the loop takes it (built once from the scenario)."""

    gap: float  # [m] the distance gap of :func:`gap_clusters`
    gate: float  # [m] the leader's clusters lie this close to its prediction
    many: bool  # "many" ellipses per object (every point kept) or one (the hull)
    eps: float  # [m] threshold of the heuristic ellipse
    clearance: float  # [m] R_R + margin, what a split must give back (:func:`split_ellipses`)
    thickness: float  # [m] least width of an object's ellipse (AvoidanceParams.thickness)


class Objects(NamedTuple):
    """The obstacle objects the robots keep: store group g's are slots ``g * slots + q``."""

    stores: Stores  # each object's points (hull, or every point with "many")
    ell: np.ndarray  # (groups * slots, MAX_PARTS, 5) their ellipses
    parts: np.ndarray  # (groups * slots,) how many ellipses each has; 0: an unused slot
    struck: np.ndarray  # (obstacles,) ground truth: the beams that hit each true obstacle
    slots: int  # objects a store group keeps apart: MAX_OBJECTS, none in an empty world
    hull: bool  # each store keeps its object's convex hull, counter-clockwise (not "many")


def new_objects(groups: int, obstacles: int, many: bool = False) -> Objects:
    """No objects yet, for ``groups`` store groups in a world of ``obstacles`` obstacles: each
    group has ``MAX_OBJECTS`` slots, or none in an empty world; their stores keep every point
    with ``many``, else each object's hull."""
    slots = MAX_OBJECTS if obstacles else 0
    return Objects(
        new_stores(groups * slots),
        np.full((groups * slots, MAX_PARTS, 5), np.nan),
        np.zeros(groups * slots, dtype=np.int64),
        np.zeros(obstacles, dtype=np.int64),
        slots,
        not many,
    )


@kernel
def _cluster_points(pool, m, cl, xs, ys):
    """The points of cluster ``cl`` that are not the leader's into ``xs, ys``; how many."""
    k = 0
    for a in range(m):
        if not pool.theirs[a] and pool.cluster[a] == cl:
            xs[k], ys[k] = pool.x[a], pool.y[a]
            k += 1
    return k


@kernel
def _touches(objects, s, xs, ys, k, gap):
    """Whether one of the points ``xs, ys`` (k) lies within ``gap`` of a stored point of object
    slot s, or inside one of its ellipses (module notes, step 3)."""
    st = objects.stores
    for a in range(k):
        for i in range(st.n[s]):
            if math.hypot(st.x[s, i] - xs[a], st.y[s, i] - ys[a]) < gap:
                return True
        for e in range(objects.parts[s]):
            if in_grown_ellipse(xs[a], ys[a], objects.ell[s, e], 0.0):
                return True
    return False


@kernel
def _joined(objects, first, slots, xs, ys, k, gap, hits):
    """The objects (slots ``first ..``) a cluster ``xs, ys`` (k) joins, into ``hits``; how many.

    Those it touches; if none, the first free slot, or with every slot in use the object
    nearest its first point (no data is dropped)."""
    nh = 0
    free = -1
    for q in range(slots):
        if objects.parts[first + q] == 0:
            free = q if free < 0 else free
        elif _touches(objects, first + q, xs, ys, k, gap):
            hits[nh] = q
            nh += 1
    if nh > 0:
        return nh
    if free >= 0:
        hits[0] = free
        return 1
    best = math.inf
    for q in range(slots):
        d = math.hypot(objects.ell[first + q, 0, H] - xs[0], objects.ell[first + q, 0, K] - ys[0])
        if d < best:
            best, hits[0] = d, q
    return 1


@kernel
def _new_points(stores, s, xs, ys, k):
    """With every point kept ("many"): drop the points within ``DEDUP`` of a stored one; how many stay."""
    kept = 0
    for a in range(k):
        new = True
        for i in range(stores.n[s]):
            if math.hypot(stores.x[s, i] - xs[a], stores.y[s, i] - ys[a]) < DEDUP:
                new = False
                break
        if new:
            xs[kept], ys[kept] = xs[a], ys[a]
            kept += 1
    return kept


@kernel
def _outside(objects, s, xs, ys, k):
    """Whether object slot s is new or one of the points ``xs, ys`` (k) lies outside its ellipses."""
    if objects.parts[s] == 0:
        return True
    for a in range(k):
        within = False
        for e in range(objects.parts[s]):
            if in_grown_ellipse(xs[a], ys[a], objects.ell[s, e], 0.0):
                within = True
                break
        if not within:
            return True
    return False


@kernel
def _merge(objects, s, o, keep_all):
    """Object slot o joins slot s (a cluster bridged them); returns the stores (they may grow)."""
    st = objects.stores
    mx = st.x[o, : st.n[o]].copy()
    my = st.y[o, : st.n[o]].copy()
    st, _ = store_add(st, s, mx, my, len(mx), False, keep_all, 1)
    st.n[o] = 0
    st.gathered[o] = 0
    objects.parts[o] = 0
    return st


@kernel
def _enclose_object(objects, s, seg):
    """The ellipses of object slot s again: one heuristic ellipse, or with ``many`` the split."""
    st = objects.stores
    if seg.many:  # "many": every point is kept, to split the object where it is not convex
        objects.parts[s] = split_ellipses(
            st.x[s], st.y[s], st.n[s], seg.eps, seg.clearance, objects.ell[s], seg.thickness
        )
    else:
        object_ellipse(st.x[s], st.y[s], st.n[s], seg.eps, objects.ell[s, 0], seg.thickness)
        objects.parts[s] = 1


@kernel
def add_to_objects(objects, g, pool, m, count, seg):
    """Add one sample's obstacle clusters (``count`` clusters of the pool's ``m`` points, the
    leader's skipped) to store group g's objects; returns the objects (their stores may grow).

    A cluster joins the objects its points touch (their ellipses grown by ``gap``), which are
    then one, or starts a new object; an object's ellipses are computed again only when a new
    point falls outside them (module notes).
    """
    first = g * objects.slots
    xs = np.empty(m)
    ys = np.empty(m)
    hits = np.empty(objects.slots, dtype=np.int64)
    for cl in range(count):
        k = _cluster_points(pool, m, cl, xs, ys)
        if k == 0:
            continue
        nh = _joined(objects, first, objects.slots, xs, ys, k, max(seg.gap, 2.0 * seg.clearance), hits)
        s = first + hits[0]
        st = objects.stores
        if seg.many:
            k = _new_points(st, s, xs, ys, k)
            if k == 0:
                continue
        outside = _outside(objects, s, xs, ys, k)
        st, _ = store_add(st, s, xs, ys, k, False, seg.many, 1)
        objects = Objects(st, objects.ell, objects.parts, objects.struck, objects.slots, objects.hull)
        for h in range(1, nh):  # the cluster bridges several objects: they are one
            st = _merge(objects, s, first + hits[h], seg.many)
            objects = Objects(st, objects.ell, objects.parts, objects.struck, objects.slots, objects.hull)
            outside = True
        if outside:  # else its ellipses still enclose every point: they stand (module notes)
            _enclose_object(objects, s, seg)
    return objects


@kernel
def _score(pool, m):
    """Count, per robot, its points the segmentation put in the wrong class (``pool.wrong``),
    and take its obstacle readings out of its readings of the leader (``pool.seen``)."""
    for a in range(m):
        truth, theirs = pool.truth[a], pool.theirs[a]
        if (truth == 0) != theirs and truth >= 0:
            pool.wrong[pool.owner[a]] += 1
        if not theirs:
            pool.seen[pool.owner[a]] -= 1  # a reading of an obstacle


@kernel
def segment(pool, m, g, centre, seg, objects):
    """The "segment" phase for store group g: its ``m`` pooled points into the leader's and objects.

    The clusters with a point within ``gate`` of the predicted ``centre`` (2,) are the
    leader's; the others join group g's obstacle objects. The leader's points are moved to
    the front of the pool; returns ``(objects, their count)``. With no object slots (an empty
    world) every point is the leader's, the paper's assumption, and nothing is done.
    """
    if objects.slots == 0 or m == 0:
        return objects, m
    count = gap_clusters(pool.x, pool.y, m, seg.gap, pool.cluster, pool.parent)
    mark_leader(pool.x, pool.y, m, pool.cluster, centre, seg.gate, pool.theirs)
    _score(pool, m)
    objects = add_to_objects(objects, g, pool, m, count, seg)
    kept = 0  # the leader's points, for its estimate
    for a in range(m):
        if pool.theirs[a]:
            pool.x[kept], pool.y[kept] = pool.x[a], pool.y[a]
            kept += 1
    return objects, kept


def object_ellipses(
    points, ellipses: str, clearance: float, eps: float = EPS, thickness: float = MIN_THICKNESS
) -> np.ndarray:
    """The ellipses the segmentation puts on an object with ``points`` (n, 2) [m], (parts, 5):
    one heuristic ellipse (:func:`object_ellipse`) or, with ``"many"``, the split of
    :func:`split_ellipses` at ``clearance`` [m] (R_R plus the cycle's margin), each at least
    ``thickness`` [m] across."""
    check.choice("ellipses", ellipses, OBJECT_ELLIPSES)
    p = check.points_array("points", points, min_points=1)
    x, y = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])
    clearance = check.non_negative("clearance", clearance)
    thickness = check.in_range("thickness", thickness, 0.0, MAX_EXTENT)
    if ellipses == "one":
        out = np.empty((1, 5))
        object_ellipse(x, y, len(p), float(eps), out[0], float(thickness))
        return out
    out = np.full((MAX_PARTS, 5), np.nan)
    n = split_ellipses(x, y, len(p), float(eps), clearance, out, float(thickness))
    return out[:n].copy()
