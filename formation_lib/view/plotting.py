"""Figures of section V: trajectories with formation snapshots, and the error curves.

Each ``plot_*`` function takes a :class:`~formation_lib.simulation.SimResult` and an optional
``ax`` (or ``axes``), draws on it and returns the figure; nothing here changes matplotlib's
global state. Styles are set per artist.

The two figures of every scenario, the trajectory (Figs. 7, 9, 11) and the errors (Figs. 8,
10, 12), are drawn by :class:`TrajectoryPlot` and :class:`ErrorsPlot`. They keep their
artists, so that :meth:`TrajectoryPlot.update` and :meth:`ErrorsPlot.update` show a new
result of the same formation by changing the artists' data instead of drawing a new figure;
the interactive explorer redraws this way. ``plot_trajectory`` and ``plot_errors`` are these
classes drawn once.

The notebooks' explanations add :func:`plot_convergence` (the approach law of eq. 16),
:func:`plot_detection` (how the ellipse evolves), :func:`plot_leader_frame` (the formation
and the ellipses seen from the leader) and :func:`plot_heuristic_steps` (section IV-A step by
step).
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Polygon
from matplotlib.patches import Ellipse as EllipsePatch
from matplotlib.path import Path
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import Affine2D

from ..closed_loop import DETECTION, GUESS
from ..leader import square_corners

ROBOT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
LEADER_COLOR = "0.15"
MODE_TITLES = {
    "exact": "accurate leader position",
    "separate": "detection by each robot separately",
    "cooperative": "detection by the whole group",
}


#: The legend's mark for a detected ellipse (Figs. 9, 11): a flat hollow ellipse, unlike the
#: line that stands for a path of the same colour.
ELLIPSE_MARKER = Path.unit_circle().transformed(Affine2D().scale(1.0, 0.6))

#: A move of a robot's leader estimate, relative to the true leader, of more than this in one
#: sample is a jump [m]: the threshold of :meth:`~formation_lib.simulation.SimResult.change_time`.
JUMP_THRESHOLD = 5e-4


def robot_color(i: int) -> str:
    """Colour of robot ``i`` in every figure."""
    return ROBOT_COLORS[i % len(ROBOT_COLORS)]


def estimate_jumps(result, threshold: float = JUMP_THRESHOLD) -> list[np.ndarray]:
    """The samples at which each robot's leader estimate jumped: one array of indices a robot.

    A jump is a move of the estimate, relative to the true leader, of more than ``threshold``
    [m] in one sample, onto an estimate that comes from detection: the first detection (from
    the initial guess to the first ellipse's centre) and every abrupt change of the ellipse
    after it (new range data; the last of them anywhere is t_c,
    :meth:`~formation_lib.simulation.SimResult.change_time`). Each jump moves the node the
    robot steers to by as much; a robot that was close to that node turns sharply towards its
    new place, and the orientation error spikes (Figs. 10 and 12).
    """
    err = result.estimate - result.leader[:, None, :2]
    step = np.hypot(*np.diff(err, axis=0).transpose(2, 0, 1))
    jumped = (step > threshold) & (result.source[1:] == DETECTION)
    return [np.flatnonzero(jumped[:, i]) + 1 for i in range(jumped.shape[1])]


def mark_time(ax, t: float, text: str, color: str = "tab:red", fontsize=8):
    """Label a vertical line at ``t`` inside the top of ``ax``, clear of the axes' frame.

    The label stands right of the line in the left 60 % of the axis, else left of it, so
    that it neither leaves the axes nor meets a legend in the upper right corner. Returns the
    Text.
    """
    lo, hi = ax.get_xlim()
    right = (t - lo) / (hi - lo) < 0.6
    return ax.text(
        t,
        0.97,
        text,
        transform=ax.get_xaxis_transform(),
        ha="left" if right else "right",
        va="top",
        color=color,
        fontsize=fontsize,
        bbox={"boxstyle": "square,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85},
    )


def _axes(ax, figsize):
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, layout="constrained")
        return fig, ax
    return ax.figure, ax


def _snapshot_indices(result, count):
    return np.linspace(0, len(result.t) - 1, count).round().astype(int)


def _same_shape(old, new) -> None:
    if new.scenario.n_robots != old.scenario.n_robots or len(new.t) != len(old.t):
        raise ValueError(
            "result must have the plotted result's robots and samples "
            f"({old.scenario.n_robots} robots, {len(old.t)} samples), got "
            f"{new.scenario.n_robots} robots, {len(new.t)} samples; draw a new plot instead"
        )


@dataclass(frozen=True)
class FormationArtists:
    """The artists :func:`draw_formation` adds for one sample, for :func:`update_formation`."""

    leader: Polygon  # the leader's square body
    bodies: tuple  # Circle per robot
    headings: tuple  # Line2D per robot: a radius along the heading
    links: tuple  # Line2D per robot: leader to secondary target
    nodes: tuple  # Line2D per robot: the secondary target's marker


def draw_formation(ax, result, k: int, alpha: float = 1.0) -> FormationArtists:
    """Draw the leader's square, the robots and the virtual structure at sample ``k``.

    Returns
    -------
    FormationArtists
        The artists drawn; :func:`update_formation` moves them to another sample or result.
    """
    sc = result.scenario
    lp = result.leader[k]
    leader = ax.add_patch(
        Polygon(
            square_corners(lp, sc.leader.side), closed=True, fc="0.85", ec=LEADER_COLOR, lw=0.8, alpha=alpha
        )
    )
    r = sc.robot.radius
    bodies, headings, links, nodes = [], [], [], []
    for i in range(sc.n_robots):
        x, y, th = result.pose[k, i]
        col = robot_color(i)
        bodies.append(ax.add_patch(Circle((x, y), r, fc="none", ec=col, lw=0.9, alpha=alpha)))
        headings += ax.plot([x, x + r * np.cos(th)], [y, y + r * np.sin(th)], color=col, lw=0.9, alpha=alpha)
        tx, ty = result.target[k, i]
        links += ax.plot([lp[0], tx], [lp[1], ty], color="0.5", lw=0.6, ls=":", alpha=alpha)
        nodes += ax.plot(tx, ty, marker="x", ms=4, color=col, alpha=alpha)
    return FormationArtists(leader, tuple(bodies), tuple(headings), tuple(links), tuple(nodes))


def update_formation(artists: FormationArtists, result, k: int) -> None:
    """Move the artists of :func:`draw_formation` to sample ``k`` of ``result``."""
    sc = result.scenario
    lp = result.leader[k]
    artists.leader.set_xy(square_corners(lp, sc.leader.side))
    r = sc.robot.radius
    for i in range(sc.n_robots):
        x, y, th = result.pose[k, i]
        artists.bodies[i].set_center((x, y))
        artists.headings[i].set_data([x, x + r * np.cos(th)], [y, y + r * np.sin(th)])
        tx, ty = result.target[k, i]
        artists.links[i].set_data([lp[0], tx], [lp[1], ty])
        artists.nodes[i].set_data([tx], [ty])


def _ellipse_patch(params, **style):
    h, k, a, b, angle = params
    if not np.isfinite(h):
        return None
    return EllipsePatch((h, k), 2 * a, 2 * b, angle=np.degrees(angle), fill=False, **{"lw": 0.8, **style})


def draw_ellipse(ax, params, **style):
    """Draw an ellipse given as ``(h, k, a, b, angle)``; returns the patch, or None when NaN."""
    patch = _ellipse_patch(params, **style)
    return None if patch is None else ax.add_patch(patch)


class TrajectoryPlot:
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
    legend : dict, optional
        Options for the legend, over ``loc="upper left", fontsize=8, framealpha=0.9``.

    Attributes
    ----------
    figure : matplotlib Figure
    ax : matplotlib Axes
    result : SimResult
        The result shown.
    """

    def __init__(self, result, ax=None, snapshots: int = 5, ellipses: int = 0, legend: dict | None = None):
        self.figure, self.ax = _axes(ax, (6.4, 5.6))
        self.result = result
        self._ellipses = ellipses
        self._legend_options = {"loc": "upper left", "fontsize": 8, "framealpha": 0.9, **(legend or {})}
        ax = self.ax
        sc = result.scenario
        self.leader_path = ax.plot(
            result.leader[:, 0], result.leader[:, 1], color=LEADER_COLOR, lw=1.4, label="leader (main target)"
        )[0]
        self.robot_paths, self.node_paths = [], []
        for i in range(sc.n_robots):
            col = robot_color(i)
            self.robot_paths += ax.plot(
                result.pose[:, i, 0], result.pose[:, i, 1], color=col, lw=1.2, label=f"robot {i + 1}"
            )
            self.node_paths += ax.plot(
                result.target[:, i, 0],
                result.target[:, i, 1],
                color=col,
                lw=0.8,
                ls="--",
                label=f"$ST_{i + 1}$",
            )
        self.snapshots = [
            draw_formation(ax, result, int(k), alpha=0.9) for k in _snapshot_indices(result, snapshots)
        ]
        self._ellipse_artists = self._draw_ellipses(result)
        self.overlaps = ax.plot([], [], "x", color="red", ms=6, mew=1.6, zorder=5)[0]
        self._show_overlaps(result)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        self.title = ax.set_title(f"Formation navigation, {MODE_TITLES[sc.mode]}")
        ax.grid(True, lw=0.3, alpha=0.6)
        self._legend()

    def _show_overlaps(self, result):
        """Mark where a robot's body overlapped another body (every 10th such sample)."""
        ks, robots = np.nonzero(result.collision)
        xy = result.pose[ks[::10], robots[::10], :2]
        self.overlaps.set_data(xy[:, 0], xy[:, 1])
        self.overlaps.set_label("bodies overlap" if len(ks) else "_overlaps")

    def _legend(self):
        # A new legend only when its entries change (the ellipses' with the mode).
        legend = self.ax.get_legend()
        labels = self.ax.get_legend_handles_labels()[1]
        if legend is None or [t.get_text() for t in legend.get_texts()] != labels:
            self.ax.legend(**self._legend_options)

    def _draw_ellipses(self, result, limits: bool = True) -> list:
        ax, sc, drawn = self.ax, result.scenario, []
        if self._ellipses <= 0:
            return drawn
        shared = sc.pooled  # one pooled ellipse; otherwise one per robot
        for i in range(1 if shared else sc.n_robots):
            e = result.ellipse[:, i]
            found = np.nonzero(np.isfinite(e[:, 0]))[0]
            if not len(found):
                continue
            col = "tab:red" if shared else robot_color(i)
            ks = np.linspace(found[0], len(result.t) - 1, self._ellipses).round().astype(int)
            for j, k in enumerate(ks):
                last = j == len(ks) - 1
                style = {"color": col, "lw": 1.4 if last else 0.7, "alpha": 1.0 if last else 0.6}
                if limits:
                    patch = draw_ellipse(ax, e[k], **style)
                else:  # the caller fits the limits itself: spare add_patch's update of them
                    patch = _ellipse_patch(e[k], **style)
                    if patch is not None:
                        ax.add_artist(patch)
                if patch is not None:
                    drawn.append(patch)
            label = "detected ellipse" if shared else f"ellipse of robot {i + 1}"
            drawn += ax.plot(
                [], [], ls="none", marker=ELLIPSE_MARKER, ms=10, mfc="none", mec=col, mew=1.0, label=label
            )
        return drawn

    def _fit_data_limits(self) -> None:
        # What Axes.relim computes, in closed form: relim finds the extent of every circle and
        # ellipse patch from its Bezier curves, which costs more than the rest of an update.
        boxes = [line.get_xydata() for line in self.ax.lines if len(line.get_xdata())]
        for patch in self.ax.patches:
            if isinstance(patch, Circle):
                c, r = np.asarray(patch.center), patch.radius
                boxes.append(np.array([c - r, c + r]))
            elif isinstance(patch, EllipsePatch):
                c, a, b = np.asarray(patch.center), 0.5 * patch.width, 0.5 * patch.height
                th = np.radians(patch.angle)
                half = np.hypot([a * np.cos(th), a * np.sin(th)], [b * np.sin(th), b * np.cos(th)])
                boxes.append(np.array([c - half, c + half]))
            else:
                boxes.append(patch.get_xy())
        xy = np.vstack(boxes)
        xy = xy[np.isfinite(xy).all(axis=1)]
        self.ax.dataLim.set_points(np.array([xy.min(axis=0), xy.max(axis=0)]))
        self.ax.autoscale_view()

    def update(self, result) -> None:
        """Show ``result`` (same robots and samples) by changing the artists' data."""
        _same_shape(self.result, result)
        self.result = result
        self.leader_path.set_data(result.leader[:, 0], result.leader[:, 1])
        for i in range(result.scenario.n_robots):
            self.robot_paths[i].set_data(result.pose[:, i, 0], result.pose[:, i, 1])
            self.node_paths[i].set_data(result.target[:, i, 0], result.target[:, i, 1])
        for artists, k in zip(self.snapshots, _snapshot_indices(result, len(self.snapshots))):
            update_formation(artists, result, int(k))
        # A handful of patches whose number depends on the mode: cheaper to draw anew.
        for artist in self._ellipse_artists:
            artist.remove()
        self._ellipse_artists = self._draw_ellipses(result, limits=False)
        self._show_overlaps(result)
        self._fit_data_limits()
        self.title.set_text(f"Formation navigation, {MODE_TITLES[result.scenario.mode]}")
        self._legend()


class ErrorsPlot:
    """Distance error d_S and orientation error of every robot against time (Figs. 8, 10, 12).

    Parameters
    ----------
    result : SimResult
    axes : pair of matplotlib Axes, optional
        Where to draw the distance and the orientation error.
    mark_change : bool, optional
        Mark t_c, the last abrupt change of the ellipse; default: in the detection modes.
    legend : dict, optional
        Options for the legends, over ``fontsize=8, loc="upper right"``.

    Attributes
    ----------
    figure : matplotlib Figure
    axes : pair of matplotlib Axes
    result : SimResult
        The result shown.
    jump_marks : list of Line2D
        Per robot, ticks along the bottom of the orientation panel at the samples where its
        leader estimate jumped (:func:`estimate_jumps`).

    Notes
    -----
    The orientation error is defined at every sample (the robot's heading minus its node's,
    whatever ``d_S``); its spikes are true turns. Each follows a jump of the robot's estimate
    (the first detection, or new range data moving the ellipse), which moves the node the
    robot steers to: a robot close to that node turns sharply towards its new place, in
    place when the wheel limits cut its speed. The ticks under the curves show the jumps.
    """

    def __init__(self, result, axes=None, mark_change: bool | None = None, legend: dict | None = None):
        if axes is None:
            fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.0), sharex=True, layout="constrained")
        else:
            fig = axes[0].figure
        self.figure, self.axes, self.result = fig, axes, result
        self._mark_change = mark_change
        ax_d, ax_o = axes
        sc = result.scenario
        self.distance_lines, self.orientation_lines = [], []
        for i in range(sc.n_robots):
            col = robot_color(i)
            self.distance_lines += ax_d.plot(
                result.t, result.d_S[:, i], color=col, lw=1.1, label=f"robot {i + 1}"
            )
            self.orientation_lines += ax_o.plot(
                result.t, np.degrees(result.e_theta[:, i]), color=col, lw=1.1, label=f"robot {i + 1}"
            )
        ax_d.set_yscale("log")
        ax_d.set_ylabel("distance error $d_S$ [m]")
        ax_o.set_ylabel("orientation error [deg]")
        ax_o.set_xlabel("t [s]")
        self._legend_options = {"fontsize": 8, "loc": "upper right", **(legend or {})}
        rows = ax_o.get_xaxis_transform()  # x in data, y in the axes' height
        self.jump_marks = [
            ax_o.plot([], [], ls="none", marker="|", ms=7, mew=1.2, color=robot_color(i), transform=rows)[0]
            for i in range(sc.n_robots)
        ]
        self._jump_key = ax_o.plot([], [], ls="none", marker="|", ms=7, mew=1.2, color="0.3")[0]
        self._show_jumps(result)
        self._change_artists = self._draw_change(result)
        for ax in axes:
            ax.grid(True, lw=0.3, alpha=0.6)
        # fixed: a moving legend leaves a stale frame in the fast redraw
        ax_d.legend(handles=self.distance_lines, **self._legend_options)
        self.title = ax_d.set_title(f"Distance and orientation error, {MODE_TITLES[sc.mode]}")

    def _draw_change(self, result) -> list:
        mark = self._mark_change
        if mark is None:
            mark = result.scenario.detects
        if not mark:
            return []
        t_c = result.change_time()
        if not np.isfinite(t_c):
            return []
        drawn = [ax.axvline(t_c, color="tab:red", lw=0.8, ls="--") for ax in self.axes]
        drawn.append(mark_time(self.axes[0], t_c, f"$t_c$ = {t_c:.2f} s"))
        return drawn

    def _show_jumps(self, result) -> None:
        """Ticks at the estimate jumps, one row a robot along the orientation panel's bottom."""
        ax_o = self.axes[1]
        jumps = estimate_jumps(result)
        for i, (line, ks) in enumerate(zip(self.jump_marks, jumps)):
            line.set_data(result.t[ks], np.full(len(ks), 0.05 + 0.06 * i))
        shown = any(len(ks) for ks in jumps)
        self._jump_key.set_label(f"estimate jumps > {JUMP_THRESHOLD * 1000:g} mm" if shown else "_")
        legend = ax_o.get_legend()
        if shown and legend is None:
            ax_o.legend(handles=[self._jump_key], **self._legend_options)
        elif not shown and legend is not None:
            legend.remove()

    def update(self, result) -> None:
        """Show ``result`` (same robots and samples) by changing the artists' data."""
        _same_shape(self.result, result)
        self.result = result
        for i in range(result.scenario.n_robots):
            self.distance_lines[i].set_data(result.t, result.d_S[:, i])
            self.orientation_lines[i].set_data(result.t, np.degrees(result.e_theta[:, i]))
        self._show_jumps(result)
        for artist in self._change_artists:
            artist.remove()
        for ax in self.axes:
            ax.relim()
            ax.autoscale_view()
        self._change_artists = self._draw_change(result)
        self.title.set_text(f"Distance and orientation error, {MODE_TITLES[result.scenario.mode]}")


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

    See Also
    --------
    TrajectoryPlot : the same picture, kept for fast updates.
    """
    return TrajectoryPlot(result, ax, snapshots, ellipses).figure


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

    See Also
    --------
    ErrorsPlot : the same picture, kept for fast updates.
    """
    return ErrorsPlot(result, axes, mark_change).figure


def _first_straight(result) -> tuple[float, float]:
    """Start and end [s] of the leader's first stretch of constant commands."""
    kf = result.scenario.leader.profile.keyframes
    end = float(result.t[-1])
    for prev, nxt in zip(kf, kf[1:]):
        if nxt[1:] != kf[0][1:]:
            end = min(end, prev[0])
            break
    return kf[0][0], end


def plot_convergence(result, ax=None, t1: float = 3.0):
    """d_S on the leader's first straight stretch against the approach law derived with SymPy.

    Near its node, a robot right behind it closes at ``v - v_S ~ (v_max - v_S) d_S^2 /
    sigma^2`` (eqs. 10, 14, 16), so ``d_S`` falls like ``1/t``:
    :func:`formation_lib.derivation.approach` (needs SymPy). The law is drawn from ``t1`` [s],
    starting at the measured ``d_S(t1)``.

    Returns
    -------
    matplotlib Figure
    """
    from ..derivation import approach_function
    from ..virtual_structure import secondary_target_velocity

    fig, ax = _axes(ax, (6.4, 4.0))
    sc = result.scenario
    start, end = _first_straight(result)
    if not start <= t1 < end:
        raise ValueError(f"t1 must lie in the leader's first straight stretch [{start}, {end}) s, got {t1!r}")
    v_leader, omega_leader = sc.leader.profile.keyframes[0][1:]
    if omega_leader != 0.0:
        raise ValueError("result: the approach law needs a leader that starts on a straight line (omega = 0)")
    law = approach_function()
    shown = result.t <= end
    k1 = int(np.searchsorted(result.t, t1))
    later = (result.t >= t1) & shown
    for i in range(sc.n_robots):
        col = robot_color(i)
        ax.plot(result.t[shown], result.d_S[shown, i], color=col, lw=1.2, label=f"robot {i + 1}")
        v_s, _, _ = secondary_target_velocity(v_leader, omega_leader, sc.formation.D[i], sc.formation.phi[i])
        d = law(result.t[later], t1, result.d_S[k1, i], sc.robot.v_max, v_s, sc.controller.sigma)
        ax.plot(result.t[later], d, color="k", lw=0.9, ls="--", label="approach law" if i == 0 else None)
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance error $d_S$ [m]")
    ax.set_title(f"Closing in like 1/t: $\\sigma$ = {sc.controller.sigma} m, first {end - start:.0f} s")
    ax.grid(True, which="both", lw=0.3, alpha=0.6)
    ax.legend(fontsize=8)
    return fig


def plot_detection(result, axes=None):
    """How the leader detection evolves: estimate error, ellipse semi-axes and data count.

    Before its first detection a robot steers by its initial guess of the leader's position;
    the estimate error of that period is drawn dotted, and the solid line starts at the first
    estimate taken from an ellipse.

    Parameters
    ----------
    result : SimResult
        A run in the ``separate`` or ``cooperative`` mode (section IV).
    axes : three matplotlib Axes, optional

    Returns
    -------
    matplotlib Figure
    """
    if axes is None:
        fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True, layout="constrained")
    else:
        fig = axes[0].figure
    ax_e, ax_ab, ax_n = axes
    sc = result.scenario
    shared = sc.pooled
    err = result.estimate_error
    for i in range(1 if shared else sc.n_robots):
        col = "tab:red" if shared else robot_color(i)
        who = "group" if shared else f"robot {i + 1}"
        detected = result.source[:, i] == DETECTION
        guessed = result.source[:, i] == GUESS
        ax_e.plot(result.t, np.where(detected, err[:, i], np.nan), color=col, lw=1.1, label=who)
        ax_e.plot(result.t, np.where(guessed, err[:, i], np.nan), color=col, lw=1.1, ls=":")
        ax_ab.plot(result.t, result.ellipse[:, i, 2], color=col, lw=1.1, label=f"a, {who}")
        ax_ab.plot(result.t, result.ellipse[:, i, 3], color=col, lw=1.1, ls="--", label=f"b, {who}")
        ax_n.plot(result.t, result.n_points[:, i], color=col, lw=1.1, label=who)
    if (result.source == GUESS).any():
        ax_e.plot([], [], color="0.3", lw=1.1, ls=":", label="initial guess (no detection yet)")
    half_diagonal = sc.leader.side / np.sqrt(2.0)
    ax_ab.axhline(half_diagonal, color="0.4", lw=0.8, ls=":", label="leader's half diagonal")
    t_c = result.change_time()
    if np.isfinite(t_c):
        for ax in axes:
            ax.axvline(t_c, color="tab:red", lw=0.8, ls="--")
        mark_time(ax_e, t_c, f"$t_c$ = {t_c:.2f} s", fontsize=9)
    ax_e.set_yscale("log")
    ax_e.set_ylabel("estimate error [m]")
    ax_ab.set_ylabel("semi-axes [m]")
    ax_n.set_ylabel("range points $n_{data}$")
    ax_n.set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.legend(fontsize=9, loc="best")
    ax_e.set_title(f"Leader detection, {MODE_TITLES[sc.mode]}")
    return fig


def plot_leader_frame(result, ax=None, k: int | None = None, zoom: float | None = None):
    """The formation and the ellipses the robots use at sample ``k``, seen from the leader.

    In the leader's frame the square sits at the origin and the nodes are fixed, so the
    offset of each ellipse's centre from the origin is the robot's estimate error.

    Parameters
    ----------
    result : SimResult
    ax : matplotlib Axes, optional
    k : int, optional
        Sample; default the last.
    zoom : float, optional
        Show only a window of this half-width [m] around the leader.

    Returns
    -------
    matplotlib Figure
    """
    from .leader_frame import leader_frame_view

    fig, ax = _axes(ax, (4.8, 4.8))
    view = leader_frame_view(result)
    sc = result.scenario
    k = len(result.t) - 1 if k is None else int(k)
    if not 0 <= k < len(result.t):
        raise ValueError(f"k must be a sample in [0, {len(result.t) - 1}], got {k!r}")
    draw_formation(ax, view, k)
    shared = sc.pooled
    for i in range(1 if shared else sc.n_robots):
        col = "tab:red" if shared else robot_color(i)
        e = view.ellipse[k, i]
        if draw_ellipse(ax, e, color=col, lw=1.4) is not None:
            label = "pooled ellipse" if shared else f"ellipse of robot {i + 1}"
            ax.plot(e[0], e[1], marker="+", ms=9, color=col, ls="none", label=f"{label}, centre")
    ax.plot(0.0, 0.0, marker="o", ms=3, color=LEADER_COLOR, ls="none", label="leader's centre")
    if zoom is None:
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.set_aspect("equal")
        ax.set_xlim(-zoom, zoom)
        ax.set_ylim(-zoom, zoom)
    ax.set_xlabel("along the leader's heading [m]")
    ax.set_ylabel("across [m]")
    ax.set_title(f"Seen from the leader at t = {result.t[k]:.1f} s, {sc.mode}", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(fontsize=9, loc="upper right")
    return fig


#: Size of :func:`plot_heuristic_steps`'s figure [in]: at most as wide as a notebook shows a
#: figure unscaled (:data:`formation_lib.view.styles.NOTEBOOK_WIDTH`), so its 10 pt type stays
#: 10 pt on a projector.
HEURISTIC_FIGSIZE = (9.0, 4.9)


def plot_heuristic_steps(steps, axes=None, side: float | None = None):
    """The heuristic of section IV-A step by step (Figs. 5-6), from :func:`heuristic_steps`.

    Three panels: the farthest pair with ``C_O`` and ``a_1``; the points in the pair's frame
    (eq. 21) with the ellipses of eq. (20) through some of them and the largest, ``a_2``;
    the final ellipse of eq. (22) around the data. Each panel's legend stands below it, clear
    of the data (inside the axes, where it covers the fewest points, when ``axes`` are given).

    Parameters
    ----------
    steps : HeuristicSteps
        From :func:`formation_lib.view.heuristic_steps.heuristic_steps`.
    axes : three matplotlib Axes, optional
    side : float, optional
        Draw the leader's square of this side [m] at the origin (points in its frame).

    Returns
    -------
    matplotlib Figure
    """
    if axes is None:
        fig = plt.figure(figsize=HEURISTIC_FIGSIZE, layout="constrained")
        panels = fig.subfigures(1, 3, wspace=0.0)
        axes = [panel.subplots() for panel in panels]
    else:
        fig, panels = axes[0].figure, None
    ax1, ax2, ax3 = axes
    p, (i, j), c = steps.points, steps.pair, steps.center

    def body(ax):
        if side is not None:
            ax.add_patch(Polygon(square_corners((0.0, 0.0, 0.0), side), fc="0.9", ec=LEADER_COLOR, lw=0.8))

    body(ax1)
    ax1.plot(p[:, 0], p[:, 1], ".", ms=4, color="k", label=f"range points (n = {len(p)})")
    ax1.plot(
        p[[i, j], 0],
        p[[i, j], 1],
        "-o",
        ms=5,
        color="tab:red",
        lw=1.2,
        label=f"$d_{{max}}$ = {steps.d_max:.4f} m",
    )
    ax1.plot(*c, marker="+", ms=10, color="tab:red", ls="none", label="$C_O$")
    ax1.add_patch(Circle(c, steps.a1, fill=False, ec="tab:red", lw=0.6, ls=":"))
    ax1.set_title(f"1. farthest pair\n$a_1 = d_{{max}}/2$ = {steps.a1:.4f} m", fontsize="medium")

    q, b = steps.rotated, steps.b
    ax2.axhline(0.0, color="tab:red", lw=0.8)
    ax2.axhspan(-steps.eps, steps.eps, color="tab:red", alpha=0.2)
    finite = np.isfinite(b)
    ax2.scatter(
        q[finite, 0],
        q[finite, 1],
        c=b[finite],
        s=10,
        cmap="viridis",
        zorder=3,
        label="$P'_i$ (colour: $b_i$)",
    )
    ax2.plot(
        q[~finite, 0], q[~finite, 1], "x", ms=5, color="tab:red", label=r"$|y'_i| \leq \epsilon$: no $b_i$"
    )
    if finite.any():
        order = np.argsort(b[finite])
        picks = np.nonzero(finite)[0][order[np.linspace(0, len(order) - 1, min(5, len(order))).astype(int)]]
        for m in picks:
            ax2.add_patch(EllipsePatch((0.0, 0.0), 2 * steps.a1, 2 * b[m], fill=False, ec="0.6", lw=0.6))
        best = picks[-1]
        ax2.add_patch(EllipsePatch((0.0, 0.0), 2 * steps.a1, 2 * b[best], fill=False, ec="tab:blue", lw=1.4))
        ax2.plot(
            *q[best],
            "o",
            mfc="none",
            ms=9,
            mew=1.4,
            color="tab:blue",
            zorder=4,
            label=f"$a_2 = \\max\\ b_i$ = {steps.a2:.4f} m",
        )
    ax2.set_xlabel("x' [m]")
    ax2.set_ylabel("y' [m]")
    ax2.set_title(
        f"2. eq. (21), $\\Omega$ = {np.degrees(steps.omega):.1f}°\n$b_i$ from eq. (20)", fontsize="medium"
    )

    e = steps.ellipse
    body(ax3)
    ax3.plot(p[:, 0], p[:, 1], ".", ms=4, color="k", label="range points")
    draw_ellipse(ax3, (*e.center, e.a, e.b, e.angle), color="tab:blue", lw=1.4)
    ax3.plot(
        *e.center,
        marker="+",
        ms=10,
        color="tab:blue",
        ls="none",
        label=f"centre ({e.center[0]:+.4f}, {e.center[1]:+.4f}) m",
    )
    ax3.plot([], [], color="tab:blue", lw=1.4, label=f"a = {e.a:.4f} m\nb = {e.b:.4f} m")
    ax3.set_title("3. eq. (22)\nthe enclosing ellipse", fontsize="medium")
    for k, ax in enumerate(axes):
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3, alpha=0.6)
        # few ticks: five-digit labels in metres run together on a third of the width
        ax.xaxis.set_major_locator(MaxNLocator(nbins=4))
        ax.yaxis.set_major_locator(MaxNLocator(nbins=5))
        if panels is None:
            ax.legend(fontsize="medium", loc="best")
        else:
            panels[k].legend(*ax.get_legend_handles_labels(), loc="outside lower center", fontsize="medium")
    for ax in (ax1, ax3):
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    return fig
