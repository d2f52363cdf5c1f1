"""How a follower's commands reach the ground: its drive model, the "limit" phase of the loop.

The paper's robots are unicycles, eq. (2): any ``(v, omega)`` the controller asks for is
driven as it is. A real robot of its class (the Khepera III) drives two wheels, each with a
top speed ``u``: wheel speeds ``v -/+ omega b/2`` (``b`` the wheel base) within ``+/- u``.
When a command lies outside that set, something has to give, and the drive's rule says what:

* ``"differential"`` (the default) keeps the turn and gives up speed (:func:`turn_first`);
* ``"curvature"`` keeps the path's curvature ``omega / v``, slowing both (:func:`keep_curvature`);
* ``"wheel-clipped"`` clips each wheel on its own (:func:`formation_lib.kinematics.wheel_limits`),
  as two independent motor controllers do; near top speed this leaves little turn;
* ``"unicycle"``: the paper's model, without limits.

Each drive is one kernel ``limit(v, omega, theta_tilde, avoiding, wheel_base, wheel_speed_max)`` returning
the delivered ``(v, omega, limited)``, and one row of :data:`DRIVES`; the row's position is
the drive's code inside the compiled loop, and :func:`limit` dispatches on it, the one place
that does. ``avoiding`` says whether the robot follows a limit cycle, where the turn comes
first (:func:`formation_lib.avoidance.turning_speed`). The study
:mod:`formation_lib.studies.drives` measures what each rule does to claim C1.
"""

from __future__ import annotations

from typing import NamedTuple

from .avoidance import turning_speed
from .controller import facing_speed
from .jit import kernel
from .kinematics import wheel_limits


@kernel
def turn_first(v, omega, theta_tilde, avoiding, wheel_base, wheel_speed_max):
    """Two wheels with a top speed, the turn first: the turn rate is kept, the speed gives way.

    The turn is clipped to what the wheels can do at all, ``|omega| <= 2 u / b``; the speed is
    then clipped to what the wheels leave at that turn, ``|v| <= u - |omega| b / 2``. Both
    wheels shift by the same amount, so their difference, the turn, is kept: the robot slows
    down and steers as it was asked. This is the output shaping ``ensure_w`` of Sim.I.Am, the
    simulator of the Khepera III of Georgia Tech's course "Control of Mobile Robots"
    (J.-P. de la Croix and M. Egerstedt, 2013: "w is respected as best as possible by scaling
    v"), and the priority a unicycle-model controller needs: the heading loop of eq. (17) is
    what brings the robot to its node, and a speed near ``v_max`` (eq. 16, far from the node)
    is the one to give up. Under avoidance it is the same rule (the turn comes first there too).

    Under attraction the robot first drives forward only as far as it faces its set-point,
    ``v max(0, cos theta_tilde)`` (:func:`formation_lib.controller.facing_speed`): the wheels
    turn at most ``2 u / b``, so a set-point that swings faster (a robot passing within a
    sample's step of its node) leaves a heading error that eq. (17) closes at ``K_p`` alone,
    and a robot that drove on at the speed of eq. (16), never below its node's, would be
    carried off its node meanwhile.
    """
    if not avoiding:
        v = facing_speed(v, theta_tilde)
    half = 0.5 * wheel_base
    top_turn = wheel_speed_max / half
    w = min(max(omega, -top_turn), top_turn)
    room = wheel_speed_max - abs(w) * half
    u = min(max(v, -room), room)
    return u, w, (u != v or w != omega)


@kernel
def keep_curvature(v, omega, theta_tilde, avoiding, wheel_base, wheel_speed_max):
    """Two wheels with a top speed, the path first: both wheels scaled by one factor.

    The faster wheel is brought to the top speed and the other scaled with it, so
    ``omega / v`` (the path's curvature) is kept and the robot drives the asked arc, slower.
    Under avoidance the turn comes first (:func:`turn_first`).
    """
    if avoiding:
        return turn_first(v, omega, theta_tilde, avoiding, wheel_base, wheel_speed_max)
    fastest = abs(v) + 0.5 * abs(omega) * wheel_base
    if fastest <= wheel_speed_max:
        return v, omega, False
    scale = wheel_speed_max / fastest
    return v * scale, omega * scale, True


@kernel
def clip_each_wheel(v, omega, theta_tilde, avoiding, wheel_base, wheel_speed_max):
    """Two wheels with a top speed, each clipped on its own; under avoidance the turn first."""
    if avoiding:
        v = turning_speed(v, omega, wheel_base, wheel_speed_max)
    return wheel_limits(v, omega, wheel_base, wheel_speed_max)


@kernel
def unicycle(v, omega, theta_tilde, avoiding, wheel_base, wheel_speed_max):
    """The paper's unicycle, eq. (2): every command is driven as it is."""
    return v, omega, False


class Drive(NamedTuple):
    """One drive model: its kernel and what it means."""

    kernel: object  # limit(v, omega, theta_tilde, avoiding, wheel_base, top speed) -> (v, omega, limited)
    description: str
    wheels: bool  # whether the wheels' top speed bounds the commands


#: The drive models, one row each (the default is chosen in :class:`formation_lib.parameters.RobotParams`).
DRIVES: dict[str, Drive] = {
    "differential": Drive(turn_first, "two wheels, the turn kept and the speed given up", True),
    "curvature": Drive(keep_curvature, "two wheels, both scaled to keep the path's curvature", True),
    "wheel-clipped": Drive(clip_each_wheel, "two wheels, each clipped to its top speed on its own", True),
    "unicycle": Drive(unicycle, "the paper's unicycle, eq. (2), without limits", False),
}
#: Most rows the compiled dispatch of :func:`limit` reads (a slot each, unused ones empty).
ROWS = 4
if len(DRIVES) > ROWS:
    raise ValueError(f"DRIVES has {len(DRIVES)} rows; limit dispatches at most ROWS = {ROWS}")
_D0, _D1, _D2, _D3 = tuple(row.kernel for row in DRIVES.values()) + (unicycle,) * (ROWS - len(DRIVES))


class Wheels(NamedTuple):
    """The drive of the followers, as the loop takes it."""

    code: int  # the row of DRIVES
    wheel_base: float  # [m]
    wheel_speed_max: float  # [m/s]


@kernel
def limit(wheels, v, omega, theta_tilde, avoiding):
    """The commands the drive ``wheels`` delivers for ``(v, omega)``: ``(v, omega, limited)``.

    ``theta_tilde`` is the heading error of eq. (18) and ``avoiding`` whether a limit cycle is followed.

    The slots are the rows, in order: direct calls (see :func:`formation_lib.enclosing.enclose`)."""
    base, top = wheels.wheel_base, wheels.wheel_speed_max
    if wheels.code == 0:
        return _D0(v, omega, theta_tilde, avoiding, base, top)
    if wheels.code == 1:
        return _D1(v, omega, theta_tilde, avoiding, base, top)
    if wheels.code == 2:
        return _D2(v, omega, theta_tilde, avoiding, base, top)
    return _D3(v, omega, theta_tilde, avoiding, base, top)
