"""Real information: the paper's claims when the poses, the radio and the ranges are not perfect.

The paper's followers place their range points "from the data range and a general frame such
as GPS system" (section IV), exactly, and in the cooperative mode share them with each other
at once and without loss; their beams read exact ranges (section V). The loop models each
relaxation (:mod:`formation_lib.localisation`, :mod:`formation_lib.communication`,
:mod:`formation_lib.infrared`); this study measures what each costs the paper's claims
(:mod:`formation_lib.claims`), as curves over its size, from the same random starts at every
point:

* **the pose** (``"pose bias"``, ``"pose noise"``): a GPS fix every sample whose error is a
  slowly drifting bias (the Gauss-Markov process of ``LocalisationParams.bias``) or white noise
  (``LocalisationParams.sigma``), in every mode; ``exact`` mode then steers by the true leader
  from a wrong own pose;
* **the radio** (``"delay"``, ``"loss"``, ``"bursts"``): the partner's points arrive late, or
  are lost independently (Bernoulli), or in bursts (one Gilbert-Elliott channel,
  :data:`BURSTS`, of the same mean loss as one Bernoulli point); only the cooperative mode
  talks, so the ``separate`` and ``exact`` runs of these points are the ideal ones;
* **the sensor and the detector** (``"sensor"``): the paper's ideal beam and the Khepera III's
  infrared sensors (:func:`formation_lib.studies.real_sensor.sensor_setup`), each with every
  detector compared, a named :class:`~formation_lib.parameters.DetectionParams` (the axis
  ``detectors``, :data:`DETECTORS`: the paper's heuristic ellipse and the Bayesian tracker of its
  ref. [17] in both versions) in the cooperative mode, each measured against the paper's robot
  alone (the separate mode with the first detector).

Per point and start the three modes' steady-state errors give the claims' verdicts
(:func:`formation_lib.claims.evaluate`): C2 (the worse robot's separate error at least twice
its cooperative one), C3 (every robot within the C3 bound with the pooled detection, and the
worse one better than alone), and whether the cooperative worse robot does better than the
separate one, which is the sign of their paired difference: cooperative "beats" separate in
the median of that difference exactly when it does in more than half of the starts. Each
fraction carries its 95 % Wilson interval (:func:`formation_lib.intervals.wilson`), each median
its distribution-free 95 % interval (:func:`formation_lib.intervals.median_interval`).

Run ``k`` of every point starts from the same draw of
:func:`~formation_lib.studies.montecarlo.random_scenarios` and has seed ``seed + k``, which also
seeds its pose errors and its messages' fates: the points differ in their relaxation, not in
their luck. A run shared by several points (an ideal-channel ``separate`` run, an ``exact`` run
whatever the sensor) is simulated once.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .. import _validate as check
from ..claims import C3_BOUND, evaluate
from ..intervals import median_interval, wilson
from ..parameters import (
    MODE_TABLE,
    MODES,
    CommunicationParams,
    DetectionParams,
    LocalisationParams,
    Scenario,
)
from .batch import run_summaries
from .montecarlo import random_scenarios
from .real_sensor import SENSORS, sensor_setup
from .validity import verdict

#: seed of the starts (any fixed value; the issue's number)
SEED = 23
#: random starts per point (the issue asks >= 100)
STARTS = 100
#: [m] standard deviation of the GPS fix's bias, each coordinate (0: the paper's exact pose).
#: choice: either side of the few millimetres where pooling and each robot alone cross, and up
#: to 2 cm; a level costs three modes' runs and a Python draw of the bias per run, the study's
#: dearest points after the trackers'
BIASES = (0.0, 0.005, 0.01, 0.02)
#: [m] standard deviation of the GPS fix's white noise, each coordinate. choice: one of the
#: biases' levels, to compare the two errors at the same size (a level costs three modes' runs,
#: and the trackers take the rest of the study's time budget)
NOISES = (0.005,)
#: [samples] delays of the partner's points (10 ms each), on a lossless channel. choice: a tenth
#: and a quarter of a second, either side of where C3 is lost
DELAYS = (10, 25)
#: [-] chances that a message is lost, independently, on a channel without delay. choice: heavy
#: losses only; the paper's point (none lost) starts the curve
LOSSES = (0.9, 0.99)
#: The Gilbert-Elliott point: a link is bad 90 % of the time and loses every message there, in
#: bursts of 1 s on average (to_good 1 % a sample), so its mean loss is the 90 % of one
#: Bernoulli point. choice: the same mean loss tells what the bursts cost beyond it.
BURSTS = CommunicationParams("gilbert_elliott", loss=0.0, loss_bad=1.0, to_bad=0.09, to_good=0.01)
#: The detectors compared, each a name and its DetectionParams: the paper's heuristic first,
#: then the Bayesian tracker of ref. [17] (:mod:`formation_lib.tracking`) that knows the leader's
#: square body and the shape-agnostic one, a disc of unknown radius, each with its default
#: particles. choice: the trackers run on the sensor curve alone, in the cooperative mode: a
#: tracker's run costs several heuristic ones, and the study keeps to its time budget.
DETECTORS: tuple[tuple[str, DetectionParams], ...] = (
    ("heuristic", DetectionParams()),
    ("square tracker", DetectionParams(tracker="square")),
    ("disc tracker", DetectionParams(tracker="disc")),
)
#: The curves, each with its name in the tables and the unit its levels are given in.
CURVES = {
    "pose bias": ("GPS bias", "mm"),
    "pose noise": ("GPS white noise", "mm"),
    "delay": ("delay", "samples"),
    "loss": ("loss", "%"),
    "bursts": ("loss in bursts", "%"),
    "sensor": ("sensor", ""),
}
#: The proportions the table gives, with their column titles.
PROPORTIONS = {"beats": "cooperative beats separate", "c2": "C2", "c3": "C3"}


@dataclass(frozen=True)
class Point:
    """One point of a curve: the relaxation, the sensor and the detector of its runs.

    Attributes
    ----------
    curve : str
        A key of :data:`CURVES`.
    level : float
        Its value, in the curve's unit (NaN for the sensor curve, whose level is the sensor).
    localisation, communication : LocalisationParams, CommunicationParams
    sensor : str
        From ``formation_lib.studies.real_sensor.SENSORS``.
    detector : str
        A name of the study's detectors: that of the cooperative run.
    alone : str
        That of the separate run, the reference of C2 and C3: the study's first detector (choice:
        every pooled detector is measured against the paper's robot alone, and a detector costs
        one mode's runs, not two).
    """

    curve: str
    level: float
    localisation: LocalisationParams = field(default_factory=LocalisationParams)
    communication: CommunicationParams = field(default_factory=CommunicationParams)
    sensor: str = "ideal"
    detector: str = DETECTORS[0][0]
    alone: str = DETECTORS[0][0]

    def key(self, mode: str) -> tuple:
        """What a run of ``mode`` depends on: ``exact`` steers by the true leader (no sensor, no
        detector), only the ``cooperative`` mode uses the channel and ``detector``, and the
        ``separate`` mode detects with ``alone``."""
        meaning = MODE_TABLE[mode]
        if not meaning.detects:
            return (mode, self.localisation)
        if not meaning.pooled:
            return (mode, self.localisation, self.sensor, self.alone)
        return (mode, self.localisation, self.communication, self.sensor, self.detector)

    def detection(self, mode: str) -> str:
        """The name of the detector of a run of ``mode``."""
        return self.detector if MODE_TABLE[mode].pooled else self.alone


@dataclass(frozen=True)
class Curves:
    """The levels of each curve (see the module notes); an empty tuple leaves a curve out.

    ``sensors`` are crossed with every detector of the study."""

    biases: tuple[float, ...] = BIASES
    noises: tuple[float, ...] = NOISES
    delays: tuple[int, ...] = DELAYS
    losses: tuple[float, ...] = LOSSES
    bursts: tuple[CommunicationParams, ...] = (BURSTS,)
    sensors: tuple[str, ...] = SENSORS

    def points(self, detectors=DETECTORS) -> list[Point]:
        """Every point, in the order of :data:`CURVES`."""
        names = [name for name, _ in detectors]
        first = {"detector": names[0], "alone": names[0]}
        pts = [Point("pose bias", 1000.0 * b, _gps(bias=b), **first) for b in self.biases]
        pts += [Point("pose noise", 1000.0 * s, _gps(sigma=s), **first) for s in self.noises]
        pts += [
            Point("delay", float(d), communication=CommunicationParams("bernoulli", delay=d), **first)
            for d in self.delays
        ]
        pts += [
            Point("loss", 100.0 * p, communication=CommunicationParams("bernoulli", loss=p), **first)
            for p in self.losses
        ]
        pts += [Point("bursts", 100.0 * _mean_loss(c), communication=c, **first) for c in self.bursts]
        pts += [
            Point("sensor", np.nan, sensor=s, detector=d, alone=names[0]) for s in self.sensors for d in names
        ]
        return pts


def _gps(**error) -> LocalisationParams:
    """A GPS fix with ``error``; no error at all is the paper's exact pose, the same runs."""
    return LocalisationParams("gps", **error) if any(error.values()) else LocalisationParams()


def _mean_loss(channel: CommunicationParams) -> float:
    """The stationary loss rate of a channel (a Gilbert-Elliott link's, weighted by its states)."""
    if channel.channel != "gilbert_elliott":
        return channel.loss
    bad = channel.to_bad / (channel.to_bad + channel.to_good) if channel.to_bad + channel.to_good else 0.0
    return (1.0 - bad) * channel.loss + bad * channel.loss_bad


@dataclass(frozen=True)
class RealInformationStudy:
    """The runs of :func:`real_information_study`.

    Attributes
    ----------
    runs : DataFrame
        One row per point and start: ``curve``, ``level``, ``sensor``, ``detector``, ``start``;
        per mode the worse robot's steady-state formation error [m] (``exact``, ``separate``,
        ``cooperative``) and the cooperative worse robot's detection error
        ``cooperative_detection`` [m]; the verdicts ``c1``, ``c2`` (C2 for the worse robot),
        ``c3`` and ``beats`` (the cooperative worse robot nearer its node than the separate one).
    starts, seed : int
    detectors : tuple of str
        The detectors' names, in order.
    """

    runs: pd.DataFrame
    starts: int
    seed: int
    detectors: tuple[str, ...]


def _detectors(detectors) -> dict[str, DetectionParams]:
    out = {}
    for item in detectors:
        if not (isinstance(item, tuple | list) and len(item) == 2 and isinstance(item[0], str)):
            raise ValueError(f"detectors must be (name, DetectionParams) pairs, got {item!r}")
        out[item[0]] = check.instance(f"detector {item[0]!r}", item[1], DetectionParams)
    if not out or len(out) != len(detectors):
        raise ValueError("detectors must hold at least one pair, each of its own name")
    return out


def real_information_study(
    starts: int = STARTS,
    curves: Curves | None = None,
    detectors=DETECTORS,
    base: Scenario | None = None,
    seed: int = SEED,
    executor: Executor | None = None,
    progress: bool = False,
) -> RealInformationStudy:
    """Run every point of ``curves`` in the three modes from the same ``starts`` random starts.

    Parameters
    ----------
    starts : int
        Random starts per point (the same at every point: paired).
    curves : Curves, optional
        The levels of each curve; default :class:`Curves`'s.
    detectors : sequence of (str, DetectionParams)
        The detectors of the sensor curve, by name; the first is the one of every other curve.
    base : Scenario, optional
        Everything else; default the paper's scenario.
    seed : int
        Seed of the starts; run ``k`` simulates with seed ``seed + k``.
    executor, progress
        See :func:`~formation_lib.studies.batch.run_summaries`.
    """
    starts = check.integer("starts", starts, minimum=1)
    curves = Curves() if curves is None else check.instance("curves", curves, Curves)
    table = _detectors(detectors)
    base = check.instance("base", Scenario() if base is None else base, Scenario)
    for s in curves.sensors:
        check.choice("sensors", s, SENSORS)
    points = curves.points(tuple(table.items()))
    drawn = random_scenarios(starts, base, seed)
    index, todo = {}, []
    for point in points:
        for mode in MODES:
            if point.key(mode) in index:
                continue
            index[point.key(mode)] = len(todo)
            # an exact run reads no sensor and detects nothing: the paper's sensor and detector
            detects, pooled = MODE_TABLE[mode]
            sensor = point.sensor if detects else "ideal"
            detection = table[point.detection(mode)] if detects else base.detection
            sensors = base.sensors if sensor == "ideal" else sensor_setup(sensor)
            channel = point.communication if pooled else CommunicationParams()
            todo += [
                sc.replace(
                    mode=mode,
                    localisation=point.localisation,
                    communication=channel,
                    sensors=sensors,
                    detection=detection,
                )
                for sc in drawn
            ]
    summaries = run_summaries(todo, executor, progress, desc="real information")
    rows = []
    for point in points:
        first = {mode: index[point.key(mode)] for mode in MODES}
        for k in range(starts):
            runs = {mode: summaries[first[mode] + k] for mode in MODES}
            claims = evaluate(*(runs[m].steady_state_error for m in MODES))
            rows.append(
                {
                    "curve": point.curve,
                    "level": point.level,
                    "sensor": point.sensor,
                    "detector": point.detector,
                    "start": k,
                    **{mode: runs[mode].worst_error for mode in MODES},
                    "cooperative_detection": runs["cooperative"].worst_estimate_error,
                    "c1": claims.c1,
                    "c2": claims.c2_worse,
                    "c3": claims.c3,
                    "beats": runs["cooperative"].worst_error < runs["separate"].worst_error,
                }
            )
    return RealInformationStudy(pd.DataFrame(rows), starts, seed, tuple(table))


# --------------------------------------------------------------------------- reading the runs

#: The columns that name a point.
POINT = ["curve", "level", "sensor", "detector"]


def point_table(study: RealInformationStudy) -> pd.DataFrame:
    """One row per point: per mode the worse robot's median error [mm] and its 95 % interval
    (``<mode> [mm]``, ``<mode> lo``, ``<mode> hi``), and per verdict of :data:`PROPORTIONS`
    the fraction of starts [%] and its 95 % Wilson interval (``<verdict> [%]``, ``lo``, ``hi``)."""
    rows = []
    for key, g in study.runs.groupby(POINT, sort=False, dropna=False):
        row = dict(zip(POINT, key)) | {"starts": len(g)}
        for mode in MODES:
            e = 1000.0 * g[mode].to_numpy()
            lo, hi = median_interval(e)
            row |= {f"{mode} [mm]": float(np.median(e)), f"{mode} lo": lo, f"{mode} hi": hi}
        for name in PROPORTIONS:
            ok = g[name].to_numpy(dtype=bool)
            lo, hi = wilson(int(ok.sum()), len(ok))
            row |= {f"{name} [%]": 100.0 * ok.mean(), f"{name} lo": 100.0 * lo, f"{name} hi": 100.0 * hi}
        rows.append(row)
    return pd.DataFrame(rows)


def _median(row: dict, mode: str) -> str:
    return f"{row[f'{mode} [mm]']:.3g} [{row[f'{mode} lo']:.3g}, {row[f'{mode} hi']:.3g}]"


def _share(row: dict, name: str) -> str:
    return f"{row[f'{name} [%]']:.0f} [{row[f'{name} lo']:.0f}, {row[f'{name} hi']:.0f}]"


def point_name(row: dict) -> str:
    """A point as the tables name it: ``"GPS bias 5 mm"``, ``"sensor khepera3, heuristic"``."""
    name, unit = CURVES[row["curve"]]
    if row["curve"] == "sensor":
        return f"{name} {row['sensor']}, {row['detector']}"
    return f"{name} {row['level']:g} {unit}"


def point_summary(study: RealInformationStudy) -> pd.DataFrame:
    """The table of every point: medians [mm] with their 95 % intervals, fractions [%] with theirs."""
    cols = {}
    for row in point_table(study).to_dict("records"):
        cells = {f"{m} [mm]": _median(row, m) for m in MODES}
        cells |= {f"{title} [%]": _share(row, name) for name, title in PROPORTIONS.items()}
        cols[point_name(row)] = cells
    table = pd.DataFrame.from_dict(cols, orient="index")
    table.index.name = "point"
    return table


def beats_boundary(study: RealInformationStudy, curve: str = "pose bias") -> dict:
    """Along ``curve``: the largest level up to which the cooperative mode beats the separate one
    for most starts at every level (``holds_to``, NaN if not at the first), and the first level
    after it at which it does not (``fails_at``: the separate mode wins for most starts;
    ``undecided_at``: the interval reaches one half), NaN where none."""
    check.choice("curve", curve, tuple(CURVES))
    table = point_table(study)
    table = table[table["curve"] == curve].sort_values("level")
    out = {"holds_to": np.nan, "fails_at": np.nan, "undecided_at": np.nan}
    for row in table.to_dict("records"):
        said = verdict(row["beats lo"] / 100.0, row["beats hi"] / 100.0)  # the fractions are in %
        if said != "holds":
            out["fails_at" if said == "fails" else "undecided_at"] = row["level"]
            break
        out["holds_to"] = row["level"]
    return out


#: The points of the summary, one or two per assumption the README names: (assumption, what it
#: is relaxed to, curve, level, sensor, detector), the levels those of the default curves; None:
#: the study's first detector.
SUMMARY = (
    ("none (the paper)", "exact pose, ideal radio and beam", "pose bias", 0.0, "ideal", None),
    ("exact pose", "GPS bias 5 mm", "pose bias", 5.0, "ideal", None),
    ("exact pose", "GPS bias 20 mm", "pose bias", 20.0, "ideal", None),
    ("exact pose", "GPS white noise 5 mm", "pose noise", 5.0, "ideal", None),
    ("instant sharing", "delay 0.25 s (25 samples)", "delay", 25.0, "ideal", None),
    ("lossless sharing", "90 % of the messages lost", "loss", 90.0, "ideal", None),
    ("lossless sharing", "90 % lost, in bursts of 1 s", "bursts", 90.0, "ideal", None),
    ("noiseless range", "the Khepera III's infrared sensors", "sensor", np.nan, "khepera3", None),
    ("noiseless range", "the same, the square tracker", "sensor", np.nan, "khepera3", "square tracker"),
    ("noiseless range", "the same, the disc tracker", "sensor", np.nan, "khepera3", "disc tracker"),
)


def headline_table(study: RealInformationStudy) -> pd.DataFrame:
    """The summary's points (:data:`SUMMARY`): what each assumption of the paper costs when
    relaxed, the cooperative and separate medians [mm] and C3 [%] with their 95 % intervals.
    Points the study did not run are left out."""
    table = point_table(study)
    rows = {}
    for assumption, relaxed, curve, level, sensor, detector in SUMMARY:
        detector = study.detectors[0] if detector is None else detector
        sel = (table["curve"] == curve) & (table["sensor"] == sensor) & (table["detector"] == detector)
        sel &= table["level"].isna() if np.isnan(level) else np.isclose(table["level"], level)
        if not sel.any():
            continue
        row = table[sel].iloc[0].to_dict()
        rows[len(rows)] = {
            "assumption": assumption,
            "relaxed to": relaxed,
            "cooperative [mm]": _median(row, "cooperative"),
            "separate [mm]": _median(row, "separate"),
            "C3 [%]": _share(row, "c3"),
        }
    return pd.DataFrame.from_dict(rows, orient="index").set_index("assumption")


def boundary_sentence(study: RealInformationStudy) -> str:
    """One sentence, from the intervals: up to which GPS bias pooling still beats each robot alone
    (empty without the GPS bias curve)."""
    if not (study.runs["curve"] == "pose bias").any():
        return ""
    b = beats_boundary(study, "pose bias")
    if np.isnan(b["holds_to"]):
        return "Over these starts the cooperative mode beats the separate one for most starts at no bias."
    text = (
        "The cooperative mode beats the separate one for most starts up to a GPS bias of "
        f"{b['holds_to']:g} mm"
    )
    if not np.isnan(b["fails_at"]):
        return text + f"; from {b['fails_at']:g} mm each robot alone does better for most starts."
    if not np.isnan(b["undecided_at"]):
        return text + f"; at {b['undecided_at']:g} mm these starts cannot tell the two apart."
    return text + ", the largest bias run."


def beats_detector(study: RealInformationStudy, sensor: str, detector: str) -> tuple[float, float, float]:
    """With ``sensor``, the share of starts [%] in which ``detector``'s cooperative worse robot ends
    nearer its node than the first detector's, start by start, and its 95 % Wilson interval."""
    runs = study.runs[(study.runs["curve"] == "sensor") & (study.runs["sensor"] == sensor)]
    mine = runs[runs["detector"] == detector].set_index("start")["cooperative"]
    ref = runs[runs["detector"] == study.detectors[0]].set_index("start")["cooperative"]
    if mine.empty or ref.empty:
        raise ValueError(
            f"the study has no sensor point {sensor!r} with {detector!r} and {study.detectors[0]!r}"
        )
    ok = (mine < ref.reindex(mine.index)).to_numpy()
    lo, hi = wilson(int(ok.sum()), len(ok))
    return 100.0 * float(ok.mean()), 100.0 * lo, 100.0 * hi


def detector_table(study: RealInformationStudy) -> pd.DataFrame:
    """Per sensor, every detector against the first in the cooperative mode, start by start: the
    worse robot's median error [mm] and C3 [%] with their 95 % intervals, and the starts in which
    the detector's worse robot ends nearer its node than the first detector's [%] (Wilson 95 %,
    :func:`beats_detector`; blank for the first). One row per (sensor, detector); empty without
    the sensor curve."""
    table = point_table(study)
    first = study.detectors[0]
    rows = {}
    for row in table[table["curve"] == "sensor"].to_dict("records"):
        sensor, detector = row["sensor"], row["detector"]
        cells = {"cooperative [mm]": _median(row, "cooperative"), "C3 [%]": _share(row, "c3")}
        cells[f"beats {first} [%]"] = ""
        if detector != first:
            share, lo, hi = beats_detector(study, sensor, detector)
            cells[f"beats {first} [%]"] = f"{share:.0f} [{lo:.0f}, {hi:.0f}]"
        rows[f"{sensor}, {detector}"] = cells
    out = pd.DataFrame.from_dict(rows, orient="index")
    out.index.name = "sensor, detector"
    return out


def information_markdown(study: RealInformationStudy, table) -> str:
    """The study's Markdown: a caption and :func:`point_summary` (``table`` formats a frame), then,
    with more than one detector, :func:`detector_table`."""
    text = (
        f"Per point, {study.starts} random starts (seed {study.seed}), the same at every point: the "
        "worse robot's steady-state error, median [95 % interval] in mm, per mode, and the starts "
        "in which the cooperative worse robot beats the separate one, C2 and C3 hold, in % [95 % "
        f"Wilson interval]. {boundary_sentence(study)}\n\n" + table(point_summary(study))
    )
    detectors = detector_table(study)
    if len(study.detectors) > 1 and not detectors.empty:
        text += (
            f"\nThe detectors in the cooperative mode against the {study.detectors[0]}, the same starts: "
            f"the starts in which each beats it, in % [95 % Wilson interval]\n\n" + table(detectors)
        )
    return text


def headline_markdown(study: RealInformationStudy, table) -> str:
    """The README's Markdown: a caption, :func:`boundary_sentence` and :func:`headline_table`."""
    return (
        f"Cooperative and separate detection from {study.starts} random starts a point: the worse "
        f"robot's steady-state error, median [95 % interval], and the starts in which C3 holds "
        f"(every robot within {1000 * C3_BOUND:g} mm), [95 % Wilson interval]. "
        f"{boundary_sentence(study)}\n\n" + table(headline_table(study))
    )


# --------------------------------------------------------------------------- one start

#: Colours of the modes.
COLORS = {"exact": "0.35", "separate": "tab:orange", "cooperative": "tab:blue"}

#: The relaxations the chapter shows on the paper's start, one of each kind, each at a size
#: where the study finds it costs the cooperative mode its claim or most of it.
EXAMPLES = (
    ("the paper", {}),
    ("GPS bias 10 mm", {"localisation": LocalisationParams("gps", bias=0.01)}),
    ("delay of 25 samples", {"communication": CommunicationParams("bernoulli", delay=25)}),
    ("Khepera III sensors", {"sensors": sensor_setup("khepera3")}),
)


def example_runs(base: Scenario | None = None, examples=EXAMPLES, modes=("separate", "cooperative")) -> dict:
    """Each example of ``examples`` ((name, changes to ``base``) pairs) in each mode of ``modes``:
    ``{(name, mode): SimResult}``, from ``base``'s start (default: the paper's run)."""
    from ..simulation import simulate

    base = check.instance("base", Scenario() if base is None else base, Scenario)
    return {
        (name, mode): simulate(base.replace(mode=mode, **changes), warn=False)
        for name, changes in examples
        for mode in modes
    }


def plot_example_runs(runs: dict, axes=None):
    """The worse robot's distance error d_S against time, one panel per example, one line per mode."""
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(name for name, _ in runs))
    if axes is None:
        fig, axes = plt.subplots(
            1, len(names), figsize=(3.2 * len(names), 3.0), sharey=True, layout="constrained"
        )
    axes = list(np.atleast_1d(axes))
    fig = axes[0].figure
    for ax, name in zip(axes, names):
        for (which, mode), run in runs.items():
            if which == name:
                ax.plot(run.t, 1000.0 * run.d_S.max(axis=1), color=COLORS[mode], lw=1.0, label=mode)
        ax.set_yscale("log")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[0].set_ylabel("worse robot's $d_S$ [mm]", fontsize=8)
    axes[0].legend(fontsize=7)
    return fig


# --------------------------------------------------------------------------- the figure

#: The verdicts of the lower panels: title, colour, marker.
SHARES = {"c3": ("C3", "tab:green", "o"), "beats": ("cooperative beats separate", "tab:purple", "^")}
#: The columns of the figure: a title and the curves it draws (the first solid, the second dashed).
PANELS = (
    ("the pose", ("pose bias", "pose noise")),
    ("the delay", ("delay",)),
    ("the loss", ("loss", "bursts")),
    ("the sensor and detector", ("sensor",)),
)
#: The sensors' names under the ticks.
SENSOR_NAMES = {"ideal": "ideal", "khepera3": "Khepera"}
#: [%] the bursts' point is drawn this far right of the Bernoulli point of the same mean loss.
BURSTS_SHIFT = 1.5


def _curve(table: pd.DataFrame, curve: str) -> tuple[np.ndarray, pd.DataFrame]:
    """A curve's x and rows: the levels, from the paper's point at 0 (the first of the GPS bias,
    no relaxation at all), or the index of each sensor and detector."""
    pts = table[table["curve"] == curve]
    if curve == "sensor":
        return np.arange(len(pts), dtype=float), pts
    if curve != "pose bias":
        start = table[(table["curve"] == "pose bias") & (table["level"] == 0.0)]
        pts = pd.concat([start, pts])
    x = pts["level"].to_numpy(dtype=float)
    if curve == "bursts":
        x = np.where(x > 0, x + BURSTS_SHIFT, x)
    return x, pts


def _bar(ax, x, rows: pd.DataFrame, column: str, unit: str, **style) -> None:
    """Points ``x`` of ``column`` (a median or a share) with their intervals as bars."""
    y, lo, hi = (rows[f"{column}{s}"].to_numpy() for s in (unit, " lo", " hi"))
    ax.errorbar(x, y, yerr=[y - lo, hi - y], ms=3.5, capsize=2, lw=1.0, **style)


def _panel(top, bottom, table: pd.DataFrame, curves) -> None:
    from matplotlib.ticker import NullFormatter

    for n, curve in enumerate(curves):
        x, rows = _curve(table, curve)
        if rows.empty:
            continue
        line = {"ls": "none" if curve == "sensor" else "--" if n else "-", "marker": "s" if n else "o"}
        for mode in MODES:
            detects, pooled = MODE_TABLE[mode]
            if not detects and curve not in ("pose bias", "pose noise", "sensor"):
                continue  # the exact mode does not talk
            if detects and not pooled and curve in ("delay", "loss", "bursts"):
                continue  # nor does the separate one: its line is drawn once, below
            _bar(top, x, rows, mode, " [mm]", color=COLORS[mode], label=None if n else mode, **line)
        for name, (title, color, marker) in SHARES.items():
            style = line | {"marker": marker}
            _bar(bottom, x, rows, name, " [%]", color=color, label=None if n else title, **style)
    if curves[0] in ("delay", "loss"):
        alone = float(table.loc[table["curve"] == curves[0], "separate [mm]"].iloc[0])
        top.axhline(alone, color=COLORS["separate"], lw=1.0, label="separate (no radio)")
    top.set_yscale("log")
    top.yaxis.set_minor_formatter(NullFormatter())  # a range of under a decade would crowd them
    bottom.axhline(50.0, color="0.5", lw=0.6, ls=":")
    bottom.set_ylim(-4.0, 104.0)
    for ax in (top, bottom):
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.tick_params(labelsize=7)


def _axis_names(top, bottom, table: pd.DataFrame, curves) -> None:
    """The x axis of a column: the curves' units, or the sensors and detectors by name."""
    if curves[0] != "sensor":
        names = [f"{CURVES[c][0]} [{CURVES[c][1]}]" for c in curves if (table["curve"] == c).any()]
        label = "GPS error [mm]: bias, white noise (dashed)" if curves[0] == "pose bias" else names[0]
        if curves[0] == "loss" and len(names) > 1:
            label = "loss [%] (dashed: in bursts)"
        bottom.set_xlabel(label, fontsize=8)
        return
    rows = table[table["curve"] == "sensor"]
    labels = [
        f"{d.replace(' tracker', '')}\n{SENSOR_NAMES.get(s, s)}"
        for s, d in zip(rows["sensor"], rows["detector"])
    ]
    for ax in (top, bottom):
        ax.set_xticks(np.arange(len(rows)), labels, fontsize=6)
        ax.set_xlim(-0.5, max(len(rows), 1) - 0.5)


def plot_real_information(study: RealInformationStudy, axes=None):
    """Per relaxation (a column: the pose, the delay, the loss, the sensor and detector), the worse
    robot's median error per mode with its 95 % interval (top), and the starts in which C3 holds
    and in which the cooperative mode beats the separate one, with their Wilson intervals
    (bottom). ``axes``: eight axes, the four top panels first; default a new figure."""
    import matplotlib.pyplot as plt

    table = point_table(study)
    if axes is None:
        fig, grid = plt.subplots(2, 4, figsize=(13.0, 6.0), layout="constrained", sharey="row")
        axes = list(grid.flat)
    else:
        axes = list(np.asarray(axes, dtype=object).flat)
        fig = axes[0].figure
    if len(axes) != 2 * len(PANELS):
        raise ValueError(f"axes must hold {2 * len(PANELS)} axes, got {len(axes)}")
    for j, (title, curves) in enumerate(PANELS):
        top, bottom = axes[j], axes[len(PANELS) + j]
        _panel(top, bottom, table, curves)
        _axis_names(top, bottom, table, curves)
        top.set_title(title, fontsize=9)
    axes[0].set_ylabel("worse robot's error [mm]", fontsize=8)
    axes[len(PANELS)].set_ylabel("starts [%]", fontsize=8)
    for ax in (axes[0], axes[1], axes[len(PANELS)]):
        ax.legend(fontsize=6.5, loc="best")
    return fig
