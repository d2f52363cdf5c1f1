"""On-line leader detection from sequential range data, section IV.

The robots keep the range points they have seen and fit the heuristic ellipse of
:mod:`formation_lib.ellipse` to them; the ellipse's centre is their estimate of the leader's
position. Two facts make this cheap and exact:

* **The hull suffices.** The farthest pair of a set is a pair of its convex-hull vertices,
  and each ``b_i`` of eq. (20) is a quasi-convex function of the point (its sub-level sets
  are ellipses), so its maximum over the set is attained at a hull vertex too. The heuristic
  ellipse of the hull is therefore the heuristic ellipse of all the points, and the store
  keeps only the hull (tested against the all-pairs method on random sets).
* **The data ride on the leader.** The paper accumulates points while the leader moves. The
  followers know the leader's velocities and orientation at every sample, so between two
  samples they move the stored points with the leader's known rigid motion: the exact-arc
  translation of the leader (from its speed and heading, exact) and its rotation
  ``omega_MT dt`` about the robots' current estimate of its centre (the only centre they
  have). On straight stretches this keeps the points on the leader's body exactly; on a
  curve a centre error ``e`` displaces them by about ``|e| omega_MT dt`` a sample.

This is the reference implementation; the fast engine (:mod:`formation_lib.engine`) runs a
compiled twin of the store, step for step the same, tested against this one.
"""

from __future__ import annotations

import numpy as np

from . import _validate as check
from .ellipse import EPS, Ellipse, ellipse_from_pair, farthest_pair
from .enclosing import get_method

MEMORIES = ("sequential", "current")


def convex_hull(points) -> np.ndarray:
    """Vertices of the convex hull, counter-clockwise, without collinear or repeated points.

    Andrew's monotone chain, O(n log n). One or two distinct points are returned as they are.
    """
    p = check.real_array("points", points, trailing=(2,), what="(..., 2)").reshape(-1, 2)
    p = np.unique(p, axis=0)  # sorted by x, then y
    if len(p) <= 2:
        return p

    def half(seq):
        out = []
        for q in seq:
            while len(out) >= 2:
                (ox, oy), (ax, ay) = out[-2], out[-1]
                if (ax - ox) * (q[1] - oy) - (ay - oy) * (q[0] - ox) > 0.0:
                    break
                out.pop()
            out.append((q[0], q[1]))
        return out

    pts = [tuple(q) for q in p.tolist()]
    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def hull_ellipse(hull, eps: float = EPS) -> Ellipse:
    """The heuristic ellipse of the points whose convex hull is ``hull`` (any n >= 1)."""
    h = np.asarray(hull, dtype=float)
    i, j = farthest_pair(h)  # all pairs of the hull's vertices, with the ellipse's tie rule
    return ellipse_from_pair(h, i, j, eps)


class PointStore:
    """The range points one robot (or, pooled, the whole group) has gathered on the leader.

    Parameters
    ----------
    memory : {"sequential", "current"}
        ``"sequential"`` keeps every point ever seen, as the paper does; ``"current"`` keeps
        only the latest sample's points, for comparison.
    eps : float
        Threshold of the heuristic [m].
    method : str
        Enclosing method of :mod:`formation_lib.enclosing`. For a hull-invariant method
        (the paper's heuristic) only the convex hull of the points is kept.
    min_points : int
        Points needed before the first detection (the paper's n_data >= 3).
    """

    def __init__(
        self, memory: str = "sequential", eps: float = EPS, method: str = "heuristic", min_points: int = 3
    ):
        self.memory = check.choice("memory", memory, MEMORIES)
        if not isinstance(min_points, int) or min_points < 3:
            raise ValueError(f"min_points must be an integer >= 3, got {min_points!r}")
        self.min_points = min_points
        self.eps = check.positive("eps", eps)
        self.method = get_method(method)
        self.points = np.empty((0, 2))  # the hull for a hull-invariant method, else all points
        self.n_points = 0  # points the current ellipse is built from (n_data)

    def _reduce(self, pts):
        return convex_hull(pts) if self.method.hull_invariant else pts

    def add(self, points) -> bool:
        """Add one sample's hits (rows with NaN are misses).

        True if the ellipse is due: the stored set changed, or the store has just become
        :attr:`ready` (points inside an unchanged hull still count towards n_data; whether
        nearly collinear points change the hull depends on rounding, so the first detection
        must not wait for it).
        """
        new = check.real_array("points", points, trailing=(2,), allow_nan=True, what="(..., 2)")
        new = new.reshape(-1, 2)
        new = new[np.isfinite(new).all(axis=1)]
        if self.memory == "current":
            changed = len(new) > 0 or len(self.points) > 0
            self.points = self._reduce(new) if len(new) else np.empty((0, 2))
            self.n_points = len(new)
            return changed
        if len(new) == 0:
            return False
        was_ready = self.ready
        self.n_points += len(new)
        old = self.points
        self.points = self._reduce(np.vstack([old, new]))
        changed = len(old) != len(self.points) or not np.array_equal(old, self.points)
        return changed or (self.ready and not was_ready)

    def carry(self, center, displacement, dtheta: float) -> None:
        """Move the stored points with the leader's rigid motion over one sample.

        ``p <- center + displacement + R(dtheta) (p - center)``, see the module notes.
        """
        center = check.real_array("center", center, shape=(2,), what="(2,)")
        displacement = check.real_array("displacement", displacement, shape=(2,), what="(2,)")
        dtheta = check.finite("dtheta", dtheta)
        if len(self.points) == 0:
            return
        c, s = np.cos(dtheta), np.sin(dtheta)
        rel = self.points - np.asarray(center)
        rot = np.stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]], axis=-1)
        self.points = rot + np.asarray(center) + np.asarray(displacement)

    @property
    def ready(self) -> bool:
        """Whether there are enough data to detect (the paper's n_data >= 3)."""
        return self.n_points >= self.min_points

    def ellipse(self) -> Ellipse:
        """The enclosing ellipse of the stored points (requires :attr:`ready`)."""
        if not self.ready:
            raise ValueError(
                f"points: need at least {self.min_points} points to detect, have {self.n_points}"
            )
        if self.method.name == "heuristic":
            return hull_ellipse(self.points, self.eps)  # already a hull
        return self.method.fit(self.points, self.eps)
