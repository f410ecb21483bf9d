"""Depth buffer (z-buffer): per pixel, the nearest fragment wins.

The buffer compares q = 1/w, the reciprocal of eye-space depth: q is affine in screen
space (so it is interpolated exactly, like z_ndc), and its floating-point resolution is
finest near the eye and independent of the near/far ratio, which is what reversed-Z
depth buffers get on a GPU. Ties (coplanar duplicates) go to the lowest triangle index,
so the answer is deterministic.
"""

from __future__ import annotations

import numpy as np

from cg4render.hsr.contract import HsrContext
from cg4render.hsr.visibility import VisibilityBuffer, visibility_at_pixels
from cg4render.pipeline.raster import (
    Band,
    ScreenTriangles,
    bands_of_rows,
    edge_table,
    rasterize_band,
)


class Prepared:
    """The whole-image state of the z-buffer: the triangles, their edges, bins per band."""

    def __init__(self, screen: ScreenTriangles, bands, pool=None, workers: int = 1):
        self.screen = screen
        self.edges = edge_table(screen, pool, workers)
        self.bins = bands_of_rows(self.edges, bands) if len(screen) else \
            {b.y0: np.zeros(0, np.int64) for b in bands}
        screen.setup(pool, workers)  # once here, not raced for by the first bands


def prepare(screen: ScreenTriangles, bands, context: HsrContext) -> Prepared:
    """The edge table, the bins and the triangle setup (in row chunks over the pool)."""
    return Prepared(screen, bands, context.pool, context.threads)


def nearest_per_pixel(pixel: np.ndarray, tri: np.ndarray, q: np.ndarray,
                      n_pixels: int) -> np.ndarray:
    """(n_pixels,) winning triangle per pixel (-1: none): largest q, then lowest index."""
    covered, winner = nearest_at_pixels(pixel, tri, q, n_pixels)
    out = np.full(n_pixels, -1, dtype=np.int64)
    out[covered] = winner
    return out


def nearest_at_pixels(pixel: np.ndarray, tri: np.ndarray, q: np.ndarray, n_pixels: int):
    """The covered pixels (ascending) and each one's winner: largest q, then lowest index.

    pixel, tri, q : (m,) fragments. Returns two (k,) int64 arrays.
    """
    best_q = np.full(n_pixels, -np.inf, dtype=q.dtype)
    np.maximum.at(best_q, pixel, q)
    nearest = q == best_q[pixel]
    none = np.iinfo(np.int64).max
    winner = np.full(n_pixels, none, dtype=np.int64)
    np.minimum.at(winner, pixel[nearest], tri[nearest])
    covered = np.flatnonzero(winner != none)
    return covered, winner[covered]


def resolve_band(prepared: Prepared, band: Band, context: HsrContext) -> VisibilityBuffer:
    """Rasterise the band's triangles; per pixel the largest q wins."""
    frags = rasterize_band(prepared.screen, prepared.edges, prepared.bins[band.y0], band)
    if context.stats is not None:
        context.stats.add("fragments", len(frags.tri))
    pixels, winner = nearest_at_pixels(frags.pixel, frags.tri, frags.q,
                                       band.shape[0] * band.shape[1])
    return visibility_at_pixels(prepared.screen, pixels, winner, band, context.perspective)
