"""Obstacle avoidance by elliptic limit cycles and the hierarchical action selection (section III).

The paper's control architecture (its Fig. 2) places the attraction-to-dynamical-target
controller of section III beside an obstacle-avoidance controller, and a hierarchical action
selection switches between them "according to environment perception"; it develops only the
first and names the second, its ref. [25], as future work. This module is that second
controller, after

* L. Adouane, A. Benzerrouk, P. Martinet, "Mobile robot navigation in cluttered environment
  using reactive elliptic trajectories", 18th IFAC World Congress, Milano, 2011 (the paper's
  ref. [25], hal-01714859): the elliptic limit cycle;
* L. Adouane, "Orbital obstacle avoidance algorithm for reliable and on-line mobile robot
  navigation", 9th Conference on Autonomous Robot Systems and Competitions, Portugal, 2009
  (the paper's ref. [24]): the circular cycle it generalises, the choice of the direction
  from the robot's side of the line to its target, and the rules against oscillation.

**The cycle.** An obstacle is known by the ellipse (h, k, a, b, angle) enclosing its range
data (:mod:`formation_lib.segmentation`). In that ellipse's frame, the limit cycle

    x' = m (A/B) y + mu x (1 - x^2/A^2 - y^2/B^2),    y' = -m (B/A) x + mu y (1 - x^2/A^2 - y^2/B^2)

(:func:`cycle_field`) has the ellipse of semi-axes A, B as its attracting orbit. (A, B) is
the least-area ellipse of the obstacle ellipse's centre and axes that holds every point
within the clearance c = R_R + margin of that ellipse (:func:`enclosing_axes`, derived
there), so a robot centre on the cycle keeps its disc ``margin`` off the obstacle's ellipse
in every direction, whatever the ellipse's aspect ratio: adding c to both semi-axes,
``(a + c, b + c)``, does so only for a circle, and about a flat ellipse or a face seen as a
segment it cuts inside the offset curve near the ends of the major axis. An obstacle seen as
points on a line is an ellipse at least ``AvoidanceParams.thickness`` across
(:data:`formation_lib.parameters.MIN_THICKNESS`: what the robots assume of its unseen
side). m = +1 turns clockwise, m = -1 counter-clockwise, and mu > 0 sets how fast the
flow joins the orbit. With V = x^2/A^2 + y^2/B^2 the flow gives V' = 2 mu V (1 - V): the
ellipse V = 1 is the orbit, reached from inside and outside. The rotation is scaled by A/B
and B/A so that it runs along the ellipse: written as ``m y`` and ``-m x`` alone, as the
circular cycle of ref. [24] is, it adds ``2 m x y (1/A^2 - 1/B^2)`` to V', and the orbit
is then another oval that cuts inside the ellipse wherever x y has the wrong sign (tested
by integrating both). For A = B the two forms are the same circular cycle. The *circular*
cycle of ref. [24], the comparison of ref. [25], is the same with A = B = a + c (the circle
about the ellipse's centre through its far ends, exact: no point within c of the ellipse
lies farther from its centre).

**What the margin guarantees, and what not.** The margin holds against the obstacle's
*ellipse*, for a robot *on* its cycle. The ellipse encloses what the beams have seen; the
body behind a seen face is assumed at most ``thickness / 2`` deep until its sides are seen,
and the ellipse and the cycle grow as they are. A robot that finds itself inside a cycle
(the ellipse grew over it, or it entered late) is pushed out by the flow, across whatever
the ellipse covers: when two objects join, their ellipse's centre may lie beyond the robot
from one of them, and the flow outwards from that centre runs into it.

**The brake and the free heading** (:func:`braked_speed`, :func:`steer`), the last phases
before a robot moves: whatever the controller, a robot drives no farther than it can before
its disc grown by ``BRAKE_MARGIN`` (half the cycles' margin) would touch a point it knows
ahead: a reading of the sample (the leader's too), one of its own readings it remembers while
within ``NEAR_REACH`` of it (:func:`remember`), or a stored point or hull face of its obstacle
objects; it slows over ``BRAKE_TIME`` before. The memory is what keeps a robot off a body its
beams turned away from: an object's store keeps its hull, and a body in the pocket between two
obstacles joined into one object lies inside that hull, out of the store. Off its cycle (under
attraction, or deeper inside the cycle than the hysteresis), when the heading its controller
asks has less than ``FREE_TRAVEL`` of such room, it takes the nearest heading that has (steps
of ``HEADING_STEP`` either way), so that it slides along what it knows instead of stopping; on
its cycle the flow keeps the margin and is left alone. Neither needs a model of the body, only
the points the beams gave, so they hold where the ellipse is wrong: inside a cycle that grew
over the robot, where the flow alone led robots into centimetre overlaps in the hard worlds.
What they cannot stop is a body no beam has met yet (a corner between two beams 30 degrees
apart, ahead). Their costs, measured by the obstacle study: robots that avoided drive
decimetres more, and more robots never settle at their node in the hard worlds
(``data/study_obstacles.md``, ``data/study_hard_worlds.md``).

The heading set-point is the flow's direction, ``theta_d = atan2(y', x')`` back in the
world frame, tracked with the paper's law of eq. (17): ``omega = theta_d' + K_p theta_tilde``
(:func:`formation_lib.controller.turn_rate`), at the speed of eq. (16).

**Speed.** Under avoidance a robot drives at the speed eq. (16) gives, with two choices:

* *The target's pace inside the cycle* (:func:`paced_speed`). When the robot's secondary
  target lies inside the cycle it avoids (the node passes over the obstacle), the robot
  drives no faster than the target itself, so it keeps alongside while the node crosses and
  leaves the cycle where the node comes out, instead of lapping the obstacle at top speed
  until the node has left. On the obstacle study's worlds this shortens the extra path of a
  robot that avoided many times over and brings more robots back to their nodes by the end
  (the study's table, ``data/study_obstacles.md``, gives the paths with the rule).
* *The turn comes first* (:func:`turning_speed`): a robot on two wheels drives no faster than
  its wheels allow while they turn at the rate the cycle asks; otherwise a robot at top speed
  could turn at only a fraction of a radian per second and would cut the cycle. The unicycle
  has no such bound.

**Action selection** (:func:`avoided_cycle`), per robot and sample. Choices, each after ref. [24]'s
rules:

* *Entry.* An obstacle is dangerous when the robot is inside its ellipse of influence (the
  cycle grown by ``influence``) and the segment from the robot to its secondary target cuts
  the cycle shrunk by ``hysteresis``; the robot then avoids the nearest dangerous obstacle
  (by distance to its centre). Obstacles farther away are left for later: they may still
  move out of the way of a moving target.
* *Direction.* m = +1 (clockwise) when the robot lies to the left of the line through the
  obstacle's centre parallel to the robot-to-target line, else m = -1: it passes on its own
  side, the shorter way round.
* *Exit.* On the cycle, the robot returns to attraction as soon as the way to its target no
  longer dips into the cycle: the segment's nearest point to the centre is the robot itself
  (in the frame where the cycle is a circle), the target lies outwards. Entering needs the way
  to cut ``hysteresis`` deep, so after the exit a target that drifts a little does not bring
  the robot back: no chatter at the boundary. A robot deeper than ``hysteresis`` inside its
  cycle stays in avoidance, which pushes it out; a target inside an obstacle's cycle keeps
  the robot on the cycle until the target leaves it.
* *Against oscillation.* While it avoids one obstacle, the robot keeps its direction m. When
  another obstacle becomes the nearest dangerous one (two cycles that touch, ref. [24]'s
  conflicting obstacles), it takes the direction of the new cycle whose flow lies nearer its
  own heading (:func:`continued_direction`), so it goes on its way between the two instead of
  turning back; it chooses m by the geometric rule again only after it returned to attraction.

The kernels are what the closed loop runs.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .geometry import ANGLE, A, B, H, K
from .jit import kernel
from .kinematics import rotate_into, wrap

#: The kinds of limit cycle (:class:`~formation_lib.parameters.AvoidanceParams`); the
#: position is the code inside the compiled loop.
CYCLES = ("elliptic", "circular")
#: The controller a robot applies, logged per sample (``controller``).
CONTROLLERS = ("attraction", "avoidance")
ATTRACTION, AVOIDANCE = range(2)


class Avoider(NamedTuple):
    """The obstacle-avoidance controller, as the loop takes it (built once from the scenario)."""

    circular: bool  # the circular cycle of ref. [24] instead of the elliptic one
    clearance: float  # [m] R_R + margin: the cycle holds every point this close to the obstacle's ellipse
    influence: float  # [m] the ellipse of influence exceeds the cycle by this
    hysteresis: float  # [m] and by this more to leave avoidance
    mu: float  # [-] the cycle's pull to its orbit
    gate: float  # [m] readings this close to the leader's estimate are the leader's (as segmented)


#: Newton steps of :func:`enclosing_axes`: from its upper bracket the iteration falls
#: monotonically to the root of a convex cubic and reaches rounding in well under this.
_NEWTON_STEPS = 64


@kernel
def _area_root(s, q, lo, hi):
    """The root in ``[lo, hi]`` of ``g(p) = 2 p^3 + s p^2 - s p - 2 q`` (:func:`enclosing_axes`):
    Newton's method from ``hi``, where ``g >= 0``; ``g`` is convex for ``p > 0``, so the
    iterates decrease monotonically to the root (kept within the bracket against rounding)."""
    p = hi
    for _ in range(_NEWTON_STEPS):
        g = 2.0 * p**3 + s * p * p - s * p - 2.0 * q
        slope = 6.0 * p * p + 2.0 * s * p - s
        if g <= 0.0 or slope <= 0.0:
            break
        step = g / slope
        p = max(p - step, lo)
        if step <= 1e-15 * p:
            break
    return p


@kernel
def enclosing_axes(a, b, c):
    """The semi-axes (A, B) [m] of the least-area ellipse, with the centre and axis directions
    of the ellipse (a, b) (a >= b >= 0), that holds every point within ``c`` >= 0 of it: the
    ellipse's Minkowski sum with a disc of radius ``c``. A robot centre on it keeps ``c`` from
    the ellipse in every direction, whatever its aspect ratio.

    Derivation. A convex set lies inside the ellipse of shape matrix Q (``x' Q^-1 x <= 1``) iff
    its support function does not exceed ``sqrt(l' Q l)`` in every direction ``l``. The
    support of the sum is that of the ellipse, ``sqrt(l' Q1 l)`` with ``Q1 = diag(a^2, b^2)``,
    plus ``c``; for every ``p > 0``, ``(1 + 1/p) x^2 + (1 + p) y^2 >= (x + y)^2`` (it is
    ``(x / sqrt p - sqrt p y)^2 >= 0``), so ``Q(p) = (1 + 1/p) Q1 + (1 + p) c^2 I`` encloses the
    sum, touching it in the directions where the ellipse's support is ``p c``. In the
    coordinates ``(A^2, B^2)`` the coaxial ellipses that enclose the sum are an intersection of
    half-planes, one per direction, whose boundary is ``Q(p)`` for ``p`` in ``[b/c, a/c]``;
    the least area ``A B`` lies on it. With ``F(p) = det Q(p) = (1 + p)^2 (a^2 + c^2 p)
    (b^2 + c^2 p) / p^2``, ``d log F / dp = 0`` is the cubic

        ``g(p) = 2 p^3 + s p^2 - s p - 2 q = 0``,  ``s = (a^2 + b^2)/c^2``,  ``q = a^2 b^2/c^4``,

    with one sign change in its coefficients, hence one positive root; ``g(b/c) =
    (b/c)(1 + b/c)(b^2 - a^2)/c^2 <= 0 <= g(a/c)``, so it lies in ``[b/c, a/c]`` and Newton's
    method from ``a/c`` finds it (:func:`_area_root`). Then ``A^2 = (1 + 1/p) a^2 + (1 + p) c^2``
    and ``B^2 = (1 + 1/p) b^2 + (1 + p) c^2``. A circle (a = b) gives ``p = a/c`` and
    ``A = B = a + c``; a segment (b = 0) gives ``B = c sqrt(1 + p) > c``: it is ellipse enough.
    Adding ``c`` to both semi-axes instead encloses the sum only for a circle: about a flat
    ellipse it cuts inside the offset curve near the ends of the major axis.
    """
    if c <= 0.0:
        return a, b
    if a <= 0.0:
        return c, c
    rho_a, rho_b = a / c, b / c
    p = _area_root(rho_a * rho_a + rho_b * rho_b, (rho_a * rho_b) ** 2, rho_b, rho_a)
    grow = (1.0 + p) * c * c
    return math.sqrt((1.0 + 1.0 / p) * a * a + grow), math.sqrt((1.0 + 1.0 / p) * b * b + grow)


@kernel
def cycle_axes(a, b, clearance, circular):
    """The semi-axes (A, B) [m] of the limit cycle about an obstacle ellipse of semi-axes
    a >= b: the least-area ellipse holding every point within ``clearance`` of it
    (:func:`enclosing_axes`); for the circular cycle the circle about the same centre through
    the far ends, radius ``a + clearance``, which is exact: no point within ``clearance`` of the
    ellipse lies farther than ``a + clearance`` from its centre, and the ends of the major axis
    grown by ``clearance`` lie that far."""
    if circular:
        return a + clearance, a + clearance
    return enclosing_axes(a, b, clearance)


@kernel
def cycle_of(ell, avoider):
    """The limit cycle about the obstacle ellipse row ``ell``: the row (h, k, A, B, angle)."""
    a_, b_ = cycle_axes(ell[A], ell[B], avoider.clearance, avoider.circular)
    return (ell[H], ell[K], a_, b_, ell[ANGLE])


@kernel
def cycle_field(x, y, A, B, m, mu):
    """The elliptic limit cycle at ``(x, y)`` in the cycle's own frame: ``(x', y')`` (module notes)."""
    r = 1.0 - (x * x) / (A * A) - (y * y) / (B * B)
    return m * (A / B) * y + mu * x * r, -m * (B / A) * x + mu * y * r


@kernel
def cycle_heading(px, py, cycle, m, mu):
    """The world heading [rad] the cycle row ``cycle`` (h, k, A, B, angle) gives at ``(px, py)``."""
    c, s = math.cos(cycle[ANGLE]), math.sin(cycle[ANGLE])
    x, y = rotate_into(px - cycle[H], py - cycle[K], c, s)
    fx, fy = cycle_field(x, y, cycle[A], cycle[B], m, mu)
    return math.atan2(s * fx + c * fy, c * fx - s * fy)


@kernel
def _nearest(x0, y0, x1, y1, frame):
    """:func:`segment_nearest` in the frame ``(h, k, cos, sin, A, B)`` of a cycle."""
    h, k, c, s, a_, b_ = frame
    ax, ay = rotate_into(x0 - h, y0 - k, c, s)
    ax, ay = ax / a_, ay / b_
    bx, by = rotate_into(x1 - h, y1 - k, c, s)
    bx, by = bx / a_, by / b_
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    u = 0.0 if length2 == 0.0 else min(max(-(ax * ex + ay * ey) / length2, 0.0), 1.0)
    qx, qy = ax + u * ex, ay + u * ey
    return qx * qx + qy * qy, u


@kernel
def segment_nearest(x0, y0, x1, y1, cycle):
    """The segment from ``(x0, y0)`` to ``(x1, y1)`` in the frame where the cycle row ``cycle``
    (h, k, A, B, angle) is the unit circle: the squared distance of its nearest point to the
    centre and where that point lies, ``u`` in [0, 1] from the first end."""
    frame = (cycle[H], cycle[K], math.cos(cycle[ANGLE]), math.sin(cycle[ANGLE]), cycle[A], cycle[B])
    return _nearest(x0, y0, x1, y1, frame)


@kernel
def direction(rx, ry, tx, ty, h, k):
    """m of the cycle: +1 (clockwise) if the robot at ``(rx, ry)`` lies left of the line through
    the obstacle's centre ``(h, k)`` along the robot-to-target direction, else -1."""
    ux, uy = tx - rx, ty - ry
    return 1.0 if ux * (ry - k) - uy * (rx - h) > 0.0 else -1.0


@kernel
def paced_speed(v, v_s, tx, ty, cycle):
    """The speed [m/s] at most ``v`` of a robot on the cycle row ``cycle``: no faster than its
    target's speed ``v_s`` while the target ``(tx, ty)`` lies inside the cycle."""
    inside, _ = segment_nearest(tx, ty, tx, ty, cycle)
    return min(v, v_s) if inside < 1.0 else v


@kernel
def turning_speed(v, omega, wheel_base, wheel_speed_max):
    """The speed [m/s] at most ``v`` at which both wheels can turn at ``omega`` [rad/s]:
    ``wheel_speed_max - |omega| wheel_base / 2``, not below 0."""
    return min(v, max(wheel_speed_max - 0.5 * abs(omega) * wheel_base, 0.0))


@kernel
def continued_direction(px, py, theta, cycle, mu):
    """m for a cycle the robot switches to while avoiding: the direction whose heading at
    ``(px, py)`` lies nearer the robot's heading ``theta`` [rad]."""
    cw = cycle_heading(px, py, cycle, 1.0, mu)
    ccw = cycle_heading(px, py, cycle, -1.0, mu)
    return 1.0 if abs(wrap(cw - theta)) <= abs(wrap(ccw - theta)) else -1.0


@kernel
def _danger(robot, target, frame, avoider, avoiding):
    """Whether the cycle in ``frame`` (h, k, cos, sin, A, B) is dangerous for a robot at
    ``robot`` with its target at ``target`` (the entry and exit rules of the module notes),
    and the robot's squared distance from its centre in the cycle's measure."""
    rx, ry = robot
    tx, ty = target
    h, k, c, s, a_, b_ = frame
    r2, _ = _nearest(rx, ry, rx, ry, frame)  # the robot in the cycle's measure
    reach = (min(a_, b_) + avoider.influence) / min(a_, b_)  # the grown ellipse lies within the cycle
    if r2 > reach * reach:  # scaled by this: beyond it, outside for sure (no more work)
        return False, r2
    near, _ = _nearest(rx, ry, rx, ry, (h, k, c, s, a_ + avoider.influence, b_ + avoider.influence))
    if near > 1.0:
        return False, r2  # outside the ellipse of influence
    inner = (h, k, c, s, max(a_ - avoider.hysteresis, 1e-9), max(b_ - avoider.hysteresis, 1e-9))
    deep, _ = _nearest(rx, ry, rx, ry, inner)
    if avoiding:
        d2, u = _nearest(rx, ry, tx, ty, frame)
        return deep < 1.0 or (u > 0.0 and d2 < 1.0), r2
    d2, _ = _nearest(rx, ry, tx, ty, inner)  # deep inside the cycle, or the way cuts it deep
    return deep < 1.0 or d2 < 1.0, r2


@kernel
def avoided_cycle(robot, target, ell, parts, first, last, avoider, avoiding):
    """The obstacle ellipse a robot must avoid now, as ``(slot, part)``, or ``(-1, -1)``.

    ``ell`` (slots, parts, 5) and ``parts`` (slots,) are the objects' ellipses
    (:mod:`formation_lib.segmentation`); the robot's objects are the slots ``first`` to
    ``last - 1``. The robot is at ``robot`` (x, y), its target at ``target``, and ``avoiding``
    says whether it avoided an obstacle in the last sample: the entry and exit rules of the
    module notes. The nearest dangerous ellipse, in the cycles' measure, is returned.
    """
    best = math.inf
    bs, bp = -1, -1
    for st in range(first, last):
        for e in range(parts[st]):
            cyc = cycle_of(ell[st, e], avoider)
            frame = (cyc[H], cyc[K], math.cos(cyc[ANGLE]), math.sin(cyc[ANGLE]), cyc[A], cyc[B])
            danger, r2 = _danger(robot, target, frame, avoider, avoiding)
            if danger and r2 < best:  # nearest in the cycle's own measure: the one it is deepest in
                best, bs, bp = r2, st, e
    return bs, bp


#: choice: the brake and the free heading keep a robot's body this far [m] off every point it
#: knows: half the cycles' margin, so that a robot near its cycle (its margin from the ellipse,
#: its heading lagging the flow) is left to the cycle. With the cycles' whole margin the robots
#: of the obstacle study that avoided drove 311 mm more than in the free run (median; 136 mm
#: with half, 31 mm without the brake), for a deepest overlap in the hard worlds of 0.97 mm
#: against 7.3 mm with half (one world of 1000), before the robots remembered their readings
#: (``NEAR_POINTS``); with them, none at half. The brake slows a robot over this time [s] (0.4
#: m/s at 4 cm of free travel), ten samples of 0.01 s; on the first 200 hard worlds 0.05 s left
#: 2.5 % of the worlds with an overlap, 0.1 s 0.5 %.
BRAKE_MARGIN = 0.015
BRAKE_TIME = 0.1
#: choice: what a robot remembers of its own readings for the brake and the free heading
#: (:func:`remember`): at most this many points, the ones within ``NEAR_REACH`` [m] of its
#: centre, a point within ``NEAR_DEDUP`` [m] of one remembered adding nothing. An object's
#: store keeps its hull: a body inside the hull of a joined object, in the pocket where a
#: robot squeezes between two obstacles, is there no more once the beams turn off it (six
#: beams 30 degrees apart miss a 5 cm corner at the robot's side), and the hard worlds'
#: deepest overlap (7.3 mm) came from one. 0.2 m: the brake's disc and a free heading's
#: travel, R_R + ``BRAKE_MARGIN`` + ``FREE_TRAVEL`` = 0.14 m, with room; 64 points: that reach
#: swept every 3 mm on both sides of a robot turning in place (the kernels loop over them, a
#: few microseconds a sample).
NEAR_POINTS = 64
NEAR_REACH = 0.2
NEAR_DEDUP = 0.003
#: choice: a heading is free when the robot knows this much free travel [m] along it, about R_R
#: (:func:`free_heading`; 0.04 or 0.1 m left 2.5 % of the first 200 hard worlds with an
#: overlap, 0.06 m 0.5 %); the headings tried turn from the asked one in steps of this [rad]
#: (10 degrees) up to half a turn either way.
FREE_TRAVEL = 0.06
HEADING_STEP = math.pi / 18


@kernel
def free_travel(pose, px, py, radius):
    """How far [m] a disc of ``radius`` at ``pose`` (x, y, theta) can drive straight ahead
    before it touches the point ``(px, py)``: inf if it never does; for a point it touches
    already, 0 if driving on brings it nearer, else inf (it may drive away)."""
    x, y, th = pose
    ux, uy = math.cos(th), math.sin(th)
    dx, dy = px - x, py - y
    along, across = dx * ux + dy * uy, dx * uy - dy * ux
    if along <= 0.0 or abs(across) >= radius:
        return math.inf
    return max(along - math.sqrt(radius * radius - across * across), 0.0)


@kernel
def edge_travel(pose, ax, ay, bx, by, radius):
    """How far [m] a disc of ``radius`` at ``pose`` can drive straight ahead before it touches
    the edge from ``(ax, ay)`` to ``(bx, by)`` of a counter-clockwise hull from outside, at a
    point between its ends (the ends are points of :func:`free_travel`): inf if it never does,
    from the hull's side of the edge's line, or along it; 0 if it touches it already and
    driving on brings it nearer."""
    x, y, th = pose
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    if length2 == 0.0:
        return math.inf
    length = math.sqrt(length2)
    nx, ny = ey / length, -ex / length  # the outward normal of a counter-clockwise edge
    ux, uy = math.cos(th), math.sin(th)
    off, closing = (x - ax) * nx + (y - ay) * ny, ux * nx + uy * ny
    if off <= 0.0 or closing >= 0.0:
        return math.inf
    travel = max((off - radius) / -closing, 0.0)
    along = ((x + travel * ux - ax) * ex + (y + travel * uy - ay) * ey) / length2
    return travel if 0.0 <= along <= 1.0 else math.inf


@kernel
def known_travel(pose, hits, objects, g, radius):
    """How far [m] a robot at ``pose`` can drive along its heading before a disc of ``radius``
    about it touches what it knows: its readings of the sample and the ones it remembers,
    ``hits = (ranges, points, near, n_near)`` (every body a beam met, the leader included;
    :func:`remember`), the points of its store group ``g``'s obstacle objects, and, where
    a store keeps its object's hull (``objects.hull``), the hull's edges from outside: a face
    seen at its two ends is a face, not two points. The loop passes R_R + ``BRAKE_MARGIN``."""
    ranges, points, near, n_near = hits
    travel = math.inf
    for j in range(ranges.shape[0]):
        if not math.isnan(ranges[j]):
            travel = min(travel, free_travel(pose, points[j, 0], points[j, 1], radius))
    for j in range(n_near):
        travel = min(travel, free_travel(pose, near[j, 0], near[j, 1], radius))
    stores = objects.stores
    for st in range(g * objects.slots, (g + 1) * objects.slots):
        n = stores.n[st]
        for a in range(n):
            travel = min(travel, free_travel(pose, stores.x[st, a], stores.y[st, a], radius))
            if objects.hull and n > 1:
                b = (a + 1) % n
                ax, ay, bx, by = stores.x[st, a], stores.y[st, a], stores.x[st, b], stores.y[st, b]
                travel = min(travel, edge_travel(pose, ax, ay, bx, by, radius))
    return travel


@kernel
def braked_speed(v, pose, hits, objects, g, radius):
    """The "brake": the speed [m/s] at most ``v`` that stops a robot at ``pose`` short of what
    it knows ahead (:func:`known_travel`, same arguments), slowing over ``BRAKE_TIME`` before."""
    return min(v, known_travel(pose, hits, objects, g, radius) / BRAKE_TIME)


@kernel
def free_heading(pose, asked, hits, objects, g, radius):
    """The heading [rad] nearest ``asked`` along which a robot at ``pose`` knows at least
    ``FREE_TRAVEL`` of free travel (:func:`known_travel`), trying ``HEADING_STEP`` either way in
    turn, counter-clockwise first; ``asked`` itself if it is free or no heading is."""
    x, y, _ = pose
    if known_travel((x, y, asked), hits, objects, g, radius) >= FREE_TRAVEL:
        return asked
    steps = int(math.pi / HEADING_STEP)
    for q in range(1, steps + 1):
        for side in (1.0, -1.0):
            heading = wrap(asked + side * q * HEADING_STEP)
            if known_travel((x, y, heading), hits, objects, g, radius) >= FREE_TRAVEL:
                return heading
    return asked


@kernel
def remember(i, pose, readings, leader, gate, sel):
    """The "remember" phase: robot ``i`` at ``pose`` keeps its readings of the sample
    ``readings = (ranges, points)`` that are not the leader's (farther than ``gate`` from
    ``leader``, its estimate (x, y): the leader moves on) in ``sel.near[i]``, the oldest
    first, ``sel.near_n[i]`` of them; it forgets those farther than ``NEAR_REACH`` from it, and
    the oldest when ``NEAR_POINTS`` are kept. Obstacles do not move, so a point once seen
    stays where it was."""
    near, n = sel.near[i], 0
    for j in range(sel.near_n[i]):  # forget what is out of reach
        if math.hypot(near[j, 0] - pose[0], near[j, 1] - pose[1]) <= NEAR_REACH:
            near[n, 0], near[n, 1] = near[j, 0], near[j, 1]
            n += 1
    ranges, points = readings
    for j in range(ranges.shape[0]):
        px, py = points[j, 0], points[j, 1]
        if math.isnan(ranges[j]) or math.hypot(px - leader[0], py - leader[1]) <= gate:
            continue
        new = True
        for q in range(n):
            if math.hypot(near[q, 0] - px, near[q, 1] - py) < NEAR_DEDUP:
                new = False
                break
        if not new:
            continue
        if n == near.shape[0]:  # full: the oldest goes
            for q in range(1, n):
                near[q - 1, 0], near[q - 1, 1] = near[q, 0], near[q, 1]
            n -= 1
        near[n, 0], near[n, 1] = px, py
        n += 1
    sel.near_n[i] = n


@kernel
def on_its_cycle(i, px, py, sel, depth):
    """Whether robot ``i`` at ``(px, py)`` follows a cycle and lies no deeper than ``depth`` [m]
    inside it: where the cycle's own margin keeps it off what the cycle encloses."""
    if sel.controller[i] != AVOIDANCE:
        return False
    h, k, a_, b_, angle = sel.cycle[i]
    inner = (h, k, max(a_ - depth, 1e-9), max(b_ - depth, 1e-9), angle)
    r2, _ = segment_nearest(px, py, px, py, inner)
    return r2 >= 1.0


@kernel
def steer(i, pose, theta_tilde, hits, objects, g, guard, sel):
    """The "steer" phase for robot ``i`` at ``pose``: unless it is on its cycle (no deeper than
    ``guard[1]`` inside, :func:`on_its_cycle`), whose flow keeps the margin, its heading error
    [rad] turned to the nearest free heading when the asked one, ``theta + theta_tilde``, is
    not free (:func:`free_heading`, a disc of radius ``guard[0]``; ``hits, objects, g`` as
    there). Returns the heading error and whether the set-point's feed-forward restarts: on
    every sample steered and the first after (a heading that jumps has no rate).
    ``sel.steered`` remembers it."""
    was = sel.steered[i] == 1
    sel.steered[i] = 0
    if on_its_cycle(i, pose[0], pose[1], sel, guard[1]):
        return theta_tilde, was
    asked = wrap(pose[2] + theta_tilde)
    heading = free_heading(pose, asked, hits, objects, g, guard[0])
    if heading == asked:
        return theta_tilde, was
    sel.steered[i] = 1
    return wrap(heading - pose[2]), True


class Selection(NamedTuple):
    """What the action selection remembers of each robot from one sample to the next."""

    controller: np.ndarray  # (N,) int8, the controller each robot applied last, CONTROLLERS
    spin: np.ndarray  # (N,) m of the cycle it follows: +1 clockwise, -1 counter-clockwise
    followed: np.ndarray  # (N, 2) int64, the (slot, part) of that cycle, -1 under attraction
    cycle: np.ndarray  # (N, 5) the cycle row (h, k, A, B, angle) it follows, NaN under attraction
    steered: np.ndarray  # (N,) int8, 1 if it took a free heading instead of the asked one
    near: np.ndarray  # (N, NEAR_POINTS, 2) the readings it remembers (:func:`remember`)
    near_n: np.ndarray  # (N,) int64, how many


def new_selection(robots: int) -> Selection:
    """Every robot under attraction."""
    return Selection(
        np.zeros(robots, dtype=np.int8),
        np.zeros(robots),
        np.full((robots, 2), -1, dtype=np.int64),
        np.full((robots, 5), np.nan),
        np.zeros(robots, dtype=np.int8),
        np.full((robots, NEAR_POINTS, 2), np.nan),
        np.zeros(robots, dtype=np.int64),
    )


@kernel
def select_controller(i, pose, node, speeds, objects, g, avoider, sel):
    """The "select" phase, section III's hierarchical action selection, for robot ``i``.

    The robot at ``pose`` (x, y, theta), its secondary target at ``node`` (x, y) in the world,
    its speed and its target's ``speeds = (v, v_S)``; ``objects`` are the obstacles its store
    group ``g`` detected (:class:`formation_lib.segmentation.Objects`). Returns the controller
    applied and, under avoidance, the heading the cycle asks [rad, world] and the paced speed
    (else NaN and ``v``); ``sel`` remembers the choice (direction kept while on a cycle).
    """
    rx, ry, th = pose
    wx, wy = node
    v, v_s = speeds
    first = g * objects.slots
    s_av, e_av = avoided_cycle((rx, ry), node, objects.ell, objects.parts, first, first + objects.slots,
                               avoider, sel.controller[i] == AVOIDANCE)  # fmt: skip
    for q in range(5):
        sel.cycle[i, q] = np.nan
    if s_av < 0:
        return ATTRACTION, np.nan, v
    cyc = cycle_of(objects.ell[s_av, e_av], avoider)
    if sel.controller[i] != AVOIDANCE:  # the direction is chosen on entry and kept
        sel.spin[i] = direction(rx, ry, wx, wy, cyc[H], cyc[K])
    elif s_av != sel.followed[i, 0] or e_av != sel.followed[i, 1]:  # another obstacle, on the way
        sel.spin[i] = continued_direction(rx, ry, th, cyc, avoider.mu)
    sel.followed[i, 0], sel.followed[i, 1] = s_av, e_av
    for q in range(5):
        sel.cycle[i, q] = cyc[q]
    heading = cycle_heading(rx, ry, cyc, sel.spin[i], avoider.mu)
    return AVOIDANCE, heading, paced_speed(v, v_s, wx, wy, cyc)
