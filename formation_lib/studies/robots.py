"""More robots: does pooling more followers' data lower the detection and formation error?

The paper flies N = 2 followers on Fig. 1's triangle, nodes at D = 5 R_R and
Phi = -120 deg, +120 deg. Here N = 2 to 6 followers share the leader's rear arc
(:func:`rear_arc_formation`), each with its beams spread evenly over the front fan
(:func:`fan_directions`), and the number of beams and their range are knobs. Every
configuration is run from the same random initial conditions of the Monte Carlo study
(:class:`~formation_lib.studies.montecarlo.InitialConditions`), so its answer is not that of
one lucky start.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from .. import _validate as check
from ..parameters import MODE_TABLE, MODES, Formation, Scenario
from ..scenarios import DETECTING
from .batch import run_summaries
from .montecarlo import random_scenarios

#: [deg] the arc of node angles Phi, from the paper's -120 deg through the rear to +120 deg.
#: choice: from a node on this arc the leader lies within +/-60 deg of the follower's heading,
#: inside its +/-75 deg beam fan (a node abeam, Phi = +/-90 deg, would have the leader at
#: 90 deg, outside every beam). N = 2 gives the paper's triangle; N = 3 adds a robot right
#: behind the leader; at N = 6 neighbours are 24 deg apart, 0.135 m between centres at
#: D = 5 R_R, just clear of the 0.13 m robot diameter.
ARC_DEG = (-120.0, -240.0)
#: [deg] half-width of the beam fan of :func:`fan_directions`: the paper scenario's beams
#: span -75 to +75 deg (formation_lib.parameters.SensorParams).
FAN_DEG = 75.0
ROBOTS = (2, 3, 4, 5, 6)
SEED = 11


def rear_arc_formation(n_robots: int, D: float = 0.325) -> Formation:
    """N nodes evenly spaced on the leader's rear arc at distance ``D`` [m] (see ``ARC_DEG``)."""
    if not isinstance(n_robots, int | np.integer) or n_robots < 1:
        raise ValueError(f"n_robots must be a positive integer, got {n_robots!r}")
    if n_robots == 1:
        return Formation(D=(D,), phi_deg=(180.0,))
    phi = np.linspace(ARC_DEG[0], ARC_DEG[1], n_robots)
    phi = (phi + 180.0) % 360.0 - 180.0  # wrapped to [-180, 180)
    return Formation(D=(D,) * n_robots, phi_deg=tuple(float(p) for p in phi))


def leader_bearing_deg(formation: Formation) -> tuple[float, ...]:
    """Bearing [deg] of the leader's centre seen from each node, from the node's heading.

    On a straight path a node moves parallel to the leader, so a follower holding its node
    heads as the leader does and sees it at ``Phi + 180 deg`` (wrapped to [-180, 180)): at
    -60 deg from the paper's node at Phi = 120 deg, at 0 from a node right behind.
    """
    check.instance("formation", formation, Formation)
    return tuple(float((p + 360.0) % 360.0 - 180.0) for p in formation.phi_deg)


def fan_directions(n_beams: int) -> tuple[float, ...]:
    """``n_beams`` directions [deg] spread evenly over +/-FAN_DEG; 6 gives the paper's layout."""
    if not isinstance(n_beams, int | np.integer) or n_beams < 1:
        raise ValueError(f"n_beams must be a positive integer, got {n_beams!r}")
    if n_beams == 1:
        return (0.0,)
    return tuple(float(d) for d in np.linspace(-FAN_DEG, FAN_DEG, n_beams))


@dataclass(frozen=True)
class RobotsStudy:
    """Steady-state errors for N followers, per mode and sensor configuration.

    Attributes
    ----------
    runs : DataFrame
        One row per run: ``n_robots``, ``n_beams``, ``max_range`` [m], ``mode``, ``rep``,
        ``error`` and ``estimate_error`` (worse robot, steady state) [m],
        ``mean_estimate_error`` (mean over the robots) [m], ``first_detection`` [s].
    """

    runs: pd.DataFrame


def robots_study(
    robots=ROBOTS,
    modes=MODES,
    sensors=((6, 0.30),),
    reps: int = 5,
    base: Scenario | None = None,
    seed: int = SEED,
    executor: Executor | None = None,
    progress: bool = False,
) -> RobotsStudy:
    """Simulate every N in ``robots`` with every sensor configuration, in every mode.

    Parameters
    ----------
    robots : sequence of int
        Numbers of followers N.
    modes : sequence of str
    sensors : sequence of (int, float)
        Sensor configurations, each ``(n_beams, max_range)``: the beams per robot, spread over
        the fan (:func:`fan_directions`), and their range D_L max [m].
    reps : int
        Random initial conditions per configuration (the same draws for every mode).
    base : Scenario, optional
        Everything else; default the paper's scenario.
    """
    if not isinstance(reps, int) or reps < 1:
        raise ValueError(f"reps must be a positive integer, got {reps!r}")
    modes = tuple(check.choice("modes", m, MODES) for m in modes)
    base = Scenario() if base is None else base
    todo, keys = [], []
    for n in robots:
        for nb, reach in sensors:
            fan = replace(base.sensors, directions_deg=fan_directions(nb), max_range=reach)
            cfg = base.replace(formation=rear_arc_formation(n), sensors=fan, initial_poses=None)
            for rep, sc in enumerate(random_scenarios(reps, cfg, seed + 1000 * n)):
                for mode in modes:
                    todo.append(sc.replace(mode=mode))
                    keys.append((n, nb, float(reach), mode, rep))
    summaries = run_summaries(todo, executor, progress, desc="more robots")
    rows = [
        dict(zip(("n_robots", "n_beams", "max_range", "mode", "rep"), k))
        | {
            "error": s.worst_error,
            "estimate_error": s.worst_estimate_error,
            "mean_estimate_error": float(np.mean(s.estimate_error)),
            "first_detection": s.first_detection,
        }
        for k, s in zip(keys, summaries)
    ]
    return RobotsStudy(runs=pd.DataFrame(rows))


#: [m] the paper's sensor range, at which every beam count is flown in every mode
PAPER_RANGE = 0.30
#: beams per robot at the other ranges: the paper's six
PAPER_BEAMS = 6


def robots_and_ranges_study(
    robots=ROBOTS,
    beams=(3, 6, 12),
    ranges=(0.20, 0.30, 0.40),
    reps: int = 5,
    base: Scenario | None = None,
    seed: int = SEED,
    executor: Executor | None = None,
    progress: bool = False,
) -> RobotsStudy:
    """The study of ``make studies``: the beam count at the paper's range, the range at six beams.

    Every beam count of ``beams`` is flown at ``PAPER_RANGE`` in every mode; every other
    range of ``ranges`` with ``PAPER_BEAMS`` beams, in ``separate`` and ``cooperative`` mode
    only (an ``exact`` run never reads its beams). The runs are those of :func:`robots_study`
    with the same arguments, start for start.

    Parameters
    ----------
    robots, beams, ranges, reps, base, seed, executor, progress
        As for :func:`robots_study`.

    Returns
    -------
    RobotsStudy
    """
    ranges = tuple(check.positive(f"ranges[{i}]", r) for i, r in enumerate(ranges))
    runs = [
        robots_study(
            robots,
            sensors=[(nb, PAPER_RANGE) for nb in beams],
            reps=reps,
            base=base,
            seed=seed,
            executor=executor,
            progress=progress,
        ).runs
    ]
    extra = tuple(r for r in ranges if abs(r - PAPER_RANGE) > 1e-12)
    if extra:
        more = robots_study(
            robots,
            modes=DETECTING,
            sensors=[(PAPER_BEAMS, r) for r in extra],
            reps=reps,
            base=base,
            seed=seed,
            executor=executor,
            progress=progress,
        )
        runs.append(more.runs)
    return RobotsStudy(runs=pd.concat(runs, ignore_index=True))


def select(study: RobotsStudy, n_beams: int | None = None, max_range: float | None = None) -> RobotsStudy:
    """The runs of ``study`` with ``n_beams`` beams and/or a range of ``max_range`` [m] (None: any)."""
    check.instance("study", study, RobotsStudy)
    keep = np.ones(len(study.runs), dtype=bool)
    if n_beams is not None:
        keep &= study.runs["n_beams"].to_numpy() == check.integer("n_beams", n_beams, minimum=1)
    if max_range is not None:
        keep &= np.isclose(study.runs["max_range"].to_numpy(), check.positive("max_range", max_range))
    if not keep.any():
        raise ValueError(f"study has no runs with n_beams={n_beams!r} and max_range={max_range!r}")
    return RobotsStudy(runs=study.runs[keep].reset_index(drop=True))


def robots_table(study: RobotsStudy, value: str = "error") -> pd.DataFrame:
    """Median of ``value`` [mm] per N (rows) and mode, beam count and range (columns).

    Columns that carry no information are left out: those of a mode that is 0 throughout
    (the ``exact`` mode's detection error: it is given the true leader), and a column level
    that takes one value only (e.g. the range when one range was flown), which is kept in
    ``table.attrs["fixed"]`` as ``{level: value}``. A mode whose columns are all equal (the
    ``exact`` mode's formation error, which no sensor set-up changes) is shown once, its
    sensor levels as ``"any"``.
    """
    check.choice("value", value, ("error", "estimate_error", "mean_estimate_error"))
    table = (
        study.runs.pivot_table(
            index="n_robots", columns=["mode", "n_beams", "max_range"], values=value, aggfunc="median"
        )
        * 1000.0
    )
    keep = []
    for mode in dict.fromkeys(table.columns.get_level_values("mode")):
        cols = [c for c in table.columns if c[0] == mode]
        block = table[cols].to_numpy()
        if np.all(block == 0.0):
            continue
        if len(cols) > 1 and all(
            np.array_equal(block[:, 0], block[:, j], equal_nan=True) for j in range(len(cols))
        ):
            keep.append(table[cols[0]].rename((mode, "any", "any")))
        else:
            keep.extend(table[c] for c in cols)
    if not keep:
        out = table.iloc[:, :0]
        out.attrs["fixed"] = {}
        return out
    out = pd.concat(keep, axis=1)
    out.columns = pd.MultiIndex.from_tuples(list(out.columns), names=table.columns.names)
    fixed = {}
    for name in ("n_beams", "max_range"):
        values = set(out.columns.get_level_values(name)) - {"any"}
        if len(values) == 1 and len(out.columns.names) > 1:
            v = values.pop()
            fixed[name] = v.item() if isinstance(v, np.generic) else v
            out.columns = out.columns.droplevel(name)
    out.attrs["fixed"] = fixed
    return out


def describe_fixed(table: pd.DataFrame) -> str:
    """The column levels :func:`robots_table` left out, in words: ``"max_range = 0.3 m"``."""
    units = {"max_range": " m"}
    fixed = table.attrs.get("fixed", {})
    return ", ".join(f"{name} = {value:g}{units.get(name, '')}" for name, value in fixed.items()) or "nothing"


def plot_robots(study: RobotsStudy, axes=None, n_beams: int = 6, max_range: float = 0.30):
    """Detection and formation error against N per mode (median, band 25-75 %), one sensor setup."""
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.9), layout="constrained")
    else:
        fig = axes[0].figure
    runs = study.runs[(study.runs["n_beams"] == n_beams) & np.isclose(study.runs["max_range"], max_range)]
    colors = {"exact": "0.3", "separate": "tab:orange", "cooperative": "tab:blue"}
    for ax, value, title in (
        (axes[0], "estimate_error", "detection error"),
        (axes[1], "error", "steady-state formation error"),
    ):
        for mode, grp in runs.groupby("mode", sort=False):
            if value == "estimate_error" and not MODE_TABLE[mode].detects:
                continue
            q = grp.groupby("n_robots")[value].quantile([0.25, 0.5, 0.75]).unstack() * 1000.0
            ax.plot(q.index, q[0.5], "-o", ms=3, color=colors.get(mode), label=mode)
            ax.fill_between(q.index, q[0.25], q[0.75], color=colors.get(mode), alpha=0.15, lw=0)
        ax.set_yscale("log")
        ax.set_xlabel("followers N")
        ax.set_ylabel("worse robot [mm]")
        ax.set_title(title, fontsize=10)
        ax.set_xticks(sorted(runs["n_robots"].unique()))
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[1].legend(fontsize=8)
    fig.suptitle(
        f"{n_beams} beams of {max_range:.2f} m per robot: median over the starts, band 25-75 %", fontsize=10
    )
    return fig


def plot_sensor_knobs(study: RobotsStudy, ax=None, mode: str = "cooperative"):
    """Detection error against N for every beam count and range of the study, one mode."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0), layout="constrained") if ax is None else (ax.figure, ax)
    runs = study.runs[study.runs["mode"] == mode]
    for (nb, rng_), grp in runs.groupby(["n_beams", "max_range"]):
        med = grp.groupby("n_robots")["estimate_error"].median() * 1000.0
        ax.plot(med.index, med.to_numpy(), "-o", ms=3, label=f"{nb} beams, {rng_:.2f} m")
    ax.set_yscale("log")
    ax.set_xlabel("followers N")
    ax.set_ylabel(f"detection error, {mode}, median [mm]")
    ax.set_xticks(sorted(runs["n_robots"].unique()))
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(fontsize=8)
    return fig
