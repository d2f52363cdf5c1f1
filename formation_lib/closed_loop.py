"""The closed loop of sections II-V, sample by sample, in the order of the paper's Fig. 2.

At every sample each follower

1. **senses**: casts its beams against the leader's body (and the obstacles) and turns the
   hits into common-frame points (:func:`formation_lib.sensing.sense`);
2. **shares** its points with the robots that pool them (``cooperative`` mode), at once and
   without loss as in the paper (:func:`formation_lib.detection.share`) or through a channel
   with delay, losses and a message size (:mod:`formation_lib.communication`);
3. **segments** them into the leader's and obstacle objects, in a world with obstacles
   (:func:`formation_lib.segmentation.segment`; in an empty world every point is the leader's);
4. **detects** the leader (:func:`formation_lib.detection.detect`): the centre of the
   enclosing ellipse of its store, or the mean of a particle filter's cloud
   (:mod:`formation_lib.tracking`, the paper's ref. [17]), or the truth in ``exact`` mode; until
   ``n_data >= 3``, its initial guess carried along with the leader's known motion;
5. **selects** the controller, attraction or the limit-cycle avoidance of a detected
   obstacle (:func:`formation_lib.avoidance.select_controller`);
6. **controls**: places its secondary target with eq. (1) in its local frame and applies
   eqs. (14)-(19) for ``(v, omega)`` (:mod:`formation_lib.controller`);
7. **limits** the commands to what its drive delivers (:func:`formation_lib.drives.limit`),
   and in a world with obstacles **brakes** short of every point it knows ahead, its
   readings, those it **remembers** and its objects'
   (:func:`formation_lib.avoidance.braked_speed`, :func:`formation_lib.avoidance.remember`);
8. **records** the sample into the :class:`Log`;

and then everything **advances**: the followers along the exact arc of eq. (2) held over the
sample, the leader, and every store of points and particles carried with the leader's known
motion (:func:`formation_lib.detection.ride`).

Each phase is a kernel in the module named after its idea; each choice (enclosing method,
sensor model, drive, limit cycle) is a row of its module's registry. The loop's inputs are
one :class:`~formation_lib.run_plan.RunPlan` of named records built once from a
:class:`~formation_lib.parameters.Scenario`, its state is allocated once
(:class:`State`), and it writes every logged quantity into one preallocated :class:`Log`,
whose fields are listed once, in :data:`LOG_FIELDS`.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import NamedTuple

import numpy as np

from .avoidance import (
    ATTRACTION,
    AVOIDANCE,
    BRAKE_MARGIN,
    Selection,
    braked_speed,
    remember,
    select_controller,
    steer,
)
from .bodies import overlaps
from .communication import AGE, LOST, RECEIVED, SENT, Inbox
from .controller import setpoint, speed, turn_rate
from .detection import Pool, count_readings, detect, gather, ride, transmit
from .drives import limit
from .geometry import H
from .jit import kernel, phase
from .kinematics import arc, local_point, world_point, wrap
from .localisation import dead_reckon, locate, place
from .segmentation import segment
from .sensing import Readings, sense
from .tracking import Particles
from .virtual_structure import node_position

#: Every quantity the loop logs per sample and robot: name, the columns of its components in
#: a tidy frame, dtype and meaning. The single list behind :class:`Log`, the allocation, the
#: :class:`~formation_lib.simulation.SimResult` attributes and its frame.
LOG_FIELDS = (
    ("pose", ("x", "y", "theta"), float, "the followers' world poses [m, m, rad]"),
    (
        "pose_error",
        ("pose_error_x", "pose_error_y", "pose_error_theta"),
        float,
        "where each robot believes it is minus where it is (localisation; 0 under the truth) [m, m, rad]",
    ),
    ("target", ("target_x", "target_y"), float, "the true secondary targets, eq. (1) at the true leader [m]"),
    ("sent", ("sent",), np.int64, "points the robot sent its partners this sample (communication)"),
    ("received", ("received",), np.int64, "partners' points that reached it this sample"),
    ("lost", ("lost",), np.int64, "partners' points sent to it this sample and lost on the way"),
    (
        "age",
        ("age",),
        np.int64,
        "samples since the newest partner point it has was sensed; -1 before any",
    ),
    ("estimate", ("estimate_x", "estimate_y"), float, "each robot's estimate of the leader's position [m]"),
    ("d_S", ("d_S",), float, "distance error, robot to its true secondary target [m]"),
    ("e_theta", ("e_theta",), float, "orientation error, heading minus its node's heading, wrapped [rad]"),
    ("theta_tilde", ("theta_tilde",), float, "heading error to the set-point, eq. (18) [rad]"),
    ("v", ("v",), float, "linear velocity applied: eq. (16), then the wheel limits [m/s]"),
    ("omega", ("omega",), float, "angular velocity applied: eq. (17), then the wheel limits [rad/s]"),
    ("limited", ("limited",), np.bool_, "whether the wheel limits cut the command of eqs. (16)-(17)"),
    (
        "ellipse",
        ("ellipse_h", "ellipse_k", "ellipse_a", "ellipse_b", "ellipse_angle"),
        float,
        "(h, k, a, b, angle) of the ellipse the robot uses (a tracker's: its posterior's two-sigma "
        "ellipse); NaN before its first detection",
    ),
    ("n_points", ("n_points",), np.int64, "range points n_data behind that ellipse"),
    (
        "source",
        ("source",),
        np.int8,
        "where the leader estimate comes from, SOURCES: truth, guess, detection",
    ),
    (
        "hits",
        ("hits",),
        np.int64,
        "the robot's readings of the sample it took for the leader's (every reading in an empty world)",
    ),
    (
        "collision",
        ("collision",),
        np.int8,
        "overlaps of the robot's body, bit flags: 1 another robot, 2 the leader, 4 an obstacle",
    ),
    (
        "clearance",
        ("clearance",),
        float,
        "gap between the robot's body and the nearest obstacle, ground truth; inf without obstacles [m]",
    ),
    ("controller", ("controller",), np.int8, "the controller applied, avoidance.CONTROLLERS"),
    (
        "cycle",
        ("cycle_h", "cycle_k", "cycle_A", "cycle_B", "cycle_angle"),
        float,
        "(h, k, A, B, angle) of the limit cycle the robot follows; NaN under attraction",
    ),
    ("spin", ("spin",), np.int8, "direction m of that cycle: +1 clockwise, -1 counter-clockwise, 0 none"),
    (
        "mislabelled",
        ("mislabelled",),
        np.int64,
        "the robot's points of the sample its segmentation gave the wrong object class (scored, not used)",
    ),
    ("saturated", ("saturated",), np.bool_, "whether the set-point's arcsin argument was clipped, eq. (14)"),
)

#: Where a robot's estimate of the leader's position comes from (the logged ``source`` code):
#: the truth (exact mode only), its initial guess carried with the leader's known motion
#: (before its first detection), or the enclosing ellipse of range data.
SOURCES = ("truth", "guess", "detection")
TRUTH, GUESS, DETECTION = range(3)

#: The logged arrays of one run, each of shape (T, N) or (T, N, components).
Log = namedtuple("Log", [name for name, *_ in LOG_FIELDS])

#: The loop's log table: one record a sample and robot, a field for each of LOG_FIELDS. The
#: loop writes a row at a time (``log[k, i]``); :func:`as_log` gives its fields as a :class:`Log`.
LOG_DTYPE = np.dtype([(name, dtype, (len(c),) if len(c) > 1 else ()) for name, c, dtype, _ in LOG_FIELDS])


#: [bytes] most memory the log of one run may take. choice: 4 GiB, a few long runs side by
#: side on a machine of a few tens of GiB.
MAX_LOG_MEMORY = 4 << 30


def log_bytes(samples: int, robots: int) -> int:
    """Bytes of the :class:`Log` of ``samples`` samples of ``robots`` robots."""
    return samples * robots * LOG_DTYPE.itemsize


def check_log_size(samples: int, robots: int) -> None:
    """Raise unless the log of ``samples`` samples of ``robots`` robots fits in ``MAX_LOG_MEMORY``."""
    size = log_bytes(samples, robots)
    if size > MAX_LOG_MEMORY:
        raise ValueError(
            f"duration: the run would log {size / 2**30:.1f} GiB ({samples:,} samples of {robots} robots), "
            f"more than {MAX_LOG_MEMORY / 2**30:g} GiB; shorten it, raise dt or fly fewer robots"
        )


def new_log(samples: int, robots: int) -> np.ndarray:
    """An unfilled log table (``LOG_DTYPE``) for ``samples`` samples of ``robots`` robots
    (at most ``MAX_LOG_MEMORY``)."""
    check_log_size(samples, robots)
    return np.empty((samples, robots), dtype=LOG_DTYPE)


def as_log(table: np.ndarray) -> Log:
    """The fields of a log table as a :class:`Log` of arrays (views of the table)."""
    return Log(*(table[name] for name in Log._fields))


class Robots(NamedTuple):
    """What the followers carry from one sample to the next, allocated once for a run."""

    pose: np.ndarray  # (N, 3) the followers' world poses
    believed: np.ndarray  # (N, 3) where they believe they are: ``pose`` itself under the truth
    est: np.ndarray  # (S, 2) each store's estimate of the leader's position
    ell: np.ndarray  # (S, 5) and the ellipse behind it, NaN before the first detection
    sp_prev: np.ndarray  # (N,) the last sample's set-point, for eq. (19); NaN after a switch
    w_prev: np.ndarray  # (N,) the last sample's angular velocity [rad/s]
    touching: np.ndarray  # (N,) int8 overlap flags, bodies
    gap: np.ndarray  # (N,) [m] clearance to the nearest obstacle (ground truth)


class State(NamedTuple):
    """The loop's state, allocated once for a run (:func:`formation_lib.run_plan.new_run`)."""

    robots: Robots
    readings: Readings  # the sample's readings
    pool: Pool  # the points of a store group, and per-robot counts
    selection: Selection  # what the action selection remembers
    inbox: Inbox  # the messages under way, and what each robot heard
    particles: Particles  # every store's particle cloud (the tracker; none without)


@kernel
def closed_loop(plan, world, state, stores, objects, rng, log):
    """Run the loop of Fig. 2 over the leader's samples, writing the log table ``log``.

    ``plan`` is the run's :class:`~formation_lib.run_plan.RunPlan`; ``world`` its obstacles,
    or None in an empty world (:func:`~formation_lib.run_plan.world_of`: the phases of a
    cluttered world are then not even compiled); ``state`` its :class:`State`, ``stores`` the
    leader's point stores (one per estimate) and ``objects`` the obstacle objects
    (:class:`~formation_lib.segmentation.Objects`); ``rng`` is the source of range noise.
    Returns the stores and objects as they end (they may have grown).

    Every phase is a kernel of the module of its idea; those called once a sample or a store
    with the run's records are inlined into the driver (:func:`formation_lib.jit.phase`).
    """
    robots, readings, pool, sel = state.robots, state.readings, state.pool, state.selection
    # every record and array taken out once: an attribute read inside the loop counts references
    track, box, sensor, obstacles = plan.track, plan.box, plan.sensor, plan.obstacles
    pose, est, ell, touching, gap = robots.pose, robots.est, robots.ell, robots.touching, robots.gap
    dt, radius = plan.follower.dt, plan.follower.radius
    rules = (track, plan.follower, plan.avoider, plan.wheels, plan.detects, plan.pooled, plan.locator)
    detecting = (plan.detector, plan.tracker, box)
    hits, into = (readings.ranges, readings.points, readings.labels), (pool.x, pool.y, pool.owner, pool.truth)
    counts = (pool.seen, pool.wrong, stores.gathered, state.inbox.heard)  # they stay put when a store grows
    T, N, S = track.leader_pose.shape[0], pose.shape[0], est.shape[0]
    for k in range(T):
        leader = track.leader_pose[k]
        overlaps(pose, radius, leader, box, obstacles, touching, gap)
        if plan.locator.active:  # locate: where each robot believes it is
            locate(k, pose, robots.believed, plan.locator)
        if plan.senses:  # sense, share, segment, detect
            sense(pose, leader, box, sensor, obstacles, rng, readings)
            if plan.locator.active:  # the hits placed from the believed pose
                place(robots.believed, sensor, readings.ranges, readings.points)
            count_readings(readings.ranges, readings.labels, counts[:2], objects.struck)
            transmit(k, hits, plan.pooled, plan.messenger, state.inbox)  # send: to the partners
            for st in range(S):
                m = gather(k, st, hits, plan.pooled, plan.messenger, state.inbox, into)
                if world is not None:  # segment: in a world with obstacles
                    centre = est[st] if plan.detects else leader[:2]
                    objects, m = segment(pool, m, st, centre, plan.segmenter, objects)
                if plan.detects:
                    first, last = (0, N) if S == 1 else (st, st + 1)  # the beams it reads at once
                    beams = (robots.believed, sensor, readings.ranges, first, last)
                    stores = detect(
                        st,
                        detecting,
                        stores,
                        state.particles,
                        (into[0], into[1], m),
                        beams,
                        leader,
                        (est, ell),
                    )
        control(k, rules, robots, (counts, hits), sel, world, objects, log)  # select ... advance
        if plan.detects and k < T - 1:  # the data ride on the leader's known motion
            motion = arc(leader[2], track.leader_v[k], track.leader_omega[k], dt)
            ride(stores, state.particles, plan.tracker, (est, ell), motion)
    return stores, objects


@phase
def control(k, rules, robots, seen_now, sel, world, objects, log):
    """Phases 5 to 8 and the robots' advance, for every robot at sample ``k``.

    **select** the controller (attraction, or the limit cycle of a detected obstacle), apply
    it (**control**: eqs. (1), (14)-(19)), **limit** the command to the drive, **brake** short of
    what the robot knows ahead (in a world with obstacles), **record** the sample into row
    ``log[k, i]``, then **advance** the robot along its arc, eq. (2).
    Every decision is taken from where the robot believes it is (``robots.believed``), the
    ground truth recorded and the advance made from where it is.
    ``rules`` = (track, follower, avoider, wheels, detects, pooled, locator) of the run plan;
    ``seen_now`` = (counts, hits): the sample's (readings, mislabelled points, n_data of each
    store, what each robot heard), and its readings (ranges, points, labels); ``world`` the
    obstacles, None in an empty world (then select, remember, steer and brake are not compiled).
    """
    track, f, avoider, wheels, detects, _, locator = rules  # pooled: the stores say it (est)
    # every array taken out of its record once: an attribute read in the loop counts a reference
    pose, believed, est, ell, sp_prev, w_prev, touching, gap = robots
    node_v, node_beta, D, phi = track.node_v, track.node_beta, f.D, f.phi
    (seen, wrong, gathered, heard), (ranges, points, _) = seen_now
    controller, spin, cycle = sel.controller, sel.spin, sel.cycle
    lx, ly, lth = track.leader_pose[k, 0], track.leader_pose[k, 1], track.leader_pose[k, 2]
    guard = f.radius + BRAKE_MARGIN  # the brake's and the free headings' disc
    last = k == track.leader_pose.shape[0] - 1
    for i in range(pose.shape[0]):
        st = i if est.shape[0] == pose.shape[0] else 0  # its own store, or the group's one
        ex, ey = (est[st, 0], est[st, 1]) if detects else (lx, ly)
        x, y, th = believed[i, 0], believed[i, 1], believed[i, 2]
        vs, beta = node_v[k, i], node_beta[k, i]
        v, spi, sat, tx, ty = attraction(
            (x, y, th), (ex, ey, lth), (vs, beta, D[i], phi[i]), (f.v_max, f.sigma)
        )
        applied = ATTRACTION
        if world is not None:  # remember, then select: the hierarchical action selection of section III
            remember(i, (x, y, th), (ranges[i], points[i]), (ex, ey), avoider.gate, sel)
            # what it knows ahead, its readings and those it remembers (views): steer and brake read it
            known = (ranges[i], points[i], sel.near[i], sel.near_n[i])
            node = world_point(tx, ty, x, y, th)  # the secondary target in the world
            applied, heading, v = select_controller(i, (x, y, th), node, (v, vs), objects, st, avoider, sel)
            if applied == AVOIDANCE:
                spi, sat = wrap(heading - th), False
            if applied != controller[i]:
                sp_prev[i] = np.nan  # a new controller: no feed-forward from the other's set-point
            controller[i] = applied
            spi, restart = steer(i, (x, y, th), spi, known, objects, st, (guard, avoider.hysteresis), sel)
            if restart:
                sp_prev[i] = np.nan
        w = turn_rate(spi, sp_prev[i], w_prev[i], f.dt, f.k_p)
        v, w, limited = limit(wheels, v, w, spi, applied == AVOIDANCE)
        if world is not None:  # brake: short of every point the robot knows ahead
            v = braked_speed(v, (x, y, th), known, objects, st, guard)
        row = log[k, i]
        row["theta_tilde"], row["v"], row["omega"], row["saturated"], row["limited"] = spi, v, w, sat, limited
        row["controller"], row["spin"] = applied, int(spin[i]) if applied == AVOIDANCE else 0
        row["estimate"][0], row["estimate"][1] = ex, ey
        knows = (
            (ell[st, 0], ell[st, 1], ell[st, 2], ell[st, 3], ell[st, 4]),
            gathered[st],
            seen[i],
            wrong[i],
        )
        at = ((lx, ly, lth), beta, D[i], phi[i])
        px, py, pth = pose[i, 0], pose[i, 1], pose[i, 2]  # where it is
        row["pose_error"][0], row["pose_error"][1], row["pose_error"][2] = x - px, y - py, wrap(th - pth)
        row["sent"], row["received"] = heard[i, SENT], heard[i, RECEIVED]
        row["lost"], row["age"] = heard[i, LOST], heard[i, AGE]
        record(row, (px, py, pth), at, detects, knows, (touching[i], gap[i]), cycle[i])
        if not last:  # advance: along the exact arc of eq. (2) held over the sample
            dx, dy, dth = arc(pth, v, w, f.dt)
            pose[i, 0], pose[i, 1], pose[i, 2] = px + dx, py + dy, wrap(pth + dth)
            sp_prev[i], w_prev[i] = spi, w
            if locator.every > 1:  # and where it believes it went, between fixes (odometry)
                dead_reckon(k, i, believed, (v, w), locator, f.dt)


@kernel
def record(row, pose, node, detects, knows, bodies, cycle):
    """The "record" phase: a robot's sample, the ground truth and what it knows, into ``row``.

    ``pose`` (x, y, theta) of the robot; ``node`` = (the leader's pose, the node's heading
    relative to it, D_i, Phi_i); ``knows`` = (the ellipse of its store, that store's n_data,
    its readings of the leader and its mislabelled points of the sample); ``bodies`` = (its
    overlap flags, its clearance); ``cycle`` (5,) the limit cycle it follows (NaN under
    attraction).
    """
    rx, ry, th = pose
    leader, beta, D, phi = node
    ellipse, n_points, seen, wrong = knows
    gx, gy = node_position(leader[0], leader[1], leader[2], D, phi)  # the true node
    row["pose"][0], row["pose"][1], row["pose"][2] = rx, ry, th
    row["target"][0], row["target"][1] = gx, gy
    row["d_S"] = math.hypot(gx - rx, gy - ry)
    row["e_theta"] = wrap(th - (leader[2] + beta))
    for q in range(5):
        row["ellipse"][q] = ellipse[q] if detects else np.nan
        row["cycle"][q] = cycle[q]
    row["n_points"] = n_points if detects else 0
    row["source"] = estimate_source(detects, ellipse[H])
    row["hits"], row["mislabelled"] = seen, wrong
    row["collision"], row["clearance"] = bodies


@kernel
def estimate_source(detects, h):
    """Where a robot's leader estimate comes from, SOURCES: ``h`` is its ellipse's centre x."""
    if not detects:
        return TRUTH
    return GUESS if math.isnan(h) else DETECTION


@kernel
def attraction(robot, leader, node, gains):
    """The attraction to the dynamical target, eqs. (1), (14)-(16), in the robot's local frame.

    ``robot`` (x, y, theta) and ``leader`` (its estimated x, y and its heading) in the world;
    ``node`` = (v_S, beta, D_i, Phi_i): the node's speed and heading relative to the leader's
    and its place in the formation; ``gains`` = (v_max, sigma) of eq. (16). Returns
    ``(v, theta_SP, saturated)`` and the secondary target in the robot's frame.
    """
    rx, ry, th = robot
    ex, ey, lth = leader
    vs, beta, D, phi = node
    v_max, sigma = gains
    relx, rely = local_point(ex, ey, rx, ry, th)  # theta_i = 0
    rel_heading = wrap(lth - th)
    tx, ty = node_position(relx, rely, rel_heading, D, phi)
    v = speed(math.hypot(tx, ty), vs, v_max, sigma)
    spi, sat = setpoint(tx, ty, vs, rel_heading + beta, v)
    return v, spi, sat, tx, ty
