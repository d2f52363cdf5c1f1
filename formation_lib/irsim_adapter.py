"""The paper's closed loop run inside IR-SIM, a second and independent simulator.

IR-SIM (PyPI ``ir-sim``, the optional extra ``[irsim]``) has its own differential-drive
kinematics, its own 2-D lidar and its own collision test, configured from a YAML world. Here
it takes the place of this library's three: :func:`simulate_irsim` writes the world of a
:class:`~formation_lib.parameters.Scenario` (:func:`irsim_world`), and at every sample

1. IR-SIM's state gives the leader's and the followers' poses, and its collision test the
   followers' overlaps;
2. each follower's IR-SIM lidar scan becomes common-frame points (:func:`scan_points`);
3. this library's own phases share, segment and store them, fit the heuristic ellipse
   (separate or pooled) and run the controller of eqs. (14)-(19) and the drive's limits,
   the very kernels of :mod:`formation_lib.closed_loop` (its ``control`` phase records the
   sample as the loop does);
4. the commands go to IR-SIM as velocities, and IR-SIM moves everybody one step; the
   stores ride on the leader's motion as IR-SIM moved it.

How the world is built, and why:

* **The leader** is an IR-SIM differential-drive robot with the square body of the scenario
  (0.13 m), driven by the paper's commands (:func:`formation_lib.run_plan.leader_motion`).
  The followers know its commands and heading, as the paper grants; they read its heading
  from IR-SIM, and carry their stored points with its displacement of the step.
* **The followers** are IR-SIM ``diff`` robots of radius R_R. IR-SIM limits a diff robot's
  (v, omega) to a box; the wheel limits of the scenario's drive (a diamond in that plane)
  are applied first by this library's :func:`formation_lib.drives.limit`, inside the control
  phase, and IR-SIM's box is set to the diamond's corners, so it never cuts further.
* **The beams**: IR-SIM's lidar casts its beams from the body's centre, evenly over its
  angle range; a beam of this library starts on the rim in the same direction, so the two
  are the same ray, and the lidar's range is R_R plus the scenario's. The followers are
  transparent to each other's lidar (``unobstructed``): the paper's beams see the leader
  and the obstacles only. The price: IR-SIM's collision test skips transparent bodies, so
  the overlaps it records are a follower's with the leader and the obstacles, never with
  another follower.

What the adapter cannot express is refused in one line (:func:`check_expressible`): a
sensor model other than the ideal beam (IR-SIM has no Khepera III intensity model), range
outliers, or beams not evenly spread and symmetric about the heading.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import tempfile
from contextlib import contextmanager

import numpy as np

from . import _validate as check
from .bodies import WITH_LEADER, WITH_OBSTACLE, WITH_ROBOT, overlaps
from .closed_loop import as_log, control
from .communication import tally
from .detection import count_readings, detect, ride, share
from .drives import DRIVES
from .irsim_worlds import obstacle_entries
from .kinematics import wrap
from .parameters import Scenario
from .run_plan import guesses_of, leader_motion, nodes_of, plan_run
from .segmentation import segment
from .simulation import Detected, SimResult
from .world import Rectangle, obstacle_order

#: What to install for :func:`simulate_irsim`.
INSTALL = "pip install ir-sim==2.12.0 (the optional extra formation-lab[irsim])"
#: [rad] beams within this of an even spread count as evenly spread.
_SPREAD_TOL = 1e-9
#: [m/s, rad/s] IR-SIM's velocity box for a drive without wheel limits (the ideal unicycle).
_UNBOUNDED = 1e6


def irsim_available() -> bool:
    """Whether IR-SIM imports here."""
    return importlib.util.find_spec("irsim") is not None


def _irsim():
    """IR-SIM, imported without its side effect: on import it picks a matplotlib backend for
    its windows (printing each one it cannot load), which would replace the caller's (a
    notebook's inline figures among them). Its choice is declined: ``matplotlib.use`` does
    nothing while it imports, and what it prints is dropped."""
    import matplotlib

    use = matplotlib.use
    matplotlib.use = lambda *args, **kwargs: None
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            import irsim
    except ImportError as exc:
        raise ImportError(f"IR-SIM is not installed: {INSTALL}") from exc
    finally:
        matplotlib.use = use
    return irsim


def check_expressible(scenario: Scenario) -> Scenario:
    """``scenario`` if IR-SIM can run it as this library does; else a one-line ValueError
    naming what IR-SIM lacks."""
    sc = check.instance("scenario", scenario, Scenario)
    s = sc.sensors
    if s.model != "ideal":
        raise ValueError(
            f"sensors.model: IR-SIM has no {s.model!r} sensor model (no Khepera III intensity sensor); "
            "only the ideal beam, 'ideal'"
        )
    if s.outlier_prob > 0.0:
        raise ValueError("sensors.outlier_prob: IR-SIM's lidar has no outliers; only 0 is allowed")
    if s.noise_std > 0.0:
        raise ValueError(
            "sensors.noise_std: IR-SIM draws its lidar noise from its own global generator, not the "
            "scenario's seed; only 0 is allowed"
        )
    if sc.communication.channel != "ideal":
        raise ValueError(
            f"communication.channel: the IR-SIM adapter shares points over the paper's ideal channel "
            f"only, got {sc.communication.channel!r}; only 'ideal' is allowed"
        )
    if sc.localisation.model != "truth":
        raise ValueError(
            f"localisation.model: the IR-SIM adapter flies the paper's exact poses only, got "
            f"{sc.localisation.model!r}; only 'truth' is allowed"
        )
    d = np.asarray(s.directions)
    even = np.linspace(-abs(d[0]), abs(d[0]), len(d)) if len(d) > 1 else np.zeros(1)
    if not np.allclose(d, even, rtol=0.0, atol=_SPREAD_TOL):
        raise ValueError(
            f"sensors.directions_deg: IR-SIM's lidar spreads its beams evenly and symmetric about the "
            f"heading, got {list(s.directions_deg)}"
        )
    return sc


def _speed_box(sc: Scenario) -> tuple[float, float]:
    """IR-SIM's (v, omega) box holding every command the drive lets through."""
    r = sc.robot
    if not DRIVES[r.drive].wheels:
        return _UNBOUNDED, _UNBOUNDED
    return float(r.wheel_speed_max), float(r.max_turn_rate)


def irsim_world(scenario: Scenario, leader=None) -> dict:
    """The IR-SIM world of ``scenario`` as plain data (the YAML's content).

    Robot 0 is the leader, robots 1..N the followers in the scenario's order; the obstacles
    follow (:func:`formation_lib.irsim_worlds.obstacle_entries`). ``leader``: its
    :class:`~formation_lib.leader.LeaderTrajectory` if already computed (it sizes the floor).
    """
    sc = check_expressible(scenario)
    leader = leader_motion(sc) if leader is None else leader
    poses = np.asarray(sc.initial_poses, dtype=float)
    xy = np.vstack([leader.pose[:, :2], poses[:, :2]])
    lo, hi = xy.min(axis=0) - 2.0, xy.max(axis=0) + 2.0  # room for the formation around the leader
    v, w = _speed_box(sc)
    d = sc.sensors.directions
    big = {"vel_max": [_UNBOUNDED, _UNBOUNDED], "vel_min": [-_UNBOUNDED, -_UNBOUNDED]}
    robots = [
        {
            "kinematics": {"name": "diff"},
            "shape": {"name": "rectangle", "length": sc.leader.side, "width": sc.leader.side},
            "state": list(sc.leader.start_pose),
            **big,
        },
        {
            "number": sc.n_robots,
            "distribution": {"name": "manual"},
            "kinematics": {"name": "diff"},
            "shape": {"name": "circle", "radius": sc.robot.radius},
            "state": [list(map(float, p)) for p in poses],
            "vel_max": [v, w],
            "vel_min": [-v, -w],
            "unobstructed": True,
            # the beams only where the loop reads them: in exact mode in an empty world, nobody does
            "sensors": []
            if not (sc.detects or len(sc.world))
            else [
                {
                    "name": "lidar2d",
                    "range_min": 0.0,
                    "range_max": sc.robot.radius + sc.sensors.max_range,  # from the centre
                    "angle_range": float(d[-1] - d[0]),
                    "number": len(d),
                    "noise": False,
                }
            ],
        },
    ]
    return {
        "world": {
            "width": float(hi[0] - lo[0]),
            "height": float(hi[1] - lo[1]),
            "offset": [float(lo[0]), float(lo[1])],
            "step_time": sc.dt,
            "sample_time": sc.dt,
            "collision_mode": "unobstructed",  # overlaps are recorded, nobody is stopped
            "control_mode": "auto",
        },
        "robot": robots,
        "obstacle": obstacle_entries(sc.world),
    }


@contextmanager
def irsim_environment(config: dict):
    """An IR-SIM environment of world ``config`` (:func:`irsim_world`), headless and quiet."""
    import yaml

    irsim = _irsim()
    with tempfile.TemporaryDirectory(prefix="formation-irsim-") as folder:
        path = os.path.join(folder, "world.yaml")
        with open(path, "w") as fh:
            fh.write(yaml.safe_dump(config, sort_keys=False))
        env = irsim.make(path, display=False, headless=True, log_level="ERROR")
    try:
        yield env
    finally:
        env.end(0)


def scan_points(robot, radius: float, out_ranges, out_points) -> None:
    """One follower's lidar scan as this library's readings: ranges from the rim (NaN: no
    return) into ``out_ranges`` (m,) and the hits in the common frame into ``out_points`` (m, 2)."""
    lidar = robot.lidar
    x, y, th = (float(c) for c in robot.state[:3, 0])
    r = np.asarray(lidar.range_data, dtype=float)
    a = th + np.asarray(lidar.angle_list, dtype=float)
    out_points[:, 0] = x + r * np.cos(a)  # the beam starts at the centre, through the rim
    out_points[:, 1] = y + r * np.sin(a)
    out_ranges[:] = np.where(lidar.valid, r - radius, np.nan)


def _label(points, ranges, truth, labels) -> None:
    """Ground truth of what each beam hit: the nearest body to its point (-1 no return,
    0 the leader, 1 + q obstacle q in the loop's order). Scores the segmentation only.
    ``truth`` = (the leader's pose, its side, the obstacles in the loop's order)."""
    leader, side, shapes = truth
    hit = ~np.isnan(ranges)
    labels[:] = -1
    if not shapes:
        labels[hit] = 0
        return
    body = Rectangle(leader[0], leader[1], side, side, leader[2])
    dist = np.stack([body.distance(points)] + [o.distance(points) for o in shapes])
    labels[hit] = np.argmin(dist, axis=0)[hit]


def _observe(env, k, plan, state, ctx) -> None:
    """Sample k as IR-SIM has it: the leader's pose into the track, the followers' poses,
    their overlaps (IR-SIM's test; the clearance from this library's ground truth) and scans."""
    robots, readings = state.robots, state.readings
    leader_body, followers = ctx["leader"], ctx["followers"]
    plan.track.leader_pose[k] = leader_body.state[:3, 0]
    for i, f in enumerate(followers):
        robots.pose[i] = f.state[:3, 0]
    leader = plan.track.leader_pose[k]
    overlaps(robots.pose, plan.follower.radius, leader, plan.box, plan.obstacles, robots.touching, robots.gap)
    for i, f in enumerate(followers):
        robots.touching[i] = sum(ctx["flags"].get(o._id, 0) for o in set(f.collision_obj))
    if plan.senses:
        for i, f in enumerate(followers):
            scan_points(f, plan.follower.radius, readings.ranges[i], readings.points[i])
            truth = (leader, ctx["side"], ctx["shapes"])
            _label(readings.points[i], readings.ranges[i], truth, readings.labels[i])


def _detect(k, plan, state, stores, objects, leader):
    """Share, segment and detect: the library's kernels on the sample's readings, as in the loop."""
    readings, pool, robots = state.readings, state.pool, state.robots
    est, ell = robots.est, robots.ell
    count_readings(readings.ranges, readings.labels, (pool.seen, pool.wrong), objects.struck)
    tally(k, readings.ranges, plan.pooled, state.inbox.heard)  # the ideal channel: IR-SIM has no other
    hits, into = (readings.ranges, readings.points, readings.labels), (pool.x, pool.y, pool.owner, pool.truth)
    N, S = robots.pose.shape[0], est.shape[0]
    for st in range(S):
        m = share(hits, st, plan.pooled, into)
        if objects.slots:
            objects, m = segment(
                pool, m, st, est[st] if plan.detects else leader[:2], plan.segmenter, objects
            )
        if plan.detects:
            first, last = (0, N) if S == 1 else (st, st + 1)
            beams = (robots.believed, plan.sensor, readings.ranges, first, last)
            rules = (plan.detector, plan.tracker, plan.box)
            stores = detect(
                st, rules, stores, state.particles, (pool.x, pool.y, m), beams, leader, (est, ell)
            )
    return stores, objects


def _carry(plan, state, stores, before, after) -> None:
    """The stores, estimates and particles ride on the leader's motion over the step, as IR-SIM moved it."""
    motion = (after[0] - before[0], after[1] - before[1], wrap(after[2] - before[2]))
    ride(stores, state.particles, plan.tracker, (state.robots.est, state.robots.ell), motion)


def _context(env, sc: Scenario) -> dict:
    robots = list(env.robot_list)
    leader, followers = robots[0], robots[1:]
    flags = {leader._id: WITH_LEADER} | {f._id: WITH_ROBOT for f in followers}
    flags |= {o._id: WITH_OBSTACLE for o in env.obstacle_list}
    shapes = [sc.world.obstacles[q] for q in obstacle_order(sc.world)]
    return {
        "leader": leader,
        "followers": followers,
        "flags": flags,
        "side": sc.leader.side,
        "shapes": shapes,
    }


def simulate_irsim(scenario: Scenario) -> SimResult:
    """Run ``scenario`` in IR-SIM, this library's detection and controller in the loop.

    Returns a :class:`~formation_lib.simulation.SimResult` like
    :func:`formation_lib.simulation.simulate`'s, its leader and poses as IR-SIM moved them;
    the scenario must pass :func:`check_expressible`. Headless, no rendering, IR-SIM's log
    at errors only.
    """
    sc = check_expressible(scenario)
    from .run_plan import new_run, world_of

    leader = leader_motion(sc)
    node = nodes_of(sc, leader)
    guesses = guesses_of(sc)
    plan = plan_run(sc, leader, node, guesses)
    plan = plan._replace(track=plan.track._replace(leader_pose=np.empty_like(leader.pose)))  # IR-SIM's
    state, stores, objects, log = new_run(plan)
    track, robots, pool = plan.track, state.robots, state.pool
    rules = (track, plan.follower, plan.avoider, plan.wheels, plan.detects, plan.pooled, plan.locator)
    T, world = track.leader_pose.shape[0], world_of(plan)
    with irsim_environment(irsim_world(sc, leader)) as env:
        ctx = _context(env, sc)
        for k in range(T):
            _observe(env, k, plan, state, ctx)
            if plan.senses:
                stores, objects = _detect(k, plan, state, stores, objects, track.leader_pose[k])
            counts = (pool.seen, pool.wrong, stores.gathered, state.inbox.heard)
            hits = (state.readings.ranges, state.readings.points, state.readings.labels)
            control(k, rules, robots, (counts, hits), state.selection, world, objects, log)
            if k == T - 1:
                break
            actions = [np.array([[track.leader_v[k]], [track.leader_omega[k]]])]
            actions += [np.array([[log[k, i]["v"]], [log[k, i]["omega"]]]) for i in range(sc.n_robots)]
            env.step(actions)
            if plan.detects:
                _carry(plan, state, stores, track.leader_pose[k], ctx["leader"].state[:3, 0])
    detected = Detected.from_loop(objects, len(plan.guess)) if objects.slots else None
    return SimResult(
        scenario=sc, t=leader.t, leader=track.leader_pose, guess=guesses, log=as_log(log), detected=detected
    )


def irsim_version() -> str:
    """IR-SIM's version here."""
    return str(_irsim().__version__)


__all__ = [
    "INSTALL",
    "check_expressible",
    "irsim_available",
    "irsim_environment",
    "irsim_version",
    "irsim_world",
    "scan_points",
    "simulate_irsim",
]
