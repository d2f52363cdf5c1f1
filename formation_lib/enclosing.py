"""Enclosing methods that can serve as the leader detector (``DetectionParams.method``).

The paper's detector is the heuristic of section IV-A. Every method here maps a point set
``(n, 2)`` and the threshold ``eps`` [m] to an :class:`~formation_lib.ellipse.Ellipse` whose
centre is the leader estimate. A method flagged ``hull_invariant`` depends on the points only
through their convex hull, so the point stores may keep the hull alone; other methods get
every stored point.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .ellipse import Ellipse


@dataclass(frozen=True)
class EnclosingMethod:
    """A detector: ``fit(points, eps) -> Ellipse``."""

    name: str
    fit: Callable[[np.ndarray, float], Ellipse]
    hull_invariant: bool
    description: str


def _heuristic(points, eps):
    from .detection import convex_hull, hull_ellipse  # the hull gives the same ellipse, faster

    return hull_ellipse(convex_hull(points), eps)


METHODS: dict[str, EnclosingMethod] = {
    "heuristic": EnclosingMethod(
        "heuristic", _heuristic, True, "farthest pair and largest b_i, section IV-A (the paper's)"
    ),
}


def get_method(name: str) -> EnclosingMethod:
    """The registered method ``name``; ValueError naming the allowed ones otherwise."""
    if name not in METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {name!r}")
    return METHODS[name]
