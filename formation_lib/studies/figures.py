"""Every study's figures and tables from one call (``python -m formation_lib.studies figures``).

Figures go through :func:`formation_lib.view.figures.save_figure` (no time stamps: the same code
and library versions give the same bytes); tables are written atomically as CSV (every run)
and Markdown (the summary). Nothing that depends on the machine or the run (a timing, a
date, a path, a worker count) goes into them: the same code gives the same tables, so a
rerun leaves the tracked ones unchanged. The one measurement the studies make, the methods'
time per call, goes to ``timings/`` beside the tables (:data:`TIMINGS`), which git ignores.
A caption that names a function takes the name from the function itself (:func:`qualified`).

In the ``paper`` style (:mod:`formation_lib.view.styles`) a figure is one IEEE column wide,
its side-by-side panels stacked into one column, unless the stack would be taller than
:data:`TALLEST_COLUMN`: then it takes both columns (7.16 in), two panels a row; the validity
map and its intervals take both, a row per slice and a column per claim.
"""

from __future__ import annotations

import importlib.util
import os
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from .. import _validate as check
from ..claims import C1_BOUND
from ..files import atomic_write as _atomic_write
from ..parameters import Scenario
from ..view.figures import save_figure
from ..view.styles import DEFAULT_STYLE, FigureStyle, figure_style, get_style
from . import (
    drives,
    irsim_agreement,
    methods,
    montecarlo,
    obstacles,
    real_information,
    real_sensor,
    robots,
    robustness,
    validity,
    validity_regions,
)
from .batch import SerialExecutor

#: Folder, under the tables' folder, of the measurements of the machine (untracked).
TIMINGS = "timings"
#: Folder, under the tables' folder, of the studies' cached runs (untracked): rerun with the
#: same scenarios and code, a study reads its runs back instead of simulating them again.
CACHE = "cache"
#: The studies that ``make_study_figures(only=...)`` runs alone.
ONLY = ("validity", "irsim", "real_information")

#: environment variable that selects the short sizes (set by the test harness)
SHORT_ENV = "FORMATION_LAB_SHORT"


def short_run() -> bool:
    """Whether ``FORMATION_LAB_SHORT=1`` asks for the short sizes."""
    return os.environ.get(SHORT_ENV, "") == "1"


@dataclass(frozen=True)
class StudySizes:
    """How big each study is: the full sizes are those the README reports."""

    mc_runs: int = 200  # random initial conditions per mode (the issue asks >= 200)
    noise_reps: int = 5  # noise seeds per noise level / outlier rate
    robots_reps: int = 5  # random initial conditions per N and sensor set-up
    beams: tuple[int, ...] = (3, 6, 12)  # beam counts of the robots study
    ranges: tuple[float, ...] = (0.20, 0.30, 0.40)  # [m] sensor ranges of the robots study
    validity_starts: int = validity.STARTS  # random starts per cell of the validity map (>= 20)
    real_sensor_runs: int = 40  # random starts per formation of the real-sensor study (>= 20)
    real_information_starts: int = real_information.STARTS  # random starts per point (>= 100)
    drive_starts: int = drives.STARTS  # random starts per cell and drive of the drive study (>= 200)
    obstacle_worlds: int = obstacles.N_WORLDS  # random cluttered worlds of the obstacle study
    hard_worlds: int = obstacles.HARD_WORLDS  # hard worlds of the obstacle study (>= 1000)
    many_orientations: int = len(obstacles.ORIENTATIONS)  # object turns of "one ellipse or many"
    irsim_starts: int = irsim_agreement.STARTS  # random starts per mode in both simulators (>= 50)
    duration: float = 30.0  # [s] every run: the paper scenario's

    @classmethod
    def short(cls) -> StudySizes:
        """Tiny sizes for tests and FORMATION_LAB_SHORT=1: the pipeline, not the answer."""
        return cls(
            mc_runs=3,
            noise_reps=1,
            robots_reps=1,
            beams=(6,),
            ranges=(0.30,),
            validity_starts=2,
            real_sensor_runs=2,
            real_information_starts=2,
            drive_starts=2,
            obstacle_worlds=3,
            hard_worlds=2,
            many_orientations=1,
            irsim_starts=2,
            duration=6.0,
        )


def run_sizes() -> StudySizes:
    """The sizes to run: the short ones when :func:`short_run` asks for them, else the full ones.

    The notebooks take their sizes from here, so that their text needs no word about how the
    short sizes are asked for."""
    return StudySizes.short() if short_run() else StudySizes()


def sweep_executor() -> Executor | None:
    """Where a notebook's sweeps run: at the short sizes a few runs, in this process
    (:class:`~formation_lib.studies.batch.SerialExecutor`); else ``None``, the sweeps' default,
    which uses every core."""
    return SerialExecutor() if short_run() else None


def markdown_table(frame: pd.DataFrame, digits: int = 3) -> str:
    """A frame as a Markdown table, numbers to ``digits`` significant digits."""

    def name(x):
        return " ".join(str(p) for p in x) if isinstance(x, tuple) else str(x)

    def cell(v):
        if isinstance(v, float | int) and not isinstance(v, bool):
            return f"{v:.{digits}g}"
        return str(v)

    index = name(tuple(frame.index.names)) if frame.index.nlevels > 1 else str(frame.index.name or "")
    head = [index] + [name(c) for c in frame.columns]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for key, row in frame.iterrows():
        lines.append("| " + " | ".join([name(key)] + [cell(v) for v in row.tolist()]) + " |")
    return "\n".join(lines) + "\n"


def qualified(function: Callable) -> str:
    """The importable name of ``function``, e.g. ``formation_lib.studies.obstacles.headline``."""
    return f"{function.__module__}.{function.__qualname__}"


def _write_table(frame: pd.DataFrame, path: Path) -> Path:
    if path.suffix == ".md":
        _atomic_write(path, markdown_table(frame).encode())
    else:
        _atomic_write(path, frame.to_csv(float_format="%.6g", lineterminator="\n").encode())
    return path


def make_study_figures(
    out_dir,
    data_dir=None,
    sizes: StudySizes | None = None,
    executor: Executor | None = None,
    progress: Callable[[str], None] | None = None,
    bars: bool = False,
    style: str | FigureStyle = DEFAULT_STYLE,
    only: str | None = None,
) -> list[Path]:
    """Run the studies and write their figures (and tables if ``data_dir``).

    Parameters
    ----------
    out_dir, data_dir : path
        Folders for the figures ``study_*.png/.pdf`` and the tables ``study_*.csv/.md``.
    sizes : StudySizes, optional
        Default: the full sizes, or the short ones under ``FORMATION_LAB_SHORT=1``.
    executor : concurrent.futures.Executor, optional
        Where the runs go (default: local processes).
    progress : callable, optional
        Called with a line of text before each stage.
    bars : bool
        Show tqdm progress bars for the sweeps.
    style : str or FigureStyle
        ``screen`` (default) or ``paper``: see :data:`formation_lib.view.styles.STYLES`.
    only : str, optional
        One study of :data:`ONLY` alone, its outputs as the full call writes them; default all.

    Returns
    -------
    list of Path
    """
    style = get_style(style)  # a wrong name fails before any study runs
    if only is not None:
        check.choice("only", only, ONLY)
    with figure_style(style):
        return _make_study_figures(out_dir, data_dir, sizes, executor, progress, bars, style, only)


#: [in] the tallest figure the paper style stacks in one column; a taller one is laid out in
#: its two-column variant (two panels a row), which a page holds with its caption.
TALLEST_COLUMN = 7.0


def _column(style: FigureStyle, rows: int, row_height: float, single: bool = False, **kw):
    """Axes stacked in one column of the style's width, or None where the plot makes its own.

    ``row_height`` [in] is each row's share of the figure; ``single`` returns one Axes. Panels
    that one column would stack taller than :data:`TALLEST_COLUMN` go two a row in the style's
    two-column width (an odd one leaves the last cell empty).
    """
    if not style.compact:
        return None
    import matplotlib.pyplot as plt

    wide = rows > 1 and rows * row_height > TALLEST_COLUMN and style.wide is not None
    shape, width = ((-(-rows // 2), 2), style.wide) if wide else ((rows, 1), style.width)
    fig, axes = plt.subplots(
        *shape, figsize=(width, shape[0] * row_height), layout="constrained", squeeze=False, **kw
    )
    for ax in axes.flat[rows:]:
        fig.delaxes(ax)
    return axes[0, 0] if single else list(axes.flat[:rows])


def _make_study_figures(out_dir, data_dir, sizes, executor, progress, bars, style, only) -> list[Path]:
    import matplotlib.pyplot as plt

    sizes = run_sizes() if sizes is None else sizes
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = None if data_dir is None else Path(data_dir)
    if data is not None:
        data.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda line: None)
    base = Scenario(duration=sizes.duration)
    written: list[Path] = []

    def figure(fig, stem):
        written.extend(save_figure(style.fit(fig), out / stem, style=style))
        plt.close(fig)

    def table(frame, name):
        if data is not None:
            (data / name).parent.mkdir(exist_ok=True)
            written.append(_write_table(frame, data / name))

    if only == "validity":
        written += _validity_outputs(sizes, executor, say, bars, style, figure, table, data)
        return written
    if only == "irsim":
        return written + _irsim_study(sizes, executor, say, figure, data)
    if only == "real_information":
        return written + _real_information_study(sizes, executor, say, bars, style, figure, data)

    say(f"Monte Carlo: {sizes.mc_runs} runs per mode")
    mc = montecarlo.monte_carlo(sizes.mc_runs, base=base, executor=executor, progress=bars)
    figure(montecarlo.plot_error_distribution(mc, ax=_column(style, 1, 2.6, single=True)), "study_montecarlo")
    summary = montecarlo.summary_table(mc)
    summary["cooperative beats separate [%]"] = 100.0 * montecarlo.cooperative_beats_separate(mc)
    table(mc.runs, "study_montecarlo.csv")
    table(summary, "study_montecarlo.md")

    say("noise and outliers")
    noise = robustness.noise_study(reps=sizes.noise_reps, base=base, executor=executor, progress=bars)
    figure(robustness.plot_noise_study(noise, axes=_column(style, 2, 2.3, sharey=True)), "study_noise")
    table(noise.runs, "study_noise.csv")
    if data is not None:
        text = "\n".join(
            f"Median steady-state error [mm], {sweep} sweep\n\n"
            + markdown_table(robustness.median_table(noise, sweep))
            for sweep in ("noise", "outliers")
        )
        _atomic_write(data / "study_noise.md", text.encode())
        written.append(data / "study_noise.md")

    say("enclosing methods on the same data")
    comp = methods.compare_methods(base=base)
    axes = _column(style, 2, 3.3)
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(9.6, 4.4), layout="constrained")
    else:
        fig = axes[0].figure
    methods.plot_snapshot(comp, "square", "robot 1", 10.0, ax=axes[0])
    methods.plot_snapshot(comp, "rectangle", "pooled", ax=axes[1])
    figure(fig, "study_methods_data")
    figure(methods.plot_method_scores(comp, axes=_column(style, 2, 2.3)), "study_methods")
    table(comp.scores.drop(columns="time"), "study_methods.csv")
    table(methods.method_table(comp, timing=False), "study_methods.md")
    table(methods.method_table(comp)[[methods.TIME_COLUMN]], f"{TIMINGS}/study_methods.md")
    say("enclosing methods in the loop")
    loop = methods.methods_in_simulation(base=base, executor=executor, progress=bars)
    table(loop, "study_methods_loop.csv")
    table(loop.pivot(index="method", columns="mode", values="error") * 1000.0, "study_methods_loop.md")

    say("more robots")
    rob = robots.robots_and_ranges_study(
        beams=sizes.beams,
        ranges=sizes.ranges,
        reps=sizes.robots_reps,
        base=base,
        executor=executor,
        progress=bars,
    )
    figure(robots.plot_robots(rob, axes=_column(style, 2, 2.3)), "study_robots")
    figure(robots.plot_sensor_knobs(rob, ax=_column(style, 1, 2.6, single=True)), "study_robots_sensors")
    table(rob.runs, "study_robots.csv")
    table(robots.robots_table(rob, "estimate_error"), "study_robots.md")

    written += _validity_outputs(sizes, executor, say, bars, style, figure, table, data)

    say(f"a real infrared sensor: {sizes.real_sensor_runs} starts per formation")
    real = real_sensor.real_sensor_study(sizes.real_sensor_runs, base=base, executor=executor, progress=bars)
    forms = len(set(real_sensor.real_sensor_table(real)["D_RR"]))
    axes = _column(style, forms, 2.2, sharey=True)
    fig = real_sensor.plot_real_sensor(real, axes=axes)
    if axes is not None:
        _real_sensor_in_column(fig, axes)
    figure(fig, "study_real_sensor")
    response = real_sensor.sensor_response()
    figure(real_sensor.plot_response(response, axes=_column(style, 3, 2.2)), "study_real_sensor_response")
    table(real.runs, "study_real_sensor.csv")
    table(real_sensor.real_sensor_table(real).set_index("D_RR"), "study_real_sensor.md")

    written += _real_information_study(sizes, executor, say, bars, style, figure, data)
    written += _drive_study(sizes, executor, say, bars, data)
    written += _obstacle_studies(sizes, executor, say, bars, style, figure, table, data)
    written += _irsim_study(sizes, executor, say, figure, data)
    return written


def _irsim_study(sizes, executor, say, figure, data) -> list[Path]:
    """The agreement with IR-SIM (:mod:`formation_lib.studies.irsim_agreement`): the figure of
    the paper's start, ``study_irsim.md``, its one line ``study_irsim_summary.md`` and the runs
    as CSV; its runs cached under the tables' ``cache/``. The time it took is said, not
    written. Skipped, with a line saying why, where IR-SIM is not installed."""
    from ..irsim_adapter import INSTALL, irsim_available

    if not irsim_available():
        say(f"IR-SIM agreement: skipped, IR-SIM is not installed ({INSTALL})")
        return []
    say(f"IR-SIM agreement: {sizes.irsim_starts} starts per mode in both simulators")
    t0 = time.perf_counter()
    base = Scenario(duration=sizes.duration)
    cache = None if data is None or importlib.util.find_spec("pyarrow") is None else data / CACHE
    study = irsim_agreement.agreement_study(sizes.irsim_starts, base=base, executor=executor, cache=cache)
    figure(irsim_agreement.plot_trajectories(irsim_agreement.paper_trajectories(base)), "study_irsim")
    written: list[Path] = []
    if data is not None:
        for name, body in (
            ("study_irsim.md", irsim_agreement.agreement_markdown(study, markdown_table)),
            ("study_irsim_summary.md", irsim_agreement.summary_line(study)),
            ("study_irsim.csv", study.runs.to_csv(index=False, float_format="%.6g")),
        ):
            _atomic_write(data / name, body.encode())
            written.append(data / name)
    say(f"IR-SIM agreement: {time.perf_counter() - t0:.0f} s")
    return written


def _validity_outputs(sizes, executor, say, bars, style, figure, table, data) -> list[Path]:
    """The validity map (:mod:`formation_lib.studies.validity`): its heatmaps and intervals, the
    table of its cells, its region statements (:mod:`~formation_lib.studies.validity_regions`)
    and the out-of-reach runs. Its runs are cached under ``data/cache`` (keyed by their
    scenarios and the model's code: :func:`formation_lib.studies.sweep.keyed_store`). Returns
    the Markdown files written here; ``figure`` and ``table`` record their own."""
    written: list[Path] = []
    base = Scenario(duration=sizes.duration)
    cache = None if data is None or importlib.util.find_spec("pyarrow") is None else data / CACHE
    say(f"validity map: {sizes.validity_starts} starts per cell")
    val = validity.validity_study(
        starts=sizes.validity_starts, base=base, executor=executor, progress=bars, store=cache
    )
    axes = _validity_axes(style, len(val.slices), VALIDITY_ROW)
    fig = validity.plot_validity(val, axes=axes)
    if axes is not None:
        _validity_wide(fig, axes, heatmap=True)
    figure(fig, "study_validity")
    along = sum("D" in (s.x, s.y) for s in val.slices)
    axes = _validity_axes(style, along, VALIDITY_ROW)
    fig = validity.plot_validity_intervals(val, axes=axes)
    if axes is not None:
        _validity_wide(fig, axes, heatmap=False)
    figure(fig, "study_validity_intervals")
    table(val.cells, "study_validity.csv")
    table(validity.validity_table(val), "study_validity.md")
    say(f"validity map: the out-of-reach runs, {len(validity.FAR_SEEDS)} seeds")
    text, far = validity.out_of_reach_table(validity.out_of_reach(base=base, executor=executor))
    if data is not None:
        for name, body in (
            ("study_validity_summary.md", validity_regions.summary_markdown(val)),
            ("study_validity_regions.md", validity_regions.regions_markdown(val)),
            ("study_validity_far.md", f"{text}\n\n{markdown_table(far)}"),
        ):
            _atomic_write(data / name, body.encode())
            written.append(data / name)
    return written


def _real_information_study(sizes, executor, say, bars, style, figure, data) -> list[Path]:
    """The claims with real poses, radio and sensors (:mod:`formation_lib.studies.real_information`):
    its figure, the table of every point ``study_real_information.md``, the README's summary
    ``study_real_information_summary.md`` and the runs as CSV. The time it took is said, not
    written."""
    say(f"real information: {sizes.real_information_starts} starts per point")
    t0 = time.perf_counter()
    base = Scenario(duration=sizes.duration)
    study = real_information.real_information_study(
        sizes.real_information_starts, base=base, executor=executor, progress=bars
    )
    fig = real_information.plot_real_information(study, axes=_real_information_axes(style))
    figure(fig, "study_real_information")
    written: list[Path] = []
    if data is not None:
        for name, body in (
            ("study_real_information.md", real_information.information_markdown(study, markdown_table)),
            ("study_real_information_summary.md", real_information.headline_markdown(study, markdown_table)),
            ("study_real_information.csv", study.runs.to_csv(index=False, float_format="%.6g")),
        ):
            _atomic_write(data / name, body.encode())
            written.append(data / name)
    say(f"real information: {time.perf_counter() - t0:.0f} s")
    return written


#: [in] height of a row (one relaxation) of the real-information figure in the paper style
REAL_INFORMATION_ROW = 1.6


def _real_information_axes(style: FigureStyle):
    """In the paper style, a row per relaxation and two columns, its errors and its shares, both
    columns wide (the sensor's row names every detector under its ticks): the eight axes in the
    order of :func:`~formation_lib.studies.real_information.plot_real_information`, the errors
    first; None where the plot makes its own."""
    if not style.compact:
        return None
    import matplotlib.pyplot as plt

    rows = len(real_information.PANELS)
    fig, grid = plt.subplots(
        rows, 2, figsize=(style.wide or style.width, rows * REAL_INFORMATION_ROW), layout="constrained"
    )
    return [*grid[:, 0], *grid[:, 1]]


def _drive_study(sizes, executor, say, bars, data) -> list[Path]:
    """The drive rules against C1 (:mod:`formation_lib.studies.drives`): its Markdown table,
    the runs kept under the tables' ``cache/`` folder for the next call."""
    say(f"drive rules: {sizes.drive_starts} starts per cell and drive")
    base = Scenario(duration=sizes.duration)
    cache = None if data is None else data / CACHE / "drives"
    study = drives.drive_study(sizes.drive_starts, base=base, executor=executor, progress=bars, cache=cache)
    if data is None:
        return []
    text = (
        f"Exact mode, {study.starts} random starts per cell (seed {study.seed}): the starts in which "
        f"C1 holds (every robot within {1000 * C1_BOUND:g} mm of its node) with their 95 % "
        f"Wilson interval, and the starts with an overlap of bodies ({qualified(drives.drive_table)})\n\n"
        + markdown_table(drives.drive_table(study))
        + f"\nCooperative mode at the paper's gains, the same starts ({qualified(drives.paper_point_table)})"
        "\n\n" + markdown_table(drives.paper_point_table(study))
    )
    _atomic_write(data / "study_drives.md", text.encode())
    return [data / "study_drives.md"]


def _obstacle_studies(sizes, executor, say, bars, style, figure, table, data) -> list[Path]:
    """The obstacle studies (:mod:`formation_lib.studies.obstacles`): cluttered worlds, one
    ellipse or many, the corridor. Returns the Markdown files written here (to four significant
    digits: the tables hold counts of 1000); ``figure`` and ``table`` record their own."""
    written: list[Path] = []

    def markdown(text: str, name: str) -> None:
        if data is not None:
            _atomic_write(data / name, text.encode())
            written.append(data / name)

    base = Scenario(duration=sizes.duration)
    variants = len(obstacles.VARIANTS)
    say(f"obstacles: {sizes.obstacle_worlds} random worlds, {variants} variants and the free run each")
    study = obstacles.obstacle_study(sizes.obstacle_worlds, base=base, executor=executor, progress=bars)
    figure(obstacles.plot_obstacle_study(study, axes=_column(style, 4, 2.2)), "study_obstacles")
    table(study.runs, "study_obstacles.csv")
    table(study.centres, "study_obstacles_centres.csv")
    markdown(
        f"Per variant, {study.n_worlds} random worlds of {study.count} obstacles "
        f"({qualified(obstacles.obstacle_table)})\n\n"
        + markdown_table(obstacles.obstacle_table(study).T, digits=4)
        + "\nThe claim of ref. [25]: the elliptic cycle loses less path than the circular one at equal "
        f"safety (collision-free rates within {100 * obstacles.SAFETY_TOLERANCE:g} points; "
        f"{qualified(obstacles.headline)})\n\n" + markdown_table(obstacles.headline(study).T, digits=4),
        "study_obstacles.md",
    )

    say(f"obstacles: {sizes.hard_worlds} hard worlds, both cycles")
    hard = obstacles.hard_world_study(sizes.hard_worlds, base=base, executor=executor, progress=bars)
    say(f"obstacles: the hard worlds took {hard.seconds:.0f} s")
    table(hard.runs, "study_hard_worlds.csv")
    markdown(
        f"Per cycle, {hard.n_worlds} hard worlds of {hard.count} obstacles of half-size "
        f"{100 * obstacles.HARD_SIZE[0]:g}-{100 * obstacles.HARD_SIZE[1]:g} cm, "
        f"{100 * obstacles.HARD_KEEP_CLEAR:g} cm from the leader's path; the goal: collision-free in "
        f"{100 * obstacles.SAFE_GOAL:g} % of the worlds and no overlap deeper than "
        f"{1000 * obstacles.OVERLAP_GOAL:g} mm ({qualified(obstacles.hard_world_table)})\n\n"
        + markdown_table(obstacles.hard_world_table(hard).T, digits=4)
        + "\nRef. [25]'s comparison there, Wilson 95 % intervals "
        f"({qualified(obstacles.hard_world_comparison)})\n\n"
        + markdown_table(obstacles.hard_world_comparison(hard).T, digits=4),
        "study_hard_worlds.md",
    )

    say("obstacles: one big ellipse or many")
    turns = obstacles.ORIENTATIONS[: sizes.many_orientations]
    many = obstacles.many_ellipses_study(orientations=turns, executor=executor, progress=bars)
    kinds = len(obstacles.OBJECT_KINDS)
    figure(obstacles.plot_many_ellipses(many, axes=_column(style, kinds + 1, 2.6)), "study_many_ellipses")
    table(many.runs, "study_many_ellipses.csv")
    markdown(markdown_table(obstacles.many_ellipses_table(many).T, digits=4), "study_many_ellipses.md")

    say("obstacles: the corridor")
    runs = obstacles.corridor_runs()
    shown = runs[obstacles.variant_name("elliptic", "one")]
    figure(obstacles.plot_corridor(shown, ax=_column(style, 1, 5.0, single=True)), "study_corridor")
    figure(
        obstacles.plot_corridor_errors(shown, axes=_column(style, 2, 2.2, sharex=True)),
        "study_corridor_errors",
    )
    corridor = obstacles.corridor_table(runs)
    table(corridor, "study_corridor.csv")
    markdown(markdown_table(corridor, digits=4), "study_corridor.md")
    return written


def _real_sensor_in_column(fig, axes) -> None:
    """The real-sensor panels stacked: the error's label once beside the column (one panel's
    would run past it into the title), room above the highest bar for its percentage, and the
    legend under the panels, clear of the percentages."""
    label = axes[0].get_ylabel()
    axes[0].set_ylabel("")
    fig.supylabel(label, fontsize=axes[0].yaxis.label.get_fontsize())
    lo, hi = axes[0].get_ylim()  # shared by every panel, logarithmic
    axes[0].set_ylim(lo, hi * (hi / lo) ** 0.15)
    legend = axes[-1].get_legend()
    handles, labels = axes[-1].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    fig.legend(unique.values(), unique.keys(), loc="outside lower center", ncol=len(unique), fontsize=7.0)
    legend.remove()


#: [in] height of a row of the validity figures in the paper style's two-column variant
VALIDITY_ROW = 1.5


def _validity_axes(style: FigureStyle, slices: int, row_height: float):
    """In the style's two-column variant, one row per slice and a column per claim: axes of
    shape (slices, claims), or None where the plot makes its own. One column would stack
    them into a figure too tall to read, its cells too small for their numbers."""
    if not style.compact:
        return None
    import matplotlib.pyplot as plt

    width = style.wide or style.width
    shape = (slices, len(validity.CLAIMS))
    fig, grid = plt.subplots(*shape, figsize=(width, row_height * slices + 0.9), layout="constrained")
    return grid.reshape(shape)


def _validity_wide(fig, axes, heatmap: bool) -> None:
    """The validity figures in two columns: each claim's title over its column alone, in one line, the
    values of a row's axis once at its left (a row shares them) and, on the map, the colour
    bar under the panels and the cells' numbers at 6 pt in one line; on the intervals, the rows' legends
    in one line under the panels, clear of the data and the titles."""
    for ax in axes.flat:
        ax.tick_params(labelsize=7.0)
        ax.title.set_fontsize(7.0)  # a claim's title in one line over its panel
    for ax in axes[1:].flat:
        ax.set_title("")
    for ax in axes[:, 1:].flat:
        ax.set_ylabel("")
        ax.tick_params(axis="y", labelleft=False)
    if heatmap:
        image = next(im for ax in axes.flat for im in ax.images if im.colorbar is not None)
        label = image.colorbar.ax.get_ylabel()
        image.colorbar.remove()
        fig.colorbar(image, ax=list(axes.flat), location="bottom", shrink=0.6, aspect=40, label=label)
        for ax in axes.flat:
            for text in ax.texts:  # one line: two would reach out of a row of six cells
                text.set_fontsize(6.0)
                text.set_text(text.get_text().replace("\n", " "))
        return
    handles, labels = [], []
    for row in axes:  # a row's series are one axis' values, named in their labels
        legend = row[0].get_legend()
        if legend is not None:
            h, lab = row[0].get_legend_handles_labels()
            handles, labels = handles + h, labels + lab
            legend.remove()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=6.5, handlelength=1.2)
