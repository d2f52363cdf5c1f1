"""Every paper-style figure, as ``make figures STYLE=paper`` draws it: no two texts overprint,
none leaves the canvas, symbols are set as symbols and titles stay short.

The figures are built in process: the paper's Figs. 7-12 from the paper's runs (both drives),
the studies' figures by :func:`formation_lib.studies.figures.make_study_figures` at its short
sizes, each figure checked where it would be saved. The list of figures is that of the
committed ``figures/`` folder, so a new figure is checked as soon as it is committed.
"""

import re
from dataclasses import asdict, replace
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import pytest
from matplotlib.text import Text

import formation_lib.studies.figures as study_figures
from formation_lib.studies import validity
from formation_lib.view.figures import DRIVE_SUFFIXES, PAPER_FIGURES, paper_figure, run_paper_scenarios
from formation_lib.view.styles import figure_style, get_style

ROOT = Path(__file__).resolve().parents[1]
PAPER = get_style("paper")
GAP = 1.0  # [px at the figure's dpi] two texts overlapping by less than this touch; they do not overprint
EDGE = 1.0  # [px] how far a text may reach past the canvas (anti-aliasing of its outer glyphs)
TITLE_LINES = 2  # most lines of an axes' title
TALLEST = 9.0  # [in] a page's text height less its caption: no figure is taller
TALLEST_COLUMN = 7.0  # [in] a taller figure goes two columns wide, its panels two a row
#: Words that are symbols of the paper, and must not appear spelled out on a figure.
SPELLED = re.compile(r"\b(Phi|phi|sigma|omega|v_max|R_R|K_p|d_S)\b|\w_\w")


def _shown(fig) -> list[Text]:
    """The texts a reader sees: visible, not empty, tick labels within their axis' limits."""
    hidden = set()
    for ax in fig.axes:
        for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            lo, hi = min(lo, hi), max(lo, hi)
            slack = 1e-9 * (hi - lo)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo - slack <= tick.get_loc() <= hi + slack:
                    hidden |= {id(tick.label1), id(tick.label2)}
    return [
        t
        for t in fig.findobj(Text)
        if t.get_visible()
        and t.get_text().strip()
        and id(t) not in hidden
        and (t.axes is None or t.axes.get_visible())
    ]


def layout_report(fig) -> dict:
    """What is wrong with the drawn ``fig``: overprinted pairs, texts off the canvas, texts of
    an axes above or below it, spelled-out symbols, long titles; and its size [in]."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in _shown(fig)]
    canvas = fig.bbox.padded(EDGE)
    overprinted = []
    for k, (a, box_a) in enumerate(boxes):
        for b, box_b in boxes[k + 1 :]:
            width = min(box_a.x1, box_b.x1) - max(box_a.x0, box_b.x0)
            height = min(box_a.y1, box_b.y1) - max(box_a.y0, box_b.y0)
            if width > GAP and height > GAP:
                overprinted.append((a, b))
    off = [
        t
        for t, b in boxes
        if not (canvas.x0 <= b.x0 and canvas.y0 <= b.y0 and b.x1 <= canvas.x1 and b.y1 <= canvas.y1)
    ]
    spilled = []  # a text placed in data coordinates (a cell's number) reaching out of its panel
    for ax in fig.axes:
        frame = ax.get_window_extent(renderer).padded(EDGE)
        for t in ax.texts:
            if t.get_transform() is not ax.transData or not t.get_visible() or not t.get_text().strip():
                continue
            box = t.get_window_extent(renderer)
            if not (frame.y0 <= box.y0 and box.y1 <= frame.y1):
                spilled.append(t.get_text())
    return {
        "overprinted": overprinted,
        "off canvas": off,
        "outside its axes": spilled,
        "spelled": [text for text, _ in boxes if SPELLED.search(re.sub(r"\$[^$]*\$", "", text))],
        "long titles": [ax.get_title() for ax in fig.axes if ax.get_title().count("\n") >= TITLE_LINES],
        "size": tuple(float(x) for x in fig.get_size_inches()),
    }


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """``{stem: report}`` of every paper-style figure, named as ``make figures`` names its file."""
    found = {}
    results = {drive: run_paper_scenarios(drive=drive) for drive in DRIVE_SUFFIXES}
    with figure_style(PAPER):
        for drive, suffix in DRIVE_SUFFIXES.items():
            for number, (mode, _) in PAPER_FIGURES.items():
                fig = paper_figure(number, results[drive][mode], PAPER)
                found[f"fig{number:02d}{suffix}"] = layout_report(fig)
                plt.close(fig)

    def check(fig, stem, style):  # in place of saving: make_study_figures closes the figure after
        assert get_style(style) is PAPER
        found[Path(stem).name] = layout_report(fig)
        return []

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(study_figures, "save_figure", check)
        study_figures.make_study_figures(
            tmp_path_factory.mktemp("figures"), None, study_figures.StudySizes.short(), style=PAPER
        )
    return found


def committed_validity() -> validity.ValidityStudy:
    """The validity map of the committed table ``data/study_validity.md`` (the full study's
    numbers: its infeasible cells, its undecided ones), for its figures' layout."""
    lines = (ROOT / "data" / "study_validity.md").read_text().splitlines()
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    claims = {short: key for key, (short, _) in validity.CLAIMS.items()}
    rows = []
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        cell = dict(zip(head, (c.strip() for c in line.strip("|").split("|"))))
        where = dict(part.removesuffix(" (paper)").split(" = ") for part in cell["cell"].split(", "))
        point = replace(validity.PAPER, **{k: v if k == "layout" else float(v) for k, v in where.items()})
        row = {"slice": cell["slice"], **asdict(point), "paper": point == validity.PAPER}
        row |= {"feasible": cell["feasible"] == "yes", "starts": int(cell["starts"])}
        for short, key in claims.items():
            value, interval = cell[short].split(" [")
            lo, hi = interval.rstrip("]").split(", ")
            row |= {key: float(value), f"{key}_lo": float(lo), f"{key}_hi": float(hi)}
        rows.append(row)
    cells = pd.DataFrame(rows)
    assert set(cells["slice"]) == {s.name for s in validity.SLICES}
    return validity.ValidityStudy(cells, pd.DataFrame(), validity.SLICES, int(cells["starts"].iloc[0]), 0)


@pytest.mark.parametrize("kind", ["map", "intervals"])
def test_the_committed_validity_numbers_fit_their_figures(kind):
    """The study's short sizes have no infeasible cell (its runs end before the turn): the
    committed numbers, with their two-line "inf." cells, are drawn the same way."""
    study = committed_validity()
    assert not study.cells["feasible"].all()
    with figure_style(PAPER):
        along = sum("D" in (s.x, s.y) for s in study.slices)
        rows = len(study.slices) if kind == "map" else along
        axes = study_figures._validity_axes(PAPER, rows, study_figures.VALIDITY_ROW)
        plot = validity.plot_validity if kind == "map" else validity.plot_validity_intervals
        fig = plot(study, axes=axes)
        study_figures._validity_wide(fig, axes, heatmap=kind == "map")
        report = layout_report(PAPER.fit(fig))
        plt.close(fig)
    assert not report["overprinted"], report["overprinted"][:5]
    assert not report["off canvas"] and not report["outside its axes"], report
    assert not report["spelled"] and not report["long titles"], report


COMMITTED = sorted(p.stem for p in (ROOT / "figures").glob("*.pdf"))


def test_every_figure_of_make_figures_is_checked(reports):
    assert len(COMMITTED) >= 26
    assert sorted(reports) == COMMITTED


@pytest.mark.parametrize("stem", COMMITTED)
def test_no_text_overprints_another_or_leaves_the_canvas(reports, stem):
    report = reports[stem]
    assert not report["overprinted"], report["overprinted"][:5]
    assert not report["off canvas"], report["off canvas"]
    assert not report["outside its axes"], report["outside its axes"]


@pytest.mark.parametrize("stem", COMMITTED)
def test_symbols_are_set_and_titles_short(reports, stem):
    report = reports[stem]
    assert not report["spelled"], report["spelled"]
    assert not report["long titles"], report["long titles"]


@pytest.mark.parametrize("stem", COMMITTED)
def test_one_column_wide_or_both_and_never_taller_than_a_page(reports, stem):
    width, height = report_size = reports[stem]["size"]
    column = abs(width - PAPER.width) < 0.01
    assert column or abs(width - PAPER.wide) < 0.01, report_size
    assert height <= (TALLEST_COLUMN if column else TALLEST), report_size


def test_the_validity_map_takes_both_columns(reports):
    width, height = reports["study_validity"]["size"]
    assert width == pytest.approx(PAPER.wide) and height < 0.8 * width


def test_the_check_sees_overprinted_and_clipped_text():
    with figure_style(PAPER):
        fig, ax = plt.subplots(figsize=(PAPER.width, 2.0), layout="constrained")
        ax.text(0.5, 0.5, "1.00", ha="center")
        ax.text(0.52, 0.52, "1.00", ha="center")  # the "1i00" of two cells' numbers over each other
        ax.set_ylabel("Phi [deg]")
        fig.text(0.99, 0.5, "past the right edge")
        ax.set_ylim(0.0, 1.0)
        ax.text(0.5, 1.0, "above")  # a cell's number over the axes' top, into the titles
        report = layout_report(fig)
        plt.close(fig)
    assert report["overprinted"] == [("1.00", "1.00")]
    assert report["off canvas"] == ["past the right edge"]
    assert report["outside its axes"] == ["above"]
    assert report["spelled"] == ["Phi [deg]"]
