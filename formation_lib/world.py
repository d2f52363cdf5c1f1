"""The world around the formation: static obstacles, beyond the paper.

The paper's followers see one object, the leader, on an empty floor; its future work asks for
a cluttered world whose obstacles the same infrared beams detect on-line and the robots avoid
(elliptic limit cycles, Adouane, Benzerrouk and Martinet, IFAC 2011). This module describes
that world; the beams, the segmentation of range data and the avoidance use it.

Choices, and why:

* **Three convex shapes**: :class:`Circle`, :class:`Rectangle` (any orientation) and convex
  :class:`Polygon`. An ellipse encloses a convex obstacle tightly, a beam's ray cast against a
  convex shape is a handful of half-plane tests, and the distance from a point to it is the
  distance to its boundary. A non-convex obstacle is several convex ones side by side. A
  polygon is refused unless strictly convex (no repeated, collinear or reflex vertex, winding
  once); it is stored counter-clockwise (CCW), a clockwise input reordered with its first
  vertex kept first.
* **Closed shapes**: a point on the boundary is inside; ``distance`` is 0 inside and on it.
* **Obstacle ids**: the compiled kernels take arrays, not objects, so :func:`pack` lays the
  world out as circles ``(C, 3)`` and NaN-padded CCW polygons ``(P, VMAX, 2)``, rectangles
  among the polygons. An obstacle's id is its row in that layout: circles first, then the
  polygons and rectangles, each group in the world's order; :func:`obstacle_order` maps ids
  back to the world's indices.
* **JSON files**, ``{"format": "formation-lab-world", "version": 1, "name", "obstacles"}``:
  the standard library reads and writes JSON (YAML would add a dependency for no gain), a
  float's shortest repr reads back to the same float (the round trip is exact), and a world
  is a few kilobytes. Files are written in one step (:func:`formation_lib.files.atomic_write`)
  and read defensively (:func:`load_world`): at most ``MAX_WORLD_BYTES``, strict keys, finite
  numbers only (JSON has no NaN; Python's reader would accept one, this one refuses it).
* **Limits**: at most ``MAX_OBSTACLES`` obstacles of at most ``MAX_VERTICES`` vertices, all
  coordinates and sizes within ``MAX_EXTENT``: the kernels loop over every obstacle for every
  beam, and a coordinate beyond a thousand kilometres is a typo, not a laboratory.
* **Generated worlds**: :func:`random_world`, seeded clutter whose distribution its docstring
  states, and :class:`Corridor`, a fixed course laid across a formation's node paths
  (:func:`formation_lib.scenarios.corridor` lays it across the paper's).
* **No import of the parameters**: a :class:`~formation_lib.parameters.Scenario` holds a
  World, so :mod:`formation_lib.parameters` imports this module, and this module takes plain
  numbers (a :class:`Corridor` takes the nodes' offsets, not a Formation): no import cycle.

Units: metres and radians throughout.
"""

from __future__ import annotations

import json
import math
from dataclasses import MISSING, dataclass, fields
from pathlib import Path
from typing import ClassVar, NamedTuple

import numpy as np

from . import _validate as check
from .bodies import polygon_distances
from .files import atomic_write, read_bounded

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "MAX_EXTENT",
    "MAX_OBSTACLES",
    "MAX_VERTICES",
    "MAX_WORLD_BYTES",
    "SHAPE_KINDS",
    "Circle",
    "Polygon",
    "Rectangle",
    "World",
    "WorldArrays",
    "CORRIDOR_CLEARANCE",
    "WALL_THICKNESS",
    "Corridor",
    "KeepClear",
    "gap",
    "load_world",
    "obstacle_order",
    "pack",
    "random_world",
    "save_world",
]

FORMAT = "formation-lab-world"
FORMAT_VERSION = 1
#: Most obstacles a world may hold: every beam of every robot is cast against each of them at
#: every sample, so clutter beyond this slows a run more than it adds to a study.
MAX_OBSTACLES = 64
_WHY_MAX = "every beam is cast against every obstacle at every sample"
#: Most vertices of a polygon: a round obstacle is a Circle, so more vertices add nothing.
MAX_VERTICES = 32
#: [m] largest coordinate or size: a thousand kilometres, far beyond any floor, well within
#: the range where squared distances stay exact enough.
MAX_EXTENT = 1e6
#: [bytes] largest world file: 64 polygons of 32 vertices take under 100 kB.
MAX_WORLD_BYTES = 1 << 20
#: The shapes' names in files and in :func:`random_world`'s ``kinds``.
SHAPE_KINDS = ("circle", "rectangle", "polygon")
#: [-] a polygon's turn at a vertex must have a sine above this (relative to its edges): lower
#: is a repeated or collinear vertex, which a beam's ray cast would treat as a zero-length side.
_TURN_TOL = 1e-9
_NAME_LENGTH = 100  # characters of a world's name


def _coordinate(name: str, value) -> float:
    x = check.finite(name, value)
    if abs(x) > MAX_EXTENT:
        raise ValueError(f"{name} must be within +/-{MAX_EXTENT:g} m, got {value!r}")
    return x


def _size(name: str, value) -> float:
    x = check.positive(name, value)
    if x > MAX_EXTENT:
        raise ValueError(f"{name} must be at most {MAX_EXTENT:g} m, got {value!r}")
    return x


def _points(points) -> np.ndarray:
    return check.real_array("points", points, trailing=(2,), what="(..., 2) = (x [m], y [m])")


def _flat(p: np.ndarray) -> np.ndarray:
    return p.reshape(-1, 2)


def _edges(v: np.ndarray) -> np.ndarray:
    return np.roll(v, -1, axis=0) - v


def _signed_distance(v: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Signed distance [m] from each point of ``p`` (n, 2) to the CCW convex polygon ``v`` (V, 2),
    negative inside: :func:`formation_lib.bodies.polygon_distance`, the loop's own kernel."""
    out = np.empty(len(p))
    polygon_distances(np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(v, dtype=float), len(v), out)
    return out


def _polygon_contains(v: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Whether each point of ``p`` (n, 2) lies in the closed CCW convex polygon ``v`` (V, 2)."""
    return _signed_distance(v, p) <= 0.0


def _polygon_distance(v: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance [m] from each point of ``p`` (n, 2) to the closed CCW convex polygon ``v``."""
    return np.maximum(_signed_distance(v, p), 0.0)


def _bounds_of(v: np.ndarray) -> tuple[float, float, float, float]:
    lo, hi = v.min(axis=0), v.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


@dataclass(frozen=True)
class Circle:
    """A round obstacle (a post, a bin, another robot at rest).

    Attributes
    ----------
    x, y : float
        Centre [m].
    radius : float
        Radius [m], > 0.
    """

    kind: ClassVar[str] = "circle"

    x: float  # [m] centre
    y: float  # [m] centre
    radius: float  # [m] > 0

    def __post_init__(self):
        object.__setattr__(self, "x", _coordinate("x", self.x))
        object.__setattr__(self, "y", _coordinate("y", self.y))
        object.__setattr__(self, "radius", _size("radius", self.radius))

    @property
    def area(self) -> float:
        """Area [m^2]."""
        return math.pi * self.radius**2

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m] of the smallest axis-aligned box holding the circle."""
        r = self.radius
        return self.x - r, self.y - r, self.x + r, self.y + r

    def contains(self, points):
        """Whether each point of ``points`` (..., 2) [m] lies in the closed disc; shape (...)."""
        p = _points(points)
        return np.hypot(p[..., 0] - self.x, p[..., 1] - self.y) <= self.radius

    def distance(self, points):
        """Distance [m] from each point of ``points`` (..., 2) to the disc (0 inside); shape (...)."""
        p = _points(points)
        return np.maximum(np.hypot(p[..., 0] - self.x, p[..., 1] - self.y) - self.radius, 0.0)


@dataclass(frozen=True)
class Rectangle:
    """A box: a crate, a wall segment, the paper's square leader at rest.

    Attributes
    ----------
    x, y : float
        Centre [m].
    length, width : float
        Sides [m], > 0: ``length`` along the axis at ``angle``, ``width`` across it.
    angle : float
        Direction of the length axis from the world's x axis [rad], counter-clockwise.
    """

    kind: ClassVar[str] = "rectangle"

    x: float  # [m] centre
    y: float  # [m] centre
    length: float  # [m] side along the angle's axis, > 0
    width: float  # [m] side across it, > 0
    angle: float = 0.0  # [rad] of the length axis from the x axis

    def __post_init__(self):
        object.__setattr__(self, "x", _coordinate("x", self.x))
        object.__setattr__(self, "y", _coordinate("y", self.y))
        object.__setattr__(self, "length", _size("length", self.length))
        object.__setattr__(self, "width", _size("width", self.width))
        object.__setattr__(self, "angle", _coordinate("angle", self.angle))

    @property
    def area(self) -> float:
        """Area [m^2]."""
        return self.length * self.width

    def polygon(self) -> np.ndarray:
        """Corners [m], shape (4, 2), counter-clockwise, starting at the front right one."""
        h, w = 0.5 * self.length, 0.5 * self.width
        local = np.array([[h, -w], [h, w], [-h, w], [-h, -w]])
        c, s = math.cos(self.angle), math.sin(self.angle)
        return local @ np.array([[c, s], [-s, c]]) + (self.x, self.y)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m] of the smallest axis-aligned box holding the rectangle."""
        return _bounds_of(self.polygon())

    def _local(self, points):
        p = _points(points)
        c, s = math.cos(self.angle), math.sin(self.angle)
        dx, dy = p[..., 0] - self.x, p[..., 1] - self.y
        return np.abs(c * dx + s * dy) - 0.5 * self.length, np.abs(-s * dx + c * dy) - 0.5 * self.width

    def contains(self, points):
        """Whether each point of ``points`` (..., 2) [m] lies in the closed rectangle; shape (...)."""
        u, w = self._local(points)
        return (u <= 0.0) & (w <= 0.0)

    def distance(self, points):
        """Distance [m] from each point of ``points`` (..., 2) to the rectangle (0 inside); shape (...)."""
        u, w = self._local(points)
        return np.hypot(np.maximum(u, 0.0), np.maximum(w, 0.0))


@dataclass(frozen=True)
class Polygon:
    """A convex polygonal obstacle.

    Attributes
    ----------
    vertices : tuple of (x, y)
        Corners [m]: 3 to ``MAX_VERTICES`` of them, strictly convex (every turn the same way,
        no repeated or collinear corner, winding once), enclosing a positive area. Stored
        counter-clockwise: a clockwise input is reordered, its first vertex kept first.
    """

    kind: ClassVar[str] = "polygon"

    vertices: tuple[tuple[float, float], ...]  # [m] corners, counter-clockwise once stored

    def __post_init__(self):
        v = check.real_array("vertices", self.vertices, shape=(None, 2), what="(n, 2) = (x [m], y [m])")
        if not 3 <= len(v) <= MAX_VERTICES:
            raise ValueError(f"vertices must hold 3 to {MAX_VERTICES} (x, y) corners, got {len(v)}")
        if np.abs(v).max() > MAX_EXTENT:
            raise ValueError(f"vertices must be within +/-{MAX_EXTENT:g} m, got {np.abs(v).max():g}")
        e = _edges(v)
        lengths = np.hypot(e[:, 0], e[:, 1])
        scale = float(np.ptp(v, axis=0).max())
        if scale == 0.0 or lengths.min() <= _TURN_TOL * scale:
            k = int(np.argmin(lengths))
            raise ValueError(f"vertices {k} and {(k + 1) % len(v)} coincide; a polygon's corners must differ")
        area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
        if area2 < 0.0:  # clockwise: walk it the other way, from the same first vertex
            v = np.concatenate([v[:1], v[:0:-1]])
            e = _edges(v)
            lengths = np.hypot(e[:, 0], e[:, 1])
        en = np.roll(e, -1, axis=0)  # the edge leaving vertex k + 1
        sine = (e[:, 0] * en[:, 1] - e[:, 1] * en[:, 0]) / (lengths * np.roll(lengths, -1))
        k = int(np.argmin(sine))
        if abs(sine[k]) <= _TURN_TOL:
            raise ValueError(
                f"vertices {k}, {(k + 1) % len(v)}, {(k + 2) % len(v)} are collinear; "
                "a polygon must be strictly convex (drop the middle one)"
            )
        if sine[k] < 0.0:
            raise ValueError(
                f"vertices must form a convex polygon: it turns the other way at vertex {(k + 1) % len(v)} "
                "(a non-convex obstacle is several convex ones)"
            )
        turning = float(np.sum(np.arctan2(sine, (e * en).sum(axis=1) / (lengths * np.roll(lengths, -1)))))
        if turning > 3.0 * math.pi:  # a star: every turn the same way, winding more than once
            raise ValueError("vertices must form a convex polygon: it crosses itself (winds more than once)")
        object.__setattr__(self, "vertices", tuple((float(a), float(b)) for a, b in v))

    @property
    def area(self) -> float:
        """Area [m^2] (shoelace formula)."""
        v = self.polygon()
        return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))

    def polygon(self) -> np.ndarray:
        """Vertices [m], shape (V, 2), counter-clockwise."""
        return np.array(self.vertices, dtype=float)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m] of the smallest axis-aligned box holding the polygon."""
        return _bounds_of(self.polygon())

    def contains(self, points):
        """Whether each point of ``points`` (..., 2) [m] lies in the closed polygon; shape (...)."""
        p = _points(points)
        return _polygon_contains(self.polygon(), _flat(p)).reshape(p.shape[:-1])

    def distance(self, points):
        """Distance [m] from each point of ``points`` (..., 2) to the polygon (0 inside); shape (...)."""
        p = _points(points)
        return _polygon_distance(self.polygon(), _flat(p)).reshape(p.shape[:-1])


SHAPES = (Circle, Rectangle, Polygon)
_BY_KIND = {cls.kind: cls for cls in SHAPES}


def _shape(name: str, value):
    if not isinstance(value, SHAPES):
        raise ValueError(f"{name} must be a Circle, Rectangle or Polygon, got {type(value).__name__}")
    return value


def _separated(va: np.ndarray, vb: np.ndarray) -> bool:
    """Whether two convex CCW polygons are apart: an edge normal of one separates them."""
    e = np.concatenate([_edges(va), _edges(vb)])
    normals = np.column_stack([e[:, 1], -e[:, 0]])
    pa, pb = va @ normals.T, vb @ normals.T
    return bool(np.any((pa.max(axis=0) < pb.min(axis=0)) | (pb.max(axis=0) < pa.min(axis=0))))


def gap(a, b) -> float:
    """The distance [m] between two obstacles: 0 if they touch or overlap.

    Two convex polygons overlap unless an edge normal of one separates them (the
    separating-axis test); apart, they are closest at a vertex of one of them, so their
    distance is the least vertex-to-polygon distance both ways.
    """
    a, b = _shape("a", a), _shape("b", b)
    if isinstance(a, Circle) and isinstance(b, Circle):
        return max(math.hypot(a.x - b.x, a.y - b.y) - (a.radius + b.radius), 0.0)  # symmetric
    if isinstance(a, Circle):
        a, b = b, a
    if isinstance(b, Circle):
        return max(float(a.distance((b.x, b.y))) - b.radius, 0.0)
    va, vb = a.polygon(), b.polygon()
    if not _separated(va, vb):
        return 0.0
    return float(min(_polygon_distance(va, vb).min(), _polygon_distance(vb, va).min()))


def _tuples(value):
    return tuple(_tuples(v) for v in value) if isinstance(value, list | tuple) else value


def _shape_to_dict(shape) -> dict:
    out = {"type": shape.kind}
    for f in fields(shape):
        value = getattr(shape, f.name)
        out[f.name] = [list(v) for v in value] if f.name == "vertices" else value
    return out


def _shape_from_dict(data, where: str):
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a mapping with a 'type', got {check.describe(data)}")
    if "type" not in data:
        raise ValueError(f"{where}: missing field(s) ['type']")
    kind = check.choice(f"{where}.type", data["type"], SHAPE_KINDS)
    cls = _BY_KIND[kind]
    names = {f.name for f in fields(cls)}
    required = {f.name for f in fields(cls) if f.default is MISSING}
    missing, extra = sorted(required - set(data)), sorted(set(data) - names - {"type"})
    if missing:
        raise ValueError(f"{where} ({kind}): missing field(s) {missing}")
    if extra:
        raise ValueError(f"{where} ({kind}): unknown field(s) {extra}")
    try:
        return cls(**{k: _tuples(v) for k, v in data.items() if k != "type"})
    except ValueError as exc:
        raise ValueError(f"{where} ({kind}): {exc}") from None


#: A world file's fields, the JSON type of each, and those it must have.
_FILE_FIELDS = {"format": str, "version": int, "name": str, "obstacles": list}
_REQUIRED = ("format", "version", "obstacles")


def _world_fields(data, where: str) -> dict:
    """``data`` if it is a world file's object of this format and version, every field of its
    JSON type; else a one-line ValueError naming the field and what it may be."""
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a mapping, got {check.describe(data)}")
    if data.get("format") != FORMAT:
        raise ValueError(f"{where}: not a {FORMAT} (its 'format' is {check.describe(data.get('format'))})")
    missing = sorted(set(_REQUIRED) - set(data))
    extra = sorted(set(data) - set(_FILE_FIELDS))
    if missing or extra:
        raise ValueError(f"{where}: {'missing' if missing else 'unknown'} field(s) {missing or extra}")
    for key, kind in _FILE_FIELDS.items():
        if key in data:
            check.json_type(f"{where}.{key}", data[key], kind)
    if data["version"] != FORMAT_VERSION:
        raise ValueError(f"{where}: format version {data['version']}, expected {FORMAT_VERSION}")
    if len(data["obstacles"]) > MAX_OBSTACLES:
        raise ValueError(
            f"{where}: {len(data['obstacles'])} obstacles, more than MAX_OBSTACLES = {MAX_OBSTACLES}"
        )
    return data


@dataclass(frozen=True)
class World:
    """Static obstacles on the floor the formation drives on.

    Attributes
    ----------
    obstacles : tuple of Circle, Rectangle or Polygon
        At most ``MAX_OBSTACLES``; they may touch or overlap (a non-convex obstacle is several
        convex ones). ``()``: the paper's empty floor.
    name : str
        A label for figures and files, at most 100 printable characters.
    """

    obstacles: tuple = ()
    name: str = ""

    def __post_init__(self):
        obs = self.obstacles
        if not isinstance(obs, list | tuple):
            raise ValueError(
                f"obstacles must be a tuple of Circle, Rectangle or Polygon, got {type(obs).__name__}"
            )
        if len(obs) > MAX_OBSTACLES:
            raise ValueError(
                f"obstacles must number at most MAX_OBSTACLES = {MAX_OBSTACLES} ({_WHY_MAX}), got {len(obs)}"
            )
        for i, o in enumerate(obs):
            _shape(f"obstacles[{i}]", o)
        object.__setattr__(self, "obstacles", tuple(obs))
        name = self.name
        if not isinstance(name, str) or len(name) > _NAME_LENGTH or not name.isprintable():
            shown = repr(name)[:40] if isinstance(name, str) else type(name).__name__
            raise ValueError(
                f"name must be a str of at most {_NAME_LENGTH} printable characters, got {shown}"
            )

    @classmethod
    def free(cls) -> World:
        """The paper's world: no obstacles."""
        return cls((), "free")

    def __len__(self) -> int:
        return len(self.obstacles)

    def bounds(self) -> tuple[float, float, float, float] | None:
        """``(xmin, ymin, xmax, ymax)`` [m] of all obstacles; None for an empty world."""
        if not self.obstacles:
            return None
        b = np.array([o.bounds() for o in self.obstacles])
        return float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()), float(b[:, 3].max())

    def contains(self, points):
        """Whether each point of ``points`` (..., 2) [m] lies in some obstacle; shape (...)."""
        p = _points(points)
        out = np.zeros(p.shape[:-1], dtype=bool)
        for o in self.obstacles:
            out |= o.contains(p)
        return out

    def distance(self, points):
        """Distance [m] from each point of ``points`` (..., 2) to the nearest obstacle (0 inside,
        inf in an empty world); shape (...)."""
        p = _points(points)
        out = np.full(p.shape[:-1], np.inf)
        for o in self.obstacles:
            out = np.minimum(out, o.distance(p))
        return out

    def to_dict(self) -> dict:
        """The world as plain JSON-ready data, with its ``format`` and ``version``."""
        return {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "name": self.name,
            "obstacles": [_shape_to_dict(o) for o in self.obstacles],
        }

    @classmethod
    def from_dict(cls, data, where: str = "world") -> World:
        """Inverse of :meth:`to_dict`; one-line ValueError for a wrong format or version, a
        missing or unknown field, a field of another JSON type, an unknown shape type or an
        invalid value, naming the field from ``where`` (e.g. ``world.obstacles[2].radius``)."""
        data = _world_fields(data, where)
        obs = data["obstacles"]
        shapes = tuple(_shape_from_dict(o, f"{where}.obstacles[{i}]") for i, o in enumerate(obs))
        try:
            return cls(shapes, data.get("name", ""))
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None


def _dumps(world: World) -> bytes:
    d = world.to_dict()
    rows = [f"    {json.dumps(o, allow_nan=False)}" for o in d.pop("obstacles")]
    head = ",\n".join(f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in d.items())
    body = "[\n" + ",\n".join(rows) + "\n  ]" if rows else "[]"
    return f'{{\n{head},\n  "obstacles": {body}\n}}\n'.encode()


def save_world(world: World, path) -> Path:
    """Write ``world`` as JSON to ``path`` in one step (one obstacle a line); returns the path."""
    check.instance("world", world, World)
    return atomic_write(Path(check.path("path", path)), _dumps(world))


class _NonFinite(Exception):
    pass


def _refuse(name: str):
    raise _NonFinite(name)


def load_world(path) -> World:
    """Read a world written by :func:`save_world` (or by hand in the same format).

    Raises
    ------
    ValueError
        In one line naming the file and the problem: missing, not a regular file, larger
        than ``MAX_WORLD_BYTES``, not UTF-8 JSON, NaN or Infinity in it, not a
        formation-lab world or of another version, a missing or unknown field, an unknown
        shape type or a value its shape refuses.
    """
    p = Path(check.path("path", path))
    raw = read_bounded(p, MAX_WORLD_BYTES, "world file")
    try:
        data = json.loads(raw.decode("utf-8"), parse_constant=_refuse)
    except UnicodeDecodeError:
        raise ValueError(f"{p}: not UTF-8 text, so not a world file") from None
    except _NonFinite as exc:
        raise ValueError(f"{p}: holds {exc}, not a finite number (a world's numbers are finite)") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p}: not valid JSON ({exc.msg}, line {exc.lineno} column {exc.colno})") from None
    except ValueError as exc:  # an integer of more digits than Python converts
        raise ValueError(f"{p}: not a world file ({str(exc).splitlines()[0]})") from None
    except RecursionError:
        raise ValueError(f"{p}: nested too deeply to be a world file") from None
    try:
        return World.from_dict(data)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None
    except RecursionError:
        raise ValueError(f"{p}: nested too deeply to be a world file") from None


class WorldArrays(NamedTuple):
    """A world laid out for compiled kernels (:func:`pack`); contiguous arrays.

    Attributes
    ----------
    circles : ndarray, shape (C, 3), float64
        ``[x, y, radius]`` [m] of each circle; obstacle ids 0 .. C-1.
    poly : ndarray, shape (P, VMAX, 2), float64
        CCW vertices [m] of each polygon or rectangle, rows past its count NaN; ids C .. C+P-1.
        ``VMAX = max(3, most vertices of any polygon)``.
    poly_n : ndarray, shape (P,), int64
        Number of vertices of each polygon (4 for a rectangle).
    """

    circles: np.ndarray
    poly: np.ndarray
    poly_n: np.ndarray


def obstacle_order(world: World) -> np.ndarray:
    """The world's obstacle indices in :func:`pack`'s id order, (n,) int64: circles first, then
    polygons and rectangles, each in the world's order. ``world.obstacles[order[id]]`` is the
    obstacle with that id."""
    check.instance("world", world, World)
    circles = [i for i, o in enumerate(world.obstacles) if isinstance(o, Circle)]
    others = [i for i, o in enumerate(world.obstacles) if not isinstance(o, Circle)]
    return np.array(circles + others, dtype=np.int64)


def pack(world: World) -> WorldArrays:
    """The world as arrays for compiled kernels (see :class:`WorldArrays`, :func:`obstacle_order`)."""
    check.instance("world", world, World)
    circles = [(o.x, o.y, o.radius) for o in world.obstacles if isinstance(o, Circle)]
    polys = [o.polygon() for o in world.obstacles if not isinstance(o, Circle)]
    vmax = max([3] + [len(v) for v in polys])
    poly = np.full((len(polys), vmax, 2), np.nan)
    for k, v in enumerate(polys):
        poly[k, : len(v)] = v
    return WorldArrays(
        circles=np.ascontiguousarray(np.array(circles, dtype=np.float64).reshape(-1, 3)),
        poly=np.ascontiguousarray(poly),
        poly_n=np.array([len(v) for v in polys], dtype=np.int64),
    )


# ---- generated worlds ---------------------------------------------------------------------


def _region(region) -> np.ndarray:
    reg = check.real_array("region", region, shape=(4,), what="(4,) = (xmin, ymin, xmax, ymax) [m]")
    if not (reg[0] < reg[2] and reg[1] < reg[3]):
        raise ValueError(f"region must have xmin < xmax and ymin < ymax, got {tuple(reg.tolist())}")
    if np.abs(reg).max() > MAX_EXTENT:
        raise ValueError(f"region must be within +/-{MAX_EXTENT:g} m, got {tuple(reg.tolist())}")
    return reg


def _kinds(kinds) -> tuple[str, ...]:
    if isinstance(kinds, str):
        kinds = (kinds,)
    if not isinstance(kinds, list | tuple) or not kinds:
        raise ValueError(f"kinds must be a non-empty sequence of {', '.join(map(repr, SHAPE_KINDS))}")
    out = tuple(check.choice("kinds", k, SHAPE_KINDS) for k in kinds)
    if len(set(out)) != len(out):
        raise ValueError(f"kinds must not repeat a shape, got {out}")
    return out


def _draw_shape(rng, kind: str, s: float):
    """A shape of half-size ``s`` about the origin: (maker of it at a centre, local bounds, radius)."""
    if kind == "circle":
        return (lambda cx, cy: Circle(cx, cy, s)), (-s, -s, s, s), s
    if kind == "rectangle":
        aspect, angle = rng.uniform(1.0, 3.0), rng.uniform(0.0, math.pi)
        length, width = 2.0 * s, 2.0 * s / aspect
        b = _bounds_of(Rectangle(0.0, 0.0, length, width, angle).polygon())
        return (lambda cx, cy: Rectangle(cx, cy, length, width, angle)), b, math.hypot(s, s / aspect)
    n = int(rng.integers(3, 8))
    steps = 1.0 + rng.random(n)
    turn = rng.uniform(0.0, 2.0 * math.pi)
    a = turn + 2.0 * math.pi * np.concatenate([[0.0], np.cumsum(steps[:-1])]) / steps.sum()
    local = s * np.column_stack([np.cos(a), np.sin(a)])
    return (lambda cx, cy: Polygon(tuple(map(tuple, local + (cx, cy))))), _bounds_of(local), s


@dataclass(frozen=True, eq=False)
class KeepClear:
    """Points a random world keeps free of obstacles, and how far.

    Attributes
    ----------
    points : array_like (K, 2)
        Points [m] to keep free, e.g. the leader's sampled path; held as a float array.
    clearance : float
        Least distance [m] from a point to any obstacle, >= 0.
    """

    points: np.ndarray
    clearance: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "points", check.points_array("keep_clear", self.points))
        object.__setattr__(self, "clearance", check.non_negative("clearance", self.clearance))


def random_world(
    seed,
    count,
    *,
    region,
    size=(0.03, 0.08),
    kinds=SHAPE_KINDS,
    keep_clear=None,
    min_gap=0.0,
    max_tries=10_000,
) -> World:
    """A seeded random cluttered world of ``count`` obstacles, none overlapping.

    The distribution: obstacles are drawn one after another from ``numpy.random.default_rng(seed)``
    until ``count`` are placed. Each candidate is

    1. a kind, uniform among ``kinds``;
    2. a half-size ``s`` [m], uniform in ``size``; then for a circle its radius ``s``; for a
       rectangle a length ``2 s``, an aspect ratio uniform in [1, 3] (width ``2 s / aspect``)
       and an angle uniform in [0, pi); for a polygon 3 to 7 vertices (uniform) on the circle
       of radius ``s``, the angles between consecutive vertices proportional to independent
       ``1 + U(0, 1)`` (so each is between ``2 pi / (2 n - 1)`` and ``4 pi / (n + 1)``, never
       above pi: the polygon is convex with that circumradius), turned by a uniform angle;
    3. a centre uniform over the positions where the shape's bounding box lies in ``region``.

    A candidate is rejected if it comes within ``keep_clear.clearance`` of a point of
    ``keep_clear`` (or covers one), or within ``min_gap`` of a placed obstacle (or touches
    one). The same arguments give the same world, and the first ``k`` obstacles of a world do
    not depend on ``count`` (each is drawn before the next).

    Parameters
    ----------
    seed : int
        Seed of the generator, >= 0.
    count : int
        Number of obstacles, 0 to ``MAX_OBSTACLES``.
    region : (xmin, ymin, xmax, ymax)
        Box [m] that holds every obstacle whole.
    size : (low, high)
        Range of the half-size [m], 0 < low <= high.
    kinds : sequence of str
        Shapes to draw from, among ``SHAPE_KINDS``.
    keep_clear : KeepClear or array_like (K, 2), optional
        Points to keep free and their clearance; bare points are kept free with clearance 0.
    min_gap : float
        Least distance [m] between two obstacles, >= 0.
    max_tries : int
        Most candidates drawn in all, >= 1; beyond it a ValueError says how many were placed.
    """
    seed = check.integer("seed", seed, minimum=0, maximum=2**63 - 1)
    count = check.integer("count", count, minimum=0)
    if count > MAX_OBSTACLES:
        raise ValueError(f"count must be at most MAX_OBSTACLES = {MAX_OBSTACLES} ({_WHY_MAX}), got {count}")
    reg = _region(region)
    lo, hi = check.real_array("size", size, shape=(2,), what="(2,) = (low, high) [m]").tolist()
    if not 0.0 < lo <= hi <= MAX_EXTENT:
        raise ValueError(f"size must be (low, high) with 0 < low <= high <= {MAX_EXTENT:g} m, got {(lo, hi)}")
    kinds = _kinds(kinds)
    if keep_clear is not None and not isinstance(keep_clear, KeepClear):
        keep_clear = KeepClear(keep_clear)
    min_gap = check.non_negative("min_gap", min_gap)
    max_tries = check.integer("max_tries", max_tries, minimum=1, maximum=10**7)

    rng = np.random.default_rng(seed)
    placed = _Placed(min_gap)
    for _ in range(max_tries):
        if len(placed.shapes) == count:
            break
        kind = kinds[int(rng.integers(len(kinds)))]
        make, (bx0, by0, bx1, by1), radius = _draw_shape(rng, kind, rng.uniform(lo, hi))
        x_lo, x_hi, y_lo, y_hi = reg[0] - bx0, reg[2] - bx1, reg[1] - by0, reg[3] - by1
        if x_lo > x_hi or y_lo > y_hi:
            continue  # this shape does not fit in the region
        cx, cy = rng.uniform(x_lo, x_hi), rng.uniform(y_lo, y_hi)
        shape = make(cx, cy)
        reach = radius * (1.0 + 1e-9) + 1e-12  # the bounding circle, rounding included
        if _inside(shape.bounds(), reg) and _clear_of(shape, cx, cy, reach, keep_clear):
            placed.add_if_apart(shape, cx, cy, reach)
    if len(placed.shapes) < count:
        raise ValueError(
            f"random_world placed only {len(placed.shapes)} of count = {count} obstacles in "
            f"max_tries = {max_tries:,} draws; lower count, size, min_gap or clearance, or enlarge region"
        )
    return World(tuple(placed.shapes), f"random_world(seed={seed}, count={count})")


def _inside(bounds, region) -> bool:
    """Whether the bounding box ``bounds`` lies in ``region`` (not out by a rounding error)."""
    return not (
        bounds[0] < region[0] or bounds[1] < region[1] or bounds[2] > region[2] or bounds[3] > region[3]
    )


def _clear_of(shape, cx: float, cy: float, reach: float, keep: KeepClear | None) -> bool:
    """Whether ``shape`` (centre ``cx, cy``, bounding radius ``reach``) keeps clear of ``keep``."""
    if keep is None or not len(keep.points):
        return True
    pts = keep.points
    near = pts[np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) <= reach + keep.clearance]
    if not len(near):
        return True
    d = float(shape.distance(near).min())
    return not (d < keep.clearance or d <= 0.0)


class _Placed:
    """The obstacles of a random world placed so far, with their bounding circles."""

    def __init__(self, min_gap: float):
        self.min_gap = min_gap
        self.shapes: list = []
        self.centres: list = []
        self.radii: list = []

    def add_if_apart(self, shape, cx: float, cy: float, reach: float) -> None:
        """Place ``shape`` unless it comes within ``min_gap`` of a placed one (or touches it)."""
        if self.shapes:
            centres = np.array(self.centres)
            apart = np.hypot(centres[:, 0] - cx, centres[:, 1] - cy) - np.array(self.radii)
            close = np.flatnonzero(apart <= reach + self.min_gap)
            if any((g := gap(shape, self.shapes[i])) < self.min_gap or g <= 0.0 for i in close):
                return
        self.shapes.append(shape)
        self.centres.append((cx, cy))
        self.radii.append(reach)


#: [m] thickness of the corridor's walls.
WALL_THICKNESS = 0.02
#: [m] default least distance from a corridor's obstacles to the leader's swept band: a
#: follower's diameter (2 R_R = 0.13 m, ``2 * RobotParams().radius``), so that one fits between
#: an obstacle and the leader.
CORRIDOR_CLEARANCE = 0.13


def _regular(n: int, radius: float, turn: float) -> np.ndarray:
    a = turn + 2.0 * math.pi * np.arange(n) / n
    return radius * np.column_stack([np.cos(a), np.sin(a)])


@dataclass(frozen=True)
class Corridor:
    """The layout of a corridor of obstacles (:func:`formation_lib.scenarios.corridor` lays it
    across a formation's node paths; see there for the course it makes).

    In the leader's start frame (x ahead, y to its left), each row of obstacles lies on one
    lateral offset of the nodes, from ``start`` to ``length``, between two walls.
    """

    length: float = 1.5  # [m] extent of the corridor ahead of the leader's start, > 0
    width: float = 1.4  # [m] distance between the walls' inner faces, > 0
    start: float = 0.3  # [m] x of the first obstacle's centre, in [0, length)
    spacing: float = 0.3  # [m] distance between consecutive obstacles of a row, > 2 size
    size: float = 0.04  # [m] characteristic half-size of each obstacle, > 0
    clearance: float = CORRIDOR_CLEARANCE  # [m] least distance to the leader's band and the walls, >= 0
    walls: bool = True  # whether to add the two walls

    def __post_init__(self):
        length = _size("length", self.length)
        width = _size("width", self.width)
        start = check.finite("start", self.start)
        if not 0.0 <= start < length:
            raise ValueError(f"start must be in [0, length) = [0, {length:g}), got {start!r}")
        size = _size("size", self.size)
        spacing = _size("spacing", self.spacing)
        if spacing <= 2.0 * size:
            raise ValueError(
                f"spacing must exceed 2 size = {2 * size:g} m (obstacles of a row apart), got {spacing!r}"
            )
        clearance = check.non_negative("clearance", self.clearance)
        walls = check.flag("walls", self.walls)
        for name, value in zip(
            ("length", "width", "start", "spacing", "size", "clearance", "walls"),
            (length, width, start, spacing, size, clearance, walls),
        ):
            object.__setattr__(self, name, value)

    def world(self, lateral, band: float, start_pose=(0.0, 0.0, 0.0), behind: float = 0.0) -> World:
        """The corridor for nodes at the lateral offsets ``lateral`` [m] behind a leader.

        Parameters
        ----------
        lateral : sequence of float
            Each node's lateral offset ``D_i sin(Phi_i)`` [m]; one row of obstacles per distinct
            offset (offsets within a nanometre share a row).
        band : float
            [m] Half-width of the band the leader's body sweeps; every obstacle stays
            ``clearance`` from it.
        start_pose : (x, y, theta)
            The leader's start pose: the frame the corridor is laid out in.
        behind : float
            [m] How far behind the leader's start the walls begin (the followers' start line).
        """
        rows = []  # distinct node offsets (nodes within a nanometre across share a row)
        for y in sorted(float(v) for v in lateral):
            if not rows or y - rows[-1] > 1e-9:
                rows.append(y)
        local = [shape for j, y in enumerate(rows) for shape in self._row(j, y, len(rows), band)]
        if self.walls:
            local += self._walls(behind)
        if len(local) > MAX_OBSTACLES:
            raise ValueError(
                f"corridor: length = {self.length:g} m at spacing = {self.spacing:g} m needs {len(local)} "
                f"obstacles, more than MAX_OBSTACLES = {MAX_OBSTACLES}; shorten it or space them more"
            )
        return World(tuple(_place(o, start_pose) for o in local), "corridor")

    def _row(self, j: int, y: float, n_rows: int, band: float) -> list:
        """Row ``j`` of ``n_rows``, on the node offset ``y``: shapes in the leader's start frame."""
        size, side, out, k = self.size, (1.0 if y >= 0.0 else -1.0), [], 0
        while (x := self.start + (k + j / n_rows) * self.spacing) + size <= self.length:
            kind = (j + k) % 3
            if kind == 0:
                shape = Circle(x, y, size)
            elif kind == 1:
                shape = Rectangle(x, y, 2.0 * size, size, side * math.pi / 6.0)
            else:
                shape = Polygon(
                    tuple(map(tuple, _regular(5, size, math.pi / 2.0 + j * math.pi / 5.0) + (x, y)))
                )
            self._check_clear(shape, y, band)
            out.append(shape)
            k += 1
        return out

    def _check_clear(self, shape, y: float, band: float) -> None:
        _, y0, _, y1 = shape.bounds()
        inner = y0 if y0 > 0.0 else (-y1 if y1 < 0.0 else 0.0)
        if inner - band < self.clearance:
            raise ValueError(
                f"corridor: an obstacle of size = {self.size:g} m on the node row y = {y:+.4f} m comes "
                f"within {max(inner - band, 0.0):.4f} m of the leader's swept band (|y| <= {band:.4f} m), "
                f"less than clearance = {self.clearance:g} m; lower size or clearance, or widen the formation"
            )
        if self.walls and 0.5 * self.width - max(abs(y0), abs(y1)) < self.clearance:
            raise ValueError(
                f"corridor: width = {self.width:g} m leaves less than clearance = {self.clearance:g} m "
                f"between the walls and the obstacles on the row y = {y:+.4f} m; widen the corridor"
            )

    def _walls(self, behind: float) -> list:
        """The two walls, from ``behind`` the leader's start to ``length``."""
        x0 = -behind
        return [
            Rectangle(
                0.5 * (x0 + self.length),
                sign * 0.5 * (self.width + WALL_THICKNESS),
                self.length - x0,
                WALL_THICKNESS,
            )
            for sign in (-1.0, 1.0)
        ]


def _place(shape, pose):
    """``shape`` given in the frame of ``pose`` = (x, y, theta), in the world's frame."""
    x0, y0, th = pose
    if (x0, y0, th) == (0.0, 0.0, 0.0):
        return shape
    c, s = math.cos(th), math.sin(th)

    def to_world(x, y):
        return x0 + c * x - s * y, y0 + s * x + c * y

    if isinstance(shape, Circle):
        return Circle(*to_world(shape.x, shape.y), shape.radius)
    if isinstance(shape, Rectangle):
        return Rectangle(*to_world(shape.x, shape.y), shape.length, shape.width, shape.angle + th)
    return Polygon(tuple(to_world(x, y) for x, y in shape.vertices))
