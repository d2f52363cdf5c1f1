"""The bodies in the plane: round followers and the leader's box, and where they overlap.

The paper leaves collisions aside ("Collision with objects was not addressed in this work",
section VI), and its kinematics let bodies pass through each other. The loop does the same
(it moves no body out of the way) but checks every sample whether a follower's disc (radius
R_R) overlaps another follower's or the leader's box, and logs it, so that a run which puts
two robots on one node, or drives one through the leader, says so.
"""

from __future__ import annotations

import math

from .jit import kernel
from .kinematics import local_point

#: Bit flags of a follower's overlaps in a sample (the logged ``collision`` field).
WITH_ROBOT, WITH_LEADER = 1, 2


@kernel
def discs_overlap(xa, ya, xb, yb, radius):
    """Whether two discs of ``radius`` [m] centred at ``(xa, ya)`` and ``(xb, yb)`` overlap."""
    return math.hypot(xb - xa, yb - ya) < 2.0 * radius


@kernel
def disc_box_overlap(x, y, radius, lx, ly, lth, half_x, half_y):
    """Whether a disc of ``radius`` at ``(x, y)`` overlaps the box ``[-half_x, half_x] x [-half_y,
    half_y]`` of the frame ``(lx, ly, lth)`` (the leader's body): its centre is nearer than
    ``radius`` to the box."""
    px, py = local_point(x, y, lx, ly, lth)
    return math.hypot(max(abs(px) - half_x, 0.0), max(abs(py) - half_y, 0.0)) < radius


@kernel
def overlaps(poses, radius, leader, half_x, half_y, out):
    """Each follower's overlaps (``WITH_ROBOT | WITH_LEADER`` flags) at poses (N, 3) into ``out`` (N,)."""
    n = poses.shape[0]
    for i in range(n):
        flags = 0
        for j in range(n):
            if j != i and discs_overlap(poses[i, 0], poses[i, 1], poses[j, 0], poses[j, 1], radius):
                flags |= WITH_ROBOT
        if disc_box_overlap(
            poses[i, 0], poses[i, 1], radius, leader[0], leader[1], leader[2], half_x, half_y
        ):
            flags |= WITH_LEADER
        out[i] = flags
