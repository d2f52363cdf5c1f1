import numpy as np
import pytest

from formation_lib.kinematics import arc_displacement, to_local, to_world, unicycle_step, wrap_angle


def euler(pose, v, w, dt, substeps):
    x, y, th = pose
    h = dt / substeps
    for _ in range(substeps):
        x, y, th = x + v * np.cos(th) * h, y + v * np.sin(th) * h, th + w * h
    return np.array([x, y, th])


@pytest.mark.parametrize("w", [0.0, 1e-9, 0.3, -2.0, 25.0])
def test_exact_arc_matches_fine_euler(w):
    pose = np.array([0.3, -0.2, 1.1])
    exact = unicycle_step(pose, 0.4, w, 0.01)
    ref = euler(pose, 0.4, w, 0.01, 20000)
    assert np.allclose(exact[:2], ref[:2], atol=1e-8)
    assert np.isclose(wrap_angle(exact[2] - ref[2]), 0.0, atol=1e-9)


def test_full_circle_returns_home():
    pose = np.array([1.0, 2.0, 0.5])
    w = 2 * np.pi / 1.0
    p = pose
    for _ in range(100):
        p = unicycle_step(p, 0.3, w, 0.01)
    assert np.allclose(p[:2], pose[:2], atol=1e-12)


@pytest.mark.parametrize("half_turn", [0.5e-6, 0.999e-6, 1.001e-6, 1e-3])
def test_small_turn_series_matches_the_arc(half_turn):
    # either side of the switch to the series (a half turn of 1e-6 rad per step)
    th, v, dt = 0.2, 0.4, 0.01
    w = 2 * half_turn / dt
    dx, dy, _ = arc_displacement(th, v, w, dt)
    assert np.isclose(dx, v / w * (np.sin(th + w * dt) - np.sin(th)), rtol=1e-8, atol=0)
    assert np.isclose(dy, -v / w * (np.cos(th + w * dt) - np.cos(th)), rtol=1e-8, atol=0)


def test_wrap_angle_range():
    x = np.linspace(-20, 20, 1001)
    w = wrap_angle(x)
    assert np.all(w >= -np.pi) and np.all(w < np.pi)
    assert np.allclose(np.cos(w), np.cos(x)) and np.allclose(np.sin(w), np.sin(x))


def test_local_world_round_trip():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(20, 2))
    pose = np.array([0.7, -1.3, 2.5])
    assert np.allclose(to_world(to_local(pts, pose), pose), pts)
    # the robot's heading is the local x axis
    ahead = to_local(pose[:2] + [np.cos(pose[2]), np.sin(pose[2])], pose)
    assert np.allclose(ahead, [1.0, 0.0])
