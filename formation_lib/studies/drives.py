"""Drive rules against claim C1: what the followers' wheels do when the law asks too much.

With the exact leader position (claim C1, :mod:`formation_lib.claims`) every robot should end
within 5 mm of its node. On two wheels with a top speed the commands of eqs. (16)-(17) are
not always deliverable, and the drive's rule (:data:`formation_lib.drives.DRIVES`) decides what
gives way. The study runs each rule over a grid of the control law's gains, sigma of eq. (16)
and K_p of eq. (17), from random starts (the Monte Carlo study's distribution,
:class:`formation_lib.studies.montecarlo.InitialConditions`, with a seed of its own), and
counts per cell:

* **C1**: the starts whose robots all end within ``claims.C1_BOUND`` of their nodes (the
  steady-state error over the last 10 % of the run), with its 95 % Wilson interval
  (:func:`formation_lib.intervals.wilson`);
* **overlaps**: the starts in which a robot's body ever overlaps the leader's or another
  robot's (the log's ``collision`` bits ``WITH_LEADER`` and ``WITH_ROBOT``).

Issue 20's done-when is :func:`done_when`: C1 in at least :data:`DONE_WHEN` of the starts of
every cell, with no overlap. And at the paper's gains, in the cooperative mode, the starts
within the C3 bound
(``claims.C3_BOUND``, every robot): the drive rule must not cost the detection its claim.

The runs can be kept in a cache folder (:func:`drive_study`'s ``cache``), one resumable
sweep (:func:`formation_lib.studies.sweep.sweep`) per code version and grid: a rerun with the
same code reads them back.
"""

from __future__ import annotations

import shutil
from concurrent.futures import Executor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .. import _validate as check
from ..batch import simulate_many
from ..bodies import WITH_LEADER, WITH_ROBOT
from ..claims import C1_BOUND, C3_BOUND, STEADY_FRACTION
from ..drives import DRIVES
from ..intervals import wilson
from ..parameters import ControllerParams, Scenario
from ..simulation import SimResult
from .montecarlo import random_scenarios
from .sweep import code_hash, scenarios_hash, sweep

#: seed of the starts (any fixed value; not the other studies' 2012, 64 or 0)
SEED = 20
#: random starts per cell (the issue asks >= 200)
STARTS = 200
#: [m] sigma of eq. (16): the reviewer's grid, the paper's 0.05 m inside it
SIGMAS = (0.02, 0.035, 0.05, 0.1)
#: [1/s] K_p of eq. (17): the reviewer's grid, the paper's 5 1/s inside it
GAINS = (1.0, 2.0, 5.0, 10.0)
#: the drive rules compared, the default first
COMPARED = tuple(DRIVES)
#: the paper's gains, where the cooperative mode's C3 is checked
PAPER_POINT = (ControllerParams().sigma, ControllerParams().k_p)
#: the share of starts in which C1 must hold in every cell, with no overlap of bodies (issue 20)
DONE_WHEN = 0.995


@dataclass(frozen=True)
class DriveRun:
    """One run reduced: the worse robot's steady-state error [m] and whether bodies overlapped."""

    error: float
    robot_overlap: bool
    leader_overlap: bool


def reduce_run(result: SimResult) -> DriveRun:
    """The :class:`DriveRun` of a run (computed where it ran)."""
    hits = result.collision
    return DriveRun(
        error=float(result.steady_state_error(STEADY_FRACTION).max()),
        robot_overlap=bool(((hits & WITH_ROBOT) > 0).any()),
        leader_overlap=bool(((hits & WITH_LEADER) > 0).any()),
    )


@dataclass(frozen=True)
class DriveStudy:
    """The runs of :func:`drive_study`: one row per run, ``drive``, ``claim`` (C1 or C3),
    ``mode``, ``sigma``, ``k_p``, ``start`` and the :class:`DriveRun` fields."""

    runs: pd.DataFrame
    starts: int
    seed: int


def _grid(starts, drives, sigmas, gains, base, seed) -> tuple[list[Scenario], list[dict]]:
    """Every run of the study: the exact mode over the grid, the cooperative mode at the paper's gains."""
    drawn = random_scenarios(starts, base.replace(mode="exact"), seed)
    # each cell: the claim it checks, the mode that claim is about, the gains
    cells = [("C1", "exact", s, k) for s in sigmas for k in gains] + [("C3", "cooperative", *PAPER_POINT)]
    todo, keys = [], []
    for drive in drives:
        for claim, mode, sigma, k_p in cells:
            gains_ = ControllerParams(sigma=sigma, k_p=k_p)
            for j, sc in enumerate(drawn):
                robot = replace(sc.robot, drive=drive)
                todo.append(sc.replace(mode=mode, robot=robot, controller=gains_))
                keys.append(
                    {"drive": drive, "claim": claim, "mode": mode, "sigma": sigma, "k_p": k_p, "start": j}
                )
    return todo, keys


def _cached(todo: list[Scenario], cache, executor, progress) -> list[dict]:
    """The runs' reductions from the sweep in ``cache`` named after this code and grid (made if
    missing; the folder's other sweeps, of other code versions or grids, removed)."""
    folder = Path(cache)
    name = f"{code_hash(reduce_run)[:16]}-{scenarios_hash(todo)[:16]}"
    if folder.is_dir():
        for old in folder.iterdir():
            if old.is_dir() and old.name != name:
                shutil.rmtree(old)
    done = sweep(todo, folder / name, executor, reduce=reduce_run, progress=progress, desc="drives")
    return done.table.drop(columns="run").to_dict("records")


def drive_study(
    starts: int = STARTS,
    drives=COMPARED,
    grid=(SIGMAS, GAINS),
    base: Scenario | None = None,
    seed: int = SEED,
    executor: Executor | None = None,
    progress: bool = False,
    cache=None,
) -> DriveStudy:
    """Run every drive over the grid of gains (exact mode) and at the paper's gains (cooperative).

    Parameters
    ----------
    starts : int
        Random starts per cell, the same in every cell and drive (paired).
    drives : sequence of str
        Rows of :data:`formation_lib.drives.DRIVES`.
    grid : (sequence of float, sequence of float)
        The sigmas [m] of eq. (16) and the gains K_p [1/s] of eq. (17), each > 0; every pair is a cell.
    base : Scenario, optional
        Everything else; default the paper's scenario.
    seed : int
        Seed of the starts.
    executor : concurrent.futures.Executor, optional
        Where the runs go (default: local threads).
    progress : bool
        Show a progress bar.
    cache : path, optional
        A folder to keep the runs in (see the module notes); None: nothing kept.
    """
    starts = check.integer("starts", starts, minimum=1)
    drives = tuple(check.choice("drive", d, tuple(DRIVES)) for d in drives)
    if not (isinstance(grid, tuple | list) and len(grid) == 2):
        raise ValueError(f"grid must be (sigmas, gains), got {grid!r}")
    sigmas = tuple(check.positive("sigma", s) for s in grid[0])
    gains = tuple(check.positive("k_p", k) for k in grid[1])
    if not (drives and sigmas and gains):
        raise ValueError("drives, sigmas and gains must each hold at least one value")
    base = check.instance("base", Scenario() if base is None else base, Scenario)
    todo, keys = _grid(starts, drives, sigmas, gains, base, seed)
    if cache is None:
        rows = [vars(r) for r in simulate_many(todo, executor=executor, warn=False, reduce=reduce_run)]
    else:
        rows = _cached(todo, cache, executor, progress)
    runs = pd.DataFrame([k | r for k, r in zip(keys, rows)])
    return DriveStudy(runs=runs, starts=starts, seed=seed)


def _rate(ok: np.ndarray) -> str:
    """``"97.5 (94.3-98.9)"``: the percentage of ``ok`` and its 95 % Wilson interval."""
    lo, hi = wilson(int(ok.sum()), len(ok))
    return f"{100.0 * ok.mean():.1f} ({100.0 * lo:.1f}–{100.0 * hi:.1f})"


def drive_table(study: DriveStudy) -> pd.DataFrame:
    """Per cell of the grid (sigma, K_p), per drive: C1 [%] with its 95 % interval and the
    starts with an overlap of bodies (exact mode)."""
    exact = study.runs[study.runs["claim"] == "C1"]
    out = {}
    for (drive, sigma, k_p), g in exact.groupby(["drive", "sigma", "k_p"], sort=False):
        row = out.setdefault((sigma, k_p), {})
        row[f"{drive}: C1 [%] (95 % CI)"] = _rate(g["error"].to_numpy() < C1_BOUND)
        row[f"{drive}: overlaps"] = int((g["robot_overlap"] | g["leader_overlap"]).sum())
    table = pd.DataFrame.from_dict(out, orient="index")
    table.index = pd.MultiIndex.from_tuples(table.index, names=["sigma [m]", "K_p [1/s]"])
    return table.sort_index()


def done_when(study: DriveStudy, drive: str = COMPARED[0]) -> pd.DataFrame:
    """Per cell (sigma, K_p) of the exact mode, for ``drive``: the share of starts in which C1
    holds, the starts with an overlap of bodies, and ``met``: C1 in at least :data:`DONE_WHEN`
    of the starts and no overlap."""
    runs = study.runs
    exact = runs[(runs["claim"] == "C1") & (runs["drive"] == drive)]
    if exact.empty:
        raise ValueError(f"drive must be one of the study's drives, got {drive!r}")
    rows = {}
    for (sigma, k_p), g in exact.groupby(["sigma", "k_p"]):
        held = float((g["error"].to_numpy() < C1_BOUND).mean())
        overlaps = int((g["robot_overlap"] | g["leader_overlap"]).sum())
        rows[(sigma, k_p)] = {"C1": held, "overlaps": overlaps, "met": held >= DONE_WHEN and overlaps == 0}
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index = pd.MultiIndex.from_tuples(table.index, names=["sigma [m]", "K_p [1/s]"])
    return table


def paper_point_table(study: DriveStudy) -> pd.DataFrame:
    """Per drive, cooperative mode at the paper's gains: the starts within the C3 bound [%] (95 %
    interval), the median and largest error of the worse robot [mm], the starts with an overlap."""
    coop = study.runs[study.runs["claim"] == "C3"]
    rows = {}
    for drive, g in coop.groupby("drive", sort=False):
        e = g["error"].to_numpy()
        rows[drive] = {
            "within the C3 bound [%] (95 % CI)": _rate(e < C3_BOUND),
            "median [mm]": float(np.median(e)) * 1000.0,
            "max [mm]": float(e.max()) * 1000.0,
            "overlaps": int((g["robot_overlap"] | g["leader_overlap"]).sum()),
        }
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "drive"
    return table
