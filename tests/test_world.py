"""The world of static obstacles: shapes, files, packing and the generated worlds.

Geometry is checked against methods that share no code with the module: distances against
the nearest of dense samples of the boundary, insideness against matplotlib's point-in-path
test, a disc against its formula.
"""

import json
import math
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path as MplPath

from formation_lib import world as W
from formation_lib.leader import leader_trajectory
from formation_lib.parameters import (
    Formation,
    LeaderParams,
    LeaderProfile,
    RobotParams,
    SensorParams,
    default_initial_poses,
)
from formation_lib.scenarios import corridor
from formation_lib.virtual_structure import secondary_target


def one_line_error(call, *words):
    """``call()`` raises a one-line ValueError holding every one of ``words``."""
    with pytest.raises(ValueError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message, message
    for word in words:
        assert word in message, message
    return message


# ---- shapes -----------------------------------------------------------------------------------

SQUARE = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))

BAD_SHAPES = [
    (lambda: W.Circle(0.0, 0.0, 0.0), "radius"),
    (lambda: W.Circle(math.nan, 0.0, 1.0), "x"),
    (lambda: W.Circle(0.0, True, 1.0), "y"),
    (lambda: W.Circle(0.0, 0.0, "1"), "radius"),
    (lambda: W.Circle(2e6, 0.0, 1.0), "x"),
    (lambda: W.Rectangle(0.0, 0.0, 0.0, 1.0), "length"),
    (lambda: W.Rectangle(0.0, 0.0, 1.0, -1.0), "width"),
    (lambda: W.Rectangle(0.0, 0.0, 1.0, 1.0, math.inf), "angle"),
    (lambda: W.Polygon(((0.0, 0.0), (1.0, 0.0))), "vertices"),
    (lambda: W.Polygon("abc"), "vertices"),
    (lambda: W.Polygon(((0.0, 0.0), (1.0, 0.0), (1.0, math.nan))), "vertices"),
    (lambda: W.Polygon(tuple((math.cos(a), math.sin(a)) for a in np.linspace(0, 6, 33))), "vertices"),
    (lambda: W.Polygon(((0, 0), (1, 0), (1, 1), (0.5, 0.2))), "convex"),  # reflex vertex
    (lambda: W.Polygon(((0, 0), (1, 0), (2, 0), (1, 1))), "collinear"),
    (lambda: W.Polygon(((0, 0), (1, 0), (1, 0), (1, 1))), "coincide"),
    (lambda: W.Polygon(((0, 0), (0, 0), (0, 0))), "coincide"),
    (lambda: W.Polygon(tuple((math.cos(a), math.sin(a)) for a in np.arange(5) * 0.8 * math.pi)), "crosses"),
    (lambda: W.Polygon(((0, 0), (1, 1), (1, 0), (0, 1))), "convex"),  # a bow tie
]


@pytest.mark.parametrize(("call", "word"), BAD_SHAPES)
def test_bad_shapes_are_refused_in_one_line_naming_the_parameter(call, word):
    one_line_error(call, word)


def test_a_clockwise_polygon_is_stored_counter_clockwise_from_its_first_vertex():
    cw = W.Polygon(((0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0)))
    assert cw.vertices == ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))
    assert cw == W.Polygon(SQUARE)
    assert cw.area == pytest.approx(1.0, abs=1e-15)
    assert W.Polygon(((0, 0), (1, 0), (0, 1))).vertices[0] == (0.0, 0.0)  # ints become floats


@st.composite
def convex_polygons(draw, n_max=10):
    """A strictly convex polygon: distinct points on a circle under an invertible linear map
    (which keeps convexity; a negative determinant turns it clockwise)."""
    n = draw(st.integers(3, n_max))
    steps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    turn = draw(st.floats(0.0, 2 * math.pi))
    a = turn + 2 * math.pi * np.concatenate([[0.0], np.cumsum(steps[:-1])]) / steps.sum()
    m = np.array(draw(st.lists(st.floats(-2.0, 2.0), min_size=4, max_size=4))).reshape(2, 2)
    if abs(np.linalg.det(m)) < 0.3:
        m = m + np.eye(2) * 2.0 * (1.0 if np.trace(m) >= 0 else -1.0)
    assert abs(np.linalg.det(m)) > 1e-3
    centre = np.array(draw(st.tuples(st.floats(-3, 3), st.floats(-3, 3))))
    v = np.column_stack([np.cos(a), np.sin(a)]) @ m.T + centre
    return v


def boundary_samples(v, per_edge=2000):
    """Dense samples of a closed polygon's boundary and the largest spacing between them."""
    e = np.roll(v, -1, axis=0) - v
    t = np.arange(per_edge) / per_edge
    pts = (v[:, None, :] + t[None, :, None] * e[:, None, :]).reshape(-1, 2)
    return pts, float(np.hypot(e[:, 0], e[:, 1]).max()) / per_edge


def brute_distance(samples, points):
    return np.hypot(points[:, None, 0] - samples[None, :, 0], points[:, None, 1] - samples[None, :, 1]).min(1)


@settings(max_examples=60)
@given(convex_polygons(), st.integers(0, 2**32 - 1))
def test_polygon_contains_and_distance_match_brute_force(v, seed):
    poly = W.Polygon(tuple(map(tuple, v)))
    stored = poly.polygon()
    signed = 0.5 * np.sum(stored[:, 0] * np.roll(stored[:, 1], -1) - np.roll(stored[:, 0], -1) * stored[:, 1])
    assert signed > 0  # counter-clockwise
    assert sorted(map(tuple, stored)) == sorted(map(tuple, v))  # the same corners
    assert poly.area == pytest.approx(abs(signed), rel=1e-12)
    lo, hi = v.min(0), v.max(0)
    assert poly.bounds() == pytest.approx((lo[0], lo[1], hi[0], hi[1]), abs=0)
    rng = np.random.default_rng(seed)
    points = rng.uniform(lo - 1.0, hi + 1.0, size=(80, 2))
    samples, spacing = boundary_samples(stored)
    brute = brute_distance(samples, points)
    inside = MplPath(stored).contains_points(points)
    d, c = poly.distance(points), poly.contains(points)
    far = brute > 2 * spacing  # clear of the boundary, where insideness is unambiguous
    assert np.array_equal(c[far], inside[far])
    assert np.all(d[c] == 0.0)
    out = far & ~inside
    # the nearest sample is at most half a spacing farther than the nearest boundary point
    assert np.all(d[out] <= brute[out] + 1e-12)
    assert np.all(brute[out] <= d[out] + 0.5 * spacing + 1e-12)
    assert np.all(poly.contains(stored))  # closed: its corners are in it
    assert poly.distance(points.reshape(8, 10, 2)).shape == (8, 10)  # vectorised over any leading shape


@settings(max_examples=60)
@given(
    st.floats(-2, 2), st.floats(-2, 2), st.floats(0.01, 1.0), st.floats(0.01, 1.0), st.floats(-7, 7),
    st.integers(0, 2**32 - 1),
)  # fmt: skip
def test_rectangle_and_circle_contains_and_distance(x, y, length, width, angle, seed):
    rect = W.Rectangle(x, y, length, width, angle)
    corners = rect.polygon()
    assert W.Polygon(tuple(map(tuple, corners))).vertices == tuple(map(tuple, corners))  # already CCW
    assert rect.area == pytest.approx(W.Polygon(tuple(map(tuple, corners))).area, rel=1e-9)
    rng = np.random.default_rng(seed)
    points = rng.uniform(-3.5, 3.5, size=(80, 2))
    samples, spacing = boundary_samples(corners)
    brute = brute_distance(samples, points)
    inside = MplPath(corners).contains_points(points)
    far = brute > 2 * spacing
    assert np.array_equal(rect.contains(points)[far], inside[far])
    out = far & ~inside
    d = rect.distance(points)
    assert np.all(d[out] <= brute[out] + 1e-12) and np.all(brute[out] <= d[out] + 0.5 * spacing + 1e-12)
    assert np.all(d[inside & far] == 0.0)

    circle = W.Circle(x, y, length)
    r = np.hypot(points[:, 0] - x, points[:, 1] - y)
    np.testing.assert_allclose(circle.distance(points), np.maximum(r - length, 0.0), rtol=0, atol=1e-15)
    assert np.array_equal(circle.contains(points), r <= length)
    assert circle.bounds() == (x - length, y - length, x + length, y + length)
    assert circle.area == pytest.approx(math.pi * length**2)


@settings(max_examples=40)
@given(
    st.sampled_from(["circle", "rectangle", "polygon"]),
    st.sampled_from(["circle", "rectangle", "polygon"]),
    st.integers(0, 2**32 - 1),
)
def test_gap_between_obstacles_matches_brute_force(kind_a, kind_b, seed):
    rng = np.random.default_rng(seed)

    def shape(kind):
        x, y = rng.uniform(-0.6, 0.6, 2)
        if kind == "circle":
            return W.Circle(x, y, rng.uniform(0.05, 0.4))
        if kind == "rectangle":
            return W.Rectangle(x, y, rng.uniform(0.05, 0.8), rng.uniform(0.05, 0.8), rng.uniform(0, 7))
        a = np.sort(rng.uniform(0, 2 * math.pi, 6))
        a = a[np.diff(np.concatenate([a, [a[0] + 2 * math.pi]])) > 0.2]
        if len(a) < 3:
            a = np.array([0.0, 2.0, 4.0])
        return W.Polygon(
            tuple(map(tuple, rng.uniform(0.05, 0.4) * np.column_stack([np.cos(a), np.sin(a)]) + (x, y)))
        )

    def boundary(s):
        if isinstance(s, W.Circle):
            t = np.linspace(0, 2 * math.pi, 1500, endpoint=False)
            return np.column_stack(
                [s.x + s.radius * np.cos(t), s.y + s.radius * np.sin(t)]
            ), s.radius * 2 * math.pi / 1500
        return boundary_samples(s.polygon(), 400)

    a, b = shape(kind_a), shape(kind_b)
    g = W.gap(a, b)
    assert g == W.gap(b, a)
    (pa, ha), (pb, hb) = boundary(a), boundary(b)
    brute = brute_distance(pa, pb).min()
    overlap = bool(a.contains(pb).any() or b.contains(pa).any())  # boundaries meet or one holds the other
    if overlap:
        assert g == 0.0
    elif brute > ha + hb:
        assert g > 0.0
        assert g - 1e-12 <= brute <= g + ha + hb + 1e-12


# ---- the world and its files ------------------------------------------------------------------


def mixed_world():
    return W.World(
        (
            W.Rectangle(1.0, 0.5, 0.3, 0.1, 0.4),
            W.Circle(0.2, -0.3, 0.05),
            W.Polygon(tuple((2 + 0.1 * math.cos(a), 0.1 * math.sin(a)) for a in np.arange(6) * math.pi / 3)),
            W.Circle(-1.0, 0.1, 0.2),
            W.Polygon(((0.0, 1.0), (-0.5, 1.5), (0.5, 1.5))),  # clockwise, stored reordered
        ),
        "mixed",
    )


BAD_WORLDS = [
    (lambda: W.World((W.Circle(0, 0, 1), {"x": 0})), "obstacles[1]"),
    (lambda: W.World(W.Circle(0, 0, 1)), "obstacles"),
    (lambda: W.World(tuple(W.Circle(i, 0, 0.1) for i in range(W.MAX_OBSTACLES + 1))), "MAX_OBSTACLES"),
    (lambda: W.World((), 3), "name"),
    (lambda: W.World((), "two\nlines"), "name"),
    (lambda: W.World((), "x" * 101), "name"),
]


@pytest.mark.parametrize(("call", "word"), BAD_WORLDS)
def test_bad_worlds_are_refused_in_one_line(call, word):
    one_line_error(call, word)


def test_world_queries_combine_its_obstacles():
    world = mixed_world()
    points = np.random.default_rng(1).uniform(-1.5, 2.5, size=(200, 2))
    each = np.array([o.distance(points) for o in world.obstacles])
    assert np.array_equal(world.distance(points), each.min(0))
    assert np.array_equal(
        world.contains(points), np.array([o.contains(points) for o in world.obstacles]).any(0)
    )
    assert W.World().distance(points).min() == math.inf and not W.World().contains(points).any()
    assert W.World.free().obstacles == () and len(W.World.free()) == 0 and W.World().bounds() is None
    b = np.array([o.bounds() for o in world.obstacles])
    assert world.bounds() == (b[:, 0].min(), b[:, 1].min(), b[:, 2].max(), b[:, 3].max())


@pytest.mark.parametrize(
    "world",
    [W.World(), mixed_world(), W.random_world(5, 20, region=(-1, -1, 1, 1)), corridor()],
    ids=["empty", "mixed", "random", "corridor"],
)
def test_json_round_trip_is_exact_and_the_save_atomic(world, tmp_path):
    assert W.World.from_dict(world.to_dict()) == world
    assert W.World.from_dict(json.loads(json.dumps(world.to_dict()))) == world
    path = W.save_world(world, tmp_path / "w.json")
    assert sorted(os.listdir(tmp_path)) == ["w.json"]  # no temporary file left behind
    data = json.loads(path.read_text())
    assert data["format"] == "formation-lab-world" and data["version"] == 1
    assert data == world.to_dict()
    assert W.load_world(path) == world
    first = path.read_bytes()
    W.save_world(W.load_world(path), path)  # writing it again gives the same bytes
    assert path.read_bytes() == first
    assert sorted(os.listdir(tmp_path)) == ["w.json"]


def good_file():
    return mixed_world().to_dict()


def edited(**changes):
    d = good_file()
    d.update(changes)
    return json.dumps(d)


def shape_edited(index, **changes):
    d = good_file()
    d["obstacles"][index].update(changes)
    for key, value in list(changes.items()):
        if value is None:
            del d["obstacles"][index][key]
    return json.dumps(d)


BAD_FILES = [
    ("not json {", "not valid JSON"),
    (b"\xff\xfe not utf-8", "UTF-8"),
    ("[1, 2]", "mapping"),
    (edited(format="formation-lab log"), "not a formation-lab-world"),
    (json.dumps({k: v for k, v in good_file().items() if k != "format"}), "not a formation-lab-world"),
    (edited(version=2), "version 2"),
    (edited(version=True), "version"),
    (edited(colour="red"), "unknown field(s) ['colour']"),
    (
        json.dumps({k: v for k, v in good_file().items() if k != "obstacles"}),
        "missing field(s) ['obstacles']",
    ),
    (edited(obstacles={"a": 1}), "world.obstacles must be a JSON list, got {'a': 1} (dict)"),
    (
        shape_edited(1, type="triangle"),
        "world.obstacles[1].type must be one of 'circle', 'rectangle', 'polygon'; got 'triangle'",
    ),
    (shape_edited(1, radius=None), "missing field(s) ['radius']"),
    (shape_edited(1, colour="red"), "unknown field(s) ['colour']"),
    (shape_edited(1, radius=-1), "radius must be > 0"),
    (shape_edited(1, x="0.2"), "x must be a finite number"),
    (shape_edited(4, vertices=[[0, 0], [1, 0], [1, 1], [0.5, 0.2]]), "convex"),
    (edited().replace('"radius": 0.05', '"radius": NaN'), "NaN"),
    (edited().replace('"radius": 0.05', '"radius": -Infinity'), "Infinity"),
    (edited().replace('"radius": 0.05', '"radius": 1e999'), "finite"),
    (edited().replace('"radius": 0.05', '"radius": ' + "9" * 5000), "digits"),
    ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
    (edited(obstacles=[{"type": "circle", "x": 0, "y": 0, "radius": 1}] * 65), "MAX_OBSTACLES"),
    (" " * (W.MAX_WORLD_BYTES + 1), "more than"),
]


@pytest.mark.parametrize(("content", "word"), BAD_FILES, ids=[w for _, w in BAD_FILES])
def test_bad_world_files_are_refused_in_one_line(content, word, tmp_path):
    path = tmp_path / "bad.json"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    one_line_error(lambda: W.load_world(path), str(path), word)


KINDS = "must be one of 'circle', 'rectangle', 'polygon'"

#: Crafted world files (valid JSON, a field of another type) and the exact message after the path.
CRAFTED = [
    (shape_edited(1, type=["circle"]), f"world.obstacles[1].type {KINDS}; got ['circle'] (list)"),
    (shape_edited(1, type={}), f"world.obstacles[1].type {KINDS}; got {{}} (dict)"),
    (shape_edited(1, type=3), f"world.obstacles[1].type {KINDS}; got 3 (int)"),
    (json.dumps({**good_file(), "obstacles": [{"x": 0}]}), "world.obstacles[0]: missing field(s) ['type']"),
    (edited(version=1.0), "world.version must be a JSON integer, got 1.0"),
    (edited(version=True), "world.version must be a JSON integer, got True (bool)"),
    (edited(version="1"), "world.version must be a JSON integer, got '1' (str)"),
    (edited(version=None), "world.version must be a JSON integer, got None (NoneType)"),
    (edited(name=["mixed"]), "world.name must be a JSON string, got ['mixed'] (list)"),
    (edited(obstacles=[1]), "world.obstacles[0] must be a mapping with a 'type', got 1"),
]


@pytest.mark.parametrize(("content", "message"), CRAFTED, ids=[m.split(",")[0] for _, m in CRAFTED])
def test_crafted_world_files_get_the_exact_one_line_message(content, message, tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(ValueError) as caught:
        W.load_world(path)
    assert str(caught.value) == f"{path}: {message}"


def leaves(value, where=()):
    """Every place in ``value`` (a world file's object): the path of keys and indices to it."""
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        yield (*where, key)
        yield from leaves(item, (*where, key))


def replaced(data, where, value):
    data = json.loads(json.dumps(data))
    inner = data
    for key in where[:-1]:
        inner = inner[key]
    inner[where[-1]] = value
    return data


#: Values of every JSON type, and what each is not: a place holding another type refuses it.
JSON_VALUES = [[], {}, ["circle"], {"type": "circle"}, None, True, False, 1, 1.0, -1, 0, "x", 10**400, 1e308]


def json_kind(value):
    return {bool: "bool", int: "integer", float: "number", str: "str", list: "list", dict: "dict"}.get(
        type(value), "null"
    )


def same_kind(value, place) -> bool:
    """Whether ``value`` may stand where ``place`` stood: the same JSON type, or an integer
    where a number is (JSON writes 1 for 1.0); not a number where an integer is."""
    kind, wanted = json_kind(value), json_kind(place)
    return kind == wanted or (wanted, kind) == ("number", "integer")


@pytest.mark.parametrize("value", JSON_VALUES, ids=lambda v: repr(v)[:12])
def test_any_field_of_a_world_file_of_another_type_is_refused_in_one_line_naming_it(value):
    """Each place of a world file in turn holds ``value``: the world reads, or a one-line
    ValueError names the field (its key, or the obstacle's index); a value of another JSON type
    than the place holds is refused, never converted."""
    data = good_file()
    places = list(leaves(data))
    assert len(places) > 50  # every shape's every field, the vertices one by one
    for where in places:
        before = data
        for key in where:
            before = before[key]
        try:
            W.World.from_dict(replaced(data, where, value))
        except ValueError as exc:
            message = str(exc)
            assert "\n" not in message, (where, message)
            named = [k for k in where if isinstance(k, str)]
            field = named[-1] if named else "obstacles"
            if isinstance(where[-1], int) and where[:-1] == ("obstacles",):
                field = f"obstacles[{where[-1]}]"
            assert field in message, (where, message)
        else:
            assert same_kind(value, before), (
                f"{where}: {json_kind(before)} replaced by {value!r} was accepted"
            )


def test_save_world_to_a_folder_that_takes_no_files_is_one_line():
    if not os.path.isdir("/proc/self"):
        pytest.skip("no /proc here")
    with pytest.raises(ValueError) as caught:
        W.save_world(W.World(), "/proc/x.json")
    assert str(caught.value) == (
        "cannot write '/proc/x.json': cannot create a file in its folder (No such file or directory)"
    )


def test_paths_that_are_not_world_files_are_refused(tmp_path):
    one_line_error(lambda: W.load_world(tmp_path / "missing.json"), "cannot read")
    one_line_error(lambda: W.load_world(tmp_path), "not a regular file")
    one_line_error(lambda: W.save_world({"format": "x"}, tmp_path / "w.json"), "world")
    one_line_error(lambda: W.save_world(W.World(), tmp_path / "nowhere" / "w.json"), "folder does not exist")


# ---- packing for the kernels ------------------------------------------------------------------


def test_pack_lays_out_circles_then_polygons_and_maps_ids_back():
    world = mixed_world()
    arrays = W.pack(world)
    order = W.obstacle_order(world)
    assert order.tolist() == [1, 3, 0, 2, 4] and order.dtype == np.int64
    assert arrays.circles.shape == (2, 3) and arrays.poly.shape == (3, 6, 2) and arrays.poly_n.shape == (3,)
    assert arrays.poly_n.tolist() == [4, 6, 3]
    for a in arrays:
        assert a.flags.c_contiguous
    assert arrays.circles.dtype == arrays.poly.dtype == np.float64 and arrays.poly_n.dtype == np.int64
    c = len(arrays.circles)
    for i, row in enumerate(arrays.circles):
        o = world.obstacles[order[i]]
        assert tuple(row) == (o.x, o.y, o.radius)
    for k, n in enumerate(arrays.poly_n):
        o = world.obstacles[order[c + k]]
        assert np.array_equal(arrays.poly[k, :n], o.polygon())
        assert np.isnan(arrays.poly[k, n:]).all()
        v = arrays.poly[k, :n]
        assert np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]) > 0  # CCW


def test_an_empty_world_packs_to_empty_arrays():
    arrays = W.pack(W.World())
    assert arrays.circles.shape == (0, 3) and arrays.poly.shape == (0, 3, 2) and arrays.poly_n.shape == (0,)
    assert W.obstacle_order(W.World()).shape == (0,)
    only_circles = W.pack(W.World((W.Circle(0, 0, 1),)))
    assert only_circles.poly.shape == (0, 3, 2) and only_circles.circles.shape == (1, 3)


# ---- random worlds ----------------------------------------------------------------------------

REGION = (-1.0, -1.0, 1.0, 1.0)

BAD_RANDOM = [
    (dict(seed=-1), "seed"),
    (dict(seed=1.5), "seed"),
    (dict(count=W.MAX_OBSTACLES + 1), "count"),
    (dict(region=(0, 0, 0, 1)), "region"),
    (dict(region=(0, 0, 1)), "region"),
    (dict(size=(0.1, 0.05)), "size"),
    (dict(size=(0.0, 0.05)), "size"),
    (dict(kinds=("square",)), "kinds"),
    (dict(kinds=()), "kinds"),
    (dict(kinds=("circle", "circle")), "kinds"),
    (dict(keep_clear=(0.0, 0.0)), "keep_clear"),
    (dict(min_gap=math.nan), "min_gap"),
    (dict(max_tries=0), "max_tries"),
]


@pytest.mark.parametrize(("changes", "word"), BAD_RANDOM)
def test_bad_random_world_requests_are_refused_in_one_line(changes, word):
    kwargs = dict(seed=0, count=3, region=REGION) | changes
    one_line_error(lambda: W.random_world(kwargs.pop("seed"), kwargs.pop("count"), **kwargs), word)


def test_points_to_keep_clear_and_their_clearance_go_together():
    one_line_error(lambda: W.KeepClear([(0.0, 0.0)], clearance=-0.1), "clearance")
    one_line_error(lambda: W.KeepClear((0.0, 0.0)), "keep_clear")
    bare = W.random_world(3, 6, region=REGION, keep_clear=[(0.0, 0.0)])
    assert bare == W.random_world(3, 6, region=REGION, keep_clear=W.KeepClear([(0.0, 0.0)], clearance=0.0))
    assert (
        W.random_world(3, 6, region=REGION, keep_clear=W.KeepClear([(0.0, 0.0)], 0.5))
        .distance(np.zeros((1, 2)))
        .min()
        >= 0.5
    )


def test_random_world_is_determined_by_its_seed():
    a = W.random_world(7, 12, region=REGION, min_gap=0.05)
    assert a == W.random_world(7, 12, region=REGION, min_gap=0.05)
    assert a != W.random_world(8, 12, region=REGION, min_gap=0.05)
    assert W.random_world(7, 5, region=REGION, min_gap=0.05).obstacles == a.obstacles[:5]  # drawn in turn
    assert {type(o) for o in a.obstacles} == {W.Circle, W.Rectangle, W.Polygon}
    assert {type(o) for o in W.random_world(7, 12, region=REGION, kinds="circle").obstacles} == {W.Circle}
    assert W.random_world(7, 0, region=REGION) == W.World((), a.name.replace("12", "0"))


@settings(max_examples=80)
@given(
    seed=st.integers(0, 2**63 - 1),
    count=st.integers(0, 15),
    x0=st.floats(-5, 5),
    y0=st.floats(-5, 5),
    size_lo=st.floats(0.02, 0.08),
    clearance=st.floats(0.0, 0.15),
    min_gap=st.floats(0.0, 0.1),
    kinds=st.lists(st.sampled_from(W.SHAPE_KINDS), min_size=1, max_size=3, unique=True),
)
def test_random_worlds_meet_their_constraints(seed, count, x0, y0, size_lo, clearance, min_gap, kinds):
    region = (x0, y0, x0 + 3.0, y0 + 2.0)
    size = (size_lo, size_lo + 0.04)
    t = np.linspace(0.0, 1.0, 300)[:, None]
    path = np.array([x0 + 0.2, y0 + 1.0]) + t * np.array([2.6, 0.5])  # a line across the region
    world = W.random_world(
        seed,
        count,
        region=region,
        size=size,
        kinds=kinds,
        keep_clear=W.KeepClear(path, clearance),
        min_gap=min_gap,
    )
    assert len(world.obstacles) == count
    for i, o in enumerate(world.obstacles):
        assert o.kind in kinds
        b = o.bounds()
        assert region[0] <= b[0] and region[1] <= b[1] and b[2] <= region[2] and b[3] <= region[3]
        d = o.distance(path)
        assert d.min() >= clearance and d.min() > 0.0
        if isinstance(o, W.Circle):
            assert size[0] <= o.radius <= size[1]
        elif isinstance(o, W.Rectangle):
            assert size[0] <= o.length / 2 <= size[1] and 1.0 <= o.length / o.width <= 3.0
        else:
            v = o.polygon()
            assert 3 <= len(v) <= 7
            # on a circle of radius in size about some centre: the farthest pair is at most a diameter
            far = np.hypot(*(v[:, None, :] - v[None, :, :]).transpose(2, 0, 1)).max()
            assert far <= 2 * size[1] + 1e-12
        for other in world.obstacles[:i]:
            g = W.gap(o, other)
            assert g >= min_gap and g > 0.0


def test_an_impossible_random_world_is_refused():
    one_line_error(
        lambda: W.random_world(0, 64, region=(0, 0, 1, 1), size=(0.2, 0.2), max_tries=500), "placed only"
    )
    one_line_error(lambda: W.random_world(0, 1, region=(0, 0, 0.1, 0.1), size=(0.2, 0.3)), "of count = 1")
    everywhere = np.array([[0.5, 0.5]])
    one_line_error(
        lambda: W.random_world(
            0, 1, region=(0, 0, 1, 1), keep_clear=W.KeepClear(everywhere, clearance=1.0), max_tries=500
        ),
        "max_tries = 500",
    )


# ---- the corridor -----------------------------------------------------------------------------


def straight_leader(seconds, speed=0.05, start=(0.0, 0.0, 0.0)):
    return leader_trajectory(LeaderProfile(((0.0, speed, 0.0),)), start, 0.01, int(round(seconds / 0.01)))


def test_corridor_lies_across_the_node_paths_and_clear_of_the_leader():
    world = corridor()
    walls = [o for o in world.obstacles if isinstance(o, W.Rectangle) and o.length > 1.0]
    rows = [o for o in world.obstacles if o not in walls]
    assert len(walls) == 2 and len(rows) == 8
    assert {type(o) for o in rows} == {W.Circle, W.Rectangle, W.Polygon}
    assert W.CORRIDOR_CLEARANCE == 2 * RobotParams().radius

    side = LeaderParams().side
    leader = straight_leader(30.0).pose  # 0.05 m/s for 30 s: the corridor's 1.5 m
    for pose in leader[::20]:  # every 1 cm
        body = W.Rectangle(pose[0], pose[1], side, side, pose[2])
        assert min(W.gap(body, o) for o in world.obstacles) >= W.CORRIDOR_CLEARANCE

    formation = Formation()
    nodes = secondary_target(straight_leader(45.0).pose[:, None, :], formation.D, formation.phi)  # (T, N, 2)
    for o in rows:  # each obstacle of a row has a node path through it
        assert any(o.contains(nodes[:, i]).any() for i in range(formation.n_robots))
        assert min(o.distance(nodes[:, i]).min() for i in range(formation.n_robots)) == 0.0

    robot = RobotParams()
    starts = np.array(default_initial_poses(formation, LeaderParams()))[:, :2]
    assert world.distance(starts).min() >= robot.radius  # the followers start clear
    # at its node a follower's beams do not reach the walls (it sees them only when it swerves)
    inner = min(abs(w.y) - w.width / 2 for w in walls)
    lateral = np.abs(np.asarray(formation.D) * np.sin(formation.phi))
    assert lateral.max() + robot.radius + SensorParams().max_range < inner


def test_corridor_follows_the_leaders_start_pose_and_other_formations():
    base = corridor()
    pose = (1.0, -2.0, 0.7)
    moved = corridor(leader=LeaderParams(start_pose=pose))
    c, s = math.cos(pose[2]), math.sin(pose[2])
    for a, b in zip(base.obstacles, moved.obstacles, strict=True):
        assert type(a) is type(b) and b.area == pytest.approx(a.area, rel=1e-12)
        centre = np.mean(a.polygon(), 0) if not isinstance(a, W.Circle) else np.array([a.x, a.y])
        moved_centre = np.mean(b.polygon(), 0) if not isinstance(b, W.Circle) else np.array([b.x, b.y])
        expected = np.array(pose[:2]) + [c * centre[0] - s * centre[1], s * centre[0] + c * centre[1]]
        np.testing.assert_allclose(moved_centre, expected, atol=1e-12)
    wide = corridor(
        W.Corridor(width=2.0), formation=Formation(D=(0.5, 0.5, 0.5), phi_deg=(-120.0, 120.0, 90.0))
    )
    assert len(wide.obstacles) == 3 * 4 + 2  # one row per node offset
    assert len(corridor(W.Corridor(walls=False)).obstacles) == 8


BAD_CORRIDORS = [
    (dict(size=0.1), "clearance"),  # too big for the gap between node rows and the leader
    (
        dict(formation=Formation(D=(0.325, 0.325, 0.5), phi_deg=(-120.0, 120.0, 180.0))),
        "node row y = +0.0000",
    ),
    (dict(spacing=0.05), "spacing"),
    (dict(width=0.7), "width"),
    (dict(start=1.5), "start"),
    (dict(length=-1.0), "length"),
    (dict(length=20.0), "MAX_OBSTACLES"),
    (dict(walls=1), "walls"),
    (dict(formation="paper"), "formation"),
]


@pytest.mark.parametrize(("changes", "word"), BAD_CORRIDORS)
def test_bad_corridors_are_refused_in_one_line(changes, word):
    around = {k: changes.pop(k) for k in ("formation", "leader") if k in changes}
    one_line_error(lambda: corridor(W.Corridor(**changes), **around), word)
