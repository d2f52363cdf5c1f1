"""Enclosing methods side by side: the heuristic, Khachiyan's MVEE, the PCA ellipse, the circle.

Two comparisons:

* **On the same data.** The followers' paths of the paper's ``exact`` run (they hold their
  nodes, so the data are those a well-behaved formation gathers) are replayed against two
  leader bodies of the same area: the paper's square (side 0.13 m) and an elongated
  rectangle (0.26 m x 0.065 m, length along the heading), the kind of shape for which the
  paper prefers ellipses to circles (section IV). The range points are gathered in the
  leader's own frame, so the true centre is the origin and no carried-data error enters.
  Each method gets the same snapshots of the accumulated data (pooled, and each robot's
  own) and is scored by its centre error, its area relative to the minimum-volume ellipse,
  whether it encloses every point, and its time per call.
* **In the loop.** Each method is the detector of the paper's scenario
  (``DetectionParams.method``), in ``separate`` and ``cooperative`` mode.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import Executor
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from .. import _validate as check
from ..enclosing import METHODS, get_method
from ..hull import convex_hull
from ..parameters import MODES, Scenario
from ..scenarios import DETECTING
from ..sensing import cast_rays
from ..simulation import simulate
from .batch import run_summaries

#: [m] (length, width) of the bodies compared. choice: the paper's square, and a rectangle
#: of the same area four times as long as it is wide (a small cart or a bench).
BODIES = {"square": (0.13, 0.13), "rectangle": (0.26, 0.065)}
#: [s] times at which the accumulated data are snapshotted: the approach (first points),
#: the straight stretch, the curve and after it.
SNAPSHOT_TIMES = (1.0, 2.0, 3.0, 5.0, 8.0, 10.0, 12.0, 15.0, 20.0, 30.0)
#: [m] distance outside an ellipse still counted as enclosed (rounding of the fits)
ENCLOSE_TOL = 1e-9
#: calls per timing (the median is reported)
TIMING_CALLS = 5


def leader_frame_data(body, base: Scenario | None = None, times=SNAPSHOT_TIMES) -> list[dict]:
    """Snapshots of the range data on ``body`` gathered along the followers' exact-mode paths.

    Parameters
    ----------
    body : (float, float)
        ``(length, width)`` of the leader's body [m].
    base : Scenario, optional
        Scenario whose ``exact`` run gives the followers' paths; default the paper's.
    times : sequence of float
        Snapshot times [s].

    Returns
    -------
    list of dict
        ``{"source", "t", "points"}``: source ``"pooled"`` or ``"robot i"``, time [s], and the
        accumulated points in the leader's frame (origin at its centre, x along its heading).
    """
    base = Scenario() if base is None else base
    run = simulate(base.replace(mode="exact"), warn=False)
    sc = run.scenario
    ks = {int(round(t / sc.dt)): float(t) for t in times if 0.0 < t <= sc.duration}
    n = sc.n_robots
    acc = [[] for _ in range(n)]
    out = []
    for k in range(max(ks) + 1):
        hits, _ = cast_rays(
            run.pose[k], sc.robot.radius, sc.sensors.directions, sc.sensors.max_range, run.leader[k], body
        )
        x, y, th = run.leader[k]
        c, s = np.cos(th), np.sin(th)
        for i in range(n):
            rel = hits[i] - (x, y)
            local = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]])
            acc[i].append(local[np.isfinite(local).all(axis=1)])
        if k in ks:
            own = [np.vstack(a) for a in acc]
            for name, pts in [("pooled", np.vstack(own))] + [
                (f"robot {i + 1}", p) for i, p in enumerate(own)
            ]:
                if len(pts) >= 3:
                    out.append({"source": name, "t": ks[k], "points": pts})
    return out


def _timed(fit, points, eps, calls):
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        e = fit(points, eps)
        times.append(time.perf_counter() - t0)
    return e, float(np.median(times))


@dataclass(frozen=True)
class MethodComparison:
    """Every method on every snapshot of every body.

    Attributes
    ----------
    scores : DataFrame
        One row per body, snapshot and method: ``body``, ``source``, ``t`` [s], ``n_points``,
        ``method``, ``center_error`` [m], ``area`` [m^2], ``area_ratio`` (to the MVEE's),
        ``encloses`` (every point within ``ENCLOSE_TOL``), ``time`` per call [s].
    ellipses : dict
        ``{(body, source, t, method): (h, k, a, b, angle)}``, for drawing.
    data : dict
        ``{(body, source, t): points}``.
    """

    scores: pd.DataFrame
    ellipses: dict
    data: dict


def compare_methods(
    methods=tuple(METHODS),
    bodies=None,
    base: Scenario | None = None,
    times=SNAPSHOT_TIMES,
    timing_calls=TIMING_CALLS,
) -> MethodComparison:
    """Fit every method to the same snapshots of range data (see the module notes).

    Each method gets what the point store gives it in the loop: the convex hull of the data
    for a hull-invariant method (the same ellipse, fewer points), every point otherwise; so
    the time per call is the detector's cost per sample in a simulation.
    """
    methods = tuple(get_method(m).name for m in methods)
    if "mvee" not in methods:
        methods += ("mvee",)  # the area reference
    bodies = BODIES if bodies is None else dict(bodies)
    eps = (Scenario() if base is None else base).detection.eps
    rows, ellipses, data = [], {}, {}
    for body, size in bodies.items():
        for snap in leader_frame_data(size, base, times):
            key = (body, snap["source"], snap["t"])
            pts = snap["points"]
            data[key] = pts
            hull = convex_hull(pts)
            fits = {}
            for m in methods:
                meth = get_method(m)
                fits[m] = _timed(meth.fit, hull if meth.hull_invariant else pts, eps, timing_calls)
            ref = fits["mvee"][0].area
            for m, (e, dt) in fits.items():
                ellipses[key + (m,)] = (*e.center, e.a, e.b, e.angle)
                rows.append(
                    {
                        "body": body,
                        "source": snap["source"],
                        "t": snap["t"],
                        "n_points": len(pts),
                        "method": m,
                        "center_error": float(np.hypot(*e.center)),
                        "area": e.area,
                        "area_ratio": e.area / ref if ref > 0 else np.nan,
                        "encloses": bool(e.contains(pts, ENCLOSE_TOL).all()),
                        "time": dt,
                    }
                )
    return MethodComparison(scores=pd.DataFrame(rows), ellipses=ellipses, data=data)


#: The column of :func:`method_table` that a measurement of the machine fills: it differs from
#: run to run and from machine to machine, unlike every other column.
TIME_COLUMN = "time per call, median [us]"


def method_table(comparison: MethodComparison, timing: bool = True) -> pd.DataFrame:
    """Per body and method: median centre error [mm], median area ratio, enclosing share, time [us].

    ``timing=False`` leaves out the time per call (:data:`TIME_COLUMN`), the one column that
    is not the same on every machine: the table is then reproducible to the byte.
    """
    g = comparison.scores.groupby(["body", "method"], sort=False)
    columns = {
        "centre error, median [mm]": g["center_error"].median() * 1000.0,
        "centre error, max [mm]": g["center_error"].max() * 1000.0,
        "area / MVEE, median": g["area_ratio"].median(),
        "encloses all points [%]": g["encloses"].mean() * 100.0,
    }
    if timing:
        columns[TIME_COLUMN] = g["time"].median() * 1e6
    return pd.DataFrame(columns)


def methods_in_simulation(
    methods=tuple(METHODS),
    modes=DETECTING,
    base: Scenario | None = None,
    executor: Executor | None = None,
    progress: bool = False,
) -> pd.DataFrame:
    """Steady-state formation and detection error with each method as the in-loop detector.

    Returns
    -------
    DataFrame
        One row per method and mode: ``method``, ``mode``, ``error`` and ``estimate_error``
        (worse robot) [m], ``first_detection`` [s].
    """
    base = Scenario() if base is None else base
    for m in modes:
        check.choice("modes", m, MODES)
    todo = [
        base.replace(mode=mode, detection=replace(base.detection, method=get_method(m).name))
        for m in methods
        for mode in modes
    ]
    summaries = run_summaries(todo, executor, progress, desc="methods in the loop")
    return pd.DataFrame(
        [
            {
                "method": sc.detection.method,
                "mode": sc.mode,
                "error": s.worst_error,
                "estimate_error": s.worst_estimate_error,
                "first_detection": s.first_detection,
            }
            for sc, s in zip(todo, summaries)
        ]
    )


METHOD_COLORS = {
    "heuristic": "tab:red",
    "mvee": "tab:blue",
    "pca": "tab:green",
    "circle": "tab:purple",
    "consensus": "tab:brown",
}


#: [m] two ellipses whose outlines lie within this distance of each other are drawn as one
#: (:func:`coinciding`). choice: 1 mm, about one line width at the scale of
#: :func:`plot_snapshot` (a 0.2 m wide panel), where two outlines closer than that look like one.
COINCIDE_TOL = 1e-3
#: directions at which two outlines are compared (:func:`outline_distance`)
_DIRECTIONS = 720


def _support(params, u):
    """Support function of the filled ellipse ``(h, k, a, b, angle)`` in the directions ``u`` (m, 2)."""
    h, k, a, b, angle = params
    c, s = np.cos(angle), np.sin(angle)
    along = u[:, 0] * c + u[:, 1] * s
    across = -u[:, 0] * s + u[:, 1] * c
    return u[:, 0] * h + u[:, 1] * k + np.sqrt((a * along) ** 2 + (b * across) ** 2)


def outline_distance(p, q) -> float:
    """Hausdorff distance [m] between two filled ellipses, each ``(h, k, a, b, angle)``.

    For convex sets it is the largest difference of their support functions over all
    directions, here taken over ``_DIRECTIONS`` evenly spaced ones (the angle of a circle,
    which means nothing, does not enter). NaN if either ellipse is undefined.
    """
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        return float("nan")
    phi = np.linspace(0.0, 2.0 * np.pi, _DIRECTIONS, endpoint=False)
    u = np.column_stack([np.cos(phi), np.sin(phi)])
    return float(np.max(np.abs(_support(p, u) - _support(q, u))))


def coinciding(ellipses: dict, tol: float = COINCIDE_TOL) -> list[list]:
    """Group ellipses whose outlines are all within ``tol`` [m] of each other.

    Parameters
    ----------
    ellipses : dict
        ``{name: (h, k, a, b, angle)}``, in drawing order.
    tol : float
        Largest :func:`outline_distance` [m] within a group (every pair of it).

    Returns
    -------
    list of list
        The names, grouped, each group and the groups in the order of ``ellipses``; an ellipse
        that coincides with no other is a group of its own.
    """
    tol = check.non_negative("tol", tol)
    groups: list[list] = []
    for name, params in ellipses.items():
        for group in groups:
            d = [outline_distance(params, ellipses[other]) for other in group]
            if all(x <= tol for x in d):  # NaN never coincides
                group.append(name)
                break
        else:
            groups.append([name])
    return groups


def _body_outline(size):
    hx, hy = 0.5 * np.asarray(size, dtype=float)
    return np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])


def plot_snapshot(
    comparison: MethodComparison,
    body: str,
    source: str = "pooled",
    t: float | None = None,
    ax=None,
    tol: float = COINCIDE_TOL,
):
    """One snapshot: the body, its range points and every method's ellipse (leader frame, mm).

    Ellipses that coincide within ``tol`` [m] (:func:`coinciding`) would hide one another:
    they are drawn as one outline, dashed alternately in each one's colour, and named in one
    legend entry that says how far apart they are; every other ellipse is drawn solid.
    """
    import matplotlib.pyplot as plt
    from matplotlib.legend_handler import HandlerTuple
    from matplotlib.patches import Polygon
    from matplotlib.ticker import MaxNLocator

    from ..view.plotting import draw_ellipse

    keys = [k for k in comparison.data if k[0] == body and k[1] == source]
    if not keys:
        raise ValueError(f"body and source must name a snapshot; got {body!r}, {source!r}")
    key = max(keys, key=lambda k: k[2]) if t is None else min(keys, key=lambda k: abs(k[2] - t))
    fig, ax = plt.subplots(figsize=(4.8, 4.4), layout="constrained") if ax is None else (ax.figure, ax)
    mm = 1000.0
    size = BODIES.get(body)
    if size is not None:
        ax.add_patch(Polygon(mm * _body_outline(size), closed=True, fc="0.9", ec="0.2", lw=0.8))
    pts = mm * comparison.data[key]
    (points,) = ax.plot(pts[:, 0], pts[:, 1], ".", ms=1.5, color="0.3")
    entries = [(points, f"{len(pts)} range points")]
    fits = {k[3]: params for k, params in comparison.ellipses.items() if k[:3] == key}
    dash = 6.0  # [pt] one colour's dash of a shared outline
    for group in coinciding(fits, tol):
        n = len(group)
        lines = []
        for j, m in enumerate(group):
            col = METHOD_COLORS.get(m, "0.5")
            style = {"color": col, "lw": 1.2} | ({} if n == 1 else {"ls": (j * dash, (dash, (n - 1) * dash))})
            h, k, a, b, angle = fits[m]
            draw_ellipse(ax, (mm * h, mm * k, mm * a, mm * b, angle), **style)
            ax.plot(mm * h, mm * k, "+", color=col, ms=7)
            lines.append(ax.plot([], [], **style)[0])
        if n == 1:
            entries.append((lines[0], group[0]))
        else:
            apart = max(outline_distance(fits[p], fits[q]) for p in group for q in group)
            within = max(math.ceil(round(10.0 * mm * apart, 6)) / 10.0, 0.1)  # [mm] rounded up
            entries.append((tuple(lines), f"{' = '.join(group)} (coincide within {within:.1f} mm)"))
    (centre,) = ax.plot(0, 0, "kx", ms=6)
    entries.append((centre, "true centre"))
    ax.set_aspect("equal", adjustable="datalim")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
    ax.set_xlabel("x, leader frame [mm]")
    ax.set_ylabel("y, leader frame [mm]")
    ax.set_title(f"{body}, {source} data at t = {key[2]:g} s", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(
        [h for h, _ in entries],
        [label for _, label in entries],
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.14),
        ncols=2,
        handler_map={tuple: HandlerTuple(ndivide=1, pad=0.0)},
    )
    return fig


def plot_method_scores(comparison: MethodComparison, axes=None):
    """Centre error and area ratio of every method on both bodies (medians over the snapshots).

    The time per call is left out on purpose: figures are byte-reproducible, timings are
    not (they are in :func:`method_table`).
    """
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.8), layout="constrained")
    else:
        fig = axes[0].figure
    table = method_table(comparison)
    bodies = list(dict.fromkeys(comparison.scores["body"]))
    methods = list(dict.fromkeys(comparison.scores["method"]))
    width = 0.8 / len(methods)
    for ax, column, label in (
        (axes[0], "centre error, median [mm]", "centre error, median over snapshots [mm]"),
        (axes[1], "area / MVEE, median", "area / area of the MVEE, median"),
    ):
        for j, m in enumerate(methods):
            vals = [table.loc[(b, m), column] for b in bodies]
            ax.bar(
                np.arange(len(bodies)) + (j - (len(methods) - 1) / 2) * width,
                vals,
                width,
                color=METHOD_COLORS.get(m, "0.5"),
                label=m,
            )
        ax.set_xticks(range(len(bodies)), bodies)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    axes[1].axhline(1.0, color="0.3", lw=0.8)
    axes[0].legend(fontsize=8)
    return fig
