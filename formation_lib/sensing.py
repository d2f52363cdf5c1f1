"""Infrared range sensing of the leader's square body, section V and Fig. 5.

Each robot carries sensors on the rim of its round body (radius R_R); sensor ``j`` looks
along ``alpha_j`` relative to the robot's heading and reports the distance along its beam to
the first point of the leader's square within ``max_range`` of the rim. As in the paper the
readings are noiseless and free of outliers. A hit becomes a point in the common (world)
frame through the robot's own pose, the paper's "general frame such as GPS system".

Beyond the paper (its future work), readings can carry Gaussian range noise and outliers,
drawn from an explicit ``numpy.random.Generator``; see :func:`corrupt`. And instead of the
ideal beam, a follower can carry a real Khepera III's infrared sensors (sensor model
``"khepera3"``): each exact range becomes a noisy intensity reading that the robot inverts
to a range, :func:`formation_lib.infrared.measure`.

Beyond the paper (its future work, a cluttered world), the beams also hit static obstacles
(:mod:`formation_lib.world`: circles and convex polygons): each beam reports the nearest body
it meets, leader or obstacle. The readings say nothing of what they hit; the simulator keeps
the ground truth (``labels``: -1 nothing, 0 the leader, 1 + q obstacle q, -2 a spurious
outlier where the beam met nothing) to score the robots' segmentation, never to help it.

The kernels (:func:`beam_range`, :func:`circle_range`, :func:`polygon_range`,
:func:`corrupt`, :func:`sense`) are what the closed loop runs; :func:`cast_rays` and
:func:`corrupt_ranges` validate their input and call them.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import _validate as check
from .bodies import Box, Obstacles
from .infrared import measure
from .jit import kernel
from .kinematics import rotate_into

_PARALLEL = 1e-15  # a beam direction component below this is parallel to the body's side


@kernel
def beam_range(ox, oy, ux, uy, frame, box, max_range):
    """Range along one beam from ``(ox, oy)`` in direction ``(ux, uy)`` to the leader's body.

    The body is the box ``[-half_x, half_x] x [-half_y, half_y]`` (``box``) of the leader's own
    frame ``frame = (lx, ly, c, s)``: its centre, turned by the angle of cosine ``c`` and sine
    ``s``; the slab test runs in that frame. Returns the distance [m] to the first point of
    the body within ``max_range``, 0 if the beam starts inside it (a collision), NaN if it
    sees nothing.
    """
    lx, ly, c, s = frame
    half_x, half_y = box
    px, py = rotate_into(ox - lx, oy - ly, c, s)
    dx, dy = rotate_into(ux, uy, c, s)
    t_near = -np.inf
    t_far = np.inf
    for axis in range(2):
        p = px if axis == 0 else py
        d = dx if axis == 0 else dy
        h = half_x if axis == 0 else half_y
        if abs(d) < _PARALLEL:
            if abs(p) <= h:
                lo, hi = -np.inf, np.inf
            else:
                lo, hi = np.inf, -np.inf
        else:
            t1 = (-h - p) / d
            t2 = (h - p) / d
            lo, hi = min(t1, t2), max(t1, t2)
        t_near = max(t_near, lo)
        t_far = min(t_far, hi)
    t_hit = max(t_near, 0.0)
    if t_near <= t_far and t_far >= 0.0 and t_hit <= max_range:
        return t_hit
    return np.nan


@kernel
def circle_range(ox, oy, ux, uy, cx, cy, r, max_range):
    """Range along the beam from ``(ox, oy)``, unit direction ``(ux, uy)``, to the circle of
    centre ``(cx, cy)`` and radius ``r``: 0 if the beam starts inside, NaN beyond ``max_range``."""
    qx, qy = ox - cx, oy - cy
    c = qx * qx + qy * qy - r * r
    if c <= 0.0:
        return 0.0
    b = qx * ux + qy * uy  # |o + t u - c|^2 = r^2: t^2 + 2 b t + c = 0
    disc = b * b - c
    if b >= 0.0 or disc < 0.0:
        return np.nan
    t = c / (-b + math.sqrt(disc))  # the nearer root, without cancellation
    return t if t <= max_range else np.nan


@kernel
def polygon_range(ox, oy, ux, uy, poly, n, max_range):
    """Range along the beam from ``(ox, oy)``, unit direction ``(ux, uy)``, to the convex polygon
    of the first ``n`` rows of ``poly`` (counter-clockwise): the Cyrus-Beck clip of the ray by
    the sides' half-planes. 0 if the beam starts inside, NaN if it misses within ``max_range``."""
    t_near = 0.0
    t_far = max_range
    for e in range(n):
        ax, ay = poly[e, 0], poly[e, 1]
        bx, by = poly[(e + 1) % n, 0], poly[(e + 1) % n, 1]
        nx, ny = by - ay, -(bx - ax)  # outward normal of a counter-clockwise side
        num = (ox - ax) * nx + (oy - ay) * ny  # > 0: the origin is outside this side
        den = ux * nx + uy * ny
        if abs(den) < _PARALLEL:
            if num > 0.0:
                return np.nan
            continue
        t = -num / den
        if den < 0.0:
            t_near = max(t_near, t)  # entering
        else:
            t_far = min(t_far, t)  # leaving
        if t_near > t_far:
            return np.nan
    return t_near


@kernel
def obstacle_range(ox, oy, ux, uy, obstacles, max_range):
    """The nearest obstacle (:class:`~formation_lib.bodies.Obstacles`) along one beam: ``(range,
    id)``, ``(NaN, -1)`` if none within ``max_range``. An obstacle whose bounding circle lies
    farther than ``max_range`` from the beam's origin is skipped."""
    best = np.nan
    which = -1
    circles, poly, poly_n, bounds = obstacles
    reach = max_range
    nc = circles.shape[0]
    for q in range(bounds.shape[0]):
        if math.hypot(bounds[q, 0] - ox, bounds[q, 1] - oy) > reach + bounds[q, 2]:
            continue
        if q < nc:
            t = circle_range(ox, oy, ux, uy, circles[q, 0], circles[q, 1], circles[q, 2], max_range)
        else:
            t = polygon_range(ox, oy, ux, uy, poly[q - nc], poly_n[q - nc], max_range)
        if not math.isnan(t) and (math.isnan(best) or t < best):
            best, which = t, q
    return best, which


@kernel
def corrupt(ranges, rng, max_range, noise_std, outlier_prob):
    """Range noise and outliers on exact readings ``ranges`` (any shape, NaN = nothing), in place.

    Each hit gets ``N(0, noise_std^2)`` added; a noisy range below 0 reads 0 and one beyond
    ``max_range`` is lost. Independently, each beam, hit or not, is an outlier with
    probability ``outlier_prob`` and then reports a range uniform in ``[0, max_range]`` (a
    reflection, cross-talk or a spurious return). The draws are made for every beam, all the
    Gaussian ones first, then the outlier draws, then the spurious ranges, so a run is
    reproducible from its seed.
    """
    r = ranges.reshape(-1)
    n = r.shape[0]
    gauss = np.empty(n)
    draw = np.empty(n)
    spurious = np.empty(n)
    for q in range(n):
        gauss[q] = rng.standard_normal()
    for q in range(n):
        draw[q] = rng.random()
    for q in range(n):
        spurious[q] = rng.random() * max_range
    for q in range(n):
        x = r[q]
        if not math.isnan(x):
            x = max(x + noise_std * gauss[q], 0.0)
            if not x <= max_range:
                x = np.nan
        r[q] = spurious[q] if draw[q] < outlier_prob else x


@kernel
def exact_reading(ranges, rng):
    """The paper's ideal beam: the exact range is the reading (draws nothing)."""
    return


class SensorModel(NamedTuple):
    """One range sensor model: how exact ranges become readings, and whether that draws noise."""

    kernel: object  # read(ranges, rng): exact ranges (NaN = nothing) to readings, in place
    draws: bool  # the readings are random: a reading may be lost, or made up
    description: str
    range_std: float = 0.0  # [m] a reading's standard deviation, as a tracker models it
    sure_range: float = math.inf  # [m] within it a beam reads a body it meets (a tracker's free space)


#: The range sensor models, one row each; the paper's ideal beam comes first. A row's
#: position is its code inside the compiled loop.
SENSOR_MODELS: dict[str, SensorModel] = {
    "ideal": SensorModel(exact_reading, False, "the paper's exact beam, up to max_range"),
    # range_std, choice: the calibrated table's range deviation at 0.1 m (6.4 mm), about the
    # distance of the paper's nodes from the leader; nearer readings are better, farther worse.
    # sure_range: 0.095 m, where 1 % of the readings of a body fall below the threshold
    # (infrared.THRESHOLD; 9 % at 0.1 m, half at 0.117 m)
    "khepera3": SensorModel(
        measure, True, "a Khepera III's calibrated infrared sensor, formation_lib.infrared", 0.0064, 0.095
    ),
}
_DRAWS = tuple(row.draws for row in SENSOR_MODELS.values())
#: Most rows the compiled dispatch of :func:`read` reads (a slot each, unused ones empty).
ROWS = 4
if len(SENSOR_MODELS) > ROWS:
    raise ValueError(f"SENSOR_MODELS has {len(SENSOR_MODELS)} rows; read dispatches at most ROWS = {ROWS}")
_S0, _S1, _S2, _S3 = tuple(row.kernel for row in SENSOR_MODELS.values()) + (exact_reading,) * (
    ROWS - len(SENSOR_MODELS)
)


class Sensor(NamedTuple):
    """The followers' range sensors, as the loop takes them (built once from ``SensorParams``)."""

    radius: float  # [m] R_R: the beams start on the rim
    directions: np.ndarray  # (m,) [rad] beam directions from the heading
    max_range: float  # [m] from the rim
    model: int  # the row of SENSOR_MODELS
    noise_std: float  # [m] Gaussian range noise, :func:`corrupt`
    outlier_prob: float  # [-] per beam and sample
    noisy: bool  # noise_std > 0 or outlier_prob > 0


class Readings(NamedTuple):
    """One sample's readings of every robot, (N, m) each; allocated once for a run."""

    ranges: np.ndarray  # (N, m) [m] from the rim, NaN where a beam sees nothing
    points: np.ndarray  # (N, m, 2) the hits in the common (world) frame
    labels: np.ndarray  # (N, m) what each beam hit, ground truth (module notes)
    ux: np.ndarray  # (N, m) the beams' directions in the world, scratch
    uy: np.ndarray


def new_readings(robots: int, beams: int) -> Readings:
    """Room for one sample's readings of ``robots`` robots with ``beams`` beams each."""
    shape = (robots, beams)
    return Readings(
        np.empty(shape),
        np.empty(shape + (2,)),
        np.empty(shape, dtype=np.int64),
        np.empty(shape),
        np.empty(shape),
    )


@kernel
def read(model, ranges, rng):
    """Exact ranges to the readings of sensor model ``model`` (its row of SENSOR_MODELS), in place.

    The slots are the rows, in order: direct calls (see :func:`formation_lib.enclosing.enclose`)."""
    if model == 0:
        _S0(ranges, rng)
    elif model == 1:
        _S1(ranges, rng)
    elif model == 2:
        _S2(ranges, rng)
    else:
        _S3(ranges, rng)


@kernel
def relabel(ranges, labels):
    """After random readings: a lost reading hit nothing, a made-up one is an outlier (-2)."""
    N, M = ranges.shape
    for i in range(N):
        for j in range(M):
            if math.isnan(ranges[i, j]):
                labels[i, j] = -1
            elif labels[i, j] == -1:
                labels[i, j] = -2  # a reading where the beam met nothing: an outlier


@kernel
def sense(poses, leader, box, sensor, obstacles, rng, out):
    """The "sense" phase: every robot's beams against the leader's body and the obstacles.

    Writes ``out`` (:class:`Readings`): ``ranges`` (N, m), the hits ``points`` (N, m, 2) and
    what each beam hit, ``labels`` (N, m) (ground truth, see the module notes). Sensor ``j``
    of robot ``i`` sits on the rim (radius R_R) at ``directions[j]`` from the heading and
    looks outwards; a hit is a world point, NaN where the beam sees nothing. The exact ranges
    pass through the sensor model's kernel (:data:`SENSOR_MODELS`; the paper's ideal beam
    draws nothing, the Khepera III's one draw from ``rng`` per beam, in row order); with
    ``sensor.noisy`` the readings are then corrupted by :func:`corrupt` from the same ``rng``.
    A beam reports the nearest body it meets.
    """
    N, M = out.ranges.shape
    radius, max_range = sensor.radius, sensor.max_range
    reach = radius + max_range + box.half_x + box.half_y  # no beam of a robot farther away can touch
    lx, ly = leader[0], leader[1]
    c, s = math.cos(leader[2]), math.sin(leader[2])  # the leader's frame, once a sample
    # every array taken out of its record once: a record's member read in a loop is counted
    # in and out (atomically) at each read
    ux, uy, points, ranges, labels = out.ux, out.uy, out.points, out.ranges, out.labels
    directions, cluttered = sensor.directions, obstacles.bounds.shape[0] > 0
    for i in range(N):
        near = math.hypot(poses[i, 0] - lx, poses[i, 1] - ly) <= reach
        for j in range(M):
            ang = poses[i, 2] + directions[j]
            ux[i, j], uy[i, j] = math.cos(ang), math.sin(ang)
            ox, oy = poses[i, 0] + radius * ux[i, j], poses[i, 1] + radius * uy[i, j]  # on the rim
            points[i, j, 0], points[i, j, 1] = ox, oy
            ranges[i, j] = np.nan
            if near:
                ranges[i, j] = beam_range(ox, oy, ux[i, j], uy[i, j], (lx, ly, c, s), box, max_range)
            labels[i, j] = -1 if math.isnan(ranges[i, j]) else 0
            if cluttered:
                t, q = obstacle_range(ox, oy, ux[i, j], uy[i, j], obstacles, max_range)
                if q >= 0 and (math.isnan(ranges[i, j]) or t < ranges[i, j]):
                    ranges[i, j], labels[i, j] = t, 1 + q
    read(sensor.model, ranges, rng)
    if sensor.noisy:
        corrupt(ranges, rng, sensor.max_range, sensor.noise_std, sensor.outlier_prob)
    if _DRAWS[sensor.model] or sensor.noisy:  # a reading may have been lost, or made up
        relabel(ranges, labels)
    for i in range(N):
        for j in range(M):
            points[i, j, 0] = points[i, j, 0] + ranges[i, j] * ux[i, j]
            points[i, j, 1] = points[i, j, 1] + ranges[i, j] * uy[i, j]


def sensor_of(params, radius: float) -> Sensor:
    """The :class:`Sensor` record of ``params`` (a ``SensorParams``) on robots of ``radius`` [m]."""
    return Sensor(
        radius=float(radius),
        directions=np.ascontiguousarray(params.directions, dtype=float),
        max_range=float(params.max_range),
        model=list(SENSOR_MODELS).index(params.model),
        noise_std=float(params.noise_std),
        outlier_prob=float(params.outlier_prob),
        noisy=params.noise_std > 0.0 or params.outlier_prob > 0.0,
    )


def half_sides(side) -> tuple[float, float]:
    """Half the leader body's length and width [m] from ``side``: a square's side or (length, width)."""
    side = check.real_array("side", side)
    if side.shape not in ((), (2,)) or np.any(side <= 0.0):
        raise ValueError(f"side must be a length > 0 or (length, width) > 0 [m], got {side.tolist()!r}")
    hx, hy = 0.5 * np.broadcast_to(side, (2,))
    return float(hx), float(hy)


def obstacle_arrays(world=None) -> Obstacles:
    """The obstacles of ``world`` as the kernels take them, :class:`~formation_lib.bodies.Obstacles`.

    ``circles``, ``poly``, ``poly_n`` as :func:`formation_lib.world.pack` gives them, and
    ``bounds`` (obstacles, 3) the bounding circle (x, y, r) of each, in the same order (circles,
    then polygons). None: no obstacles (empty arrays).
    """
    from .world import World, pack

    arrays = pack(World() if world is None else check.instance("world", world, World))
    circles, poly, poly_n = arrays.circles, arrays.poly, arrays.poly_n
    bounds = np.empty((len(circles) + len(poly), 3))
    bounds[: len(circles)] = circles
    for q in range(len(poly)):
        v = poly[q, : poly_n[q]]
        centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
        bounds[len(circles) + q] = (*centre, np.hypot(*(v - centre).T).max())
    return Obstacles(circles, poly, poly_n, bounds)


def cast_rays(  # noqa: PLR0913, the public form of sense: the sensor's fields, then keyword options
    robot_poses,
    radius,
    directions,
    max_range,
    leader_pose,
    side,
    noise=None,
    *,
    model="ideal",
    rng=None,
    world=None,
    labels=False,
):
    """Cast every robot's beams against the leader's square and a world's obstacles (:func:`sense`).

    Parameters
    ----------
    robot_poses : array_like, shape (N, 3)
        World poses of the robots [m, m, rad].
    radius : float
        Robot body radius R_R [m]; beams start on the rim.
    directions : array_like, shape (m,)
        Beam directions relative to the heading [rad].
    max_range : float
        Largest range a sensor reports, measured from the rim [m].
    leader_pose : array_like, shape (3,)
        World pose of the square's centre [m, m, rad].
    side : float or (float, float)
        Side of the square [m], or ``(length, width)`` of a rectangular body, length along the
        leader's heading (used by the enclosing-methods study for an elongated leader).
    noise : tuple (rng, noise_std, outlier_prob), optional
        Corrupt the ranges with :func:`corrupt`; None: noiseless, as in the paper.
    model : str
        Sensor model, one of :data:`~formation_lib.parameters.SENSOR_MODELS`: ``"ideal"``, the
        paper's exact beam, or ``"khepera3"``, the Khepera III's infrared sensor
        (:mod:`formation_lib.infrared`), whose ``max_range`` is the ray's geometric cut-off.
    rng : numpy.random.Generator, optional
        Source of the ``"khepera3"`` model's noise; if ``noise`` is given too, it must be the
        same generator, which then draws the model's noise first, as in the closed loop.
    world : formation_lib.world.World, optional
        Static obstacles the beams hit too (the nearest body counts); None: none, as in the paper.
    labels : bool
        Also return what each beam hit (ground truth): -1 nothing, 0 the leader, 1 + q the
        q-th obstacle in :func:`formation_lib.world.pack`'s order, -2 an outlier.

    Returns
    -------
    points : ndarray, shape (N, m, 2)
        World coordinates of the hits; NaN where a beam sees nothing.
    ranges : ndarray, shape (N, m)
        Range from the rim [m] (for ``"khepera3"``, the range the robot infers); NaN where a
        beam sees nothing.
    hit : ndarray of int, shape (N, m)
        Only with ``labels=True``: what each beam hit.
    """
    poses = check.real_array("robot_poses", robot_poses, shape=(None, 3), what="(N, 3)")
    radius = check.non_negative("radius", radius)
    directions = check.real_array("directions", directions, shape=(None,), what="(m,)")
    max_range = check.positive("max_range", max_range)
    leader_pose = check.real_array("leader_pose", leader_pose, shape=(3,), what="(3,) = (x, y, theta)")
    hx, hy = half_sides(side)
    if noise is not None and (not isinstance(noise, tuple) or len(noise) != 3):
        raise ValueError("noise must be None or a tuple (rng, noise_std, outlier_prob)")
    code = list(SENSOR_MODELS).index(check.choice("model", model, tuple(SENSOR_MODELS)))
    if rng is not None:
        check.instance("rng", rng, np.random.Generator)
    if noise is None:
        std, prob = 0.0, 0.0
    else:
        if rng is not None and noise[0] is not rng:
            raise ValueError("rng and noise[0] must be the same generator (one stream draws both)")
        rng = check.instance("rng", noise[0], np.random.Generator)
        std = check.non_negative("noise_std", noise[1])
        prob = check.in_range("outlier_prob", noise[2], 0.0, 1.0)
    if rng is None:
        if _DRAWS[code]:
            raise ValueError(f"model {model!r} needs rng, the numpy.random.Generator of its noise")
        rng = np.random.default_rng(0)  # drawn from by nothing
    check.flag("labels", labels)
    sensor = Sensor(radius, directions, max_range, code, std, prob, noise is not None)
    out = new_readings(len(poses), len(directions))
    sense(poses, leader_pose, Box(hx, hy), sensor, obstacle_arrays(world), rng, out)
    points, ranges, hit = out.points, out.ranges, out.labels
    return (points, ranges, hit) if labels else (points, ranges)


def corrupt_ranges(ranges, max_range, rng, noise_std, outlier_prob):
    """Exact readings (NaN = nothing seen) with range noise and outliers: :func:`corrupt` on a copy.

    Parameters
    ----------
    ranges : ndarray
        Exact ranges [m], NaN where a beam sees nothing.
    max_range : float
        Sensor range [m].
    rng : numpy.random.Generator
    noise_std : float
        Range noise [m].
    outlier_prob : float
        Outlier probability per beam and sample.
    """
    r = np.array(check.real_array("ranges", ranges, allow_nan=True), dtype=float)
    max_range = check.positive("max_range", max_range)
    check.instance("rng", rng, np.random.Generator)
    noise_std = check.non_negative("noise_std", noise_std)
    outlier_prob = check.in_range("outlier_prob", outlier_prob, 0.0, 1.0)
    corrupt(r, rng, max_range, noise_std, outlier_prob)
    return r
