"""The set-point of section III-A and the node's motion of eq. (1), derived with SymPy.

Each function derives one step from the kinematics alone and returns the SymPy expressions,
together with the paper's printed form where it prints one, so that a reader (and
``notebooks/01_setpoint_derivation.ipynb``) can compare them term by term. The ``*_function``
helpers lambdify the results; the tests check the library's closed forms in
:mod:`formation_lib.controller` and :mod:`formation_lib.virtual_structure` against them.

Conventions, those of the library: angles are counter-clockwise; ``theta`` is the robot's
heading and ``Gamma`` the world bearing of its target, so ``gamma = Gamma - theta`` is the
bearing seen from the robot, eq. (5). ``theta_S`` is the node's heading *relative to the
robot's heading*, as eq. (3) writes the node's velocity ``v_S (cos(theta_S + theta),
sin(theta_S + theta))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

t = sp.Symbol("t", real=True)
#: Robot pose (x, y, theta) and target position (x_S, y_S) as functions of time, eqs. (2)-(4).
x, y, theta, x_S, y_S = (sp.Function(n, real=True)(t) for n in ("x", "y", "theta", "x_S", "y_S"))
v, v_S, theta_S = sp.symbols("v v_S theta_S", real=True)
d_S = sp.Symbol("d_S", positive=True)
Gamma, gamma = sp.symbols("Gamma gamma", real=True)
#: Local-frame position of the target (theta = 0): its polar angle is gamma.
x_T, y_T = sp.symbols("x_T y_T", real=True)

#: Eqs. (2) and (3): the robot's and the target's velocities.
KINEMATICS = {
    x.diff(t): v * sp.cos(theta),
    y.diff(t): v * sp.sin(theta),
    x_S.diff(t): v_S * sp.cos(theta_S + theta),
    y_S.diff(t): v_S * sp.sin(theta_S + theta),
}
#: Eq. (4): the target in polar coordinates about the robot.
POLAR = {x_S: x + d_S * sp.cos(Gamma), y_S: y + d_S * sp.sin(Gamma)}


def _zero(expr) -> bool:
    return sp.simplify(sp.expand_trig(expr)) == 0


@dataclass(frozen=True)
class Step:
    """One step of the derivation.

    Attributes
    ----------
    start : sympy.Expr
        The expression differentiated (or solved).
    derived : sympy.Expr
        The result, in world angles (Gamma, theta) after eqs. (4) and (9).
    local : sympy.Expr
        The same in the robot's angles (gamma, theta_S), with Gamma = gamma + theta, eq. (5).
    printed : sympy.Expr or None
        The paper's printed equation for the same quantity.
    agrees : bool or None
        Whether ``printed`` equals ``derived`` identically.
    """

    start: sp.Expr
    derived: sp.Expr
    local: sp.Expr
    printed: sp.Expr | None
    agrees: bool | None


def position_errors() -> tuple[sp.Expr, sp.Expr]:
    """Eq. (4): ``(e_x, e_y) = (x_S - x, y_S - y)``."""
    return x_S - x, y_S - y


def error_rates() -> tuple[sp.Expr, sp.Expr]:
    """Eq. (9): the position errors' rates from the kinematics (2) and (3)."""
    e_x, e_y = position_errors()
    return e_x.diff(t).subs(KINEMATICS), e_y.diff(t).subs(KINEMATICS)


def _to_local(expr) -> sp.Expr:
    return sp.simplify(sp.expand_trig(expr.subs(Gamma, gamma + theta)))


@cache
def distance_rate() -> Step:
    """Eqs. (6), (8) -> (10): the rate of the distance d_S = sqrt(e_x^2 + e_y^2)."""
    e_x, e_y = position_errors()
    start = sp.sqrt(e_x**2 + e_y**2)  # eq. (6)
    rate = start.diff(t)  # eq. (8): (e_x e_x' + e_y e_y') / d_S
    derived = sp.simplify(rate.subs(KINEMATICS).subs(POLAR))
    printed = v_S * sp.cos(theta_S - gamma) - v * sp.cos(gamma)  # eq. (10)
    printed_world = printed.subs(gamma, Gamma - theta)
    return Step(start, derived, _to_local(derived), printed, _zero(derived - printed_world))


@cache
def bearing_rate() -> Step:
    """Eqs. (7), (11) -> (12): the rate of the bearing Gamma = arctan(e_y / e_x).

    ``printed`` is eq. (12). The paper's eq. (11), ``r_yx / (1 + r_yx^2)``, is not this rate:
    see :func:`printed_eq11`.
    """
    e_x, e_y = position_errors()
    start = sp.atan(e_y / e_x)  # eq. (7); atan2 has the same derivative where both are defined
    derived = sp.simplify(start.diff(t).subs(KINEMATICS).subs(POLAR))
    printed = v_S * sp.sin(theta_S - gamma) / d_S - v * sp.sin(theta - Gamma) / d_S  # eq. (12)
    printed_world = printed.subs(gamma, Gamma - theta)
    return Step(start, derived, _to_local(derived), printed, _zero(derived - printed_world))


#: The ratio of eq. (11), r_yx = e_y / e_x, as a function of time.
r_yx = sp.Function("r_yx", real=True)(t)


@cache
def printed_eq11() -> tuple[sp.Expr, sp.Expr, bool]:
    """Eq. (11) as printed, the chain rule it should state, and whether they agree.

    Returns
    -------
    printed : sympy.Expr
        ``r_yx / (1 + r_yx^2)``, as printed.
    chain_rule : sympy.Expr
        ``d/dt arctan(r_yx) = r_yx' / (1 + r_yx^2)``.
    agrees : bool
        Whether the printed form equals the rate of eq. (7) once ``r_yx = e_y / e_x`` and the
        kinematics are substituted (it does not).
    """
    printed = r_yx / (1 + r_yx**2)
    chain_rule = sp.atan(r_yx).diff(t)
    e_x, e_y = position_errors()
    ratio = e_y / e_x

    def rate(expr):
        return expr.subs(r_yx, ratio).doit().subs(KINEMATICS).subs(POLAR)

    return printed, chain_rule, _zero(rate(printed) - rate(chain_rule))


theta_i = sp.Symbol("theta_i", real=True)  # the robot's current heading, world frame
alpha, psi = sp.symbols("alpha psi", real=True)  # theta - Gamma and theta_S - gamma


@dataclass(frozen=True)
class SetPoint:
    """The constant-bearing set-point, eqs. (13)-(15).

    Attributes
    ----------
    condition : sympy.Expr
        Eq. (13) times ``d_S``, in ``alpha = theta - Gamma`` (the heading's angle to the line
        of sight) and ``psi = theta_S - gamma`` (the node's): zero when the bearing holds.
    branches : tuple of sympy.Expr
        Both solutions ``alpha`` of the condition.
    closing_rates : tuple of sympy.Expr
        Eq. (10) on each branch: the first closes in (negative for ``v > v_S``), the other
        runs away from the target.
    world : sympy.Expr
        Eq. (14): ``theta_SP = Gamma + arcsin((v_S / v) sin(theta_S - gamma))``.
    eq15 : sympy.Expr
        Eq. (15): the same with ``Gamma = gamma + theta_i``.
    local : sympy.Expr
        Eq. (15) at ``theta_i = 0`` with the target at ``(x_T, y_T)`` in the local frame,
        ``gamma = atan2(y_T, x_T)``: the set-point relative to the robot's heading.
    printed : tuple of sympy.Expr
        Eqs. (14) and (15) as printed.
    agrees : tuple of bool
        Whether each equals the derived ``world`` and ``eq15``.
    """

    condition: sp.Expr
    branches: tuple
    closing_rates: tuple
    world: sp.Expr
    eq15: sp.Expr
    local: sp.Expr
    printed: tuple
    agrees: tuple


def _in_alpha_psi(expr) -> sp.Expr:
    # theta_S + theta - Gamma = psi (the node's angle to the line of sight), theta = alpha + Gamma
    return sp.simplify(expr.subs(theta_S, psi + Gamma - theta).subs(theta, alpha + Gamma))


@cache
def derive_setpoint() -> SetPoint:
    """Solve eq. (13) for the heading, pick the closing branch: eqs. (14), (15), local frame.

    ``theta_S - gamma`` is the node's world heading minus the world bearing (both angles are
    measured from the same heading ``theta``), so it does not change with the heading the
    robot picks; eq. (13) is then ``sin(alpha) = (v_S / v) sin(psi)`` in ``alpha = theta -
    Gamma``, with two solutions.
    """
    condition = _in_alpha_psi(bearing_rate().derived * d_S)
    solutions = sp.solve(sp.Eq(condition, 0), alpha)
    # The arcsin branch (cos(alpha) >= 0, heading towards the target) first.
    branches = sorted(solutions, key=lambda s: s.has(sp.pi))
    rate = _in_alpha_psi(distance_rate().derived)
    rates = tuple(sp.simplify(rate.subs(alpha, s)) for s in branches)
    world = Gamma + branches[0].subs(psi, theta_S - gamma)
    eq15 = world.subs(Gamma, gamma + theta_i)
    local = eq15.subs(theta_i, 0).subs(gamma, sp.atan2(y_T, x_T))
    arcsin = sp.asin(v_S / v * sp.sin(theta_S - gamma))
    printed = (arcsin + Gamma, arcsin + gamma + theta_i)  # eqs. (14), (15)
    agrees = (_zero(world - printed[0]), _zero(eq15 - printed[1]))
    return SetPoint(condition, tuple(branches), rates, world, eq15, local, printed, agrees)


@cache
def setpoint_function():
    """``f(x_T, y_T, v_S, theta_S, v) -> theta_SP``, the local set-point (lambdified, numpy)."""
    return sp.lambdify((x_T, y_T, v_S, theta_S, v), derive_setpoint().local, "numpy")


def _at_heading(expr) -> sp.Expr:
    # A robot at the origin heading ``heading`` in the local frame of theta = 0; theta_S in
    # the derivation is relative to the robot's heading.
    heading = sp.Symbol("heading", real=True)
    at = {d_S: sp.sqrt(x_T**2 + y_T**2), Gamma: sp.atan2(y_T, x_T), theta_S: theta_S - heading}
    return expr.subs(at, simultaneous=True).subs(theta, heading), heading


@cache
def bearing_rate_function():
    """``f(x_T, y_T, v_S, theta_S, v, heading) -> Gamma'``: the derived eq. (12).

    The bearing's rate for a robot at the origin heading ``heading``, the target at
    ``(x_T, y_T)`` moving at ``v_S`` along ``theta_S`` (angles of the local frame of a robot
    at ``theta = 0``). Zero at the set-point, by eq. (13).
    """
    expr, heading = _at_heading(bearing_rate().derived)
    return sp.lambdify((x_T, y_T, v_S, theta_S, v, heading), expr, "numpy")


@cache
def distance_rate_function():
    """``f(x_T, y_T, v_S, theta_S, v, heading) -> d_S'``: the derived eq. (10), as above."""
    expr, heading = _at_heading(distance_rate().derived)
    return sp.lambdify((x_T, y_T, v_S, theta_S, v, heading), expr, "numpy")


# -- the secondary target, eq. (1) ------------------------------------------------------------

x_MT, y_MT, theta_MT, v_MT, omega_MT = (
    sp.Function(n, real=True)(t) for n in ("x_MT", "y_MT", "theta_MT", "v_MT", "omega_MT")
)
D, Phi = sp.symbols("D Phi", real=True)
v_L, omega_L, dv_L, domega_L, theta_L = sp.symbols("v_MT omega_MT dv_MT domega_MT theta_MT", real=True)


@dataclass(frozen=True)
class NodeMotion:
    """Speed, heading and turn rate of a secondary target, from eq. (1).

    The main target moves as a unicycle, eq. (2), with ``(v_MT, omega_MT)`` and their rates
    ``(dv_MT, domega_MT)``; all expressions are in plain symbols of those.

    Attributes
    ----------
    position : tuple of sympy.Expr
        Eq. (1) in the world frame.
    velocity : tuple of sympy.Expr
        Its time derivative, world frame.
    speed : sympy.Expr
        ``v_S``.
    along, across : sympy.Expr
        The velocity along and across the main target's heading.
    heading : sympy.Expr
        World heading of the node, ``atan2`` of the velocity.
    turn_rate : sympy.Expr
        ``omega_S``, the rate of that heading.
    """

    position: tuple
    velocity: tuple
    speed: sp.Expr
    along: sp.Expr
    across: sp.Expr
    heading: sp.Expr
    turn_rate: sp.Expr


@cache
def derive_node_motion() -> NodeMotion:
    """Differentiate eq. (1) with the main target's kinematics, eq. (2)."""
    kin = {
        x_MT.diff(t): v_MT * sp.cos(theta_MT),
        y_MT.diff(t): v_MT * sp.sin(theta_MT),
        theta_MT.diff(t): omega_MT,
    }
    plain = {v_MT.diff(t): dv_L, omega_MT.diff(t): domega_L}
    names = {v_MT: v_L, omega_MT: omega_L, theta_MT: theta_L}
    pos = (x_MT + D * sp.cos(theta_MT + Phi), y_MT + D * sp.sin(theta_MT + Phi))  # eq. (1)
    vel = tuple(p.diff(t).subs(kin) for p in pos)
    acc = tuple(vv.diff(t).subs(kin).subs(plain) for vv in vel)
    vel_p = tuple(vv.subs(names) for vv in vel)
    acc_p = tuple(a.subs(names) for a in acc)
    c, s = sp.cos(theta_L), sp.sin(theta_L)
    along = sp.simplify(c * vel_p[0] + s * vel_p[1])
    across = sp.simplify(-s * vel_p[0] + c * vel_p[1])
    speed = sp.sqrt(sp.simplify(sp.expand(vel_p[0] ** 2 + vel_p[1] ** 2)))
    heading = sp.atan2(vel_p[1], vel_p[0])
    turn = sp.simplify((vel_p[0] * acc_p[1] - vel_p[1] * acc_p[0]) / (vel_p[0] ** 2 + vel_p[1] ** 2))
    return NodeMotion(pos, vel_p, speed, along, across, heading, turn)


@cache
def node_motion_functions():
    """Lambdified ``(speed, heading, turn_rate)`` of :func:`derive_node_motion`.

    ``speed(v_MT, omega_MT, D, Phi)``; ``heading(v_MT, omega_MT, D, Phi, theta_MT)``, the
    world heading; ``turn_rate(v_MT, omega_MT, D, Phi, dv_MT, domega_MT)``.
    """
    m = derive_node_motion()
    return (
        sp.lambdify((v_L, omega_L, D, Phi), m.speed, "numpy"),
        sp.lambdify((v_L, omega_L, D, Phi, theta_L), m.heading, "numpy"),
        sp.lambdify((v_L, omega_L, D, Phi, dv_L, domega_L), m.turn_rate, "numpy"),
    )


# -- how fast the distance closes: eqs. (10), (14), (16) near the node ------------------------

v_max, sigma = sp.symbols("v_max sigma", positive=True)
d1, t1 = sp.symbols("d_1 t_1", positive=True)


@dataclass(frozen=True)
class Approach:
    """The last stretch to the node behind a node that moves straight at ``v_S``.

    Attributes
    ----------
    closing_rate : sympy.Expr
        Eq. (10) at the set-point with the robot right behind its node (``theta_S = gamma``):
        ``v_S - v``, with ``v`` of eq. (16).
    leading_term : sympy.Expr
        Its leading term for ``d_S << sigma``: ``-(v_max - v_S) d_S^2 / sigma^2``.
    solution : sympy.Expr
        ``d_S(t) = d_1 / (1 + (v_max - v_S) d_1 (t - t_1) / sigma^2)``, the solution of
        ``d' = leading_term`` from ``d_S(t_1) = d_1`` (``dsolve``'s, rearranged): it falls
        like ``1/t``, not exponentially, so the residual after a time ``T`` is about
        ``sigma^2 / ((v_max - v_S) T)``.
    """

    closing_rate: sp.Expr
    leading_term: sp.Expr
    solution: sp.Expr


@cache
def approach() -> Approach:
    """Derive the approach law of :class:`Approach`."""
    speed = v_max - (v_max - v_S) * sp.exp(-(d_S**2) / sigma**2)  # eq. (16)
    rate = derive_setpoint().closing_rates[0].subs(psi, 0).subs(v, speed)
    rate = sp.simplify(rate)
    lead = sp.series(rate, d_S, 0, 3).removeO()
    d = sp.Function("d", positive=True)
    ode = sp.Eq(d(t).diff(t), lead.subs(d_S, d(t)))
    solved = sp.dsolve(ode, d(t), ics={d(t1): d1}).rhs
    tidy = d1 / (1 + (v_max - v_S) * d1 * (t - t1) / sigma**2)
    if sp.simplify(solved - tidy) != 0:  # the rearrangement must be dsolve's answer
        raise ArithmeticError(f"approach law: dsolve gave {solved}, which is not {tidy}")
    return Approach(rate, sp.factor(lead), tidy)


@cache
def approach_function():
    """``f(t, t_1, d_1, v_max, v_S, sigma) -> d_S``: :attr:`Approach.solution`, lambdified."""
    return sp.lambdify((t, t1, d1, v_max, v_S, sigma), approach().solution, "numpy")
