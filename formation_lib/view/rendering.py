"""Fast rendering of a figure whose data change while its frame stays: blitting to PNG.

A slider that re-simulates must redraw its plots in a few tens of milliseconds. Most of a
matplotlib draw goes into ticks, tick labels and grids, which do not change while the axes'
limits stand; :class:`BlitRenderer` draws them once and afterwards only the data, and
:func:`hold_limits` keeps the limits standing through small changes of the data.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.transforms import Bbox, IdentityTransform

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def encode_png(rgb: np.ndarray) -> bytes:
    """An RGB image, ``(height, width, 3)`` uint8, as PNG bytes.

    The rows go unfiltered into deflate at level 1: for a plot's large flat areas this
    compresses as well as Pillow's adaptive filters at level 1, in two thirds of the time.
    """
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"rgb must be a (height, width, 3) uint8 array, got {rgb.dtype} {rgb.shape}")
    height, width, _ = rgb.shape
    rows = np.zeros((height, 1 + 3 * width), dtype=np.uint8)  # each row: filter type 0 (none), pixels
    rows[:, 1:] = rgb.reshape(height, 3 * width)
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8 bits, RGB, no interlace
    data = zlib.compress(rows, 1)
    return PNG_SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", data) + _chunk(b"IEND", b"")


def _encode_png(canvas) -> bytes:
    return encode_png(np.asarray(canvas.buffer_rgba())[..., :3])


def render_png(figure: Figure) -> bytes:
    """Draw ``figure`` with Agg and return it as PNG bytes."""
    figure.canvas.draw()
    return _encode_png(figure.canvas)


def side_by_side_png(figures, stacked: bool = False) -> bytes:
    """The figures as last drawn on their Agg canvases, side by side (or, ``stacked``, one over
    the other) in one PNG.

    Nothing is drawn again: each canvas holds its last render (:class:`BlitRenderer`, or
    ``canvas.draw``). Figures of different sizes are aligned at the top (stacked: at the
    left) on the figures' face colour (the first one's).
    """
    figures = list(figures)
    if not figures or not all(isinstance(f, Figure) for f in figures):
        raise ValueError("figures must be a non-empty sequence of matplotlib Figures")
    parts = [np.asarray(f.canvas.buffer_rgba())[..., :3] for f in figures]
    if stacked:
        parts = [p.transpose(1, 0, 2) for p in parts]
    height = max(p.shape[0] for p in parts)
    face = np.round(255 * np.asarray(figures[0].get_facecolor()[:3])).astype(np.uint8)
    out = np.empty((height, sum(p.shape[1] for p in parts), 3), dtype=np.uint8)
    out[...] = face
    x = 0
    for p in parts:
        out[: p.shape[0], x : x + p.shape[1]] = p
        x += p.shape[1]
    if stacked:
        out = np.ascontiguousarray(out.transpose(1, 0, 2))
    return encode_png(out)


class BlitRenderer:
    """Renders a figure to PNG, redrawing only its data while the rest of it stands.

    The first render draws the figure without its data (lines, patches, texts and legends)
    and keeps that picture, the background; later renders paste it back and draw only the
    data on top (matplotlib's blitting). Ticks, labels, titles and grids, the costly part of
    a draw, are drawn once. When an axes' limits or title change, only that axes' part of the
    background is drawn again (with any axes it overlaps). A legend is drawn once too and its
    pixels pasted over the data afterwards; this needs an opaque, square legend
    (``framealpha=1``, ``fancybox=False``), as the explorer of
    :mod:`formation_lib.view.interactive` asks for.

    Attributes
    ----------
    background_draws : int
        Renders that drew (part of) the background again.
    """

    def __init__(self, figure: Figure):
        self.figure = figure
        self._background = None
        self._state = None
        self._boxes = None  # each axes' extent on the canvas, labels included, when drawn
        self._legends = {}  # legend identity and place -> its pixels (opaque: they need no redraw)
        self._legend_boxes = {}  # legend identity, entries and axes' box -> its extent
        self._last = None  # the pixels last encoded and their PNG
        self.background_draws = 0

    @staticmethod
    def _data_artists(ax) -> list:
        return sorted([*ax.lines, *ax.patches, *ax.texts], key=lambda a: a.get_zorder())

    def _current_state(self):
        # A title belongs to the background: it changes seldom (with the mode of a run), and a
        # change redraws its axes' part of the background, as new limits do.
        return [(ax.get_xlim(), ax.get_ylim(), ax.title.get_text()) for ax in self.figure.axes]

    def _draw_background(self, stale) -> None:
        canvas, axes = self.figure.canvas, self.figure.axes
        hidden = [a for ax in axes for a in self._data_artists(ax)]
        hidden += [ax.get_legend() for ax in axes if ax.get_legend() is not None]
        shown = [a.get_visible() for a in hidden]
        for a in hidden:
            a.set_visible(False)
        try:
            if self._background is None:
                canvas.draw()  # also applies the equal aspect, which may widen the limits
                renderer = canvas.get_renderer()
                self._boxes = [ax.get_tightbbox(renderer) for ax in axes]
                self._legends = {}
            else:
                renderer = canvas.get_renderer()
                canvas.restore_region(self._background)
                fresh = {i: axes[i].get_tightbbox(renderer) for i in stale}
                # Clear the stale axes' old and new extents, grown until no other axes reaches
                # into the cleared region, then draw every axes in it.
                redraw = set(stale)
                region = Bbox.union([self._boxes[i] for i in stale] + list(fresh.values())).padded(2.0)
                while True:
                    more = {
                        i for i in range(len(axes)) if i not in redraw and self._boxes[i].overlaps(region)
                    }
                    if not more:
                        break
                    redraw |= more
                    region = Bbox.union([region] + [self._boxes[i].padded(2.0) for i in more])
                blank = Rectangle(
                    region.p0,
                    region.width,
                    region.height,
                    transform=IdentityTransform(),
                    fc=self.figure.get_facecolor(),
                    ec="none",
                )
                blank.set_figure(self.figure)
                blank.draw(renderer)
                for i in sorted(redraw):
                    axes[i].draw(renderer)
                for i, box in fresh.items():
                    self._boxes[i] = box
        finally:
            for a, v in zip(hidden, shown):
                a.set_visible(v)
        self._background = canvas.copy_from_bbox(self.figure.bbox)
        self._state = self._current_state()
        self.background_draws += 1

    def render(self) -> bytes:
        """The figure as PNG bytes."""
        canvas = self.figure.canvas
        state = self._current_state()
        if self._background is None or len(state) != len(self._state):
            self._background = None
            self._draw_background(range(len(state)))
        elif state != self._state:
            self._draw_background([i for i, (a, b) in enumerate(zip(state, self._state)) if a != b])
        else:
            canvas.restore_region(self._background)
        for ax in self.figure.axes:
            for artist in self._data_artists(ax):
                if artist.get_visible():
                    ax.draw_artist(artist)
        for ax in self.figure.axes:
            legend = ax.get_legend()
            if legend is None or not legend.get_visible():
                continue
            box = self._legend_box(ax, legend)
            key = (id(legend), tuple(np.round(box.bounds, 3)))
            if key in self._legends:
                canvas.restore_region(self._legends[key])
                # The frame's edge straddles the box: draw it again, without the face.
                frame = legend.legendPatch
                face = frame.get_facecolor()
                frame.set_facecolor("none")
                ax.draw_artist(frame)
                frame.set_facecolor(face)
            else:
                ax.draw_artist(legend)
                self._legends[key] = canvas.copy_from_bbox(box)
        return self._png()

    def _legend_box(self, ax, legend):
        """The legend's extent on the canvas. Laying a legend out costs as much as drawing a
        few lines; a legend placed by a fixed location (not "best", which follows the data)
        stands where it stood while its entries and its axes' box stand."""
        if legend._loc == 0:  # "best"
            return legend.get_window_extent()
        texts = tuple(t.get_text() for t in legend.texts)
        key = (id(legend), legend._loc, texts, legend.get_bbox_to_anchor().bounds, tuple(ax.bbox.bounds))
        box = self._legend_boxes.get(key)
        if box is None:
            if len(self._legend_boxes) > 64:  # legends replaced (with the mode): forget the old ones
                self._legend_boxes.clear()
            box = self._legend_boxes[key] = legend.get_window_extent()
        return box

    def _png(self) -> bytes:
        # A picture unchanged (the view from the leader at the first sample, for most slider
        # steps) is not encoded again: the same bytes, which a widget does not send again.
        pixels = np.asarray(self.figure.canvas.buffer_rgba())[..., :3]
        if self._last is not None and np.array_equal(self._last[0], pixels):
            return self._last[1]
        png = encode_png(pixels)
        self._last = (pixels.copy(), png)
        return png


def hold_limits(ax, previous, slack: float = 1.6, margin: float = 0.05) -> None:
    """Keep ``ax``'s previous limits unless its new data leave them or fill too little of them.

    ``ax`` has just been autoscaled to new data; ``previous`` are the limits shown before,
    ``(xlim, ylim)``, or None. The previous limits stay while they contain the new ones and
    are less than ``slack`` times as wide (in decades on a log axis) in every direction (in
    some direction, for an equal-aspect axes, which pads the other), so that a small change
    of a parameter redraws only the data (:class:`BlitRenderer`). An equal-aspect axes keeps
    them while they contain the data themselves: matplotlib fits its shown limits to the box
    around the data, which may trim the autoscaling's margins, so the new, autoscaled limits
    would outgrow the shown ones at every update. Otherwise the new limits are taken, for
    the same reason with room to spare: a log axis spans whole decades, and a linear one gets
    a ``margin`` (a fraction of its span) where the data outgrew it.
    """
    if previous is None:
        return
    scales = (ax.get_xscale(), ax.get_yscale())
    new = (ax.get_xlim(), ax.get_ylim())
    equal = ax.get_aspect() == 1.0
    data = (tuple(ax.dataLim.intervalx), tuple(ax.dataLim.intervaly))
    grew, ratios = [], []
    for scale, (lo, hi), (dlo, dhi), (plo, phi) in zip(scales, new, data, previous):
        if scale == "log":
            lo, hi, dlo, dhi, plo, phi = np.log10([lo, hi, dlo, dhi, plo, phi])
        a, b = (dlo, dhi) if equal else (lo, hi)
        grew.append((a < plo, b > phi))
        ratios.append((phi - plo) / max(hi - lo, 1e-12))
    tight = min(ratios) if equal else max(ratios)
    # auto=None: set the limits but leave autoscaling on for the next update
    if not any(map(any, grew)) and tight < slack:
        ax.set_xlim(previous[0], auto=None)
        ax.set_ylim(previous[1], auto=None)
        return
    for scale, (lo, hi), (low, high), setter in zip(scales, new, grew, (ax.set_xlim, ax.set_ylim)):
        if scale == "log":
            setter(10.0 ** np.floor(np.log10(lo)), 10.0 ** np.ceil(np.log10(hi)), auto=None)
        else:
            pad = margin * (hi - lo)
            setter(lo - pad * low, hi + pad * high, auto=None)
