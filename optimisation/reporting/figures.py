"""The one figure writer: every PNG armopt draws is saved here, at one resolution.

Figures are ``matplotlib.figure.Figure`` objects rendered by the Agg canvas, so no
module needs pyplot's global state, a backend switch or a display.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Hashable
from pathlib import Path

import numpy as np
from matplotlib import artist, rcParams
from matplotlib._tight_layout import get_subplotspec_list, get_tight_layout_figure
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from optimisation.reporting.palette import quantised
from optimisation.results.files import write_bytes_atomically

#: Resolution of every PNG armopt writes (dots per inch).
DPI = 110
#: Colours of a palette PNG (``save_figure(palette=True)``): line plots use a few dozen,
#: and 128 keeps anti-aliased edges smooth while the file is a third of the RGBA one.
PALETTE_COLOURS = 128


def save_figure(
    fig: Figure, path: str | Path, *, tight_layout: bool = False, palette: bool = False
) -> Path:
    """Write ``fig`` as a PNG at ``path`` (folders created, atomically), laid out first
    when ``tight_layout``; return the path.  ``palette``: an 8-bit palette PNG of
    ``PALETTE_COLOURS`` colours (the study report inlines its PNGs, so their size is the
    page's)."""
    canvas = _agg_canvas(fig)
    if tight_layout:
        lay_out(fig)
    if palette:
        return write_bytes_atomically(path, _palette_png(canvas))
    # Rendered in memory, then written atomically: a full disk leaves no torn PNG.  The
    # canvas prints itself (one draw, the PNG savefig writes): savefig would first draw the
    # figure without rendering for the layout engine tight_layout leaves behind.
    buf = io.BytesIO()
    canvas.print_png(buf)
    return write_bytes_atomically(path, buf.getvalue())


def _agg_canvas(fig: Figure) -> FigureCanvasAgg:
    """``fig`` on an Agg canvas at the PNG's resolution, before anything is laid out: the
    layout then measures its texts with the renderer that draws them, whose cache of text
    extents the draw reuses (a figure without a canvas measures with a throwaway renderer
    at another resolution, and every text is measured again)."""
    fig.set_dpi(DPI)
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    return fig.canvas


def lay_out(fig: Figure, *, rect: tuple[float, float, float, float] = (0, 0, 1, 1)) -> Figure:
    """``fig.tight_layout(rect=rect)``'s subplot parameters, each axes' decorations measured
    once, on the Agg canvas at the PNG's resolution (``_agg_canvas``, so that the draw
    reuses the texts' extents); return ``fig``.

    tight_layout fits the axes into ``rect`` in two passes over the same boxes (the second
    with the margins of the first), and measures every axes (its ticks, labels, spines and
    artists: most of a layout's cost) in each; the boxes do not change between them, so
    here each is measured for the first and remembered for the second.  No layout engine
    is left on the figure."""
    renderer = _agg_canvas(fig).get_renderer()
    measured = [_MeasuredOnce(ax) for ax in fig.axes]
    with renderer._draw_disabled():
        params = get_tight_layout_figure(
            fig, measured, get_subplotspec_list(fig.axes), renderer, rect=rect
        )
    if params:
        fig.subplots_adjust(**params)
    return fig


class _MeasuredOnce:
    """An axes as tight_layout's passes read it: whether it is shown, and its layout box,
    measured at the first pass and remembered for the second."""

    def __init__(self, ax):
        self._ax = ax
        self._box = None

    def get_visible(self) -> bool:
        return self._ax.get_visible()

    def get_tightbbox(self, renderer=None, *, for_layout_only: bool = False):
        if self._box is None:
            self._box = artist._get_tightbbox_for_layout_only(self._ax, renderer)
        return self._box


def reused(drawn: dict | None, key: Hashable, make: Callable[[], Figure]) -> Figure:
    """The figure ``drawn[key]`` emptied (``emptied``) to draw on again, or a new one from
    ``make`` (kept there when ``drawn`` is a dict; None: always a new one)."""
    if drawn is not None and key in drawn:
        return emptied(drawn[key])
    fig = make()
    if drawn is not None:
        drawn[key] = fig
    return fig


_SUBPLOT_PARAMS = ("left", "right", "bottom", "top", "wspace", "hspace")


def emptied(fig: Figure) -> Figure:
    """``fig`` without what its axes drew (artists, containers, legends), their data limits
    and autoscaling and its layout undone, as a new figure of those axes would be; its
    axes, their ticks and its canvas (the texts' measured extents) kept, which are most of
    a simple figure's cost.  Axis labels, titles and tick settings stay: a figure drawn on
    it sets its own."""
    for ax in fig.axes:
        for container in list(ax.containers):
            container.remove()
        for drawn in [*ax.patches, *ax.lines, *ax.texts, *ax.collections]:
            drawn.remove()
        if ax.legend_ is not None:
            ax.legend_.remove()
        ax.dataLim.set_points(Bbox.null().get_points())
        ax.ignore_existing_data_limits = True
        ax.set_autoscale_on(True)
    fig.subplots_adjust(**{k: rcParams[f"figure.subplot.{k}"] for k in _SUBPLOT_PARAMS})
    return fig


def _palette_png(canvas: FigureCanvasAgg) -> bytes:
    """The canvas drawn once and quantised from its pixels (no full-colour PNG encoded
    and decoded on the way) by palette.py, without dithering, so flat colours stay flat;
    zlib's default level packs the file nearly as tight as its slowest one does."""
    canvas.draw()
    image = quantised(np.asarray(canvas.buffer_rgba()), PALETTE_COLOURS)
    buf = io.BytesIO()
    image.save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def footnote(
    fig: Figure, text: str, *, bottom: float | None = 0.04, y: float = 0.01, fontsize=8
) -> None:
    """A note along the figure's foot; with ``bottom``, lay the axes out above it (the
    figure fraction the note keeps)."""
    fig.text(0.01, y, text, fontsize=fontsize)
    if bottom is not None:
        lay_out(fig, rect=(0, bottom, 1, 1))


def placeholder_figure(
    path: str | Path, title: str, message: str, size=(7.0, 3.0), *, palette: bool = False
) -> Path:
    """A figure that says why there is nothing to draw."""
    fig = Figure(figsize=size)
    ax = fig.subplots()
    ax.axis("off")
    ax.set_title(title)
    ax.text(0.5, 0.5, message, ha="center", va="center", fontsize="large", color="0.3")
    return save_figure(fig, path, tight_layout=True, palette=palette)
