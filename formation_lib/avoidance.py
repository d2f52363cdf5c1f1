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

(:func:`cycle_field`) has the ellipse of semi-axes A = a + c and B = b + c as its attracting
orbit, where the clearance c = R_R + margin keeps the robot's disc off the obstacle's
ellipse; m = +1 turns clockwise, m = -1 counter-clockwise, and mu > 0 sets how fast the
flow joins the orbit. With V = x^2/A^2 + y^2/B^2 the flow gives V' = 2 mu V (1 - V): the
ellipse V = 1 is the orbit, reached from inside and outside. The rotation is scaled by A/B
and B/A so that it runs along the ellipse: written as ``m y`` and ``-m x`` alone, as the
circular cycle of ref. [24] is, it adds ``2 m x y (1/A^2 - 1/B^2)`` to V', and the orbit
is then another oval that cuts inside the ellipse wherever x y has the wrong sign (tested
by integrating both). For A = B the two forms are the same circular cycle. The *circular*
cycle of ref. [24], the comparison of ref. [25], is the same with A = B = a + c (the circle
about the ellipse's centre through its far ends).
The heading set-point is the flow's direction, ``theta_d = atan2(y', x')`` back in the
world frame, tracked with the paper's law of eq. (17): ``omega = theta_d' + K_p theta_tilde``
(:func:`formation_lib.controller.turn_rate`), at the speed of eq. (16).

**Speed.** Under avoidance a robot drives at the speed eq. (16) gives, with two choices:

* *The target's pace inside the cycle* (:func:`paced_speed`). When the robot's secondary
  target lies inside the cycle it avoids (the node passes over the obstacle), the robot
  drives no faster than the target itself, so it keeps alongside while the node crosses and
  leaves the cycle where the node comes out, instead of lapping the obstacle at top speed
  until the node has left. Measured on the first 200 worlds of the obstacle study: a robot
  that avoided drove 33 mm more than in the empty world (median) against 0.86 m without this
  rule, and 2 % instead of 7 % of the robots were not back within 5 cm of their node at the
  end.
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

from .jit import kernel
from .kinematics import wrap

#: The kinds of limit cycle (:class:`~formation_lib.parameters.AvoidanceParams`); the
#: position is the code inside the compiled loop.
CYCLES = ("elliptic", "circular")
#: The controller a robot applies, logged per sample (``controller``).
CONTROLLERS = ("attraction", "avoidance")
ATTRACTION, AVOIDANCE = range(2)


@kernel
def cycle_axes(a, b, clearance, circular):
    """The semi-axes (A, B) [m] of the limit cycle about an obstacle ellipse of semi-axes a >= b."""
    if circular:
        return a + clearance, a + clearance
    return a + clearance, b + clearance


@kernel
def cycle_field(x, y, A, B, m, mu):
    """The elliptic limit cycle at ``(x, y)`` in the cycle's own frame: ``(x', y')`` (module notes)."""
    r = 1.0 - (x * x) / (A * A) - (y * y) / (B * B)
    return m * (A / B) * y + mu * x * r, -m * (B / A) * x + mu * y * r


@kernel
def cycle_heading(px, py, h, k, angle, A, B, m, mu):
    """The world heading [rad] the cycle about ellipse (h, k, angle; A, B) gives at ``(px, py)``."""
    c, s = math.cos(angle), math.sin(angle)
    dx, dy = px - h, py - k
    x = c * dx + s * dy
    y = -s * dx + c * dy
    fx, fy = cycle_field(x, y, A, B, m, mu)
    return math.atan2(s * fx + c * fy, c * fx - s * fy)


@kernel
def _nearest(x0, y0, x1, y1, h, k, c, s, A, B):
    """:func:`segment_nearest` with the ellipse's angle given by its cosine and sine."""
    ax = (c * (x0 - h) + s * (y0 - k)) / A
    ay = (-s * (x0 - h) + c * (y0 - k)) / B
    bx = (c * (x1 - h) + s * (y1 - k)) / A
    by = (-s * (x1 - h) + c * (y1 - k)) / B
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    u = 0.0 if length2 == 0.0 else min(max(-(ax * ex + ay * ey) / length2, 0.0), 1.0)
    qx, qy = ax + u * ex, ay + u * ey
    return qx * qx + qy * qy, u


@kernel
def segment_nearest(x0, y0, x1, y1, h, k, angle, A, B):
    """The segment from ``(x0, y0)`` to ``(x1, y1)`` in the frame where the ellipse (h, k, angle;
    semi-axes A, B) is the unit circle: the squared distance of its nearest point to the centre
    and where that point lies, ``u`` in [0, 1] from the first end."""
    return _nearest(x0, y0, x1, y1, h, k, math.cos(angle), math.sin(angle), A, B)


@kernel
def direction(rx, ry, tx, ty, h, k):
    """m of the cycle: +1 (clockwise) if the robot at ``(rx, ry)`` lies left of the line through
    the obstacle's centre ``(h, k)`` along the robot-to-target direction, else -1."""
    ux, uy = tx - rx, ty - ry
    return 1.0 if ux * (ry - k) - uy * (rx - h) > 0.0 else -1.0


@kernel
def paced_speed(v, v_s, tx, ty, h, k, angle, A, B):
    """The speed [m/s] at most ``v`` of a robot on the cycle (h, k, angle; A, B): no faster than
    its target's speed ``v_s`` while the target ``(tx, ty)`` lies inside the cycle."""
    inside, _ = segment_nearest(tx, ty, tx, ty, h, k, angle, A, B)
    return min(v, v_s) if inside < 1.0 else v


@kernel
def turning_speed(v, omega, wheel_base, wheel_speed_max):
    """The speed [m/s] at most ``v`` at which both wheels can turn at ``omega`` [rad/s]:
    ``wheel_speed_max - |omega| wheel_base / 2``, not below 0."""
    return min(v, max(wheel_speed_max - 0.5 * abs(omega) * wheel_base, 0.0))


@kernel
def continued_direction(px, py, theta, h, k, angle, A, B, mu):
    """m for a cycle the robot switches to while avoiding: the direction whose heading at
    ``(px, py)`` lies nearer the robot's heading ``theta`` [rad]."""
    cw = cycle_heading(px, py, h, k, angle, A, B, 1.0, mu)
    ccw = cycle_heading(px, py, h, k, angle, A, B, -1.0, mu)
    return 1.0 if abs(wrap(cw - theta)) <= abs(wrap(ccw - theta)) else -1.0


@kernel
def avoided_cycle(
    rx, ry, tx, ty, ell, parts, first, last, clearance, circular, influence, hysteresis, avoiding
):
    """The obstacle ellipse a robot must avoid now, as ``(store, part)``, or ``(-1, -1)``.

    ``ell`` (stores, parts, 5) and ``parts`` (stores,) are the objects' ellipses
    (:mod:`formation_lib.segmentation`); the robot's objects are the stores ``first`` to
    ``last - 1``. The robot is at ``(rx, ry)``, its target at ``(tx, ty)``, and ``avoiding``
    says whether it avoided an obstacle in the last sample: the entry and exit rules of the
    module notes. The nearest dangerous ellipse, in the cycles' measure, is returned.
    """
    best = math.inf
    bs, bp = -1, -1
    for st in range(first, last):
        for e in range(parts[st]):
            A, B = cycle_axes(ell[st, e, 2], ell[st, e, 3], clearance, circular)
            h, k = ell[st, e, 0], ell[st, e, 1]
            c, s = math.cos(ell[st, e, 4]), math.sin(ell[st, e, 4])
            r2, _ = _nearest(rx, ry, rx, ry, h, k, c, s, A, B)  # the robot in the cycle's measure
            reach = (min(A, B) + influence) / min(A, B)  # the grown ellipse lies within the cycle
            if r2 > reach * reach:  # scaled by this: beyond it, outside for sure (no more work)
                continue
            near, _ = _nearest(rx, ry, rx, ry, h, k, c, s, A + influence, B + influence)
            if near > 1.0:
                continue  # outside the ellipse of influence
            inner_a, inner_b = max(A - hysteresis, 1e-9), max(B - hysteresis, 1e-9)
            deep, _ = _nearest(rx, ry, rx, ry, h, k, c, s, inner_a, inner_b)
            if avoiding:
                d2, u = _nearest(rx, ry, tx, ty, h, k, c, s, A, B)
                danger = deep < 1.0 or (u > 0.0 and d2 < 1.0)
            else:  # deep inside the cycle, or the way cuts it deep
                d2, _ = _nearest(rx, ry, tx, ty, h, k, c, s, inner_a, inner_b)
                danger = deep < 1.0 or d2 < 1.0
            if danger and r2 < best:  # nearest in the cycle's own measure: the one it is deepest in
                best, bs, bp = r2, st, e
    return bs, bp
