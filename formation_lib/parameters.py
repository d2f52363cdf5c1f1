"""Every parameter of a simulation, as frozen dataclasses with units.

This module is the one place where the values are set. Fields marked *paper* carry the
values of section V; fields marked *choice* are left open by the paper, and their comment
gives the value's reason (which figure or claim drove it). The README's table of choices
is a summary of these comments.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import NamedTuple

import numpy as np

from . import _validate as check
from .avoidance import CYCLES
from .communication import CHANNELS
from .drives import DRIVES
from .ellipse import EPS
from .enclosing import METHODS
from .infrared import KHEPERA3_DIRECTIONS_DEG
from .infrared import MAX_RANGE as KHEPERA3_RANGE
from .localisation import LOCALISERS
from .sensing import SENSOR_MODELS
from .tracking import MAX_PARTICLES, PARTICLES, TRACKERS
from .world import MAX_EXTENT, World

#: Detection modes (section V): the true leader position, each robot's own range data, or
#: the pooled data of all robots.
MODES = ("exact", "separate", "cooperative")


class Mode(NamedTuple):
    """What a detection mode means for the robots: the one place the mode names are read."""

    detects: bool  # the robots estimate the leader from range data
    pooled: bool  # one estimate from everybody's data, instead of one per robot


#: Each mode of ``MODES``, its meaning; a mode name is compared nowhere else.
MODE_TABLE = {
    "exact": Mode(detects=False, pooled=False),
    "separate": Mode(detects=True, pooled=False),
    "cooperative": Mode(detects=True, pooled=True),
}
#: How long range data are kept: every point ever seen (the paper's sequential data) or only
#: the latest sample's.
MEMORIES = ("sequential", "current")
#: The choices a scenario names are the rows of their registries, each in the module that
#: owns the idea: enclosing methods (:data:`formation_lib.enclosing.METHODS`), drive models
#: (:data:`formation_lib.drives.DRIVES`), range sensor models
#: (:data:`formation_lib.sensing.SENSOR_MODELS`) and limit cycles
#: (:data:`formation_lib.avoidance.CYCLES`); a row's position is its code in the compiled loop.
#: How an obstacle's range data are enclosed (:mod:`formation_lib.segmentation`): "one big
#: ellipse or many", the paper's future work (section IV).
OBJECT_ELLIPSES = ("one", "many")

#: Largest n_data a detector may wait for: more points than any run gathers (a compiled
#: kernel takes a 64-bit integer).
MAX_MIN_POINTS = 10**9

#: Most samples a scenario may ask for: 10^6 samples of N robots fill about 20 N arrays of
#: 8 MB each (a 10^4 s run at the paper's dt); beyond that a typo, not a study, is likely.
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class LeaderProfile:
    """Commanded velocities of the leader, piecewise linear between keyframes.

    Attributes
    ----------
    keyframes : tuple of (t, v, omega)
        Times [s] strictly increasing from 0, linear velocity [m/s] and angular velocity
        [rad/s]. Before the first and after the last keyframe the commands are held.
    """

    keyframes: tuple[tuple[float, float, float], ...]

    def __post_init__(self):
        usage = "keyframes must be a non-empty sequence of (t [s], v [m/s], omega [rad/s])"
        rows = self.keyframes
        if not isinstance(rows, list | tuple | np.ndarray) or len(rows) < 1:
            raise ValueError(f"{usage}, got {rows!r}")
        if any(not isinstance(row, list | tuple | np.ndarray) or len(row) != 3 for row in rows):
            raise ValueError(f"{usage}, got {rows!r}")
        kf = tuple(tuple(check.finite("keyframes", x) for x in row) for row in rows)
        times = [row[0] for row in kf]
        if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"keyframes times must start at 0 and increase strictly, got {times}")
        if any(row[1] < 0.0 for row in kf):
            raise ValueError("keyframes v must be >= 0 (the leader drives forwards)")
        object.__setattr__(self, "keyframes", kf)

    def commands(self, t):
        """Commanded ``(v, omega)`` at time(s) ``t`` [s]."""
        t = check.real_array("t", t)
        kf = np.asarray(self.keyframes)
        return np.interp(t, kf[:, 0], kf[:, 1]), np.interp(t, kf[:, 0], kf[:, 2])

    def rates(self, t):
        """Time derivatives ``(dv/dt, domega/dt)`` at ``t`` (right-hand slope of the profile)."""
        kf = np.asarray(self.keyframes)
        t = np.atleast_1d(check.real_array("t", t))
        if len(kf) == 1:
            z = np.zeros_like(t)
            return z, z
        seg = np.clip(np.searchsorted(kf[:, 0], t, side="right") - 1, 0, len(kf) - 2)
        inside = (t >= kf[0, 0]) & (t < kf[-1, 0])
        span = kf[seg + 1, 0] - kf[seg, 0]
        dv = np.where(inside, (kf[seg + 1, 1] - kf[seg, 1]) / span, 0.0)
        dw = np.where(inside, (kf[seg + 1, 2] - kf[seg, 2]) / span, 0.0)
        return dv, dw


@dataclass(frozen=True)
class RobotParams:
    """A follower: a round body on two driven wheels (or the paper's ideal unicycle).

    The paper's model is the unicycle of eq. (2), whose commands ``(v, omega)`` are applied as
    computed. A real robot of this paper's class (the Khepera III) drives two wheels, each
    with a top speed: the wheel speeds ``v -/+ omega b/2`` stay within ``+/- wheel_speed_max``,
    which bounds the turn rate by ``2 wheel_speed_max / b``. With ``drive="differential"`` a
    command the wheels cannot follow keeps its turn and gives up speed, and under attraction
    the robot drives forward only as far as it faces its set-point
    (:func:`formation_lib.drives.turn_first`); ``"wheel-clipped"`` clips each wheel on its own
    and ``"curvature"`` scales both, and ``drive="unicycle"`` keeps the paper's unbounded
    model (:data:`formation_lib.drives.DRIVES`).
    """

    radius: float = 0.065  # [m] R_R, paper section V
    v_max: float = 0.4  # [m/s] maximum linear velocity, paper section V
    # choice: a real robot's wheels, the turn kept and the speed given up when they cannot follow
    # (the default of DRIVES' rows, here alone): clipping each wheel on its own leaves a robot
    # near top speed too little turn, and at K_p = 1 1/s it circles its node (the drive study);
    # "unicycle" is the paper's ideal, unbounded model.
    drive: str = "differential"
    # [m] distance between the wheels. Khepera III: wheels at +/-0.0458 m from the centre in
    # the Webots robot model (cyberbotics/webots, projects/robots/k-team/khepera3, Khepera3.proto).
    wheel_base: float = 0.0916
    # [m/s] top speed of a wheel. Khepera III: 19.1 rad/s (maxVelocity of the wheel motors) times
    # the wheel radius 0.0212 m in the same model: 0.405 m/s, just above the paper's v_max.
    wheel_speed_max: float = 0.405

    def __post_init__(self):
        check.positive("radius", self.radius)
        check.positive("v_max", self.v_max)
        check.choice("drive", self.drive, tuple(DRIVES))
        check.positive("wheel_base", self.wheel_base)
        check.positive("wheel_speed_max", self.wheel_speed_max)

    @property
    def max_turn_rate(self) -> float:
        """[rad/s] the largest turn rate the wheels allow (both at top speed, opposite ways); inf
        for the unicycle."""
        return 2.0 * self.wheel_speed_max / self.wheel_base if DRIVES[self.drive].wheels else math.inf


@dataclass(frozen=True)
class SensorParams:
    """The infrared range sensors on each follower's rim (Fig. 5).

    ``model`` says how a reading follows from the exact range along a beam:

    * ``"ideal"``: the paper's beam, the exact range up to ``max_range`` (section V);
    * ``"khepera3"``: beyond the paper, a real Khepera III infrared sensor
      (:mod:`formation_lib.infrared`). The exact range becomes a reflected-intensity reading
      from the sensor's calibration table, with its noise, and the robot infers the range by
      inverting the table; a reading under ``infrared.THRESHOLD`` reports nothing, so half
      of the readings pass at 0.117 m and hardly any beyond 0.15 m, and ``max_range`` is
      only the ray cast's geometric cut-off. :func:`khepera3_sensors` gives the
      robot's own nine sensors with the cut-off at the table's end (0.4455 m).

    With either model, ``noise_std`` and ``outlier_prob`` corrupt the ranges afterwards
    (:func:`formation_lib.sensing.corrupt`).
    """

    # [deg] beam directions from the heading. choice: six beams spread evenly over the front,
    # 30 deg apart from -75 to +75 deg. The paper gives the number of sensors, not their
    # layout. A follower has its leader ahead of it (at -/+60 deg in the paper's formation),
    # so no beam looks backwards; from its node the +/-45 and +/-75 deg beams reach the
    # leader's near flank ahead of and behind its centre, and while the formation turns the
    # beams sweep along it. An even 60-deg ring (0, +/-60, +/-120, 180) was tried first: its
    # single beam on the leader leaves the cooperative estimate 9 mm off, near C3's 1 cm.
    directions_deg: tuple[float, ...] = (-75.0, -45.0, -15.0, 15.0, 45.0, 75.0)
    max_range: float = 0.30  # [m] D_L max, from the rim, paper section V
    # The paper's readings are noiseless and free of outliers (section IV); both default to 0.
    noise_std: float = 0.0  # [m] standard deviation of Gaussian noise on each range
    outlier_prob: float = 0.0  # [-] chance that a beam reports a uniform range in [0, max_range]
    # How a reading follows from the true range, SENSOR_MODELS: "ideal", the paper's exact beam
    # (paper), or "khepera3", a real Khepera III's calibrated infrared sensor (see above).
    model: str = "ideal"

    def __post_init__(self):
        dirs = check.numbers_tuple("directions_deg", self.directions_deg, min_length=1)
        object.__setattr__(self, "directions_deg", dirs)
        check.positive("max_range", self.max_range)
        check.non_negative("noise_std", self.noise_std)
        check.in_range("outlier_prob", self.outlier_prob, 0.0, 1.0)
        check.choice("model", self.model, tuple(SENSOR_MODELS))

    @property
    def noiseless(self) -> bool:
        """Whether readings are exact, as in the paper."""
        return self.noise_std == 0.0 and self.outlier_prob == 0.0 and not SENSOR_MODELS[self.model].draws

    @property
    def directions(self) -> np.ndarray:
        """Beam directions [rad]."""
        return np.deg2rad(np.asarray(self.directions_deg))


def khepera3_sensors(**changes) -> SensorParams:
    """The Khepera III's nine infrared sensors, ``SensorParams`` with ``model="khepera3"``.

    Directions ``infrared.KHEPERA3_DIRECTIONS_DEG``, the ray cast to ``infrared.MAX_RANGE``;
    any ``SensorParams`` field may be changed, e.g. ``noise_std`` for extra range noise.
    """
    unknown = sorted(set(changes) - {f.name for f in fields(SensorParams)})
    if unknown:
        raise ValueError(f"unknown SensorParams field(s) {unknown}")
    preset = {"directions_deg": KHEPERA3_DIRECTIONS_DEG, "max_range": KHEPERA3_RANGE, "model": "khepera3"}
    return SensorParams(**(preset | changes))


@dataclass(frozen=True)
class ControllerParams:
    """Gains of the control law, eqs. (16)-(17); both > 0 (paper), values are choices."""

    # [m] width of the speed blend of eq. (16). choice: 0.05 m, a little under the leader's
    # side, so a robot drives at v_max until it is within a few cm of its node; C1's 5 mm
    # steady-state error needs the blend narrow, since near the node the closing speed is
    # (v_max - v_S) d^2 / sigma^2.
    sigma: float = 0.05
    # [1/s] heading gain of eq. (17). choice: 5 1/s, a 0.2 s heading time constant: fast
    # against the leader's turn (0.2 rad/s) and K_p dt = 0.05, far inside the stable 2.
    k_p: float = 5.0

    def __post_init__(self):
        check.positive("sigma", self.sigma)
        check.positive("k_p", self.k_p)


@dataclass(frozen=True)
class Formation:
    """The virtual structure of eq. (1): node i at distance D_i and angle Phi_i."""

    D: tuple[float, ...] = (0.325, 0.325)  # [m] D_i = 5 R_R, paper section V
    phi_deg: tuple[float, ...] = (-120.0, 120.0)  # [deg] Phi_1, Phi_2, paper section V

    def __post_init__(self):
        D = tuple(check.positive("D", d) for d in check.numbers_tuple("D", self.D))
        phi = check.numbers_tuple("phi_deg", self.phi_deg)
        if len(D) != len(phi):
            raise ValueError(f"D and phi_deg must have one entry per robot, got {len(D)} and {len(phi)}")
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "phi_deg", phi)

    @property
    def n_robots(self) -> int:
        """N, the number of followers."""
        return len(self.D)

    @property
    def phi(self) -> np.ndarray:
        """Phi_i [rad]."""
        return np.deg2rad(np.asarray(self.phi_deg))


def _paper_profile() -> LeaderProfile:
    # choice: the paper mentions a curve and no numbers. 10 s straight at 0.1 m/s, a 1 s ramp
    # into a left turn at 0.2 rad/s, a 1 s ramp out so the whole turn is 90 deg, then straight
    # to 30 s. The straight start lets the formation settle before the curve (Fig. 8's
    # overshoot "when the robots were tracking the curve"); 0.1 m/s keeps the outer node at
    # 0.16 m/s, well under v_max, as eq. (14)'s constraint v_S <= v_i asks.
    turn = 0.5 * math.pi / 0.2 - 1.0  # [s] time at full turn rate, so the turn totals 90 deg
    return LeaderProfile(
        keyframes=(
            (0.0, 0.1, 0.0),
            (10.0, 0.1, 0.0),
            (11.0, 0.1, 0.2),
            (11.0 + turn, 0.1, 0.2),
            (12.0 + turn, 0.1, 0.0),
        )
    )


@dataclass(frozen=True)
class LeaderParams:
    """The leader (main target): a square body driven by a commanded profile."""

    side: float = 0.13  # [m] l, paper section V
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m, m, rad] choice: the origin
    profile: LeaderProfile = field(default_factory=_paper_profile)  # choice: see _paper_profile

    def __post_init__(self):
        check.positive("side", self.side)
        pose = check.real_array(
            "start_pose", self.start_pose, shape=(3,), what="(3,) = (x [m], y [m], theta [rad])"
        )
        object.__setattr__(self, "start_pose", tuple(float(x) for x in pose))
        check.instance("profile", self.profile, LeaderProfile)


@dataclass(frozen=True)
class DetectionParams:
    """How the followers estimate the leader's position (section IV)."""

    memory: str = "sequential"  # paper: data accumulate over time; "current" for comparison
    eps: float = EPS  # [m] collinearity threshold of section IV-A. choice: 1 nm, rounding only
    min_points: int = 3  # n_data >= 3 before detection starts, paper section V
    method: str = "heuristic"  # enclosing method, formation_lib.enclosing; paper: the heuristic
    # beyond the paper: a particle filter instead of the enclosing ellipse, formation_lib.tracking
    tracker: str = "none"
    particles: int = PARTICLES  # the tracker's particles per store

    def __post_init__(self):
        check.choice("memory", self.memory, MEMORIES)
        check.choice("method", self.method, tuple(METHODS))
        check.positive("eps", self.eps)
        object.__setattr__(
            self,
            "min_points",
            check.integer("min_points", self.min_points, minimum=3, maximum=MAX_MIN_POINTS),
        )
        check.choice("tracker", self.tracker, TRACKERS)
        object.__setattr__(
            self, "particles", check.integer("particles", self.particles, minimum=1, maximum=MAX_PARTICLES)
        )
        if self.tracker != "none" and (self.memory != "sequential" or self.method != "heuristic"):
            raise ValueError(
                f"tracker: {self.tracker!r} replaces the enclosing ellipse and keeps its own memory; "
                "leave method 'heuristic' and memory 'sequential', or choose tracker 'none'"
            )


@dataclass(frozen=True)
class LocalisationParams:
    """Where each robot believes it is (beyond the paper, which grants the exact pose):
    see :mod:`formation_lib.localisation` for the models.

    ``model``: ``"truth"`` (the paper), ``"gps"`` (a fix every sample) or ``"odometry"``
    (dead reckoning between fixes at ``fix_rate``). The errors are zero by default, so that
    ``gps`` with the defaults is the truth again, drawn through the same loop.
    """

    model: str = "truth"
    sigma: float = 0.0  # [m] white noise of a fix, on each coordinate
    sigma_theta: float = 0.0  # [rad] white noise of a fix's heading
    bias: float = 0.0  # [m] standard deviation of the fix's Gauss-Markov bias, each coordinate
    # [s] choice: the bias's time constant, 60 s, of the order reported for GPS receivers'
    # correlated error (longer than the paper's 30 s run: the bias drifts, it does not jitter)
    tau: float = 60.0
    encoder: float = 0.0  # [m/s] white noise of each wheel's speed as read (odometry)
    fix_rate: float = 1.0  # [Hz] fixes a second under odometry. choice: 1 Hz, a GPS receiver's usual rate

    def __post_init__(self):
        check.choice("model", self.model, LOCALISERS)
        check.non_negative("sigma", self.sigma)
        check.non_negative("sigma_theta", self.sigma_theta)
        check.non_negative("bias", self.bias)
        check.positive("tau", self.tau)
        check.non_negative("encoder", self.encoder)
        check.positive("fix_rate", self.fix_rate)
        if self.model == "truth" and (self.sigma or self.sigma_theta or self.bias or self.encoder):
            raise ValueError(
                'model "truth" carries no pose error: choose model "gps" or "odometry" to give '
                "sigma, sigma_theta, bias or encoder"
            )


#: [samples] the longest delay a channel may have (10 s at the paper's dt): the messages under
#: way are held in memory, one slot a sample.
MAX_DELAY = 1000


@dataclass(frozen=True)
class CommunicationParams:
    """The radio between the robots in cooperative mode (beyond the paper, which shares every
    point at once): see :mod:`formation_lib.communication` for the channels.

    ``channel``: ``"ideal"`` (the paper), ``"bernoulli"`` (independent losses) or
    ``"gilbert_elliott"`` (bursts). Any channel but the ideal gives each robot its own store.
    """

    channel: str = "ideal"
    delay: int = 0  # [samples] a message arrives this many samples after it is sent
    loss: float = 0.0  # [-] chance a message is lost (in the good state, Gilbert-Elliott)
    loss_bad: float = 1.0  # [-] in the bad state. choice: 1, Gilbert's channel: a burst loses all
    # [-] chances a sample that a link turns bad, and good again. choice: 1 % and 10 %: bursts of
    # 10 samples (0.1 s) on average, a link bad 9 % of the time
    to_bad: float = 0.01
    to_good: float = 0.1
    capacity: int | None = None  # most points a message carries; None: every reading

    def __post_init__(self):
        check.choice("channel", self.channel, CHANNELS)
        object.__setattr__(self, "delay", check.integer("delay", self.delay, minimum=0, maximum=MAX_DELAY))
        for name in ("loss", "loss_bad", "to_bad", "to_good"):
            value = check.finite(name, getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}")
        if self.capacity is not None:
            object.__setattr__(self, "capacity", check.integer("capacity", self.capacity, minimum=1))
        if self.channel == "ideal" and (self.delay or self.loss or self.capacity is not None):
            raise ValueError(
                'channel "ideal" has no delay, loss or capacity: choose channel "bernoulli" or '
                '"gilbert_elliott" to give them'
            )


#: [m] least width of an obstacle's ellipse (AvoidanceParams.thickness). choice: 2 cm, the
#: thinnest obstacle of the studies' random worlds (a rectangle of half-size 3 cm at aspect 3).
#: The robots see a face from one side: points on a line give a flat ellipse (b = 0) that says
#: nothing of the body behind it. They assume that an object reaches at least half this
#: behind (and before) what they saw and no farther; a thicker body is enclosed as its sides
#: come into the beams, when the ellipse and its cycle grow (segmentation module).
MIN_THICKNESS = 0.02


@dataclass(frozen=True)
class AvoidanceParams:
    """Obstacle avoidance and the segmentation behind it, beyond the paper (its future work).

    Used only in a world with obstacles (``Scenario.world``); see
    :mod:`formation_lib.avoidance` and :mod:`formation_lib.segmentation` for the method and
    the reasons for each value.
    """

    cycle: str = "elliptic"  # ref. [25]'s elliptic limit cycle; "circular": ref. [24]'s
    ellipses: str = "one"  # "one" ellipse per object, or "many" (split where it saves space)
    # [m] choice: the cycle runs this far outside the obstacle's ellipse beyond R_R, about half
    # of R_R: room for the heading's lag at a wheel-limited turn rate.
    margin: float = 0.03
    # [m] choice: the ellipse of influence is the cycle grown by this, the distance the robot
    # covers in about half a second at v_max: it starts turning before the cycle, not on it.
    influence: float = 0.2
    # [m] choice: entering avoidance needs the way to cut the cycle this deep (no chatter);
    # a third of the margin, so a robot starts avoiding before its body can touch.
    hysteresis: float = 0.01
    # [-] choice: the cycle's pull to its orbit (avoidance module); > 0. Over 100 random worlds
    # of the paper's run, mu = 1 left the flow nearly tangent just inside the cycle and 6 % of
    # the runs grazed an obstacle; mu = 5 pushes a robot out and none did.
    mu: float = 5.0
    thickness: float = MIN_THICKNESS  # [m] least width of an obstacle's ellipse, see MIN_THICKNESS
    gap: float = 0.13  # [m] distance gap of the segmentation: 2 R_R (segmentation module)
    gate: float = 0.2  # [m] the leader's clusters lie this close to its prediction (segmentation)

    def __post_init__(self):
        check.choice("cycle", self.cycle, CYCLES)
        check.choice("ellipses", self.ellipses, OBJECT_ELLIPSES)
        check.non_negative("margin", self.margin)
        check.non_negative("influence", self.influence)
        check.non_negative("hysteresis", self.hysteresis)
        if self.hysteresis >= self.margin:
            raise ValueError(
                f"hysteresis must be < margin, so a robot avoids before its body touches: got "
                f"hysteresis {self.hysteresis!r} m and margin {self.margin!r} m"
            )
        check.positive("mu", self.mu)
        check.in_range("thickness", self.thickness, 0.0, MAX_EXTENT)
        check.positive("gap", self.gap)
        check.positive("gate", self.gate)


# choice: the followers start in a line 0.6 m behind the leader's start, spread evenly over
# 0.9 m across its path in the order of their nodes, heading along the path (for N = 2:
# (-0.6, -0.45) and (-0.6, +0.45)). Each must close in on its node from behind and outside,
# sweeping its beams along the leader's flank on the way ("the robots start at the same
# configuration").
START_BEHIND = 0.6  # [m]
START_SPREAD = 0.9  # [m]

# choice: the robots know the leader's position only roughly before they see it, as from a
# coarse global fix; the paper gives them nothing else until n_data >= 3. Each robot's default
# guess lies uniformly in a disc of GUESS_RADIUS about the leader's true start, drawn from the
# scenario's seed (its own stream, GUESS_STREAM, apart from the sensor noise) as an offset in
# the leader's frame (so that it moves with the world), so a run is reproducible and a robot
# that never detects does not silently hold the true position.
GUESS_RADIUS = 0.1  # [m] about the leader's size (side 0.13 m)
GUESS_STREAM = 1  # second word of the seed of the guesses' generator: default_rng([seed, 1])


def default_initial_guess(scenario: Scenario) -> np.ndarray:
    """Each robot's documented initial guess of the leader's position, (N, 2) [m]: see ``GUESS_RADIUS``."""
    rng = np.random.default_rng([scenario.seed, GUESS_STREAM])
    n = scenario.n_robots
    r = GUESS_RADIUS * np.sqrt(rng.random(n))
    a = rng.uniform(0.0, 2.0 * math.pi, n) + scenario.leader.start_pose[2]  # in the leader's frame
    return np.asarray(scenario.leader.start_pose[:2]) + np.column_stack([r * np.cos(a), r * np.sin(a)])


def default_initial_poses(formation: Formation, leader: LeaderParams) -> tuple:
    """The documented initial poses for any formation: see ``START_BEHIND``, ``START_SPREAD``."""
    n = formation.n_robots
    x0, y0, th0 = leader.start_pose
    lateral = np.asarray(formation.D) * np.sin(formation.phi)  # node offset across the path
    order = np.argsort(lateral, kind="stable")
    across = np.zeros(n)
    across[order] = np.linspace(-0.5, 0.5, n) * START_SPREAD if n > 1 else 0.0
    c, s = math.cos(th0), math.sin(th0)
    return tuple(
        (x0 - START_BEHIND * c - across[i] * s, y0 - START_BEHIND * s + across[i] * c, th0) for i in range(n)
    )


@dataclass(frozen=True)
class Scenario:
    """One simulation: the formation, the robots, the leader and the detection mode.

    Attributes
    ----------
    mode : {"exact", "separate", "cooperative"}
        Leader position used by the controllers: the true one (Figs. 7-8), each robot's own
        detection (Figs. 9-10), or detection on the pooled data of all robots (Figs. 11-12).
    initial_poses : tuple of (x, y, theta) or None
        World poses of the followers at t = 0 [m, m, rad]; None: the documented
        :func:`default_initial_poses` (choice).
    initial_guess : tuple of (x, y) or None
        Each robot's guess of the leader's position at t = 0 [m], used (carried with the
        leader's known motion) until it has n_data >= 3 points. None: drawn from ``seed``
        within ``GUESS_RADIUS`` of the leader's true start (:func:`default_initial_guess`,
        choice); the result records the guess used.
    seed : int
        Seed of the run's randomness: the default initial guesses (``default_rng([seed, 1])``),
        the pose errors (``default_rng([seed, 2])``) and sensor noise (``default_rng(seed)``);
        the paper's model is otherwise deterministic.
    world : formation_lib.world.World
        Static obstacles (beyond the paper); the default, an empty world, is the paper's. With
        obstacles the robots segment their range data and avoid what they detect
        (``avoidance``).
    avoidance : AvoidanceParams
        The obstacle-avoidance controller and segmentation; unused in an empty world.
    localisation : LocalisationParams
        Where each robot believes it is; the default, the truth, is the paper's. The errors
        are drawn from ``default_rng([seed, 2])``.
    communication : CommunicationParams
        The radio between the robots in cooperative mode; the default, the ideal channel, is
        the paper's. The messages' fates are drawn from ``default_rng([seed, 3])``.
    """

    mode: str = "cooperative"
    duration: float = 30.0  # [s] choice: long enough for the turn and 10 s of straight after it
    dt: float = 0.01  # [s] sample time, paper section V
    robot: RobotParams = field(default_factory=RobotParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    formation: Formation = field(default_factory=Formation)
    leader: LeaderParams = field(default_factory=LeaderParams)
    detection: DetectionParams = field(default_factory=DetectionParams)
    initial_poses: tuple[tuple[float, float, float], ...] | None = None
    initial_guess: tuple[tuple[float, float], ...] | None = None
    seed: int = 0
    world: World = field(default_factory=World)
    avoidance: AvoidanceParams = field(default_factory=AvoidanceParams)
    localisation: LocalisationParams = field(default_factory=LocalisationParams)
    communication: CommunicationParams = field(default_factory=CommunicationParams)

    def __post_init__(self):
        for name, cls in (
            ("robot", RobotParams),
            ("sensors", SensorParams),
            ("controller", ControllerParams),
            ("formation", Formation),
            ("leader", LeaderParams),
            ("detection", DetectionParams),
            ("world", World),
            ("avoidance", AvoidanceParams),
            ("localisation", LocalisationParams),
            ("communication", CommunicationParams),
        ):
            check.instance(name, getattr(self, name), cls)
        check.choice("mode", self.mode, MODES)
        duration = check.positive("duration", self.duration)
        dt = check.positive("dt", self.dt)
        samples = duration / dt  # inf if it overflows: refused before it is rounded
        if samples < 1.0 - 1e-9:
            raise ValueError(f"duration must be >= dt, got {self.duration!r} < {self.dt!r}")
        if samples > MAX_STEPS:
            raise ValueError(f"duration / dt must be at most {MAX_STEPS:,} samples, got {samples:,.0f}")
        if abs(samples - round(samples)) > 1e-6:
            raise ValueError(
                f"duration must be a whole number of samples dt = {self.dt!r} s, got {self.duration!r} s"
            )
        stable = 2.0 / dt  # [1/s] the sampled heading error shrinks by (1 - K_p dt) a sample
        if self.controller.k_p >= stable:
            raise ValueError(
                f"k_p * dt must be < 2 for the sampled heading loop of eq. (17) to be stable: k_p must be "
                f"< {stable:g} 1/s at dt = {dt:g} s, got {self.controller.k_p:g}"
            )
        n = self.formation.n_robots
        if self.initial_poses is None:
            object.__setattr__(self, "initial_poses", default_initial_poses(self.formation, self.leader))
        poses = _rows("initial_poses", self.initial_poses, 3, n)
        object.__setattr__(self, "initial_poses", poses)
        if self.initial_guess is not None:
            object.__setattr__(self, "initial_guess", _rows("initial_guess", self.initial_guess, 2, n))
        object.__setattr__(self, "seed", check.integer("seed", self.seed, minimum=0, maximum=2**63 - 1))

    @property
    def steps(self) -> int:
        """Number of samples after t = 0."""
        return int(round(self.duration / self.dt))

    @property
    def n_robots(self) -> int:
        """N, the number of followers."""
        return self.formation.n_robots

    @property
    def detects(self) -> bool:
        """Whether the robots estimate the leader from range data (not in ``exact`` mode)."""
        return MODE_TABLE[self.mode].detects

    @property
    def pooled(self) -> bool:
        """Whether the robots pool their range data into one estimate (``cooperative`` mode)."""
        return MODE_TABLE[self.mode].pooled

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed (validated again)."""
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise ValueError(f"unknown scenario field(s) {unknown}")
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """All parameters as plain JSON-ready data."""
        data = asdict(self)
        data["world"] = self.world.to_dict()  # its shapes keep their kinds
        return data

    @classmethod
    def from_dict(cls, data: dict) -> Scenario:
        """Inverse of :meth:`to_dict`; raises ValueError for unknown or missing fields."""
        return _from_dict(cls, data, "scenario")


_NESTED = {
    "robot": RobotParams,
    "sensors": SensorParams,
    "controller": ControllerParams,
    "formation": Formation,
    "leader": LeaderParams,
    "detection": DetectionParams,
    "profile": LeaderProfile,
    "avoidance": AvoidanceParams,
    "localisation": LocalisationParams,
    "communication": CommunicationParams,
}


def _from_dict(cls, data, where):
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a mapping, got {type(data).__name__}")
    names = {f.name for f in fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {sorted(unknown)}")
    kwargs = {}
    for key, value in data.items():
        if key in _NESTED:
            value = _from_dict(_NESTED[key], value, f"{where}.{key}")
        elif cls is Scenario and key == "world":
            value = World.from_dict(value, f"{where}.world")
        elif isinstance(value, list):
            value = _tuples(value)
        kwargs[key] = value
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _tuples(value):
    return tuple(_tuples(v) for v in value) if isinstance(value, list | tuple) else value


def _rows(name, rows, width, n):
    arr = check.real_array(name, rows, shape=(n, width), what=f"({n}, {width}), one row per robot")
    return tuple(tuple(float(x) for x in row) for row in arr)
