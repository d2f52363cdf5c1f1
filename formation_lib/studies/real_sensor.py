"""A real infrared sensor: the paper's three modes with the Khepera III's sensors.

The paper's followers read exact ranges up to 0.30 m (section V). The robots of the paper's
group, Khepera IIIs, carry nine infrared sensors whose calibrated response
(:mod:`formation_lib.infrared`) is an intensity that falls off steeply with distance: half
of its readings pass the detection threshold at 0.117 m, and the nearer ones carry a 10-25 %
relative noise, which the steep table turns into millimetres of range noise.

The study flies the paper's two followers in every detection mode with the ideal sensor (the
paper's six beams of 0.30 m) and with the Khepera III's sensor set, at two formations:

* the paper's, D = 5 R_R, where the leader's nearest point is 0.17 m from the rim of a
  follower at its node, beyond the real sensor's reach: there the followers see the leader
  only in passing, while they close in, and in the rare readings that pass the threshold
  from 0.15-0.20 m (inferred short, at most 0.117 m);
* a closer one, D = 3.5 R_R, where that gap is 7.6 cm, well within reach. The bodies stay
  apart: at their nodes the followers are 7.6 cm clear of the leader and 0.39 m apart centre
  to centre, and over the study's runs never nearer than 1.8 cm to the leader, 0.21 m to
  each other, rim to rim (:func:`leader_gap`).

Both from the same random initial conditions (the Monte Carlo study's distribution,
:class:`~formation_lib.studies.montecarlo.InitialConditions`), the same draws in every mode
and sensor; run ``k`` has seed ``SEED + k``, which also seeds the sensor noise, so the same
beam of the same sample draws the same normal in both sensing modes. ``exact`` mode reads no
sensor and runs once per start.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import _validate as check
from .. import infrared
from ..parameters import MODE_TABLE, MODES, Formation, RobotParams, Scenario, SensorParams, khepera3_sensors
from ..sensing import cast_rays
from ..virtual_structure import secondary_target
from .batch import run_summaries
from .montecarlo import random_scenarios

#: [R_R] node distances D of the two formations: the paper's 5 R_R and one within reach.
#: choice: 3.5 R_R puts the leader's nearest point 7.6 cm from a follower's rim at its node
#: (3 R_R: 4.4 cm), where 80 % of the inferred ranges are within 4-6 mm of the truth, and
#: keeps the followers' bodies 7.6 cm clear of the leader's there.
FORMATIONS_RR = (5.0, 3.5)
#: The sensors compared: the paper's ideal beam and the Khepera III's infrared sensors.
SENSORS = ("ideal", "khepera3")
#: The two formations' node angles Phi [deg], the paper's.
PHI_DEG = (-120.0, 120.0)
SEED = 64  # any fixed value
#: [%] the band of the study's quantiles.
BAND = (10.0, 90.0)


def sensor_setup(name: str) -> SensorParams:
    """The sensors of ``name`` in ``SENSORS``: the paper's six ideal beams, or the Khepera III's nine."""
    check.choice("sensor", name, SENSORS)
    return SensorParams() if name == "ideal" else khepera3_sensors()


def formation_at(d_rr: float, radius: float = RobotParams().radius) -> Formation:
    """The paper's two-node formation with its nodes at ``d_rr`` R_R from the leader."""
    d = check.positive("d_rr", d_rr) * check.positive("radius", radius)
    return Formation(D=(d, d), phi_deg=PHI_DEG)


def leader_gap(poses, leader_pose, radius: float, side, fan: int = 1440) -> np.ndarray:
    """Distance [m] from each robot's rim to the leader's body, (N,); 0 where the bodies overlap.

    The shortest ray of a dense fan cast outwards from the rim
    (:func:`formation_lib.sensing.cast_rays`, ``fan`` directions): for a convex body it is the
    one towards the body's nearest point, whose range is that point's distance from the centre
    minus R_R, here overestimated by at most about ``(gap + R_R) (pi / fan)^2 / 2`` (1 um for
    the default fan). A rim point inside the body reads 0. NaN for a robot farther than 1 m.
    """
    directions = np.linspace(-np.pi, np.pi, int(fan), endpoint=False)
    _, ranges = cast_rays(np.atleast_2d(poses), radius, directions, 1.0, leader_pose, side)
    out = np.full(ranges.shape[0], np.nan)
    seen = np.isfinite(ranges).any(axis=1)
    out[seen] = np.nanmin(ranges[seen], axis=1)
    return out


def node_gap(scenario: Scenario) -> np.ndarray:
    """Distance [m] from the rim of each follower at its node to the leader (start pose), (N,)."""
    leader = scenario.leader.start_pose
    nodes = secondary_target(leader, np.asarray(scenario.formation.D), scenario.formation.phi)
    poses = np.column_stack([nodes, np.full(len(nodes), leader[2])])
    return leader_gap(poses, scenario.leader.start_pose, scenario.robot.radius, scenario.leader.side)


@dataclass(frozen=True)
class RealSensorStudy:
    """Steady-state errors with the ideal and the real sensor, at each formation.

    Attributes
    ----------
    runs : DataFrame
        One row per run: ``D_RR`` (node distance [R_R]), ``sensor`` (``"none"`` in exact mode),
        ``mode``, ``run``, ``error`` (formation error of the worse robot [m]),
        ``estimate_error`` (its detection error [m]), ``first_detection`` [s] (NaN: no robot
        ever detected the leader) and ``detected`` (whether some robot did).
    gaps : dict
        ``{D_RR: gap}``, the distance [m] from a follower's rim at its node to the leader.
    n_runs, seed : int
    """

    runs: pd.DataFrame
    gaps: dict
    n_runs: int
    seed: int


def real_sensor_study(
    n_runs: int = 40,
    formations=FORMATIONS_RR,
    sensors=SENSORS,
    modes=MODES,
    base: Scenario | None = None,
    seed: int = SEED,
    executor: Executor | None = None,
    progress: bool = False,
) -> RealSensorStudy:
    """Simulate ``n_runs`` random starts per formation, sensor and mode.

    Parameters
    ----------
    n_runs : int
        Random initial conditions per formation (the same in every mode and sensor).
    formations : sequence of float
        Node distances D [R_R].
    sensors : sequence of str
        From ``SENSORS``.
    modes : sequence of str
        Detection modes; ``exact`` runs once per start, with no sensor.
    base : Scenario, optional
        Everything else; default the paper's scenario.
    seed : int
        Seed of the initial conditions; run ``k`` simulates with seed ``seed + k``.
    executor, progress
        See :func:`~formation_lib.studies.batch.run_summaries`.
    """
    if not isinstance(n_runs, int) or isinstance(n_runs, bool) or n_runs < 1:
        raise ValueError(f"n_runs must be a positive integer, got {n_runs!r}")
    modes = tuple(check.choice("modes", m, MODES) for m in modes)
    sensors = tuple(check.choice("sensors", s, SENSORS) for s in sensors)
    base = Scenario() if base is None else check.instance("base", base, Scenario)
    todo, keys, gaps = [], [], {}
    for d_rr in formations:
        cfg = base.replace(formation=formation_at(d_rr, base.robot.radius), initial_poses=None)
        gaps[float(d_rr)] = float(np.max(node_gap(cfg)))
        drawn = random_scenarios(n_runs, cfg, seed)
        for mode in modes:
            for sensor in sensors if MODE_TABLE[mode].detects else ("none",):
                setup = base.sensors if sensor == "none" else sensor_setup(sensor)
                for k, sc in enumerate(drawn):
                    todo.append(sc.replace(mode=mode, sensors=setup))
                    keys.append((float(d_rr), sensor, mode, k))
    summaries = run_summaries(todo, executor, progress, desc="real sensor")
    rows = [
        dict(zip(("D_RR", "sensor", "mode", "run"), key))
        | {
            "error": s.worst_error,
            "estimate_error": s.worst_estimate_error,
            "first_detection": s.first_detection,
            "detected": bool(np.isfinite(s.first_detection)),
        }
        for key, s in zip(keys, summaries)
    ]
    return RealSensorStudy(runs=pd.DataFrame(rows), gaps=gaps, n_runs=n_runs, seed=seed)


def real_sensor_table(study: RealSensorStudy) -> pd.DataFrame:
    """Per formation, mode and sensor: median and 10-90 % of the errors [mm], runs detecting [%].

    A tidy frame, one row per ``(D_RR, mode, sensor)``: ``runs``, the steady-state formation
    error of the worse robot (``error median``, ``error 10 %``, ``error 90 %``), its detection
    error (``detection median``, ``detection 90 %``), all in mm, and ``detecting [%]``, the
    runs in which some robot ever detects the leader.
    """
    lo, hi = (b / 100.0 for b in BAND)
    g = study.runs.groupby(["D_RR", "mode", "sensor"], sort=False)
    mm = 1000.0
    table = pd.DataFrame(
        {
            "runs": g.size(),
            "error median [mm]": g["error"].median() * mm,
            f"error {BAND[0]:.0f} % [mm]": g["error"].quantile(lo) * mm,
            f"error {BAND[1]:.0f} % [mm]": g["error"].quantile(hi) * mm,
            "detection median [mm]": g["estimate_error"].median() * mm,
            f"detection {BAND[1]:.0f} % [mm]": g["estimate_error"].quantile(hi) * mm,
            "detecting [%]": g["detected"].mean() * 100.0,
        }
    )
    return table.reset_index()


def median_error(study: RealSensorStudy, d_rr: float, mode: str, sensor: str) -> float:
    """Median steady-state error of the worse robot [m] for one formation, mode and sensor."""
    r = study.runs
    sel = np.isclose(r["D_RR"], d_rr) & (r["mode"] == mode) & (r["sensor"] == sensor)
    if not sel.any():
        raise ValueError(f"the study has no runs at D = {d_rr} R_R, mode {mode!r}, sensor {sensor!r}")
    return float(r.loc[sel, "error"].median())


#: Colours of the sensors in the study's figures.
COLORS = {"none": "0.35", "ideal": "tab:blue", "khepera3": "tab:red"}
LABELS = {"none": "exact (no sensor)", "ideal": "ideal beam, 0.30 m", "khepera3": "Khepera III infrared"}


def plot_real_sensor(study: RealSensorStudy, axes=None):
    """Steady-state error per mode (median, bar 10-90 %), ideal against real sensor, one panel a formation."""
    import matplotlib.pyplot as plt

    from ..view.plotting import MODE_TITLES

    table = real_sensor_table(study)
    forms = list(dict.fromkeys(table["D_RR"]))
    if axes is None:
        fig, axes = plt.subplots(
            1, len(forms), figsize=(4.8 * len(forms), 4.2), sharey=True, layout="constrained", squeeze=False
        )
        axes = axes[0]
    else:
        axes = np.atleast_1d(axes)
        fig = axes[0].figure
    modes = [m for m in MODES if m in set(table["mode"])]
    offset = {"none": 0.0, "ideal": -0.15, "khepera3": 0.15}
    lo, hi = (f"error {b:.0f} % [mm]" for b in BAND)
    for ax, d_rr in zip(axes, forms):
        for row in table[table["D_RR"] == d_rr].to_dict("records"):
            sensor = row["sensor"]
            x = modes.index(row["mode"]) + offset[sensor]
            med, low, high = row["error median [mm]"], row[lo], row[hi]
            ax.errorbar(
                x,
                med,
                yerr=[[med - low], [high - med]],
                fmt="o",
                ms=6,
                capsize=3,
                color=COLORS[sensor],
                label=LABELS[sensor],
            )
            if sensor != "none":
                ax.annotate(
                    f"{row['detecting [%]']:.0f} %",
                    (x, high),
                    xytext=(0, 4),
                    textcoords="offset points",
                    ha="center",
                    fontsize=7,
                    color=COLORS[sensor],
                )
        ax.set_xticks(
            range(len(modes)), [MODE_TITLES[m].replace("detection ", "") for m in modes], fontsize=8
        )
        ax.set_xlim(-0.5, len(modes) - 0.5)
        ax.set_yscale("log")
        gap = study.gaps.get(d_rr, np.nan)
        ax.set_title(f"D = {d_rr:g} $R_R$: leader {100 * gap:.1f} cm from the rim at the node", fontsize=9)
        ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    axes[0].set_ylabel("steady-state error, worse robot [mm]")
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    axes[-1].legend(unique.values(), unique.keys(), fontsize=7, loc="lower right")
    fig.suptitle(
        f"{study.n_runs} random starts; median, bar {BAND[0]:.0f}-{BAND[1]:.0f} %; "
        "% = runs in which some robot detects",
        fontsize=9,
    )
    return fig


# --------------------------------------------------------------------------- the sensor's response


@dataclass(frozen=True)
class SensorResponse:
    """The Khepera III sensor's response over a range of true distances.

    Attributes
    ----------
    frame : DataFrame
        One row per true distance ``distance`` [m]: the noiseless ``reading`` and its
        10-90 % band ``reading 10 %``, ``reading 90 %`` (from the table's relative noise),
        ``detect`` (the fraction of readings that pass the threshold) and the inferred range
        of those that pass, ``inferred 10 %``, ``inferred median``, ``inferred 90 %`` [m]
        (NaN where fewer than ``min_hits`` pass).
    draws : int
        Noisy readings per distance.
    """

    frame: pd.DataFrame
    draws: int


def sensor_response(
    distances=None, draws: int = 4000, seed: int = SEED, min_hits: int = 40
) -> SensorResponse:
    """Draw ``draws`` noisy readings at each true distance [m] (default 0 to 0.25 m) through the model.

    The readings' band follows from the table (reading times ``1 + s z`` at the normal's 10 and
    90 % quantiles, clipped at 0); the inferred ranges are :func:`formation_lib.infrared.measure`
    itself, on ``draws`` copies of each distance.
    """
    from statistics import NormalDist

    d = (
        np.linspace(0.0, 0.25, 251)
        if distances is None
        else check.real_array("distances", distances, low=0.0)
    )
    d = np.atleast_1d(d)
    if not isinstance(draws, int) or draws < 1:
        raise ValueError(f"draws must be a positive integer, got {draws!r}")
    value, rel = infrared.readings(d), infrared.relative_noises(d)
    z = NormalDist().inv_cdf(BAND[1] / 100.0)
    inferred = infrared.measure_ranges(np.repeat(d[:, None], draws, axis=1), np.random.default_rng(seed))
    hits = np.isfinite(inferred)
    frame = pd.DataFrame({"distance": d, "reading": value})
    frame[f"reading {BAND[0]:.0f} %"] = np.maximum(value * (1.0 - z * rel), 0.0)
    frame[f"reading {BAND[1]:.0f} %"] = value * (1.0 + z * rel)
    frame["detect"] = hits.mean(axis=1)
    enough = hits.sum(axis=1) >= min_hits
    q = np.full((len(d), 3), np.nan)
    if enough.any():
        q[enough] = np.nanquantile(inferred[enough], [BAND[0] / 100.0, 0.5, BAND[1] / 100.0], axis=1).T
    frame[f"inferred {BAND[0]:.0f} %"], frame["inferred median"], frame[f"inferred {BAND[1]:.0f} %"] = q.T
    return SensorResponse(frame=frame, draws=draws)


def plot_response(response: SensorResponse, axes=None, gaps: dict | None = None):
    """The sensor in three panels: reading against distance (band 10-90 %), the range inferred
    against the true one (band 10-90 %, the ideal beam for contrast), and the chance of a detection.

    ``gaps``, ``{label: distance [m]}``, marks distances in every panel (default: the rim-to-leader
    gaps of the study's formations at their nodes).
    """
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(1, 3, figsize=(12.0, 3.8), layout="constrained")
    else:
        fig = axes[0].figure
    f = response.frame
    cm = 100.0 * f["distance"].to_numpy()
    lo, hi = (f"{b:.0f} %" for b in BAND)
    if gaps is None:
        gaps = {
            f"node at {d:g} $R_R$": float(np.max(node_gap(Scenario(formation=formation_at(d)))))
            for d in FORMATIONS_RR
        }
    reach = float(infrared.inferred_range(infrared.THRESHOLD))

    ax = axes[0]
    ax.fill_between(
        cm, np.maximum(f[f"reading {lo}"], 1.0), f[f"reading {hi}"], color="tab:red", alpha=0.2, lw=0
    )
    ax.plot(cm, f["reading"], color="tab:red", label="reading (table)")
    table = infrared.TABLE_DISTANCE <= f["distance"].max()
    ax.plot(
        100.0 * infrared.TABLE_DISTANCE[table], infrared.TABLE_READING[table], "k.", ms=4, label="table rows"
    )
    ax.axhline(infrared.THRESHOLD, color="0.3", lw=0.8, ls="--", label=f"threshold {infrared.THRESHOLD:g}")
    ax.set_yscale("log")
    ax.set_ylim(1.0, 6000.0)
    ax.set_xlabel("true distance from the sensor [cm]")
    ax.set_ylabel("reading (reflected intensity) [-]")
    ax.set_title(f"response, band {BAND[0]:.0f}-{BAND[1]:.0f} %", fontsize=9)

    ax = axes[1]
    ideal = np.where(f["distance"] <= SensorParams().max_range, cm, np.nan)
    ax.plot(cm, ideal, color="tab:blue", lw=1.0, ls=":", label="ideal beam")
    ax.fill_between(
        cm, 100.0 * f[f"inferred {lo}"], 100.0 * f[f"inferred {hi}"], color="tab:red", alpha=0.2, lw=0
    )
    ax.plot(cm, 100.0 * f["inferred median"], color="tab:red", label="inferred (median of hits)")
    ax.axhline(100.0 * reach, color="0.3", lw=0.8, ls="--", label=f"longest inferred, {100 * reach:.1f} cm")
    ax.set_xlabel("true distance from the sensor [cm]")
    ax.set_ylabel("range the robot infers [cm]")
    ax.set_title(f"inferred range, band {BAND[0]:.0f}-{BAND[1]:.0f} % of the hits", fontsize=9)

    ax = axes[2]
    ax.plot(cm, 100.0 * f["detect"], color="tab:red")
    ax.set_ylim(-3.0, 103.0)
    ax.set_xlabel("true distance from the sensor [cm]")
    ax.set_ylabel("readings over the threshold [%]")
    ax.set_title(f"chance of a detection ({response.draws} draws per distance)", fontsize=9)

    styles = iter(["-.", (0, (1, 1)), (0, (5, 2)), (0, (3, 1, 1, 1))])
    for label, gap in gaps.items():
        ls = next(styles, "-.")
        for a in axes:
            a.axvline(100.0 * gap, color="0.45", lw=0.9, ls=ls, label=label)
    for a in axes:
        a.set_xlim(cm.min(), cm.max())
        a.grid(True, lw=0.3, alpha=0.6)
        a.legend(fontsize=7, loc="best")
    return fig
