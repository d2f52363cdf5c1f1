"""The validity map: where in parameter space do the paper's claims hold?

The paper shows one run per detection mode, from one starting configuration, at one point of
its parameters (D = 5 R_R, Phi = -/+120 deg, six beams of 0.30 m, one left turn). One run
proves little: a claim may hold there by luck of the start, or only near that point. Here each
cell of a parameter grid is run from ``starts`` random starting configurations
(:func:`~formation_lib.studies.montecarlo.random_scenarios`, the same draws in the three modes
and in every cell), and :func:`formation_lib.claims.evaluate` says for each start which claims
hold; a cell reports the fraction of its starts for which each claim holds.

A full factorial of the five axes is far too slow, so the map is made of two-dimensional
slices through the paper's point (:data:`PAPER`): each slice varies two axes and keeps the
other three at the paper's values. Cells whose nodes would need more than v_max somewhere on
the leader's path (:func:`formation_lib.check_feasibility`) are run like the others and
flagged, not dropped.
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass, fields, replace

import numpy as np
import pandas as pd

from .. import _validate as check
from ..claims import evaluate
from ..intervals import wilson
from ..parameters import MODES, Formation, LeaderProfile, Scenario
from ..simulation import check_feasibility
from .batch import run_summaries
from .montecarlo import InitialConditions, random_scenarios
from .sweep import keyed_store

#: seed of the starts. choice: the Monte Carlo study's (2012), and one seed for every cell
#: (common random numbers): neighbouring cells differ in their parameter, not in their luck.
SEED = 2012
#: random starts per cell. choice: 60. A fraction measured over n starts is uncertain by far
#: more than its resolution 1/n: its 95 % Wilson interval (:func:`formation_lib.intervals.wilson`)
#: spans +/-0.2 around a toss-up at 20 starts, too wide to tell a cell of the boundary from its
#: neighbours, and +/-0.12 at 60; a cell where every one of 60 starts holds has a lower bound of
#: 0.94. The runs that cells share are made once (see :func:`validity_study`).
STARTS = 60
#: [-] a claim holds "for most starts" in a cell, with 95 % confidence, when the lower end of its
#: interval is above MOST; it fails for most starts when the upper end is below; otherwise the
#: starts cannot tell (the cell is undecided).
MOST = 0.5
#: [-] the normal quantile of the intervals: 1.96, two-sided 95 %.
Z = 1.96

#: [m/s] the leader's speed, and [s] its straight start and each ramp of its turn: those of
#: the paper scenario's profile (formation_lib.parameters._paper_profile); only the turn
#: rate is varied.
LEADER_SPEED = 0.1
STRAIGHT = 10.0
RAMP = 1.0

#: Beam layouts [deg from the heading], six beams each, by name.
LAYOUTS = {
    # the paper scenario's: 30 deg apart over the front (formation_lib.parameters.SensorParams)
    "front fan": (-75.0, -45.0, -15.0, 15.0, 45.0, 75.0),
    # the even ring the paper scenario's layout replaced: one beam on the leader at the node
    "ring": (0.0, 60.0, 120.0, 180.0, -120.0, -60.0),
    # 12 deg apart over +/-30 deg: at the node the leader (60 deg off the heading at
    # Phi = 120 deg) is outside every beam; it is seen only while the robot closes in, and
    # the detection rests on the points stored then
    "narrow fan": (-30.0, -18.0, -6.0, 6.0, 18.0, 30.0),
}

#: The claims mapped, as named by :class:`formation_lib.claims.Claims`, with their labels.
CLAIMS = {
    "c1": ("C1", "exact converges"),
    "c2_both": ("C2 both", "separate does not, both robots"),
    "c2_worse": ("C2 worse", "separate does not, worse robot"),
    "c3": ("C3", "cooperative converges"),
}


def leader_profile(turn_rate: float) -> LeaderProfile:
    """The paper scenario's leader profile with its 90-deg left turn made at ``turn_rate``.

    ``LEADER_SPEED`` throughout; straight for ``STRAIGHT`` s, a ``RAMP`` s ramp up to
    ``turn_rate`` [rad/s], held so that the turn totals 90 deg, a ``RAMP`` s ramp down, and
    straight after. 0 is a straight run; the ramps alone turn ``turn_rate * RAMP`` rad, so
    ``turn_rate`` must stay under pi / 2 rad/s.

    Parameters
    ----------
    turn_rate : float
        The leader's turn rate while it turns [rad/s]; the paper scenario's is 0.2.

    Returns
    -------
    LeaderProfile
    """
    w = check.finite("turn_rate", turn_rate)
    top = 0.5 * math.pi / RAMP
    if not 0.0 <= w < top:
        raise ValueError(f"turn_rate must be in [0, {top:.4g}) rad/s, got {turn_rate!r}")
    if w == 0.0:
        return LeaderProfile(keyframes=((0.0, LEADER_SPEED, 0.0),))
    turn = 0.5 * math.pi / w - RAMP  # [s] at full rate, so the turn totals 90 deg
    return LeaderProfile(
        keyframes=(
            (0.0, LEADER_SPEED, 0.0),
            (STRAIGHT, LEADER_SPEED, 0.0),
            (STRAIGHT + RAMP, LEADER_SPEED, w),
            (STRAIGHT + RAMP + turn, LEADER_SPEED, w),
            (STRAIGHT + 2 * RAMP + turn, LEADER_SPEED, 0.0),
        )
    )


@dataclass(frozen=True)
class Point:
    """A point of the parameter space: the axes of the map, with the paper's values."""

    D: float = 5.0  # [R_R] node distance D_1 = D_2 in robot radii; paper 5 R_R
    phi: float = 120.0  # [deg] node angles Phi_1 = -phi, Phi_2 = +phi; paper 120 deg
    turn_rate: float = 0.2  # [rad/s] the leader's turn rate in its 90-deg turn; paper scenario's
    layout: str = "front fan"  # beam layout, a key of LAYOUTS; the paper scenario's
    max_range: float = 0.30  # [m] sensor range D_L max; paper

    def __post_init__(self):
        object.__setattr__(self, "D", check.positive("D", self.D))
        phi = check.finite("phi", self.phi)
        if not 0.0 < phi < 180.0:  # at 0 or 180 deg the two nodes coincide
            raise ValueError(f"phi must be in (0, 180) deg, got {self.phi!r}")
        object.__setattr__(self, "phi", phi)
        leader_profile(self.turn_rate)  # validates turn_rate
        object.__setattr__(self, "turn_rate", float(self.turn_rate))
        check.choice("layout", self.layout, tuple(LAYOUTS))
        object.__setattr__(self, "max_range", check.positive("max_range", self.max_range))

    def scenario(self, base: Scenario | None = None) -> Scenario:
        """``base`` (default: the paper's scenario) with this point's formation, leader and beams."""
        base = Scenario() if base is None else check.instance("base", base, Scenario)
        d = self.D * base.robot.radius
        formation = Formation(D=(d, d), phi_deg=(-float(self.phi), float(self.phi)))
        leader = replace(base.leader, profile=leader_profile(self.turn_rate))
        sensors = replace(base.sensors, directions_deg=LAYOUTS[self.layout], max_range=float(self.max_range))
        return base.replace(formation=formation, leader=leader, sensors=sensors, initial_poses=None)


#: The paper's point.
PAPER = Point()
#: The axes a slice may vary: the fields of :class:`Point`.
AXES = tuple(f.name for f in fields(Point))
#: Axis labels for tables and plots.
AXIS_LABELS = {
    "D": "D [R_R]",
    "phi": "Phi [deg]",
    "turn_rate": "turn rate [rad/s]",
    "layout": "beam layout",
    "max_range": "range [m]",
}
#: The same labels on a figure, their symbols in mathtext.
FIGURE_LABELS = {
    "D": "$D$ [$R_R$]",
    "phi": r"$\Phi$ [deg]",
    "turn_rate": "turn rate [rad/s]",
    "layout": "beam layout",
    "max_range": "range [m]",
}


@dataclass(frozen=True)
class Slice:
    """A two-dimensional slice through :data:`PAPER`: ``x`` and ``y`` vary, the rest is the paper's.

    Attributes
    ----------
    x, y : str
        Axes (fields of :class:`Point`): the columns and the rows of the slice's heatmaps.
    x_values, y_values : tuple
        Their values, in the units of :class:`Point`.
    """

    x: str
    x_values: tuple
    y: str
    y_values: tuple

    def __post_init__(self):
        check.choice("x", self.x, AXES)
        check.choice("y", self.y, AXES)
        if self.x == self.y:
            raise ValueError(f"x and y must be different axes, got {self.x!r} twice")
        for axis, name in ((self.x, "x_values"), (self.y, "y_values")):
            values = getattr(self, name)
            if not isinstance(values, list | tuple) or len(values) < 1:
                raise ValueError(f"{name} must be a non-empty sequence of {axis} values, got {values!r}")
            if len(set(values)) != len(values):
                raise ValueError(f"{name} must not repeat a value, got {values!r}")
            for v in values:
                try:
                    Point(**{axis: v})
                except ValueError as exc:
                    raise ValueError(f"{name}: {exc}") from None
            object.__setattr__(self, name, tuple(values))

    @property
    def name(self) -> str:
        """``"y x x"``, e.g. ``"D x phi"``."""
        return f"{self.y} x {self.x}"

    def points(self) -> list[Point]:
        """The slice's cells, row by row (``y`` outer, ``x`` inner)."""
        return [Point(**{self.y: y, self.x: x}) for y in self.y_values for x in self.x_values]


#: [R_R] node distances: from 3 R_R, where a robot at its node (Phi = 120 deg) is 4.5 cm from
#: the leader's corner, to 8 R_R, where that corner is 0.37 m from its rim, beyond the paper's
#: 0.30 m of range.
D_VALUES = (3.0, 4.0, 5.0, 6.0, 8.0)
#: [deg] node angles: from beside the leader's front (60) through abeam (90) and the paper's
#: 120 to almost behind it (150).
PHI_VALUES = (60.0, 90.0, 120.0, 150.0)
#: [rad/s] leader turn rates: straight, half the paper's, the paper's, twice, 4 times (a
#: 0.125 m radius, inside the formation) and 6 times, where the outer node needs more than
#: v_max.
TURN_RATES = (0.0, 0.1, 0.2, 0.4, 0.8, 1.2)
#: [m] sensor ranges: the paper's 0.30 m and 0.10 m either side (as the robots study).
RANGES = (0.20, 0.30, 0.40)

#: The slices of the map. choice: the formation's geometry (D x Phi), the leader's motion
#: against the beams (turn rate x layout) and how far the beams must reach (range x D);
#: 53 cells, 2 380 distinct runs at 20 starts.
SLICES = (
    Slice(x="phi", x_values=PHI_VALUES, y="D", y_values=D_VALUES),
    Slice(x="layout", x_values=tuple(LAYOUTS), y="turn_rate", y_values=TURN_RATES),
    Slice(x="D", x_values=D_VALUES, y="max_range", y_values=RANGES),
)


@dataclass(frozen=True)
class ValidityStudy:
    """Where the claims hold.

    Attributes
    ----------
    cells : DataFrame
        One row per cell of every slice: ``slice``, the point (``D`` [R_R], ``phi`` [deg],
        ``turn_rate`` [rad/s], ``layout``, ``max_range`` [m]), ``paper`` (the paper's point),
        ``feasible`` and ``excess`` (the nodes' largest speed over v_max [m/s], <= 0 when
        feasible), ``starts``, the fraction of starts for which each claim holds (``c1``,
        ``c2_both``, ``c2_worse``, ``c3``), its 95 % Wilson interval (``c1_lo``, ``c1_hi``,
        ...) and the median over the starts of the worse robot's steady-state error per mode
        (``error_exact``, ``error_separate``, ``error_cooperative`` [m]).
    runs : DataFrame
        One row per cell and start: ``slice``, the point, ``paper``, ``start``, each claim (bool) and
        the worse robot's steady-state error per mode (``error_<mode>`` [m]).
    slices : tuple of Slice
    starts, seed : int
    """

    cells: pd.DataFrame
    runs: pd.DataFrame
    slices: tuple
    starts: int
    seed: int


def cell_scenarios(
    point: Point,
    starts: int = STARTS,
    base: Scenario | None = None,
    seed: int = SEED,
    distribution: InitialConditions | None = None,
) -> dict[str, list[Scenario]]:
    """The runs of one cell: ``{mode: [scenario per start]}``, the same draws in every mode.

    Parameters
    ----------
    point : Point
        The cell.
    starts : int
        Random starts (:func:`~formation_lib.studies.montecarlo.random_scenarios`).
    base : Scenario, optional
        Everything that no axis sets; default the paper's scenario.
    seed : int
        Seed of the draws: the same seed gives the same draws in every cell.
    distribution : InitialConditions, optional
        Default that of the Monte Carlo study.

    Returns
    -------
    dict of str to list of Scenario
        For each mode, one scenario per start; the modes' lists differ only in ``mode``.
    """
    check.instance("point", point, Point)
    starts = check.integer("starts", starts, minimum=1)
    seed = check.integer("seed", seed, minimum=0)
    if distribution is not None:
        check.instance("distribution", distribution, InitialConditions)
    drawn = random_scenarios(starts, point.scenario(base), seed, distribution)
    return {mode: [sc.replace(mode=mode) for sc in drawn] for mode in MODES}


def _shared(sc: Scenario, base_sensors) -> Scenario:
    """The run that stands for ``sc``: an exact-mode run does not read its beams."""
    return sc if sc.detects else sc.replace(sensors=base_sensors)


def validity_study(
    slices=SLICES,
    starts: int = STARTS,
    base: Scenario | None = None,
    seed: int = SEED,
    distribution: InitialConditions | None = None,
    executor: Executor | None = None,
    progress: bool = False,
    store=None,
) -> ValidityStudy:
    """Run every cell of ``slices`` from ``starts`` random starts in the three modes.

    A run is made once however many cells share it: the paper's point lies in every slice,
    and an ``exact`` run, which steers by the true leader and never reads its beams, is the
    same for every layout and range.

    Parameters
    ----------
    slices : sequence of Slice
        Default :data:`SLICES`.
    starts : int
        Random starts per cell, the same in every mode and cell.
    base : Scenario, optional
        Everything that no axis sets (duration, controller, detection, ...); default the
        paper's scenario.
    seed : int
        Seed of the starts.
    distribution : InitialConditions, optional
        Distribution of the starts; default that of the Monte Carlo study.
    executor : concurrent.futures.Executor, optional
        Where the runs go, see :func:`~formation_lib.studies.batch.run_summaries`.
    progress : bool
        Show a progress bar.
    store : path, optional
        A folder for the study's runs, a cache: they go to a subfolder of it named by a hash of
        their scenarios and of the model's code (:func:`formation_lib.studies.sweep.keyed_store`),
        each finished batch committed whole (:func:`formation_lib.studies.sweep.sweep`). Rerun
        with the same scenarios and code, the study reads them back, and an interrupted one
        computes only the batches it lacks; other scenarios or another code get a subfolder of
        their own (the stale ones are removed). None: nothing kept.

    Returns
    -------
    ValidityStudy
    """
    if not isinstance(slices, list | tuple) or not slices:
        raise ValueError(f"slices must be a non-empty sequence of Slice, got {slices!r}")
    for i, s in enumerate(slices):
        check.instance(f"slices[{i}]", s, Slice)
    names = [s.name for s in slices]
    if len(set(names)) != len(names):
        raise ValueError(f"slices must vary different pairs of axes, got {names}")
    starts = check.integer("starts", starts, minimum=1)
    seed = check.integer("seed", seed, minimum=0)
    check.flag("progress", progress)
    base = Scenario() if base is None else check.instance("base", base, Scenario)
    cells = [(s, p) for s in slices for p in s.points()]
    plan, index = [], {}
    for s, p in cells:
        for mode, runs in cell_scenarios(p, starts, base, seed, distribution).items():
            for k, sc in enumerate(runs):
                index.setdefault(_shared(sc, base.sensors), len(index))
                plan.append(((s.name, p, k, mode), index[_shared(sc, base.sensors)]))
    runs = list(index)
    if store is not None:
        store = keyed_store(store, runs, prefix="validity")
    summaries = run_summaries(runs, executor, progress, desc="validity map", store=store)
    errors = {key: summaries[i].steady_state_error for key, i in plan}
    run_rows, cell_rows = [], []
    for s, p in cells:
        point = {"slice": s.name} | {a: getattr(p, a) for a in AXES} | {"paper": p == PAPER}
        rows = []
        for k in range(starts):
            claims = evaluate(*(errors[s.name, p, k, m] for m in MODES))
            rows.append(
                point
                | {"start": k}
                | {c: getattr(claims, c) for c in CLAIMS}
                | {f"error_{m}": max(getattr(claims, m)) for m in MODES}
            )
        run_rows.extend(rows)
        cell_rows.append(point | _cell(pd.DataFrame(rows), check_feasibility(p.scenario(base))))
    return ValidityStudy(
        cells=pd.DataFrame(cell_rows),
        runs=pd.DataFrame(run_rows),
        slices=tuple(slices),
        starts=starts,
        seed=seed,
    )


def _cell(frame: pd.DataFrame, feasibility) -> dict:
    """A cell's columns from its starts' rows: feasibility, fractions, intervals, median errors."""
    starts = len(frame)
    out = {"feasible": feasibility.feasible, "excess": feasibility.excess, "starts": starts}
    for c in CLAIMS:
        held = int(frame[c].sum())
        lo, hi = wilson(held, starts, Z)
        out |= {c: held / starts, f"{c}_lo": lo, f"{c}_hi": hi}
    return out | {f"error_{m}": float(frame[f"error_{m}"].median()) for m in MODES}


def verdict(lo: float, hi: float) -> str:
    """``"holds"`` for most starts (``lo`` > :data:`MOST`), ``"fails"`` (``hi`` < MOST) or
    ``"undecided"``: what an interval [lo, hi] of a claim's fraction says, with its confidence."""
    return "holds" if lo > MOST else "fails" if hi < MOST else "undecided"


def validity_table(study: ValidityStudy) -> pd.DataFrame:
    """The study as a table to read: one row per cell, indexed by its slice.

    Parameters
    ----------
    study : ValidityStudy

    Returns
    -------
    DataFrame
        ``cell`` (the slice's two values, "(paper)" at the paper's point), ``feasible``
        ("yes", or by how much a node exceeds v_max), ``starts``, for each claim (``C1``,
        ``C2 both``, ``C2 worse``, ``C3``) the fraction of starts for which it holds with its
        95 % Wilson interval, as text ("0.95 [0.86, 0.98]"), and the median steady-state error
        of the worse robot per mode [mm].
    """
    check.instance("study", study, ValidityStudy)
    c = study.cells
    by_name = {s.name: s for s in study.slices}
    label = [
        ", ".join(f"{a} = {_fmt(row[a])}" for a in (by_name[row["slice"]].y, by_name[row["slice"]].x))
        + (" (paper)" if row["paper"] else "")
        for _, row in c.iterrows()
    ]
    feasible = [
        "yes" if ok else f"no: +{excess:.2f} m/s over v_max" for ok, excess in zip(c["feasible"], c["excess"])
    ]
    table = pd.DataFrame({"cell": label, "feasible": feasible, "starts": c["starts"]})
    for claim, (short, _) in CLAIMS.items():
        table[short] = [interval_text(*v) for v in zip(c[claim], c[f"{claim}_lo"], c[f"{claim}_hi"])]
    for mode in MODES:
        table[f"{mode} [mm]"] = 1000.0 * c[f"error_{mode}"]
    table.index = pd.Index(c["slice"], name="slice")
    return table


def interval_text(fraction: float, lo: float, hi: float) -> str:
    """A fraction with its interval, to two decimals, the interval rounded outwards (never
    narrower than computed): ``"0.95 [0.86, 0.99]"``."""
    return f"{fraction:.2f} [{round_down(lo):.2f}, {round_up(hi):.2f}]"


def round_down(x: float) -> float:
    """``x`` rounded down to two decimals: a lower bound printed never overstates."""
    return math.floor(100.0 * x + 1e-9) / 100.0


def round_up(x: float) -> float:
    """``x`` rounded up to two decimals: an upper bound printed never understates."""
    return math.ceil(100.0 * x - 1e-9) / 100.0


def _fmt(v) -> str:
    return v if isinstance(v, str) else f"{v:g}"


def _claim_axes(rows: int, axes, what: str):
    """A figure and its (rows, claims) grid of axes: new, or ``axes`` checked for that shape."""
    import matplotlib.pyplot as plt

    shape = (rows, len(CLAIMS))
    if axes is None:
        fig, axes = plt.subplots(*shape, figsize=(13.0, 3.0 * shape[0]), layout="constrained", squeeze=False)
        return fig, axes
    axes = np.asarray(axes, dtype=object)
    if axes.shape != shape:
        raise ValueError(f"axes must have shape {shape} ({what}, claims), got {axes.shape}")
    return axes.flat[0].figure, axes


def plot_validity(study: ValidityStudy, axes=None):
    """Heatmaps of the fraction of starts for which each claim holds: one row per slice.

    Each panel shows one claim over one slice, the fraction (0-1) written in every cell, with a
    "?" where its 95 % interval holds :data:`MOST` (the cell is undecided); the paper's cell is
    outlined in black and cells that are infeasible (a node faster than
    v_max on the leader's path) are hatched and marked "inf.".

    Parameters
    ----------
    study : ValidityStudy
    axes : array of Axes, optional
        Shape (number of slices, 4): one row per slice, one column per claim (``CLAIMS``).

    Returns
    -------
    Figure
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    check.instance("study", study, ValidityStudy)
    fig, axes = _claim_axes(len(study.slices), axes, "slices")
    cmap = plt.get_cmap("RdYlGn")
    for row, s in zip(axes, study.slices):
        cells = study.cells[study.cells["slice"] == s.name]
        grid = {(c[s.y], c[s.x]): c for _, c in cells.iterrows()}
        for ax, (claim, (short, label)) in zip(row, CLAIMS.items()):
            z = np.array([[grid[y, x][claim] for x in s.x_values] for y in s.y_values])
            image = ax.imshow(z, cmap=cmap, vmin=0.0, vmax=1.0, origin="lower", aspect="auto")
            for i, y in enumerate(s.y_values):
                for j, x in enumerate(s.x_values):
                    c = grid[y, x]
                    text = f"{c[claim]:.2f}" + (
                        "?" if verdict(c[f"{claim}_lo"], c[f"{claim}_hi"]) == "undecided" else ""
                    )
                    if not c["feasible"]:
                        text += "\ninf."
                        ax.add_patch(
                            Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//", lw=0, ec="0.35")
                        )
                    if c["paper"]:
                        ax.add_patch(Rectangle((j - 0.47, i - 0.47), 0.94, 0.94, fill=False, lw=2.0, ec="k"))
                    ax.text(j, i, text, ha="center", va="center", fontsize=7.5)
            ax.set_xticks(range(len(s.x_values)), [_fmt(v) for v in s.x_values], fontsize=8)
            ax.set_yticks(range(len(s.y_values)), [_fmt(v) for v in s.y_values], fontsize=8)
            ax.set_xlabel(FIGURE_LABELS[s.x], fontsize=8)
            ax.set_ylabel(FIGURE_LABELS[s.y], fontsize=8)
            ax.set_title(f"{short}: {label}", fontsize=9)
    fig.colorbar(image, ax=axes, shrink=0.6, label="fraction of starts for which the claim holds")
    fig.suptitle(
        f"Where the paper's claims hold: fraction of {study.starts} random starts per cell, '?' where its "
        f"95 % interval holds {MOST:g}; the paper's cell outlined, infeasible cells (a node faster than "
        "$v_{max}$) hatched",
        fontsize=10,
    )
    return fig


def plot_validity_intervals(study: ValidityStudy, axes=None):
    """The fractions with their 95 % intervals along D: one row per slice that varies D.

    Each panel shows one claim: the fraction of starts for which it holds against the node
    distance, one series per value of the slice's other axis (shifted a little sideways to
    be told apart), error bars the Wilson interval, a dashed line at :data:`MOST`. A cell holds
    for most starts where its whole bar is above the line, fails where it is below.

    Parameters
    ----------
    study : ValidityStudy
        With at least one slice that varies ``D``.
    axes : array of Axes, optional
        Shape (slices that vary D, claims).

    Returns
    -------
    Figure
    """

    check.instance("study", study, ValidityStudy)
    slices = [s for s in study.slices if "D" in (s.x, s.y)]
    if not slices:
        raise ValueError("study must hold a slice that varies D")
    fig, axes = _claim_axes(len(slices), axes, "slices that vary D")
    for row, s in zip(axes, slices):
        other = s.x if s.y == "D" else s.y
        values = s.x_values if other == s.x else s.y_values
        cells = study.cells[study.cells["slice"] == s.name].sort_values("D")
        for ax, (claim, (short, label)) in zip(row, CLAIMS.items()):
            for j, value in enumerate(values):
                c = cells[cells[other] == value]
                shift = 0.12 * (j - (len(values) - 1) / 2)
                bars = np.vstack([c[claim] - c[f"{claim}_lo"], c[f"{claim}_hi"] - c[claim]])
                ax.errorbar(
                    c["D"] + shift, c[claim], yerr=bars, fmt="o-", ms=3, lw=1, capsize=2,
                    label=f"{FIGURE_LABELS[other].split(' [')[0]} = {_fmt(value)}",
                )  # fmt: skip
            ax.axhline(MOST, color="0.4", ls="--", lw=0.8)
            ax.set_ylim(-0.03, 1.03)
            ax.set_xticks(sorted(set(cells["D"])))
            ax.set_xlabel(FIGURE_LABELS["D"], fontsize=8)
            ax.set_title(f"{short}: {label}", fontsize=9)
        row[0].set_ylabel("fraction of starts", fontsize=8)
        row[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(
        f"The fractions of {study.starts} starts with their 95 % Wilson intervals: a claim holds for "
        f"most starts where its bar lies above {MOST:g}, fails where it lies below",
        fontsize=10,
    )
    return fig


#: [R_R] node distance of the out-of-reach runs: the widest of the map, where the leader's
#: nearest corner is beyond the paper's range from a robot at its node (see D_VALUES).
FAR_D = 8.0
#: Seeds of the out-of-reach runs (the robots' initial guesses; the paper's starts otherwise).
#: choice: ten, so that the range of the table is that of more than a couple of guesses.
FAR_SEEDS = tuple(range(10))


def out_of_reach(
    seeds=FAR_SEEDS, base: Scenario | None = None, executor: Executor | None = None
) -> pd.DataFrame:
    """The paper's scenario with its nodes at :data:`FAR_D` R_R, in the three modes, per seed.

    Parameters
    ----------
    seeds : sequence of int
        Scenario seeds: each draws the robots' initial guesses.
    base : Scenario, optional
        Default the paper's scenario; its formation's D is replaced.
    executor : concurrent.futures.Executor, optional
        See :func:`~formation_lib.studies.batch.run_summaries`.

    Returns
    -------
    DataFrame
        One row per seed (the index): each robot's steady-state error per mode
        (``<mode> <i>`` [m], robots from 1) and, for each mode that detects, ``<mode>: first
        detection [s]``, the time of its first detection by any robot (NaN: none ever did).
    """
    if not isinstance(seeds, list | tuple | range) or not seeds:
        raise ValueError(f"seeds must be a non-empty sequence of integers, got {seeds!r}")
    seeds = [check.integer(f"seeds[{i}]", s, minimum=0) for i, s in enumerate(seeds)]
    base = Scenario() if base is None else check.instance("base", base, Scenario)
    point = Point(D=FAR_D, phi=PAPER.phi, turn_rate=PAPER.turn_rate, layout=PAPER.layout)
    far = point.scenario(base).replace(sensors=base.sensors, leader=base.leader)
    runs = [far.replace(mode=m, seed=s) for s in seeds for m in MODES]
    summaries = iter(zip(runs, run_summaries(runs, executor)))
    rows = []
    for s in seeds:
        row, first = {"seed": s}, {}
        for m in MODES:
            sc, got = next(summaries)
            row |= {f"{m} {i}": e for i, e in enumerate(got.steady_state_error, start=1)}
            if sc.detects:  # a mode that detects: when it first did
                first[f"{m}: first detection [s]"] = got.first_detection
        rows.append(row | first)
    return pd.DataFrame(rows).set_index("seed")


def out_of_reach_table(frame: pd.DataFrame) -> tuple[str, pd.DataFrame]:
    """The out-of-reach runs to read: a sentence of their ranges, and the errors in mm.

    Parameters
    ----------
    frame : DataFrame
        Of :func:`out_of_reach`.

    Returns
    -------
    (str, DataFrame)
        The sentence, and ``frame`` with each error column in mm (``<mode> <i> [mm]``).
    """
    check.instance("frame", frame, pd.DataFrame)
    errors = [c for c in frame.columns if c[-1].isdigit()]
    worse = {m: 1000.0 * frame[[c for c in errors if c.startswith(f"{m} ")]].max(axis=1) for m in MODES}
    seeds = list(frame.index)
    span = ", ".join(map(str, seeds))
    if seeds == list(range(seeds[0], seeds[-1] + 1)):
        span = f"{seeds[0]}–{seeds[-1]}"

    def spread(m, digits):
        lo, hi = f"{worse[m].min():.{digits}f}", f"{worse[m].max():.{digits}f}"
        return f"{lo} mm" if lo == hi else f"{lo}–{hi} mm"

    text = (
        f"The paper's scenario with the nodes at D = {FAR_D:g} R_R, over seeds {span} (the robots' "
        f"initial guesses): the worse robot's steady-state error is {spread('separate', 0)} with "
        f"separate detection, {spread('cooperative', 0)} with pooled detection and "
        f"{spread('exact', 2)} with the exact leader (`formation_lib.studies.validity.out_of_reach`)."
    )
    table = frame.rename(columns={c: f"{c} [mm]" for c in errors})
    for c in errors:
        table[f"{c} [mm]"] = 1000.0 * frame[c]
    for first in (c for c in table.columns if c.endswith("first detection [s]")):
        table[first] = [f"{t:.3g}" if t == t else "never" for t in table[first]]
    return text, table
