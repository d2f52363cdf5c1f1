"""The paper's figures 7-12 and their logs, from one call (what ``make figures`` runs).

Figures are written with no time stamps or software versions in their metadata, each
atomically, so the same code and library versions give the same bytes: PNG and PDF in the
``screen`` style, PDF alone in the ``paper`` style (one IEEE column; see
:mod:`formation_lib.view.styles`).
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import matplotlib

from .. import scenarios
from ..files import atomic_write
from ..logs import finite_summary, write_log
from ..parameters import MODES
from ..simulation import SimResult, simulate
from .plotting import ErrorsPlot, TrajectoryPlot
from .styles import DEFAULT_STYLE, FigureStyle, figure_style

#: Paper figure number -> (mode, kind).
PAPER_FIGURES = {
    7: ("exact", "trajectory"),
    8: ("exact", "errors"),
    9: ("separate", "trajectory"),
    10: ("separate", "errors"),
    11: ("cooperative", "trajectory"),
    12: ("cooperative", "errors"),
}

_METADATA = {
    ".png": {"Software": None},
    ".pdf": {"Creator": None, "Producer": None, "CreationDate": None},
}


#: The drives the paper's figures are drawn for, and the suffix of their files: the default
#: (two wheels with the Khepera III's top speed: what a robot of the paper's class can do) and
#: the paper's own unbounded unicycle (``fig07_unicycle.png``, ...).
DRIVE_SUFFIXES = {"differential": "", "unicycle": "_unicycle"}


def run_paper_scenarios(
    progress: Callable[[str], None] | None = None, drive: str = "differential"
) -> dict[str, SimResult]:
    """Simulate the paper's scenario in every mode, with the followers' ``drive``."""
    results = {}
    for mode in MODES:
        if progress:
            progress(f"simulating the {mode} scenario ({drive} drive)")
        sc = scenarios.paper(mode)
        results[mode] = simulate(sc.replace(robot=replace(sc.robot, drive=drive)))
    return results


#: Figure sizes of the paper style [in]: the trajectory with its legend below, the two error panels.
_COLUMN_HEIGHTS = {"trajectory": 4.3, "errors": 3.3}


def paper_figure(number: int, result: SimResult, style: str | FigureStyle = DEFAULT_STYLE):
    """The counterpart of the paper's figure ``number`` (7-12), drawn from ``result`` in ``style``.

    Save it with :func:`save_figure` and the same ``style`` (its type is set at saving too).
    """
    if number not in PAPER_FIGURES:
        raise ValueError(f"number must be one of {sorted(PAPER_FIGURES)}, got {number!r}")
    mode, kind = PAPER_FIGURES[number]
    if result.scenario.mode != mode:
        raise ValueError(f"figure {number} shows the {mode!r} mode, got a {result.scenario.mode!r} result")
    import matplotlib.pyplot as plt

    with figure_style(style) as st:
        ellipses = 6 if result.scenario.detects else 0
        if not st.compact:
            if kind == "trajectory":
                return TrajectoryPlot(result, ellipses=ellipses).figure
            return ErrorsPlot(result).figure
        size = (st.width, _COLUMN_HEIGHTS[kind])
        small = {"fontsize": matplotlib.rcParams["legend.fontsize"]}
        if kind == "trajectory":
            fig, ax = plt.subplots(figsize=size, layout="constrained")
            below = {"loc": "upper center", "bbox_to_anchor": (0.5, -0.13), "ncol": 3, **small}
            TrajectoryPlot(result, ax, ellipses=ellipses, legend=below)
        else:
            fig, axes = plt.subplots(2, 1, figsize=size, sharex=True, layout="constrained")
            ErrorsPlot(result, axes, legend=small)
        return st.fit(fig)


def save_figure(fig, stem, formats=None, dpi: int | None = None, style: str | FigureStyle = DEFAULT_STYLE):
    """Save ``fig`` as ``stem.png`` and ``stem.pdf`` deterministically and atomically.

    Parameters
    ----------
    fig : matplotlib Figure
    stem : path
        The files' path without suffix.
    formats : sequence of str, optional
        Suffixes; default the style's (``.png`` and ``.pdf`` on screen, ``.pdf`` for a paper).
    dpi : int, optional
        Resolution of a PNG; default the style's.
    style : str or FigureStyle
        Saved under the style's rcParams (the PDF's font type, the type of tick labels).

    Returns
    -------
    list of Path
    """
    stem = Path(stem)
    paths = []
    with figure_style(style) as st:
        for ext in st.formats if formats is None else formats:
            buf = io.BytesIO()
            with matplotlib.rc_context({"svg.hashsalt": "formation-lab", "pdf.compression": 6}):
                fig.savefig(buf, format=ext[1:], dpi=st.dpi if dpi is None else dpi, metadata=_METADATA[ext])
            paths.append(atomic_write(stem.with_suffix(ext), buf.getvalue()))
    return paths


def claims_table(results: dict[str, SimResult]) -> str:
    """Markdown table of the measured claims: steady-state error per mode and robot, t_c."""
    n = next(iter(results.values())).scenario.n_robots
    head = "| mode | figures | " + " | ".join(f"robot {i + 1} [mm]" for i in range(n)) + " | t_c [s] |"
    rule = "|" + " --- |" * (n + 3)
    rows = [head, rule]
    for mode in MODES:
        if mode not in results:
            continue
        r = results[mode]
        ss = r.steady_state_error() * 1000.0
        t_c = r.change_time()
        fig = "–".join(str(f) for f in scenarios.PAPER_FIGURES[mode])
        tc = "–" if t_c != t_c else f"{t_c:.2f}"
        rows.append(f"| {mode} | {fig} | " + " | ".join(f"{e:.2f}" for e in ss) + f" | {tc} |")
    return "\n".join(rows) + "\n"


def summary(result: SimResult) -> dict:
    """JSON-ready headline figures of a run (None where a figure is NaN: no t_c, or a diverged run)."""
    return finite_summary(
        {
            "steady_state_error_m": [float(e) for e in result.steady_state_error()],
            "t_c_s": result.change_time(),
        }
    )


def make_paper_figures(
    out_dir,
    data_dir=None,
    progress: Callable[[str], None] | None = None,
    style: str | FigureStyle = DEFAULT_STYLE,
) -> list[Path]:
    """Simulate the three scenarios for both drives, write their logs and Figs. 7-12.

    Parameters
    ----------
    out_dir : path
        Folder for ``fig07.png`` ... ``fig12.pdf`` and their unicycle versions
        ``fig07_unicycle.png`` ... (created if absent; see ``DRIVE_SUFFIXES``).
    data_dir : path, optional
        Folder for the logs ``paper_<mode>[_unicycle].csv``/``.json`` and ``claims[_unicycle].md``;
        no logs if None.
    progress : callable, optional
        Called with a line of text before each stage.
    style : str or FigureStyle
        A name of :data:`formation_lib.view.styles.STYLES`: ``screen`` (default) or ``paper``
        (``make figures STYLE=paper`` writes those to ``figures/paper``).

    Returns
    -------
    list of Path
        Every file written.
    """
    import matplotlib.pyplot as plt

    from .styles import get_style

    style = get_style(style)  # a wrong name fails before anything is simulated or written
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for drive, suffix in DRIVE_SUFFIXES.items():
        results = run_paper_scenarios(progress, drive)
        if data_dir is not None:
            data = Path(data_dir)
            data.mkdir(parents=True, exist_ok=True)
            for mode, r in results.items():
                if progress:
                    progress(f"writing the {mode} log ({drive} drive)")
                log = data / f"paper_{mode}{suffix}.csv"
                written.append(write_log(r.to_dataframe(), r.scenario, log, summary(r)))
            written.append(atomic_write(data / f"claims{suffix}.md", claims_table(results).encode()))
        for number, (mode, _) in PAPER_FIGURES.items():
            if progress:
                progress(f"drawing Fig. {number} ({drive} drive)")
            fig = paper_figure(number, results[mode], style)
            written += save_figure(fig, out / f"fig{number:02d}{suffix}", style=style)
            plt.close(fig)
    return written
