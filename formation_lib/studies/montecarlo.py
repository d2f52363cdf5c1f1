"""Monte Carlo over initial conditions: how typical is the paper's single run?

The paper shows one run per detection mode from one starting configuration. Here the
followers' initial poses and their initial guesses of the leader's position are drawn at
random, the same draws for every mode (a paired comparison), and the steady-state
formation error of the worse robot (``SimResult.steady_state_error``, the last 10 % of the
run) is collected for ``exact``, ``separate`` and ``cooperative`` detection.

The distribution (a choice, documented in :class:`InitialConditions`) keeps what the
paper's setting needs: the followers start behind the leader with it ahead of their
beams, they do not start on top of each other or of the leader, and the guess is only a
rough prior, replaced at the first detection.
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .. import _validate as check
from ..parameters import MODES, Scenario, default_initial_poses
from .batch import run_summaries

#: seed of the study's draws (any fixed value; this one is the paper's year)
SEED = 2012


@dataclass(frozen=True)
class InitialConditions:
    """The distribution of initial conditions (choices, with their reasons).

    Each follower ``i`` starts uniformly in a disc around its documented start
    (:func:`~formation_lib.parameters.default_initial_poses`: 0.6 m behind the leader,
    spread 0.9 m across its path), with its heading uniform around the leader's; each
    robot's initial guess of the leader's position is uniform in a disc around the leader's
    true start.
    """

    # [m] radius of the disc of start positions. choice: 0.2 m, a third of the distance
    # behind the leader: every start stays >= 0.5 m from the leader, the leader stays ahead
    # of the +/-75 deg beam fan, and the paper's two followers (0.9 m apart) never overlap.
    start_radius: float = 0.2
    # [deg] half-width of the uniform heading spread about the leader's heading. choice:
    # 45 deg, so that the followers may start turned well away from their nodes without
    # looking backwards, where their beams could never find the leader.
    heading_spread_deg: float = 45.0
    # [m] radius of the disc of initial guesses around the leader's true start. choice:
    # 0.1 m, a rough prior of the size of the leader itself (side 0.13 m), like a coarse
    # global fix; the guess steers the robots only until their first n_data points.
    guess_radius: float = 0.1

    def __post_init__(self):
        check.non_negative("start_radius", self.start_radius)
        check.non_negative("heading_spread_deg", self.heading_spread_deg)
        check.non_negative("guess_radius", self.guess_radius)
        if self.heading_spread_deg > 180.0:
            raise ValueError(f"heading_spread_deg must be <= 180, got {self.heading_spread_deg!r}")

    def sample(self, base: Scenario, rng: np.random.Generator) -> dict:
        """One draw for ``base``'s formation: ``{"initial_poses": ..., "initial_guess": ...}``.

        The draws are made in a fixed order (positions, headings, guesses), so a seed gives
        the same conditions on any machine.
        """
        n = base.n_robots
        nominal = np.asarray(default_initial_poses(base.formation, base.leader))
        start = nominal[:, :2] + _in_disc(rng, n, self.start_radius)
        heading = nominal[:, 2] + np.deg2rad(rng.uniform(-1.0, 1.0, n) * self.heading_spread_deg)
        guess = np.asarray(base.leader.start_pose[:2]) + _in_disc(rng, n, self.guess_radius)
        poses = tuple((float(x), float(y), float(th)) for (x, y), th in zip(start, heading))
        return {"initial_poses": poses, "initial_guess": tuple(tuple(map(float, g)) for g in guess)}


def _in_disc(rng, n, radius):
    """``n`` points uniform in a disc of ``radius`` about the origin."""
    r = radius * np.sqrt(rng.random(n))
    a = rng.uniform(-math.pi, math.pi, n)
    return np.column_stack([r * np.cos(a), r * np.sin(a)])


def random_scenarios(
    n_runs: int, base: Scenario | None = None, seed: int = SEED, distribution: InitialConditions | None = None
) -> list[Scenario]:
    """``n_runs`` copies of ``base`` (default: the paper's) with random initial conditions.

    Run ``k`` also records ``seed + k`` as its own seed, for runs that add sensor noise.
    """
    if not isinstance(n_runs, int) or n_runs < 1:
        raise ValueError(f"n_runs must be a positive integer, got {n_runs!r}")
    base = Scenario() if base is None else base
    dist = InitialConditions() if distribution is None else distribution
    rng = np.random.default_rng(seed)
    return [base.replace(seed=seed + k, **dist.sample(base, rng)) for k in range(n_runs)]


@dataclass(frozen=True)
class MonteCarloResult:
    """Steady-state errors of a Monte Carlo sweep.

    Attributes
    ----------
    runs : DataFrame
        One row per run and mode: ``run``, ``mode``, ``error`` (formation error of the worse
        robot [m]), ``estimate_error`` (its detection error [m]), ``first_detection`` [s].
    n_runs, seed : int
    distribution : InitialConditions
    """

    runs: pd.DataFrame
    n_runs: int
    seed: int
    distribution: InitialConditions = field(default_factory=InitialConditions)


def monte_carlo(
    n_runs: int = 200,
    modes=MODES,
    base: Scenario | None = None,
    seed: int = SEED,
    distribution: InitialConditions | None = None,
    executor: Executor | None = None,
    progress: bool = False,
    store=None,
) -> MonteCarloResult:
    """Simulate ``n_runs`` random initial conditions in every mode.

    Parameters
    ----------
    n_runs : int
        Runs per mode (the same initial conditions in each mode).
    modes : sequence of str
        Detection modes, from ``"exact"``, ``"separate"``, ``"cooperative"``.
    base : Scenario, optional
        Everything but the mode and the initial conditions; default the paper's scenario.
    seed : int
        Seed of the draws.
    distribution : InitialConditions, optional
    executor : concurrent.futures.Executor, optional
        Where the runs go, see :func:`~formation_lib.studies.batch.run_summaries`
        (default: local processes).
    progress : bool
        Show a progress bar.
    store : path, optional
        A folder to keep each finished batch in (:func:`formation_lib.studies.sweep.sweep`): an
        interrupted sweep, run again, computes only the missing batches. None: nothing kept.
    """
    modes = tuple(check.choice("modes", m, MODES) for m in modes)
    dist = InitialConditions() if distribution is None else distribution
    drawn = random_scenarios(n_runs, base, seed, dist)
    todo = [sc.replace(mode=m) for m in modes for sc in drawn]
    summaries = run_summaries(todo, executor, progress, desc="Monte Carlo", store=store)
    rows = [
        {
            "run": k % n_runs,
            "mode": sc.mode,
            "error": s.worst_error,
            "estimate_error": s.worst_estimate_error,
            "first_detection": s.first_detection,
        }
        for k, (sc, s) in enumerate(zip(todo, summaries))
    ]
    return MonteCarloResult(runs=pd.DataFrame(rows), n_runs=n_runs, seed=seed, distribution=dist)


def summary_table(result: MonteCarloResult) -> pd.DataFrame:
    """Per mode: runs and the quantiles of the steady-state error [mm], and runs under 1 cm."""
    g = result.runs.groupby("mode", sort=False)["error"]
    mm = 1000.0
    table = pd.DataFrame(
        {
            "runs": g.size(),
            "median [mm]": g.median() * mm,
            "mean [mm]": g.mean() * mm,
            "10 % [mm]": g.quantile(0.1) * mm,
            "90 % [mm]": g.quantile(0.9) * mm,
            "max [mm]": g.max() * mm,
            "under 1 cm [%]": g.apply(lambda e: 100.0 * float((e < 0.01).mean())),
        }
    )
    table.index.name = "mode"
    return table


def cooperative_beats_separate(result: MonteCarloResult) -> float:
    """Fraction of the runs whose cooperative error is below the separate one (same draw)."""
    wide = result.runs.pivot(index="run", columns="mode", values="error")
    for m in ("separate", "cooperative"):
        if m not in wide:
            raise ValueError(f"result must include the {m!r} mode")
    return float((wide["cooperative"] < wide["separate"]).mean())


def plot_error_distribution(result: MonteCarloResult, ax=None):
    """Box plot of the steady-state error per mode (log scale), with every run as a dot."""
    import matplotlib.pyplot as plt

    from ..view.plotting import MODE_TITLES

    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    else:
        fig = ax.figure
    modes = [m for m in MODES if m in set(result.runs["mode"])]
    data = [result.runs.loc[result.runs["mode"] == m, "error"].to_numpy() * 1000.0 for m in modes]
    ax.boxplot(data, whis=(5, 95), showfliers=False, widths=0.5, medianprops={"color": "tab:red"})
    jitter = np.random.default_rng(0)  # only spreads the dots sideways, for legibility
    for i, d in enumerate(data, start=1):
        ax.plot(i + jitter.uniform(-0.18, 0.18, len(d)), d, ".", ms=2.5, color="0.3", alpha=0.5)
    ax.set_xticks(range(1, len(modes) + 1), [MODE_TITLES[m].replace("detection ", "") for m in modes])
    ax.set_yscale("log")
    ax.set_ylabel("steady-state error, worse robot [mm]")
    frac = cooperative_beats_separate(result) if {"separate", "cooperative"} <= set(modes) else None
    title = f"{result.n_runs} random initial conditions per mode"
    if frac is not None:
        title += f"; cooperative beats separate in {100 * frac:.0f} %"
    ax.set_title(title, fontsize=10)
    ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    return fig
