"""The fast engine: the closed loop of :mod:`formation_lib.simulation`, compiled with numba.

:func:`formation_lib.simulate` runs here by default (``engine="auto"``) whenever the scenario
is supported, and falls back to the reference loop otherwise. The engine runs the same model
step for step: the quantities that depend on the leader alone (its commands, the nodes'
speeds and headings, the true secondary targets, the leader's displacement over each sample)
are computed beforehand with the very NumPy functions of the reference, and the feedback
loop (sensing, detection, control, motion) runs in one compiled function,
:func:`formation_lib._fast.closed_loop`. Results agree with the reference to rounding (held
to 1e-9 m in the tests); the same scenario gives bit-identical results on every run.

Supported: every mode, any number of robots and beams, both memories, noise and outliers
(drawn from the same generator in the same order as :func:`formation_lib.sensing.corrupt_ranges`).
Not supported: enclosing methods other than the paper's heuristic (``reason`` says so).
numba is imported on first use only, so ``import formation_lib`` stays light; the compiled
code is cached on disk, and only the first run on a machine pays for compiling it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from . import _validate as check
from .ellipse import EPS, Ellipse
from .kinematics import arc_displacement
from .leader import LeaderTrajectory
from .parameters import Scenario
from .virtual_structure import secondary_target, secondary_target_velocity

ENGINES = ("auto", "fast", "reference")

_kernels = None  # the module formation_lib._fast once imported; False if numba is missing
_told = False  # whether the missing numba was reported


def _fast():
    global _kernels
    if _kernels is None:
        try:
            from . import _fast as kernels
        except ImportError:  # numba is not installed
            kernels = False
        _kernels = kernels
    return _kernels


def available() -> bool:
    """Whether the fast engine can run here (numba is installed)."""
    return bool(_fast())


def warm_up() -> None:
    """Compile the kernels, or load them from the disk cache, with a two-sample run."""
    from .simulation import simulate

    simulate(Scenario(duration=0.02), warn=False, engine="fast")


def reason(scenario: Scenario) -> str | None:
    """Why the fast engine cannot run ``scenario``, or None if it can."""
    if not available():
        return "numba is not installed"
    if scenario.detection.method != "heuristic":
        return f"enclosing method {scenario.detection.method!r} (only 'heuristic' is compiled)"
    return None


def choose(scenario: Scenario, engine: str) -> str:
    """Resolve ``engine`` ("auto", "fast", "reference") to the one that will run."""
    check.choice("engine", engine, ENGINES)
    if engine == "reference":
        return engine
    why = reason(scenario)
    if why is None:
        return "fast"
    if engine == "fast":
        raise ValueError(f"engine 'fast' cannot run this scenario: {why}; use engine='reference'")
    global _told
    if not available() and not _told:
        _told = True
        warnings.warn(
            "numba is not installed: simulate runs the reference loop, about 200 times slower "
            "(pip install numba)",
            RuntimeWarning,
            stacklevel=3,
        )
    return "reference"


def leader_trajectory(scenario: Scenario) -> LeaderTrajectory:
    """The leader's motion, as :func:`formation_lib.leader.leader_trajectory`, compiled loop."""
    sc = scenario
    t = np.arange(sc.steps + 1) * sc.dt
    profile = sc.leader.profile
    v, omega = profile.commands(t)
    dv, domega = profile.rates(t)
    pose = _fast().leader_poses(np.asarray(sc.leader.start_pose, dtype=float), v, omega, float(sc.dt))
    return LeaderTrajectory(t=t, pose=pose, v=v, omega=omega, dv=dv, domega=domega)


@dataclass(frozen=True)
class Prepared:
    """What a run needs that depends on the leader alone (NumPy, as in the reference)."""

    leader: LeaderTrajectory
    v_s: np.ndarray  # (T, N) [m/s] the nodes' speeds
    beta: np.ndarray  # (T, N) [rad] the nodes' headings relative to the leader's


def prepare(scenario: Scenario) -> Prepared:
    """The leader's motion and the nodes' speeds and headings, for :func:`run`."""
    leader = leader_trajectory(scenario)
    D = np.asarray(scenario.formation.D, dtype=float)
    phi = np.asarray(scenario.formation.phi, dtype=float)
    v_s, beta, _ = secondary_target_velocity(leader.v[:, None], leader.omega[:, None], D, phi)
    return Prepared(leader=leader, v_s=np.ascontiguousarray(v_s), beta=np.ascontiguousarray(beta))


def run(scenario: Scenario, prepared: Prepared) -> dict:
    """Run the closed loop; returns the fields of :class:`~formation_lib.simulation.SimResult`."""
    sc = scenario
    k = _fast()
    leader, v_s, beta = prepared.leader, prepared.v_s, prepared.beta
    n, T = sc.n_robots, sc.steps + 1
    D = np.asarray(sc.formation.D, dtype=float)
    phi = np.asarray(sc.formation.phi, dtype=float)
    target = secondary_target(np.broadcast_to(leader.pose[:, None, :], (T, n, 3)), D, phi)
    carry = carry_of(leader, sc.dt)
    cooperative = sc.mode == "cooperative"
    if sc.initial_guess is None:
        guesses = np.tile(leader.pose[0, :2], (n, 1))
    else:
        guesses = np.asarray(sc.initial_guess, dtype=float)
    est0 = guesses.mean(axis=0, keepdims=True) if cooperative else guesses.copy()
    from .simulation import empty_outputs  # simulation imports this module

    out = empty_outputs(T, n)
    k.closed_loop(
        leader.pose,
        leader.v,
        leader.omega,
        carry,
        v_s,
        beta,
        np.ascontiguousarray(target),
        np.asarray(sc.initial_poses, dtype=float),
        np.ascontiguousarray(est0),
        np.ascontiguousarray(sc.sensors.directions, dtype=float),
        float(sc.robot.radius),
        float(sc.sensors.max_range),
        *(0.5 * np.broadcast_to(np.asarray(sc.leader.side, dtype=float), (2,))).tolist(),
        D,
        phi,
        float(sc.robot.v_max),
        float(sc.controller.sigma),
        float(sc.controller.k_p),
        float(sc.dt),
        sc.mode != "exact",
        cooperative,
        sc.detection.memory == "current",
        int(sc.detection.min_points),
        float(sc.detection.eps),
        not sc.sensors.noiseless,
        np.random.default_rng(sc.seed),
        float(sc.sensors.noise_std),
        float(sc.sensors.outlier_prob),
        out["pose"],
        out["estimate"],
        out["d_S"],
        out["e_theta"],
        out["theta_tilde"],
        out["v"],
        out["omega"],
        out["ellipse"],
        out["n_points"],
        out["saturated"],
    )
    out["target"] = target
    return out


def heuristic_ellipse(points, eps: float = EPS) -> Ellipse:
    """The heuristic ellipse of section IV-A in O(n log n): hull, rotating calipers, max b_i.

    The same ellipse as :func:`formation_lib.ellipse.heuristic_ellipse` (all pairs, O(n^2)),
    including its tie-break between equally distant pairs; see :mod:`formation_lib.detection`
    for why the hull suffices. Needs numba.
    """
    p = check.points_array("points", points, min_points=3)
    eps = check.positive("eps", eps)
    if not available():
        raise ValueError("heuristic_ellipse of formation_lib.engine needs numba; it is not installed")
    h, k, a, b, angle = _fast().heuristic_ellipse(np.ascontiguousarray(p), eps)
    return Ellipse(center=(float(h), float(k)), a=float(a), b=float(b), angle=float(angle))


def recorded_hits(result) -> np.ndarray:
    """The range points of a noiseless run, recast from its poses: shape (T, N m, 2), NaN = miss.

    Together with :class:`DetectionReplay` this replays a run's detection alone.
    """
    from .sensing import cast_rays

    sc = result.scenario
    out = np.empty((len(result.t), sc.n_robots * len(sc.sensors.directions), 2))
    for k in range(len(result.t)):
        hits, _ = cast_rays(
            result.pose[k],
            sc.robot.radius,
            sc.sensors.directions,
            sc.sensors.max_range,
            result.leader[k],
            sc.leader.side,
        )
        out[k] = hits.reshape(-1, 2)
    return out


class DetectionReplay:
    """The pooled point store of the fast engine, fed with recorded points slice by slice.

    The state carries over from one :meth:`run` to the next, and :meth:`copy` forks it, so
    that a slice late in a run can be timed repeatedly from the same state.
    """

    def __init__(self, scenario: Scenario, guess):
        det = scenario.detection
        self._args = (det.memory == "current", int(det.min_points), float(det.eps))
        self._hx, self._hy = np.empty((1, 64)), np.empty((1, 64))
        self._hn, self._hs, self._np = (np.zeros(1, dtype=np.int64) for _ in range(3))
        self.estimate = np.array(guess, dtype=float)  # [m] current estimate of the leader
        self._ell = np.full(5, np.nan)

    @property
    def hull_size(self) -> int:
        """Vertices of the stored hull."""
        return int(self._hn[0])

    def copy(self) -> DetectionReplay:
        """An independent copy of the state."""
        new = object.__new__(DetectionReplay)
        new.__dict__ = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}
        return new

    def run(self, hits, carry) -> np.ndarray:
        """Feed samples ``hits`` (K, M, 2) moved by ``carry`` (K, 3); the estimates (K, 2)."""
        out = np.empty((len(hits), 2))
        self._hx, self._hy = _fast().replay_detection(
            np.ascontiguousarray(hits),
            np.ascontiguousarray(carry),
            *self._args,
            self._hx,
            self._hy,
            self._hn,
            self._hs,
            self._np,
            self.estimate,
            self._ell,
            out,
        )
        return out


def carry_of(leader: LeaderTrajectory, dt: float) -> np.ndarray:
    """The leader's displacement (dx, dy, dtheta) over each sample, shape (T, 3)."""
    return np.ascontiguousarray(
        np.column_stack(arc_displacement(leader.pose[:, 2], leader.v, leader.omega, dt))
    )
