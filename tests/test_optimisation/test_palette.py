"""The palette of a figure's PNG, built from its histogram of colours: exact where the
colours fit, flat colours exact, blends drawn with their nearest entry."""

import numpy as np
from PIL import Image

from optimisation.reporting.palette import EXACT_SHARE, median_cut, palette_of, quantised

WHITE, BLUE, RED, GREY = (255, 255, 255), (31, 119, 180), (214, 39, 40), (158, 158, 158)


def _rgb(image: Image.Image) -> np.ndarray:
    return np.asarray(image.convert("RGB"), int)


def _flat_and_blends(n_blends: int) -> np.ndarray:
    """White, three flat colours over large patches, and ``n_blends`` one-pixel blends of
    every pair of them (anti-aliased edges), as RGBA."""
    rgba = np.full((300, 400, 4), 255, np.uint8)
    for k, c in enumerate((BLUE, RED, GREY)):
        rgba[10 + 90 * k : 90 + 90 * k, 10:200, :3] = c
    rng = np.random.default_rng(0)
    a, b = rng.choice(np.array([WHITE, BLUE, RED, GREY]), size=(2, n_blends))
    t = rng.uniform(0.0, 1.0, (n_blends, 1))
    blends = np.rint((1 - t) * a + t * b).astype(np.uint8)
    ys, xs = np.divmod(np.arange(n_blends), 190)
    rgba[ys + 10, xs + 210, :3] = blends
    return rgba


def test_an_image_that_has_few_colours_keeps_each_exactly():
    rgba = _flat_and_blends(60)
    image = quantised(rgba, 128)
    assert image.mode == "P"
    assert (_rgb(image) == rgba[..., :3]).all()


def test_flat_colours_stay_exact_and_blends_go_to_their_nearest_entry():
    """Over the palette's size: each colour covering EXACT_SHARE of the pixels keeps its
    value; every other pixel is drawn with the nearest of the palette's entries."""
    rgba = _flat_and_blends(5000)
    rgb = rgba[..., :3].astype(int)
    colours = {c for _, c in Image.fromarray(rgba).getcolors(1 << 16)}
    assert len(colours) > 128
    image = quantised(rgba, 128)
    out = _rgb(image)
    for c in (WHITE, BLUE, RED, GREY):
        where = (rgb == c).all(axis=2)
        assert where.mean() >= EXACT_SHARE and (out[where] == c).all()
    palette = np.array(image.getpalette()[: 3 * 128]).reshape(-1, 3)
    pairs = np.unique(np.concatenate([rgb, out], axis=2).reshape(-1, 6), axis=0)
    drawn, shown = pairs[:, :3], pairs[:, 3:]
    nearest = ((drawn[:, None, :] - palette) ** 2).sum(axis=-1).min(axis=-1)
    assert (((shown - drawn) ** 2).sum(axis=-1) == nearest).all()
    assert np.abs(out - rgb).mean() < 0.5


def test_the_median_cut_gives_weighted_means_of_its_boxes():
    """Two clusters of colours, two entries: each cluster's mean weighted by pixel counts
    (the heavy colour pulls its box's entry towards itself)."""
    rgbs = np.array([[0, 0, 0], [0, 0, 10], [200, 200, 200], [200, 200, 230]])
    counts = np.array([3, 1, 1, 2])
    got = sorted(map(tuple, median_cut(rgbs, counts, 2)))
    assert got == [(0, 0, round(10 / 4)), (200, 200, round((200 + 2 * 230) / 3))]


def test_no_more_entries_than_asked_and_none_repeated_while_colours_differ():
    rgbs = np.random.default_rng(1).integers(0, 256, (3000, 3))
    counts = np.arange(1, 3001)
    palette = palette_of(rgbs, counts, 128)
    assert len(palette) == 128
    assert len({tuple(p) for p in palette}) == 128
    assert ((palette >= 0) & (palette <= 255)).all()


def test_an_image_of_too_many_colours_is_quantised_by_pixels():
    """Past the histogram's limit (a photograph, not a plot), PIL quantises it."""
    rng = np.random.default_rng(2)
    rgba = rng.integers(0, 256, (300, 300, 4), dtype=np.uint8)
    image = quantised(rgba, 64)
    assert image.mode == "P" and image.size == (300, 300)
    assert len(image.getcolors(256)) <= 64
