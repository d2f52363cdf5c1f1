"""The enclosing methods of formation_lib.enclosing: enclosure, minimality, hull flags, use in the loop."""

import numpy as np
import pytest
from hypothesis import given, settings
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
from formation_lib.hull import convex_hull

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


@settings(max_examples=40, deadline=None)
@given(clouds)
def test_hull_invariant_methods_depend_on_the_hull_only(points):
    hull = convex_hull(points)
    for name, method in METHODS.items():
        if method.hull_invariant:
            a, b = method.fit(points, 1e-9), method.fit(hull, 1e-9)
            assert np.allclose(a.center, b.center, atol=1e-7), name
            assert np.isclose(a.area, b.area, rtol=1e-5, atol=1e-12), name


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
