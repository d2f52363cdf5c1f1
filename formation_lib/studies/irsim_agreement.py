"""Agreement with a second simulator: the paper's three modes in this library and in IR-SIM.

Every claim of this repository is measured in its own simulator. Here the same random starts
(:func:`~formation_lib.studies.montecarlo.random_scenarios`, the Monte Carlo study's
distribution) run in both: this library's loop (:func:`formation_lib.simulation.simulate`)
and IR-SIM through :func:`formation_lib.irsim_adapter.simulate_irsim`, where IR-SIM's own
kinematics, lidar and collision test move and sense the robots and this library's phases
decide. Each run is reduced where it ran (:func:`reduce_pair`, which runs the IR-SIM twin of
the scenario it is given); the table (:func:`agreement_table`) gives, per mode, the median
and the 95 % interval of the differences IR-SIM minus ours of the steady-state error, the
detection error and t_c, and the claims C1-C3 as measured in each.

Where the two differ, and why:

* **Integrator.** This library advances a robot along the exact arc of eq. (2) under the
  command held over the sample; IR-SIM's ``diff`` kinematics takes a forward-Euler step,
  ``x += v cos(theta) dt``. Both turn the heading by exactly ``omega dt``, but the Euler step
  leaves the path on the chord's tangent: a lateral offset of ``v omega dt^2 / 2`` a sample,
  a few micrometres during the turn, which adds up along it. The leader is IR-SIM's too,
  driven by the same commands, so its path differs from ours by the same mechanism (under a
  millimetre over the turn, a test bounds it); every error is measured against each
  simulator's own leader. A follower integrated by Euler also lags its node a little in the
  curve, which raises the steady-state error after the turn by a fraction of a millimetre.
* **Beam hit model.** The rays are the same (IR-SIM's lidar casts from the centre through
  the rim; ours from the rim), and both intersect the leader's square exactly, so a beam
  that hits in one simulator hits at the same range in the other when the robots stand at
  the same pose. They do not quite: the integrator moves them apart by micrometres, and a
  beam that grazes a corner then hits in one and misses in the other. The detection builds
  its hull from those hits, so the detection error, a property of a handful of hull points,
  changes in jumps; t_c, the last jump, can move by seconds when one late grazing hit
  appears in one simulator only. Circles of a world are polygons in IR-SIM (64 sides).
* **Timing of commands.** None in the adapter: in both, the robots sense at the sample's
  poses, decide, and the command is held over the next sample (zero-order hold); IR-SIM's
  step moves every body, then casts every beam, which is the same order. The followers
  carry their stored points with the leader's motion as IR-SIM moved it (not our exact arc),
  so the carried data stay on the leader's body there too.
"""

from __future__ import annotations

import os
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import _validate as check
from ..claims import STEADY_FRACTION, evaluate
from ..parameters import MODES, Scenario
from ..simulation import SimResult, simulate
from .montecarlo import SEED, random_scenarios
from .summary import summarize

#: random starts per mode (the issue asks >= 50)
STARTS = 50
#: the two simulators, in the table's order
SIMULATORS = ("ours", "IR-SIM")


@dataclass(frozen=True)
class PairRun:
    """One start in one mode, in both simulators: per robot, the steady-state error and the
    detection error over the last ``STEADY_FRACTION`` [m]; t_c [s] (NaN if none); and whether
    IR-SIM saw bodies overlap."""

    error: tuple[float, ...]
    estimate_error: tuple[float, ...]
    t_c: float
    irsim_error: tuple[float, ...]
    irsim_estimate_error: tuple[float, ...]
    irsim_t_c: float
    irsim_collision: bool


def _figures(result: SimResult):
    s = summarize(result, STEADY_FRACTION)
    return s.steady_state_error, s.estimate_error, result.change_time()


def reduce_pair(result: SimResult) -> PairRun:
    """Our run reduced, and the same scenario run in IR-SIM and reduced alike (where it ran)."""
    from ..irsim_adapter import simulate_irsim

    theirs = simulate_irsim(result.scenario)
    e, d, t = _figures(result)
    ie, idet, it = _figures(theirs)
    return PairRun(e, d, t, ie, idet, it, bool(theirs.collision.any()))


@dataclass(frozen=True)
class AgreementStudy:
    """The runs of :func:`agreement_study`: one row per start and mode, ``start``, ``mode`` and
    the :class:`PairRun` columns (``error_1``, ..., ``irsim_t_c``)."""

    runs: pd.DataFrame
    starts: int
    seed: int


def _pool(executor):
    return ProcessPoolExecutor(os.cpu_count() or 1) if executor is None else executor


def agreement_study(
    starts: int = STARTS,
    base: Scenario | None = None,
    seed: int = SEED,
    executor: Executor | None = None,
    progress: bool = False,
    cache=None,
) -> AgreementStudy:
    """Run ``starts`` random starts in every mode in both simulators.

    Parameters
    ----------
    starts : int
        Random starts, the same in every mode (paired).
    base : Scenario, optional
        Everything but the mode and the start; default the paper's scenario.
    seed : int
        Seed of the starts.
    executor : concurrent.futures.Executor, optional
        Where the runs go; default local processes, one per core (IR-SIM is Python: threads
        would wait on each other).
    progress : bool
        Show a progress bar.
    cache : path, optional
        A folder of stores (:func:`~formation_lib.studies.sweep.keyed_store`): the runs are kept
        there and read back by the same starts and code. None: nothing kept.
    """
    from .sweep import keyed_store, sweep

    starts = check.integer("starts", starts, minimum=1)
    base = check.instance("base", Scenario() if base is None else base, Scenario)
    drawn = random_scenarios(starts, base, seed)
    todo = [sc.replace(mode=m) for m in MODES for sc in drawn]
    pool = _pool(executor)
    try:
        if cache is None:
            from .. import simulate_many

            rows = [columns_of(r) for r in simulate_many(todo, executor=pool, warn=False, reduce=reduce_pair)]
        else:
            store = keyed_store(cache, todo, "irsim", reduce_pair)
            done = sweep(todo, store, pool, reduce=reduce_pair, progress=progress, desc="IR-SIM")
            rows = done.table.drop(columns="run").to_dict("records")
    finally:
        if executor is None:
            pool.shutdown()
    keys = [{"start": k % starts, "mode": sc.mode} for k, sc in enumerate(todo)]
    return AgreementStudy(runs=pd.DataFrame([k | r for k, r in zip(keys, rows)]), starts=starts, seed=seed)


def columns_of(run: PairRun) -> dict:
    """The flat columns of a :class:`PairRun` (as the sweep stores them)."""
    from .sweep import columns

    return columns(run)


def _per_robot(runs: pd.DataFrame, prefix: str) -> np.ndarray:
    cols = sorted(c for c in runs.columns if c.startswith(prefix) and c[len(prefix) :].isdigit())
    return runs[cols].to_numpy(dtype=float)


def _interval(x: np.ndarray, scale: float) -> str:
    x = x[np.isfinite(x)] * scale
    if not len(x):
        return "n/a"
    lo, mid, hi = np.quantile(x, [0.025, 0.5, 0.975])
    return f"{mid:+.3g} [{lo:+.3g}, {hi:+.3g}]"


def differences(study: AgreementStudy) -> pd.DataFrame:
    """Per start and mode: IR-SIM minus ours of the worse robot's steady-state error and
    detection error [m] and of t_c [s]."""
    r = study.runs
    return pd.DataFrame(
        {
            "mode": r["mode"],
            "start": r["start"],
            "error": _per_robot(r, "irsim_error_").max(axis=1) - _per_robot(r, "error_").max(axis=1),
            "estimate_error": _per_robot(r, "irsim_estimate_error_").max(axis=1)
            - _per_robot(r, "estimate_error_").max(axis=1),
            "t_c": r["irsim_t_c"] - r["t_c"],
        }
    )


def claims_rates(study: AgreementStudy) -> dict[str, dict[str, float]]:
    """The share of starts in which each claim holds, per simulator: ``{claim: {sim: share}}``."""
    r = study.runs
    out: dict[str, dict[str, float]] = {c: {} for c in ("C1", "C2 worse", "C2 both", "C3")}
    for sim, prefix in zip(SIMULATORS, ("error_", "irsim_error_")):
        errors = {m: _per_robot(r[r["mode"] == m].sort_values("start"), prefix) for m in MODES}
        held = [evaluate(*(errors[m][k] for m in MODES)) for k in range(study.starts)]
        for claim, field in zip(out, ("c1", "c2_worse", "c2_both", "c3")):
            out[claim][sim] = float(np.mean([getattr(h, field) for h in held]))
    return out


def agreement_table(study: AgreementStudy) -> pd.DataFrame:
    """Per mode: the median and 95 % interval of the differences IR-SIM minus ours, and the
    medians in each simulator (errors in mm, t_c in s)."""
    d = differences(study)
    r = study.runs
    rows = []
    for m in MODES:
        dm, rm = d[d["mode"] == m], r[r["mode"] == m]
        rows.append(
            {
                "mode": m,
                "starts": len(dm),
                "steady-state error, ours [mm]": 1e3 * float(np.median(_per_robot(rm, "error_").max(axis=1))),
                "IR-SIM [mm]": 1e3 * float(np.median(_per_robot(rm, "irsim_error_").max(axis=1))),
                "difference [mm]": _interval(dm["error"].to_numpy(), 1e3),
                "detection error difference [mm]": _interval(dm["estimate_error"].to_numpy(), 1e3),
                "t_c difference [s]": _interval(dm["t_c"].to_numpy(), 1.0),
                "IR-SIM overlaps": int(rm["irsim_collision"].sum()),
            }
        )
    return pd.DataFrame(rows).set_index("mode")


def claims_in_both(study: AgreementStudy) -> pd.DataFrame:
    """C1-C3 in each simulator: the share of starts in which each holds [%]."""
    rates = claims_rates(study)
    frame = pd.DataFrame(
        {sim: [100.0 * rates[c][sim] for c in rates] for sim in SIMULATORS}, index=list(rates)
    )
    frame.index.name = "claim [% of starts]"
    return frame


def agreement_markdown(study: AgreementStudy, table) -> str:
    """The study's Markdown: its two tables with their captions (``table`` formats a frame)."""
    return (
        f"The paper's three modes in this library and in IR-SIM, {study.starts} random starts each "
        f"(seed {study.seed}): the worse robot's steady-state error and detection error over the last "
        f"{100 * STEADY_FRACTION:g} % of the run, and t_c; differences IR-SIM minus ours, median "
        "[2.5 %, 97.5 %] (formation_lib.studies.irsim_agreement.agreement_table)\n\n"
        + table(agreement_table(study))
        + "\nThe claims in each simulator, the same starts "
        "(formation_lib.studies.irsim_agreement.claims_in_both)"
        "\n\n" + table(claims_in_both(study))
    )


def summary_line(study: AgreementStudy) -> str:
    """The study in one line (the README's): per mode, the median and 95 % interval of the
    difference of the worse robot's steady-state error, and the claims in each simulator."""
    d = differences(study)
    parts = [f"{m} {_interval(d.loc[d['mode'] == m, 'error'].to_numpy(), 1e3)} mm" for m in MODES]
    rates = claims_rates(study)
    held = ", ".join(
        f"{c} holds in {100 * r['IR-SIM']:.0f} % of the starts in IR-SIM ({100 * r['ours']:.0f} % in ours)"
        for c, r in ((c, rates[c]) for c in ("C1", "C3"))
    )
    return (
        f"In IR-SIM, over {study.starts} random starts a mode, the worse robot's steady-state error "
        f"differs from ours (IR-SIM minus ours, median [95 % interval]) by {'; '.join(parts)}; "
        f"{held} ([the table](data/study_irsim.md)).\n"
    )


def study_from_table(path) -> AgreementStudy:
    """The study back from its runs as written (``study_irsim.csv``)."""
    runs = pd.read_csv(path)
    return AgreementStudy(runs=runs, starts=int(runs["start"].max()) + 1, seed=SEED)


@dataclass(frozen=True)
class Trajectories:
    """The paper's start in every mode in both simulators: ``{(mode, simulator): SimResult}``."""

    runs: dict


def paper_trajectories(base: Scenario | None = None) -> Trajectories:
    """The paper's default start in the three modes, in this library and in IR-SIM."""
    from ..irsim_adapter import simulate_irsim

    base = check.instance("base", Scenario() if base is None else base, Scenario)
    runs = {}
    for m in MODES:
        sc = base.replace(mode=m)
        runs[(m, SIMULATORS[0])] = simulate(sc, warn=False)
        runs[(m, SIMULATORS[1])] = simulate_irsim(sc)
    return Trajectories(runs)


def plot_trajectories(traj: Trajectories, axes=None):
    """The leader's and the followers' paths, ours solid and IR-SIM's dashed, a panel per mode
    (its name in the title, :data:`formation_lib.parameters.MODES`), with the largest distance
    between the two simulators' follower paths beside it, and one legend below."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator, MultipleLocator

    if axes is None:
        fig, axes = plt.subplots(1, len(MODES), figsize=(9.0, 6.0), layout="constrained")
    fig = axes[0].figure
    for ax, m in zip(axes, MODES):
        ours, theirs = traj.runs[(m, SIMULATORS[0])], traj.runs[(m, SIMULATORS[1])]
        ax.plot(*ours.leader[:, :2].T, color="0.5", lw=1.0, label="leader")
        for i in range(ours.pose.shape[1]):
            ax.plot(*ours.pose[:, i, :2].T, color=f"C{i}", lw=1.0, label=f"robot {i + 1}, ours")
            ax.plot(*theirs.pose[:, i, :2].T, "--", color=f"C{i}", lw=1.2, label=f"robot {i + 1}, IR-SIM")
        gap = float(np.hypot(*(ours.pose[..., :2] - theirs.pose[..., :2]).transpose(2, 0, 1)).max())
        ax.set_title(f"{m}, {1e3 * gap:.2g} mm", fontsize=9)
        ax.xaxis.set_major_locator(MultipleLocator(1.0))  # not to scale: x and y in panels of one height
        ax.yaxis.set_major_locator(MaxNLocator(2))
        ax.set_xlabel("x [m]")
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[0].set_ylabel("y [m]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="outside lower center", ncol=3)
    return fig


__all__ = [
    "STARTS",
    "AgreementStudy",
    "PairRun",
    "agreement_study",
    "agreement_table",
    "claims_in_both",
    "differences",
    "paper_trajectories",
    "plot_trajectories",
    "reduce_pair",
    "study_from_table",
    "summary_line",
]
