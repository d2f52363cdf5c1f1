"""The closed loop of sections II-V, sample by sample, in the order of the paper's Fig. 2.

At every sample each follower

1. **senses**: casts its beams against the leader's body (and the obstacles) and turns the
   hits into common-frame points (:func:`formation_lib.sensing.sense`);
2. **shares** its points with the robots that pool them (``cooperative`` mode;
   :func:`formation_lib.detection.share`);
3. **segments** them into the leader's and obstacle objects, in a world with obstacles
   (:func:`formation_lib.segmentation.segment`; in an empty world every point is the leader's);
4. **detects** the leader: the centre of the enclosing ellipse of its store
   (:func:`formation_lib.detection.store_add`, ``store_ellipse``), or the truth in ``exact`` mode; until
   ``n_data >= 3``, its initial guess carried along with the leader's known motion;
5. **selects** the controller, attraction or the limit-cycle avoidance of a detected
   obstacle (:func:`formation_lib.avoidance.select_controller`);
6. **controls**: places its secondary target with eq. (1) in its local frame and applies
   eqs. (14)-(19) for ``(v, omega)`` (:mod:`formation_lib.controller`);
7. **limits** the commands to what its drive delivers (:func:`formation_lib.drives.limit`);
8. **records** the sample into the :class:`Log`;

and then everything **advances**: the followers along the exact arc of eq. (2) held over the
sample, the leader, and every store of points carried with the leader's known motion.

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

from .avoidance import ATTRACTION, AVOIDANCE, Selection, select_controller
from .bodies import overlaps
from .controller import setpoint, speed, turn_rate
from .detection import Pool, carry_estimate, count_readings, share, store_add, store_carry, store_ellipse
from .drives import limit
from .geometry import H, K
from .jit import kernel
from .kinematics import arc, local_point, world_point, wrap
from .segmentation import segment
from .sensing import Readings, sense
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


#: [bytes] most memory the log of one run may take. choice: 4 GiB, a few long runs side by
#: side on a machine of a few tens of GiB.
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


class State(NamedTuple):
    """What the loop carries from one sample to the next, allocated once for a run (:func:`new_state`)."""

    pose: np.ndarray  # (N, 3) the followers' world poses
    est: np.ndarray  # (S, 2) each store's estimate of the leader's position
    ell: np.ndarray  # (S, 5) and the ellipse behind it, NaN before the first detection
    sp: np.ndarray  # (N,) the set-point of the sample, eq. (14) (theta_tilde, eq. 18)
    sp_prev: np.ndarray  # (N,) and of the last one, for eq. (19); NaN after a switch
    vcmd: np.ndarray  # (N,) the commands delivered [m/s]
    wcmd: np.ndarray  # (N,) [rad/s]
    w_prev: np.ndarray  # (N,) the last sample's
    touching: np.ndarray  # (N,) int8 overlap flags, bodies
    gap: np.ndarray  # (N,) [m] clearance to the nearest obstacle (ground truth)
    readings: Readings  # the sample's readings
    pool: Pool  # the points of a store group, and per-robot counts
    selection: Selection  # what the action selection remembers


@kernel
def closed_loop(plan, state, stores, objects, rng, log):  # noqa: C901, one kernel, see below
    """Run the loop of Fig. 2 over the leader's samples, writing ``log``.

    ``plan`` is the run's :class:`~formation_lib.run_plan.RunPlan`, ``state`` its
    :class:`State`, ``stores`` the leader's point stores (one per estimate) and ``objects``
    the obstacle objects (:class:`~formation_lib.segmentation.Objects`); ``rng`` is the
    source of range noise. Returns the stores and objects as they end (they may have grown).

    The phases are kernels of their modules, called once a sample; what a robot does in a
    sample is written here, with scalar kernels only. A kernel that takes records counts the
    references of every array in them at each call, so per-robot phases taking the state
    would cost more than the arithmetic of the sample (why this is one function).
    """
    track, f, sel, pool, readings = plan.track, plan.follower, state.selection, state.pool, state.readings
    pose, est, ell, sp_prev, w_prev = state.pose, state.est, state.ell, state.sp_prev, state.w_prev
    T, N, S = track.leader_pose.shape[0], pose.shape[0], est.shape[0]
    gains = (f.v_max, f.sigma)
    hits = (readings.ranges, readings.points, readings.labels)
    for k in range(T):
        lx, ly, lth = track.leader_pose[k, 0], track.leader_pose[k, 1], track.leader_pose[k, 2]
        overlaps(pose, f.radius, track.leader_pose[k], plan.box, plan.obstacles, state.touching, state.gap)
        if plan.senses:  # sense, share, segment, detect
            sense(pose, track.leader_pose[k], plan.box, plan.sensor, plan.obstacles, rng, readings)
            count_readings(readings.ranges, readings.labels, (pool.seen, pool.wrong), objects.struck)
            for st in range(S):
                m = share(hits, st, plan.pooled, (pool.x, pool.y, pool.owner, pool.truth))
                if objects.slots:
                    centre = est[st] if plan.detects else track.leader_pose[k, :2]
                    objects, m = segment(pool, m, st, centre, plan.segmenter, objects)
                if plan.detects:
                    dt_ = plan.detector
                    stores, due = store_add(
                        stores, st, pool.x, pool.y, m, dt_.current, dt_.keep_all, dt_.min_points
                    )
                    if due:
                        store_ellipse(stores, st, dt_.method, dt_.eps, ell[st])
                        est[st, 0], est[st, 1] = ell[st, H], ell[st, K]
        for i in range(N):
            st = 0 if plan.pooled else i
            ex, ey = (est[st, 0], est[st, 1]) if plan.detects else (lx, ly)
            rx, ry, th = pose[i, 0], pose[i, 1], pose[i, 2]
            vs, beta = track.node_v[k, i], track.node_beta[k, i]
            v, spi, sat, tx, ty = attraction((rx, ry, th), (ex, ey, lth), (vs, beta, f.D[i], f.phi[i]), gains)
            applied = ATTRACTION
            if objects.slots:  # select: the hierarchical action selection of section III
                node = world_point(tx, ty, rx, ry, th)  # the secondary target in the world
                applied, heading, v = select_controller(
                    i, (rx, ry, th), node, (v, vs), objects, st, plan.avoider, sel
                )
                if applied == AVOIDANCE:
                    spi, sat = wrap(heading - th), False
                if applied != sel.controller[i]:
                    sp_prev[i] = np.nan  # a new controller: no feed-forward from the other's set-point
                sel.controller[i] = applied
            w = turn_rate(spi, sp_prev[i], w_prev[i], f.dt, f.k_p)
            v, w, limited = limit(plan.wheels, v, w, applied == AVOIDANCE)
            state.sp[i], state.vcmd[i], state.wcmd[i] = spi, v, w
            gx, gy = node_position(lx, ly, lth, f.D[i], f.phi[i])  # record: the true node, for the log
            log.pose[k, i, 0], log.pose[k, i, 1], log.pose[k, i, 2] = rx, ry, th
            log.target[k, i, 0], log.target[k, i, 1] = gx, gy
            log.estimate[k, i, 0], log.estimate[k, i, 1] = ex, ey
            log.d_S[k, i] = math.hypot(gx - rx, gy - ry)
            log.e_theta[k, i] = wrap(th - (lth + beta))
            log.theta_tilde[k, i], log.v[k, i], log.omega[k, i] = spi, v, w
            for q in range(5):
                log.ellipse[k, i, q] = ell[st, q] if plan.detects else np.nan
                log.cycle[k, i, q] = sel.cycle[i, q]
            log.n_points[k, i] = stores.gathered[st] if plan.detects else 0
            log.saturated[k, i], log.limited[k, i] = sat, limited
            log.source[k, i] = estimate_source(plan.detects, ell[st, H])
            log.hits[k, i], log.mislabelled[k, i] = pool.seen[i], pool.wrong[i]
            log.collision[k, i], log.clearance[k, i] = state.touching[i], state.gap[i]
            log.controller[k, i] = applied
            log.spin[k, i] = int(sel.spin[i]) if applied == AVOIDANCE else 0
        if k == T - 1:
            break
        for i in range(N):  # advance: the robots along their arcs, eq. (2), then the data
            dx, dy, dth = arc(pose[i, 2], state.vcmd[i], state.wcmd[i], f.dt)
            pose[i, 0], pose[i, 1], pose[i, 2] = pose[i, 0] + dx, pose[i, 1] + dy, wrap(pose[i, 2] + dth)
            sp_prev[i], w_prev[i] = state.sp[i], state.wcmd[i]
        if plan.detects:  # the data and the estimates ride on the leader's known motion
            dx, dy, dth = arc(lth, track.leader_v[k], track.leader_omega[k], f.dt)
            for st in range(S):
                store_carry(stores, st, (est[st, 0], est[st, 1]), dx, dy, dth)
                carry_estimate(est[st], ell[st], dx, dy, dth)
    return stores, objects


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
