"""Where each robot believes it is: the pose error the paper assumes away (its section IV).

The paper's robots place their range points "from the data range and a general frame such as
GPS system", and steer from their own pose, both exact. Here each robot carries a *believed*
pose beside its true one. Its beams meet the world from the true pose, and it places their hits
in the common frame from the believed one (:func:`place`); its controller, action selection and
brake steer from the believed pose; its wheels move the true one, which the ground truth uses.
Three localisers, one row each of ``LOCALISERS``:

* ``truth``: the believed pose is the true one (the paper; the default). The loop then holds
  one pose array for both, so a run is bit for bit what it was before this module.
* ``gps``: a fix every sample, the truth plus an error: white noise of standard deviation
  ``sigma`` [m] on each coordinate and ``sigma_theta`` [rad] on the heading, plus a slowly
  varying position bias, a first-order Gauss-Markov process of standard deviation ``bias``
  [m] and time constant ``tau`` [s] on each coordinate, stationary from the first sample
  (the usual model of a GPS receiver's correlated error: multipath, atmosphere).
* ``odometry``: dead reckoning from the wheels between fixes: each wheel's speed is read with
  white noise of standard deviation ``encoder`` [m/s] and the believed pose integrated along
  the arc of the read (v, omega) (:func:`dead_reckon`); every ``1 / fix_rate`` s a fix as
  ``gps`` resets it.

Every error is drawn at planning time from the scenario's seed on its own stream
(``default_rng([seed, POSE_STREAM])``), so it is reproducible and the range noise's draws are
those of a run without it; the loop only adds what was drawn (:func:`locate`). The log holds
what each robot carried: ``pose_error``, believed minus true.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .jit import kernel
from .kinematics import arc, wrap

#: The localisers, in the order of their codes.
LOCALISERS = ("truth", "gps", "odometry")
#: Second word of the seed of the pose errors' generator: ``default_rng([seed, POSE_STREAM])``
#: (the initial guesses use 1, the range noise ``default_rng(seed)``).
POSE_STREAM = 2


class Locator(NamedTuple):
    """The robots' localisation, as the loop takes it (built once by :func:`locator_of`)."""

    active: bool  # the believed pose may differ from the true one (not "truth")
    every: int  # a fix every this many samples (1: every sample)
    fixes: np.ndarray  # (T, N, 3) the error of a fix at each sample (x, y, theta)
    wheels: np.ndarray  # (T, N, 2) the read (v, omega) minus the applied (odometry; else no rows)


def gauss_markov(rng, samples: int, shape: tuple, std: float, tau: float, dt: float) -> np.ndarray:
    """A stationary first-order Gauss-Markov process of standard deviation ``std`` and time
    constant ``tau`` [s], sampled every ``dt``: ``(samples, *shape)``, the first sample drawn
    from its stationary law, ``b[k+1] = a b[k] + sqrt(1 - a^2) std w[k]`` with
    ``a = exp(-dt / tau)``."""
    out = np.zeros((samples, *shape))
    if std == 0.0 or samples == 0:
        return out
    from scipy.signal import lfilter  # here: the package's import does not wait for SciPy's

    a = math.exp(-dt / tau)
    steps = rng.standard_normal((samples, *shape))
    out[0] = std * steps[0]
    scale = math.sqrt(1.0 - a * a) * std
    if samples > 1:  # the recursion as a first-order filter: SciPy's C loop, the same sums
        out[1:] = lfilter([scale], [1.0, -a], steps[1:], axis=0, zi=(a * out[0])[None])[0]
    return out


def locator_of(params, samples: int, robots: int, dt: float, wheel_base: float, seed: int) -> Locator:
    """The :class:`Locator` of ``params`` (a :class:`~formation_lib.parameters.LocalisationParams`)
    for a run of ``samples`` samples of ``robots`` robots, drawn from ``seed``."""
    if params.model == "truth":
        return Locator(False, 1, np.zeros((0, robots, 3)), np.zeros((0, robots, 2)))
    rng = np.random.default_rng([seed, POSE_STREAM])
    fixes = np.zeros((samples, robots, 3))
    fixes[:, :, :2] = params.sigma * rng.standard_normal((samples, robots, 2))
    fixes[:, :, :2] += gauss_markov(rng, samples, (robots, 2), params.bias, params.tau, dt)
    fixes[:, :, 2] = params.sigma_theta * rng.standard_normal((samples, robots))
    wheels = np.zeros((0, robots, 2))  # a fix every sample: nothing is dead-reckoned
    every = 1
    if params.model == "odometry":
        every = max(1, int(round(1.0 / (params.fix_rate * dt))))
        wheels = np.zeros((samples, robots, 2))
        right, left = params.encoder * rng.standard_normal((2, samples, robots))
        wheels[:, :, 0] = 0.5 * (right + left)
        wheels[:, :, 1] = (right - left) / wheel_base
    return Locator(True, every, fixes, wheels)


@kernel
def locate(k, pose, believed, locator):
    """The "locate" phase at sample ``k``: at a fix (``k`` a multiple of ``locator.every``)
    each robot's believed pose is its true pose plus the fix's error; between fixes it stands
    as dead reckoning left it."""
    if k % locator.every != 0:
        return
    for i in range(pose.shape[0]):
        believed[i, 0] = pose[i, 0] + locator.fixes[k, i, 0]
        believed[i, 1] = pose[i, 1] + locator.fixes[k, i, 1]
        th = pose[i, 2] + locator.fixes[k, i, 2]
        believed[i, 2] = th if -math.pi <= th < math.pi else wrap(th)  # wrapped when it must be


@kernel
def place(believed, sensor, ranges, points):
    """Each robot's hits placed in the common frame from where it believes it is: sensor
    ``j`` on the rim at ``sensor.directions[j]`` from the believed heading, the hit ``ranges``
    beyond it, as :func:`formation_lib.sensing.sense` places them from the true pose (the same
    expression, so a believed pose equal to the true one gives the same points to the last
    bit); NaN where nothing was read."""
    for i in range(believed.shape[0]):
        for j in range(ranges.shape[1]):
            if math.isnan(ranges[i, j]):
                continue
            ang = believed[i, 2] + sensor.directions[j]
            ux, uy = math.cos(ang), math.sin(ang)
            ox, oy = believed[i, 0] + sensor.radius * ux, believed[i, 1] + sensor.radius * uy
            points[i, j, 0] = ox + ranges[i, j] * ux
            points[i, j, 1] = oy + ranges[i, j] * uy


@kernel
def dead_reckon(k, i, believed, command, locator, dt):
    """Robot ``i``'s believed pose carried over sample ``k`` along the arc of its command
    ``(v, omega)`` as its wheels read it (the command plus ``locator.wheels[k, i]``)."""
    v, w = command
    dx, dy, dth = arc(believed[i, 2], v + locator.wheels[k, i, 0], w + locator.wheels[k, i, 1], dt)
    believed[i, 0] += dx
    believed[i, 1] += dy
    believed[i, 2] = wrap(believed[i, 2] + dth)
