"""A Bayesian cooperative tracker of the leader, beside the heuristic ellipse: the paper's ref. [17].

The paper detects the leader with a heuristic, the centre of an ellipse enclosing every range
point seen. The alternative it cites but did not try (Santos and Lima, RoboCup 2009) is a
decentralised Bayesian estimate with particle filters. This module is that estimate, one
particle filter per point store (a robot's, or the group's when they pool):

* **State**: the leader's centre ``(x, y)``, and for the shape-agnostic version its extent.
* **Motion model**: the leader's known commands (the paper grants them). Between two samples
  every particle rides the leader's exact arc, as the stores of points do, without process
  noise (:func:`carry_particles`); the regularised resampling keeps the cloud diverse.
* **Measurement model**: the beam model of the robots' readings against each particle's body
  hypothesis. A hit (a point the store received, the leader's after segmentation) is likely
  when it lies near the hypothesis's boundary: Gaussian of standard deviation ``hit_std``
  (the sensor row's ``range_std`` with a floor and the range noise, :func:`tracker_of`),
  mixed with a uniform share :data:`OUTLIER` of hits no hypothesis explains. A beam the store
  reads at once (the robot's own, or every robot's under the paper's ideal sharing) says
  where the body is not: a hypothesis that beam would have met nearer than its reading
  (by ``3 hit_std``), or at all when it read nothing, is weighed by :data:`MISS`.
* **Fusion** goes through the same communication as the heuristic's points: a store weighs
  what reached it (:func:`formation_lib.detection.gather`); partners' points travel, their
  beams' free space does not.

Two body hypotheses, one row each of :data:`TRACKERS`:

* ``square``: the leader's known body (the box of ``LeaderParams.side``, turned by its known
  heading); the state is its centre. This knows more than the heuristic does.
* ``disc``: shape-agnostic, a disc of unknown radius ``r`` in ``[R_MIN, R_MAX]``, carried in
  the state, whose boundary is as uncertain as a body may be unround (:data:`ROUNDNESS`);
  the fair comparison with the ellipse, which knows no shape either.

The prior is uniform over the disc of radius ``GUESS_RADIUS`` about the store's initial guess
(where the documented guesses put the truth). The estimate is the particles' weighted mean,
reported once the store has ``min_points`` points (as the heuristic's first detection); the
logged "ellipse" of a tracker is the posterior's two-sigma ellipse about it. The cloud is
resampled (systematic) when its effective size falls below half the particles. Particles
and their draws come from ``default_rng([seed, TRACK_STREAM])``, apart from the range noise,
so a run with the tracker senses what the same run with the heuristic senses.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .bodies import box_distance
from .geometry import ANGLE, A, B, H, K
from .jit import kernel
from .kinematics import rotate_into
from .sensing import beam_range, circle_range

#: The trackers, in the order of their codes: none (the heuristic ellipse, the paper), the
#: known square and the shape-agnostic disc.
TRACKERS = ("none", "square", "disc")
#: Second word of the seed of the particles' generator: ``default_rng([seed, TRACK_STREAM])``.
TRACK_STREAM = 4
#: Particles a store's filter carries by default. choice: 128. Over 30 random starts of the
#: paper's cooperative run, the square's median formation error is flat from 32 to 512
#: particles (1.5-2.3 mm ideal, 44-50 mm Khepera III) and the disc's falls to 128 (ideal
#: sensor 26, 8.7, 8.0, 7.3 mm at 32, 64, 128, 256); a run then costs about 5x the heuristic's.
PARTICLES = 128
#: Most particles a filter may carry (its arrays are allocated per store for the whole run).
MAX_PARTICLES = 100_000
#: [m] floor of a hit's standard deviation. choice: 2 mm, for what the model leaves out (the
#: points of earlier samples are carried about an estimated centre; a pose error).
HIT_FLOOR = 0.002
#: [-] share of hits no body hypothesis explains (outliers, another body). choice: 5 %.
OUTLIER = 0.05
#: [-] probability that a beam that would meet the body reads nothing or farther. choice: 0.2,
#: a real sensor's reading fades below its threshold at the end of its range.
MISS = 0.2
#: [m] the shape-agnostic disc's radius lies in [R_MIN, R_MAX]. choice: from a 1 cm target to
#: one of 20 cm, beyond the paper's 13 cm square's circumradius (9.2 cm).
R_MIN, R_MAX = 0.01, 0.2
#: [-] resample when the effective number of particles falls below this share of them.
RESAMPLE_BELOW = 0.5
LOG_MISS = math.log(MISS)
#: [-] how far from round the shape-agnostic disc lets a body be: a hit's deviation about a
#: disc of radius r is ``hit_std + ROUNDNESS r``. choice: 0.2, a body within a fifth of its
#: radius of round (a square is within 0.41 of its circumradius, 0.3 of a disc between its
#: in- and circumcircle). Over 20 random starts of the paper's run the disc's median formation
#: error (worse robot, ideal sensor, cooperative / separate) is 21 / 36 mm at 0, 5.4 / 11 at
#: 0.1, 5.7 / 11 at 0.2, 6.0 / 13 at 0.3; with the Khepera III's sensor 20-23 mm cooperative
#: at every value. Without it the corners of a square are outliers and pull the disc off.
ROUNDNESS = 0.2
#: [m] least standard deviation of the resampling's kernel. choice: 0.5 mm. Without process
#: noise a cloud resampled onto one particle has no spread left to regularise with and stays
#: where it collapsed (15 mm off on the paper's run with 64 particles); the floor lets the
#: data pull it back, at a jitter of the estimate of a few hundredths of a mm.
KERNEL_FLOOR = 0.0005


class Tracker(NamedTuple):
    """The tracker, as the loop takes it (built once by :func:`tracker_of`)."""

    active: bool  # a particle filter estimates the leader (not the heuristic ellipse)
    disc: bool  # the shape-agnostic hypothesis: a disc of unknown radius
    hit_std: float  # [m] a hit's standard deviation about the body's boundary
    roundness: float  # [-] the disc's: a hit's deviation grows by this times its radius
    reach: float  # [m] no beam meets a hypothesis whose centre is farther from its origin, per axis
    sure: float  # [m] a beam reads a body it meets within this range: its free space
    particles: int  # a store's cloud
    seed: int  # the scenario's: the particles' stream is default_rng([seed, TRACK_STREAM])


class Particles(NamedTuple):
    """Every store's particle cloud, allocated once a run (:func:`new_particles`)."""

    x: np.ndarray  # (S, P) [m] the leader's centre
    y: np.ndarray
    r: np.ndarray  # (S, P) [m] the disc's radius (the shape-agnostic tracker)
    logw: np.ndarray  # (S, P) log-weights, up to a constant
    scratch: np.ndarray  # (4, P)
    rays: np.ndarray  # (N m, 5) the beams a store reads at once, scratch (:func:`cast`)
    rng: object  # numpy.random.Generator, its own stream


def tracker_of(detection, sensor_row, sensors, box, seed: int) -> Tracker:
    """The :class:`Tracker` of ``detection`` (a ``DetectionParams``) for robots whose sensors are
    ``sensors`` (a ``SensorParams``) of model ``sensor_row`` (a ``SensorModel``), following a
    leader of body ``box``, in a run of ``seed``."""
    if detection.tracker == "none":
        return Tracker(False, False, 1.0, 0.0, 0.0, 0.0, 0, int(seed))
    hit_std = math.sqrt(HIT_FLOOR**2 + sensor_row.range_std**2 + sensors.noise_std**2)
    body = max(R_MAX, math.hypot(box.half_x, box.half_y))
    sure = min(float(sensors.max_range), sensor_row.sure_range)
    disc, count = detection.tracker == "disc", int(detection.particles)
    return Tracker(True, disc, hit_std, ROUNDNESS if disc else 0.0, sure + body, sure, count, int(seed))


def new_particles(tracker: Tracker, guesses: np.ndarray, spread: float, beams: int) -> Particles:
    """The prior clouds of every store (``guesses`` (S, 2), each store's initial guess): the
    tracker's particles uniform in the disc of radius ``spread`` about it, radii uniform in
    [R_MIN, R_MAX] for the disc; no particle (P = 0) without a tracker. ``beams``: the group's,
    N m."""
    stores = guesses.shape[0]
    count = tracker.particles if tracker.active else 0
    rng = np.random.default_rng([tracker.seed, TRACK_STREAM])
    rho = spread * np.sqrt(rng.random((stores, count)))
    ang = rng.uniform(0.0, 2.0 * math.pi, (stores, count))
    r = rng.uniform(R_MIN, R_MAX, (stores, count))
    return Particles(
        np.ascontiguousarray(guesses[:, :1] + rho * np.cos(ang)),
        np.ascontiguousarray(guesses[:, 1:] + rho * np.sin(ang)),
        r, np.zeros((stores, count)), np.empty((4, count)), np.empty((beams if count else 0, 5)), rng,
    )  # fmt: skip


@kernel
def body_range(ray, centre, frame, box, tracker, max_range):
    """Range along ``ray`` = (ox, oy, ux, uy) to a hypothesis of centre ``centre`` = (x, y, r):
    the leader's box turned by ``frame`` = (cos, sin) of its heading, or the disc of radius r
    (the beam kernels of :mod:`formation_lib.sensing`); NaN if it misses within ``max_range``."""
    ox, oy, ux, uy = ray
    cx, cy, r = centre
    if tracker.disc:
        return circle_range(ox, oy, ux, uy, cx, cy, r, max_range)
    return beam_range(ox, oy, ux, uy, (cx, cy, frame[0], frame[1]), box, max_range)


@kernel
def boundary_distance(px, py, centre, frame, box, disc):
    """Distance [m] from the point ``(px, py)`` to the boundary of a hypothesis (see :func:`body_range`)."""
    cx, cy, r = centre
    if disc:
        return abs(math.hypot(px - cx, py - cy) - r)
    qx, qy = rotate_into(px - cx, py - cy, frame[0], frame[1])
    return abs(box_distance(qx, qy, box.half_x, box.half_y))


@kernel
def hit_weight(hits, centre, frame, box, tracker, levels):
    """Log-likelihood of the store's hits ``hits`` = (x, y, m) under one hypothesis: for each,
    the larger of the Gaussian's and the outliers' (``levels`` = their logs at the mode), the
    mixture of the two to within log 2 and without a transcendental function a hit."""
    hx, hy, m = hits
    gauss, outlier = levels
    s = tracker.hit_std
    if tracker.disc:  # a disc's boundary is as uncertain as the body is unround
        s += tracker.roundness * centre[2]
        gauss = math.log((1.0 - OUTLIER) / (s * math.sqrt(2.0 * math.pi)))
    scale = 1.0 / s
    total = 0.0
    for q in range(m):
        d = boundary_distance(hx[q], hy[q], centre, frame, box, tracker.disc) * scale
        total += max(gauss - 0.5 * d * d, outlier)
    return total


@kernel
def free_weight(rays, n, centre, frame, box, tracker):
    """Log-likelihood of the free space of the ``n`` beams the store reads at once (rows of
    ``rays``: origin, direction and reading, NaN for none) under one hypothesis: ``log MISS``
    for every beam that would have met it within the sensor's sure range and short of its
    reading by ``3 hit_std``."""
    cx, cy = centre[0], centre[1]
    total = 0.0
    for q in range(n):
        ox, oy = rays[q, 0], rays[q, 1]
        if abs(ox - cx) > tracker.reach or abs(oy - cy) > tracker.reach:
            continue  # the beam cannot reach the hypothesis
        t = body_range((ox, oy, rays[q, 2], rays[q, 3]), centre, frame, box, tracker, tracker.sure)
        if not math.isnan(t) and (math.isnan(rays[q, 4]) or t < rays[q, 4] - 3.0 * tracker.hit_std):
            total += LOG_MISS
    return total


@kernel
def cast(beams, rays):
    """The beams the store reads at once into the rows of ``rays`` (origin, direction, reading)
    from where each robot believes it is; how many. ``beams`` = (believed poses
    (N, 3), sensor, ranges (N, m), first, last): robots ``first..last-1``'s."""
    believed, sensor, ranges, first, last = beams
    n = 0
    for i in range(first, last):
        for j in range(ranges.shape[1]):
            ang = believed[i, 2] + sensor.directions[j]
            ux, uy = math.cos(ang), math.sin(ang)
            rays[n, 0], rays[n, 1] = believed[i, 0] + sensor.radius * ux, believed[i, 1] + sensor.radius * uy
            rays[n, 2], rays[n, 3], rays[n, 4] = ux, uy, ranges[i, j]
            n += 1
    return n


@kernel
def resample(parts, st, tracker):
    """Systematic resampling of store ``st``'s cloud, from its normalised weights in
    ``scratch[0]``, every weight equal after; then each copy moved by a Gaussian kernel of the
    cloud's own spread (the regularised filter: Silverman's bandwidth, ``P^(-1/6)`` times the
    standard deviation along each axis in two dimensions, at least :data:`KERNEL_FLOOR`), so
    that the copies of one particle part and the cloud keeps its size."""
    x, y, r, logw, ws, rng = parts.x[st], parts.y[st], parts.r[st], parts.logw[st], parts.scratch, parts.rng
    P = x.shape[0]
    spread = (0.0, 0.0, 0.0)  # the weighted standard deviations of x, y, r
    for axis in range(3):
        v = x if axis == 0 else (y if axis == 1 else r)
        mean = var = 0.0
        for p in range(P):
            mean += ws[0, p] * v[p]
        for p in range(P):
            var += ws[0, p] * (v[p] - mean) ** 2
        spread = (spread[0], spread[1], math.sqrt(var)) if axis == 2 else spread
        spread = (spread[0], math.sqrt(var), spread[2]) if axis == 1 else spread
        spread = (math.sqrt(var), spread[1], spread[2]) if axis == 0 else spread
    h = P ** (-1.0 / 6.0)
    spread = (max(spread[0], KERNEL_FLOOR), max(spread[1], KERNEL_FLOOR), max(spread[2], KERNEL_FLOOR))
    u = rng.random() / P
    acc = ws[0, 0]
    q = 0
    for p in range(P):
        while u > acc and q < P - 1:
            q += 1
            acc += ws[0, q]
        ws[1, p], ws[2, p], ws[3, p] = x[q], y[q], r[q]
        u += 1.0 / P
    for p in range(P):
        x[p] = ws[1, p] + h * spread[0] * rng.standard_normal()
        y[p] = ws[2, p] + h * spread[1] * rng.standard_normal()
        if tracker.disc:
            r[p] = min(max(ws[3, p] + h * spread[2] * rng.standard_normal(), R_MIN), R_MAX)
        logw[p] = 0.0


@kernel
def posterior(parts, st, out):
    """The weighted mean of store ``st``'s cloud and its two-sigma ellipse into ``out``
    (h, k, a, b, angle), from the normalised weights in ``scratch[0]``."""
    x, y, w = parts.x[st], parts.y[st], parts.scratch[0]
    mx = my = 0.0
    for p in range(x.shape[0]):
        mx += w[p] * x[p]
        my += w[p] * y[p]
    sxx = syy = sxy = 0.0
    for p in range(x.shape[0]):
        dx, dy = x[p] - mx, y[p] - my
        sxx += w[p] * dx * dx
        syy += w[p] * dy * dy
        sxy += w[p] * dx * dy
    half, mean = 0.5 * (sxx - syy), 0.5 * (sxx + syy)
    root = math.hypot(half, sxy)
    out[H], out[K] = mx, my
    out[A] = 2.0 * math.sqrt(max(mean + root, 0.0))
    out[B] = 2.0 * math.sqrt(max(mean - root, 0.0))
    out[ANGLE] = (0.5 * math.atan2(sxy, half) + 0.5 * np.pi) % np.pi - 0.5 * np.pi


@kernel
def track(st, tracker, parts, hits, beams, frame, box):
    """The tracker's "detect" phase for store ``st``: weigh every particle by the sample's
    ``hits`` = (x, y, m) and the free space of ``beams`` (:func:`cast`, :func:`free_weight`)
    under the leader's known heading ``frame`` = (cos, sin), normalise the weights into
    ``scratch[0]`` and resample when the cloud has thinned."""
    x, y, r, logw, ws = parts.x[st], parts.y[st], parts.r[st], parts.logw[st], parts.scratch
    P = x.shape[0]
    n = cast(beams, parts.rays)
    s = tracker.hit_std
    levels = (
        math.log((1.0 - OUTLIER) / (s * math.sqrt(2.0 * math.pi))),
        math.log(OUTLIER / beams[1].max_range),
    )
    top = -np.inf
    for p in range(P):
        centre = (x[p], y[p], r[p])
        logw[p] += hit_weight(hits, centre, frame, box, tracker, levels)
        logw[p] += free_weight(parts.rays, n, centre, frame, box, tracker)
        top = max(top, logw[p])
    total = 0.0
    for p in range(P):
        ws[0, p] = math.exp(logw[p] - top)
        total += ws[0, p]
    square = 0.0
    for p in range(P):
        ws[0, p] /= total
        logw[p] -= top  # the largest log-weight 0: no drift towards underflow
        square += ws[0, p] * ws[0, p]
    if 1.0 / square < RESAMPLE_BELOW * P:
        resample(parts, st, tracker)
        for p in range(P):
            ws[0, p] = 1.0 / P


@kernel
def carry_particles(parts, st, dx, dy):
    """Store ``st``'s cloud rides the leader's known displacement ``(dx, dy)`` over one sample.

    choice: no process noise. The leader's motion is known exactly (the paper grants its
    commands), so a particle's offset from the leader is constant; what keeps the cloud
    diverse is the resampling's kernel (:func:`resample`), in proportion to its spread. A
    roughening of 0.1 mm a sample made the estimate random-walk along the face the robots see
    (1 to 5 mm over the paper's last 6 s) and the formation error 4x the heuristic's."""
    x, y = parts.x[st], parts.y[st]
    for p in range(x.shape[0]):
        x[p] += dx
        y[p] += dy
