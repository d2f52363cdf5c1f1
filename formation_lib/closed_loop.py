"""The closed loop of sections II-V, sample by sample: sensing, detection, control, motion.

At every sample ``k`` (period ``dt``) each follower

1. casts its beams against the leader's body and turns the hits into common-frame points
   (not in ``exact`` mode), :func:`formation_lib.sensing.sense`;
2. updates its estimate of the leader's position: the true position (``exact``), the centre
   of the enclosing ellipse of its own points (``separate``) or of everybody's points pooled
   (``cooperative``), :mod:`formation_lib.detection`; until ``n_data >= 3``, its initial guess
   carried along with the leader's known motion;
3. places its secondary target with eq. (1) in its local frame, from that estimate and the
   leader's orientation; the target's speed and heading (eq. 1 differentiated,
   :mod:`formation_lib.virtual_structure`) follow from the leader's known commands alone and
   are computed for the whole run beforehand;
4. applies eqs. (14)-(19) for ``(v, omega)`` (:mod:`formation_lib.controller`), held over
   the sample (the exact arc of eq. 2, :mod:`formation_lib.kinematics`).

Then the leader moves, and every store of points is carried with the leader's known motion.

Beyond the paper, in a world with obstacles (``Scenario.world``) the beams hit obstacles too;
in step 2 the robots then segment their points into objects, keep the leader's for its
estimate and the rest as obstacles (:mod:`formation_lib.segmentation`), and in step 4 the
hierarchical action selection of section III chooses, per robot, between the attraction
controller and the elliptic limit-cycle avoidance of the obstacle ellipses they detected
(:mod:`formation_lib.avoidance`). In an empty world all this is skipped: the paper's loop.

The loop is one kernel, compiled or interpreted from the same source
(:mod:`formation_lib.jit`). Its parameters come in one named record, :class:`LoopParams`,
built once from a :class:`~formation_lib.parameters.Scenario` by :func:`loop_params`, and it
writes every logged quantity into one preallocated :class:`Log`, whose fields are listed
once, in :data:`LOG_FIELDS`.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import NamedTuple

import numpy as np

from .avoidance import (
    AVOIDANCE,
    avoided_cycle,
    continued_direction,
    cycle_axes,
    cycle_heading,
    direction,
    paced_speed,
    turning_speed,
)
from .bodies import overlaps
from .controller import setpoint, speed, turn_rate
from .detection import carry_estimate, store_add, store_carry, store_ellipse
from .enclosing import HULL_INVARIANT
from .jit import kernel
from .kinematics import arc, local_point, wheel_limits, world_point, wrap
from .parameters import CYCLES, DRIVES, METHODS, SENSOR_MODELS, Scenario
from .segmentation import MAX_OBJECTS, MAX_PARTS, add_to_objects, gap_clusters, mark_leader
from .sensing import half_sides, obstacle_arrays, sense
from .virtual_structure import node_position

#: Every quantity the loop logs per sample and robot: name, the columns of its components in
#: a tidy frame, dtype and meaning. The single list behind :class:`Log`, the allocation, the
#: :class:`~formation_lib.simulation.SimResult` attributes and its frame.
LOG_FIELDS = (
    ("pose", ("x", "y", "theta"), float, "the followers' world poses [m, m, rad]"),
    ("target", ("target_x", "target_y"), float, "the true secondary targets, eq. (1) at the true leader [m]"),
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
        "(h, k, a, b, angle) of the ellipse the robot uses; NaN before its first detection",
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


#: [bytes] most memory the log of one run may take: a sixth of this machine class's 24 GiB.
MAX_LOG_MEMORY = 4 << 30


def log_bytes(samples: int, robots: int) -> int:
    """Bytes of the :class:`Log` of ``samples`` samples of ``robots`` robots."""
    return samples * robots * sum(len(c) * np.dtype(d).itemsize for _, c, d, _ in LOG_FIELDS)


def check_log_size(samples: int, robots: int) -> None:
    """Raise unless the log of ``samples`` samples of ``robots`` robots fits in ``MAX_LOG_MEMORY``."""
    size = log_bytes(samples, robots)
    if size > MAX_LOG_MEMORY:
        raise ValueError(
            f"duration: the run would log {size / 2**30:.1f} GiB ({samples:,} samples of {robots} robots), "
            f"more than {MAX_LOG_MEMORY / 2**30:g} GiB; shorten it, raise dt or fly fewer robots"
        )


def new_log(samples: int, robots: int) -> Log:
    """An unfilled :class:`Log` for ``samples`` samples of ``robots`` robots (at most ``MAX_LOG_MEMORY``)."""
    check_log_size(samples, robots)
    shape = (samples, robots)
    return Log(*(np.empty(shape + ((len(c),) if len(c) > 1 else ()), dtype=d) for _, c, d, _ in LOG_FIELDS))


class LoopParams(NamedTuple):
    """Everything the loop needs of a scenario, in plain numbers and arrays, with units."""

    dt: float  # [s] sample time
    radius: float  # [m] R_R, the robots' body radius
    v_max: float  # [m/s] eq. (16)
    drive: int  # parameters.DRIVES code: 0 two wheels with a top speed, 1 the paper's unicycle
    wheel_base: float  # [m]
    wheel_speed_max: float  # [m/s]
    sigma: float  # [m] eq. (16)
    k_p: float  # [1/s] eq. (17)
    D: np.ndarray  # (N,) [m] node distances, eq. (1)
    phi: np.ndarray  # (N,) [rad] node angles, eq. (1)
    directions: np.ndarray  # (m,) [rad] beam directions from the heading
    max_range: float  # [m] from the rim
    sensor_model: int  # parameters.SENSOR_MODELS code
    noisy: bool  # whether readings carry noise or outliers
    noise_std: float  # [m]
    outlier_prob: float  # [-] per beam and sample
    half_length: float  # [m] half the leader's body along its heading
    half_width: float  # [m] and across it
    sensing: bool  # False in exact mode: the controllers get the true leader position
    pooled: bool  # cooperative mode: one store for all robots; else one store per robot
    current: bool  # memory="current": only the latest sample's points are kept
    keep_all: bool  # the enclosing method needs every point, not only the hull
    min_points: int  # n_data before the first detection
    eps: float  # [m] threshold of section IV-A
    method: int  # enclosing method code, parameters.METHODS
    obstacles: bool  # the world holds obstacles: segment the data, select between controllers
    circles: np.ndarray  # (C, 3) the world's circles, world.pack
    poly: np.ndarray  # (P, V, 2) its convex polygons, world.pack
    poly_n: np.ndarray  # (P,) their vertex counts
    bounds: np.ndarray  # (C + P, 3) bounding circles, sensing.obstacle_arrays
    gap: float  # [m] the segmentation's distance gap
    gate: float  # [m] the leader's clusters lie this close to its prediction
    many: bool  # "many" ellipses per object (every point kept) or one (the hull)
    circular: bool  # the circular limit cycle instead of the elliptic one
    clearance: float  # [m] R_R + margin: the cycle's semi-axes exceed the obstacle's by this
    influence: float  # [m] the ellipse of influence exceeds the cycle by this
    hysteresis: float  # [m] and by this more to leave avoidance
    mu: float  # [-] the cycle's pull to its orbit


def loop_params(scenario: Scenario) -> LoopParams:
    """The :class:`LoopParams` of ``scenario``; the detection mode is decoded here, once."""
    sc = scenario
    method = METHODS.index(sc.detection.method)
    circles, poly, poly_n, bounds = obstacle_arrays(sc.world)
    av = sc.avoidance
    return LoopParams(
        dt=float(sc.dt),
        radius=float(sc.robot.radius),
        v_max=float(sc.robot.v_max),
        drive=DRIVES.index(sc.robot.drive),
        wheel_base=float(sc.robot.wheel_base),
        wheel_speed_max=float(sc.robot.wheel_speed_max),
        sigma=float(sc.controller.sigma),
        k_p=float(sc.controller.k_p),
        D=np.asarray(sc.formation.D, dtype=float),
        phi=np.ascontiguousarray(sc.formation.phi, dtype=float),
        directions=np.ascontiguousarray(sc.sensors.directions, dtype=float),
        max_range=float(sc.sensors.max_range),
        sensor_model=SENSOR_MODELS.index(sc.sensors.model),
        noisy=sc.sensors.noise_std > 0.0 or sc.sensors.outlier_prob > 0.0,
        noise_std=float(sc.sensors.noise_std),
        outlier_prob=float(sc.sensors.outlier_prob),
        **dict(zip(("half_length", "half_width"), half_sides(sc.leader.side))),
        sensing=sc.mode != "exact",
        pooled=sc.mode == "cooperative",
        current=sc.detection.memory == "current",
        keep_all=not HULL_INVARIANT[method],
        min_points=int(sc.detection.min_points),
        eps=float(sc.detection.eps),
        method=method,
        obstacles=len(bounds) > 0,
        circles=circles,
        poly=poly,
        poly_n=poly_n,
        bounds=bounds,
        gap=float(av.gap),
        gate=float(av.gate),
        many=av.ellipses == "many",
        circular=CYCLES.index(av.cycle) == 1,
        clearance=float(sc.robot.radius + av.margin),
        influence=float(av.influence),
        hysteresis=float(av.hysteresis),
        mu=float(av.mu),
    )


def new_objects(params: LoopParams, stores: int):
    """The arrays the loop leaves its obstacle knowledge in: ``(ellipses, parts, struck)``.

    ``ellipses`` (stores, MAX_PARTS, 5) and ``parts`` (stores,) are the objects' ellipses at
    the end of the run, the object stores of store group ``g`` being
    ``stores + g * MAX_OBJECTS ...`` of the loop's store numbering (see :func:`closed_loop`);
    ``struck`` (obstacles,) counts the beams that hit each true obstacle (ground truth).
    """
    total = stores + (stores * MAX_OBJECTS if params.obstacles else 0)
    return (
        np.full((total, MAX_PARTS, 5), np.nan),
        np.zeros(total, dtype=np.int64),
        np.zeros(len(params.bounds), dtype=np.int64),
    )


@kernel
def closed_loop(p, leader_pose, leader_v, leader_omega, node_v, node_beta, pose0, guess, rng, log, objects):
    """Run the loop over the leader's samples, writing ``log``.

    Parameters
    ----------
    p : LoopParams
    leader_pose : (T, 3) the leader's true poses; ``leader_v``, ``leader_omega`` (T,) its
        commands, held from each sample to the next
    node_v, node_beta : (T, N) the nodes' speeds and headings relative to the leader's, from
        its commands (:func:`formation_lib.virtual_structure.node_track`)
    pose0 : (N, 3) the followers' initial poses
    guess : (stores, 2) each store's initial estimate of the leader's position
    rng : numpy.random.Generator, the source of range noise and outliers
    log : Log, filled in place
    objects : the obstacle knowledge left at the end, :func:`new_objects`; stores 0 .. S-1 are
        the leader's (one per estimate), and with obstacles S + g * MAX_OBJECTS + q is object
        q of store group g
    """
    T = leader_pose.shape[0]
    N = pose0.shape[0]
    M = p.directions.shape[0]
    S = guess.shape[0]

    pose = pose0.copy()
    est = guess.copy()
    ell = np.full((S, 5), np.nan)
    sp_prev = np.full(N, np.nan)
    w_prev = np.zeros(N)
    sp = np.empty(N)
    vcmd = np.empty(N)
    wcmd = np.empty(N)

    K = MAX_OBJECTS if p.obstacles else 0
    stores = S + S * K
    hx = np.empty((stores, 64))  # the stores, see detection.store_add
    hy = np.empty((stores, 64))
    hn = np.zeros(stores, dtype=np.int64)
    hs = np.zeros(stores, dtype=np.int64)
    npts = np.zeros(stores, dtype=np.int64)
    obj_ell, parts, struck = objects
    ws = np.empty((6, 64 + N * M))
    ranges = np.empty((N, M))
    hits = np.empty((N, M, 2))
    px = np.empty(N * M)
    py = np.empty(N * M)
    ebuf = np.empty(5)
    seen = np.zeros(N, dtype=np.int64)
    touching = np.zeros(N, dtype=np.int8)
    gap_now = np.empty(N)
    labels = np.empty((N, M), dtype=np.int64)
    owner = np.empty(N * M, dtype=np.int64)  # the robot behind each pooled point
    truth = np.empty(N * M, dtype=np.int64)  # what it really hit, to score the segmentation
    cluster = np.empty(N * M, dtype=np.int64)
    parent = np.empty(N * M, dtype=np.int64)
    theirs = np.empty(N * M, dtype=np.bool_)  # the leader's
    others = np.empty(N * M, dtype=np.bool_)
    wrong = np.zeros(N, dtype=np.int64)
    ctrl = np.zeros(N, dtype=np.int8)  # the controller each robot applied last
    spin = np.zeros(N)
    avoided = np.full((N, 2), -1, dtype=np.int64)  # the (store, part) of the cycle each robot follows
    beams = p.sensing or p.obstacles
    if not p.obstacles:  # an empty world: the obstacle fields are the same at every sample
        log.clearance[:] = np.inf
        log.controller[:] = 0
        log.cycle[:] = np.nan
        log.spin[:] = 0
        log.mislabelled[:] = 0

    for k in range(T):
        lx, ly, lth = leader_pose[k, 0], leader_pose[k, 1], leader_pose[k, 2]
        overlaps(
            pose, p.radius, leader_pose[k], p.half_length, p.half_width, p.circles, p.poly, p.poly_n,
            touching, gap_now,
        )  # fmt: skip
        if beams:
            sense(
                pose, p.radius, p.directions, p.max_range, leader_pose[k], p.half_length, p.half_width,
                p.sensor_model, p.noisy, rng, p.noise_std, p.outlier_prob, p.circles, p.poly, p.poly_n,
                p.bounds, ranges, hits, labels,
            )  # fmt: skip
            for i in range(N):
                seen[i] = 0
                wrong[i] = 0
                for j in range(M):
                    seen[i] += 0 if math.isnan(ranges[i, j]) else 1
                    if p.obstacles and labels[i, j] > 0:
                        struck[labels[i, j] - 1] += 1
            for st in range(S):
                m = 0
                for i in range(N):
                    if p.pooled or i == st:
                        for j in range(M):
                            if not math.isnan(ranges[i, j]):
                                px[m], py[m] = hits[i, j, 0], hits[i, j, 1]
                                if p.obstacles:
                                    owner[m], truth[m] = i, labels[i, j]
                                m += 1
                if p.obstacles and m > 0:
                    count = gap_clusters(px, py, m, p.gap, cluster, parent)
                    cx, cy = (est[st, 0], est[st, 1]) if p.sensing else (lx, ly)
                    mark_leader(px, py, m, cluster, count, cx, cy, p.gate, theirs)
                    for a in range(m):
                        others[a] = not theirs[a]
                        if (truth[a] == 0) != theirs[a] and truth[a] >= 0:
                            wrong[owner[a]] += 1
                        if not theirs[a]:
                            seen[owner[a]] -= 1  # a reading of an obstacle
                    hx, hy, ws, _ = add_to_objects(
                        S + st * K, hx, hy, hn, hs, npts, px, py, others, m, cluster, count, obj_ell,
                        parts, p.gap, p.many, p.eps, p.clearance, ws,
                    )  # fmt: skip
                    kept = 0  # the leader's points, for its estimate
                    for a in range(m):
                        if theirs[a]:
                            px[kept], py[kept] = px[a], py[a]
                            kept += 1
                    m = kept
                if not p.sensing:
                    continue
                hx, hy, ws, due = store_add(
                    st, hx, hy, hn, hs, npts, px, py, m, p.current, p.keep_all, p.min_points, ws
                )
                if due:
                    store_ellipse(st, hx, hy, hn, p.method, p.eps, ebuf, ws)
                    for q in range(5):
                        ell[st, q] = ebuf[q]
                    est[st, 0], est[st, 1] = ebuf[0], ebuf[1]

        for i in range(N):
            st = 0 if p.pooled else i
            ex, ey = (est[st, 0], est[st, 1]) if p.sensing else (lx, ly)
            rx, ry, th = pose[i, 0], pose[i, 1], pose[i, 2]
            # the leader and the node in the robot's local frame (theta_i = 0)
            relx, rely = local_point(ex, ey, rx, ry, th)
            rel_heading = wrap(lth - th)
            tx, ty = node_position(relx, rely, rel_heading, p.D[i], p.phi[i])
            vs, beta = node_v[k, i], node_beta[k, i]
            theta_s = rel_heading + beta
            v = speed(math.hypot(tx, ty), vs, p.v_max, p.sigma)
            spi, sat = setpoint(tx, ty, vs, theta_s, v)
            applied = 0
            if p.obstacles:  # the hierarchical action selection of section III
                for q in range(5):
                    log.cycle[k, i, q] = np.nan
                wx, wy = world_point(tx, ty, rx, ry, th)  # the secondary target in the world
                s_av, e_av = avoided_cycle(
                    rx, ry, wx, wy, obj_ell, parts, S + st * K, S + st * K + K, p.clearance, p.circular,
                    p.influence, p.hysteresis, ctrl[i] == AVOIDANCE,
                )  # fmt: skip
                if s_av >= 0:
                    applied = AVOIDANCE
                    h, kk, ang = obj_ell[s_av, e_av, 0], obj_ell[s_av, e_av, 1], obj_ell[s_av, e_av, 4]
                    A, B = cycle_axes(obj_ell[s_av, e_av, 2], obj_ell[s_av, e_av, 3], p.clearance, p.circular)
                    if ctrl[i] != AVOIDANCE:  # the direction is chosen on entry and kept
                        spin[i] = direction(rx, ry, wx, wy, h, kk)
                    elif s_av != avoided[i, 0] or e_av != avoided[i, 1]:  # another obstacle, on the way
                        spin[i] = continued_direction(rx, ry, th, h, kk, ang, A, B, p.mu)
                    avoided[i, 0], avoided[i, 1] = s_av, e_av
                    spi = wrap(cycle_heading(rx, ry, h, kk, ang, A, B, spin[i], p.mu) - th)
                    v = paced_speed(v, vs, wx, wy, h, kk, ang, A, B)
                    sat = False
                    log.cycle[k, i, 0], log.cycle[k, i, 1], log.cycle[k, i, 4] = h, kk, ang
                    log.cycle[k, i, 2], log.cycle[k, i, 3] = A, B
                if applied != ctrl[i]:
                    sp_prev[i] = np.nan  # a new controller: no feed-forward from the other's set-point
                ctrl[i] = applied
            w = turn_rate(spi, sp_prev[i], w_prev[i], p.dt, p.k_p)
            limited = False
            if p.drive == 0 and applied == AVOIDANCE:
                v = turning_speed(v, w, p.wheel_base, p.wheel_speed_max)
            if p.drive == 0:
                v, w, limited = wheel_limits(v, w, p.wheel_base, p.wheel_speed_max)
            sp[i], vcmd[i], wcmd[i] = spi, v, w

            gx, gy = node_position(lx, ly, lth, p.D[i], p.phi[i])  # the true node, for the log
            log.pose[k, i, 0], log.pose[k, i, 1], log.pose[k, i, 2] = rx, ry, th
            log.target[k, i, 0], log.target[k, i, 1] = gx, gy
            log.estimate[k, i, 0], log.estimate[k, i, 1] = ex, ey
            log.d_S[k, i] = math.hypot(gx - rx, gy - ry)
            log.e_theta[k, i] = wrap(th - (lth + beta))
            log.theta_tilde[k, i] = spi
            log.v[k, i] = v
            log.omega[k, i] = w
            for q in range(5):
                log.ellipse[k, i, q] = ell[st, q] if p.sensing else np.nan
            log.n_points[k, i] = npts[st] if p.sensing else 0
            log.saturated[k, i] = sat
            log.limited[k, i] = limited
            if not p.sensing:
                log.source[k, i] = TRUTH
            else:
                log.source[k, i] = GUESS if math.isnan(ell[st, 0]) else DETECTION
            log.hits[k, i] = seen[i] if beams else 0
            log.collision[k, i] = touching[i]
            if p.obstacles:  # else filled once, before the loop
                log.clearance[k, i] = gap_now[i]
                log.controller[k, i] = applied
                log.spin[k, i] = int(spin[i]) if applied == AVOIDANCE else 0
                log.mislabelled[k, i] = wrong[i]
        if k == T - 1:
            break

        for i in range(N):
            dx, dy, dth = arc(pose[i, 2], vcmd[i], wcmd[i], p.dt)
            pose[i, 0] = pose[i, 0] + dx
            pose[i, 1] = pose[i, 1] + dy
            pose[i, 2] = wrap(pose[i, 2] + dth)
            sp_prev[i] = sp[i]
            w_prev[i] = wcmd[i]
        if p.sensing:
            # the data and the estimates ride on the leader's known motion
            dx, dy, dth = arc(lth, leader_v[k], leader_omega[k], p.dt)
            for st in range(S):
                store_carry(st, hx, hy, hn, est[st, 0], est[st, 1], dx, dy, dth)
                carry_estimate(est[st], ell[st], dx, dy, dth)
