"""Floyd-Steinberg error diffusion as a wavefront: the exact raster-order result, one numpy step per line x + 2y = t."""

from __future__ import annotations

import numpy as np

# Floyd-Steinberg weights (1975): right 7/16, down-left 3/16, down 5/16, down-right 1/16
FS_RIGHT, FS_DOWN_LEFT, FS_DOWN, FS_DOWN_RIGHT = 7 / 16, 3 / 16, 5 / 16, 1 / 16


def floyd_steinberg(intensity: np.ndarray) -> np.ndarray:
    """Floyd-Steinberg error diffusion of a whole image: (h, w) float in [0, 1] -> (h, w) bool."""
    return floyd_steinberg_band(intensity)[0]


def floyd_steinberg_band(intensity: np.ndarray, carry: np.ndarray | None = None):
    """Floyd-Steinberg error diffusion in raster order, computed as a wavefront.

    Pixel (y, x) needs the errors of (y, x-1), (y-1, x-1), (y-1, x) and (y-1, x+1).
    With t = x + 2 y those have t - 1, t - 3, t - 2 and t - 1, so all pixels of one
    t are independent: w + 2 (h - 1) steps, each a few numpy operations over up to
    min(h, w / 2) pixels. In the padded buffer of width w + 2 the pixels of one t
    are equally spaced (stride w), so each step works on strided views, no gathers.
    The errors reaching a pixel are added in the order raster scanning adds them, so
    the result equals the sequential algorithm bit for bit.

    Bands of rows are diffused one after another by passing each band's returned
    `carry` (the error its last row diffused into the row below) to the next: the
    errors are added in the same order, so the bands give the whole image's bits.

    Parameters
    ----------
    intensity : (h, w) float in [0, 1]
    carry : (w + 2,) float, optional
        Error diffused into this band's first row by the row above it (padded by one
        column each side, as returned); None for the image's first row.

    Returns
    -------
    on : (h, w) bool
    carry : (w + 2,) float, the error this band's last row diffuses into the next row
    """
    h, w = intensity.shape
    stride = w + 2                          # one pad column left and right, one pad row below
    if h == 0 or w == 0:
        return np.zeros((h, w), dtype=bool), np.zeros(stride) if carry is None else carry
    value = np.zeros((h + 1, stride))
    value[:h, 1:w + 1] = intensity
    value = value.ravel()
    error = np.zeros_like(value)            # error diffused into each pixel so far
    if carry is not None:
        error[:stride] = carry
    on = np.zeros_like(value, dtype=bool)
    for t in range(w + 2 * (h - 1)):
        y0 = max(0, (t - w + 2) // 2)       # rows whose x = t - 2 y lies in [0, w)
        y1 = min(h - 1, t // 2)
        if y0 > y1:
            continue
        first = y0 * stride + (t - 2 * y0) + 1   # flat index of (y0, t - 2 y0)
        count = y1 - y0 + 1

        def at(offset):   # called in this iteration only
            start = first + offset  # noqa: B023
            return slice(start, start + (count - 1) * w + 1, w)  # noqa: B023

        here = at(0)
        v = value[here] + error[here]
        bit = v >= 0.5
        on[here] = bit
        e = v - bit                          # residual, in [-1/2, 1/2]
        error[at(stride - 1)] += FS_DOWN_LEFT * e   # before "right": row y precedes y + 1
        error[at(stride)] += FS_DOWN * e
        error[at(stride + 1)] += FS_DOWN_RIGHT * e
        error[at(1)] += FS_RIGHT * e
    return on.reshape(h + 1, stride)[:h, 1:w + 1].copy(), error[h * stride:].copy()
