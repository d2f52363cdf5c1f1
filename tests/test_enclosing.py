"""The enclosing methods of formation_lib.enclosing: enclosure, minimality, hull flags, use in the loop."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from formation_lib import DetectionParams, scenarios, simulate
from formation_lib.enclosing import (
    METHODS,
    consensus_mask,
    get_method,
    mvee,
    pca_ellipse,
    smallest_enclosing_circle,
)

ENCLOSING = ("heuristic", "mvee", "circle")  # the methods that promise to enclose every point

clouds = arrays(
    float,
    st.tuples(st.integers(3, 40), st.just(2)),
    elements=st.floats(-1.0, 1.0, allow_nan=False, width=32),
).filter(lambda p: np.ptp(p, axis=0).min() > 1e-3)  # not (nearly) collinear along an axis


@settings(max_examples=60, deadline=None)
@given(clouds)
def test_enclosing_methods_enclose_every_point(points):
    for name in ENCLOSING:
        e = get_method(name).fit(points, 1e-9)
        assert e.contains(points, tol=1e-7).all(), name


@settings(max_examples=60, deadline=None)
@given(clouds)
def test_mvee_is_the_smallest_enclosing_ellipse(points):
    area = mvee(points).area
    for name in ("heuristic", "circle"):
        assert area <= get_method(name).fit(points, 1e-9).area * (1 + 1e-5), name


def cross(u, v):
    return u[0] * v[1] - u[1] * v[0]


triangles = arrays(float, (3, 2), elements=st.floats(-1.0, 1.0, allow_nan=False, width=32)).filter(
    lambda t: abs(cross(t[1] - t[0], t[2] - t[0])) > 1e-3  # not (nearly) degenerate
)
small_clouds = arrays(
    float, st.tuples(st.integers(3, 12), st.just(2)), elements=st.floats(-1.0, 1.0, allow_nan=False, width=32)
)


@settings(max_examples=60, deadline=None)
@given(triangles, st.integers(0, 30), st.integers(0, 2**32 - 1))
@example(np.array([[0.75, 0.078125], [0.0, 0.0], [0.0, 1.0]]), 30, 0)  # a corner repeated 30 times
def test_mvee_of_a_triangle_is_its_steiner_ellipse(tri, extra, seed):
    """An independent answer: the MVEE of a triangle (and of any points inside it, repeated or
    not) is its Steiner circumellipse, centred at the centroid, of area 4 pi / (3 sqrt 3) times
    the triangle's. Found by the dev profile: corners repeated many times, where the MVEE's
    centre once strayed by 2e-4."""
    rng = np.random.default_rng(seed)
    w = rng.dirichlet(np.ones(3), extra)
    points = np.vstack([tri, w @ tri, tri[rng.integers(0, 3, extra)]])
    e = mvee(points)
    area = 0.5 * abs(cross(tri[1] - tri[0], tri[2] - tri[0]))
    assert np.allclose(e.center, tri.mean(axis=0), atol=1e-7)
    assert np.isclose(e.area, 4 * np.pi / (3 * np.sqrt(3)) * area, rtol=1e-6)


@settings(max_examples=60, deadline=None)
@given(small_clouds)
def test_smallest_circle_is_the_smallest_of_all_pair_and_triple_circles(points):
    """An independent answer: the smallest circle through two or three of the points that
    contains them all (every pair and triple tried)."""
    c = smallest_enclosing_circle(points)
    best = np.inf
    n = len(points)
    for i in range(n):
        for j in range(i + 1, n):
            for k in [None, *range(j + 1, n)]:
                if k is None:
                    centre = 0.5 * (points[i] + points[j])
                else:
                    u, v = points[j] - points[i], points[k] - points[i]
                    d = 2 * cross(u, v)
                    if abs(d) < 1e-12:
                        continue
                    uu, vv = u @ u, v @ v
                    centre = points[i] + np.array([v[1] * uu - u[1] * vv, u[0] * vv - v[0] * uu]) / d
                r = np.hypot(*(points - centre).T).max()
                best = min(best, r)
    assert c.a <= best * (1 + 1e-9) + 1e-12 and c.a >= best * (1 - 1e-9) - 1e-12


def test_methods_that_use_interior_points_are_flagged():
    # Interior points move the mean (pca) and confirm a corner (consensus): not hull-invariant.
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    inner = np.vstack([square, np.full((20, 2), 0.2)])
    assert not METHODS["pca"].hull_invariant
    assert not np.allclose(pca_ellipse(inner).center, pca_ellipse(square).center)
    corner = np.vstack([np.full((5, 2), 0.005), [[0.5, 0.5]], np.full((5, 2), 0.905)])
    assert not METHODS["consensus"].hull_invariant
    assert consensus_mask(corner).tolist() == [True] * 5 + [False] + [True] * 5


def test_known_answers():
    # the MVEE of a rectangle's corners is the ellipse through them with the same axes ratio
    w, h = 2.0, 0.5
    corners = np.array([[w, h], [-w, h], [-w, -h], [w, -h]])
    e = mvee(corners)
    assert np.allclose(e.center, 0.0, atol=1e-9)
    assert np.isclose(e.a, w * np.sqrt(2), rtol=1e-5) and np.isclose(e.b, h * np.sqrt(2), rtol=1e-5)
    # the smallest circle of an obtuse triangle has its longest side as diameter
    c = smallest_enclosing_circle(np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 0.2]]))
    assert np.allclose(c.center, 0.0, atol=1e-12) and np.isclose(c.a, 1.0)
    # the PCA ellipse of a uniformly filled ellipse is that ellipse (PCA_SIGMAS = 2)
    rng = np.random.default_rng(0)
    r, t = np.sqrt(rng.random(200_000)), rng.uniform(0, 2 * np.pi, 200_000)
    p = pca_ellipse(np.column_stack([0.3 * r * np.cos(t), 0.1 * r * np.sin(t)]))
    assert np.isclose(p.a, 0.3, rtol=0.01) and np.isclose(p.b, 0.1, rtol=0.01)


def test_degenerate_sets():
    line = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]])
    e = mvee(line)
    assert e.b == 0.0 and np.isclose(e.a, np.sqrt(18) / 2) and e.contains(line, 1e-9).all()
    same = np.ones((4, 2))
    for name in ENCLOSING:
        assert get_method(name).fit(same, 1e-9).a == 0.0, name


def test_one_outlier_moves_the_heuristic_not_the_consensus():
    rng = np.random.default_rng(3)
    side = rng.uniform(-0.065, 0.065, 400)
    body = np.column_stack([side, np.full(400, -0.065)])  # a flank seen many times
    body = np.vstack([body, np.column_stack([np.full(400, -0.065), side])])
    with_outlier = np.vstack([body, [[0.25, 0.2]]])
    shift = lambda name: np.hypot(  # noqa: E731
        *np.subtract(get_method(name).fit(with_outlier, 1e-9).center, get_method(name).fit(body, 1e-9).center)
    )
    assert shift("heuristic") > 0.05  # 5 cm: one point ruins the enclosing ellipse
    assert shift("consensus") < 1e-12  # the lone point is not confirmed


def test_unknown_method_is_named():
    with pytest.raises(ValueError, match="method must be one of 'heuristic'"):
        DetectionParams(method="ransac")


@pytest.mark.parametrize("name", sorted(METHODS))
def test_every_method_is_selectable_as_the_detector(name):
    r = simulate(
        scenarios.paper("cooperative", duration=2.0, detection=DetectionParams(method=name)), warn=False
    )
    found = np.isfinite(r.ellipse[..., 0])
    assert found[-1].all()  # it detected
    assert np.isfinite(r.estimate[found[:, 0]]).all()
    assert r.estimate_error[-1].max() < 0.1  # within 10 cm of the leader after 2 s
