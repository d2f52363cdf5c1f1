"""Figures of section V: trajectories with formation snapshots, and the error curves.

Each function takes a :class:`~formation_lib.simulation.SimResult` and an optional ``ax``
(or ``axes``), draws on it and returns the figure; nothing here changes matplotlib's global
state. Styles are set per artist.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Polygon
from matplotlib.patches import Ellipse as EllipsePatch

from .leader import square_corners

ROBOT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
LEADER_COLOR = "0.15"
MODE_TITLES = {
    "exact": "accurate leader position",
    "separate": "detection by each robot separately",
    "cooperative": "detection by the whole group",
}


def robot_color(i: int) -> str:
    """Colour of robot ``i`` in every figure."""
    return ROBOT_COLORS[i % len(ROBOT_COLORS)]


def _axes(ax, figsize):
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, layout="constrained")
        return fig, ax
    return ax.figure, ax


def _snapshot_indices(result, count):
    return np.linspace(0, len(result.t) - 1, count).round().astype(int)


def draw_formation(ax, result, k: int, alpha: float = 1.0) -> None:
    """Draw the leader's square, the robots and the virtual structure at sample ``k``."""
    sc = result.scenario
    lp = result.leader[k]
    ax.add_patch(
        Polygon(
            square_corners(lp, sc.leader.side), closed=True, fc="0.85", ec=LEADER_COLOR, lw=0.8, alpha=alpha
        )
    )
    r = sc.robot.radius
    for i in range(sc.n_robots):
        x, y, th = result.pose[k, i]
        col = robot_color(i)
        ax.add_patch(Circle((x, y), r, fc="none", ec=col, lw=0.9, alpha=alpha))
        ax.plot([x, x + r * np.cos(th)], [y, y + r * np.sin(th)], color=col, lw=0.9, alpha=alpha)
        tx, ty = result.target[k, i]
        ax.plot([lp[0], tx], [lp[1], ty], color="0.5", lw=0.6, ls=":", alpha=alpha)
        ax.plot(tx, ty, marker="x", ms=4, color=col, alpha=alpha)


def draw_ellipse(ax, params, **style) -> None:
    """Draw an ellipse given as ``(h, k, a, b, angle)`` (skipped when NaN)."""
    h, k, a, b, angle = params
    if not np.isfinite(h):
        return
    ax.add_patch(
        EllipsePatch((h, k), 2 * a, 2 * b, angle=np.degrees(angle), fill=False, **{"lw": 0.8, **style})
    )


def plot_trajectory(result, ax=None, snapshots: int = 5, ellipses: int = 0):
    """Trajectories of the leader, the robots and their secondary targets (Figs. 7, 9, 11).

    Parameters
    ----------
    result : SimResult
    ax : matplotlib Axes, optional
    snapshots : int
        Formation snapshots drawn, evenly spaced in time (first and last included).
    ellipses : int
        Samples of the ellipse evolution drawn (Figs. 9 and 11), evenly spaced between the
        first detection and the end, the last one bold: the pooled ellipse in
        ``cooperative`` mode, each robot's own in the robot's colour otherwise.

    Returns
    -------
    matplotlib Figure
    """
    fig, ax = _axes(ax, (6.4, 5.6))
    sc = result.scenario
    ax.plot(
        result.leader[:, 0], result.leader[:, 1], color=LEADER_COLOR, lw=1.4, label="leader (main target)"
    )
    for i in range(sc.n_robots):
        col = robot_color(i)
        ax.plot(result.pose[:, i, 0], result.pose[:, i, 1], color=col, lw=1.2, label=f"robot {i + 1}")
        ax.plot(
            result.target[:, i, 0], result.target[:, i, 1], color=col, lw=0.8, ls="--", label=f"$ST_{i + 1}$"
        )
    for k in _snapshot_indices(result, snapshots):
        draw_formation(ax, result, int(k), alpha=0.9)
    if ellipses > 0:
        shared = sc.mode == "cooperative"  # one pooled ellipse; otherwise one per robot
        for i in range(1 if shared else sc.n_robots):
            e = result.ellipse[:, i]
            found = np.nonzero(np.isfinite(e[:, 0]))[0]
            if not len(found):
                continue
            col = "tab:red" if shared else robot_color(i)
            ks = np.linspace(found[0], len(result.t) - 1, ellipses).round().astype(int)
            for j, k in enumerate(ks):
                last = j == len(ks) - 1
                draw_ellipse(ax, e[k], color=col, lw=1.4 if last else 0.7, alpha=1.0 if last else 0.6)
            label = "detected ellipse" if shared else f"ellipse of robot {i + 1}"
            ax.plot([], [], color=col, lw=1.0, label=label)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Formation navigation, {MODE_TITLES[sc.mode]}")
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    return fig


def plot_errors(result, axes=None, mark_change: bool | None = None):
    """Distance error d_S and orientation error of every robot against time (Figs. 8, 10, 12).

    Parameters
    ----------
    result : SimResult
    axes : pair of matplotlib Axes, optional
        Where to draw the distance and the orientation error.
    mark_change : bool, optional
        Mark t_c, the last abrupt change of the ellipse; default: in the detection modes.

    Returns
    -------
    matplotlib Figure
    """
    if axes is None:
        fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.0), sharex=True, layout="constrained")
    else:
        fig = axes[0].figure
    ax_d, ax_o = axes
    sc = result.scenario
    for i in range(sc.n_robots):
        col = robot_color(i)
        ax_d.plot(result.t, result.d_S[:, i], color=col, lw=1.1, label=f"robot {i + 1}")
        ax_o.plot(result.t, np.degrees(result.e_theta[:, i]), color=col, lw=1.1, label=f"robot {i + 1}")
    ax_d.set_yscale("log")
    ax_d.set_ylabel("distance error $d_S$ [m]")
    ax_o.set_ylabel("orientation error [deg]")
    ax_o.set_xlabel("t [s]")
    if mark_change is None:
        mark_change = sc.mode != "exact"
    if mark_change:
        t_c = result.change_time()
        if np.isfinite(t_c):
            for ax in axes:
                ax.axvline(t_c, color="tab:red", lw=0.8, ls="--")
            ax_d.text(t_c, ax_d.get_ylim()[1], f" $t_c$ = {t_c:.2f} s", color="tab:red", va="top", fontsize=8)
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.6)
    ax_d.legend(fontsize=8)
    ax_d.set_title(f"Distance and orientation error, {MODE_TITLES[sc.mode]}")
    return fig
