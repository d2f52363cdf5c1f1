"""Obstacles in the formation's way: detection, segmentation and avoidance, measured.

The paper's future work puts the formation in a cluttered world: the followers' infrared
beams hit obstacles as well as the leader, each robot (pooled, in the cooperative mode)
segments its range points into the leader and obstacle objects
(:mod:`formation_lib.segmentation`), and a hierarchical action selection switches between the
paper's attraction controller and elliptic limit-cycle avoidance
(:mod:`formation_lib.avoidance`, the paper's ref. [25]). Three studies of it:

* **Cluttered worlds** (:func:`obstacle_study`): the paper's cooperative scenario in
  ``n_worlds`` seeded random worlds (:func:`cluttered_worlds`), each run with the elliptic and
  the circular cycle (ref. [24]) and with one or many ellipses per object, and once in the
  empty world with the same seed as the reference. The claim of ref. [25] evaluated
  (:func:`headline`): *the elliptic cycle loses less path than the circular one, at equal
  safety*.
* **One big ellipse or many** (:func:`many_ellipses_study`): an elongated bar and an L made of
  two touching rectangles beside a follower's node row, one ellipse per object against several;
  scored by the free space lost (:func:`free_space`) and by collisions.
* **Hard worlds** (:func:`hard_world_study`): 20 obstacles of half-size up to 15 cm, 0.2 m
  from the leader's path, both cycles: is the cycles' margin a clearance that holds
  (:func:`hard_world_table`), and ref. [25]'s comparison there (:func:`hard_world_comparison`).
* **The corridor** (:func:`corridor_runs`): the paper's formation through
  :func:`formation_lib.scenarios.corridor`, drawn like Figs. 11-12 (:func:`plot_corridor`,
  :func:`plot_corridor_errors`).

Every number a run contributes is computed where the run is (:func:`obstacle_summary`, the
``reduce`` of :func:`formation_lib.simulate_many`), so the sweep parallelises like the other
studies (:mod:`formation_lib.studies.batch`) on any ``concurrent.futures.Executor``.

Definitions (per run and robot):

* **collision-free**: the robot's body never overlaps an obstacle (``collision`` bit 4); a
  world counts as collision-free when every robot is;
* **min clearance**: the least gap between its body and the nearest obstacle over the run,
  ground truth (negative: overlap);
* **formation error**: the mean distance error d_S over the last ``LAST_FRACTION`` (30 %) of
  the run, and over the whole run;
* **path length**: the length of its path [m]; **extra path**: minus the same robot's path in
  the free run of the same seed (same initial guess);
* **time to cross** (``cross_time``): the time after which the robot stays within
  ``NEAR_NODE`` (5 cm) of its true node for good, the first sample from which d_S <= 5 cm at
  every later sample; NaN if it is farther than that at the end. A world's time to cross is its
  robots' latest (NaN if any robot never gets there). In the free run it is the approach
  (1.6 s for the paper's run); an obstacle met after it shows as a later time;
* **time in avoidance**: the time it spent under the avoidance controller [s];
* **mislabelled**: range points its segmentation put in the wrong class (leader or obstacle),
  summed over the run, scored against the beams' ground truth;
* **segmentation score** (per world): the objects the group detected against the distinct
  obstacles its beams struck, and against those obstacles' gap groups (joined where two lie
  closer than the segmentation's join distance, :func:`join_distance`: the objects its rule
  asks for, :func:`gap_groups`); and for every struck obstacle the centre error, the distance from its
  true centre (:func:`obstacle_centre`) to the nearest centre of a detected ellipse.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from .. import _validate as check
from .. import scenarios
from ..avoidance import cycle_axes
from ..batch import simulate_many
from ..intervals import wilson
from ..parameters import CYCLES, OBJECT_ELLIPSES, AvoidanceParams, LeaderParams, LeaderProfile, Scenario
from ..segmentation import object_ellipses
from ..simulation import SimResult, simulate
from ..world import Circle, Polygon, Rectangle, World, obstacle_order
from ..world import gap as world_gap

# ---- the cluttered worlds ------------------------------------------------------------------

#: The study's worlds are :func:`formation_lib.scenarios.cluttered_worlds`, of the
#: distribution set there: world i is ``random_world(SEED + i, ...)`` and its runs have
#: scenario seed ``SEED + i`` (the robots' initial guesses).
SEED = scenarios.CLUTTER_SEED
#: Worlds of the full study.
N_WORLDS = 1000
#: Obstacles per world, their half-size range [m], the region [m] that holds them, their least
#: distance [m] from the leader's path and the followers' starts, and the path's sampling
#: [samples]: those of :mod:`formation_lib.scenarios`, whose comments give the reasons.
COUNT = scenarios.CLUTTER_COUNT
SIZE = scenarios.CLUTTER_SIZE
REGION = scenarios.CLUTTER_REGION
KEEP_CLEAR = scenarios.KEEP_CLEAR
PATH_STEP = scenarios.PATH_STEP
#: The cluttered worlds and the points they keep free (:mod:`formation_lib.scenarios`).
cluttered_worlds = scenarios.cluttered_worlds
keep_clear_points = scenarios.keep_clear_points
#: The variants compared: (cycle, ellipses per object).
VARIANTS = tuple((c, e) for c in CYCLES for e in OBJECT_ELLIPSES)
#: The reference: the same seed in the empty world.
FREE = "free"
#: [m] the time to cross is the time after which every robot stays this close to its node.
NEAR_NODE = 0.05
#: [-] formation error over the last 30 % of the run.
LAST_FRACTION = 0.3
#: [-] the headline's "equal safety": collision-free rates within 2 percentage points.
SAFETY_TOLERANCE = 0.02


def variant_name(cycle: str, ellipses: str) -> str:
    """``"elliptic/one"`` and the like."""
    return f"{cycle}/{ellipses}"


def obstacle_centre(shape) -> tuple[float, float]:
    """The true centre [m] of an obstacle: a circle's or rectangle's centre, a polygon's centroid."""
    if isinstance(shape, Circle | Rectangle):
        return shape.x, shape.y
    if not isinstance(shape, Polygon):
        raise ValueError(f"shape must be a Circle, Rectangle or Polygon, got {type(shape).__name__}")
    v = shape.polygon()
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    return float(((x + xn) * cross).sum() / (6.0 * area)), float(((y + yn) * cross).sum() / (6.0 * area))


# ---- what each run contributes ---------------------------------------------------------------


@dataclass(frozen=True)
class ObstacleRun:
    """What one run contributes to the obstacle studies (:func:`obstacle_summary`).

    Per robot (tuples of N): ``path`` [m], ``collision_free`` (no obstacle overlap),
    ``apart`` (no overlap with the leader or another robot either), ``min_clearance`` [m]
    (inf without obstacles), ``error_last`` and ``error_run`` (mean d_S over the last 30 % and
    over the run) [m], ``cross_time`` [s] (NaN: never within 5 cm for good),
    ``avoid_time`` [s], ``entries`` (times it switched to avoidance) and ``mislabelled``
    (points). For the world: ``objects`` (objects detected), ``struck`` (the world indices of
    the obstacles the beams hit), ``groups`` (those obstacles joined where closer than the
    segmentation's gap: the objects its design asks for) and ``centre_error`` [m] (of each
    struck obstacle).
    """

    path: tuple
    collision_free: tuple
    apart: tuple
    min_clearance: tuple
    error_last: tuple
    error_run: tuple
    cross_time: tuple
    avoid_time: tuple
    entries: tuple
    mislabelled: tuple
    objects: int = 0
    struck: tuple = ()
    groups: int = 0
    centre_error: tuple = ()


def path_lengths(result: SimResult) -> np.ndarray:
    """Length [m] of each robot's path, (N,)."""
    step = np.diff(result.pose[:, :, :2], axis=0)
    return np.hypot(step[..., 0], step[..., 1]).sum(axis=0)


def cross_times(result: SimResult, near: float = NEAR_NODE) -> np.ndarray:
    """Each robot's time to cross [s], (N,): the first sample from which d_S <= ``near`` for
    good; NaN if d_S > ``near`` at the end."""
    near = check.positive("near", near)
    out = np.full(result.scenario.n_robots, np.nan)
    for i in range(len(out)):
        far = np.flatnonzero(result.d_S[:, i] > near)
        if not len(far):
            out[i] = result.t[0]
        elif far[-1] < len(result.t) - 1:
            out[i] = result.t[far[-1] + 1]
    return out


def gap_groups(shapes, gap: float) -> int:
    """How many groups ``shapes`` form when two closer than ``gap`` [m] (:func:`formation_lib.world.gap`)
    are joined: the objects the segmentation's distance-gap rule makes of them, seen whole."""
    gap = check.positive("gap", gap)
    parent = list(range(len(shapes)))

    def root(a):
        while parent[a] != a:
            a = parent[a]
        return a

    for a in range(len(shapes)):
        for b in range(a + 1, len(shapes)):
            if world_gap(shapes[a], shapes[b]) < gap:
                parent[root(a)] = root(b)
    return len({root(a) for a in range(len(shapes))})


def join_distance(scenario: Scenario) -> float:
    """[m] two objects closer than this are one (:mod:`formation_lib.segmentation`, step 3): the
    gap, or a robot's passage with its margin on both sides, ``2 (R_R + margin)``, if larger."""
    av = scenario.avoidance
    return max(av.gap, 2.0 * (scenario.robot.radius + av.margin))


def segmentation_score(result: SimResult) -> tuple[int, np.ndarray, int, np.ndarray]:
    """``(objects, struck, groups, centre_error)``: the objects the robots detected (summed over
    store groups), the world indices of the obstacles their beams hit, the groups those form
    under the segmentation's gap (:func:`gap_groups`), and for each struck obstacle the distance
    [m] from its true centre to the nearest centre of a detected ellipse (NaN if none)."""
    det = result.detected
    world = result.scenario.world
    if det is None:
        return 0, np.zeros(0, dtype=np.int64), 0, np.zeros(0)
    objects = int(sum(len(np.unique(ids)) for ids in det.objects))
    order = obstacle_order(world)
    struck = np.sort(order[np.flatnonzero(det.struck > 0)])
    centres = np.vstack([rows[:, :2] for rows in det.ellipses]) if det.ellipses else np.zeros((0, 2))
    errors = np.full(len(struck), np.nan)
    for j, q in enumerate(struck):
        if len(centres):
            cx, cy = obstacle_centre(world.obstacles[q])
            errors[j] = float(np.hypot(centres[:, 0] - cx, centres[:, 1] - cy).min())
    groups = gap_groups([world.obstacles[q] for q in struck], join_distance(result.scenario))
    return objects, struck, groups, errors


def obstacle_summary(result: SimResult) -> ObstacleRun:
    """Reduce a run to its :class:`ObstacleRun` (a module-level function: it pickles)."""
    n = len(result.t)
    last = slice(min(int(np.floor(n * (1.0 - LAST_FRACTION))), n - 1), None)
    dt = result.scenario.dt
    avoiding = result.controller == 1
    entries = (np.diff(avoiding.astype(np.int8), axis=0) == 1).sum(axis=0) + avoiding[0]
    objects, struck, groups, centre = segmentation_score(result)

    def row(values, kind=float):
        return tuple(kind(v) for v in values)

    return ObstacleRun(
        path=row(path_lengths(result)),
        collision_free=row(~((result.collision & 4) > 0).any(axis=0), bool),
        apart=row(~((result.collision & 3) > 0).any(axis=0), bool),
        min_clearance=row(result.clearance.min(axis=0)),
        error_last=row(result.d_S[last].mean(axis=0)),
        error_run=row(result.d_S.mean(axis=0)),
        cross_time=row(cross_times(result)),
        avoid_time=row(avoiding.sum(axis=0) * dt),
        entries=row(entries, int),
        mislabelled=row(result.mislabelled.sum(axis=0), int),
        objects=objects,
        struck=row(struck, int),
        groups=groups,
        centre_error=row(centre),
    )


def _summaries(todo, executor, progress, desc, reduce=None):
    """``todo``'s runs reduced by ``reduce`` (default :func:`obstacle_summary`), in order, with a
    progress bar, as :func:`formation_lib.studies.batch.run_summaries` runs the other studies."""
    from tqdm.auto import tqdm

    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    with tqdm(total=len(todo), desc=desc, disable=not progress, leave=False) as bar:
        return simulate_many(
            todo,
            executor=executor,
            progress=lambda done, total: bar.update(done - bar.n),
            warn=False,
            reduce=obstacle_summary if reduce is None else reduce,
        )


# ---- the study in cluttered worlds -------------------------------------------------------------


@dataclass(frozen=True)
class ObstacleStudy:
    """The runs of :func:`obstacle_study`.

    Attributes
    ----------
    runs : DataFrame
        One row per world, variant (``"free"`` the reference) and robot: ``world``, ``seed``,
        ``variant``, ``cycle``, ``ellipses``, ``robot`` (from 1), the quantities of
        :class:`ObstacleRun` per robot and ``extra_path`` [m], ``delay`` [s] (time to cross
        minus the free run's), both against the same world's free run.
    worlds : DataFrame
        One row per world and variant: ``collision_free`` (every robot), ``apart``,
        ``cross_time`` [s] (the robots' latest, NaN if any never), ``objects``, ``struck``
        (distinct obstacles hit), ``groups`` (those joined where closer than the gap),
        ``centre_error`` (median over the struck obstacles) [m].
    centres : DataFrame
        One row per world, variant and struck obstacle: ``obstacle`` (world index), ``kind``,
        ``centre_error`` [m].
    n_worlds, seed, count : int
        Worlds, the first world's seed, obstacles per world.
    seconds : float
        Wall time of the runs [s] (a measurement of the machine; in no table or figure).
    """

    runs: pd.DataFrame
    worlds: pd.DataFrame
    centres: pd.DataFrame
    n_worlds: int
    seed: int
    count: int = COUNT
    seconds: float = field(default=float("nan"), compare=False)

    @property
    def variants(self) -> list[str]:
        """The variants run, in the order of ``VARIANTS``."""
        present = set(self.runs["variant"])
        return [variant_name(*v) for v in VARIANTS if variant_name(*v) in present]


def _variants(variants) -> tuple:
    out = []
    for v in variants:
        if not isinstance(v, tuple | list) or len(v) != 2:
            raise ValueError(f"variants must be (cycle, ellipses) pairs, got {v!r}")
        out.append((check.choice("cycle", v[0], CYCLES), check.choice("ellipses", v[1], OBJECT_ELLIPSES)))
    if not out:
        raise ValueError("variants must name at least one (cycle, ellipses) pair")
    return tuple(out)


def obstacle_study(
    n_worlds: int = N_WORLDS,
    seed: int = SEED,
    variants=VARIANTS,
    base: Scenario | None = None,
    count: int = COUNT,
    size=SIZE,
    executor: Executor | None = None,
    progress: bool = False,
) -> ObstacleStudy:
    """The paper's cooperative scenario in ``n_worlds`` cluttered worlds, every variant.

    Parameters
    ----------
    n_worlds : int
        Worlds (:func:`cluttered_worlds`); world ``i`` runs with scenario seed ``seed + i``.
    seed : int
        Seed of the first world.
    variants : sequence of (cycle, ellipses)
        From ``CYCLES`` x ``OBJECT_ELLIPSES``; each world also runs once without obstacles.
    base : Scenario, optional
        Everything else (its ``avoidance`` gives the other avoidance parameters); default the
        paper's cooperative scenario.
    count, size
        Obstacles per world and their half-size range [m].
    executor, progress
        Where the runs go and whether to show a progress bar, as in
        :func:`~formation_lib.studies.batch.run_summaries`.
    """
    n_worlds = check.integer("n_worlds", n_worlds, minimum=1)
    seed = check.integer("seed", seed, minimum=0, maximum=2**62)
    variants = _variants(variants)
    base = scenarios.paper("cooperative") if base is None else check.instance("base", base, Scenario)
    worlds = cluttered_worlds(n_worlds, seed, count, size, base=base)
    todo, keys = [], []
    for i, world in enumerate(worlds):
        sc = base.replace(seed=seed + i, world=World())
        todo.append(sc)
        keys.append((i, FREE, "", ""))
        for cycle, ellipses in variants:
            av = replace(base.avoidance, cycle=cycle, ellipses=ellipses)
            todo.append(sc.replace(world=world, avoidance=av))
            keys.append((i, variant_name(cycle, ellipses), cycle, ellipses))
    start = time.perf_counter()
    summaries = _summaries(todo, executor, progress, "obstacle worlds")
    seconds = time.perf_counter() - start
    return _tabulate(worlds, todo, keys, summaries, n_worlds, seed, count, seconds)


_PER_ROBOT = (
    "path",
    "collision_free",
    "apart",
    "min_clearance",
    "error_last",
    "error_run",
    "cross_time",
    "avoid_time",
    "entries",
    "mislabelled",
)


def _tabulate(worlds, todo, keys, summaries, n_worlds, seed, count, seconds) -> ObstacleStudy:
    rows, per_world, centres = [], [], []
    for (i, variant, cycle, ellipses), sc, s in zip(keys, todo, summaries):
        key = {"world": i, "seed": sc.seed, "variant": variant, "cycle": cycle, "ellipses": ellipses}
        for r in range(sc.n_robots):
            rows.append(key | {"robot": r + 1} | {name: getattr(s, name)[r] for name in _PER_ROBOT})
        cross = np.asarray(s.cross_time)
        per_world.append(
            key
            | {
                "collision_free": all(s.collision_free),
                "apart": all(s.apart),
                "cross_time": float(cross.max()) if np.isfinite(cross).all() else math.nan,
                "objects": s.objects,
                "struck": len(s.struck),
                "groups": s.groups,
                "centre_error": float(np.median(s.centre_error)) if len(s.centre_error) else math.nan,
            }
        )
        for q, e in zip(s.struck, s.centre_error):
            kind = worlds[i].obstacles[q].kind
            centres.append(key | {"obstacle": q, "kind": kind, "centre_error": e})
    runs = pd.DataFrame(rows)
    free = runs[runs["variant"] == FREE].set_index(["world", "robot"])
    ref = free.reindex(pd.MultiIndex.from_frame(runs[["world", "robot"]]))
    runs["extra_path"] = runs["path"].to_numpy() - ref["path"].to_numpy()
    runs["delay"] = runs["cross_time"].to_numpy() - ref["cross_time"].to_numpy()
    return ObstacleStudy(
        runs=runs,
        worlds=pd.DataFrame(per_world),
        centres=pd.DataFrame(centres, columns=[*key, "obstacle", "kind", "centre_error"]),
        n_worlds=n_worlds,
        seed=seed,
        count=count,
        seconds=seconds,
    )


def _quantiles(values, scale=1.0):
    """Median, 25 % and 75 % of ``values`` times ``scale``; NaN (never) counts as +inf.

    Each is the order statistic at or below the quantile (numpy's ``method="lower"``), so a
    robot that never settles counts as the slowest without making a quantile infinite unless
    that many robots never settle.
    """
    v = np.where(np.isnan(values), np.inf, np.asarray(values, dtype=float))
    if not len(v):
        return math.nan, math.nan, math.nan
    return tuple(float(np.quantile(v, q, method="lower")) * scale for q in (0.5, 0.25, 0.75))


def obstacle_table(study: ObstacleStudy) -> pd.DataFrame:
    """Per variant (and the free reference): safety, path, time, formation error, segmentation.

    Columns: ``worlds``; ``collision-free [%]`` with its 95 % Wilson interval (``CI low``,
    ``CI high``) and ``apart [%]`` (no robot overlapping the leader or another robot either);
    per robot the median and interquartile range of ``extra path [mm]``; ``avoided [%]`` (robots
    that avoided at all) and the median extra path of those; the median and IQR of the time to
    cross [s] (a robot that never settles counts as the slowest; ``never [%]``) and of the
    formation error over the last 30 % [mm], its run mean [mm], the least clearance (median and
    5 %) [mm], the mean time in avoidance [s], the mislabelled points (all runs), the median
    objects detected and distinct obstacles struck, the worlds whose object count is the
    gap groups' of the struck obstacles [%], and the median centre error [mm].
    """
    mm = 1000.0
    out = []
    for variant in [FREE, *study.variants]:
        r = study.runs[study.runs["variant"] == variant]
        w = study.worlds[study.worlds["variant"] == variant]
        n, ok = len(w), int(w["collision_free"].sum())
        lo, hi = wilson(ok, n)
        extra, e25, e75 = _quantiles(r["extra_path"], mm)
        avoided = r[r["avoid_time"] > 0]
        cross, c25, c75 = _quantiles(r["cross_time"])
        err, r25, r75 = _quantiles(r["error_last"], mm)
        clear = r["min_clearance"].to_numpy()
        row = {
            "variant": variant,
            "worlds": n,
            "collision-free [%]": 100.0 * ok / n,
            "CI low [%]": 100.0 * lo,
            "CI high [%]": 100.0 * hi,
            "apart [%]": 100.0 * float(w["apart"].mean()),
            "extra path median [mm]": extra,
            "extra path 25 % [mm]": e25,
            "extra path 75 % [mm]": e75,
            "avoided [%]": 100.0 * len(avoided) / len(r),
            "extra path if avoided [mm]": _quantiles(avoided["extra_path"], mm)[0],
            "time to cross median [s]": cross,
            "time to cross 25 % [s]": c25,
            "time to cross 75 % [s]": c75,
            "never [%]": 100.0 * float(r["cross_time"].isna().mean()),
            "error last 30 % median [mm]": err,
            "error last 30 % 25 % [mm]": r25,
            "error last 30 % 75 % [mm]": r75,
            "error run median [mm]": _quantiles(r["error_run"], mm)[0],
            "min clearance median [mm]": float(np.quantile(clear, 0.5)) * mm
            if np.isfinite(clear).all()
            else math.inf,
            "min clearance 5 % [mm]": float(np.quantile(clear, 0.05)) * mm
            if np.isfinite(clear).all()
            else math.inf,
            "avoidance mean [s]": float(r["avoid_time"].mean()),
            "mislabelled": int(r["mislabelled"].sum()),
            "objects median": float(w["objects"].median()),
            "struck median": float(w["struck"].median()),
            "objects = groups [%]": 100.0 * float((w["objects"] == w["groups"]).mean())
            if variant != FREE
            else math.nan,
            "centre error median [mm]": float(
                study.centres.loc[study.centres["variant"] == variant, "centre_error"].median() * mm
            )
            if variant != FREE
            else math.nan,
        }
        out.append(row)
    return pd.DataFrame(out).set_index("variant")


def headline(study: ObstacleStudy, tolerance: float = SAFETY_TOLERANCE) -> pd.DataFrame:
    """Ref. [25]'s claim, *the elliptic cycle loses less path than the circular one at equal
    safety*, evaluated for each way of enclosing objects (``one``, ``many``) run with both cycles.

    Per row: the median extra path per robot [mm] of each cycle, over every robot and over the
    robots that avoided with both cycles; the fraction of those robots whose elliptic extra
    path is below the circular one (paired, same world and robot); each cycle's collision-free
    rate [%]; the worlds only one of the two gets through without an overlap; and whether the
    claim holds: the elliptic median below the circular one and its collision-free rate at least
    the circular's minus ``tolerance``.
    """
    tolerance = check.in_range("tolerance", tolerance, 0.0, 1.0)
    rows = []
    for ellipses in OBJECT_ELLIPSES:
        names = {c: variant_name(c, ellipses) for c in CYCLES}
        if not set(names.values()) <= set(study.variants):
            continue
        r = {
            c: study.runs[study.runs["variant"] == v].set_index(["world", "robot"]) for c, v in names.items()
        }
        w = {c: study.worlds[study.worlds["variant"] == v].set_index("world") for c, v in names.items()}
        both = (r["elliptic"]["avoid_time"] > 0) & (r["circular"]["avoid_time"] > 0)
        ell, cir = r["elliptic"].loc[both, "extra_path"], r["circular"].loc[both, "extra_path"]
        rate = {c: float(w[c]["collision_free"].mean()) for c in CYCLES}
        path_e, path_c = (_quantiles(r[c]["extra_path"])[0] for c in CYCLES)
        rows.append(
            {
                "ellipses": ellipses,
                "worlds": len(w["elliptic"]),
                "elliptic extra path median [mm]": 1000.0 * path_e,
                "circular extra path median [mm]": 1000.0 * path_c,
                "robots avoiding with both": int(both.sum()),
                "elliptic, those [mm]": _quantiles(ell, 1000.0)[0],
                "circular, those [mm]": _quantiles(cir, 1000.0)[0],
                "elliptic shorter [%]": 100.0 * float((ell < cir).mean()) if len(ell) else math.nan,
                "elliptic collision-free [%]": 100.0 * rate["elliptic"],
                "circular collision-free [%]": 100.0 * rate["circular"],
                "only elliptic collides": int(
                    (~w["elliptic"]["collision_free"] & w["circular"]["collision_free"]).sum()
                ),
                "only circular collides": int(
                    (w["elliptic"]["collision_free"] & ~w["circular"]["collision_free"]).sum()
                ),
                "holds": bool(path_e < path_c and rate["elliptic"] >= rate["circular"] - tolerance),
            }
        )
    return pd.DataFrame(rows).set_index("ellipses")


# ---- the hard worlds ---------------------------------------------------------------------------

#: The hard worlds: denser and bigger clutter, nearer the leader's path than the cluttered
#: worlds, where the cycles' margin is put to the test. World i is ``random_world(HARD_SEED +
#: i, HARD_COUNT, size=HARD_SIZE)`` kept ``HARD_KEEP_CLEAR`` from the leader's path and the
#: followers' starts, in the cluttered worlds' region. choice: seeds apart from the cluttered
#: worlds' (0, 1, ...); 20 obstacles of half-size 3-15 cm (crates up to 30 cm long), 0.2 m
#: from the path, the gate of the segmentation and no more: the reviewer's configuration.
HARD_SEED = 100_000
HARD_WORLDS = 1000
HARD_COUNT = 20
HARD_SIZE = (0.03, 0.15)
HARD_KEEP_CLEAR = 0.2
#: The goal the hard worlds are scored against: collision-free in at least this share of the
#: worlds, and no overlap deeper than ``OVERLAP_GOAL`` [m] in any.
SAFE_GOAL = 0.99
OVERLAP_GOAL = 0.005


@dataclass(frozen=True)
class HardWorldStudy:
    """The runs of :func:`hard_world_study`.

    ``runs``: one row per world, cycle and robot (``world``, ``seed``, ``cycle``, ``robot`` and
    the quantities of :class:`ObstacleRun`); ``worlds``: one row per world and cycle,
    ``collision_free`` (every robot), ``min_clearance`` [m] (the least over its robots,
    negative: overlap), ``avoided`` (a robot avoided at all). ``seconds``: wall time of the
    runs (a measurement of the machine; in no table).
    """

    runs: pd.DataFrame
    worlds: pd.DataFrame
    n_worlds: int
    seed: int
    count: int = HARD_COUNT
    seconds: float = field(default=float("nan"), compare=False)


def hard_world_study(
    n_worlds: int = HARD_WORLDS,
    seed: int = HARD_SEED,
    cycles=CYCLES,
    base: Scenario | None = None,
    executor: Executor | None = None,
    progress: bool = False,
) -> HardWorldStudy:
    """The paper's cooperative scenario in ``n_worlds`` hard worlds, with each cycle of ``cycles``
    (one ellipse per object), through the batch simulator; world ``i`` runs with scenario seed
    ``seed + i``. ``base``, ``executor``, ``progress`` as in :func:`obstacle_study`."""
    n_worlds = check.integer("n_worlds", n_worlds, minimum=1)
    seed = check.integer("seed", seed, minimum=0, maximum=2**62)
    cycles = tuple(check.choice("cycles", c, CYCLES) for c in cycles)
    if not cycles:
        raise ValueError("cycles must name at least one of " + ", ".join(CYCLES))
    base = scenarios.paper("cooperative") if base is None else check.instance("base", base, Scenario)
    worlds = cluttered_worlds(n_worlds, seed, HARD_COUNT, HARD_SIZE, clearance=HARD_KEEP_CLEAR, base=base)
    todo, keys = [], []
    for i, world in enumerate(worlds):
        for cycle in cycles:
            todo.append(
                base.replace(seed=seed + i, world=world, avoidance=replace(base.avoidance, cycle=cycle))
            )
            keys.append((i, cycle))
    start = time.perf_counter()
    summaries = _summaries(todo, executor, progress, "hard worlds")
    seconds = time.perf_counter() - start
    rows, per_world = [], []
    for (i, cycle), sc, s in zip(keys, todo, summaries):
        key = {"world": i, "seed": sc.seed, "cycle": cycle}
        for r in range(sc.n_robots):
            rows.append(key | {"robot": r + 1} | {name: getattr(s, name)[r] for name in _PER_ROBOT})
        per_world.append(
            key
            | {
                "collision_free": all(s.collision_free),
                "min_clearance": min(s.min_clearance),
                "avoided": any(t > 0 for t in s.avoid_time),
            }
        )
    return HardWorldStudy(pd.DataFrame(rows), pd.DataFrame(per_world), n_worlds, seed, seconds=seconds)


def hard_world_table(study: HardWorldStudy) -> pd.DataFrame:
    """Per cycle: worlds, collision-free [%] with its Wilson 95 % interval, the deepest overlap
    [mm] (0 without any), the least clearance over each world's robots (1 % and median) [mm],
    the worlds where a robot avoided [%], the robots that never settle at their node [%], and
    whether the goal holds (at least ``SAFE_GOAL`` of the worlds collision-free and no overlap
    deeper than ``OVERLAP_GOAL``)."""
    mm = 1000.0
    out = []
    for cycle in dict.fromkeys(study.worlds["cycle"]):
        w = study.worlds[study.worlds["cycle"] == cycle]
        r = study.runs[study.runs["cycle"] == cycle]
        n, ok = len(w), int(w["collision_free"].sum())
        lo, hi = wilson(ok, n)
        clear = w["min_clearance"].to_numpy(dtype=float)
        deepest = max(0.0, -float(clear.min()))
        out.append(
            {
                "cycle": cycle,
                "worlds": n,
                "collision-free [%]": 100.0 * ok / n,
                "CI low [%]": 100.0 * lo,
                "CI high [%]": 100.0 * hi,
                "deepest overlap [mm]": mm * deepest,
                "least clearance 1 % [mm]": mm * float(np.quantile(clear, 0.01)),
                "least clearance median [mm]": mm * float(np.median(clear)),
                "avoided [%]": 100.0 * float(w["avoided"].mean()),
                "never [%]": 100.0 * float(r["cross_time"].isna().mean()),
                "goal holds": bool(ok >= SAFE_GOAL * n and deepest <= OVERLAP_GOAL),
            }
        )
    return pd.DataFrame(out).set_index("cycle")


def hard_world_comparison(study: HardWorldStudy) -> pd.DataFrame:
    """Ref. [25]'s comparison on the hard worlds, paired by world: each cycle's collision-free
    rate [%] with its Wilson 95 % interval, the worlds only one of the two gets through without
    an overlap, and which cycle is safer: ``elliptic`` or ``circular`` when the intervals do not
    overlap, else ``neither`` (the difference is within the runs' noise)."""
    w = {c: study.worlds[study.worlds["cycle"] == c].set_index("world") for c in CYCLES}
    if any(v.empty for v in w.values()):
        raise ValueError("study must hold both cycles, " + " and ".join(CYCLES))
    row = {"worlds": len(w["elliptic"])}
    bounds = {}
    for c in CYCLES:
        n, ok = len(w[c]), int(w[c]["collision_free"].sum())
        bounds[c] = wilson(ok, n)
        row |= {
            f"{c} collision-free [%]": 100.0 * ok / n,
            f"{c} CI low [%]": 100.0 * bounds[c][0],
            f"{c} CI high [%]": 100.0 * bounds[c][1],
        }
    e, c = w["elliptic"]["collision_free"], w["circular"]["collision_free"]
    row["only elliptic collides"] = int((~e & c).sum())
    row["only circular collides"] = int((e & ~c).sum())
    if bounds["elliptic"][0] > bounds["circular"][1]:
        row["safer"] = "elliptic"
    elif bounds["circular"][0] > bounds["elliptic"][1]:
        row["safer"] = "circular"
    else:
        row["safer"] = "neither"
    return pd.DataFrame([row], index=pd.Index(["hard worlds"], name="worlds of"))


_SHORT_NAMES = {"free": "free", "elliptic/one": "ell./one", "elliptic/many": "ell./many",
                "circular/one": "circ./one", "circular/many": "circ./many"}  # fmt: skip


def plot_obstacle_study(study: ObstacleStudy, axes=None):
    """The distributions, variants side by side: extra path, time to cross, formation error,
    collision-free rate (with its 95 % interval).

    Box plots (whiskers 5-95 %, the median red): the extra path of the robots that avoided at
    all (the others' is within millimetres of 0; their share under each box), on a log axis
    from 1 mm; over every robot of every world the time to cross with the free reference (a
    robot that never settles is drawn at the run's end) and the formation error over the last
    30 % on a log axis. ``axes``: four Axes, or None for a 2 x 2 figure.
    """
    if axes is None:
        import matplotlib.pyplot as plt

        fig, grid = plt.subplots(2, 2, figsize=(9.6, 6.6), layout="constrained")
        axes = list(grid.flat)
    else:
        axes = list(axes)
        if len(axes) != 4:
            raise ValueError(f"axes must be four Axes, got {len(axes)}")
        fig = axes[0].figure
    variants = study.variants
    everyone = [FREE, *variants]
    end = float(study.runs["cross_time"].max()) if study.runs["cross_time"].notna().any() else 30.0
    panels = (
        (variants, "extra_path", 1000.0, "extra path of a robot that avoided [mm]", "log"),
        (
            everyone,
            "cross_time",
            1.0,
            f"time to cross (within {NEAR_NODE * 100:.0f} cm for good) [s]",
            "linear",
        ),
        (everyone, "error_last", 1000.0, "formation error, last 30 % [mm]", "log"),
    )
    for ax, (names, column, scale, label, yscale) in zip(axes, panels):
        data = []
        for v in names:
            rows = study.runs[study.runs["variant"] == v]
            if column == "extra_path":
                rows = rows[rows["avoid_time"] > 0]
            x = rows[column].to_numpy(dtype=float) * scale
            if column == "cross_time":
                x = np.where(np.isnan(x), end, x)
            if yscale == "log":
                x = np.maximum(x, 1e-3 if column == "error_last" else 1.0)
            data.append(x if len(x) else np.array([np.nan]))
        ax.boxplot(data, whis=(5, 95), showfliers=False, widths=0.55, medianprops={"color": "tab:red"})
        ticks = [_SHORT_NAMES.get(v, v) for v in names]
        if column == "extra_path":
            share = [
                float((study.runs.loc[study.runs["variant"] == v, "avoid_time"] > 0).mean()) for v in names
            ]
            ticks = [f"{t}\n{100 * f:.0f} % avoid" for t, f in zip(ticks, share)]
        ax.set_xticks(range(1, len(names) + 1), ticks)
        if yscale == "log":
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    ax = axes[3]
    table = obstacle_table(study).loc[variants]
    x = np.arange(1, len(variants) + 1)
    rate = table["collision-free [%]"].to_numpy()
    err = np.vstack([rate - table["CI low [%]"].to_numpy(), table["CI high [%]"].to_numpy() - rate])
    ax.bar(x, rate, width=0.55, color="0.75", edgecolor="0.3", lw=0.6)
    ax.errorbar(x, rate, yerr=err, fmt="none", ecolor="k", capsize=4, lw=0.9)
    for xi, r in zip(x, rate):
        ax.text(
            xi, 1.0, f"{r:.1f} %", ha="center", va="bottom", fontsize=8, transform=ax.get_xaxis_transform()
        )
    ax.set_xticks(x, [_SHORT_NAMES.get(v, v) for v in variants])
    low = max(0.0, float(np.floor(table["CI low [%]"].min() / 5.0) * 5.0) - 5.0)
    ax.set_ylim(low, 100.0)
    ax.set_ylabel("worlds collision-free [%] (95 % CI)")
    ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    axes[0].set_title(f"{study.n_worlds} random worlds of {study.count} obstacles", fontsize=10)
    return fig


def avoidance_episodes(result: SimResult) -> pd.DataFrame:
    """Every stretch of samples a robot spent under avoidance, with the cycle it followed.

    One row per episode: ``robot`` (from 0), ``start``, ``end`` [s], ``spin`` (+1 clockwise),
    and the cycle ``h, k, A, B, angle`` at the episode's last sample (the cycle grows while the
    robot sees more of the obstacle), from ``result.cycle``.
    """
    rows = []
    on = result.controller == 1
    for i in range(on.shape[1]):
        ks = np.flatnonzero(on[:, i])
        if not len(ks):
            continue
        breaks = np.flatnonzero(np.diff(ks) > 1)
        starts, ends = np.r_[ks[0], ks[breaks + 1]], np.r_[ks[breaks], ks[-1]]
        for a, b in zip(starts, ends):
            h, k, A, B, angle = result.cycle[b, i]
            rows.append(
                {
                    "robot": i,
                    "start": float(result.t[a]),
                    "end": float(result.t[b]),
                    "spin": int(result.spin[b, i]),
                    "h": h,
                    "k": k,
                    "A": A,
                    "B": B,
                    "angle": angle,
                }  # fmt: skip
            )
    return pd.DataFrame(rows, columns=["robot", "start", "end", "spin", "h", "k", "A", "B", "angle"])


# ---- one big ellipse or many -------------------------------------------------------------------

#: The objects of the "one or many" study, in the frame of the object (x along its length).
OBJECT_KINDS = ("bar", "L")
#: [m] the bar: 0.60 x 0.05 m, a bench or a low wall segment. choice: long against the
#: clearance (0.095 m), since only there can several ellipses give space back: a split must
#: save 10 % of the grown area (``segmentation.SPLIT_GAIN``), and for a bar of 0.30 m two
#: grown halves cover 96 % of the one grown ellipse (measured with :func:`enclose`).
BAR = (0.60, 0.05)
#: [m] the L: two arms of 0.45 m, 0.05 m thick, that touch (a corner of shelves); about as
#: long as the bar, for the same reason.
L_ARM, L_THICKNESS = 0.45, 0.05
#: [deg] orientations of the object about its centre.
ORIENTATIONS = tuple(range(0, 360, 45))
#: [m] distance from the leader's path (y = 0) to the object's nearest point: at least
#: KEEP_CLEAR (the gate never takes it for the leader); the follower's body at its node reaches
#: 0.347 m out, so it must swerve by 0.05 or 0.02 m to pass.
INSETS = (0.30, 0.33)
#: [m] x of the object's centre: the right node (robot 1's) passes it at about 17 s.
OBJECT_X = 0.7
#: [m] grid step of the free-space estimate (:func:`free_space`).
GRID_STEP = 0.002
#: Colours of the two ways of enclosing an object in the figures.
MODE_COLORS = {"one": "tab:red", "many": "tab:blue"}
#: The straight leader of the corridor and of the "one or many" runs: 0.05 m/s for 30 s.
STRAIGHT = LeaderParams(profile=LeaderProfile(((0.0, 0.05, 0.0),)))


def object_shapes(kind: str, x: float = 0.0, y: float = 0.0, angle: float = 0.0) -> tuple:
    """The study's object ``kind`` ("bar" or "L") turned by ``angle`` [rad] about its centre
    (of its bounding box) and placed there at ``(x, y)``: a tuple of Rectangles."""
    check.choice("kind", kind, OBJECT_KINDS)
    if kind == "bar":
        local = [(0.0, 0.0, BAR[0], BAR[1], 0.0)]
    else:
        t, arm = L_THICKNESS, L_ARM
        local = [  # the corner at (0, 0); the two arms touch along y = t
            (arm / 2, t / 2, arm, t, 0.0),
            (t / 2, t + (arm - t) / 2, arm - t, t, math.pi / 2),
        ]
        local = [(cx - arm / 2, cy - arm / 2, a, b, th) for cx, cy, a, b, th in local]
    c, s = math.cos(angle), math.sin(angle)
    return tuple(
        Rectangle(x + c * cx - s * cy, y + s * cx + c * cy, a, b, th + angle) for cx, cy, a, b, th in local
    )


def placed_object(kind: str, angle_deg: float, inset: float, x: float = OBJECT_X) -> tuple:
    """The object turned by ``angle_deg`` and moved right of the leader's path (y < 0) so that
    its nearest point lies ``inset`` [m] from it."""
    shapes = object_shapes(kind, 0.0, 0.0, math.radians(angle_deg))
    top = max(sh.bounds()[3] for sh in shapes)
    return object_shapes(kind, x, -inset - top, math.radians(angle_deg))


def boundary_points(shapes, step: float = 0.005) -> np.ndarray:
    """Points every ``step`` [m] along the outline of the union of ``shapes`` (what beams could
    ever hit), (n, 2): each shape's boundary sampled, those inside another shape dropped."""
    step = check.positive("step", step)
    pts = []
    for sh in shapes:
        if isinstance(sh, Circle):
            n = max(8, int(math.ceil(2 * math.pi * sh.radius / step)))
            a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
            pts.append(np.column_stack([sh.x + sh.radius * np.cos(a), sh.y + sh.radius * np.sin(a)]))
            continue
        v = sh.polygon()
        for p, q in zip(v, np.roll(v, -1, axis=0)):
            n = max(1, int(math.ceil(np.hypot(*(q - p)) / step)))
            u = np.arange(n)[:, None] / n
            pts.append(p + u * (q - p))
    p = np.vstack(pts)
    union = World(tuple(shapes))
    inner = np.ones(len(p), dtype=bool)  # a point with the union all round it is no outline (a seam)
    for d in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)):
        inner &= union.contains(p + _SEAM * np.asarray(d, dtype=float))
    return p[~inner]


#: [m] a point of a shape's outline lies on the union's outline unless the union holds every
#: point this close round it (the seam where two shapes touch).
_SEAM = 1e-7


@dataclass(frozen=True)
class FreeSpace:
    """The free space an object's ellipses take (:func:`free_space`), areas [m^2].

    ``lost``: inside some ellipse grown by the clearance but farther than the clearance from the
    object, space a robot may use and the avoidance forbids; ``uncovered``: within the clearance
    of the object but in no grown ellipse, where the avoidance lets a robot closer than it asks
    (parts of the object its beams never saw); ``grown_object`` and ``grown_ellipses``: the two
    regions' areas (their difference is ``lost - uncovered``).
    """

    lost: float
    uncovered: float
    grown_object: float
    grown_ellipses: float


def free_space(ellipses, shapes, clearance: float, step: float = GRID_STEP) -> FreeSpace:
    """Free space lost to an object's ellipses, by counting the cells of a grid.

    The region a robot keeps out of is the union of the elliptic limit cycles' interiors, each
    ellipse grown by ``clearance`` in every direction (:func:`formation_lib.avoidance.cycle_axes`); the
    object's own is the set within ``clearance`` of the object (its Minkowski sum with a disc).
    Both are counted on the centres of a square grid of ``step`` [m] over the box holding them,
    each cell counting ``step^2``: for a disc of radius 0.1 m grown by 0.095 m the estimate with
    the default 2 mm is within 0.1 % of pi (0.195 m)^2 (``tests/test_studies_obstacles.py``).
    """
    rows = np.asarray(ellipses, dtype=float).reshape(-1, 5)
    rows = rows[np.isfinite(rows[:, 0])]
    c = check.non_negative("clearance", clearance)
    step = check.positive("step", step)
    world = World(tuple(shapes))
    x0, y0, x1, y1 = world.bounds()
    for h, k, a, _, _ in rows:
        r = a + c
        x0, y0, x1, y1 = min(x0, h - r), min(y0, k - r), max(x1, h + r), max(y1, k + r)
    pad = c + step
    xs = np.arange(x0 - pad + step / 2, x1 + pad, step)
    ys = np.arange(y0 - pad + step / 2, y1 + pad, step)
    X, Y = np.meshgrid(xs, ys)
    near = world.distance(np.stack([X, Y], axis=-1)) <= c
    inside = np.zeros_like(near)
    for h, k, a, b, angle in rows:
        cs, sn = math.cos(angle), math.sin(angle)
        dx, dy = X - h, Y - k
        A_, B_ = cycle_axes(a, b, c, False)
        inside |= ((cs * dx + sn * dy) / A_) ** 2 + ((-sn * dx + cs * dy) / B_) ** 2 <= 1.0
    cell = step * step
    return FreeSpace(
        lost=float((inside & ~near).sum() * cell),
        uncovered=float((near & ~inside).sum() * cell),
        grown_object=float(near.sum() * cell),
        grown_ellipses=float(inside.sum() * cell),
    )


@dataclass(frozen=True)
class ManyEllipsesStudy:
    """The runs of :func:`many_ellipses_study`.

    Attributes
    ----------
    runs : DataFrame
        One row per object kind, orientation, inset and ellipses mode: ``parts`` (ellipses on
        the object at the end), ``lost``, ``uncovered`` [m^2] (:class:`FreeSpace` of the ellipses
        the robots detected), ``collision_free`` (robot 1 never overlaps the object),
        ``apart`` (no robot overlaps the leader or the other), ``min_clearance`` [m],
        ``extra_path`` [m] (robot 1 against the free run), ``error_run`` [m] (its mean d_S),
        ``avoid_time`` [s].
    whole : DataFrame
        The same object seen whole (its outline sampled every 5 mm), per kind and mode:
        ``parts``, ``lost``, ``uncovered`` [m^2]: what the segmentation would do with perfect data.
    clearance : float
        [m] the robots' clearance R_R + margin, by which ellipses and objects are grown.
    detected, paths, shapes : tuples, one entry per row of ``runs``
        The ellipses (n, 5) on the object at the end of the run, robot 1's path every 10th
        sample (m, 2) [m], and the object's Rectangles.
    """

    runs: pd.DataFrame
    whole: pd.DataFrame
    clearance: float
    detected: tuple = ()
    paths: tuple = ()
    shapes: tuple = ()


def many_ellipses_study(
    kinds=OBJECT_KINDS,
    orientations=ORIENTATIONS,
    insets=INSETS,
    base: Scenario | None = None,
    executor: Executor | None = None,
    progress: bool = False,
) -> ManyEllipsesStudy:
    """One big ellipse or many: each object beside robot 1's node row, in every orientation
    and inset, the formation (the paper's, behind a straight leader at 0.05 m/s) driving past.

    Parameters
    ----------
    kinds : sequence of str
        From ``OBJECT_KINDS``.
    orientations : sequence of float
        [deg] the object's turn about its centre.
    insets : sequence of float
        [m] distance from the leader's path to the object's nearest point (>= ``KEEP_CLEAR``
        keeps the segmentation's gate off it).
    base : Scenario, optional
        Default: the paper's cooperative scenario behind the straight leader ``STRAIGHT``.
    executor, progress
        As in :func:`obstacle_study`.
    """
    kinds = tuple(check.choice("kinds", k, OBJECT_KINDS) for k in kinds)
    if not kinds:
        raise ValueError("kinds must name at least one object")
    orientations = check.numbers_tuple("orientations", orientations)
    insets = tuple(check.positive("insets", v) for v in check.numbers_tuple("insets", insets))
    base = (
        scenarios.paper("cooperative", leader=STRAIGHT)
        if base is None
        else check.instance("base", base, Scenario)
    )
    clearance = base.robot.radius + base.avoidance.margin
    todo, keys, shapes = [base.replace(world=World())], [None], {}
    for kind in kinds:
        for angle in orientations:
            for inset in insets:
                obj = placed_object(kind, angle, inset)
                shapes[(kind, angle, inset)] = obj
                for ellipses in OBJECT_ELLIPSES:
                    av = replace(base.avoidance, ellipses=ellipses)
                    todo.append(base.replace(world=World(obj, f"{kind} at {angle:g} deg"), avoidance=av))
                    keys.append((kind, angle, inset, ellipses))
    out = _summaries(todo, executor, progress, "one or many", reduce=_with_ellipses)
    free = out[0][0]
    rows, detected, paths = [], [], []
    for key, (s, ell, path) in zip(keys[1:], out[1:]):
        kind, angle, inset, ellipses = key
        detected.append(ell)
        paths.append(path)
        fs = free_space(ell, shapes[(kind, angle, inset)], clearance)
        rows.append(
            {
                "kind": kind,
                "angle": angle,
                "inset": inset,
                "ellipses": ellipses,
                "parts": len(ell),
                "lost": fs.lost,
                "uncovered": fs.uncovered,
                "collision_free": s.collision_free[0],
                "apart": all(s.apart),
                "min_clearance": s.min_clearance[0],
                "extra_path": s.path[0] - free.path[0],
                "error_run": s.error_run[0],
                "avoid_time": s.avoid_time[0],
            }
        )
    whole = []
    for kind in kinds:
        obj = object_shapes(kind)
        pts = boundary_points(obj)
        for ellipses in OBJECT_ELLIPSES:
            ell = object_ellipses(pts, ellipses, clearance)
            fs = free_space(ell, obj, clearance)
            whole.append(
                {
                    "kind": kind,
                    "ellipses": ellipses,
                    "parts": len(ell),
                    "lost": fs.lost,
                    "uncovered": fs.uncovered,
                }
            )
    return ManyEllipsesStudy(
        runs=pd.DataFrame(rows),
        whole=pd.DataFrame(whole),
        clearance=clearance,
        detected=tuple(detected),
        paths=tuple(paths),
        shapes=tuple(shapes[(r["kind"], r["angle"], r["inset"])] for r in rows),
    )


def final_ellipses(result: SimResult) -> np.ndarray:
    """Every obstacle ellipse the robots hold at the end of a run, (n, 5) (every store group)."""
    return np.vstack(result.detected.ellipses) if result.detected is not None else np.zeros((0, 5))


def _with_ellipses(result: SimResult):
    """:func:`obstacle_summary`, the final ellipses and robot 1's path every 10th sample."""
    return obstacle_summary(result), final_ellipses(result), result.pose[::10, 0, :2].copy()


def many_ellipses_table(study: ManyEllipsesStudy) -> pd.DataFrame:
    """Per object and mode: the whole object's parts and lost area, and over the runs the median
    parts, free space lost and uncovered [cm^2], collision-free [%], median extra path [mm]."""
    g = study.runs.groupby(["kind", "ellipses"], sort=False)
    whole = study.whole.set_index(["kind", "ellipses"])
    cm2 = 1e4
    table = pd.DataFrame(
        {
            "whole: parts": whole["parts"],
            "whole: lost [cm2]": whole["lost"] * cm2,
            "runs": g.size(),
            "parts median": g["parts"].median(),
            "lost median [cm2]": g["lost"].median() * cm2,
            "uncovered median [cm2]": g["uncovered"].median() * cm2,
            "collision-free [%]": g["collision_free"].mean() * 100.0,
            "apart [%]": g["apart"].mean() * 100.0,
            "min clearance median [mm]": g["min_clearance"].median() * 1000.0,
            "extra path median [mm]": g["extra_path"].median() * 1000.0,
        }
    )
    return table


def plot_many_ellipses(
    study: ManyEllipsesStudy, axes=None, angle: float | None = None, inset: float | None = None
):
    """Left: each object as the robots saw it (at orientation ``angle`` and ``inset``, default
    the study's first) with its one and its many ellipses grown by the clearance (solid), the
    ellipses themselves (dotted), the object grown alike (grey dotted) and robot 1's path in
    each run; right: the free space lost, run by run.

    ``axes``: one Axes per object kind plus one for the distribution, or None.
    """
    import matplotlib.pyplot as plt

    from ..view.world_plot import draw_ellipses, draw_grown_outline, draw_world

    runs = study.runs
    kinds = list(dict.fromkeys(runs["kind"]))
    if axes is None:
        fig, axes = plt.subplots(
            1, len(kinds) + 1, figsize=(4.0 * (len(kinds) + 1), 4.2), layout="constrained"
        )
    axes = list(axes)
    if len(axes) != len(kinds) + 1:
        raise ValueError(
            f"axes must be {len(kinds) + 1} Axes (one per object kind and one more), got {len(axes)}"
        )
    fig = axes[0].figure
    angle = float(runs["angle"].iloc[0]) if angle is None else float(angle)
    inset = float(runs["inset"].iloc[0]) if inset is None else float(inset)
    for ax, kind in zip(axes, kinds):
        sel = np.flatnonzero((runs["kind"] == kind) & (runs["angle"] == angle) & (runs["inset"] == inset))
        if not len(sel):
            raise ValueError(f"the study has no run of {kind!r} at angle {angle:g} deg and inset {inset:g} m")
        world = World(study.shapes[sel[0]])
        draw_world(ax, world)
        draw_grown_outline(ax, world, study.clearance)
        for j in sel:
            row = runs.iloc[j]
            col = MODE_COLORS[row["ellipses"]]
            ell = study.detected[j]
            label = f"{row['ellipses']}: {len(ell)} part(s), lost {row['lost'] * 1e4:.0f} cm$^2$"
            draw_ellipses(ax, ell, grow=study.clearance, ec=col, lw=1.2, label=label)
            draw_ellipses(ax, ell, ec=col, lw=0.6, ls=":")
            path = study.paths[j]
            x0, _, x1, _ = world.bounds()
            near = (path[:, 0] > x0 - 0.4) & (path[:, 0] < x1 + 0.4)
            ax.plot(path[near, 0], path[near, 1], color=col, lw=0.9, alpha=0.8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{kind}, turned {angle:g}°, {inset * 100:g} cm from the path", fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(loc="upper left", fontsize=7, framealpha=0.9)
        ax.grid(True, lw=0.3, alpha=0.6)
    ax = axes[-1]
    for j, kind in enumerate(kinds):
        for d, ellipses in enumerate(OBJECT_ELLIPSES):
            lost = runs.loc[(runs["kind"] == kind) & (runs["ellipses"] == ellipses), "lost"].to_numpy() * 1e4
            x = 1 + 3 * j + d
            ax.boxplot(
                [lost], positions=[x], widths=0.6, whis=(0, 100), medianprops={"color": MODE_COLORS[ellipses]}
            )
            ax.plot(np.full(len(lost), x), lost, ".", color=MODE_COLORS[ellipses], ms=3, alpha=0.6)
    ax.set_xticks([1.5 + 3 * j for j in range(len(kinds))], kinds)
    ax.set_xlim(0, 3 * len(kinds))
    ax.set_ylabel("free space lost [cm$^2$]")
    ax.set_title("every run: red one ellipse, blue many", fontsize=9)
    ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    return fig


# ---- the corridor --------------------------------------------------------------------------------


def corridor_scenario(cycle: str = "elliptic", ellipses: str = "one", **changes) -> Scenario:
    """The paper's cooperative formation through :func:`formation_lib.scenarios.corridor`, behind the
    straight leader ``STRAIGHT`` (0.05 m/s, 1.5 m in 30 s), with the given cycle and ellipses."""
    av = AvoidanceParams(
        cycle=check.choice("cycle", cycle, CYCLES),
        ellipses=check.choice("ellipses", ellipses, OBJECT_ELLIPSES),
    )
    return scenarios.paper(
        "cooperative", leader=STRAIGHT, world=scenarios.corridor(), avoidance=av, **changes
    )


def corridor_runs(variants=VARIANTS, **changes) -> dict[str, SimResult]:
    """The corridor run of every variant, keyed by :func:`variant_name`, and the free run (``"free"``)."""
    out = {FREE: simulate(scenarios.paper("cooperative", leader=STRAIGHT, **changes), warn=False)}
    for cycle, ellipses in _variants(variants):
        out[variant_name(cycle, ellipses)] = simulate(
            corridor_scenario(cycle, ellipses, **changes), warn=False
        )
    return out


def corridor_table(runs: dict[str, SimResult]) -> pd.DataFrame:
    """Per run and robot: collision-free, least clearance [mm], extra path [mm] against the free
    run, time in avoidance [s], avoidance entries, time to cross [s], formation error [mm] over
    the last 30 % and the run."""
    free = obstacle_summary(runs[FREE]) if FREE in runs else None
    rows = []
    for name, r in runs.items():
        s = obstacle_summary(r)
        for i in range(r.scenario.n_robots):
            rows.append(
                {
                    "variant": name,
                    "robot": i + 1,
                    "collision-free": s.collision_free[i],
                    "min clearance [mm]": 1000.0 * s.min_clearance[i],
                    "extra path [mm]": 1000.0 * (s.path[i] - free.path[i]) if free else math.nan,
                    "avoidance [s]": s.avoid_time[i],
                    "entries": s.entries[i],
                    "time to cross [s]": s.cross_time[i],
                    "error last 30 % [mm]": 1000.0 * s.error_last[i],
                    "error run [mm]": 1000.0 * s.error_run[i],
                }
            )
    return pd.DataFrame(rows).set_index(["variant", "robot"])


def plot_world_run(result: SimResult, ax=None, snapshots: int = 6, title: str | None = None):
    """A run in a world with obstacles, like Figs. 7-12: trajectories, formation snapshots, the
    obstacles, the obstacle ellipses the robots detected (red), the limit cycles they followed
    (dashed, each robot's colour, :func:`avoidance_episodes`) and the samples under avoidance
    (the pale band along the paths); the legend below the map."""
    import matplotlib.pyplot as plt

    from ..view.plotting import TrajectoryPlot
    from ..view.world_plot import draw_cycles, draw_detected, draw_world, mark_controller

    if ax is None:
        _, ax = plt.subplots(figsize=(8.0, 7.2), layout="constrained")
    plot = TrajectoryPlot(result, ax, snapshots=snapshots)
    draw_world(ax, result.scenario.world)
    if result.detected is not None:
        draw_detected(ax, result.detected)
    draw_cycles(ax, avoidance_episodes(result))
    mark_controller(ax, result)
    sc = result.scenario
    name = variant_name(sc.avoidance.cycle, sc.avoidance.ellipses)
    if title is None:
        title = f"{len(sc.world)} obstacles, {sc.mode} detection, {name} avoidance"
    ax.set_title(title, fontsize=10)
    narrow = ax.figure.get_figwidth() < 5.0  # one column of a paper: the legend in two columns
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncols=2 if narrow else 4, fontsize=7)
    return plot.figure


def plot_corridor(result: SimResult, ax=None, snapshots: int = 6):
    """The formation through the corridor (:func:`plot_world_run` with the corridor's title)."""
    sc = result.scenario
    name = variant_name(sc.avoidance.cycle, sc.avoidance.ellipses)
    return plot_world_run(
        result, ax, snapshots, f"Through the corridor, cooperative detection, {name} avoidance"
    )


def plot_corridor_errors(result: SimResult, axes=None):
    """Distance and orientation error of the corridor run (as Figs. 8, 10, 12), the stretches
    each robot spent under avoidance shaded in its colour."""
    from ..view.plotting import ErrorsPlot, robot_color

    plot = ErrorsPlot(result, axes, mark_change=False)
    episodes = avoidance_episodes(result)
    for row in episodes.itertuples():
        for ax in plot.axes:
            ax.axvspan(row.start, row.end, color=robot_color(int(row.robot)), alpha=0.15, lw=0)
    plot.axes[0].set_title("Errors through the corridor (shaded: avoidance)", fontsize=10)
    return plot.figure
