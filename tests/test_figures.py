from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.transforms import Bbox

from formation_lib.view.figures import PAPER_FIGURES, claims_table, paper_figure, save_figure
from formation_lib.view.heuristic_steps import heuristic_steps
from formation_lib.view.leader_frame import range_points
from formation_lib.view.plotting import estimate_jumps, plot_detection, plot_heuristic_steps
from formation_lib.view.styles import MIN_NOTEBOOK_FONT, NOTEBOOK_WIDTH

ROOT = Path(__file__).resolve().parents[1]


def test_figures_are_deterministic(tmp_path, paper_results):
    for number in (7, 12):
        mode = PAPER_FIGURES[number][0]
        files = []
        for run in ("a", "b"):
            fig = paper_figure(number, paper_results[mode])
            files.append(save_figure(fig, tmp_path / f"{run}{number}"))
            plt.close(fig)
        for x, y in zip(*files):
            assert x.read_bytes() == y.read_bytes(), x.suffix
        assert b"CreationDate" not in files[0][1].read_bytes()


def test_figure_number_is_checked(paper_results):
    with pytest.raises(ValueError, match="number must be one of"):
        paper_figure(13, paper_results["exact"])
    with pytest.raises(ValueError, match="shows the 'exact' mode"):
        paper_figure(7, paper_results["cooperative"])


def test_readme_table_is_the_measured_one(paper_results):
    readme = (ROOT / "README.md").read_text()
    assert claims_table(paper_results) in readme


def test_committed_figures_exist():
    for number in PAPER_FIGURES:
        for ext in ("png", "pdf"):
            assert (ROOT / "figures" / f"fig{number:02d}.{ext}").stat().st_size > 1000


# --------------------------------------------------------------------- what a reader sees of a figure


def _renderer(fig):
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _overlapping(boxes, gap: float = 1.0) -> list:
    """Pairs of boxes nearer than ``gap`` pixels to each other."""
    grown = [b.padded(gap / 2) for b in boxes]
    return [(a, b) for k, a in enumerate(grown) for b in grown[k + 1 :] if a.overlaps(b)]


def _tick_label_boxes(ax, renderer, axis):
    labels = ax.get_xticklabels() if axis == "x" else ax.get_yticklabels()
    return [t.get_window_extent(renderer) for t in labels if t.get_visible() and t.get_text()]


def _legends(fig):
    found = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]  # subfigures' too
    return found + list(fig.legends) + [leg for sub in fig.subfigs for leg in sub.legends]


def _inside(inner: Bbox, outer: Bbox, margin: float = 0.0) -> bool:
    """Whether ``inner`` lies in ``outer`` at least ``margin`` pixels from its edges."""
    return (
        inner.x0 >= outer.x0 + margin
        and inner.y0 >= outer.y0 + margin
        and inner.x1 <= outer.x1 - margin
        and inner.y1 <= outer.y1 - margin
    )


def _no_tick_labels_touch(fig, renderer):
    for ax in fig.axes:
        for axis in "xy":
            assert not _overlapping(_tick_label_boxes(ax, renderer, axis)), (ax.get_title(), axis)


@pytest.mark.parametrize("number", [10, 12])
def test_t_c_label_stands_inside_its_panel_clear_of_the_legend(paper_results, number):
    r = paper_results[PAPER_FIGURES[number][0]]
    fig = paper_figure(number, r)
    renderer = _renderer(fig)
    ax_d = fig.axes[0]
    (label,) = [t for t in ax_d.texts if "$t_c$" in t.get_text()]
    box = label.get_window_extent(renderer)
    assert _inside(box, ax_d.get_window_extent(renderer), margin=2.0)  # clear of the axes' frame
    assert _inside(box, fig.bbox)
    assert not box.overlaps(ax_d.get_legend().get_window_extent(renderer))
    _no_tick_labels_touch(fig, renderer)
    plt.close(fig)


@pytest.mark.parametrize("mode", ["separate", "cooperative"])
def test_estimate_error_line_starts_at_the_first_detection(paper_results, mode):
    r = paper_results[mode]
    fig = plot_detection(r)
    renderer = _renderer(fig)
    ax_e = fig.axes[0]
    first = np.searchsorted(r.t, r.first_detection())
    who = ["group"] if mode == "cooperative" else [f"robot {i + 1}" for i in range(r.scenario.n_robots)]
    for i, label in enumerate(who):
        (line,) = [ln for ln in ax_e.lines if ln.get_label() == label]
        y = line.get_ydata()
        assert np.isnan(y[: first[i]]).all() and np.isfinite(y[first[i] :]).all()
    # the guess period is drawn, dotted, and named in the legend
    legend = ax_e.get_legend()
    entries = dict(zip([t.get_text() for t in legend.get_texts()], legend.legend_handles))
    guess = [h for text, h in entries.items() if "guess" in text]
    assert len(guess) == 1 and guess[0].get_linestyle() == ":"
    (t_c,) = [t for t in ax_e.texts if "$t_c$" in t.get_text()]
    assert _inside(t_c.get_window_extent(renderer), ax_e.get_window_extent(renderer), margin=2.0)
    for legend in _legends(fig):
        assert min(t.get_fontsize() for t in legend.get_texts()) >= MIN_NOTEBOOK_FONT
    plt.close(fig)


@pytest.mark.parametrize("number", [9, 11])
def test_every_legend_entry_looks_different(paper_results, number):
    fig = paper_figure(number, paper_results[PAPER_FIGURES[number][0]])
    legend = fig.axes[0].get_legend()

    def look(handle):
        return (
            type(handle).__name__,
            handle.get_color(),
            handle.get_linestyle(),
            str(handle.get_marker()),
            handle.get_markerfacecolor(),
        )

    looks = [look(h) for h in legend.legend_handles]
    labels = [t.get_text() for t in legend.get_texts()]
    assert len(set(looks)) == len(looks), labels  # e.g. "robot 1" and "ellipse of robot 1" differ
    plt.close(fig)


@pytest.mark.parametrize("mode", ["exact", "separate", "cooperative"])
def test_orientation_spikes_follow_marked_estimate_jumps(paper_results, mode):
    """Every swing of the orientation error beyond 30 deg starts within 0.3 s of a jump of that
    robot's leader estimate, and the figure marks those jumps where they happen."""
    r = paper_results[mode]
    jumps = estimate_jumps(r)
    big = np.abs(np.degrees(r.e_theta)) > 30.0
    for i in range(r.scenario.n_robots):
        starts = np.flatnonzero(big[:, i] & ~np.r_[False, big[:-1, i]])
        for k in starts:
            before = r.t[jumps[i][jumps[i] <= k]]
            assert len(before) and r.t[k] - before[-1] <= 0.3, (mode, i, r.t[k])
    if mode == "exact":
        assert not big.any() and not any(len(j) for j in jumps)
    fig = paper_figure(10 if mode == "separate" else 12 if mode == "cooperative" else 8, r)
    errors_o = fig.axes[1]
    marks = [ln for ln in errors_o.lines if ln.get_marker() == "|" and len(ln.get_xdata())]
    assert [tuple(m.get_xdata()) for m in marks] == [tuple(r.t[j]) for j in jumps if len(j)]
    if marks:
        assert "estimate jumps" in errors_o.get_legend().get_texts()[0].get_text()
    plt.close(fig)


@pytest.fixture(scope="module")
def notebook_03_steps(paper_results):
    """The steps of notebook 03: the first 4 s of range points, pooled and robot 1's alone."""
    r = paper_results["cooperative"]
    samples = np.arange(0, 400, 2)
    return r.scenario.leader.side, [
        heuristic_steps(range_points(r, samples)),
        heuristic_steps(range_points(r, samples, robots=[0])),
    ]


def test_heuristic_steps_figure_reads_on_a_projector(notebook_03_steps):
    side, all_steps = notebook_03_steps
    for steps in all_steps:
        fig = plot_heuristic_steps(steps, side=side)
        renderer = _renderer(fig)
        width = fig.get_size_inches()[0]
        shown = min(1.0, NOTEBOOK_WIDTH / width)  # a wider figure is shrunk to the cell
        # the highlighted a_2 = max b_i point is in its panel, and no legend covers it
        (a2,) = [ln for ax in fig.axes for ln in ax.lines if ln.get_label().startswith("$a_2")]
        xy = a2.axes.transData.transform(a2.get_xydata()[0])
        assert a2.axes.get_window_extent(renderer).contains(*xy)
        legends = _legends(fig)
        assert len(legends) == 3
        for legend in legends:
            assert not legend.get_window_extent(renderer).padded(4.0).contains(*xy)
            assert min(t.get_fontsize() for t in legend.get_texts()) * shown >= MIN_NOTEBOOK_FONT
        for ax in fig.axes:
            box = ax.get_window_extent(renderer)
            for legend in legends:  # a legend covers no data of any panel
                assert not legend.get_window_extent(renderer).overlaps(box)
            for label in ax.get_xticklabels() + ax.get_yticklabels() + [ax.xaxis.label, ax.yaxis.label]:
                if label.get_text():
                    assert label.get_fontsize() * shown >= MIN_NOTEBOOK_FONT
        _no_tick_labels_touch(fig, renderer)
        plt.close(fig)
