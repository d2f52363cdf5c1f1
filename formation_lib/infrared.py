"""A real infrared sensor: the Khepera III's, beyond the paper's ideal 0.30 m beam.

The paper's followers read the exact range to the leader up to D_L max = 0.30 m (section
V). A real infrared proximity sensor reports the intensity of the light reflected back to
it, which falls off steeply with distance and is noisy, and the robot infers a range from
that reading. This module models the sensors of the Khepera III, the robot class of the
paper's group, after the calibrated model in the Webots simulator: the ``lookupTable`` of
``projects/robots/k-team/khepera3/protos/Khepera3_DistanceSensor.proto`` in
cyberbotics/webots, "calibrated using data collected from a real Khepera III", measured
between 0 and 44.5 cm on a white obstacle over a black ground (Vishay TCRT5000 emitter and
receiver). Its columns are :data:`TABLE_DISTANCE`, :data:`TABLE_READING` and
:data:`TABLE_NOISE`.

A sample of one beam, :func:`measure`:

1. the exact range ``d`` from the rim to the leader along the ray (NaN: nothing within
   ``max_range``, which then reads as the far end of the table, as in Webots);
2. the reading ``R(d)`` and its relative noise ``s(d)``, linear interpolation of the table
   between its rows and its end values beyond them (:func:`reading`, :func:`relative_noise`);
3. the noisy reading ``max(R(d) (1 + s(d) z), 0)`` with ``z`` standard normal, the Webots
   convention (its noise column is a standard deviation "as a percent of the response
   value"); a reading is an intensity and cannot be negative;
4. the range the robot infers by inverting the table (:func:`inferred_range`): NaN (nothing
   seen) below :data:`THRESHOLD`; a reading at or above the table's largest, the sensor's
   saturation, is read as contact (range 0).

The leader's body is taken to reflect like the calibration's white obstacle: Webots scales
the distance by a reflection factor of the hit object's colour, 1 for white.

Ray, not cone: the real emitter lights a cone, but the calibrated model is itself a single
ray (the proto leaves Webots' ``numberOfRays`` at its default, 1), and the table was
measured against an obstacle wider than that cone, so the cone's spread is already folded
into the table's response and noise. A cone of rays would need a weighting of the rays that
no calibration here provides; the ray keeps the model exactly the calibrated one, and cast
as the paper's loop casts it (:func:`formation_lib.sensing.beam_range`).

:func:`formation_lib.parameters.khepera3_sensors` is the robot's sensor set: its nine
sensors ds0-ds8 and a ray cast to the end of the table. Every function but the validating
public ones is a kernel
(:mod:`formation_lib.jit`); the closed loop runs :func:`measure` through
:func:`formation_lib.sensing.sense` when ``SensorParams.model`` is ``"khepera3"``.
"""

from __future__ import annotations

import math

import numpy as np

from . import _validate as check
from .jit import kernel

#: [m] distances of the calibration table, from the sensor (on the rim) to the obstacle.
TABLE_DISTANCE = np.array(
    [0.0, 0.0045, 0.0090, 0.0135, 0.0180, 0.0225, 0.0270, 0.0315, 0.0360, 0.0405, 0.0495]
    + [0.0585, 0.0675, 0.0765, 0.0855, 0.0945, 0.1035, 0.1530, 0.2520, 0.3510, 0.4455]
)
#: [-] the reading (reflected intensity) at each distance; it falls strictly with distance.
TABLE_READING = np.array(
    [3983.0, 3967.0, 3947.0, 3561.0, 2645.0, 1945.0, 1426.0, 1093.0, 841.0, 653.0, 420.0]
    + [284.0, 193.0, 138.0, 101.0, 78.0, 60.0, 23.0, 11.0, 10.0, 7.0]
)
#: [-] standard deviation of the reading's noise, relative to the reading, at each distance.
TABLE_NOISE = np.array(
    [0.0015, 0.0010, 0.0024, 0.0955, 0.1913, 0.2228, 0.2336, 0.2315, 0.2403, 0.2669, 0.2315]
    + [0.2059, 0.1462, 0.1477, 0.1195, 0.1478, 0.2162, 0.5235, 0.8371, 0.9243, 1.0]
)
# The table read the other way, readings increasing: the inverse of a monotone table.
_READING_UP = np.ascontiguousarray(TABLE_READING[::-1])
_DISTANCE_DOWN = np.ascontiguousarray(TABLE_DISTANCE[::-1])

#: [-] reading below which the sensor reports nothing. choice: 50, six noise standard
#: deviations above the reading of a beam that sees nothing (the table's end, 7 +/- 7), so
#: empty space fakes a hit with probability 4e-10 per beam and sample: once in about 40 000
#: runs of the paper's 30 s with two robots of nine beams. A single false point moves the
#: heuristic's ellipse for the rest of the run, and at 40 there would be one in every 15
#: runs, at 30 about 27 in every run. It puts the reach, the range at which half of the
#: readings pass, at 0.117 m, inside the 0.10-0.15 m over which the sensor is useful; at
#: 0.153 m one reading in 80 still passes, and is inferred short (at most 0.117 m).
THRESHOLD = 50.0

#: [m] ray-cast cut-off of :func:`formation_lib.parameters.khepera3_sensors`: the table's last
#: distance. Beyond it the reading is the table's end value, the one of a beam that sees
#: nothing, so a longer ray changes no reading.
MAX_RANGE = float(TABLE_DISTANCE[-1])

#: [m] positions (x forward, y left, robot frame) of the Khepera III's infrared sensors
#: ds0-ds8, from cyberbotics/webots ``projects/robots/k-team/khepera3/protos/Khepera3.proto``.
KHEPERA3_POSITIONS = (
    (-0.0404, 0.0496),
    (0.0148, 0.063),
    (0.0488, 0.0454),
    (0.0656, 0.0155),
    (0.0656, -0.0155),
    (0.0488, -0.0454),
    (0.0148, -0.063),
    (-0.0404, -0.0496),
    (-0.055, 0.0),
)
#: [deg] the sensors' directions from the heading: the bearings of their positions, about
#: +129.2, +76.8, +42.9, +13.3, -13.3, -42.9, -76.8, -129.2 and 180 deg. Mapping: the real
#: sensors sit 0.055-0.067 m from the centre and face outwards; the library puts every
#: sensor on the rim of radius R_R = 0.065 m (the Khepera III's own radius) at that bearing,
#: facing radially. The ray origins move by at most 1 cm (ds8, at the back, which never
#: faces a leader ahead), and the four front pairs nearly coincide with the paper's
#: +/-15, +/-45, +/-75 deg fan.
KHEPERA3_DIRECTIONS_DEG = tuple(math.degrees(math.atan2(y, x)) for x, y in KHEPERA3_POSITIONS)


@kernel
def lookup(x, xs, ys):
    """Linear interpolation of the table ``(xs, ys)`` (``xs`` increasing) at ``x``, as Webots
    reads its lookup tables: the end values beyond the ends, and the last one for NaN."""
    n = xs.shape[0]
    if x <= xs[0]:
        return ys[0]
    for q in range(1, n):
        if x <= xs[q]:
            w = (x - xs[q - 1]) / (xs[q] - xs[q - 1])
            return ys[q - 1] + w * (ys[q] - ys[q - 1])
    return ys[n - 1]


@kernel
def reading(distance):
    """The noiseless reading [-] at ``distance`` [m] from the sensor; NaN (nothing hit) reads
    as the table's far end."""
    return lookup(distance, TABLE_DISTANCE, TABLE_READING)


@kernel
def relative_noise(distance):
    """Standard deviation of the reading at ``distance`` [m], relative to the reading [-]."""
    return lookup(distance, TABLE_DISTANCE, TABLE_NOISE)


@kernel
def inferred_range(value):
    """The range [m] a robot infers from a reading ``value``: the table inverted.

    NaN (nothing seen) below :data:`THRESHOLD` or for a NaN reading; 0 (contact) at or above
    the table's largest reading, where the sensor saturates.
    """
    if not value >= THRESHOLD:
        return np.nan
    return lookup(value, _READING_UP, _DISTANCE_DOWN)


@kernel
def measure(ranges, rng):
    """Exact ranges (any shape, NaN = nothing within the ray's reach) to inferred ranges, in place.

    Each beam's reading gets its noise from one ``rng.standard_normal()``, drawn for every
    beam in row order whether it hit or not, so a run is reproducible from its seed.
    """
    r = ranges.reshape(-1)
    for q in range(r.shape[0]):
        z = rng.standard_normal()
        d = r[q]
        value = max(reading(d) * (1.0 + relative_noise(d) * z), 0.0)
        r[q] = inferred_range(value)


def _each(fn, values):
    flat = values.reshape(-1)
    out = np.empty(flat.shape[0])
    for q in range(flat.shape[0]):
        out[q] = fn(flat[q])
    return out.reshape(values.shape)


def readings(distances) -> np.ndarray:
    """Noiseless readings [-] at ``distances`` [m] (array_like, >= 0; NaN = nothing hit)."""
    return _each(reading, check.real_array("distances", distances, allow_nan=True, low=0.0))


def relative_noises(distances) -> np.ndarray:
    """Relative standard deviations [-] of the readings at ``distances`` [m] (>= 0; NaN = nothing hit)."""
    return _each(relative_noise, check.real_array("distances", distances, allow_nan=True, low=0.0))


def inferred_ranges(values) -> np.ndarray:
    """Ranges [m] inferred from readings ``values`` (array_like); NaN where nothing is seen."""
    return _each(inferred_range, check.real_array("values", values, allow_nan=True))


def measure_ranges(ranges, rng: np.random.Generator) -> np.ndarray:
    """Inferred ranges from exact ones: :func:`measure` on a copy.

    Parameters
    ----------
    ranges : array_like
        Exact ranges from the rim [m], >= 0, NaN where the ray sees nothing.
    rng : numpy.random.Generator
        Source of the noise: one standard normal per beam, in row order.

    Returns
    -------
    ndarray
        The inferred ranges [m], NaN where the sensor reports nothing.
    """
    r = np.array(check.real_array("ranges", ranges, allow_nan=True, low=0.0), dtype=float)
    check.instance("rng", rng, np.random.Generator)
    measure(r, rng)
    return r
