"""Infrared range sensing of the leader's square body, section V and Fig. 5.

Each robot carries sensors on the rim of its round body (radius R_R); sensor ``j`` looks
along ``alpha_j`` relative to the robot's heading and reports the distance along its beam to
the first point of the leader's square within ``max_range`` of the rim. As in the paper the
readings are noiseless and free of outliers. A hit becomes a point in the common (world)
frame through the robot's own pose, the paper's "general frame such as GPS system".

Beyond the paper (its future work), readings can carry Gaussian range noise and outliers,
drawn from an explicit ``numpy.random.Generator``; see :func:`corrupt_ranges`.
"""

from __future__ import annotations

import numpy as np

from . import _validate as check


def cast_rays(robot_poses, radius, directions, max_range, leader_pose, side, noise=None):
    """Cast every robot's beams against the leader's square.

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
        Corrupt the exact ranges with :func:`corrupt_ranges`; None: noiseless, as in the paper.

    Returns
    -------
    points : ndarray, shape (N, m, 2)
        World coordinates of the hits; NaN where a beam sees nothing.
    ranges : ndarray, shape (N, m)
        Range from the rim [m]; NaN where a beam sees nothing.
    """
    poses = check.real_array("robot_poses", robot_poses, shape=(None, 3), what="(N, 3)")
    radius = check.non_negative("radius", radius)
    directions = check.real_array("directions", directions, shape=(None,), what="(m,)")
    max_range = check.positive("max_range", max_range)
    leader_pose = check.real_array("leader_pose", leader_pose, shape=(3,), what="(3,) = (x, y, theta)")
    side = check.real_array("side", side)
    if side.shape not in ((), (2,)) or np.any(side <= 0.0):
        raise ValueError(f"side must be a length > 0 or (length, width) > 0 [m], got {side.tolist()!r}")
    if noise is not None and (not isinstance(noise, tuple) or len(noise) != 3):
        raise ValueError("noise must be None or a tuple (rng, noise_std, outlier_prob)")
    ang = poses[:, 2:3] + directions[None, :]  # (N, m)
    ux, uy = np.cos(ang), np.sin(ang)
    ox = poses[:, 0:1] + radius * ux
    oy = poses[:, 1:2] + radius * uy
    # Slab test in the body's own frame, where it is the box [-hx, hx] x [-hy, hy].
    lx, ly, lth = leader_pose
    c, s = np.cos(lth), np.sin(lth)
    px, py = c * (ox - lx) + s * (oy - ly), -s * (ox - lx) + c * (oy - ly)
    dx, dy = c * ux + s * uy, -s * ux + c * uy
    hx, hy = 0.5 * np.broadcast_to(np.asarray(side, dtype=float), (2,))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_near = np.full(px.shape, -np.inf)
        t_far = np.full(px.shape, np.inf)
        for p, d, h in ((px, dx, hx), (py, dy, hy)):
            parallel = np.abs(d) < 1e-15
            t1 = (-h - p) / np.where(parallel, 1.0, d)
            t2 = (h - p) / np.where(parallel, 1.0, d)
            lo = np.where(parallel, np.where(np.abs(p) <= h, -np.inf, np.inf), np.minimum(t1, t2))
            hi = np.where(parallel, np.where(np.abs(p) <= h, np.inf, -np.inf), np.maximum(t1, t2))
            t_near = np.maximum(t_near, lo)
            t_far = np.minimum(t_far, hi)
    # A beam starting inside the square (a collision) reports range 0.
    t_hit = np.maximum(t_near, 0.0)
    hit = (t_near <= t_far) & (t_far >= 0.0) & (t_hit <= max_range)
    ranges = np.where(hit, t_hit, np.nan)
    if noise is not None:
        ranges = corrupt_ranges(ranges, max_range, *noise)
    points = np.stack([ox + ranges * ux, oy + ranges * uy], axis=-1)
    return points, ranges


def corrupt_ranges(ranges, max_range, rng, noise_std, outlier_prob):
    """Add range noise and outliers to exact readings (NaN = nothing seen).

    Each hit gets ``N(0, noise_std^2)`` added; a noisy range below 0 reads 0 and one beyond
    ``max_range`` is lost. Independently, each beam, hit or not, is an outlier with
    probability ``outlier_prob`` and then reports a range uniform in ``[0, max_range]``
    (a reflection, cross-talk or a spurious return). Draws are made for every beam in a fixed
    order, so a run is reproducible from its seed.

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
    r = check.real_array("ranges", ranges, allow_nan=True)
    max_range = check.positive("max_range", max_range)
    check.instance("rng", rng, np.random.Generator)
    noise_std = check.non_negative("noise_std", noise_std)
    outlier_prob = check.in_range("outlier_prob", outlier_prob, 0.0, 1.0)
    gauss = rng.standard_normal(r.shape)
    draw = rng.random(r.shape)
    spurious = rng.random(r.shape) * max_range
    noisy = np.maximum(r + noise_std * gauss, 0.0)
    noisy = np.where(noisy <= max_range, noisy, np.nan)
    return np.where(draw < outlier_prob, spurious, noisy)
