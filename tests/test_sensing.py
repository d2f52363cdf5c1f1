import numpy as np

from formation_lib.sensing import cast_rays, corrupt_ranges


def test_beam_straight_at_the_square():
    pose = np.array([[-0.3, 0.0, 0.0]])
    pts, rng = cast_rays(pose, 0.065, [0.0, np.pi / 2], 0.30, np.array([0.0, 0.0, 0.0]), 0.13)
    # rim at x = -0.235, face at x = -0.065
    assert np.isclose(rng[0, 0], 0.17)
    assert np.allclose(pts[0, 0], [-0.065, 0.0])
    assert np.isnan(rng[0, 1]) and np.isnan(pts[0, 1]).all()


def test_range_limit_and_rotated_square():
    pose = np.array([[-0.5, 0.0, 0.0]])
    _, far = cast_rays(pose, 0.065, [0.0], 0.30, np.array([0.0, 0.0, 0.0]), 0.13)
    assert np.isnan(far[0, 0])  # 0.37 m away
    # a square turned 45 deg shows its corner at half the diagonal
    _, rng = cast_rays(
        np.array([[-0.3, 0.0, 0.0]]), 0.065, [0.0], 0.30, np.array([0.0, 0.0, np.pi / 4]), 0.13
    )
    assert np.isclose(rng[0, 0], 0.235 - 0.13 / np.sqrt(2))


def test_hits_lie_on_the_boundary():
    rs = np.random.default_rng(0)
    poses = np.column_stack([rs.uniform(-0.4, 0.4, 50), rs.uniform(-0.4, 0.4, 50), rs.uniform(-3, 3, 50)])
    poses = poses[np.hypot(poses[:, 0], poses[:, 1]) > 0.2]
    lp = np.array([0.0, 0.0, 0.3])
    pts, _ = cast_rays(poses, 0.065, np.deg2rad([-75, -45, -15, 15, 45, 75]), 0.3, lp, 0.13)
    p = pts.reshape(-1, 2)
    p = p[np.isfinite(p).all(axis=1)]
    c, s = np.cos(lp[2]), np.sin(lp[2])
    local = np.column_stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]])
    assert len(p) > 10
    assert np.allclose(np.abs(local).max(axis=1), 0.065)


def test_noise_is_seeded_and_outliers_replace_readings():
    r = np.array([[0.1, np.nan, 0.2]])
    a = corrupt_ranges(r, 0.3, np.random.default_rng(5), 0.01, 0.0)
    b = corrupt_ranges(r, 0.3, np.random.default_rng(5), 0.01, 0.0)
    assert np.array_equal(a, b, equal_nan=True)
    assert np.isnan(a[0, 1]) and not np.allclose(a[0, [0, 2]], [0.1, 0.2])
    out = corrupt_ranges(np.full((1000, 1), np.nan), 0.3, np.random.default_rng(1), 0.0, 1.0)
    assert np.all((out >= 0) & (out <= 0.3))
