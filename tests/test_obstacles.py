"""Obstacles in the loop: beams against obstacles, segmentation, the limit cycle, action selection.

Each kernel is checked against a different method: ray casting against marching along the
beam with matplotlib's point-in-path test, clustering against SciPy's single linkage, the
limit cycle against an ODE solver, the segment test against dense sampling. The closed loop
is checked on distributions of seeded random worlds, and an obstacle out of every robot's
reach must leave the paper's run exactly as it is.
"""

import math

import numpy as np
import pytest
from matplotlib.path import Path as MplPath
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.integrate import solve_ivp
from scipy.spatial import ConvexHull

from formation_lib import scenarios, simulate
from formation_lib.avoidance import (
    BRAKE_MARGIN,
    BRAKE_TIME,
    FREE_TRAVEL,
    HEADING_STEP,
    NEAR_POINTS,
    NEAR_REACH,
    braked_speed,
    continued_direction,
    cycle_axes,
    cycle_field,
    cycle_heading,
    direction,
    free_heading,
    free_travel,
    known_travel,
    new_selection,
    remember,
    segment_nearest,
    turning_speed,
)
from formation_lib.parameters import MIN_THICKNESS, AvoidanceParams
from formation_lib.segmentation import MAX_PARTS, gap_clusters, mark_leader, new_objects, split_ellipses
from formation_lib.sensing import cast_rays
from formation_lib.simulation import CollisionWarning, leader_motion
from formation_lib.world import Circle, KeepClear, Polygon, Rectangle, World, obstacle_order, random_world

RNG = np.random.default_rng(20261215)


def _random_world(rng):
    shapes = []
    for _ in range(int(rng.integers(1, 5))):
        x, y = rng.uniform(-0.5, 0.5, 2)
        kind = rng.integers(3)
        if kind == 0:
            shapes.append(Circle(x, y, rng.uniform(0.02, 0.15)))
        elif kind == 1:
            shapes.append(Rectangle(x, y, rng.uniform(0.02, 0.3), rng.uniform(0.02, 0.2), rng.uniform(-3, 3)))
        else:
            a = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(3, 8))))
            r = rng.uniform(0.03, 0.15)
            pts = np.column_stack([x + r * np.cos(a), y + r * np.sin(a)])
            try:
                shapes.append(Polygon(tuple(map(tuple, pts))))
            except ValueError:  # three nearly collinear angles: not strictly convex
                continue
    return World(tuple(shapes))


STEP = 2e-4  # [m] of the marching along a beam


def _marched_range(world, origin, u, max_range, step):
    """The first point along the beam inside any obstacle, by marching (matplotlib paths)."""
    paths = []
    for shape in world.obstacles:
        if isinstance(shape, Circle):
            a = np.linspace(0.0, 2.0 * np.pi, 4001)  # a polygon 0.2 um inside the circle at most
            paths.append(
                MplPath(
                    np.column_stack([shape.x + shape.radius * np.cos(a), shape.y + shape.radius * np.sin(a)])
                )
            )
        else:
            paths.append(MplPath(shape.polygon()))
    ts = np.arange(0.0, max_range + step, step)
    pts = origin + ts[:, None] * u
    inside = np.zeros(len(ts), dtype=bool)
    for path in paths:
        inside |= path.contains_points(pts)
    hit = np.flatnonzero(inside)
    return ts[hit[0]] if len(hit) else np.nan


@pytest.mark.parametrize("case", range(30))
def test_a_beam_stops_at_the_nearest_obstacle(case):
    rng = np.random.default_rng([20261215, case])
    world = _random_world(rng)
    poses = np.column_stack([rng.uniform(-0.8, 0.8, (3, 2)), rng.uniform(-3, 3, 3)])
    directions = np.linspace(-1.3, 1.3, 7)
    far_leader = (50.0, 50.0, 0.0)  # out of reach: only obstacles can be hit
    points, ranges, labels = cast_rays(
        poses, 0.065, directions, 0.6, far_leader, 0.13, world=world, labels=True
    )
    order = obstacle_order(world)
    for i, (x, y, th) in enumerate(poses):
        for j, a in enumerate(directions):
            u = np.array([math.cos(th + a), math.sin(th + a)])
            origin = np.array([x, y]) + 0.065 * u
            want = _marched_range(world, origin, u, 0.6, STEP)
            if np.isnan(ranges[i, j]):
                assert np.isnan(want) and labels[i, j] == -1  # marching finds nothing either
                continue
            # the kernel's hit is on the boundary of the body it names, and marching finds no
            # point inside any body before it (it may find the first one later: a grazing beam
            # crosses a sliver thinner than its step, or misses it)
            hit = origin + ranges[i, j] * u
            assert np.allclose(points[i, j], hit, atol=1e-12)
            shape = world.obstacles[order[labels[i, j] - 1]]
            assert abs(shape.distance(hit)) < 1e-9 or ranges[i, j] == 0.0
            assert np.isnan(want) or want >= ranges[i, j] - STEP - 1e-9
            assert np.isnan(want) or want <= ranges[i, j] + STEP or _grazing(shape, hit, u)


def _grazing(shape, hit, u):
    """Whether the beam through ``hit`` along ``u`` stays within 1 mm of the body's rim for 2 cm."""
    ts = np.linspace(0.0, 0.02, 41)
    return bool(np.all(np.abs(shape.distance(hit + ts[:, None] * u)) < 1e-3))


def test_the_leader_in_front_of_an_obstacle_is_what_a_beam_sees():
    world = World((Circle(1.0, 0.0, 0.1),))
    pts, ranges, labels = cast_rays(
        [[0.0, 0.0, 0.0]], 0.065, [0.0], 2.0, (0.5, 0.0, 0.0), 0.13, world=world, labels=True
    )
    assert labels[0, 0] == 0 and np.isclose(ranges[0, 0], 0.5 - 0.065 - 0.065)
    pts, ranges, labels = cast_rays(
        [[0.0, 0.0, 0.0]], 0.065, [0.0], 2.0, (1.5, 0.0, 0.0), 0.13, world=world, labels=True
    )
    assert labels[0, 0] == 1 and np.isclose(ranges[0, 0], 0.9 - 0.065)


@pytest.mark.parametrize("seed", range(20))
def test_gap_clusters_are_single_linkage(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(2, 40))
    pts = rng.uniform(0, 1, (m, 2)) * rng.uniform(0.1, 2.0)
    gap = rng.uniform(0.05, 0.4)
    cluster = np.empty(m, dtype=np.int64)
    count = gap_clusters(pts[:, 0].copy(), pts[:, 1].copy(), m, gap, cluster, np.empty(m, dtype=np.int64))
    want = fcluster(linkage(pts, "single"), gap, criterion="distance")  # merge below gap
    # the same partition: a bijection between labels
    pairs = set(zip(cluster.tolist(), want.tolist()))
    assert count == len(set(want.tolist())) == len(pairs)
    assert cluster[0] == 0 and all(cluster[a] <= max(cluster[:a], default=-1) + 1 for a in range(m))


def test_the_leader_clusters_are_those_near_its_prediction():
    px = np.array([0.0, 0.05, 1.0, 1.05, 0.35])
    py = np.zeros(5)
    cluster = np.array([0, 0, 1, 1, 2])
    flags = np.empty(5, dtype=bool)
    mark_leader(px, py, 5, cluster, (0.1, 0.0), 0.2, flags)
    assert flags.tolist() == [True, True, False, False, False]


def _ellipse_holds(e, pts, tol=1e-9):
    c, s = math.cos(e[4]), math.sin(e[4])
    d = pts - e[:2]
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        u = (c * d[:, 0] + s * d[:, 1]) / e[2]
        v = (-s * d[:, 0] + c * d[:, 1]) / e[3]
        inside = u * u + v * v <= 1.0 + 1e-7
    on_axis = (np.abs(-s * d[:, 0] + c * d[:, 1]) <= tol) & (np.abs(c * d[:, 0] + s * d[:, 1]) <= e[2] + tol)
    return inside | on_axis


def _l_points(step=0.005):
    """The outline of an L: a 0.8 x 0.06 bar along x and a 0.06 x 0.6 bar up from its left end."""
    xs = np.arange(0.0, 0.8 + 1e-9, step)
    ys = np.arange(0.0, 0.6 + 1e-9, step)
    return np.vstack(
        [
            np.column_stack([xs, np.zeros_like(xs)]),
            np.column_stack([xs[xs >= 0.06], np.full((xs >= 0.06).sum(), 0.06)]),
            np.column_stack([np.zeros_like(ys), ys]),
            np.column_stack([np.full((ys >= 0.06).sum(), 0.06), ys[ys >= 0.06]]),
        ]
    )


def test_many_ellipses_enclose_an_l_shape_in_less_space_and_a_disc_in_one():
    clearance = 0.095
    pts = _l_points()
    out = np.empty((MAX_PARTS, 5))
    n = split_ellipses(pts[:, 0].copy(), pts[:, 1].copy(), len(pts), 1e-9, clearance, out)
    assert 2 <= n <= MAX_PARTS
    covered = np.zeros(len(pts), dtype=bool)
    for e in out[:n]:
        covered |= _ellipse_holds(e, pts)
    assert covered.all()  # every point in one of the ellipses
    one = np.empty((1, 5))
    split_ellipses(pts[:, 0].copy(), pts[:, 1].copy(), len(pts), 1e-9, 1e3, one)  # no split pays
    grown = lambda e: (e[2] + clearance) * (e[3] + clearance)  # noqa: E731
    assert sum(grown(e) for e in out[:n]) < 0.9 * grown(one[0])
    a = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    disc = np.column_stack([0.1 * np.cos(a), 0.1 * np.sin(a)])
    assert split_ellipses(disc[:, 0].copy(), disc[:, 1].copy(), 200, 1e-9, clearance, out) == 1


@pytest.mark.parametrize("seed", range(10))
def test_the_elliptic_cycle_attracts_every_start_to_its_orbit(seed):
    rng = np.random.default_rng(seed)
    A, B = rng.uniform(0.1, 0.5, 2)
    m = rng.choice([-1.0, 1.0])
    start = rng.uniform(-2, 2, 2) * [A, B]

    def field(_, z):
        return cycle_field(z[0], z[1], A, B, m, 1.0)

    sol = solve_ivp(field, (0.0, 60.0), start, rtol=1e-10, atol=1e-12, dense_output=True)
    late = sol.sol(np.linspace(30.0, 60.0, 400))  # a whole turn or more, long after the start
    assert np.abs(late[0] ** 2 / A**2 + late[1] ** 2 / B**2 - 1.0).max() < 1e-6  # on the ellipse
    # clockwise for m = +1: the angular momentum x y' - y x' has the sign of -m
    x, y = sol.y[:, -1]
    fx, fy = field(0, (x, y))
    assert np.sign(x * fy - y * fx) == -m


def test_the_unscaled_rotation_would_cut_inside_the_ellipse():
    # the form with m y and -m x alone: its orbit is another oval, inside the ellipse in places
    A, B = 0.4, 0.15

    def field(_, z):
        r = 1.0 - z[0] ** 2 / A**2 - z[1] ** 2 / B**2
        return z[1] + z[0] * r, -z[0] + z[1] * r

    sol = solve_ivp(field, (0.0, 80.0), [A, 0.0], rtol=1e-10, atol=1e-12, dense_output=True)
    late = sol.sol(np.linspace(40.0, 80.0, 800))
    assert (late[0] ** 2 / A**2 + late[1] ** 2 / B**2).min() < 0.9


def test_cycle_heading_is_the_field_turned_back_into_the_world():
    h, k, ang, A, B = 0.3, -0.2, 0.7, 0.3, 0.15
    for px, py in RNG.uniform(-1, 1, (20, 2)):
        c, s = math.cos(ang), math.sin(ang)
        x, y = c * (px - h) + s * (py - k), -s * (px - h) + c * (py - k)
        fx, fy = cycle_field(x, y, A, B, 1.0, 1.0)
        want = math.atan2(s * fx + c * fy, c * fx - s * fy)  # the field's direction, turned back
        assert math.isclose(cycle_heading(px, py, (h, k, A, B, ang), 1.0, 1.0), want, abs_tol=1e-12)
        # on a circle the cycle's flow at the orbit is the tangent, clockwise for m = +1
    t = cycle_heading(1.0, 0.0, (0.0, 0.0, 1.0, 1.0, 0.0), 1.0, 1.0)
    assert math.isclose(t, -math.pi / 2, abs_tol=1e-12)


@pytest.mark.parametrize("seed", range(20))
def test_segment_nearest_against_dense_sampling(seed):
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1, h, k = rng.uniform(-1, 1, 6)
    ang = rng.uniform(-3, 3)
    A, B = rng.uniform(0.05, 0.6, 2)
    d2, u = segment_nearest(x0, y0, x1, y1, (h, k, A, B, ang))
    us = np.linspace(0, 1, 20001)
    px, py = x0 + us * (x1 - x0), y0 + us * (y1 - y0)
    c, s = math.cos(ang), math.sin(ang)
    q = ((c * (px - h) + s * (py - k)) / A) ** 2 + ((-s * (px - h) + c * (py - k)) / B) ** 2
    assert d2 <= q.min() + 1e-12 and d2 >= q.min() - 1e-6
    assert abs(u - us[q.argmin()]) < 2e-3 or abs(q[int(round(u * 20000))] - q.min()) < 1e-6


def test_direction_passes_on_the_robots_own_side():
    # target far ahead along +x, obstacle at the origin: a robot above the line passes above
    assert direction(-1.0, 0.05, 5.0, 0.05, 0.0, 0.0) == 1.0  # clockwise: over the top
    assert direction(-1.0, -0.05, 5.0, -0.05, 0.0, 0.0) == -1.0
    # moving right above a circle of radius 1 is clockwise; a robot heading right keeps m = +1
    assert continued_direction(0.0, 1.0, 0.0, (0.0, 0.0, 1.0, 1.0, 0.0), 1.0) == 1.0
    assert continued_direction(0.0, 1.0, math.pi, (0.0, 0.0, 1.0, 1.0, 0.0), 1.0) == -1.0
    assert cycle_axes(0.1, 0.1, 0.1, False) == pytest.approx((0.2, 0.2), abs=1e-12)  # a circle: a + c
    assert cycle_axes(0.3, 0.1, 0.1, True) == (0.4, 0.4)


def _distance_to_ellipse(px, py, a, b):
    """Exact distance [m] of each point (px, py) outside the ellipse (a, b) at the origin (a >= b >= 0),
    by root finding on the foot point (Eberly's method: the root of
    ``(a x / (t + a^2))^2 + (b y / (t + b^2))^2 = 1`` for t > -b^2, bisected), a method apart from
    :func:`formation_lib.avoidance.enclosing_axes`'s support functions."""
    x, y = np.abs(px), np.abs(py)
    if b == 0.0:  # the segment [-a, a] x {0}
        return np.hypot(np.maximum(x - a, 0.0), y)
    lo = np.full_like(x, -b * b) + 1e-300
    hi = np.full_like(x, a * np.hypot(x, y).max() + a * a + 1.0)
    for _ in range(200):
        t = 0.5 * (lo + hi)
        f = (a * x / (t + a * a)) ** 2 + (b * y / (t + b * b)) ** 2 - 1.0
        lo, hi = np.where(f > 0, t, lo), np.where(f > 0, hi, t)
    t = 0.5 * (lo + hi)
    fx, fy = a * a * x / (t + a * a), b * b * y / (t + b * b)
    return np.hypot(x - fx, y - fy)


THIN = [(0.2, 0.01), (0.2, 0.0), (0.5, 0.005), (0.1, 0.001), (0.3, MIN_THICKNESS / 2)]


@pytest.mark.parametrize("seed", range(3))
def test_a_robot_on_the_cycle_keeps_the_margin_from_thin_and_flat_ellipses(seed):
    # aspect ratios up to 100, a segment (b = 0) and the least thickness: every point of the
    # cycle, sampled densely, lies at least c from the ellipse (exact distance by root finding)
    rng = np.random.default_rng(seed)
    shapes = THIN + [(a, a / rng.uniform(1.0, 100.0)) for a in rng.uniform(0.01, 0.5, 40)]
    t = np.linspace(0.0, 2.0 * np.pi, 4001)
    for a, b in shapes:
        c = float(rng.uniform(0.01, 0.2))
        A, B = cycle_axes(a, b, c, False)
        d = _distance_to_ellipse(A * np.cos(t), B * np.sin(t), a, b)
        assert d.min() >= c - 1e-9, (a, b, c, d.min() - c)
        # and it is the least such ellipse: it touches the offset curve (no slack beyond 0.1 mm)
        assert d.min() <= c + 1e-4, (a, b, c)
    # the old rule, c added to both semi-axes, cuts inside for a flat ellipse
    a, b, c = 0.2, 0.01, 0.095
    assert _distance_to_ellipse((a + c) * np.cos(t), (b + c) * np.sin(t), a, b).min() < c - 0.02


@pytest.mark.parametrize("seed", range(4))
def test_free_travel_is_where_the_disc_first_touches_a_point(seed):
    # against marching the disc along its heading in steps of 0.1 mm: the first step at which
    # the point lies within the radius (ahead, beside, behind, already touching)
    rng = np.random.default_rng(seed)
    step = 1e-4
    for _ in range(60):
        x, y, th = rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-np.pi, np.pi)
        px, py = rng.uniform(-0.5, 0.5, 2)
        radius = rng.uniform(0.02, 0.2)
        t = free_travel((x, y, th), px, py, radius)
        s = np.arange(0.0, 1.5, step)
        inside = np.hypot(px - x - s * np.cos(th), py - y - s * np.sin(th)) < radius
        if not inside.any():
            assert t == math.inf
        elif inside[0]:  # touching already: blocked if driving on brings it nearer, else free
            ahead = (px - x) * np.cos(th) + (py - y) * np.sin(th) > 0.0
            assert t == (0.0 if ahead else math.inf) or t < step  # (or on the rim)
        else:
            assert abs(t - s[np.argmax(inside)]) <= step, (t, s[np.argmax(inside)])


GUARD = 0.065 + BRAKE_MARGIN  # the disc the brake keeps off what it knows: R_R + its margin


def _known(points, readings=(), hull=False):
    """An object store holding ``points`` and a sample's ``readings`` of one robot; with
    ``hull``, the points are the object's hull, counter-clockwise (the store of one ellipse
    an object), else any points (of "many")."""
    objects = new_objects(1, 1, many=not hull)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    objects.stores.x[0, : len(pts)], objects.stores.y[0, : len(pts)] = pts[:, 0], pts[:, 1]
    objects.stores.n[0] = len(pts)
    ranges, hits = np.full(6, np.nan), np.zeros((6, 2))
    for j, (x, y) in enumerate(readings):
        ranges[j], hits[j] = 0.1, (x, y)
    return (ranges, hits, np.zeros((0, 2)), 0), objects


def test_the_brake_stops_short_of_every_point_the_robot_knows():
    # a wall of stored points across the way 0.2 m ahead: the robot's guarded disc may come to
    # 0.2 - GUARD; the same for a reading of the sample; behind or beside it, no brake
    wall = [(0.2, y) for y in np.linspace(-0.3, 0.3, 61)]
    hits, objects = _known(wall)
    for x in (-0.2, 0.0, 0.05, 0.1, 0.12, 0.15):
        travel = max(0.2 - GUARD - x, 0.0)
        v = braked_speed(0.4, (x, 0.0, 0.0), hits, objects, 0, GUARD)
        assert v == pytest.approx(min(0.4, travel / BRAKE_TIME), abs=1e-9), x
    for gap in (0.0, 0.01, 0.03, 0.2):
        hits, objects = _known([], readings=[(gap + GUARD, 0.0)])
        v = braked_speed(0.4, (0.0, 0.0, 0.0), hits, objects, 0, GUARD)
        assert v == pytest.approx(min(0.4, gap / BRAKE_TIME), abs=1e-9), gap
    hits, objects = _known([(-0.05, 0.0), (0.1, GUARD + 1e-3), (0.1, -GUARD - 1e-3)])
    assert braked_speed(0.4, (0.0, 0.0, 0.0), hits, objects, 0, GUARD) == 0.4


@pytest.mark.parametrize("seed", range(4))
def test_the_brake_knows_a_hulls_faces_between_its_corners(seed):
    # a store that keeps an object's hull knows its faces: against the hull's boundary sampled
    # every 0.5 mm (SciPy's hull of random points, an independent construction), a robot whose
    # guarded disc lies outside it may drive as far as the first sample point it would touch;
    # a 0.3 m face seen at its two ends stops it, which the same two points as a store of
    # "many" (no faces) do not
    ends = [(0.2, -0.15), (0.2, 0.15)]
    for hull, want in ((True, (0.2 - GUARD - 0.1) / BRAKE_TIME), (False, 0.4)):
        hits, objects = _known(ends, hull=hull)
        assert braked_speed(0.4, (0.1, 0.0, 0.0), hits, objects, 0, GUARD) == pytest.approx(want, abs=1e-9)
    rng = np.random.default_rng(seed)
    for _ in range(40):
        pts = rng.uniform(-0.15, 0.15, (int(rng.integers(2, 8)), 2)) * rng.uniform(0.1, 1.0, 2)
        corners = pts[ConvexHull(pts).vertices] if len(pts) > 2 else pts  # counter-clockwise
        ring = np.vstack([corners, corners[:1]])
        sides = zip(ring[:-1], ring[1:])
        dense = np.vstack([np.linspace(a, b, max(2, int(np.hypot(*(b - a)) / 5e-4) + 1)) for a, b in sides])
        angle, far = rng.uniform(-np.pi, np.pi), rng.uniform(0.3, 0.5)
        x, y = far * np.cos(angle), far * np.sin(angle)
        if np.min(np.hypot(dense[:, 0] - x, dense[:, 1] - y)) <= GUARD:
            continue
        th = math.atan2(-y, -x) + rng.uniform(-0.6, 0.6)  # about towards the object
        hits, objects = _known(corners, hull=True)
        got = known_travel((x, y, th), hits, objects, 0, GUARD)
        want = min(free_travel((x, y, th), px, py, GUARD) for px, py in dense)
        assert got == pytest.approx(want, abs=1e-3) if want < math.inf else got == math.inf, (got, want)


def test_a_robot_remembers_what_its_beams_turned_off():
    # a point read once is known to the brake while the robot stays within NEAR_REACH of it,
    # the leader's readings (within the gate of its estimate) are not kept, a point read again
    # adds nothing, and when NEAR_POINTS are kept the oldest goes
    sel, gate, leader = new_selection(2), 0.2, (5.0, 0.0)
    ranges, points = np.full(6, np.nan), np.zeros((6, 2))
    ranges[0], points[0] = 0.02, (0.1, 0.0)
    ranges[1], points[1] = 0.05, (5.1, 0.0)  # the leader's
    remember(1, (0.0, 0.0, 0.0), (ranges, points), leader, gate, sel)
    assert sel.near_n[1] == 1 and sel.near_n[0] == 0 and tuple(sel.near[1, 0]) == (0.1, 0.0)
    remember(1, (0.0, 0.0, 0.0), (ranges, points), leader, gate, sel)
    assert sel.near_n[1] == 1
    blind = np.full(6, np.nan)
    known = (blind, points, sel.near[1], sel.near_n[1])
    _, objects = _known([])
    assert braked_speed(0.4, (0.0, 0.0, 0.0), known, objects, 0, GUARD) == pytest.approx(
        (0.1 - GUARD) / BRAKE_TIME
    )
    remember(1, (NEAR_REACH + 0.1 + 1e-6, 0.0, 0.0), (blind, points), leader, gate, sel)
    assert sel.near_n[1] == 0
    for q in range(NEAR_POINTS + 3):
        ranges, points = np.full(6, np.nan), np.zeros((6, 2))
        ranges[0], points[0] = 0.02, (0.0, 0.004 * (q - 40))
        remember(0, (0.0, 0.0, 0.0), (ranges, points), leader, gate, sel)
    assert sel.near_n[0] == NEAR_POINTS and sel.near[0, 0, 1] == pytest.approx(0.004 * (3 - 40))


@pytest.mark.parametrize("seed", range(3))
def test_free_heading_is_the_nearest_free_one(seed):
    # against trying every heading of the grid: the heading returned is free and none nearer
    # the asked one is; a free asked heading is kept
    rng = np.random.default_rng(seed)
    for _ in range(20):
        pts = rng.uniform(-0.3, 0.3, (int(rng.integers(1, 40)), 2))
        hits, objects = _known(pts)
        pose, asked = (0.0, 0.0, 0.0), rng.uniform(-np.pi, np.pi)
        got = free_heading(pose, asked, hits, objects, 0, GUARD)

        def travel(h, pts=pts):
            return min((free_travel((0.0, 0.0, h), px, py, GUARD) for px, py in pts), default=math.inf)

        if travel(asked) >= FREE_TRAVEL:
            assert got == asked
            continue
        offsets = [side * q * HEADING_STEP for q in range(1, 19) for side in (1.0, -1.0)]
        free = [o for o in offsets if travel(asked + o) >= FREE_TRAVEL]
        if not free:
            assert got == asked
            continue
        assert travel(got) >= FREE_TRAVEL
        turned = abs(math.remainder(got - asked, 2 * math.pi))
        assert turned == pytest.approx(abs(free[0]), abs=1e-9)


def test_turning_speed_leaves_the_wheels_room_to_turn():
    b, w_max = 0.0916, 0.405
    for omega in (0.0, 2.0, 8.0, 9.0):
        v = turning_speed(0.4, omega, b, w_max)
        assert 0.0 <= v <= 0.4
        assert v + 0.5 * abs(omega) * b <= w_max + 1e-12 or v == 0.0


def test_an_obstacle_out_of_reach_leaves_the_paper_run_as_it_is():
    sc = scenarios.paper("cooperative", duration=12.0)
    free = simulate(sc)
    far = simulate(sc.replace(world=World((Circle(40.0, 40.0, 0.1),))))
    for name in ("pose", "estimate", "d_S", "omega", "ellipse", "hits"):
        assert np.array_equal(getattr(free, name), getattr(far, name), equal_nan=True), name
    assert (far.controller == 0).all() and far.mislabelled.sum() == 0
    assert np.isinf(free.clearance).all() and free.detected is None
    assert len(far.detected.ellipses[0]) == 0


def _cluttered(seed, count=10):
    base = scenarios.paper("cooperative", seed=seed)
    keep = np.vstack([leader_motion(base).pose[::20, :2], np.asarray(base.initial_poses)[:, :2]])
    world = random_world(
        seed, count, region=(-0.8, -0.8, 2.2, 2.0), size=(0.03, 0.1), keep_clear=KeepClear(keep, 0.3)
    )
    return base.replace(world=world)


WORLDS = 40


@pytest.fixture(scope="module")
def cluttered_runs():
    return [simulate(_cluttered(seed), warn=False) for seed in range(WORLDS)]


def test_avoidance_keeps_the_formation_clear_in_random_worlds(cluttered_runs):
    # measured: 40 of 40 worlds free of any obstacle overlap, the smallest clearance 8.7 mm
    free = [not (r.collision & 4).any() for r in cluttered_runs]
    assert np.mean(free) >= 0.95
    assert min(r.clearance.min() for r in cluttered_runs) > -0.02  # at worst a graze
    # the formation re-forms: median final distance error (measured 0.5 mm)
    assert np.median([r.d_S[-1].max() for r in cluttered_runs]) < 0.005
    # obstacles kept 0.3 m from the leader's path are never taken for the leader, nor it for them
    assert sum(int(r.mislabelled.sum()) for r in cluttered_runs) == 0
    # and in most worlds a robot avoided something: the worlds are cluttered where they drive (65 %)
    assert np.mean([(r.controller == 1).any() for r in cluttered_runs]) > 0.5


def test_every_obstacle_struck_becomes_an_object(cluttered_runs):
    # every obstacle hit by more than 20 beams lies within reach of an object's ellipse: its
    # body comes within the ellipse's semi-major axis plus the gap of that ellipse's centre
    # (obstacles closer than the gap to each other are one object, by design)
    for r in cluttered_runs:
        order = obstacle_order(r.scenario.world)
        ell = r.detected.ellipses[0]
        gap = r.scenario.avoidance.gap
        for q in np.flatnonzero(r.detected.struck > 20):
            shape = r.scenario.world.obstacles[order[q]]
            assert np.any(shape.distance(ell[:, :2]) <= ell[:, 2] + gap)


def test_a_collision_with_an_obstacle_is_named():
    sc = scenarios.paper("exact", duration=1.0)
    x, y, _ = sc.initial_poses[0]  # a post where robot 1 starts
    with pytest.warns(CollisionWarning, match="robot 1 overlaps an obstacle"):
        r = simulate(sc.replace(world=World((Circle(x, y, 0.05),))))
    assert r.collisions().query("other == 'obstacle'").first_t.iloc[0] == 0.0


def test_a_cluttered_run_is_logged_with_its_world(tmp_path):
    from formation_lib.logs import load_log, write_log
    from formation_lib.parameters import Scenario

    sc = _cluttered(3).replace(duration=4.0, avoidance=AvoidanceParams(cycle="circular", ellipses="many"))
    assert Scenario.from_dict(sc.to_dict()) == sc
    r = simulate(sc, warn=False)
    frame = r.to_dataframe()
    back = load_log(write_log(frame, sc, tmp_path / "run.csv"))
    assert back.scenario == sc
    for column in ("clearance", "controller", "cycle_A", "spin", "mislabelled"):
        assert np.array_equal(back.frame[column].to_numpy(), frame[column].to_numpy(), equal_nan=True), column


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: AvoidanceParams(margin=-0.01), r"^margin must be >= 0"),
        (lambda: AvoidanceParams(thickness=2e6), r"^thickness must be in \[0, 1e\+06\], got 2000000\.0$"),
        (lambda: AvoidanceParams(thickness=-0.01), r"^thickness must be in \[0, "),
        (lambda: AvoidanceParams(thickness=float("nan")), r"^thickness must be a finite number"),
        (
            lambda: random_world(0, 65, region=(0, 0, 1, 1)),
            r"^count must be at most MAX_OBSTACLES = 64 \(every beam is cast",
        ),
    ],
)
def test_bad_avoidance_input_is_one_line_naming_the_parameter(call, message):
    with pytest.raises(ValueError, match=message) as err:
        call()
    assert "\n" not in str(err.value)


def test_wilson_interval_names_its_parameters():
    from formation_lib.intervals import wilson

    with pytest.raises(ValueError, match="^successes must be"):
        wilson(5, 4)
    with pytest.raises(ValueError, match="^n must be"):
        wilson(0, 0)
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and 0.25 < hi < 0.35
    assert wilson(10, 10)[1] == 1.0
