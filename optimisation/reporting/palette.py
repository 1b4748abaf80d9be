"""An 8-bit palette for a drawn figure, from its histogram of colours.

A plot has a few hundred to a few thousand distinct colours over a million pixels: the
flat ones (background, markers, bars, text) and their anti-aliased blends.  The palette is
built from the histogram (colour -> pixel count), not the pixels: the colours covering a
visible share of the image are kept exactly, the rest (the blends) share the remaining
entries by a weighted median cut, and every colour is drawn with its nearest entry.  No
dithering, so flat colours stay flat.  PIL's own median cut works pixel by pixel, several
times slower, and moves rare blends further.
"""

from __future__ import annotations

import numpy as np
from PIL import Image

#: A colour covering at least this share of the pixels keeps its exact value.
EXACT_SHARE = 1e-3
#: Most histogram entries read before falling back to PIL's median cut.
MAX_HISTOGRAM = 1 << 16


def quantised(rgba: np.ndarray, colours: int) -> Image.Image:
    """A "P" image of the (h, w, 4) uint8 RGBA pixels ``rgba`` (alpha dropped, as an RGB
    conversion drops it) with at most ``colours`` (<= 256) palette entries."""
    h, w, _ = rgba.shape
    with Image.frombuffer("RGBA", (w, h), rgba, "raw", "RGBA", 0, 1) as im:
        hist = im.getcolors(MAX_HISTOGRAM)
        if hist is None:  # a photograph-like image: PIL quantises its pixels
            return im.convert("RGB").quantize(
                colors=colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
            )
    counts = np.array([n for n, _ in hist], np.int64)
    rgbs = np.array([c[:3] for _, c in hist], np.int64)
    palette = palette_of(rgbs, counts, colours)
    nearest = nearest_entries(rgbs, palette)
    # A lookup from the packed colour R | G << 8 | B << 16 to its entry: only the image's
    # own colours are written, and only they are read.
    lut = np.empty(1 << 24, np.uint8)
    lut[rgbs[:, 0] | rgbs[:, 1] << 8 | rgbs[:, 2] << 16] = nearest
    packed = np.ascontiguousarray(rgba).view("<u4").reshape(h, w) & 0xFFFFFF
    out = Image.frombuffer("P", (w, h), np.ascontiguousarray(lut[packed]), "raw", "P", 0, 1)
    out.putpalette(palette.astype(np.uint8).tobytes())
    return out


#: Colours matched to the palette at a time (a block's distances: 4096 x 256 x 3 int64, 25 MB).
NEAREST_BLOCK = 4096


def nearest_entries(rgbs: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """The index of each colour's nearest palette entry (squared RGB distance, the first of
    equals), in blocks so that up to MAX_HISTOGRAM colours stay within a few tens of MB."""
    return np.concatenate(
        [
            ((rgbs[i : i + NEAREST_BLOCK, None, :] - palette[None]) ** 2).sum(axis=2).argmin(axis=1)
            for i in range(0, len(rgbs), NEAREST_BLOCK)
        ]
    )


def palette_of(rgbs: np.ndarray, counts: np.ndarray, colours: int) -> np.ndarray:
    """At most ``colours`` RGB entries (k, 3) for the distinct colours ``rgbs`` (m, 3)
    covering ``counts`` pixels each: every colour when they fit; else the ones covering
    ``EXACT_SHARE`` of the pixels (up to half the palette) exactly, the rest's median cut
    after them."""
    if len(rgbs) <= colours:
        return rgbs
    order = np.argsort(-counts, kind="stable")
    n_exact = min(colours // 2, int((counts >= EXACT_SHARE * counts.sum()).sum()))
    exact, rest = order[:n_exact], order[n_exact:]
    return np.vstack([rgbs[exact], median_cut(rgbs[rest], counts[rest], colours - n_exact)])


def median_cut(rgbs: np.ndarray, counts: np.ndarray, n: int) -> np.ndarray:
    """``n`` colours (k <= n, 3) for the weighted colours ``rgbs`` (m, 3): the box of
    colours with the largest pixel count times squared extent is split along its longest
    side at its weighted median until there are ``n``; each box gives its weighted mean."""
    boxes = [np.arange(len(rgbs))]
    scores = [_score(rgbs, counts, boxes[0])]
    while len(boxes) < n:
        k = int(np.argmax([s for s, _ in scores]))
        score, axis = scores[k]
        if score <= 0:  # every box a single colour
            break
        box = boxes.pop(k)
        scores.pop(k)
        ordered = box[np.argsort(rgbs[box, axis], kind="stable")]
        cumulative = np.cumsum(counts[ordered])
        # The colour at which the count passes half of the box's goes in the lower half.
        cut = int(np.searchsorted(cumulative, cumulative[-1] / 2)) + 1
        cut = min(cut, len(ordered) - 1)
        for half in (ordered[:cut], ordered[cut:]):
            boxes.append(half)
            scores.append(_score(rgbs, counts, half))
    return np.array([np.rint(counts[b] @ rgbs[b] / counts[b].sum()) for b in boxes], dtype=np.int64)


def _score(rgbs: np.ndarray, counts: np.ndarray, box: np.ndarray) -> tuple[float, int]:
    """(pixel count x squared longest extent, the axis of that extent) of a box."""
    span = rgbs[box].max(axis=0) - rgbs[box].min(axis=0)
    axis = int(np.argmax(span))
    return float(counts[box].sum()) * float(span[axis]) ** 2, axis
