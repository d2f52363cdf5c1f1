"""Range noise and outliers: when does the heuristic break, and what does a robust detector cost?

The paper's readings are noiseless and free of outliers (section IV) and it names both as
future work (section VI). The sensor model of :func:`formation_lib.sensing.corrupt_ranges`
adds Gaussian range noise of standard deviation sigma_r and, with probability p per beam
and sample, an outlier: a range uniform over the sensor's reach. The heuristic encloses
every point it has ever stored, so a single outlier on the hull moves its centre for the
rest of the run; the ``consensus`` detector of :mod:`formation_lib.enclosing` keeps only
points confirmed by others nearby.

Both sweeps keep the paper's initial conditions and vary the noise seed only, so they
isolate the sensor's effect. ``exact`` mode never reads its sensors and is the reference.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from .. import _validate as check
from ..parameters import Scenario
from ..scenarios import DETECTING
from .batch import run_summaries

#: [m] range noise levels sigma_r of the noise sweep (0 to 1 cm; a good IR sensor at 30 cm
#: is of the order of a few mm).
SIGMAS = (0.0, 0.001, 0.002, 0.005, 0.01)
#: [-] outlier probabilities per beam and sample of the outlier sweep.
OUTLIER_PROBS = (0.0, 0.001, 0.003, 0.01, 0.03)
METHODS = ("heuristic", "consensus")
#: The modes compared: those that detect the leader (``exact`` mode is the reference).
MODES = DETECTING
#: n_data before the first detection in both sweeps. choice: 30 rather than the paper's 3:
#: with outliers the first three points are often all spurious (the robots read nothing
#: true before they come within range), and no detector can tell from three points which
#: to trust. The same value for every method keeps the comparison fair.
MIN_POINTS = 30
SEED = 7


@dataclass(frozen=True)
class NoiseStudy:
    """Steady-state errors against sigma_r and against the outlier probability.

    Attributes
    ----------
    runs : DataFrame
        One row per run: ``sweep`` ("noise" or "outliers"), ``sigma`` [m], ``outlier_prob``,
        ``method``, ``mode``, ``rep``, ``error`` (formation error of the worse robot [m]) and
        ``estimate_error`` (its detection error [m]).
    exact_error : float
        Steady-state error of the ``exact`` run, the reference [m].
    """

    runs: pd.DataFrame
    exact_error: float


def conditions(sigmas=SIGMAS, outlier_probs=OUTLIER_PROBS) -> list[tuple[str, float, float]]:
    """The ``(sweep, sigma, outlier_prob)`` points of both sweeps (outliers without noise)."""
    pts = [("noise", float(s), 0.0) for s in sigmas]
    pts += [("outliers", 0.0, float(p)) for p in outlier_probs]
    return pts


@dataclass(frozen=True)
class Detectors:
    """The detectors the study compares: every enclosing method in every mode, all waiting for
    the same number of points before their first detection.

    Attributes
    ----------
    methods : tuple of str
        Enclosing methods (``DetectionParams.method``).
    modes : tuple of {"separate", "cooperative"}
    min_points : int
        n_data before the first detection, for every method (see ``MIN_POINTS``).
    """

    methods: tuple[str, ...] = METHODS
    modes: tuple[str, ...] = MODES
    min_points: int = MIN_POINTS

    def __post_init__(self):
        for m in self.modes:
            check.choice("modes", m, MODES)


def noise_study(
    sigmas=SIGMAS,
    outlier_probs=OUTLIER_PROBS,
    detectors: Detectors | None = None,
    reps: int = 5,
    base: Scenario | None = None,
    seed: int = SEED,
    executor: Executor | None = None,
    progress: bool = False,
) -> NoiseStudy:
    """Formation and detection error for every noise level, outlier rate, method and mode.

    Parameters
    ----------
    sigmas : sequence of float
        Range noise levels [m], swept without outliers.
    outlier_probs : sequence of float
        Outlier probabilities, swept without range noise.
    detectors : Detectors, optional
        The methods, modes and n_data compared; default every method of ``METHODS`` in every
        mode of ``MODES`` with ``MIN_POINTS``.
    reps : int
        Noise seeds per point (``seed``, ``seed + 1``, ...); a noiseless point runs once.
    base : Scenario, optional
        Default: the paper's scenario.
    executor, progress
        See :func:`~formation_lib.studies.batch.run_summaries`.
    """
    if not isinstance(reps, int) or reps < 1:
        raise ValueError(f"reps must be a positive integer, got {reps!r}")
    detectors = Detectors() if detectors is None else check.instance("detectors", detectors, Detectors)
    base = Scenario() if base is None else base
    todo, keys = [], []
    for sweep, sigma, p in conditions(sigmas, outlier_probs):
        sensors = replace(base.sensors, noise_std=sigma, outlier_prob=p)  # validated again
        for method in detectors.methods:
            det = replace(base.detection, method=method, min_points=detectors.min_points)
            for mode in detectors.modes:
                for rep in range(1 if sigma == 0.0 and p == 0.0 else reps):
                    todo.append(base.replace(mode=mode, sensors=sensors, detection=det, seed=seed + rep))
                    keys.append((sweep, sigma, p, method, mode, rep))
    todo.append(base.replace(mode="exact"))
    summaries = run_summaries(todo, executor, progress, desc="noise and outliers")
    exact = summaries.pop()
    rows = [
        dict(zip(("sweep", "sigma", "outlier_prob", "method", "mode", "rep"), k))
        | {"error": s.worst_error, "estimate_error": s.worst_estimate_error}
        for k, s in zip(keys, summaries)
    ]
    return NoiseStudy(runs=pd.DataFrame(rows), exact_error=exact.worst_error)


def median_table(study: NoiseStudy, sweep: str) -> pd.DataFrame:
    """Median formation error [mm] per level of ``sweep`` (rows) and mode/method (columns)."""
    check.choice("sweep", sweep, ("noise", "outliers"))
    level = "sigma" if sweep == "noise" else "outlier_prob"
    runs = study.runs[study.runs["sweep"] == sweep]
    table = (
        runs.pivot_table(index=level, columns=["mode", "method"], values="error", aggfunc="median") * 1000.0
    )
    if sweep == "noise":
        table.index = pd.Index(np.round(table.index * 1000.0, 6), name="sigma_r [mm]")
    else:
        table.index.name = "outlier probability"
    return table


def plot_noise_study(study: NoiseStudy, axes=None):
    """Median steady-state error (band: 25-75 %) against sigma_r and against p, per mode/method."""
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(9.6, 4.0), sharey=True, layout="constrained")
    else:
        fig = axes[0].figure
    colors = {"separate": "tab:orange", "cooperative": "tab:blue"}
    styles = {"heuristic": "-", "consensus": "--", "mvee": "-.", "pca": ":", "circle": "-."}
    for ax, sweep, level, scale, label in (
        (axes[0], "noise", "sigma", 1000.0, r"range noise $\sigma_r$ [mm]"),
        (axes[1], "outliers", "outlier_prob", 100.0, "outlier probability per beam and sample [%]"),
    ):
        runs = study.runs[study.runs["sweep"] == sweep]
        for (mode, method), grp in runs.groupby(["mode", "method"], sort=False):
            q = grp.groupby(level)["error"].quantile([0.25, 0.5, 0.75]).unstack() * 1000.0
            x = q.index.to_numpy() * scale
            col = colors.get(mode, "0.3")
            ax.plot(
                x, q[0.5], styles.get(method, "-"), color=col, marker="o", ms=3, label=f"{mode}, {method}"
            )
            ax.fill_between(x, q[0.25], q[0.75], color=col, alpha=0.12, lw=0)
        ax.axhline(study.exact_error * 1000.0, color="0.3", lw=0.8, ls=":", label="exact leader position")
        linthresh = scale * 0.001  # 1 mm, 0.1 %: the smallest non-zero levels
        ax.set_xscale("symlog", linthresh=linthresh)
        ax.set_xlim(-0.2 * linthresh, runs[level].max() * scale * 1.3)
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[0].set_ylabel("steady-state error, worse robot [mm]")
    axes[0].set_title("Gaussian range noise", fontsize=10)
    axes[1].set_title("outliers", fontsize=10)
    axes[1].legend(fontsize=7, loc="upper left")
    return fig
