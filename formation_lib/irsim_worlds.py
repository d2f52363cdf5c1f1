"""Worlds both ways between this library and IR-SIM: a :class:`~formation_lib.world.World`
as IR-SIM's ``obstacle:`` entries (and a YAML file), and an IR-SIM YAML world's obstacles as
a ``World``.

IR-SIM (PyPI ``ir-sim``) describes an obstacle by a ``shape`` in its own frame and a
``state`` ``[x, y, theta]`` that places it: a ``circle`` of ``radius``, a ``rectangle`` of
``length`` (along its x axis) and ``width``, a ``polygon`` of ``vertices``. This module maps
each of the three kinds of :mod:`formation_lib.world` onto one of those (a circle at its
centre, a rectangle at its centre and angle, a polygon in world coordinates at the origin)
and back; IR-SIM's other obstacles (line strings, maps, random polygons, moving obstacles)
have no counterpart here and are refused in one line. Nothing here imports IR-SIM: the
conversion is plain data, PyYAML reads and writes the files.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .files import atomic_write
from .world import Circle, Polygon, Rectangle, World

#: IR-SIM's obstacle shapes that have a counterpart in :mod:`formation_lib.world`.
IRSIM_SHAPES = ("circle", "rectangle", "polygon")


def obstacle_entries(world: World) -> list[dict]:
    """``world``'s obstacles as IR-SIM ``obstacle:`` entries (plain data, static bodies)."""
    if not isinstance(world, World):
        raise ValueError(f"world must be a formation_lib.world.World, got {type(world).__name__}")
    rows = []
    for o in world.obstacles:
        if isinstance(o, Circle):
            shape, state = {"name": "circle", "radius": o.radius}, [o.x, o.y, 0.0]
        elif isinstance(o, Rectangle):
            shape, state = {"name": "rectangle", "length": o.length, "width": o.width}, [o.x, o.y, o.angle]
        else:
            shape, state = {"name": "polygon", "vertices": [list(v) for v in o.vertices]}, [0.0, 0.0, 0.0]
        rows.append({"shape": shape, "state": state, "static": True})
    return rows


def irsim_world_text(world: World, extent=(-5.0, -5.0, 10.0, 10.0), dt: float = 0.01) -> str:
    """An IR-SIM YAML world holding ``world``'s obstacles: ``extent`` = (x0, y0, width, height) [m]
    of its floor, ``dt`` [s] its step time."""
    import yaml

    x0, y0, width, height = (float(v) for v in extent)
    if not (width > 0.0 and height > 0.0):
        raise ValueError(f"extent: width and height must be > 0 [m], got {width!r} and {height!r}")
    config = {
        "world": {"width": width, "height": height, "offset": [x0, y0], "step_time": dt, "sample_time": dt},
        "obstacle": obstacle_entries(world),
    }
    return yaml.safe_dump(config, sort_keys=False)


def save_irsim_world(world: World, path, extent=(-5.0, -5.0, 10.0, 10.0), dt: float = 0.01) -> Path:
    """Write ``world`` as an IR-SIM YAML world at ``path`` (atomically); returns the path."""
    path = Path(path)
    atomic_write(path, irsim_world_text(world, extent, dt).encode())
    return path


def _states(entry: dict, where: str) -> list:
    """The states ``[x, y, theta]`` of an entry's ``number`` bodies (IR-SIM's manual distribution)."""
    number = entry.get("number", 1)
    if not isinstance(number, int) or number < 1:
        raise ValueError(f"{where}.number: must be a positive integer, got {number!r}")
    dist = (entry.get("distribution") or {"name": "manual"}).get("name", "manual")
    if dist != "manual":
        raise ValueError(f"{where}.distribution: only 'manual' placements have a World, got {dist!r}")
    state = entry.get("state", [0.0, 0.0, 0.0])
    rows = state if state and isinstance(state[0], list | tuple) else [state]
    if len(rows) < number:  # IR-SIM repeats the last state given
        rows = list(rows) + [rows[-1]] * (number - len(rows))
    out = []
    for s in rows[:number]:
        if not isinstance(s, list | tuple) or len(s) < 2:
            raise ValueError(f"{where}.state: must be [x, y] or [x, y, theta], got {s!r}")
        out.append((float(s[0]), float(s[1]), float(s[2]) if len(s) > 2 else 0.0))
    return out


def _shape(shape: dict, state, where: str):
    """One IR-SIM shape placed at ``state`` as a shape of :mod:`formation_lib.world`."""
    name = shape.get("name") if isinstance(shape, dict) else None
    if name not in IRSIM_SHAPES:
        raise ValueError(f"{where}.shape.name: a World holds {', '.join(IRSIM_SHAPES)} only, got {name!r}")
    x, y, th = state
    try:
        if name == "circle":
            centre = shape.get("center", [0.0, 0.0])
            c, s = math.cos(th), math.sin(th)
            cx, cy = x + c * centre[0] - s * centre[1], y + s * centre[0] + c * centre[1]
            return Circle(cx, cy, shape.get("radius", 0.2))
        if name == "rectangle":
            if shape.get("wheelbase") is not None:
                raise ValueError("a rectangle off its centre (wheelbase) has no World shape")
            return Rectangle(x, y, shape.get("length", 1.0), shape.get("width", 1.0), th)
        v = np.asarray(shape.get("vertices"), dtype=float)
        if v.ndim != 2 or v.shape[1] != 2:
            raise ValueError(f"vertices must be [[x, y], ...], got {shape.get('vertices')!r}")
        c, s = math.cos(th), math.sin(th)
        placed = v @ np.array([[c, s], [-s, c]]) + (x, y)
        return Polygon(tuple(map(tuple, placed)))
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{where}.shape: {exc}") from None


def world_from_irsim(config: dict, name: str = "") -> World:
    """The obstacles of an IR-SIM world ``config`` (its parsed YAML) as a :class:`World`.

    Each obstacle entry's ``number`` bodies (IR-SIM's ``manual`` distribution: one ``state``
    each) become one shape each, in order; the robots and the floor are not obstacles.
    A moving obstacle (a ``behavior``) or a shape other than :data:`IRSIM_SHAPES` is refused.
    """
    if not isinstance(config, dict):
        raise ValueError(f"config must be a mapping (an IR-SIM world), got {type(config).__name__}")
    entries = config.get("obstacle") or []
    if not isinstance(entries, list):
        raise ValueError(f"obstacle: must be a list of entries, got {type(entries).__name__}")
    shapes = []
    for i, entry in enumerate(entries):
        where = f"obstacle[{i}]"
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: must be a mapping, got {type(entry).__name__}")
        if entry.get("behavior"):
            raise ValueError(f"{where}.behavior: a World's obstacles are static, got a moving one")
        states = _states(entry, where)
        shape = entry.get("shape", {"name": "circle"})
        forms = shape if isinstance(shape, list) else [shape] * len(states)
        shapes += [_shape(forms[min(q, len(forms) - 1)], st, where) for q, st in enumerate(states)]
    return World(tuple(shapes), name)


def load_irsim_world(path) -> World:
    """The obstacles of the IR-SIM YAML world at ``path`` as a :class:`World` (:func:`world_from_irsim`)."""
    import yaml

    path = Path(path)
    try:
        config = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"path: {path.name} is not YAML ({type(exc).__name__})") from None
    return world_from_irsim(config or {}, path.stem[:100])
