"""Where each robot believes it is (formation_lib.localisation): the paper's exact poses as the
default, bit for bit; a GPS-like fix and odometry between fixes; the points placed and the
robots steered from the believed pose."""

import math

import numpy as np
import pytest

from formation_lib import scenarios, simulate
from formation_lib.localisation import gauss_markov, place
from formation_lib.parameters import LocalisationParams
from formation_lib.sensing import sensor_of

SHORT = 8.0  # [s] long enough for the robots to close in on their nodes


def _run(mode, localisation=None, **changes):
    sc = scenarios.paper(mode, duration=changes.pop("duration", SHORT), **changes)
    if localisation is not None:
        sc = sc.replace(localisation=localisation)
    return simulate(sc, warn=False)


@pytest.mark.parametrize("mode", ["exact", "separate", "cooperative"])
@pytest.mark.parametrize("model", ["gps", "odometry"])
def test_a_localiser_without_error_is_the_truth_bit_for_bit(mode, model):
    # the believed pose then runs through its own array, the fixes and dead reckoning: with
    # every error zero it is the true pose to the last bit, and so is everything the robots did
    truth, zero = _run(mode), _run(mode, LocalisationParams(model))
    for name in ("pose", "estimate", "v", "omega", "d_S", "n_points"):
        np.testing.assert_array_equal(getattr(zero, name), getattr(truth, name), err_msg=name)
    assert not np.any(zero.pose_error) and not np.any(truth.pose_error)


def test_a_constant_bias_moves_a_robot_off_its_node_by_the_bias():
    # exact mode: the robots know the leader's true position but believe themselves shifted by
    # a bias b that does not drift (tau far beyond the run), so each settles where its
    # believed pose is on its node, at node - b: its distance error is |b| and its error
    # vector -b, to a few millimetres
    loc = LocalisationParams("gps", bias=0.03, tau=1e12)
    r = _run("exact", loc, duration=20.0)
    bias = r.pose_error[-1, :, :2]
    assert np.all(np.linalg.norm(bias, axis=1) > 0.005)  # the draw gave a bias worth testing
    off = r.pose[-1, :, :2] - r.target[-1]
    np.testing.assert_allclose(off, -bias, atol=0.004)
    np.testing.assert_allclose(
        r.pose_error[:, :, :2], np.broadcast_to(bias, r.pose_error[:, :, :2].shape), atol=1e-5
    )


def test_points_are_placed_with_the_believed_pose():
    # a hit seen from the true pose is placed by the rigid motion taking the true pose to the
    # believed one (written with complex numbers): b + e^{i (th_b - th)} (p - x)
    rng = np.random.default_rng(3)
    pose, believed = rng.uniform(-1, 1, (3, 3)), rng.uniform(-1, 1, (3, 3))
    sensor = scenarios.paper("cooperative").sensors
    s = sensor_of(sensor, 0.065)
    ranges = rng.uniform(0.0, 0.3, (3, 6))
    ranges[1, 2] = np.nan
    seen = np.empty((3, 6), dtype=complex)
    for i in range(3):
        u = np.exp(1j * (pose[i, 2] + s.directions))
        seen[i] = pose[i, 0] + 1j * pose[i, 1] + (s.radius + ranges[i]) * u
    want = (believed[:, :1] + 1j * believed[:, 1:2]) + np.exp(1j * (believed[:, 2:] - pose[:, 2:])) * (
        seen - (pose[:, :1] + 1j * pose[:, 1:2])
    )
    points = np.full((3, 6, 2), np.nan)
    place(believed, s, ranges, points)
    np.testing.assert_allclose(points[..., 0], np.where(np.isnan(ranges), np.nan, want.real), atol=1e-12)
    np.testing.assert_allclose(points[..., 1], np.where(np.isnan(ranges), np.nan, want.imag), atol=1e-12)


def test_the_bias_is_a_stationary_gauss_markov_process():
    # standard deviation and one-lag correlation exp(-dt / tau) of the law, over 200 series
    std, tau, dt = 0.02, 0.5, 0.01
    b = gauss_markov(np.random.default_rng(0), 2000, (200,), std, tau, dt)
    assert b[0].std() == pytest.approx(std, rel=0.15) and b[-1].std() == pytest.approx(std, rel=0.15)
    lag = np.mean(b[1:] * b[:-1]) / np.mean(b * b)
    assert lag == pytest.approx(math.exp(-dt / tau), abs=0.005)


def test_the_bias_is_its_recursion_from_the_same_draws_to_the_last_bit():
    # the filter is the recursion b[k+1] = a b[k] + sqrt(1 - a^2) std w[k+1], written out
    std, tau, dt = 0.01, 60.0, 0.01
    b = gauss_markov(np.random.default_rng(4), 500, (3, 2), std, tau, dt)
    w = np.random.default_rng(4).standard_normal((500, 3, 2))
    a = math.exp(-dt / tau)
    want = np.empty_like(w)
    want[0] = std * w[0]
    for k in range(1, 500):
        want[k] = a * want[k - 1] + math.sqrt(1.0 - a * a) * std * w[k]
    np.testing.assert_array_equal(b, want)


def test_odometry_drifts_between_fixes_and_a_fix_resets_it():
    # encoder noise integrated: the error just before a fix is larger than just after it
    loc = LocalisationParams("odometry", sigma=0.001, encoder=0.05, fix_rate=1.0)
    r = _run("exact", loc, duration=12.0)
    every = int(round(1.0 / (loc.fix_rate * 0.01)))
    err = np.linalg.norm(r.pose_error[:, :, :2], axis=2)
    fixes = np.arange(every, err.shape[0], every)
    before, after = err[fixes - 1], err[fixes]
    assert np.median(before) > 2.0 * np.median(after), (np.median(before), np.median(after))
    assert np.all(after < 0.01)  # a fix is within its own noise (10 sigma)


def test_cooperative_detection_worsens_with_the_pose_error():
    # the estimate of the leader is built from points placed with the believed pose: with a
    # 2 cm GPS bias the cooperative estimate ends farther from the truth than without
    truth = _run("cooperative", duration=20.0)
    biased = _run("cooperative", LocalisationParams("gps", bias=0.02, tau=1e12), duration=20.0)

    def miss(r):
        return np.linalg.norm(r.estimate[-1] - r.leader[-1, :2], axis=1).max()

    assert miss(biased) > miss(truth) + 0.003


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"model": "gps", "sigma": -0.1}, "sigma"),
        ({"model": "gps", "sigma_theta": -1.0}, "sigma_theta"),
        ({"model": "gps", "bias": float("nan")}, "bias"),
        ({"model": "gps", "tau": 0.0}, "tau"),
        ({"model": "odometry", "encoder": -1e-3}, "encoder"),
        ({"model": "odometry", "fix_rate": 0.0}, "fix_rate"),
        ({"model": "gnss"}, "model"),
        ({"model": "truth", "sigma": 0.01}, "truth"),
    ],
)
def test_bad_localisation_is_a_one_line_value_error(changes, name):
    with pytest.raises(ValueError) as err:
        LocalisationParams(**changes)
    assert name in str(err.value) and "\n" not in str(err.value)
