"""The Khepera III's infrared sensor (formation_lib.infrared): its table, its inverse, its noise, its draws.

Tolerances: the inverse of a noiseless reading gives the range back to ``INVERSE_TOL`` = 1e-12 m
(both directions are linear interpolations of the same monotone table, so they differ only by
rounding); the noise statistics are checked over ``DRAWS`` readings each, where the sampling
error of a standard deviation is 0.5 % of it, against ``STD_TOL`` = 3 %.
"""

import os
import subprocess
import sys

import numpy as np
import pytest

from formation_lib import Scenario, SensorParams, infrared, jit, simulate
from formation_lib.parameters import SENSOR_MODELS, khepera3_sensors
from formation_lib.sensing import cast_rays
from formation_lib.studies.real_sensor import formation_at

INVERSE_TOL = 1e-12  # [m]
DRAWS = 20_000
STD_TOL = 0.03  # [-] relative error of the measured noise's standard deviation
REACH = float(infrared.inferred_range(infrared.THRESHOLD))  # [m] the longest range a robot infers


def test_the_table_is_interpolated_at_and_between_its_rows():
    assert np.array_equal(infrared.readings(infrared.TABLE_DISTANCE), infrared.TABLE_READING)
    assert np.array_equal(infrared.relative_noises(infrared.TABLE_DISTANCE), infrared.TABLE_NOISE)
    mid = 0.5 * (infrared.TABLE_DISTANCE[1:] + infrared.TABLE_DISTANCE[:-1])
    half = 0.5 * (infrared.TABLE_READING[1:] + infrared.TABLE_READING[:-1])
    assert np.allclose(infrared.readings(mid), half, rtol=0.0, atol=1e-9)
    # beyond the table, and for a ray that hits nothing, the far end's reading, as in Webots
    assert infrared.readings([1.0, np.nan]).tolist() == [7.0, 7.0]
    assert np.all(np.diff(infrared.TABLE_READING) < 0.0)  # monotone, so invertible
    with pytest.raises(ValueError, match="distances must be >= 0"):
        infrared.readings([-0.01])


def test_the_inverse_of_a_noiseless_reading_is_the_range():
    d = np.linspace(0.0, REACH, 2001)
    back = infrared.inferred_ranges(infrared.readings(d))
    assert np.abs(back - d).max() <= INVERSE_TOL
    assert np.array_equal(infrared.inferred_ranges(infrared.TABLE_READING[:17]), infrared.TABLE_DISTANCE[:17])


def test_nothing_is_seen_beyond_the_useful_range():
    assert 0.10 < REACH < 0.15  # the threshold's reach, within the sensor's useful 0.10-0.15 m
    beyond = np.linspace(REACH + 1e-6, infrared.MAX_RANGE, 200)
    assert np.isnan(infrared.inferred_ranges(infrared.readings(beyond))).all()
    below = np.nextafter(infrared.THRESHOLD, 0.0)
    assert np.isnan(infrared.inferred_ranges([below, 0.0, np.nan])).all()
    assert infrared.inferred_ranges([5000.0]).tolist() == [0.0]  # saturated: contact


def test_measure_is_seeded_and_draws_one_normal_per_beam_in_row_order():
    ranges = np.array([[0.03, np.nan, 0.08], [0.2, 0.01, np.nan]])
    a = infrared.measure_ranges(ranges, np.random.default_rng(5))
    b = infrared.measure_ranges(ranges, np.random.default_rng(5))
    assert np.array_equal(a, b, equal_nan=True)
    assert np.isfinite(a[0, [0, 2]]).all() and np.isnan(a[0, 1])
    # the same draws whatever the beams see: the generator moves on by exactly one normal a beam
    for r in (ranges, np.full((2, 3), np.nan), np.full((2, 3), 0.05)):
        rng = np.random.default_rng(9)
        infrared.measure_ranges(r, rng)
        assert rng.standard_normal() == np.random.default_rng(9).standard_normal(7)[6]
    # beam q in row order takes normal q
    z = np.random.default_rng(5).standard_normal(6)
    value = infrared.readings(0.08) * (1.0 + infrared.relative_noises(0.08) * z[2])
    assert a[0, 2] == infrared.inferred_ranges(value)
    # compiled and interpreted draw the same normals and infer the same ranges
    c = ranges.copy()
    jit.python_function(infrared.measure)(c, np.random.default_rng(5))
    assert np.allclose(a, c, rtol=0.0, atol=1e-15, equal_nan=True)


@pytest.mark.parametrize("distance", [0.02, 0.05, 0.08])
def test_the_noise_has_the_tables_relative_std(distance):
    """Inferred ranges map back to the noisy readings; their relative spread is the table's."""
    inferred = infrared.measure_ranges(np.full(DRAWS, distance), np.random.default_rng(11))
    assert np.isfinite(inferred).all()  # at these distances 4 sigma stays over the threshold
    rel = infrared.readings(inferred) / infrared.readings(distance) - 1.0
    s = float(infrared.relative_noises(distance))
    assert abs(rel.std() / s - 1.0) < STD_TOL
    assert abs(rel.mean()) < 4.0 * s / np.sqrt(DRAWS)  # unbiased reading


def test_empty_space_does_not_fake_hits():
    """A beam that sees nothing reads 7 +/- 7: the threshold is 6 sigma above it."""
    out = infrared.measure_ranges(np.full(200_000, np.nan), np.random.default_rng(3))
    assert np.isnan(out).all()


def test_the_khepera3_preset():
    sensors = khepera3_sensors()
    assert sensors.model == "khepera3" and "khepera3" in SENSOR_MODELS
    expected = [129.2, 76.8, 42.9, 13.3, -13.3, -42.9, -76.8, -129.2, 180.0]
    assert np.allclose(sensors.directions_deg, expected, atol=0.05)
    assert sensors.max_range == infrared.TABLE_DISTANCE[-1] == 0.4455
    assert khepera3_sensors(noise_std=0.001).noise_std == 0.001
    with pytest.raises(ValueError, match="unknown SensorParams field"):
        khepera3_sensors(range=0.3)
    with pytest.raises(ValueError, match="model must be one of"):
        SensorParams(model="sonar")


def test_cast_rays_takes_the_model():
    pose = np.array([[-0.2, 0.0, 0.0]])  # rim at -0.135, face at -0.065: 7 cm ahead
    dirs = np.deg2rad([0.0, 90.0])
    _, exact = cast_rays(pose, 0.065, dirs, 0.4455, (0.0, 0.0, 0.0), 0.13)
    _, real = cast_rays(
        pose, 0.065, dirs, 0.4455, (0.0, 0.0, 0.0), 0.13, model="khepera3", rng=np.random.default_rng(1)
    )
    assert np.isclose(exact[0, 0], 0.07) and abs(real[0, 0] - 0.07) < 0.01 and np.isnan(real[0, 1])
    same = cast_rays(
        pose, 0.065, dirs, 0.4455, (0.0, 0.0, 0.0), 0.13, model="khepera3", rng=np.random.default_rng(1)
    )
    assert np.array_equal(real, same[1], equal_nan=True)
    with pytest.raises(ValueError, match="model must be one of"):
        cast_rays(pose, 0.065, dirs, 0.3, (0.0, 0.0, 0.0), 0.13, model="sonar")
    with pytest.raises(ValueError, match="needs rng"):
        cast_rays(pose, 0.065, dirs, 0.3, (0.0, 0.0, 0.0), 0.13, model="khepera3")
    with pytest.raises(ValueError, match="same generator"):
        noise = (np.random.default_rng(1), 0.0, 0.0)
        cast_rays(
            pose,
            0.065,
            dirs,
            0.3,
            (0.0, 0.0, 0.0),
            0.13,
            noise,
            model="khepera3",
            rng=np.random.default_rng(1),
        )


def _short_run(seed=0, mode="cooperative"):
    return Scenario(
        mode=mode,
        duration=4.0,
        formation=formation_at(3.5),
        sensors=khepera3_sensors(),
        seed=seed,
    )


def test_the_loop_runs_with_the_real_sensor():
    a, b, c = (
        simulate(_short_run(0), warn=False),
        simulate(_short_run(0), warn=False),
        simulate(_short_run(1), warn=False),
    )
    assert a.pose.tobytes() == b.pose.tobytes()  # reproducible from the seed
    assert a.pose.tobytes() != c.pose.tobytes()  # and the seed draws the sensor noise
    assert np.isfinite(a.pose).all() and a.n_points[-1, 0] > 100  # the followers do see the leader
    ideal = simulate(
        _short_run(0).replace(sensors=SensorParams(directions_deg=infrared.KHEPERA3_DIRECTIONS_DEG))
    )
    assert a.n_points[-1, 0] < ideal.n_points[-1, 0]  # fewer points than the 0.30 m ideal beam


_PROBE = """
import sys, numpy as np
sys.path.insert(0, {tests!r})
from test_infrared import _short_run
from formation_lib import COMPILED, simulate
assert not COMPILED
np.save({out!r}, simulate(_short_run(2), warn=False).pose)
"""


def test_interpreted_real_sensor_gives_the_compiled_results(tmp_path):
    """The loop with the real sensor, interpreted, to the tolerance of tests/test_one_model.py."""
    assert jit.COMPILED, jit.WHY_INTERPRETED
    out = tmp_path / "pose.npy"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"} | {"FORMATION_LAB_JIT": "0"}
    code = _PROBE.format(tests=os.path.dirname(__file__), out=str(out))
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=600)
    compiled = simulate(_short_run(2), warn=False).pose
    diff = np.load(out) - compiled
    diff[..., 2] = (diff[..., 2] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(diff).max() <= 1e-9
