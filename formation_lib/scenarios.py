"""Ready-made scenarios: the paper's three (section V), one per detection mode, and ready-made
worlds for them: the corridor course laid across a formation (:func:`corridor`) and seeded
cluttered worlds kept clear of a scenario's paths (:func:`cluttered_worlds`, the obstacle
study's and the interactive explorer's).

The values themselves, and the reasons for those the paper leaves open, live in
:mod:`formation_lib.parameters`; this module only picks them. It sits above both
:mod:`~formation_lib.parameters` and :mod:`~formation_lib.world`, so it can read a
formation's geometry into a world (:func:`corridor`) without the two importing each other.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from . import _validate as check
from .leader import leader_trajectory
from .parameters import MODE_TABLE, MODES, START_BEHIND, Formation, LeaderParams, Scenario
from .world import Corridor, KeepClear, World, random_world

#: The modes in which the robots detect the leader from their range data (not ``exact``).
DETECTING = tuple(m for m in MODES if MODE_TABLE[m].detects)
#: The figures of the paper each mode reproduces: (trajectory figure, error figure).
PAPER_FIGURES = {"exact": (7, 8), "separate": (9, 10), "cooperative": (11, 12)}


def paper(mode: str = "cooperative", **changes) -> Scenario:
    """The paper's scenario for a detection mode, with optional field changes.

    Parameters
    ----------
    mode : {"exact", "separate", "cooperative"}
        ``exact``: accurate leader position (Figs. 7-8); ``separate``: each robot detects the
        leader from its own range data (Figs. 9-10); ``cooperative``: from the data of all
        robots (Figs. 11-12).
    **changes
        Any :class:`~formation_lib.parameters.Scenario` field, e.g. ``duration=5.0``.
    """
    check.choice("mode", mode, MODES)
    allowed = {f.name for f in fields(Scenario)} - {"mode"}
    unknown = sorted(set(changes) - allowed)
    if unknown:
        raise ValueError(f"unknown scenario field(s) {unknown}; allowed: {', '.join(sorted(allowed))}")
    return Scenario(mode=mode, **changes)


def corridor(layout: Corridor | None = None, *, formation=None, leader=None) -> World:
    """A fixed cluttered corridor laid across the followers' node paths, clear of the leader's.

    The corridor is built for a leader driving straight ahead from its start pose (e.g.
    ``LeaderProfile(((0.0, 0.05, 0.0),))``: 1.5 m in 30 s at 0.05 m/s) with the formation's
    nodes (eq. 1) following it. In the leader's start frame (x ahead, y to its left; with the
    default start pose, the world's frame):

    * **rows**: one row of obstacles on each distinct lateral offset ``D_i sin(Phi_i)`` of a
      node, so that each node path runs through the middle of every obstacle of its row (for
      the paper's formation, D = 0.325 m and Phi = -/+120 deg: rows at y = -/+0.2815 m, the
      nodes 0.1625 m behind the leader). Row j (in order of increasing y, of n rows) holds
      obstacles centred at ``x = start + (k + j / n) spacing``, k = 0, 1, ..., while the
      obstacle ends within ``length``: the rows are staggered, so one follower meets an
      obstacle at a time. The defaults give 4 obstacles a row, at x = 0.3, 0.6, 0.9, 1.2 m
      on the right row and 0.45, 0.75, 1.05, 1.35 m on the left one.
    * **shapes**: obstacle k of row j is, by ``(j + k) mod 3``, a circle of radius ``size``, a
      rectangle ``2 size`` by ``size`` turned 30 deg towards the row's outside, or a regular
      pentagon of circumradius ``size``: every shape a beam meets.
    * **clearance**: every obstacle stays at least ``clearance`` from the band the leader's
      body sweeps under any heading, ``|y| <= side / sqrt(2)`` (0.092 m for side 0.13 m);
      the default, a follower's diameter (0.13 m), lets a follower pass between an obstacle
      and the leader. With the defaults the least such distance is 0.1495 m.
    * **walls** (``walls=True``): two rectangles ``WALL_THICKNESS`` thick whose inner faces
      are at ``y = -/+width / 2``, from the followers' start line (``START_BEHIND`` = 0.6 m
      behind the leader's start) to ``x = length``; they too stay ``clearance`` from every
      obstacle. At its node (y = 0.28 m) a follower's beams (0.30 m from its rim) reach at most
      y = 0.65 m, short of the default walls at 0.7 m: it sees them only when it swerves
      outwards round an obstacle.

    Parameters
    ----------
    layout : Corridor, optional
        Length, width, first obstacle, spacing, size, clearance and walls
        (:class:`formation_lib.world.Corridor`); default its defaults.
    formation : Formation, optional
        The virtual structure whose node paths the rows follow; default the paper's.
    leader : LeaderParams, optional
        Its start pose places the corridor and its side sets the swept band; default the paper's.
    """
    layout = check.instance("layout", Corridor() if layout is None else layout, Corridor)
    formation = check.instance("formation", Formation() if formation is None else formation, Formation)
    leader = check.instance("leader", LeaderParams() if leader is None else leader, LeaderParams)
    band = leader.side / math.sqrt(2.0)  # [m] half-width the leader's body sweeps at any heading
    lateral = np.asarray(formation.D) * np.sin(formation.phi)
    return layout.world(lateral.tolist(), band, leader.start_pose, START_BEHIND)


# ---- cluttered worlds ---------------------------------------------------------------------------

#: Seed of the first cluttered world: world i is ``random_world(CLUTTER_SEED + i, ...)``.
CLUTTER_SEED = 0
#: Obstacles per world. choice: 10, one per 0.84 m^2 of the region: the beams strike 5 of them
#: in the median world, and about half the robots avoid at least one (the obstacle study).
CLUTTER_COUNT = 10
#: [m] range of an obstacle's half-size (random_world's ``size``). choice: 3-10 cm, posts to
#: crates, from half a follower's radius (R_R = 6.5 cm) to one and a half.
CLUTTER_SIZE = (0.03, 0.1)
#: [m] (xmin, ymin, xmax, ymax) of the region holding the obstacles. choice: the free paper
#: run's bodies span x in [-0.6, 1.83] m and y in [-0.45, 1.66] m; the region extends that box
#: by 0.2-0.37 m on every side, about a beam's reach (0.30 m from the rim), so that obstacles
#: lie where the robots drive or can see.
CLUTTER_REGION = (-0.8, -0.8, 2.2, 2.0)
#: [m] least distance from an obstacle to the leader's sampled path and to the followers'
#: start points. choice: 0.3 m = the segmentation's gate (0.2 m about the predicted leader)
#: plus the initial guess's radius (0.1 m): no obstacle comes within the gate of the robots'
#: prediction of the leader, even before their first detection, so the gate never takes an
#: obstacle for the leader; and a follower starts at least 0.235 m clear of every obstacle.
KEEP_CLEAR = 0.3
#: [samples] the leader's path is kept clear at every PATH_STEP-th sample. choice: 20 samples,
#: 2 cm at the leader's 0.1 m/s: an obstacle may come at most 1 cm nearer between two samples.
PATH_STEP = 20


def keep_clear_points(scenario: Scenario, step: int = PATH_STEP) -> np.ndarray:
    """The points a cluttered world keeps free for ``scenario``: the leader's path every ``step``
    samples (its last sample included) and the followers' start points, (K, 2) [m]."""
    check.instance("scenario", scenario, Scenario)
    step = check.integer("step", step, minimum=1)
    lead = scenario.leader
    path = leader_trajectory(lead.profile, lead.start_pose, scenario.dt, scenario.steps).pose[:, :2]
    ks = np.unique(np.r_[np.arange(0, len(path), step), len(path) - 1])
    return np.vstack([path[ks], np.asarray(scenario.initial_poses)[:, :2]])


def cluttered_worlds(
    n: int,
    seed: int = CLUTTER_SEED,
    count: int = CLUTTER_COUNT,
    size=CLUTTER_SIZE,
    *,
    region=CLUTTER_REGION,
    clearance: float = KEEP_CLEAR,
    base: Scenario | None = None,
) -> list[World]:
    """``n`` seeded random worlds clear of the leader's path and of the followers' starts.

    World ``i`` is :func:`formation_lib.world.random_world` with seed ``seed + i``: ``count``
    obstacles (circles, rectangles and convex polygons, uniform among the three) of half-size
    uniform in ``size`` [m], placed uniformly in ``region`` [m], none overlapping another
    (they may touch: ``min_gap`` 0), none within ``clearance`` [m] of the points of
    :func:`keep_clear_points` for ``base`` (default the paper's scenario). See the module's
    constants for why each default.
    """
    n = check.integer("n", n, minimum=0)
    seed = check.integer("seed", seed, minimum=0, maximum=2**62)
    base = paper("cooperative") if base is None else check.instance("base", base, Scenario)
    keep = KeepClear(keep_clear_points(base), clearance)
    return [random_world(seed + i, count, region=region, size=size, keep_clear=keep) for i in range(n)]
