"""Bilevel output: pixel patterns, ordered dither, error diffusion and CMYK screens; exact mean, not blue noise.

Every method turns a linear RGB image into pixels that are exactly 0.0 or 1.0.
The intensity halftoned is linear light (what a bilevel display emits on average
over an area), so a flat region of linear intensity I has a fraction of pixels on
equal to I, to the stated tolerance of each method:

- "2x2", "3x3" pattern cells (Foley et al., *Computer Graphics: Principles and
  Practice*, 2nd ed., section 13.1.2): N = n*n + 1 levels; a flat region gets the
  level nearest to I, exactly, and a pixel on at level k is on at every higher level.
- "bayer2/4/8" ordered dither: the same rule with the recursive Bayer matrix;
  |fraction - I| <= 1 / (2 n^2) over whole tiles.
- "floyd-steinberg" error diffusion: |sum(on) - sum(I)| <= 0.5 per pixel on the
  left, right or bottom border (the only places error leaves the image).
- "cmyk": separations C, M, Y, K (K = 1 - max(R, G, B), C = (1 - R - K) / (1 - K)),
  each screened with a clustered round dot at its own angle; the composite is the
  simulated print: paper white minus the inks present.

Black-and-white methods halftone the Rec. 709 luminance Y and return it in all
three channels. `domain="srgb"` halftones the sRGB-encoded value instead (what a
viewer of the continuous PNG reads as code values); it is there to measure how
much brighter that makes the result, and is not the default.
"""

from __future__ import annotations

import numpy as np

from cg4render.errors import UserError
from cg4render.post import HALFTONE_CELL_METHODS, HALFTONE_METHODS
from cg4render.post.halftone.cmyk import (
    CMYK_ANGLES,
    CMYK_PERIOD,
    CMYK_SUFFIXES,
    LATTICE_DOT_OFFSET,
    cmyk_composite,
    cmyk_separations,
    lattice_cell,
    lookup_cdf,
    rgb_to_cmyk,
    round_dot_cdf,
    round_dot_spot,
    screen_thresholds,
    separation_paths,
    write_separations,
)
from cg4render.post.halftone.diffusion import floyd_steinberg, floyd_steinberg_band
from cg4render.post.halftone.intensity import (
    DOMAINS,
    REC709_LUMA,
    clamp_rgb,
    intensity_of,
)
from cg4render.post.halftone.ordered import (
    PATTERN_2X2,
    PATTERN_3X3,
    bayer_matrix,
    grow_patterns,
    nearest_level,
    order_matrix,
    pattern_cell,
    tile_patterns,
)

METHODS = HALFTONE_METHODS
CELL_METHODS = HALFTONE_CELL_METHODS

__all__ = [
    "METHODS", "CELL_METHODS", "apply_halftone", "output_shape", "check_method", "bilevel_rgb",
    "DOMAINS", "REC709_LUMA", "clamp_rgb", "intensity_of",
    "PATTERN_2X2", "PATTERN_3X3", "bayer_matrix", "grow_patterns", "nearest_level",
    "order_matrix", "pattern_cell", "tile_patterns", "floyd_steinberg", "BandHalftone",
    "floyd_steinberg_band",
    "CMYK_ANGLES", "CMYK_PERIOD", "CMYK_SUFFIXES", "LATTICE_DOT_OFFSET", "cmyk_composite",
    "cmyk_separations", "lattice_cell", "lookup_cdf", "rgb_to_cmyk", "round_dot_cdf",
    "round_dot_spot", "screen_thresholds", "separation_paths", "write_separations",
]


def check_method(method: str) -> str:
    """Return `method` if it is one of METHODS, else raise UserError naming them."""
    if method not in METHODS:
        raise UserError(f"unknown halftone method {method!r}; "
                        f"valid methods: {', '.join(METHODS)}")
    return method


def bilevel_rgb(on: np.ndarray) -> np.ndarray:
    """(h, w) bool -> (h, w, 3) float64 of 0.0 and 1.0 (black and white)."""
    rgb = np.empty(on.shape + (3,))
    rgb[...] = on[..., None]
    return rgb


def apply_halftone(rgb, method: str, keep_size: bool = False, *,
                   domain: str = "linear") -> np.ndarray:
    """Halftone a shaded image.

    Parameters
    ----------
    rgb : (h, w, 3) float
        Linear RGB; values outside [0, 1] are clamped, NaN is 0.
    method : str
        One of METHODS.
    keep_size : bool
        For "2x2"/"3x3": tile the cells over the image (ordered dither with the
        pattern matrix) instead of growing each pixel into a cell (the default,
        output n h x n w). Other methods always keep the size.
    domain : {"linear", "srgb"}
        Halftone linear luminance (default) or its sRGB encoding. Ignored by "cmyk",
        whose ink coverages are always computed from linear RGB.

    Returns
    -------
    (H', W', 3) float64, values exactly 0.0 or 1.0
    """
    return BandHalftone(method, keep_size, domain)(rgb)


class BandHalftone:
    """apply_halftone band by band, top to bottom: the whole image's pixels, one band's memory.

    Ordered dither and CMYK screens take their phase from the band's first image row;
    Floyd-Steinberg carries one row of error (w + 2 floats) from a band to the next;
    pattern cells are per pixel. So the bands of an image, halftoned in order, give
    exactly the pixels of apply_halftone on the whole image.

    Parameters are apply_halftone's. After a "cmyk" band, `separations` holds its
    (h, w, 4) plates (1 where ink is printed).
    """

    def __init__(self, method: str, keep_size: bool = False, domain: str = "linear"):
        self.method = check_method(method)
        self.keep_size, self.domain = keep_size, domain
        self.y0 = 0              # image row of the next band's first row
        self.carry = None        # Floyd-Steinberg error diffused into that row
        self.separations = None

    @property
    def scale(self) -> int:
        """Output pixels per input pixel along each axis (n for grown n x n cells, else 1)."""
        return output_shape(1, 1, self.method, self.keep_size)[0]

    def __call__(self, rgb) -> np.ndarray:
        """rgb : (h, w, 3) linear, the next band -> (scale h, scale w, 3) float64 of 0 and 1."""
        y0 = self.y0
        self.y0 += np.shape(rgb)[0]
        if self.method == "cmyk":
            self.separations = cmyk_separations(rgb, y0=y0)
            return cmyk_composite(self.separations)
        intensity = intensity_of(rgb, self.domain)           # (h, w)
        if self.method == "floyd-steinberg":
            on, self.carry = floyd_steinberg_band(intensity, self.carry)
            return bilevel_rgb(on)
        matrix = order_matrix(self.method)
        if self.scale > 1:
            return bilevel_rgb(grow_patterns(intensity, matrix))
        return bilevel_rgb(tile_patterns(intensity, matrix, y0))


def output_shape(h: int, w: int, method: str, keep_size: bool = False) -> tuple[int, int]:
    """(H', W') of apply_halftone's result for an h x w input."""
    check_method(method)
    if method in CELL_METHODS and not keep_size:
        n = order_matrix(method).shape[0]
        return h * n, w * n
    return h, w
