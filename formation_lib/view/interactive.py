"""Sliders over the paper's scenario: change a parameter, re-simulate, redraw.

:class:`FormationExplorer` builds its figure once, the trajectory (Figs. 7, 9, 11) beside
the distance and orientation errors (Figs. 8, 10, 12), drawn by the same
:class:`~formation_lib.view.plotting.TrajectoryPlot` and :class:`~formation_lib.view.plotting.ErrorsPlot`
that ``make figures`` uses. :meth:`FormationExplorer.update` runs
:func:`formation_lib.simulate` with the changed parameters and moves the existing artists to
the new result (no new figure), then renders the figure to a PNG for the ``Image`` widget of
:attr:`FormationExplorer.ui`. Every update records how long the simulation and the drawing
took (:attr:`FormationExplorer.timings`).

The figure is a plain Agg :class:`~matplotlib.figure.Figure`, not a pyplot figure: it is
shown only through the widget (or :meth:`FormationExplorer.png`), works the same in
JupyterLab and in Voila, and needs no interactive matplotlib backend. It is redrawn by
:class:`~formation_lib.view.rendering.BlitRenderer`, which draws only the data while the axes'
limits stand, and :func:`~formation_lib.view.rendering.hold_limits` keeps them standing through
small changes.
"""

from __future__ import annotations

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
from ..parameters import MODES, ControllerParams, Formation, Scenario, default_initial_poses
from ..simulation import SimResult, simulate
from .animation import FormationAnimation
from .plotting import ErrorsPlot, TrajectoryPlot
from .rendering import BlitRenderer, hold_limits

#: Slider ranges ``(min, max, step)``. D_i stays above the leader's half diagonal plus a
#: robot's radius (0.157 m) so that no node lies inside the leader's body; sigma and K_p span
#: the paper scenario's values (0.05 m, 5 1/s) by a factor of about five either way.
RANGES = {
    "D": (0.20, 0.60, 0.005),  # [m]
    "phi": (-180.0, 180.0, 5.0),  # [deg]
    "sigma": (0.01, 0.30, 0.005),  # [m]
    "k_p": (0.5, 20.0, 0.5),  # [1/s]
}

PLAY_INTERVAL = 100  # [ms] between two frames of the animation
PLAY_STEP = 0.2  # [s] of simulated time per frame: twice real time


@dataclass(frozen=True)
class UpdateTiming:
    """Wall time of one update of the explorer."""

    simulate: float  # [s] formation_lib.simulate with the new parameters
    draw: float  # [s] moving the artists to the new result and rendering the PNG

    @property
    def total(self) -> float:
        """simulate + draw [s]."""
        return self.simulate + self.draw


class FormationExplorer:
    """The paper's scenario under sliders: D_i, Phi_i, sigma, K_p and the detection mode.

    Parameters
    ----------
    scenario : Scenario, optional
        The starting point; default: :func:`formation_lib.scenarios.paper` in the
        cooperative mode. Its initial poses, if they are the documented default ones, follow
        the formation as it changes (:func:`~formation_lib.parameters.default_initial_poses`).
    duration : float, optional
        Simulated time [s]; default: the scenario's.
    **initial
        Starting values of the parameters, as for :meth:`update`.

    Attributes
    ----------
    result : SimResult
        The run shown.
    figure : matplotlib Figure
        The trajectory and error plots, built once.
    trajectory : TrajectoryPlot
    errors : ErrorsPlot
    animation : FormationAnimation
        The formation at one sample, beside the plots in :attr:`ui`.
    timings : list of UpdateTiming
        One entry per simulation, the first one included.
    warnings : list of str
        Warnings of the last simulation (e.g. a node faster than v_max).
    """

    def __init__(self, scenario: Scenario | None = None, *, duration: float | None = None, **initial):
        base = scenarios.paper("cooperative") if scenario is None else scenario
        if not isinstance(base, Scenario):
            raise ValueError(f"scenario must be a Scenario, got {type(base).__name__}")
        if duration is not None:
            base = base.replace(duration=check.positive("duration", duration))
        self._base = base
        self._default_poses = base.initial_poses == default_initial_poses(base.formation, base.leader)
        n = base.n_robots
        self._values = {"mode": base.mode, "sigma": base.controller.sigma, "k_p": base.controller.k_p}
        for i in range(n):
            self._values[f"D{i + 1}"] = base.formation.D[i]
            self._values[f"phi{i + 1}"] = base.formation.phi_deg[i]
        self._values = self._checked(initial)
        self.timings: list[UpdateTiming] = []
        self.warnings: list[str] = []
        self._ui = None
        self._syncing = False

        t0 = time.perf_counter()
        self.result = self._simulate()
        t1 = time.perf_counter()
        self.figure = Figure(figsize=(10.0, 4.6), dpi=80)
        FigureCanvasAgg(self.figure)
        grid = self.figure.add_gridspec(
            2,
            2,
            width_ratios=(1.0, 1.05),
            left=0.07,
            right=0.985,
            bottom=0.1,
            top=0.93,
            wspace=0.22,
            hspace=0.1,
        )
        ax_traj = self.figure.add_subplot(grid[:, 0])
        ax_d = self.figure.add_subplot(grid[0, 1])
        ax_o = self.figure.add_subplot(grid[1, 1], sharex=ax_d)
        ax_d.tick_params(labelbottom=False)
        # Opaque, square legends: the renderer pastes their pixels over the data (BlitRenderer).
        legend = {"framealpha": 1.0, "fancybox": False}
        self.trajectory = TrajectoryPlot(self.result, ax_traj, snapshots=5, ellipses=6, legend=legend)
        self.errors = ErrorsPlot(self.result, (ax_d, ax_o), legend=legend)
        for ax in (ax_traj, ax_d):
            # A title placed by hand spares every draw the search for its position.
            ax.set_title(ax.get_title(), y=1.0, fontsize=10)
        self._renderer = BlitRenderer(self.figure)
        self._png = self._renderer.render()
        t2 = time.perf_counter()
        self.timings.append(UpdateTiming(simulate=t1 - t0, draw=t2 - t1))

        anim_figure = Figure(figsize=(4.0, 4.0), dpi=80)
        FigureCanvasAgg(anim_figure)
        anim_ax = anim_figure.add_axes((0.17, 0.12, 0.8, 0.8))
        self.animation = FormationAnimation(self.result, anim_ax)
        anim_ax.set_title(anim_ax.get_title(), y=1.0, fontsize=10)
        self._animation_renderer = BlitRenderer(anim_figure)

    # -- parameters --------------------------------------------------------------------------

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The keys :meth:`update` accepts: D1, phi1, D2, phi2, ..., sigma, k_p, mode."""
        n = self._base.n_robots
        per_robot = tuple(f"{p}{i + 1}" for i in range(n) for p in ("D", "phi"))
        return (*per_robot, "sigma", "k_p", "mode")

    @property
    def values(self) -> dict:
        """The current parameters: D_i [m], phi_i [deg], sigma [m], k_p [1/s], mode."""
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
        return self._base.replace(**changes)

    def _simulate(self) -> SimResult:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = simulate(self.scenario())
        self.warnings = [str(w.message) for w in caught]
        return result

    # -- updates -----------------------------------------------------------------------------

    def update(self, **changes) -> SimResult:
        """Re-simulate with changed parameters and redraw the plots.

        Parameters
        ----------
        **changes
            Any of :attr:`parameter_names`: ``D1``, ``D2`` [m] and ``phi1``, ``phi2`` [deg] of
            the virtual structure (eq. 1), ``sigma`` [m] of eq. (16), ``k_p`` [1/s] of eq. (17),
            ``mode`` in ``exact``, ``separate``, ``cooperative``.

        Returns
        -------
        SimResult
            The new run, also :attr:`result`.

        Raises
        ------
        ValueError
            For an unknown parameter or a value out of its domain (nothing is changed then).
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
        shown = [(ax.get_xlim(), ax.get_ylim()) for ax in self.figure.axes]
        self.trajectory.update(result)
        self.errors.update(result)
        for ax, previous in zip(self.figure.axes, shown):
            hold_limits(ax, previous)
        self._png = self._renderer.render()
        t2 = time.perf_counter()
        self.timings.append(UpdateTiming(simulate=t1 - t0, draw=t2 - t1))
        self.animation.set_result(result)
        if self._ui is not None:
            self._refresh_ui()
        return result

    def png(self) -> bytes:
        """The trajectory and error plots as PNG bytes, as last drawn."""
        return self._png

    def measure(self, repeats: int = 5, parameter: str = "sigma") -> pd.DataFrame:
        """Time ``repeats`` updates that each change ``parameter`` a little, then restore it.

        Returns
        -------
        pandas.DataFrame
            One row per update: ``simulate``, ``draw`` and ``total`` wall time [s].
        """
        if not isinstance(repeats, int) or repeats < 1:
            raise ValueError(f"repeats must be an integer >= 1, got {repeats!r}")
        if parameter not in self.parameter_names or parameter == "mode":
            raise ValueError(f"parameter must be a numeric one of {', '.join(self.parameter_names[:-1])}")
        start = self._values[parameter]
        rows = []
        for j in range(repeats):
            self.update(**{parameter: start * (1.0 + 0.02 * (j + 1))})
            t = self.timings[-1]
            rows.append({"simulate": t.simulate, "draw": t.draw, "total": t.total})
        self.update(**{parameter: start})
        return pd.DataFrame(rows)

    # -- widgets -----------------------------------------------------------------------------

    @property
    def ui(self):
        """The ipywidgets interface: sliders, mode selector, the plots and the animation."""
        if self._ui is None:
            self._ui = self._build_ui()
        return self._ui

    def _ipython_display_(self):
        from IPython.display import display

        display(self.ui)

    def _build_ui(self):
        import ipywidgets as w

        n = self._base.n_robots
        v = self._values

        def slider(key, kind, description):
            lo, hi, step = RANGES[kind]
            value = float(np.clip(v[key], lo, hi))
            s = w.FloatSlider(
                value=value,
                min=lo,
                max=hi,
                step=step,
                description=description,
                continuous_update=False,
                readout_format=".3f" if kind in ("D", "sigma") else ".1f",
                style={"description_width": "70px"},
                layout=w.Layout(width="330px"),
            )
            s.add_class(f"formation-{key}")
            return s

        self.controls = {}
        for i in range(n):
            self.controls[f"D{i + 1}"] = slider(f"D{i + 1}", "D", f"D{i + 1} [m]")
            self.controls[f"phi{i + 1}"] = slider(f"phi{i + 1}", "phi", f"Φ{i + 1} [deg]")
        self.controls["sigma"] = slider("sigma", "sigma", "σ [m]")
        self.controls["k_p"] = slider("k_p", "k_p", "K_p [1/s]")
        mode = w.ToggleButtons(
            options=list(MODES), value=v["mode"], description="detection", style={"button_width": "100px"}
        )
        mode.add_class("formation-mode")
        self.controls["mode"] = mode
        for key, widget in self.controls.items():
            widget.observe(partial(self._on_control, key), names="value")

        self.image = w.Image(value=self._png, format="png")
        self.image.add_class("formation-plots")
        self.status = w.HTML()
        self.status.add_class("formation-status")
        self.log = w.Output()

        steps = max(1, int(round(PLAY_STEP / self.result.scenario.dt)))
        last = self.animation.frames - 1
        self.play = w.Play(value=0, min=0, max=last, step=steps, interval=PLAY_INTERVAL, description="play")
        self.frame = w.IntSlider(
            value=0, min=0, max=last, step=1, description="sample", layout=w.Layout(width="300px")
        )
        w.jslink((self.play, "value"), (self.frame, "value"))
        self.frame.observe(self._on_frame, names="value")
        self.animation_image = w.Image(value=self._animation_renderer.render(), format="png")
        self.animation_image.add_class("formation-animation")
        self._refresh_status()

        robots = [w.VBox([self.controls[f"D{i + 1}"], self.controls[f"phi{i + 1}"]]) for i in range(n)]
        controls = w.VBox(
            [
                w.HTML("<b>Virtual structure, eq. (1)</b>"),
                *robots,
                w.HTML("<b>Control law, eqs. (16)-(17)</b>"),
                self.controls["sigma"],
                self.controls["k_p"],
                mode,
                self.status,
            ]
        )
        animation = w.VBox([self.animation_image, w.HBox([self.play, self.frame])])
        return w.VBox([w.HBox([controls, animation]), self.image, self.log])

    def _on_control(self, key, change):
        if self._syncing:
            return
        with self.log:
            try:
                self.update(**{key: change["new"]})
            except ValueError as exc:
                self.status.value = f"<span style='color:#b00'>{exc}</span>"

    def _on_frame(self, change):
        with self.log:
            self.animation.show(int(change["new"]))
            self.animation_image.value = self._animation_renderer.render()

    def _refresh_ui(self):
        self._syncing = True
        try:
            for key, widget in self.controls.items():
                if widget.value != self._values[key]:
                    widget.value = self._values[key]
        finally:
            self._syncing = False
        self.image.value = self._png
        last = self.animation.frames - 1
        self.play.max = self.frame.max = last
        self.animation_image.value = self._animation_renderer.render()
        self._refresh_status()

    def _refresh_status(self):
        t = self.timings[-1]
        r = self.result
        err = ", ".join(f"{e * 1000:.2f}" for e in r.steady_state_error())
        lines = [
            f"update {t.total:.3f} s: simulation {t.simulate:.3f} s, drawing {t.draw:.3f} s",
            f"steady-state d_S per robot [mm]: {err}",
        ]
        touching = r.collisions()
        if len(touching):
            what = "; ".join(
                f"robot {row.robot + 1} with {'a robot' if row.other == 'robot' else 'the leader'} "
                f"from {row.first_t:.2f} s"
                for row in touching.itertuples()
            )
            lines.append(f"<span style='color:#c00'><b>bodies overlap</b> (red x on the plot): {what}</span>")
        else:
            lines.append("bodies: no overlap")
        lines += [f"<span style='color:#b60'>warning: {m}</span>" for m in self.warnings]
        self.status.value = "<br>".join(lines)
