"""Drawing the world around the formation: obstacles, beams, clusters, ellipses and limit cycles.

Helpers for the obstacle studies (:mod:`formation_lib.studies.obstacles`) and notebooks 11-12.
Each ``draw_*`` function draws on a given Axes and returns the artists it added; each
``plot_*`` function takes data and an optional ``ax`` and returns the figure. Nothing here
changes matplotlib's global state, and nothing is random: the same data give the same picture.

Colours: obstacles are grey, the ellipses the robots detected red (as the pooled ellipse of
Figs. 9 and 11), the limit cycles they followed in each robot's colour, dashed; the samples a
robot spent under the avoidance controller are drawn as a thick pale band along its path.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Ellipse as EllipsePatch
from matplotlib.patches import Polygon as PolygonPatch

from .. import _validate as check
from ..avoidance import cycle_axes, cycle_field
from ..world import Circle, World
from .plotting import ELLIPSE_MARKER, LEADER_COLOR, robot_color

#: Face and edge colour of an obstacle.
OBSTACLE_FACE, OBSTACLE_EDGE = "0.72", "0.35"
#: Colour of the obstacle ellipses the robots detected.
DETECTED_COLOR = "tab:red"
#: Colour of a beam by what it hit (the ground-truth labels of :func:`formation_lib.sensing.cast_rays`).
BEAM_COLORS = {"leader": LEADER_COLOR, "obstacle": "tab:red", "nothing": "0.75"}
#: A qualitative palette for clusters and objects, cycled.
CLUSTER_COLORS = ("tab:purple", "tab:green", "tab:cyan", "tab:olive", "tab:pink", "tab:brown", "tab:gray")


def _axes(ax, figsize):
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, layout="constrained")
        return fig, ax
    return ax.figure, ax


def _ellipse_rows(ellipses) -> np.ndarray:
    rows = np.asarray(ellipses, dtype=float)
    if rows.ndim == 1:
        rows = rows[None, :]
    if rows.ndim != 2 or rows.shape[1] != 5:
        raise ValueError(f"ellipses must be (n, 5) rows of (h, k, a, b, angle), got shape {rows.shape}")
    return rows


def draw_obstacle(ax, shape, **style):
    """Draw one obstacle (a world ``Circle``, ``Rectangle`` or ``Polygon``); returns its patch."""
    opts = {"fc": OBSTACLE_FACE, "ec": OBSTACLE_EDGE, "lw": 0.7, "zorder": 1, **style}
    if isinstance(shape, Circle):
        return ax.add_patch(CirclePatch((shape.x, shape.y), shape.radius, **opts))
    return ax.add_patch(PolygonPatch(shape.polygon(), closed=True, **opts))


def draw_world(ax, world, label: str | None = "obstacles", **style) -> list:
    """Draw every obstacle of ``world``; the first carries ``label`` for a legend."""
    check.instance("world", world, World)
    patches = []
    for i, shape in enumerate(world.obstacles):
        patches.append(draw_obstacle(ax, shape, label=label if i == 0 and label else "_", **style))
    return patches


def draw_ellipses(ax, ellipses, grow: float = 0.0, label: str | None = None, **style) -> list:
    """Draw ellipses given as rows ``(h, k, a, b, angle)``, each grown by ``grow`` [m] in every
    direction as the elliptic limit cycle is (:func:`~formation_lib.avoidance.cycle_axes`).

    Rows with a NaN centre are skipped; the first drawn carries ``label``.
    """
    rows = _ellipse_rows(ellipses)
    opts = {"fill": False, "ec": DETECTED_COLOR, "lw": 1.0, "zorder": 3, **style}
    drawn = []
    for h, k, a, b, angle in rows:
        if not np.isfinite(h):
            continue
        A, B = cycle_axes(a, b, grow, False) if grow > 0 else (a, b)
        patch = EllipsePatch(
            (h, k), 2.0 * A, 2.0 * B, angle=math.degrees(angle),
            label=label if label and not drawn else "_", **opts,
        )  # fmt: skip
        drawn.append(ax.add_patch(patch))
    return drawn


def draw_detected(ax, detected, label: str | None = "detected obstacle ellipses", **style) -> list:
    """Draw the obstacle ellipses of a run's :class:`~formation_lib.simulation.Detected` (every group)."""
    drawn = []
    for rows in detected.ellipses:
        if len(rows):
            drawn += draw_ellipses(ax, rows, label=None if drawn else label, **style)
    return drawn


def draw_cycles(ax, episodes, **style) -> list:
    """Draw the limit cycles of avoidance episodes, each robot's in its colour, dashed.

    ``episodes`` is a table with the columns ``robot`` and ``h, k, A, B, angle`` (the cycle
    followed, :func:`formation_lib.studies.obstacles.avoidance_episodes`); the first cycle of
    each robot carries a legend label.
    """
    drawn, labelled = [], set()
    for row in episodes.itertuples():
        i = int(row.robot)
        opts = {"fill": False, "ec": robot_color(i), "lw": 0.9, "ls": "--", "zorder": 3, **style}
        label = f"cycle of robot {i + 1}" if i not in labelled else "_"
        labelled.add(i)
        patch = EllipsePatch(
            (row.h, row.k), 2.0 * row.A, 2.0 * row.B, angle=math.degrees(row.angle), label=label, **opts
        )
        drawn.append(ax.add_patch(patch))
    return drawn


def mark_controller(ax, result, label: str | None = "under avoidance", **style) -> list:
    """Mark along each robot's path the samples it spent under the avoidance controller.

    A thick pale band in the robot's colour under the path, broken where the robot was under
    the paper's attraction controller (``result.controller``, :data:`formation_lib.avoidance.CONTROLLERS`).
    """
    drawn = []
    for i in range(result.scenario.n_robots):
        on = result.controller[:, i] == 1
        if not on.any():
            continue
        x = np.where(on, result.pose[:, i, 0], np.nan)
        y = np.where(on, result.pose[:, i, 1], np.nan)
        opts = {"color": robot_color(i), "lw": 5.0, "alpha": 0.3, "solid_capstyle": "butt", "zorder": 1.5}
        drawn += ax.plot(x, y, label=f"robot {i + 1} {label}" if label else "_", **{**opts, **style})
    return drawn


def draw_beams(ax, poses, radius: float, directions, ranges, labels, max_range: float) -> list:
    """Draw each robot's beams from its rim: to the hit, coloured by what it hit, or to full range.

    ``ranges`` and ``labels`` (N, m) are :func:`formation_lib.sensing.cast_rays`'s (``labels=True``):
    -1 nothing, 0 the leader, 1 + q obstacle q. A beam that saw nothing is drawn pale, dotted.
    """
    poses = np.asarray(poses, dtype=float)
    drawn = []
    shown = set()
    for i, (x, y, th) in enumerate(poses):
        for j, alpha in enumerate(np.asarray(directions, dtype=float)):
            ux, uy = math.cos(th + alpha), math.sin(th + alpha)
            ox, oy = x + radius * ux, y + radius * uy
            r, lab = ranges[i, j], labels[i, j]
            what = "nothing" if not np.isfinite(r) else ("leader" if lab == 0 else "obstacle")
            reach = max_range if what == "nothing" else r
            label = f"beam: {what}" if what not in shown else "_"
            shown.add(what)
            drawn += ax.plot(
                [ox, ox + reach * ux], [oy, oy + reach * uy], color=BEAM_COLORS[what],
                lw=0.8 if what == "nothing" else 1.1, ls=":" if what == "nothing" else "-", label=label,
            )  # fmt: skip
            if what != "nothing":
                drawn += ax.plot(ox + r * ux, oy + r * uy, ".", color=BEAM_COLORS[what], ms=5)
    return drawn


def draw_clusters(ax, points, cluster, leader=None, ms: float = 6.0) -> list:
    """Range points coloured by cluster; the leader's clusters (``leader`` flags) in the leader's colour."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    cluster = np.asarray(cluster)
    drawn = []
    for c in np.unique(cluster):
        sel = cluster == c
        theirs = leader is not None and bool(np.asarray(leader)[sel].any())
        col = LEADER_COLOR if theirs else CLUSTER_COLORS[int(c) % len(CLUSTER_COLORS)]
        what = "the leader's" if theirs else "an obstacle's"
        drawn += ax.plot(
            points[sel, 0], points[sel, 1], "o", ms=ms, mfc=col, mec="white", mew=0.6, zorder=4,
            label=f"cluster {int(c)} ({what})" if leader is not None else f"cluster {int(c)}",
        )  # fmt: skip
    return drawn


def ellipse_key(ax, color: str = DETECTED_COLOR, label: str = "ellipse") -> list:
    """An empty artist whose legend mark is a hollow ellipse (``plotting.ELLIPSE_MARKER``)."""
    return ax.plot(
        [], [], ls="none", marker=ELLIPSE_MARKER, ms=10, mfc="none", mec=color, mew=1.0, label=label
    )


def cycle_flow(ellipse, clearance: float, m: float = 1.0, mu: float = 1.0, circular: bool = False,
               extent: float = 2.2, n: int = 41):  # fmt: skip
    """The limit cycle's vector field around an obstacle ellipse, on an ``n`` x ``n`` grid.

    The field of :func:`formation_lib.avoidance.cycle_field` (the paper's ref. [25]) about the
    ellipse ``(h, k, a, b, angle)`` grown by ``clearance`` (the cycle's A, B,
    :func:`~formation_lib.avoidance.cycle_axes`), in world axes, over a square of half-side
    ``extent`` times A about the centre. Returns ``(X, Y, U, V, (A, B))``, the field
    normalised to unit length (a stream plot shows direction; the field's speed grows with the
    distance from the orbit).
    """
    h, k, a, b, angle = (float(v) for v in _ellipse_rows(ellipse)[0])
    A, B = cycle_axes(a, b, check.non_negative("clearance", clearance), bool(circular))
    n = check.integer("n", n, minimum=3, maximum=400)
    half = check.positive("extent", extent) * A
    xs = np.linspace(h - half, h + half, n)
    ys = np.linspace(k - half, k + half, n)
    X, Y = np.meshgrid(xs, ys)
    c, s = math.cos(angle), math.sin(angle)
    U, V = np.empty_like(X), np.empty_like(X)
    for idx in np.ndindex(X.shape):
        dx, dy = X[idx] - h, Y[idx] - k
        fx, fy = cycle_field(c * dx + s * dy, -s * dx + c * dy, A, B, float(m), float(mu))
        U[idx], V[idx] = c * fx - s * fy, s * fx + c * fy
    norm = np.hypot(U, V)
    norm[norm == 0.0] = 1.0
    return X, Y, U / norm, V / norm, (A, B)


def plot_cycle_field(ellipse, clearance: float, m: float = 1.0, mu: float = 1.0, circular: bool = False,
                     ax=None, start=None):  # fmt: skip
    """Stream plot of a limit cycle about an obstacle ellipse: the obstacle ellipse, its cycle.

    Parameters
    ----------
    ellipse : (h, k, a, b, angle)
        The obstacle's ellipse [m, m, m, m, rad].
    clearance : float
        [m] R_R plus the cycle's margin: the cycle's semi-axes exceed the ellipse's by this.
    m : {1, -1}
        Direction: +1 clockwise, -1 counter-clockwise.
    mu : float
        The cycle's pull to its orbit.
    circular : bool
        The circular cycle of ref. [24] instead of the elliptic one of ref. [25].
    ax : matplotlib Axes, optional
    start : (x, y), optional
        A robot's position: its streamline is drawn bold.
    """
    fig, ax = _axes(ax, (4.8, 4.4))
    X, Y, U, V, (A, B) = cycle_flow(ellipse, clearance, m, mu, circular)
    ax.streamplot(X, Y, U, V, density=1.1, color="0.55", linewidth=0.6, arrowsize=0.8)
    h, k, a, b, angle = _ellipse_rows(ellipse)[0]
    draw_ellipses(ax, [(h, k, a, b, angle)], ec=DETECTED_COLOR, lw=1.4, label="obstacle ellipse")
    draw_ellipses(ax, [(h, k, A, B, angle)], ec="tab:blue", lw=1.4, ls="--", label="limit cycle")
    if start is not None:
        ax.streamplot(
            X, Y, U, V, start_points=np.atleast_2d(start), color="tab:blue", linewidth=1.6,
            arrowsize=1.2, integration_direction="forward", broken_streamlines=False,
        )  # fmt: skip
        ax.plot(*start, "o", color="tab:blue", ms=5, label="robot")
    ax.set_aspect("equal")
    ax.set_xlim(X.min(), X.max())
    ax.set_ylim(Y.min(), Y.max())
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    kind = "circular (ref. [24])" if circular else "elliptic (ref. [25])"
    ax.set_title(f"{kind} cycle, {'clockwise' if m > 0 else 'counter-clockwise'}", fontsize=10)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    return fig


def draw_grown_outline(ax, world, grow: float, step: float = 0.002, **style):
    """The outline of the world's obstacles grown by ``grow`` [m] (the set within ``grow`` of
    an obstacle), as a contour of the distance on a grid of ``step`` [m]."""
    check.instance("world", world, World)
    x0, y0, x1, y1 = world.bounds()
    pad = grow + 2.0 * step
    xs = np.arange(x0 - pad, x1 + pad + step, step)
    ys = np.arange(y0 - pad, y1 + pad + step, step)
    X, Y = np.meshgrid(xs, ys)
    d = world.distance(np.stack([X, Y], axis=-1))
    opts = {"colors": OBSTACLE_EDGE, "linewidths": 0.9, "linestyles": ":", **style}
    return ax.contour(X, Y, d, levels=[grow], **opts)
