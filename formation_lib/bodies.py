"""The bodies in the plane: round followers, the leader's box, obstacles, and where they overlap.

The paper leaves collisions aside ("Collision with objects was not addressed in this work",
section VI), and its kinematics let bodies pass through each other. The loop does the same
(it moves no body out of the way) but checks every sample whether a follower's disc (radius
R_R) overlaps another follower's or the leader's box, and logs it, so that a run which puts
two robots on one node, or drives one through the leader, says so.

Beyond the paper, a world may hold static obstacles (:mod:`formation_lib.world`): circles and
convex polygons. :func:`obstacle_distance` gives a point's signed distance to the nearest of
them (negative inside), the ground truth behind the logged ``clearance`` and the collision
flag ``WITH_OBSTACLE``; the robots themselves know obstacles only from their range data.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .jit import kernel
from .kinematics import local_point

#: Bit flags of a follower's overlaps in a sample (the logged ``collision`` field).
WITH_ROBOT, WITH_LEADER, WITH_OBSTACLE = 1, 2, 4


class Box(NamedTuple):
    """The leader's body, a box about its centre in its own frame (a square in the paper)."""

    half_x: float  # [m] half its length, along its heading
    half_y: float  # [m] half its width, across it


class Obstacles(NamedTuple):
    """A world's obstacles as the kernels take them (:func:`formation_lib.world.pack`'s order);
    an empty world is zero rows of each."""

    circles: np.ndarray  # (C, 3) centre x, y and radius [m]
    poly: np.ndarray  # (P, V, 2) convex polygons, counter-clockwise, padded to V vertices [m]
    poly_n: np.ndarray  # (P,) their vertex counts
    bounds: np.ndarray  # (C + P, 3) bounding circle (x, y, r) of each, circles first [m]


@kernel
def circle_distance(x, y, cx, cy, r):
    """Signed distance [m] from ``(x, y)`` to the circle of centre ``(cx, cy)`` and radius ``r``
    (negative inside)."""
    return math.hypot(x - cx, y - cy) - r


@kernel
def polygon_distance(x, y, poly, n):
    """Signed distance [m] from ``(x, y)`` to the convex polygon of the first ``n`` rows of
    ``poly`` (counter-clockwise vertices): negative inside, the depth to the nearest side.

    Outside, the distance to the nearest side (a segment); inside, minus the smallest of the
    distances to the sides' lines, which for a convex polygon is the distance to its boundary.
    """
    inside = True
    depth = math.inf
    best = math.inf
    for e in range(n):
        ax, ay = poly[e, 0], poly[e, 1]
        bx, by = poly[(e + 1) % n, 0], poly[(e + 1) % n, 1]
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        # the outward normal of a counter-clockwise side is (ey, -ex) / |e|
        side = ((x - ax) * ey - (y - ay) * ex) / math.sqrt(length2)
        if side > 0.0:
            inside = False
        depth = min(depth, -side)
        u = ((x - ax) * ex + (y - ay) * ey) / length2
        u = min(max(u, 0.0), 1.0)
        best = min(best, math.hypot(x - (ax + u * ex), y - (ay + u * ey)))
    return -depth if inside else best


@kernel
def polygon_distances(points, poly, n, out):
    """:func:`polygon_distance` of every row of ``points`` (k, 2) into ``out`` (k,)."""
    for i in range(points.shape[0]):
        out[i] = polygon_distance(points[i, 0], points[i, 1], poly, n)


@kernel
def obstacle_distance(x, y, circles, poly, poly_n):
    """Signed distance [m] from ``(x, y)`` to the nearest obstacle, and its id (circles first,
    then polygons, as :func:`formation_lib.world.pack` orders them); ``(inf, -1)`` if none."""
    best = math.inf
    which = -1
    for q in range(circles.shape[0]):
        d = circle_distance(x, y, circles[q, 0], circles[q, 1], circles[q, 2])
        if d < best:
            best, which = d, q
    for q in range(poly.shape[0]):
        d = polygon_distance(x, y, poly[q], poly_n[q])
        if d < best:
            best, which = d, circles.shape[0] + q
    return best, which


@kernel
def discs_overlap(xa, ya, xb, yb, radius):
    """Whether two discs of ``radius`` [m] centred at ``(xa, ya)`` and ``(xb, yb)`` overlap."""
    return math.hypot(xb - xa, yb - ya) < 2.0 * radius


@kernel
def box_distance(px, py, half_x, half_y):
    """Signed distance [m] from ``(px, py)``, in the box's own frame, to the boundary of the box
    ``[-half_x, half_x] x [-half_y, half_y]``: positive outside, negative inside."""
    dx, dy = abs(px) - half_x, abs(py) - half_y
    if dx <= 0.0 and dy <= 0.0:
        return max(dx, dy)
    return math.hypot(max(dx, 0.0), max(dy, 0.0))


@kernel
def disc_box_overlap(x, y, radius, lx, ly, lth, half_x, half_y):
    """Whether a disc of ``radius`` at ``(x, y)`` overlaps the box ``[-half_x, half_x] x [-half_y,
    half_y]`` of the frame ``(lx, ly, lth)`` (the leader's body): its centre is nearer than
    ``radius`` to the box."""
    px, py = local_point(x, y, lx, ly, lth)
    return math.hypot(max(abs(px) - half_x, 0.0), max(abs(py) - half_y, 0.0)) < radius


@kernel
def overlaps(poses, radius, leader, box, obstacles, out, clearance):
    """Each follower's overlaps (``WITH_ROBOT | WITH_LEADER | WITH_OBSTACLE`` flags) at poses
    (N, 3) into ``out`` (N,), and the gap [m] between its disc and the nearest obstacle into
    ``clearance`` (N,) (negative when they overlap, inf without obstacles); ``leader`` is the
    leader's pose (3,) and ``box`` its body."""
    n = poses.shape[0]
    some = obstacles.bounds.shape[0] > 0
    for i in range(n):
        flags = 0
        gap = np.inf
        if some:
            gap, _ = obstacle_distance(
                poses[i, 0], poses[i, 1], obstacles.circles, obstacles.poly, obstacles.poly_n
            )
        clearance[i] = gap - radius
        if gap < radius:
            flags |= WITH_OBSTACLE
        for j in range(n):
            if j != i and discs_overlap(poses[i, 0], poses[i, 1], poses[j, 0], poses[j, 1], radius):
                flags |= WITH_ROBOT
        if disc_box_overlap(
            poses[i, 0], poses[i, 1], radius, leader[0], leader[1], leader[2], box.half_x, box.half_y
        ):
            flags |= WITH_LEADER
        out[i] = flags
