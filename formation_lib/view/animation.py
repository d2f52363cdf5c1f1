"""The formation seen from the leader: the virtual structure of eq. (1) standing still.

:class:`FormationAnimation` draws one sample of a run in the leader's own frame (origin at
the centre of its square, x along its heading). There the secondary targets are fixed points
at ``D_i (cos Phi_i, sin Phi_i)``, so the robots' approach to their nodes, the infrared beams
of Fig. 5 and the ellipse of section IV can be followed without the leader's motion
sweeping the picture along. :meth:`FormationAnimation.show` moves the existing artists to
another sample, so a Play widget can step through a run at interactive speed; the axes'
limits are fixed for a run.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Ellipse as EllipsePatch

from .. import _validate as check
from ..sensing import cast_rays
from .leader_frame import leader_frame_view
from .plotting import LEADER_COLOR, draw_formation, robot_color, update_formation

_SHARED_COLOR = "tab:red"  # the pooled ellipse of the cooperative mode, as in Figs. 9 and 11


def _segments(starts, ends) -> tuple[np.ndarray, np.ndarray]:
    """x and y of separate segments in one line: start, end, NaN break, ..."""
    xy = np.full((3 * len(starts), 2), np.nan)
    xy[0::3], xy[1::3] = starts, ends
    return xy[:, 0], xy[:, 1]


class FormationAnimation:
    """One sample of a run in the leader's frame: robots, nodes, beams and ellipses.

    Parameters
    ----------
    result : SimResult
    ax : matplotlib Axes, optional
    trail : float
        Length of the robots' paths drawn behind them [s].

    Attributes
    ----------
    figure : matplotlib Figure
    ax : matplotlib Axes
    result : SimResult
    view : LeaderFrameView
        ``result`` in the leader's frame.
    k : int
        The sample shown.

    Notes
    -----
    The beams are cast again from the recorded poses without noise (the readings of the
    paper's noiseless sensors); the ellipses are those the robots used at sample ``k``.
    """

    def __init__(self, result, ax=None, trail: float = 5.0):
        if ax is None:
            _, ax = plt.subplots(figsize=(4.2, 4.2), layout="constrained")
        self.figure, self.ax = ax.figure, ax
        self.trail = check.positive("trail", trail)
        self.result = result
        self.view = leader_frame_view(result)
        n = result.scenario.n_robots
        self._trails = [ax.plot([], [], color=robot_color(i), lw=1.0, alpha=0.6)[0] for i in range(n)]
        self._hit_beams = [ax.plot([], [], color=robot_color(i), lw=0.8)[0] for i in range(n)]
        self._miss_beams = [ax.plot([], [], color="0.6", lw=0.5, alpha=0.6)[0] for _ in range(n)]
        self._hits = [ax.plot([], [], ls="none", marker=".", ms=4, color="k")[0] for _ in range(n)]
        self._ellipses = [
            ax.add_patch(EllipsePatch((0.0, 0.0), 0.0, 0.0, fill=False, lw=1.2, visible=False))
            for _ in range(n)
        ]
        self._formation = draw_formation(ax, self.view, 0)
        self._formation.leader.set_edgecolor(LEADER_COLOR)
        self._clock = ax.text(0.02, 0.98, "", transform=ax.transAxes, va="top", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("along the leader's heading [m]")
        ax.set_ylabel("across [m]")
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.set_title("Seen from the leader", fontsize=10)
        self._fit_limits()
        self.k = 0
        self.show(0)

    @property
    def frames(self) -> int:
        """Number of samples in the run."""
        return len(self.result.t)

    def _fit_limits(self) -> None:
        # Fixed for a run: the nodes and the robots' paths once they are near the structure,
        # in a square window. The start, 0.6 m behind, may lie outside it.
        v = self.view
        sc = v.scenario
        reach = max(float(np.max(sc.formation.D)), 0.5 * sc.leader.side) + sc.robot.radius
        near = np.abs(v.pose[..., :2]).max(axis=(1, 2)) <= 2.5 * reach
        seen = np.abs(v.pose[near, :, :2]).max() if near.any() else 0.0
        half = 1.1 * max(reach + sc.sensors.max_range * 0.5, float(seen) + sc.robot.radius)
        self.ax.set_xlim(-half, half)
        self.ax.set_ylim(-half, half)

    def set_result(self, result) -> None:
        """Show another run (same number of robots), at the same sample when it has it."""
        if result.scenario.n_robots != self.result.scenario.n_robots:
            raise ValueError(
                f"result must have {self.result.scenario.n_robots} robots, got {result.scenario.n_robots}"
            )
        self.result = result
        self.view = leader_frame_view(result)
        self._fit_limits()
        self.show(min(self.k, self.frames - 1))

    def show(self, k: int) -> None:
        """Move every artist to sample ``k``."""
        if not isinstance(k, int | np.integer) or not 0 <= k < self.frames:
            raise ValueError(f"k must be an integer sample in [0, {self.frames - 1}], got {k!r}")
        self.k = k = int(k)
        v = self.view
        update_formation(self._formation, v, k)
        first = max(0, k - int(round(self.trail / v.scenario.dt)))
        for i, line in enumerate(self._trails):
            line.set_data(v.pose[first : k + 1, i, 0], v.pose[first : k + 1, i, 1])
        self._draw_beams(k)
        self._draw_ellipses(k)
        self._clock.set_text(f"t = {v.t[k]:.2f} s")

    def _draw_beams(self, k: int) -> None:
        v, sc = self.view, self.view.scenario
        directions = sc.sensors.directions
        sensing = sc.detects  # the exact mode uses no range data
        points, _ = cast_rays(
            v.pose[k], sc.robot.radius, directions, sc.sensors.max_range, v.leader[k], sc.leader.side
        )
        for i in range(sc.n_robots):
            x, y, th = v.pose[k, i]
            ang = th + directions
            unit = np.column_stack([np.cos(ang), np.sin(ang)])
            rim = np.array([x, y]) + sc.robot.radius * unit
            hit = np.isfinite(points[i, :, 0]) & sensing
            far = rim + sc.sensors.max_range * unit
            self._hit_beams[i].set_data(*_segments(rim[hit], points[i, hit]))
            self._miss_beams[i].set_data(*_segments(rim[~hit], far[~hit]))
            self._hits[i].set_data(points[i, hit, 0], points[i, hit, 1])

    def _draw_ellipses(self, k: int) -> None:
        v = self.view
        shared = v.scenario.pooled  # one pooled ellipse for the whole group
        for i, patch in enumerate(self._ellipses):
            h, kk, a, b, angle = v.ellipse[k, i]
            show = bool(np.isfinite(h)) and not (shared and i > 0)
            patch.set_visible(show)
            if show:
                patch.set_center((h, kk))
                patch.set_width(2 * a)
                patch.set_height(2 * b)
                patch.set_angle(np.degrees(angle))
                patch.set_edgecolor(_SHARED_COLOR if shared else robot_color(i))
