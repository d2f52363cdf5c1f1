"""How a follower's commands reach the ground: its drive model, the "limit" phase of the loop.

The paper's robots are unicycles, eq. (2): any ``(v, omega)`` the controller asks for is
driven as it is. A real robot of its class (the Khepera III) drives two wheels, each with a
top speed; the commands it can deliver are bounded (:func:`formation_lib.kinematics.wheel_limits`).

Each drive is one kernel ``limit(v, omega, avoiding, wheel_base, wheel_speed_max)`` returning
the delivered ``(v, omega, limited)``, and one row of :data:`DRIVES`; the row's position is
the drive's code inside the compiled loop, and :func:`limit` dispatches on it, the one place
that does. ``avoiding`` says whether the robot follows a limit cycle, where the turn comes
first (:func:`formation_lib.avoidance.turning_speed`).
"""

from __future__ import annotations

from typing import NamedTuple

from .avoidance import turning_speed
from .jit import kernel
from .kinematics import wheel_limits


@kernel
def two_wheels(v, omega, avoiding, wheel_base, wheel_speed_max):
    """Two wheels with a top speed: each clipped on its own; under avoidance the turn first."""
    if avoiding:
        v = turning_speed(v, omega, wheel_base, wheel_speed_max)
    return wheel_limits(v, omega, wheel_base, wheel_speed_max)


@kernel
def unicycle(v, omega, avoiding, wheel_base, wheel_speed_max):
    """The paper's unicycle, eq. (2): every command is driven as it is."""
    return v, omega, False


class Drive(NamedTuple):
    """One drive model: its kernel and what it means."""

    kernel: object  # limit(v, omega, avoiding, wheel_base, wheel_speed_max) -> (v, omega, limited)
    description: str


#: The drive models, one row each; the default (two wheels, the Khepera III's) comes first.
DRIVES: dict[str, Drive] = {
    "differential": Drive(two_wheels, "two wheels, each clipped to its top speed"),
    "unicycle": Drive(unicycle, "the paper's unicycle, eq. (2), without limits"),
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
def limit(wheels, v, omega, avoiding):
    """The commands the drive ``wheels`` delivers for ``(v, omega)``: ``(v, omega, limited)``.

    The slots are the rows, in order: direct calls (see :func:`formation_lib.enclosing.enclose`)."""
    base, top = wheels.wheel_base, wheels.wheel_speed_max
    if wheels.code == 0:
        return _D0(v, omega, avoiding, base, top)
    if wheels.code == 1:
        return _D1(v, omega, avoiding, base, top)
    if wheels.code == 2:
        return _D2(v, omega, avoiding, base, top)
    return _D3(v, omega, avoiding, base, top)
