"""The PNG writer: each text of a figure measured once, palette PNGs from the drawn pixels."""

import collections

import numpy as np
import pytest
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from PIL import Image

from optimisation.reporting.figures import DPI, footnote, lay_out, save_figure


def _figure() -> Figure:
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    ax.plot(np.linspace(0, 1, 50), np.linspace(0, 1, 50) ** 2, label="a curve")
    ax.set_xlabel("a variable, kg")
    ax.set_ylabel("an objective, W")
    ax.set_title("a title")
    ax.legend(loc="best")
    return fig


@pytest.fixture
def measured(monkeypatch):
    """Every text Agg measures, counted by (text, size in points), and the resolutions
    (dpi) it measured them at: (Counter, set)."""
    counts, resolutions = collections.Counter(), set()
    measure = RendererAgg.get_text_width_height_descent

    def counting(self, s, prop, ismath):
        counts[(s, prop.get_size_in_points())] += 1
        resolutions.add(self.dpi)
        return measure(self, s, prop, ismath)

    monkeypatch.setattr(RendererAgg, "get_text_width_height_descent", counting)
    return counts, resolutions


@pytest.mark.parametrize("palette", [False, True], ids=["full colour", "palette"])
def test_each_text_is_measured_once(tmp_path, measured, palette):
    """The layout measures the texts with the renderer that draws them (at the PNG's
    resolution), whose cache the draw then reuses: no text is measured twice."""
    measured, resolutions = measured
    path = save_figure(_figure(), tmp_path / "f.png", tight_layout=True, palette=palette)
    assert ("a title", 12.0) in measured
    assert resolutions == {DPI}  # at the PNG's resolution only
    twice = {k: n for k, n in measured.items() if n > 1}
    assert not twice, twice
    with Image.open(path) as im:
        assert im.size == (6 * DPI, 4 * DPI)
        assert im.mode == ("P" if palette else "RGBA")


@pytest.mark.parametrize("lay", ["footnote", "lay_out"])
def test_a_figure_its_builder_lays_out_has_its_texts_measured_once(tmp_path, measured, lay):
    """An analysis' figure is laid out before save_figure (a note at its foot, a legend
    under its axes): on the canvas that draws it, so no text is measured twice."""
    measured, resolutions = measured
    fig = _figure()
    if lay == "footnote":
        footnote(fig, "a note along the foot", bottom=0.05)
    else:
        lay_out(fig, rect=(0, 0.05, 1, 1))
    save_figure(fig, tmp_path / "f.png")
    assert ("a title", 12.0) in measured
    assert resolutions == {DPI}
    twice = {k: n for k, n in measured.items() if n > 1}
    assert not twice, twice


def test_a_palette_png_keeps_the_drawn_colours(tmp_path):
    """Quantised from the canvas's own pixels: the white background stays white and the
    line's colour is within a few levels of the full-colour PNG's."""
    full = save_figure(_figure(), tmp_path / "full.png")
    small = save_figure(_figure(), tmp_path / "small.png", palette=True)
    with Image.open(full) as a, Image.open(small) as b:
        x = np.asarray(a.convert("RGB"), int)
        y = np.asarray(b.convert("RGB"), int)
    assert x.shape == y.shape
    white = (x == 255).all(axis=2)
    assert white.mean() > 0.5 and (y[white] == 255).all()
    assert np.abs(x - y).mean() < 1.0


@pytest.mark.parametrize("palette", [False, True], ids=["full colour", "palette"])
def test_a_laid_out_figure_is_drawn_once(tmp_path, monkeypatch, palette):
    """tight_layout leaves a layout engine on the figure, for which savefig would draw it
    once without rendering before the draw it saves: the PNG comes from one draw."""
    draws = []
    draw = Figure.draw

    def counting(self, renderer):
        draws.append(renderer)
        return draw(self, renderer)

    monkeypatch.setattr(Figure, "draw", counting)
    path = save_figure(_figure(), tmp_path / "f.png", tight_layout=True, palette=palette)
    assert len(draws) == 1
    if palette:
        return
    with Image.open(path) as im:  # what savefig wrote: the resolution and the software
        assert im.info["dpi"] == pytest.approx((DPI, DPI), abs=0.01)
        assert im.info["Software"].startswith("Matplotlib")


def _grid(rows: int, cols: int) -> Figure:
    """A grid of panels with tick labels, axis labels and a title of their own."""
    fig = Figure(figsize=(3.0 * cols, 2.5 * rows))
    for k, ax in enumerate(fig.subplots(rows, cols, squeeze=False).flat):
        ax.plot([0, 1 + k], [0, 10.0**k], label=f"line {k}")
        ax.set_xlabel(f"x {k}, a long label" * (k % 2 + 1))
        ax.set_ylabel(f"y {k}")
        ax.set_title(f"panel {k}")
    fig.suptitle("a grid")
    return fig


@pytest.mark.parametrize("rect", [(0, 0, 1, 1), (0, 0.06, 1, 1)], ids=["whole", "a foot kept"])
@pytest.mark.parametrize("shape", [(1, 1), (2, 3)], ids=["one panel", "2 x 3"])
def test_lay_out_is_tight_layout_measuring_each_axes_once(monkeypatch, shape, rect):
    """lay_out gives tight_layout's subplot parameters exactly, having measured each axes'
    layout box once (tight_layout measures every axes in both of its passes)."""
    from matplotlib.axes import Axes

    expected = _grid(*shape)
    expected.set_dpi(DPI)
    expected.tight_layout(rect=rect)
    measured = collections.Counter()
    tightbbox = Axes.get_tightbbox

    def counting(self, *args, **kwargs):
        measured[id(self)] += 1
        return tightbbox(self, *args, **kwargs)

    monkeypatch.setattr(Axes, "get_tightbbox", counting)
    fig = lay_out(_grid(*shape), rect=rect)
    assert len(measured) == shape[0] * shape[1] and set(measured.values()) == {1}
    params = ("left", "right", "bottom", "top", "wspace", "hspace")
    got = [getattr(fig.subplotpars, p) for p in params]
    assert got == [getattr(expected.subplotpars, p) for p in params]
    assert fig.get_layout_engine() is None
