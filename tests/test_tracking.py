"""The Bayesian tracker (formation_lib.tracking), the paper's ref. [17] beside the heuristic:
its kernels against independent computations, its runs' honesty and its bad input."""

import math

import numpy as np
import pytest

from formation_lib import scenarios, simulate
from formation_lib.bodies import Box, box_distance
from formation_lib.parameters import (
    CommunicationParams,
    DetectionParams,
    LocalisationParams,
)
from formation_lib.tracking import Particles, Tracker, boundary_distance, posterior, resample

SHORT = 10.0  # [s] both robots see the leader and the cloud narrows


def _run(mode="cooperative", tracker="square", duration=SHORT, **changes):
    sc = scenarios.paper(mode, duration=duration, **changes)
    return simulate(sc.replace(detection=DetectionParams(tracker=tracker, particles=64)), warn=False)


def _detection_error(r, last=0.2):
    """Each robot's distance from its estimate to the leader over the last ``last`` of the run [m]."""
    tail = slice(int((1.0 - last) * len(r.t)), None)
    return np.hypot(*(r.estimate[tail] - r.leader[tail, None, :2]).transpose(2, 0, 1))


def test_the_box_distance_is_the_distance_to_the_densely_sampled_boundary():
    # against the nearest of 40,000 points on the four sides, inside and outside
    rng = np.random.default_rng(0)
    hx, hy = 0.065, 0.04
    s = np.linspace(-1.0, 1.0, 10_001)
    side = np.concatenate(
        [np.column_stack([s * hx, np.full_like(s, y)]) for y in (-hy, hy)]
        + [np.column_stack([np.full_like(s, x), s * hy]) for x in (-hx, hx)]
    )
    for px, py in rng.uniform(-0.15, 0.15, (300, 2)):
        sampled = np.hypot(*(side - (px, py)).T).min()
        d = box_distance(px, py, hx, hy)
        inside = abs(px) < hx and abs(py) < hy
        assert (d < 0) == inside
        assert abs(abs(d) - sampled) < 1e-5


def test_a_hit_s_distance_to_a_turned_square_and_to_a_disc():
    box = Box(0.065, 0.065)
    th = 0.7
    frame = (math.cos(th), math.sin(th))
    # a point 1 cm beyond the middle of the face the heading points at
    px, py = (0.075 * frame[0], 0.075 * frame[1])
    assert abs(boundary_distance(px + 1.0, py + 2.0, (1.0, 2.0, 0.0), frame, box, False) - 0.01) < 1e-12
    assert abs(boundary_distance(1.03, 2.04, (1.0, 2.0, 0.08), frame, box, True) - 0.03) < 1e-12


def _cloud(P, seed=1):
    rng = np.random.default_rng(seed)
    x, y = rng.normal(0.3, 0.02, (1, P)), rng.normal(-0.1, 0.01, (1, P))
    r = rng.uniform(0.01, 0.2, (1, P))
    parts = Particles(x, y, r, np.zeros((1, P)), np.empty((4, P)), np.empty((0, 5)), rng)
    w = rng.random(P) ** 3
    parts.scratch[0] = w / w.sum()
    return parts


def test_the_posterior_is_the_weighted_mean_and_covariance():
    parts = _cloud(500)
    w = parts.scratch[0]
    out = np.empty(5)
    posterior(parts, 0, out)
    pts = np.column_stack([parts.x[0], parts.y[0]])
    mean = w @ pts
    cov = np.cov(pts.T, aweights=w, bias=True)
    vals, vecs = np.linalg.eigh(cov)
    np.testing.assert_allclose(out[:2], mean, rtol=0, atol=1e-15)
    np.testing.assert_allclose(out[2:4], 2.0 * np.sqrt(vals[::-1]), rtol=1e-9)
    major = vecs[:, 1]
    assert abs(abs(math.cos(out[4]) * major[0] + math.sin(out[4]) * major[1]) - 1.0) < 1e-9


def test_resampling_keeps_the_weighted_mean_and_spread_and_equalises_the_weights():
    P = 4000
    parts = _cloud(P, seed=2)
    w = parts.scratch[0].copy()
    mean, sd = w @ parts.x[0], math.sqrt(w @ (parts.x[0] - w @ parts.x[0]) ** 2)
    resample(parts, 0, Tracker(True, True, 0.002, 0.2, 0.5, 0.3, P, 0))
    assert not parts.logw.any()
    # systematic resampling is unbiased; the kernel adds P^(-1/3) of the variance (the cloud's
    # spread is well above the kernel's floor)
    assert abs(parts.x[0].mean() - mean) < 4.0 * sd / math.sqrt(P)
    assert abs(parts.x[0].std() / (sd * math.sqrt(1.0 + P ** (-1.0 / 3.0))) - 1.0) < 0.1
    assert parts.r.min() >= 0.01 and parts.r.max() <= 0.2


def test_the_pooled_square_tracker_finds_the_leader_and_the_robots_follow():
    # the paper's cooperative run: within 5 mm of the leader's centre over the last fifth, the
    # worse robot's formation error within 5 mm; the logged ellipse is the posterior's, of mm
    r = _run(duration=30.0)
    assert _detection_error(r).max() < 0.005
    assert max(r.steady_state_error()) < 0.005
    assert (r.source[-1] == 2).all()  # detection
    np.testing.assert_array_less(r.ellipse[-1, :, 2], 0.01)


def test_the_shape_agnostic_disc_is_biased_by_the_square_it_does_not_know():
    # a disc through the points of a flat face fits best with a large radius, its centre
    # beyond the face: on the paper's run it stays within the body's half-diagonal (9.2 cm)
    # of the centre, but off it by more than the square tracker
    disc, square = _run(tracker="disc", duration=30.0), _run(duration=30.0)
    assert _detection_error(disc).max() < 0.092
    assert np.median(_detection_error(disc)) > 2.0 * np.median(_detection_error(square))


def test_same_seed_same_run_and_another_seed_another_cloud():
    a, b, c = _run(seed=3), _run(seed=3), _run(seed=4)
    np.testing.assert_array_equal(a.estimate, b.estimate)
    assert not np.array_equal(a.estimate, c.estimate)


def test_a_channel_that_loses_everything_is_the_separate_tracker_bit_for_bit():
    # the tracker's fusion goes through the channel: what does not arrive is not weighed
    guess = ((0.02, -0.01), (0.02, -0.01))
    alone = _run("separate", initial_guess=guess)
    deaf = _run("cooperative", initial_guess=guess, communication=CommunicationParams("bernoulli", loss=1.0))
    np.testing.assert_array_equal(deaf.estimate, alone.estimate)
    pooled = _run(initial_guess=guess)
    assert not np.array_equal(pooled.estimate[:, 0], alone.estimate[:, 0])


def test_the_tracker_places_and_casts_from_the_believed_pose():
    # a bias b_i that does not drift shifts every point robot i places and every beam it casts
    # by b_i: its own estimate of the leader is shifted by b_i too (and its formation error
    # cancels it, the separate mode's advantage under a bias)
    biased = LocalisationParams("gps", bias=0.02, tau=1e6)
    r = _run("separate", duration=30.0, localisation=biased)
    b = r.pose_error[-1, :, :2]
    assert np.hypot(*b.T).min() > 0.005  # a bias the test can see
    shift = r.estimate[-1] - r.leader[-1, :2]
    np.testing.assert_array_less(np.hypot(*(shift - b).T), 0.006)
    assert max(r.steady_state_error()) < 0.02


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"tracker": "kalman"}, "tracker"),
        ({"tracker": "square", "particles": 0}, "particles"),
        ({"tracker": "square", "particles": 2.5}, "particles"),
        ({"tracker": "disc", "method": "mvee"}, "tracker"),
        ({"tracker": "disc", "memory": "current"}, "tracker"),
    ],
)
def test_bad_tracker_input_is_a_one_line_value_error(changes, name):
    with pytest.raises(ValueError, match=rf"^{name}\b") as err:
        DetectionParams(**changes)
    assert "\n" not in str(err.value)
