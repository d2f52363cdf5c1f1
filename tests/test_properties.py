"""Properties of the heuristic ellipse (section IV-A) for arbitrary point sets, with Hypothesis.

The strategies draw small sets of every awkward kind: spread out, near-collinear and exactly
collinear, with duplicated points, in tight clusters, mirror-symmetric, all coincident; at
scales from micrometres to kilometres and far from the origin. The number of examples is set
by the Hypothesis profile (tests/conftest.py): 400 per property in CI.
"""

from fractions import Fraction

import numpy as np
from hypothesis import assume, example, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from oracle import exact_hull_vertices, heuristic_all_pairs

from formation_lib import heuristic_ellipse
from formation_lib.ellipse import TIE_RTOL, chirality, farthest_pair
from formation_lib.hull import hull_of, orientation, still_the_hull

KINDS = ("spread", "near-collinear", "collinear", "duplicated", "clustered", "mirror", "coincident")


# Coordinates in [-1, 1], zero or of magnitude >= 1e-30: smaller ones underflow when squared
# (in a distance or the hull's orientation test), far below any length a robot measures.
coordinates = st.floats(-1.0, 1.0).map(lambda x: 0.0 if abs(x) < 1e-30 else x)


@st.composite
def unit_sets(draw, kinds=KINDS, min_size=3, max_size=40):
    """A point set of size about 1 around the origin, of one of the awkward kinds."""
    n = draw(st.integers(min_size, max_size))
    p = draw(arrays(np.float64, (n, 2), elements=coordinates))
    kind = draw(st.sampled_from(kinds))
    if kind in ("near-collinear", "collinear"):
        theta = draw(st.floats(-np.pi, np.pi))
        width = 0.0 if kind == "collinear" else draw(st.sampled_from([1e-12, 1e-9, 1e-6, 1e-3]))
        u, v = p[:, 0], p[:, 1] * width
        p = np.column_stack([u * np.cos(theta) - v * np.sin(theta), u * np.sin(theta) + v * np.cos(theta)])
    elif kind == "duplicated":
        p = p[draw(st.lists(st.integers(0, n - 1), min_size=n, max_size=n))]
    elif kind == "clustered":
        k = draw(st.integers(1, 3))
        centres = draw(arrays(np.float64, (k, 2), elements=coordinates))
        spread = draw(st.sampled_from([1e-9, 1e-6, 1e-3]))
        p = centres[np.arange(n) % k] + spread * p
    elif kind == "mirror":  # the set and its reflection about a line through the origin
        theta = draw(st.floats(-np.pi, np.pi))
        c, s = np.cos(2 * theta), np.sin(2 * theta)
        p = np.vstack([p, p @ np.array([[c, s], [s, -c]])])
    elif kind == "coincident":
        p = np.repeat(p[:1], n, axis=0)
    return p


@st.composite
def placed_sets(draw, kinds=KINDS):
    """A unit set scaled by 1e-6 .. 1e3 and moved up to 1e6 m from the origin."""
    p = draw(unit_sets(kinds))
    scale = 10.0 ** draw(st.integers(-6, 3))
    offset = np.array(draw(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6))))
    return p * scale + draw(st.sampled_from([0.0, 1.0])) * offset


rigid_motions = st.tuples(
    st.floats(-np.pi, np.pi), st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)
)  # (angle [rad], tx [m], ty [m])


def move(points, motion):
    angle, tx, ty = motion
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, s], [-s, c]]) + [tx, ty]


def pair_gap(points):
    """Relative gap between the largest distance and the next one of a different pair of points."""
    u = np.unique(points, axis=0)
    d = np.hypot(*(u[:, None] - u[None]).transpose(2, 0, 1))[np.triu_indices(len(u), 1)]
    d = np.sort(d)[::-1]
    return 1.0 if len(d) < 2 else (d[0] - d[1]) / d[0]


def axes_coordinates(points):
    """(|x'|, |y'|) of every point in the frame of eq. (21) of the farthest pair, and a_1."""
    i, j = farthest_pair(points)
    if i == j:
        return np.zeros(len(points)), np.zeros(len(points)), 0.0
    e = points[j] - points[i]
    a1 = np.hypot(*e) / 2
    e = e / (2 * a1)
    rel = points - 0.5 * (points[i] + points[j])
    return np.abs(e[0] * rel[:, 0] + e[1] * rel[:, 1]), np.abs(-e[1] * rel[:, 0] + e[0] * rel[:, 1]), a1


def well_posed(points, reach):
    """Whether the ellipse of ``points`` is a well-conditioned function of them.

    The set's extent is resolved by its coordinates (moved up to ``reach`` from the origin);
    no point is near the threshold eps = 1e-9 of |y'| (collinear points are exactly so); and
    no off-axis point is next to an end of the farthest pair, where b_i of eq. (20) grows as
    1 / sqrt(a_1 - |x'|) and a rounding of the coordinates changes it at will.
    """
    extent = np.ptp(points, axis=0).max()
    x, y, a1 = axes_coordinates(points)
    resolved = extent == 0.0 or extent > 1e-6 * (np.abs(points).max() + reach)
    off = y > 1e-8
    return bool(resolved and np.all(off | (y < 1e-10)) and np.all(a1 - x[off] > 1e-3 * a1))


def same_axis(angle_a, angle_b):
    """How far apart two axis directions are, as lines (modulo pi) [rad]."""
    return abs((angle_a - angle_b + np.pi / 2) % np.pi - np.pi / 2)


@given(placed_sets(), st.sampled_from([1e-12, 1e-9, 1e-6, 1e-3]))
def test_encloses_every_point(points, eps):
    """Sec. IV-A: "the ellipse will enclose all points without regard of the object shape"."""
    e = heuristic_ellipse(points, eps)
    assert e.contains(points, tol=eps).all(), e.distance_outside(points).max()
    # and it is no larger than the heuristic allows: a_1 = d_max / 2 (widened by at most the
    # tie tolerance for a tied pair), b_i <= sqrt(3) a_1
    d_max = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1)).max()
    assert e.b <= e.a <= np.sqrt(3) * d_max / 2 * (1 + 2 * TIE_RTOL)
    assert e.a >= d_max / 2 * (1 - 1e-12)


@given(placed_sets(), st.randoms(use_true_random=False))
def test_same_ellipse_for_any_order(points, rnd):
    order = list(range(len(points)))
    rnd.shuffle(order)
    assert heuristic_ellipse(points[order]) == heuristic_ellipse(points)


def assert_moved(e, moved, motion, size):
    angle, tx, ty = motion
    c, s = np.cos(angle), np.sin(angle)
    h, k = e.center
    tol = 1e-9 * size
    assert np.allclose(moved.center, (c * h - s * k + tx, s * h + c * k + ty), rtol=0, atol=tol + 1e-12)
    assert abs(moved.a - e.a) <= tol and abs(moved.b - e.b) <= tol
    if e.a - e.b > 1e-6 * size:  # the major axis is defined
        assert same_axis(moved.angle, e.angle + angle) <= 1e-9


@given(unit_sets(), rigid_motions)
def test_rigid_motion_moves_the_ellipse_rigidly(points, motion):
    """Without near-ties of the farthest pair (relative gap > 1e-6), for well-posed sets."""
    assume(pair_gap(points) > 1e-6 and well_posed(points, reach=np.hypot(*motion[1:])))
    e, moved = heuristic_ellipse(points), heuristic_ellipse(move(points, motion))
    assert_moved(e, moved, motion, size=2 * e.a + 1.0)


@given(unit_sets(kinds=("mirror",)), rigid_motions)
def test_mirror_symmetric_sets_move_rigidly_too(points, motion):
    """Exact ties between mirror-image pairs are split by a frame-free rule (ellipse.py, "Ties").

    Sets are kept where that rule decides: one pair of mirror-image candidates at the top,
    every other pair shorter by a relative 1e-6, and chiralities that differ by 1e-6 d_max.
    """
    assume(well_posed(points, reach=np.hypot(*motion[1:])))
    u = np.unique(points, axis=0)
    ii, jj = np.triu_indices(len(u), 1)
    d = np.hypot(*(u[ii] - u[jj]).T)
    top = np.argsort(d)[::-1][:3]
    assume(len(d) >= 3 and d[top[2]] < (1 - 1e-6) * d[top[0]])
    x, y = np.ascontiguousarray(u[:, 0]), np.ascontiguousarray(u[:, 1])
    chi = [chirality(x, y, len(u), ii[k], jj[k]) for k in top[:2]]
    assume(abs(chi[0] - chi[1]) > 1e-6 * d[top[0]])
    e, moved = heuristic_ellipse(points), heuristic_ellipse(move(points, motion))
    assert_moved(e, moved, motion, size=2 * e.a + 1.0)


@given(unit_sets(), st.floats(1e-3, 1e3))
def test_scaling_scales_the_ellipse(points, factor):
    """Scaling the points (and eps with them) scales the ellipse; the axis stays."""
    assume(pair_gap(points) > 1e-6 and well_posed(points, reach=0.0))
    e, scaled = heuristic_ellipse(points), heuristic_ellipse(points * factor, 1e-9 * factor)
    tol = 1e-12 * factor * (2 * e.a + 1.0)
    assert np.allclose(scaled.center, np.multiply(e.center, factor), rtol=1e-12, atol=tol)
    assert np.isclose(scaled.a, e.a * factor, rtol=1e-9, atol=tol)
    assert np.isclose(scaled.b, e.b * factor, rtol=1e-9, atol=tol)
    if e.a - e.b > 1e-6 * e.a:
        assert same_axis(scaled.angle, e.angle) <= 1e-9


# A point one ulp from a hull vertex, on the hull's edge: tied with it, and the rule's lengths
# (hypot) round alike, so a rule fed all pairs took it (the oracle now pairs hull vertices).
ULP_FROM_A_VERTEX = np.array([[0.0, 0.75], [1.0 - 2.0**-53, 0.0]] + [[0.0, 0.0]] * 10 + [[1.0, 0.0]])
# A thin triangle whose vertex (0, 1) the hull dropped when its cross product rounded to zero.
THIN_TRIANGLE = np.array([[0.0, 1.0], [0.6875, -0.5071427452254679], [0.0, 1.0 - 2.0**-53]])
# Points next to an end of the pair, off its axis: their b_i all meet the floor of b_ratio
# (sqrt(3) a_1, to rounding), and (0, 3.4375e-10), inside an edge, rounds an ulp above.
AT_THE_FLOOR = np.array([[0.0, 0.0], [0.875, 0.0], [0.0, 3.4375000000000003e-10], [0.0, 1e-9]])


@given(placed_sets(), st.sampled_from([1e-12, 1e-9, 1e-6]))
@example(ULP_FROM_A_VERTEX, 1e-12)
@example(THIN_TRIANGLE, 1e-12)
@example(AT_THE_FLOOR, 1e-12)
def test_hull_and_calipers_give_the_all_pairs_ellipse(points, eps):
    """heuristic_ellipse takes the convex hull and rotating calipers; its ellipse is the one of
    all pairs (the oracle), bit for bit: the same pair, and the largest b_i on the hull.

    Both choose among the tied pairs of the exact hull's vertices and take the largest b_i
    of those vertices (the library's hull by an exact orientation test, the oracle's in
    rational arithmetic), so sets with points a few ulps apart, or a point inside an edge
    whose b_i rounds above the vertices' (tests/oracle.py), agree too.
    """
    assert heuristic_ellipse(points, eps) == heuristic_all_pairs(points, eps)


@given(st.lists(coordinates, min_size=6, max_size=6), st.integers(0, 2))
def test_orientation_is_exact(c, near):
    """The hull's orientation test has the sign of the exact cross product, also for points
    collinear or nearly so (the third point on the line of the first two, or an ulp off it;
    exact for products above the underflow, as for the ``coordinates``)."""
    ox, oy, ax, ay, qx, qy = c
    if near:
        t = c[4]
        qx, qy = ox + t * (ax - ox), oy + t * (ay - oy)
        qx = np.nextafter(qx, np.inf) if near == 2 and abs(qx) >= 1e-30 else qx
    f = [Fraction(v) for v in (ox, oy, ax, ay, qx, qy)]
    exact = (f[2] - f[0]) * (f[5] - f[1]) - (f[3] - f[1]) * (f[4] - f[0])
    assert orientation(ox, oy, ax, ay, qx, qy) == (exact > 0) - (exact < 0)


# --------------------------------------------------------------------------- the hull kept as it is


def _lex_max(h):
    return max(range(len(h)), key=lambda i: (h[i, 0], h[i, 1]))


@given(
    unit_sets(kinds=("spread", "near-collinear", "clustered", "mirror"), min_size=3),
    st.floats(-np.pi, np.pi),
    st.tuples(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0)),
    st.lists(
        st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 1.0)), min_size=1, max_size=8
    ),
    st.floats(0.0, 0.3),
)
def test_a_hull_kept_as_it_is_is_the_hull_of_the_union(points, angle, shift, weights, outward):
    """``hull.still_the_hull`` may skip the union and the chain only where the chain would
    return the carried hull unchanged; checked against the chain itself and against the
    oracle's hull in rational arithmetic (a different method)."""
    hull = hull_of(points)
    assume(len(hull) >= 3)
    c, s = np.cos(angle), np.sin(angle)  # carried with a rigid motion: rounding may flatten a corner
    moved = np.column_stack(
        [c * hull[:, 0] - s * hull[:, 1] + shift[0], s * hull[:, 0] + c * hull[:, 1] + shift[1]]
    )
    new = []
    for a, b, w in weights:  # near or on the hull's triangles from vertex 0, some pushed outwards
        i = 1 + int(a * (len(moved) - 2)) % (len(moved) - 2)
        p = (1 - b) * moved[i] + b * moved[i + 1]
        new.append(moved[0] + (w * (1 + outward)) * (p - moved[0]))
    new = np.asarray(new)
    split = _lex_max(hull)
    kept = still_the_hull(
        moved[:, 0].copy(),
        moved[:, 1].copy(),
        len(moved),
        split,
        new[:, 0].copy(),
        new[:, 1].copy(),
        len(new),
    )
    if kept:
        union = np.vstack([moved, new])
        assert np.array_equal(hull_of(union), moved)  # the chain's own answer, vertex for vertex
        vertex = exact_hull_vertices(union)
        assert vertex[: len(moved)].all() and not vertex[len(moved) :].any()


def test_the_hull_is_kept_only_when_nothing_can_change_it():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])  # CCW from the smallest
    x, y = square[:, 0].copy(), square[:, 1].copy()
    inside = np.array([0.5, 0.25]), np.array([0.5, 0.75])
    assert still_the_hull(x, y, 4, 2, *inside, 2)
    assert not still_the_hull(x, y, 4, 2, np.array([0.5, 1.5]), np.array([0.5, 0.5]), 2)  # one outside
    assert not still_the_hull(x, y, 4, 2, np.array([0.5]), np.array([0.0]), 1)  # on an edge
    assert not still_the_hull(x, y, 4, 2, np.array([1.0]), np.array([1.0]), 1)  # a vertex again
    assert not still_the_hull(x, y, 4, 1, *inside, 2)  # the lower chain does not end at the largest
    assert not still_the_hull(np.roll(x, 1), np.roll(y, 1), 4, 3, *inside, 2)  # vertex 0 not the smallest
    flat = np.array([0.0, 1.0, 1.0, 1.0, 0.0]), np.array([0.0, 0.0, 0.5, 1.0, 1.0])  # a straight corner
    assert not still_the_hull(*flat, 5, 3, np.array([0.5]), np.array([0.5]), 1)
    assert not still_the_hull(x[:2], y[:2], 2, 1, np.array([0.5]), np.array([0.0]), 1)  # no polygon
