"""Sliders over the paper's scenario: change a parameter, re-simulate, redraw.

:class:`FormationExplorer` builds its figures once: the trajectory (Figs. 7, 9, 11) and the
distance and orientation errors (Figs. 8, 10, 12), drawn by the same
:class:`~formation_lib.view.plotting.TrajectoryPlot` and :class:`~formation_lib.view.plotting.ErrorsPlot`
that ``make figures`` uses, and the run seen from the leader
(:class:`~formation_lib.view.animation.FormationAnimation`). :meth:`FormationExplorer.update`
runs :func:`formation_lib.simulate` with the changed parameters and moves the existing
artists to the new result (no new figure), then renders each figure to a PNG for an
``Image`` widget of :attr:`FormationExplorer.ui`: the trajectory and the errors first, each
sent to its widget as soon as it is drawn, the view from the leader after them, since a
slider's release waits for the plots. Every update records how long the simulation and the
drawing took (:attr:`FormationExplorer.timings`).

The figures are plain Agg :class:`~matplotlib.figure.Figure` objects, not pyplot figures:
they are shown only through the widgets (or :meth:`FormationExplorer.png`), work the same in
JupyterLab and in Voila, and need no interactive matplotlib backend. They are drawn at the
size they are shown, :data:`PLOT_DPI` pixels an inch (times ``pixel_ratio``), each at most
:data:`PLOT_WIDTH` CSS pixels wide: the trajectory over the errors, the two beside the
controls in a 1024 pixel window, both starting above the lower edge of a 1024 x 768 one, and
one fits beside JupyterLab's file browser; the browser may shrink an image to a narrower
window but never enlarges it. Their text is 8 pt or more, 11 CSS pixels at
:data:`PLOT_DPI`. They are redrawn by :class:`~formation_lib.view.rendering.BlitRenderer`,
which draws only the data while the axes' limits stand, and
:func:`~formation_lib.view.rendering.hold_limits` keeps them standing through small changes.

Beyond the paper, two sliders put obstacles in the formation's way: their number and their
largest half-size. The world is a cluttered world of the obstacle study
(:func:`formation_lib.scenarios.cluttered_worlds`, seed :data:`WORLD_SEED`, the sliders'
number and sizes), clear of the current run's leader path and followers' starts; the trajectory
shows the obstacles, the ellipses the robots detected about them and, as a pale band along
each path, where a robot was under the avoidance controller.

Displayed, the explorer carries both its live widgets and a PNG still of what it shows
(:meth:`FormationExplorer._repr_mimebundle_`): JupyterLab and Voila show the widgets, a
renderer without a kernel (a static HTML book) shows the still.
"""

from __future__ import annotations

import base64
import html
import math
import time
import warnings
from dataclasses import dataclass
from functools import partial

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .. import _validate as check
from .. import scenarios
from ..avoidance import AVOIDANCE
from ..parameters import MODES, ControllerParams, Formation, Scenario, default_initial_poses
from ..simulation import SimResult, simulate
from ..world import World
from .animation import FormationAnimation
from .plotting import MODE_TITLES, ErrorsPlot, TrajectoryPlot
from .rendering import BlitRenderer, hold_limits, side_by_side_png
from .world_plot import draw_detected, draw_world, ellipse_key, mark_controller

#: Slider ranges ``(min, max, step)``. D_i stays above the leader's half diagonal plus a
#: robot's radius (0.157 m) so that no node lies inside the leader's body; sigma and K_p span
#: the paper scenario's values (0.05 m, 5 1/s) by a factor of about five either way. The
#: obstacles: 0 (the paper's empty world) to twice the study's 10, each of half-size uniform
#: from the study's 3 cm up to ``obstacle_size``, at most 15 cm (more than twice R_R). These
#: two are the only ranges :meth:`FormationExplorer.update` enforces.
RANGES = {
    "D": (0.20, 0.60, 0.005),  # [m]
    "phi": (-180.0, 180.0, 5.0),  # [deg]
    "sigma": (0.01, 0.30, 0.005),  # [m]
    "k_p": (0.5, 20.0, 0.5),  # [1/s]
    "obstacles": (0, 20, 1),  # [-] a count
    "obstacle_size": (scenarios.CLUTTER_SIZE[0], 0.15, 0.005),  # [m] the largest half-size
}
UNITS = {"D": "m", "phi": "deg", "sigma": "m", "k_p": "1/s", "obstacles": "", "obstacle_size": "m"}
#: Seed of the explorer's world: the obstacle study's (world 0 of ``cluttered_worlds``), so that
#: 10 obstacles of half-size up to 10 cm are the study's first world for the paper's formation.
WORLD_SEED = scenarios.CLUTTER_SEED
#: Starting values of the obstacle sliders: no obstacle (the paper's world), the study's sizes.
OBSTACLE_DEFAULTS = {"obstacles": 0, "obstacle_size": scenarios.CLUTTER_SIZE[1]}
#: Colour of the ellipses the robots detected about obstacles: apart from the leader's red
#: pooled ellipse, which shares the trajectory plot.
OBSTACLE_ELLIPSE_COLOR = "tab:purple"
#: Worlds kept for reuse, so that moving a slider back and forth generates no world twice.
WORLD_CACHE = 64

PLAY_INTERVAL = 100  # [ms] between two frames of the animation
PLAY_STEP = 0.2  # [s] of simulated time per frame: twice real time

#: [px/inch] pixels of a figure per inch at pixel ratio 1: one pixel is one CSS pixel, so 8 pt
#: text is 11.1 CSS pixels high as drawn.
PLOT_DPI = 100
#: [CSS px] width of the trajectory and of the error figure: one beside the controls' 330 px
#: fits a 1024 pixel window (Voila leaves about 990 px), one alone fits the 590 px that
#: JupyterLab leaves beside its file browser.
PLOT_WIDTH = 470
PLOT_HEIGHT = 440  # [CSS px]
ANIMATION_SIZE = 320  # [CSS px] the square view from the leader
FONT_PT = {"title": 10.0, "label": 9.0, "ticks": 8.5, "legend": 8.0}  # [pt] none below 8 pt


@dataclass(frozen=True)
class UpdateTiming:
    """Wall time of one update of the explorer, in two stages that add up to it."""

    simulate: float  # [s] formation_lib.simulate with the new parameters
    draw: float  # [s] moving the artists to the new result and rendering every figure to PNG

    @property
    def total(self) -> float:
        """simulate + draw [s]."""
        return self.simulate + self.draw


def _fmt(value: float) -> str:
    """A slider's value as its readout shows it: at most four significant digits."""
    return f"{value:.4g}"


def _label(key: str) -> str:
    """A parameter's name as the widgets show it: D1, Φ1, σ, K_p, obstacles, obstacle size."""
    names = {"sigma": "σ", "k_p": "K_p", "obstacle_size": "obstacle size"}
    return names.get(key, key.replace("phi", "Φ"))


def _with_unit(text: str, unit: str) -> str:
    return f"{text} {unit}" if unit else text


class FormationExplorer:
    """The paper's scenario under sliders: D_i, Phi_i, sigma, K_p, the detection mode and obstacles.

    Parameters
    ----------
    scenario : Scenario, optional
        The starting point; default: :func:`formation_lib.scenarios.paper` in the
        cooperative mode. Its initial poses, if they are the documented default ones, follow
        the formation as it changes (:func:`~formation_lib.parameters.default_initial_poses`).
        Its world must be empty: the explorer places the obstacles (``obstacles``).
    duration : float, optional
        Simulated time [s]; default: the scenario's.
    pixel_ratio : float, optional
        Pixels drawn per CSS pixel (default 1); 2 draws sharp pictures for a screen of device
        pixel ratio 2, at four times the drawing cost. The pictures are shown at the same
        CSS size either way.
    **initial
        Starting values of the parameters, as for :meth:`update`.

    Attributes
    ----------
    result : SimResult
        The run shown.
    trajectory : TrajectoryPlot
        The trajectories, on a figure of their own (``trajectory.figure``).
    world_artists : dict of str to list
        What the trajectory shows of the world: ``obstacles`` (a patch each), ``ellipses``
        (the obstacle ellipses detected, :attr:`SimResult.detected`, and their legend key) and
        ``avoidance`` (each robot's samples under the avoidance controller, and their key).
    errors : ErrorsPlot
        The distance and orientation errors, on a figure of their own (``errors.figure``).
    animation : FormationAnimation
        The formation at one sample, seen from the leader.
    timings : list of UpdateTiming
        One entry per simulation, the first one included.
    warnings : list of str
        Warnings of the last simulation (e.g. a node faster than v_max).
    messages : list of str
        What the widgets changed of a typed value (a value clamped to its slider's range)
        or could not use, since the last change of a control; shown in the message line.
    """

    def __init__(
        self,
        scenario: Scenario | None = None,
        *,
        duration: float | None = None,
        pixel_ratio: float = 1.0,
        **initial,
    ):
        base = scenarios.paper("cooperative") if scenario is None else scenario
        if not isinstance(base, Scenario):
            raise ValueError(f"scenario must be a Scenario, got {type(base).__name__}")
        if len(base.world):
            raise ValueError(
                f"scenario must have an empty world (the explorer places the obstacles), got "
                f"{len(base.world)} obstacles"
            )
        if duration is not None:
            base = base.replace(duration=check.positive("duration", duration))
        self.pixel_ratio = check.in_range("pixel_ratio", pixel_ratio, 1.0, 4.0)
        self._base = base
        self._default_poses = base.initial_poses == default_initial_poses(base.formation, base.leader)
        n = base.n_robots
        self._values = {"mode": base.mode, "sigma": base.controller.sigma, "k_p": base.controller.k_p}
        for i in range(n):
            self._values[f"D{i + 1}"] = base.formation.D[i]
            self._values[f"phi{i + 1}"] = base.formation.phi_deg[i]
        self._values.update(OBSTACLE_DEFAULTS)
        self._worlds: dict = {}  # (count, size, what the world keeps clear of) -> World
        self._values = self._checked(initial)
        self.timings: list[UpdateTiming] = []
        self.warnings: list[str] = []
        self.messages: list[str] = []
        self._ui = None
        self._syncing = False

        t0 = time.perf_counter()
        self.result = self._simulate()
        t1 = time.perf_counter()
        # Opaque, square legends: the renderer pastes their pixels over the data (BlitRenderer).
        legend = {"framealpha": 1.0, "fancybox": False, "fontsize": FONT_PT["legend"]}
        traj_fig = self._figure(PLOT_WIDTH, PLOT_HEIGHT)
        ax_traj = traj_fig.add_axes((0.13, 0.33, 0.84, 0.55))
        # The legend under the axes, centred on the figure: inside, its 6-8 entries would
        # hide part of the paths.
        below = {
            **legend,
            "loc": "upper center",
            "bbox_to_anchor": (0.5, 0.215),
            "bbox_transform": traj_fig.transFigure,
            "ncol": 3,
        }
        self.trajectory = TrajectoryPlot(self.result, ax_traj, snapshots=5, ellipses=6, legend=below)
        # The run's outcome in the picture, in the corner the paths leave free (they start on
        # the left and turn up): every slider changes it, the small steps of sigma and K_p too,
        # whose paths differ by less than a line's width.
        box = {"boxstyle": "square,pad=0.2", "facecolor": "white", "edgecolor": "0.6", "linewidth": 0.5}
        self.outcome = ax_traj.text(
            0.985, 0.025, "", transform=ax_traj.transAxes, ha="right", va="bottom",
            fontsize=FONT_PT["legend"], bbox=box, zorder=10,
        )  # fmt: skip
        self.world_artists = {"obstacles": [], "ellipses": [], "avoidance": []}
        self._world_shown = None
        self._show_world(self.result)
        # Once more, as an update does: the limits and the legend take in the world's artists.
        self.trajectory.update(self.result)
        err_fig = self._figure(PLOT_WIDTH, PLOT_HEIGHT)
        grid = err_fig.add_gridspec(2, 1, left=0.16, right=0.97, bottom=0.11, top=0.89, hspace=0.1)
        ax_d = err_fig.add_subplot(grid[0])
        ax_o = err_fig.add_subplot(grid[1], sharex=ax_d)
        ax_d.tick_params(labelbottom=False)
        self.errors = ErrorsPlot(self.result, (ax_d, ax_o), legend=legend)
        anim_fig = self._figure(ANIMATION_SIZE, ANIMATION_SIZE)
        anim_ax = anim_fig.add_axes((0.19, 0.15, 0.77, 0.76))
        self.animation = FormationAnimation(self.result, anim_ax)
        for ax in (ax_traj, ax_d, ax_o, anim_ax):
            ax.tick_params(labelsize=FONT_PT["ticks"])
            ax.xaxis.label.set_fontsize(FONT_PT["label"])
            ax.yaxis.label.set_fontsize(FONT_PT["label"])
        self._titles()
        self._show_outcome()
        self._renderers = {
            "trajectory": BlitRenderer(traj_fig),
            "errors": BlitRenderer(err_fig),
            "animation": BlitRenderer(anim_fig),
        }
        self._pngs = {name: r.render() for name, r in self._renderers.items()}
        t2 = time.perf_counter()
        self.timings.append(UpdateTiming(simulate=t1 - t0, draw=t2 - t1))

    def _figure(self, width: int, height: int) -> Figure:
        dpi = PLOT_DPI * self.pixel_ratio
        figure = Figure(figsize=(width / PLOT_DPI, height / PLOT_DPI), dpi=dpi)
        FigureCanvasAgg(figure)
        return figure

    def _show_outcome(self) -> None:
        """The run's steady-state errors and, in a cluttered world, what the obstacles are (a
        step of their largest size moves their outlines by a few pixels only)."""
        errors = ", ".join(f"{1000.0 * e:.2g}" for e in self.result.steady_state_error())
        text = f"steady-state error [mm]: {errors}"
        count = self._values["obstacles"]
        if count:
            low, high = (100.0 * x for x in (RANGES["obstacle_size"][0], self._values["obstacle_size"]))
            text = f"{count} obstacle{'s' * (count > 1)}, half-size {low:g}-{high:.3g} cm\n{text}"
        self.outcome.set_text(text)

    def _titles(self) -> None:
        # A title placed by hand spares every draw the search for its position; the mode goes
        # on a line of its own, so that a title fits its figure.
        mode = MODE_TITLES[self.result.scenario.mode]
        self.trajectory.title.set_text(f"Formation navigation\n{mode}")
        self.errors.title.set_text(f"Distance and orientation error\n{mode}")
        for ax in (self.trajectory.ax, self.errors.axes[0], self.animation.ax):
            ax.set_title(ax.get_title(), y=1.0, fontsize=FONT_PT["title"])

    # -- parameters --------------------------------------------------------------------------

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The keys :meth:`update` accepts: D1, phi1, D2, phi2, ..., sigma, k_p, mode,
        obstacles, obstacle_size."""
        n = self._base.n_robots
        per_robot = tuple(f"{p}{i + 1}" for i in range(n) for p in ("D", "phi"))
        return (*per_robot, "sigma", "k_p", "mode", *OBSTACLE_DEFAULTS)

    @property
    def values(self) -> dict:
        """The current parameters: D_i [m], phi_i [deg], sigma [m], k_p [1/s], mode,
        obstacles (a count), obstacle_size [m]."""
        return dict(self._values)

    def _checked(self, changes: dict) -> dict:
        allowed = self.parameter_names
        unknown = [k for k in changes if k not in allowed]
        if unknown:
            raise ValueError(f"unknown parameter {unknown[0]!r}; allowed: {', '.join(allowed)}")
        values = dict(self._values)
        for key, value in changes.items():
            if key == "mode":
                values[key] = check.choice("mode", value, MODES)
            elif key == "obstacles":
                lo, hi, _ = RANGES[key]
                values[key] = check.integer(key, value, minimum=lo, maximum=hi)
            elif key == "obstacle_size":
                lo, hi, _ = RANGES[key]
                values[key] = check.in_range(key, value, lo, hi)
            elif key.startswith("phi"):
                values[key] = check.finite(key, value)
            else:
                values[key] = check.positive(key, value)
        return values

    def scenario(self) -> Scenario:
        """The scenario of the current parameters."""
        v, n = self._values, self._base.n_robots
        formation = Formation(
            D=tuple(v[f"D{i + 1}"] for i in range(n)), phi_deg=tuple(v[f"phi{i + 1}"] for i in range(n))
        )
        changes = {
            "mode": v["mode"],
            "formation": formation,
            "controller": ControllerParams(sigma=v["sigma"], k_p=v["k_p"]),
        }
        if self._default_poses:
            changes["initial_poses"] = default_initial_poses(formation, self._base.leader)
        scenario = self._base.replace(**changes)
        return scenario.replace(world=self._world(scenario))

    def _world(self, scenario: Scenario) -> World:
        """The obstacles of the current values, clear of ``scenario``'s leader path and starts."""
        count, size = self._values["obstacles"], self._values["obstacle_size"]
        if count == 0:
            return World()
        # what cluttered_worlds reads of the scenario: the leader's path and the starts
        key = (count, size, scenario.leader, scenario.duration, scenario.dt, scenario.initial_poses)
        world = self._worlds.get(key)
        if world is None:
            low = RANGES["obstacle_size"][0]
            try:
                world = scenarios.cluttered_worlds(1, WORLD_SEED, count, (low, size), base=scenario)[0]
            except ValueError as exc:
                if "random_world placed only" not in str(exc):
                    raise
                raise ValueError(
                    f"{count} obstacles of half-size {_fmt(low)} to {_fmt(size)} m do not fit clear of "
                    f"the leader's path and the followers' starts; lower the number or the size"
                ) from None
            if len(self._worlds) >= WORLD_CACHE:
                self._worlds.pop(next(iter(self._worlds)))
            self._worlds[key] = world
        return world

    def _simulate(self) -> SimResult:
        scenario = self.scenario()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = simulate(scenario)
        self.warnings = [str(w.message) for w in caught]
        return result

    def _show_world(self, result: SimResult) -> None:
        """Draw ``result``'s obstacles, detected obstacle ellipses and avoidance on the trajectory.

        Artists of the axes' own lists, as the paths are: :class:`BlitRenderer` draws them
        with the data at every render. The obstacles are drawn anew only when the world
        changes; the rest with every run. Called before :meth:`TrajectoryPlot.update`, which
        fits the limits and the legend to every artist.
        """
        ax, shown = self.trajectory.ax, self.world_artists
        world = result.scenario.world
        if world is not self._world_shown:
            for artist in shown["obstacles"]:
                artist.remove()
            shown["obstacles"] = draw_world(ax, world) if len(world) else []
            self._world_shown = world
        for artist in shown["ellipses"] + shown["avoidance"]:
            artist.remove()
        ellipses = []
        if result.detected is not None:
            ellipses = draw_detected(ax, result.detected, label=None, ec=OBSTACLE_ELLIPSE_COLOR, lw=0.9)
        if ellipses:
            ellipses += ellipse_key(ax, OBSTACLE_ELLIPSE_COLOR, "obstacle ellipses")
        avoidance = mark_controller(ax, result, label=None)
        if avoidance:
            # one key for every robot's band: a pale grey band
            avoidance += ax.plot([], [], color="0.55", lw=5.0, alpha=0.5, label="under avoidance")
        shown["ellipses"], shown["avoidance"] = ellipses, avoidance

    # -- updates -----------------------------------------------------------------------------

    def update(self, **changes) -> SimResult:
        """Re-simulate with changed parameters and redraw the plots.

        Parameters
        ----------
        **changes
            Any of :attr:`parameter_names`: ``D1``, ``D2`` [m] and ``phi1``, ``phi2`` [deg] of
            the virtual structure (eq. 1), ``sigma`` [m] of eq. (16), ``k_p`` [1/s] of eq. (17),
            ``mode`` in ``exact``, ``separate``, ``cooperative``; ``obstacles``, an integer 0 to
            20, and ``obstacle_size`` [m], 0.03 to 0.15 (:data:`RANGES`): that many obstacles of
            half-size uniform from 0.03 m to ``obstacle_size`` (seed :data:`WORLD_SEED`), clear
            of the current leader path and starts
            (:func:`~formation_lib.scenarios.cluttered_worlds`). Values of the other
            parameters outside the sliders' ranges are simulated as given; the sliders then
            stand at their nearest end.

        Returns
        -------
        SimResult
            The new run, also :attr:`result`.

        Raises
        ------
        ValueError
            For an unknown parameter or a value out of its domain, or obstacles that do not fit
            clear of the paths (nothing is changed then).
        """
        previous = self._values
        self._values = self._checked(changes)
        t0 = time.perf_counter()
        try:
            result = self._simulate()
        except Exception:
            self._values = previous
            raise
        t1 = time.perf_counter()
        self.result = result
        axes = [self.trajectory.ax, *self.errors.axes]
        shown = [(ax.get_xlim(), ax.get_ylim()) for ax in axes]
        self._show_world(result)
        self.trajectory.update(result)
        self.errors.update(result)
        for ax, limits in zip(axes, shown):
            hold_limits(ax, limits)
        self._titles()
        self._show_outcome()
        # The plots first, each shown as soon as it is drawn (the page shows one while the
        # other is drawn): a slider's release waits for them; the view from the leader follows.
        for name in ("trajectory", "errors"):
            self._pngs[name] = self._renderers[name].render()
            if self._ui is not None:
                self._show_plots()
        self.animation.set_result(result)
        self._pngs["animation"] = self._renderers["animation"].render()
        t2 = time.perf_counter()
        self.timings.append(UpdateTiming(simulate=t1 - t0, draw=t2 - t1))
        if self._ui is not None:
            self._refresh_ui()
        return result

    def png(self, which: str = "plots") -> bytes:
        """A picture as last drawn, PNG bytes.

        Parameters
        ----------
        which : {"plots", "trajectory", "errors", "animation"}
            ``plots``: the trajectory over the errors, as the explorer shows them, its still
            (one figure wide: a book's text column shows it at its drawn size); otherwise
            that figure alone.
        """
        check.choice("which", which, ("plots", *self._pngs))
        if which == "plots":
            return side_by_side_png([self.trajectory.figure, self.errors.figure], stacked=True)
        return self._pngs[which]

    def measure(self, repeats: int = 5, parameter: str = "sigma") -> pd.DataFrame:
        """Time ``repeats`` updates that each change ``parameter`` a little, then restore it.

        Returns
        -------
        pandas.DataFrame
            One row per update: ``simulate`` and ``draw`` wall time [s] and their sum,
            ``total``; :func:`timing_summary` gives means that add up.
        """
        if not isinstance(repeats, int) or repeats < 1:
            raise ValueError(f"repeats must be an integer >= 1, got {repeats!r}")
        numeric = [k for k in self.parameter_names if k != "mode" and k not in OBSTACLE_DEFAULTS]
        if parameter not in numeric:
            raise ValueError(f"parameter must be one of {', '.join(numeric)}, got {parameter!r}")
        start = self._values[parameter]
        rows = []
        for j in range(repeats):
            self.update(**{parameter: start * (1.0 + 0.02 * (j + 1))})
            t = self.timings[-1]
            rows.append({"simulate": t.simulate, "draw": t.draw, "total": t.total})
        self.update(**{parameter: start})
        return pd.DataFrame(rows)

    # -- display -----------------------------------------------------------------------------

    def __repr__(self) -> str:
        v = self._values
        shown = [
            f"{k}={v[k]!r}" if k in ("mode", "obstacles") else f"{k}={_fmt(v[k])}"
            for k in self.parameter_names
        ]
        return f"FormationExplorer({', '.join(shown)})"

    def _repr_mimebundle_(self, include=None, exclude=None):
        """The widgets' view and a PNG still of the plots: a renderer without a kernel
        shows the still, JupyterLab and Voila the widgets (their view comes first)."""
        bundle = self.ui._repr_mimebundle_(include=include, exclude=exclude)
        bundle["text/plain"] = repr(self)
        bundle["image/png"] = base64.b64encode(self.png("plots")).decode("ascii")
        if include is not None:
            bundle = {k: v for k, v in bundle.items() if k in include}
        if exclude is not None:
            bundle = {k: v for k, v in bundle.items() if k not in exclude}
        return bundle

    # -- widgets -----------------------------------------------------------------------------

    @property
    def ui(self):
        """The ipywidgets interface: sliders, mode selector, the plots and the animation."""
        if self._ui is None:
            self._ui = self._build_ui()
        return self._ui

    def _image(self, name: str, width: int, css_class: str):
        import ipywidgets as w

        # At most its drawn size in CSS pixels, never enlarged; it shrinks only to fit a narrower page.
        layout = w.Layout(
            width=f"{width}px", max_width=f"min({width}px, 100%)", height="auto", margin="0 12px 8px 0"
        )
        image = w.Image(value=self._pngs[name], format="png", layout=layout)
        for c in css_class.split():
            image.add_class(c)
        return image

    def _build_ui(self):
        import ipywidgets as w

        n = self._base.n_robots
        v = self._values
        self.controls, self.readouts = {}, {}
        rows = {}

        def control(key, kind, description, tooltip=None):
            lo, hi, step = RANGES[kind]
            counted = kind == "obstacles"  # a whole number
            slider = (w.IntSlider if counted else w.FloatSlider)(
                value=int(v[key]) if counted else float(np.clip(v[key], lo, hi)),
                min=lo,
                max=hi,
                step=step,
                description=description,
                description_allow_html=True,
                continuous_update=False,
                readout=False,  # the text box beside it is the readout, and takes typed values
                style={"description_width": "66px"},
                layout=w.Layout(width="244px"),
                tooltip=tooltip,
            )
            readout = w.Text(value=_fmt(v[key]), continuous_update=False, layout=w.Layout(width="66px"))
            readout.add_class("formation-readout")
            row = w.HBox([slider, readout], layout=w.Layout(width="320px", align_items="center"))
            row.add_class("formation-control")
            row.add_class(f"formation-{key}")
            self.controls[key], self.readouts[key] = slider, readout
            rows[key] = row

        for i in range(n):
            control(f"D{i + 1}", "D", f"D<sub>{i + 1}</sub> [m]")
            control(f"phi{i + 1}", "phi", f"Φ<sub>{i + 1}</sub> [deg]")
        control("sigma", "sigma", "σ [m]")
        control("k_p", "k_p", "K<sub>p</sub> [1/s]")
        low = _fmt(RANGES["obstacle_size"][0])
        control("obstacles", "obstacles", "number", "number of obstacles, 0: the paper's empty world")
        control(
            "obstacle_size", "obstacle_size", "size [m]", f"largest half-size of an obstacle (from {low} m)"
        )
        mode = w.ToggleButtons(
            options=list(MODES),
            value=v["mode"],
            style={"button_width": "98px"},
            layout=w.Layout(width="320px"),
        )
        mode.add_class("formation-mode")
        self.controls["mode"] = mode
        for key, widget in self.controls.items():
            widget.observe(partial(self._on_control, key), names="value")
        for key, readout in self.readouts.items():
            readout.observe(partial(self._on_typed, key), names="value")

        self.message = w.HTML(layout=w.Layout(width="320px"))
        self.message.add_class("formation-message")
        self.status = w.HTML(layout=w.Layout(flex="1 1 280px", min_width="280px", max_width="420px"))
        self.status.add_class("formation-status")
        self.log = w.Output()

        self.image = self._image("trajectory", PLOT_WIDTH, "formation-plots formation-trajectory")
        self.errors_image = self._image("errors", PLOT_WIDTH, "formation-plots formation-errors")
        steps = max(1, int(round(PLAY_STEP / self.result.scenario.dt)))
        last = self.animation.frames - 1
        self.play = w.Play(value=0, min=0, max=last, step=steps, interval=PLAY_INTERVAL, description="play")
        self.frame = w.IntSlider(value=0, min=0, max=last, step=1, layout=w.Layout(width="175px"))
        w.jslink((self.play, "value"), (self.frame, "value"))
        self.frame.observe(self._on_frame, names="value")
        self.animation_image = self._image("animation", ANIMATION_SIZE, "formation-animation")
        self._size_enabled()
        self._refresh_status()

        card = {"flex": "0 0 auto", "margin": "0 20px 10px 0"}
        controls = w.VBox(
            [
                w.HTML("<b>Virtual structure, eq. (1)</b>"),
                *(rows[k] for i in range(n) for k in (f"D{i + 1}", f"phi{i + 1}")),
                w.HTML("<b>Control law, eqs. (16)-(17)</b>"),
                rows["sigma"],
                rows["k_p"],
                w.HTML("<b>Detection of the leader</b>"),
                mode,
                w.HTML("<b>Obstacles</b> (beyond the paper)"),
                rows["obstacles"],
                rows["obstacle_size"],
                self.message,
            ],
            layout=w.Layout(width="330px", **card),
        )
        controls.add_class("formation-controls")
        player = w.HBox([self.play, self.frame], layout=w.Layout(width="330px"))
        animation = w.VBox([self.animation_image, player], layout=w.Layout(width="330px", **card))
        wrap = {"display": "flex", "flex_flow": "row wrap", "align_items": "flex-start", "width": "100%"}
        # The plots beside the controls, one over the other: in a 1024 x 768 window both start
        # above its lower edge, and every slider's effect is seen without scrolling.
        plots = w.VBox([self.image, self.errors_image], layout=w.Layout(flex="0 1 auto", max_width="100%"))
        top = w.Box([controls, plots], layout=w.Layout(**wrap))
        below = w.Box([animation, self.status], layout=w.Layout(**wrap))
        ui = w.VBox([top, below, self.log], layout=w.Layout(width="100%"))
        ui.add_class("formation-explorer")
        return ui

    def _say(self, text: str) -> None:
        self.messages.append(text)
        shown = "<br>".join(html.escape(m) for m in self.messages)
        self.message.value = f"<div style='color:#b00; line-height:1.45'>{shown}</div>"

    def _on_control(self, key, change):
        if self._syncing:
            return
        self.messages = []
        self.message.value = ""
        self._apply(key, change["new"])

    def _apply(self, key, value):
        # The log is entered only for a defect: entering it sends the page two messages and
        # flushes the kernel's output streams, at every update.
        try:
            self.update(**{key: value})
        except Exception as exc:
            self._sync_controls()  # back to the values shown
            self._say(f"{_label(key)} = {value!r} was not simulated: {type(exc).__name__}: {exc}")
            if not isinstance(exc, ValueError):
                with self.log:
                    raise  # a defect: its traceback goes to the log under the plots

    def _on_typed(self, key, change):
        if self._syncing:
            return
        kind = key.rstrip("0123456789")
        lo, hi, _ = RANGES[kind]
        unit = UNITS[kind]
        name = _label(key)
        text = change["new"].strip()
        try:
            typed = float(text)
        except ValueError:
            typed = math.nan
        slider = self.controls[key]
        self.messages = []
        self.message.value = ""
        counted = isinstance(lo, int)  # the number of obstacles: a whole number
        if not math.isfinite(typed) or (counted and typed != round(typed)):
            self._show_readout(key, self._values[key])
            what = "a whole number" if counted else "a number"
            self._say(
                f"{name}: typed {text!r} is not {what}; the slider takes {_fmt(lo)} to "
                f"{_with_unit(_fmt(hi), unit)}; kept {_with_unit(_fmt(self._values[key]), unit)}"
            )
            return
        value = min(max(typed, lo), hi)
        if counted:
            value = int(value)
        if value == self._values[key]:
            self._show_readout(key, value)  # nothing to simulate: show the value as it stands
        elif value == slider.value:
            self._apply(key, value)  # the slider stands there already (a value set from code was outside)
        else:
            slider.value = value  # the slider's event runs the update
        if value != typed:
            self._say(
                f"{name}: typed {_with_unit(_fmt(typed), unit)} is outside the slider's range {_fmt(lo)} "
                f"to {_with_unit(_fmt(hi), unit)}; set to {_with_unit(_fmt(value), unit)}"
            )

    def _show_readout(self, key, value):
        self._syncing = True
        try:
            self.readouts[key].value = _fmt(value)
        finally:
            self._syncing = False

    def _on_frame(self, change):
        with self.log:
            self.animation.show(int(change["new"]))
            self._pngs["animation"] = self._renderers["animation"].render()
            self.animation_image.value = self._pngs["animation"]

    def _sync_controls(self):
        self._syncing = True
        try:
            for key, widget in self.controls.items():
                lo_hi = RANGES.get(key.rstrip("0123456789"))
                shown = self._values[key]
                if lo_hi is not None:
                    shown = type(lo_hi[0])(np.clip(shown, lo_hi[0], lo_hi[1]))
                    self.readouts[key].value = _fmt(self._values[key])
                if widget.value != shown:
                    widget.value = shown
            self._size_enabled()
        finally:
            self._syncing = False

    def _size_enabled(self):
        """The obstacles' size can be set when there are obstacles: in the empty world it would
        change nothing the plots show."""
        empty = self._values["obstacles"] == 0
        self.controls["obstacle_size"].disabled = self.readouts["obstacle_size"].disabled = empty

    def _show_plots(self):
        self.image.value = self._pngs["trajectory"]
        self.errors_image.value = self._pngs["errors"]

    def _refresh_ui(self):
        self._show_plots()
        self._sync_controls()
        last = self.animation.frames - 1
        self.play.max = self.frame.max = last
        self.animation_image.value = self._pngs["animation"]
        self._refresh_status()

    def _refresh_status(self):
        t = self.timings[-1]
        r = self.result
        err = ", ".join(f"{e * 1000:.2f}" for e in r.steady_state_error())
        cut = ", ".join(f"{100 * f:.0f}&nbsp;%" for f in r.limited.mean(axis=0))
        what = "first run" if len(self.timings) == 1 else "update"
        lines = [
            f"{what} {t.total:.3f} s = simulation {t.simulate:.3f} s + drawing {t.draw:.3f} s",
            f"steady-state d<sub>S</sub> per robot [mm]: {err}",
            f"wheel limits cut the command, per robot: {cut} of the run",
        ]
        touching = r.collisions()
        bodies = touching[touching["other"] != "obstacle"]
        if len(bodies):
            what = "; ".join(
                f"robot {row.robot + 1} with {'a robot' if row.other == 'robot' else 'the leader'} "
                f"from {row.first_t:.2f} s"
                for row in bodies.itertuples()
            )
            lines.append(f"<span style='color:#c00'><b>bodies overlap</b> (red x on the plot): {what}</span>")
        else:
            lines.append("bodies: no overlap")
        lines += self._world_status(touching[touching["other"] == "obstacle"])
        lines += [f"<span style='color:#b60'>warning: {html.escape(m)}</span>" for m in self.warnings]
        self.status.value = f"<div style='line-height:1.45'>{'<br>'.join(lines)}</div>"

    def _world_status(self, hits: pd.DataFrame) -> list[str]:
        """The status lines on the obstacles: how many, whether a robot touched one (collision
        bit 4, ``hits``: :meth:`SimResult.collisions`' obstacle rows), the time under avoidance."""
        r = self.result
        count = len(r.scenario.world)
        if count == 0:
            return ["obstacles: none (the paper's empty world)"]
        low, high = RANGES["obstacle_size"][0], self._values["obstacle_size"]
        head = (
            f"{count} obstacle{'s' if count > 1 else ''}, half-size {100 * low:.3g} to {100 * high:.3g} cm: "
        )
        if len(hits):
            what = "; ".join(f"robot {row.robot + 1} from {row.first_t:.2f} s" for row in hits.itertuples())
            head += f"<span style='color:#c00'><b>touched</b> (red x on the plot) by {what}</span>"
        else:
            head += "no robot touched one"
        avoiding = (r.controller == AVOIDANCE).sum(axis=0) * r.scenario.dt
        under = ", ".join(f"{a:.2f}" for a in avoiding)
        return [head, f"under avoidance (pale bands), per robot [s]: {under}"]


def timing_summary(timing: pd.DataFrame) -> str:
    """One line on the updates :meth:`FormationExplorer.measure` timed.

    Means of the stages add up to the mean update; the median update is given beside them,
    since a median of each stage alone need not add up to the median total.
    """
    mean, median = timing.mean(), timing["total"].median()
    return (
        f"{len(timing)} updates: mean {mean['total']:.3f} s = simulation {mean['simulate']:.3f} s "
        f"+ drawing {mean['draw']:.3f} s; median update {median:.3f} s, "
        f"slowest {timing['total'].max():.3f} s"
    )
