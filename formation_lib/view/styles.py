"""Figure styles: one place that says how the figures look on a screen and in a paper.

:data:`STYLES` holds every style by name:

``screen`` (the default)
    matplotlib's defaults at the sizes each plotting function chooses: the figures in
    ``figures/`` and in the notebooks. PNG (150 dpi) and PDF.
``paper``
    one IEEE column: 3.5 in wide, serif type (STIX, a Times-like face shipped with
    matplotlib, so every machine draws the same glyphs) at 8 pt and below, thin lines;
    legends below the axes and side-by-side panels stacked into one column. PDF only, its
    fonts embedded as TrueType (``pdf.fonttype`` 42: no Type 3 fonts, which publishers' PDF
    checks refuse). ``make figures STYLE=paper`` writes them to ``figures/paper/``. A
    figure that one column would make too tall to read (the validity map, the obstacle
    study) is drawn in the two-column variant instead, 7.16 in wide (a ``figure*``).

A style is applied with a context manager, never by changing matplotlib's global state;
:func:`~formation_lib.view.figures.paper_figure` and the studies' figures take a ``style``
and return a fitted figure, and any other plot is fitted by hand::

    with figure_style("paper") as style:
        fig = plot_detection(result)  # drawn with the style's rcParams
        style.fit(fig)  # the width, font sizes and line widths the style asks for
        save_figure(fig, "figures/paper/detection", style=style)  # PDF, TrueType fonts

:meth:`FigureStyle.fit` is what makes a figure drawn by any plotting function comply: it sets
the width, caps every text at the style's largest size, thins the data's lines and, in a
narrow style, breaks titles and word tick labels that would run into their neighbours; on
the ``screen`` style it does nothing. An unknown name is a ValueError that lists the styles.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass, field

#: rcParams of the paper style: sizes [pt], serif type, TrueType fonts in the PDF.
_PAPER_RC = {
    "font.family": "serif",
    "font.serif": ["STIXGeneral", "DejaVu Serif"],
    "mathtext.fontset": "stix",
    "font.size": 8.0,
    "axes.titlesize": 8.0,
    "axes.labelsize": 8.0,
    "figure.titlesize": 8.0,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "legend.fontsize": 7.0,
    "legend.title_fontsize": 7.0,
    "legend.handlelength": 1.6,
    "legend.borderaxespad": 0.3,
    "axes.linewidth": 0.5,
    "axes.titlepad": 3.0,
    "axes.labelpad": 2.0,
    "xtick.major.width": 0.5,
    "ytick.major.width": 0.5,
    "xtick.minor.width": 0.4,
    "ytick.minor.width": 0.4,
    "xtick.major.size": 2.5,
    "ytick.major.size": 2.5,
    "xtick.minor.size": 1.5,
    "ytick.minor.size": 1.5,
    "xtick.major.pad": 2.0,
    "ytick.major.pad": 2.0,
    "lines.linewidth": 1.0,  # thinned by fit() like every other data line
    "lines.markersize": 5.0,
    "patch.linewidth": 0.6,
    "figure.constrained_layout.h_pad": 0.02,
    "figure.constrained_layout.w_pad": 0.02,
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
}


@dataclass(frozen=True)
class FigureStyle:
    """How a family of figures looks and is saved.

    Attributes
    ----------
    name : str
    rc : dict
        rcParams in force while the figures are drawn and saved.
    width : float or None
        Figure width [in]; None keeps the width each plotting function chooses.
    wide : float or None
        Width [in] of the style's two-column variant (a ``figure*`` float), which a figure
        too tall for one column is drawn at; :meth:`fit` keeps a figure drawn at it that wide.
    max_font : float or None
        Largest font size of any text [pt]; None leaves the sizes as drawn.
    line_scale : float
        Factor on the width of every data line and patch edge, and on marker sizes.
    compact : bool
        Legends go below the axes and side-by-side panels are stacked into one column.
    formats : tuple of str
        File suffixes written by :func:`formation_lib.view.figures.save_figure`.
    dpi : int
        Resolution of the PNG files.
    folder : str
        Where ``make figures`` writes the style's figures.
    """

    name: str
    rc: dict = field(default_factory=dict)
    width: float | None = None  # [in]
    wide: float | None = None  # [in]
    max_font: float | None = None  # [pt]
    line_scale: float = 1.0
    compact: bool = False
    formats: tuple[str, ...] = (".png", ".pdf")
    dpi: int = 150
    folder: str = "figures"

    def fit(self, fig, height: float | None = None):
        """Make ``fig`` obey the style: width, largest font size, line widths; returns ``fig``.

        Parameters
        ----------
        fig : matplotlib Figure
            Drawn under :func:`figure_style` with this style. Fitting it again changes nothing.
        height : float, optional
            Height [in]; default the drawn height scaled with the width (same aspect).
        """
        if getattr(fig, "_formation_lab_style", None) == self.name:
            return fig  # fitted already: its lines would be thinned twice
        fig._formation_lab_style = self.name
        if self.width is not None:
            w, h = fig.get_size_inches()
            width = self.wide if self.wide is not None and abs(w - self.wide) < 0.01 else self.width
            fig.set_size_inches(width, h * width / w if height is None else height)
        if self.max_font is not None:
            from matplotlib.text import Text

            for text in fig.findobj(Text):
                if text.get_fontsize() > self.max_font:
                    text.set_fontsize(self.max_font)
        if self.line_scale != 1.0:
            _thin(fig, self.line_scale)
        if self.compact:
            _declutter(fig)
        return fig


def _words(text: str) -> list[str]:
    """``text`` split at its spaces outside mathtext ``$...$``."""
    words, word, math = [], "", False
    for ch in text:
        if ch == "$":
            math = not math
        if ch == " " and not math:
            words.append(word)
            word = ""
        else:
            word += ch
    return [*words, word]


def _wrapped(text, width: float, renderer) -> str:
    """The string of the Text ``text`` broken into lines at most ``width`` [px] wide, where
    its words allow."""
    from matplotlib.text import Text

    probe = Text(0, 0, "", fontproperties=text.get_fontproperties())
    probe.set_figure(text.get_figure(root=True))

    def fits(line):
        probe.set_text(line)
        return probe.get_window_extent(renderer).width <= width

    lines = []
    for paragraph in text.get_text().split("\n"):
        words = _words(paragraph)
        line = words[0]
        for word in words[1:]:
            if fits(f"{line} {word}"):
                line = f"{line} {word}"
            else:
                lines.append(line)
                line = word
        lines.append(line)
    return "\n".join(lines)


def _declutter(fig) -> None:
    """Break what a narrow figure makes run into its neighbours: titles wider than their
    axes, suptitles wider than the figure, text tick labels wider than their ticks' spacing
    (tilted when breaking them is not enough)."""
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    figures = [fig, *getattr(fig, "subfigs", [])]
    for f in figures:
        title = getattr(f, "_suptitle", None)  # Figure.suptitle's Text
        if title is not None and title.get_window_extent(renderer).width > f.bbox.width:
            title.set_text(_wrapped(title, 0.98 * f.bbox.width, renderer))
    for ax in fig.axes:
        width = ax.get_window_extent(renderer).width
        if ax.title.get_text() and ax.title.get_window_extent(renderer).width > width:
            ax.title.set_text(_wrapped(ax.title, width, renderer))
        lo, hi = sorted(ax.get_xlim())
        ticks = [t for t in ax.get_xticks() if lo <= t <= hi]
        labels = [t for t in ax.get_xticklabels() if lo <= t.get_position()[0] <= hi and t.get_text()]
        if len(labels) < 2 or len(labels) != len(ticks) or all(len(_words(t.get_text())) < 2 for t in labels):
            continue  # numbers: their locator spaces them
        xs = sorted(ax.transData.transform([(t, 0.0) for t in ticks])[:, 0])
        room = 0.92 * min(b - a for a, b in zip(xs, xs[1:]))
        if max(t.get_window_extent(renderer).width for t in labels) <= room:
            continue
        size = labels[0].get_fontsize()
        ax.set_xticks(ticks, [_wrapped(t, room, renderer) for t in labels], fontsize=size)
        fig.draw_without_rendering()
        if max(t.get_window_extent(renderer).width for t in ax.get_xticklabels()) > room:
            ax.tick_params(axis="x", labelrotation=30)
            for t in ax.get_xticklabels():
                t.set_horizontalalignment("right")


def _thin(fig, scale: float) -> None:
    """Scale the widths of the data's lines, patches and collections, and marker sizes."""
    import numpy as np

    def line(artist):
        artist.set_linewidth(artist.get_linewidth() * scale)
        artist.set_markersize(artist.get_markersize() * scale)
        artist.set_markeredgewidth(artist.get_markeredgewidth() * scale)

    for ax in fig.axes:
        for artist in ax.lines:
            line(artist)
        for artist in ax.patches:
            artist.set_linewidth(artist.get_linewidth() * scale)
        for artist in ax.collections:
            artist.set_linewidths(np.asarray(artist.get_linewidths()) * scale)
            sizes = artist.get_sizes() if hasattr(artist, "get_sizes") else None
            if sizes is not None and len(sizes):
                artist.set_sizes(np.asarray(sizes) * scale**2)  # areas [pt^2]
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    legends += [*fig.legends, *(leg for sub in fig.subfigs for leg in sub.legends)]
    for legend in legends:  # their keys are copies of the artists, made when they were drawn
        for handle in legend.legend_handles:
            if hasattr(handle, "set_markersize"):
                line(handle)
            elif hasattr(handle, "set_linewidth"):
                handle.set_linewidth(handle.get_linewidth() * scale)


#: Every figure style, by name; ``screen`` is the default.
STYLES: dict[str, FigureStyle] = {
    "screen": FigureStyle("screen"),
    "paper": FigureStyle(
        "paper",
        rc=_PAPER_RC,
        width=3.5,  # one IEEE column [in]
        wide=7.16,  # both IEEE columns [in]
        max_font=8.0,
        line_scale=0.6,
        compact=True,
        formats=(".pdf",),
        dpi=300,
        folder="figures/paper",
    ),
}

DEFAULT_STYLE = "screen"

#: The widest figure a notebook shows unscaled [in]: a JupyterLab cell about 900 px wide (a
#: laptop's or a projector's screen) at matplotlib's 100 dpi. A wider figure is shrunk to fit,
#: and its type with it; the notebooks' figures stay within it so that their legends keep at
#: least :data:`MIN_NOTEBOOK_FONT`.
NOTEBOOK_WIDTH = 9.0
MIN_NOTEBOOK_FONT = 9.0  # [pt] smallest legend and label type a projector shows legibly


def get_style(style: str | FigureStyle = DEFAULT_STYLE) -> FigureStyle:
    """The :class:`FigureStyle` named ``style`` (a FigureStyle is returned as is)."""
    if isinstance(style, FigureStyle):
        return style
    if style not in STYLES:
        raise ValueError(f"style must be one of {', '.join(STYLES)}, got {style!r}")
    return STYLES[style]


def style_folder(style: str | FigureStyle = DEFAULT_STYLE) -> str:
    """The folder ``make figures`` writes the figures of ``style`` into."""
    return get_style(style).folder


@contextlib.contextmanager
def figure_style(style: str | FigureStyle = DEFAULT_STYLE) -> Iterator[FigureStyle]:
    """Draw (and save) figures in ``style`` inside the block; yields the :class:`FigureStyle`.

    matplotlib's rcParams are the style's inside the block and as before after it.
    """
    chosen = get_style(style)
    import matplotlib

    # rc_context restores every rcParam on exit, "interactive" too: the inline backend turns
    # it on when a notebook's first figure is drawn, and restoring it would stop every later
    # figure of the notebook from being shown. It is left as the block leaves it.
    interactive = None
    try:
        with matplotlib.rc_context(chosen.rc):
            try:
                yield chosen
            finally:
                interactive = matplotlib.is_interactive()
    finally:
        if interactive is not None:
            matplotlib.interactive(interactive)
