"""The paper style: one IEEE column, 8 pt serif type, thin lines, TrueType fonts in the PDF."""

import warnings

import matplotlib
import matplotlib.pyplot as plt
import pytest
from matplotlib.font_manager import findfont
from matplotlib.text import Text

from formation_lib import scenarios, simulate
from formation_lib.studies import real_sensor
from formation_lib.studies.__main__ import main as studies_main
from formation_lib.studies.figures import _column
from formation_lib.view.figures import make_paper_figures, paper_figure, save_figure
from formation_lib.view.styles import STYLES, figure_style, get_style

COLUMN = 3.5  # [in] one IEEE column
LARGEST = 8.0  # [pt] no text of a paper figure is larger
THIN = 1.0  # [pt] no data line of a paper figure is wider


@pytest.fixture(scope="module")
def short_run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a robot losing sight of the leader is told, not wrong
        return simulate(scenarios.paper("separate", duration=6.0))


def _texts(fig):
    """The texts a reader sees: tick labels outside their axis' limits are never drawn."""
    hidden = set()
    for ax in fig.axes:
        for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            lo, hi = min(lo, hi), max(lo, hi)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo <= tick.get_loc() <= hi:
                    hidden |= {id(tick.label1), id(tick.label2)}
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip() and id(t) not in hidden]


def _check_column(fig):
    """Width, type size and face, line widths, and every text inside the figure."""
    assert fig.get_size_inches()[0] == pytest.approx(COLUMN, abs=0.01)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = _texts(fig)
    assert texts
    for t in texts:
        assert t.get_fontsize() <= LARGEST, t.get_text()
        assert findfont(t.get_fontproperties()).endswith("STIXGeneral.ttf"), t.get_text()
        box = t.get_window_extent(renderer)
        assert fig.bbox.padded(1.0).contains(box.x0, box.y0), t.get_text()
        assert fig.bbox.padded(1.0).contains(box.x1, box.y1), t.get_text()
    for ax in fig.axes:
        assert all(line.get_linewidth() <= THIN for line in ax.lines)
        labels = [t.get_window_extent(renderer) for t in ax.get_xticklabels() if t.get_text()]
        assert not any(a.overlaps(b) for k, a in enumerate(labels) for b in labels[k + 1 :])


@pytest.mark.parametrize("number", [9, 10])
def test_paper_figure_is_one_ieee_column(short_run, number):
    with figure_style("paper"):
        fig = paper_figure(number, short_run, style="paper")
        _check_column(fig)
    plt.close(fig)


def test_a_study_figure_is_stacked_into_the_column():
    style = get_style("paper")
    with figure_style(style):
        axes = _column(style, 3, 2.2)
        fig = style.fit(real_sensor.plot_response(real_sensor.sensor_response(draws=200), axes=axes))
        assert len(fig.axes) == 3 and len({round(ax.get_position().x0, 3) for ax in fig.axes}) == 1
        _check_column(fig)
    plt.close(fig)


def test_paper_pdf_is_the_same_bytes_twice_with_truetype_fonts(tmp_path, short_run):
    files = []
    for run in ("a", "b"):
        fig = paper_figure(10, short_run, style="paper")
        files += save_figure(fig, tmp_path / f"fig10_{run}", style="paper")
        plt.close(fig)
    assert [f.suffix for f in files] == [".pdf", ".pdf"]  # the paper style writes PDF alone
    a, b = (f.read_bytes() for f in files)
    assert a == b
    assert b"/FontFile2" in a and b"/Type3" not in a  # fonttype 42: TrueType embedded
    assert b"CreationDate" not in a and b"Producer" not in a


def test_narrow_figure_breaks_long_titles_and_tick_labels():
    words = ["accurate leader position", "by each robot separately", "by the whole group"]
    with figure_style("paper") as style:
        fig, ax = plt.subplots(figsize=(9.6, 3.0), layout="constrained")
        ax.plot(range(3), [1, 3, 2])
        ax.set_xticks(range(3), words, fontsize=10)
        ax.set_title("A title far longer than one column can hold at eight points, in one line", fontsize=12)
        style.fit(fig)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        assert ax.title.get_window_extent(renderer).width <= ax.get_window_extent(renderer).width
        _check_column(fig)
    plt.close(fig)


def test_styles_leave_matplotlib_as_it_was():
    before = dict(matplotlib.rcParams)
    with figure_style("paper"):
        assert matplotlib.rcParams["pdf.fonttype"] == 42 and matplotlib.rcParams["font.size"] == LARGEST
    assert dict(matplotlib.rcParams) == before
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.set_title("screen", fontsize=12)
    STYLES["screen"].fit(fig)  # the default changes nothing
    assert tuple(fig.get_size_inches()) == (6.4, 4.0) and ax.title.get_fontsize() == 12
    plt.close(fig)


def test_unknown_style_is_a_one_line_error(tmp_path, short_run, capsys):
    message = "style must be one of screen, paper, got 'poster'"
    with pytest.raises(ValueError, match=message):
        get_style("poster")
    with pytest.raises(ValueError, match=message):
        paper_figure(9, short_run, style="poster")
    with pytest.raises(ValueError, match=message):
        make_paper_figures(tmp_path / "out", style="poster")
    assert not (tmp_path / "out").exists()  # refused before anything is simulated or written
    assert studies_main(["figures", "--style", "poster", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "screen, paper" in err


def test_cli_refuses_an_unknown_style(capsys):
    from formation_lib.cli import main

    assert main(["figures", "--style", "poster"]) == 2
    assert (
        capsys.readouterr().err == "formation-lab: error: style must be one of screen, paper, got 'poster'\n"
    )


def test_the_style_block_keeps_the_backend_interactive():
    import matplotlib

    from formation_lib.view.styles import figure_style

    before = matplotlib.is_interactive()
    try:
        with figure_style("paper"):
            matplotlib.interactive(True)  # as the inline backend does at a notebook's first figure
        assert matplotlib.is_interactive()
    finally:
        matplotlib.interactive(before)
