import numpy as np
import pytest
from oracle import farthest_pair_all_pairs, heuristic_all_pairs

from formation_lib import Ellipse, heuristic_ellipse
from formation_lib.detection import PointStore
from formation_lib.ellipse import farthest_pair
from formation_lib.hull import convex_hull


def test_square_corners_give_the_circumscribed_circle():
    sq = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * 0.065
    e = heuristic_ellipse(sq)
    assert np.allclose(e.center, 0.0)
    assert np.isclose(e.a, 0.065 * np.sqrt(2)) and np.isclose(e.b, e.a)
    assert e.contains(sq).all()


def test_worked_example_eqs_20_to_22():
    pts = np.array([[-2.0, 0.0], [2.0, 0.0], [0.0, 1.0], [1.0, 0.5]])
    e = heuristic_ellipse(pts)
    assert np.allclose(e.center, [0.0, 0.0]) and np.isclose(e.angle, 0.0)
    b_1 = 1.0  # (0, 1) is on the minor axis
    b_2 = 0.5 / np.sqrt(1 - 0.25 / 4)
    assert np.isclose(e.a, 2.0) and np.isclose(e.b, max(b_1, b_2))


def test_second_axis_can_be_the_major_one():
    pts = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.5]])
    e = heuristic_ellipse(pts)
    assert np.isclose(e.a, 1.5) and np.isclose(e.b, 1.0)  # a2 > a1: eq. (22) swaps them
    assert np.isclose(abs(e.angle), np.pi / 2)
    assert e.contains(pts).all()


@pytest.mark.parametrize("seed", range(20))
def test_encloses_random_sets(seed):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(rng.integers(3, 300), 2)) * rng.uniform(0.01, 10, 2) + rng.uniform(-100, 100, 2)
    e = heuristic_ellipse(pts)
    assert e.contains(pts).all()
    assert e.b <= e.a <= np.sqrt(2) * np.ptp(pts, axis=0).max()


@pytest.mark.parametrize("seed", range(20))
def test_hull_and_calipers_give_the_all_pairs_ellipse(seed):
    rng = np.random.default_rng(100 + seed)
    pts = rng.uniform(-1, 1, size=(rng.integers(3, 500), 2))
    assert farthest_pair(pts) == farthest_pair_all_pairs(pts)
    assert heuristic_ellipse(pts) == heuristic_all_pairs(pts)  # the same pair: the same bits


def test_hull_keeps_a_vertex_whose_cross_product_rounds_to_zero():
    """(0, 1) and (0, 1 - 2^-53) are both vertices of this thin triangle, and (0, 1) ends its
    farthest pair; a floating-point cross product of the upper chain rounds to 0 there."""
    tri = np.array([[0.0, 1.0], [0.6875, -0.5071427452254679], [0.0, 1.0 - 2.0**-53]])
    assert len(convex_hull(tri)) == 3
    assert farthest_pair(tri) == farthest_pair_all_pairs(tri) == (0, 1)


def test_degenerate_results_are_documented():
    line = np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5], [0.25, 0.25]])
    e = heuristic_ellipse(line)
    assert e.b == 0.0 and np.isclose(e.a, np.sqrt(2) / 2) and e.contains(line).all()
    same = np.ones((5, 2))
    e = heuristic_ellipse(same)
    assert e.a == 0.0 and e.b == 0.0 and e.center == (1.0, 1.0) and e.contains(same).all()


@pytest.mark.parametrize(
    "points, match",
    [
        (np.zeros((2, 2)), "at least 3 points"),
        (np.array([[0, 0], [1, np.nan], [2, 2]]), "NaN or inf"),
        (np.array([[0, 0], [1, np.inf], [2, 2]]), "NaN or inf"),
        (np.zeros((4, 3)), r"shape \(n, 2\)"),
        ("abc", "points"),
    ],
)
def test_bad_points_raise(points, match):
    with pytest.raises(ValueError, match=match):
        heuristic_ellipse(points)


def test_bad_eps_and_ellipse_fields_raise():
    with pytest.raises(ValueError, match="eps"):
        heuristic_ellipse(np.eye(3)[:, :2], eps=0.0)
    with pytest.raises(ValueError, match="a must be >= b"):
        Ellipse(center=(0, 0), a=1.0, b=2.0, angle=0.0)


def test_order_of_points_does_not_matter():
    rng = np.random.default_rng(7)
    sq = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [0.2, 1], [1, -0.3]], dtype=float)
    ref = heuristic_ellipse(sq)  # two diagonals tie for the farthest pair
    for _ in range(10):
        e = heuristic_ellipse(sq[rng.permutation(len(sq))])
        assert e == ref
    rev = sq[::-1]
    i, j = farthest_pair(rev)  # the same pair of points, at the reversed indices
    assert {tuple(rev[i]), tuple(rev[j])} == {tuple(sq[k]) for k in farthest_pair(sq)}


def test_contains_measures_distance():
    e = Ellipse(center=(0.0, 0.0), a=2.0, b=1.0, angle=0.0)
    assert np.allclose(e.distance_outside(np.array([[3.0, 0.0], [0.0, 1.5], [0.5, 0.5]])), [1.0, 0.5, 0.0])
    assert not e.contains(np.array([[2.0 + 1e-6, 0.0]])).any()
    assert e.contains(np.array([[2.0 + 1e-6, 0.0]]), tol=1e-5).all()


def test_store_carries_points_with_the_leader():
    store = PointStore("sequential")
    body = np.array([[0.065, 0.0], [0.0, 0.065], [-0.065, 0.0], [0.0, -0.065]])
    store.add(body[:3])
    center = np.zeros(2)
    # rotate the leader by 0.1 rad about its (correctly estimated) centre and move it 1 cm
    store.carry(center, (0.01, 0.0), 0.1)
    c, s = np.cos(0.1), np.sin(0.1)
    moved = body[:3] @ np.array([[c, s], [-s, c]]) + [0.01, 0.0]
    assert np.allclose(np.sort(store.points, axis=0), np.sort(moved, axis=0))
    assert store.ready and store.n_points == 3


def test_current_memory_keeps_only_the_last_sample():
    store = PointStore("current")
    store.add(np.array([[0, 0], [1, 0], [0, 1]], dtype=float))
    assert store.ready
    store.add(np.array([[5, 5], [np.nan, np.nan]]))
    assert store.n_points == 1 and not store.ready
