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
from cg4render.hsr.layers import Layers, layers_of, order_by_depth, tri_kt
from cg4render.hsr.layers import layer_rows as layer_rows  # the layered contract
from cg4render.hsr.visibility import VisibilityBuffer, visibility_at_pixels
from cg4render.kernels import kernel, same_float_dtype
from cg4render.pipeline.raster import (
    FRAGMENTS_PER_SAMPLE,
    Band,
    ScreenTriangles,
    bands_of_rows,
    edge_table,
    fragment_chunks,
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
        self.kt = None               # (n,) kt of each triangle (transmitting scenes)
        # the arrays the compiled resolve reads, None: the numpy path resolves
        self.kernel_arguments = kernel_arguments(self) if kernel("zbuffer") else None


def prepare(screen: ScreenTriangles, bands, context: HsrContext) -> Prepared:
    """The edge table, the bins and the triangle setup (in row chunks over the pool)."""
    return Prepared(screen, bands, context.pool, context.threads)


def nearest_per_pixel(pixel: np.ndarray, tri: np.ndarray, q: np.ndarray,
                      n_pixels: int) -> np.ndarray:
    """(n_pixels,) winning triangle per pixel (-1: none): largest q, then lowest index."""
    return nearest_dense(pixel, tri, q, n_pixels)[1]


def nearest_at_pixels(pixel: np.ndarray, tri: np.ndarray, q: np.ndarray, n_pixels: int):
    """The covered pixels (ascending) and each one's winner: largest q, then lowest index.

    pixel, tri, q : (m,) fragments of a band of n_pixels pixels. Returns two (k,) int64
    arrays. The depth buffer spans the fragments' pixels only, first to last (the rows
    of the band that a mesh covers), not all n_pixels.
    """
    if len(pixel) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    first = int(pixel.min())
    _, winner = nearest_dense(pixel - first, tri, q, int(pixel.max()) + 1 - first,
                              empty=NONE)
    covered = np.flatnonzero(winner != NONE)
    return covered + first, winner[covered]


# the winner of a pixel no fragment covers, before it is reported as -1
NONE = np.iinfo(np.int64).max


def nearest_dense(pixel: np.ndarray, tri: np.ndarray, q: np.ndarray, n_pixels: int,
                  empty: int = -1):
    """(n_pixels,) largest q (-inf: none) and its lowest-index triangle (`empty`: none)."""
    best_q = np.full(n_pixels, -np.inf, dtype=q.dtype)
    np.maximum.at(best_q, pixel, q)
    nearest = q == np.take(best_q, pixel)
    winner = np.full(n_pixels, NONE, dtype=np.int64)
    np.minimum.at(winner, pixel[nearest], tri[nearest])
    if empty != NONE:
        winner[winner == NONE] = empty
    return best_q, winner


def resolve_band(prepared: Prepared, band: Band, context: HsrContext) -> VisibilityBuffer:
    """Nearest fragment per pixel, the band's triangles rasterised in chunks of bounded
    fragment count (see raster.fragment_chunks); each chunk's nearest is merged into the
    running one, so the answer is the one all fragments at once would give.

    The compiled kernel (kernels/zbuffer.pyx) or the numpy scanline core give each
    chunk's nearest, the same bits either way.
    """
    tris = np.ascontiguousarray(prepared.bins[band.y0], np.int64)
    if prepared.kernel_arguments is not None and kernel("zbuffer") is not None:
        nearest, chunks = compiled_nearest, compiled_chunks(prepared, tris, band)
    else:
        nearest, chunks = numpy_nearest, fragment_chunks(prepared.edges, tris, band)
    best_q = winner = None
    for tris in chunks:
        chunk_q, chunk_winner, lo = nearest(prepared, tris, band, context.stats)
        if len(chunks) == 1:
            covered = np.flatnonzero(chunk_winner != NONE)
            return visibility_at_pixels(prepared.screen, covered + lo,
                                        chunk_winner[covered], band, context.perspective)
        part = slice(lo, lo + len(chunk_q))
        if best_q is None:
            n_pixels = band.shape[0] * band.shape[1]
            best_q = np.full(n_pixels, -np.inf, dtype=chunk_q.dtype)
            winner = np.full(n_pixels, NONE, dtype=np.int64)
            best_q[part], winner[part] = chunk_q, chunk_winner
            continue
        # nearer wins; on a tie the earlier chunk's triangle, whose index is lower
        nearer = np.flatnonzero(chunk_q > best_q[part]) + lo
        best_q[nearer], winner[nearer] = chunk_q[nearer - lo], chunk_winner[nearer - lo]
    pixels = np.flatnonzero(winner != NONE)
    return visibility_at_pixels(prepared.screen, pixels, winner[pixels], band,
                                context.perspective)


def numpy_nearest(prepared: Prepared, tris: np.ndarray, band: Band, stats):
    """The depth buffer of triangles `tris` in `band`, from their fragments.

    Returns ((p,) largest q, (p,) its lowest-index triangle, lo): pixels [lo, lo + p)
    of the band, as nearest_dense with empty = NONE (NONE also where the largest q is
    NaN); every pixel outside them is uncovered.
    """
    frags = rasterize_band(prepared.screen, prepared.edges, tris, band)
    if stats is not None:
        stats.add("fragments", len(frags.tri))
    if len(frags.pixel) == 0:
        return np.zeros(0, frags.q.dtype), np.zeros(0, np.int64), 0
    first = int(frags.pixel.min())
    best_q, winner = nearest_dense(frags.pixel - first, frags.tri, frags.q,
                                   int(frags.pixel.max()) + 1 - first, empty=NONE)
    return best_q, winner, first


def compiled_nearest(prepared: Prepared, tris: np.ndarray, band: Band, stats):
    """numpy_nearest by the compiled kernel (kernels/zbuffer.pyx): the same buffer, over
    the rows the triangles cover, without fragment arrays."""
    compiled, arguments = kernel("zbuffer"), prepared.kernel_arguments
    row_lo, row_hi = compiled.covered_rows(arguments[2], arguments[4], tris, band.y0,
                                           band.y1)
    n_pixels = (row_hi - row_lo) * band.width
    best_q, winner = np.empty(n_pixels), np.empty(n_pixels, np.int64)
    fragments = compiled.nearest_in_band(*arguments, tris, band.y0, band.y1, band.width,
                                         *band.columns, row_lo, best_q, winner)
    if stats is not None:
        stats.add("fragments", fragments)
    return best_q, winner, (row_lo - band.y0) * band.width


def compiled_chunks(prepared: Prepared, tris: np.ndarray, band: Band) -> list:
    """raster.fragment_chunks, its bound summed by the kernel: one run when it fits."""
    edge, _, row_top, _, row_bottom = prepared.kernel_arguments[:5]
    bound = kernel("zbuffer").fragment_bound(edge, row_top, row_bottom, tris, band.y0,
                                             band.y1, band.width)
    if len(tris) == 0 or bound <= FRAGMENTS_PER_SAMPLE * band.shape[0] * band.shape[1]:
        return [tris]
    return fragment_chunks(prepared.edges, tris, band)


def kernel_arguments(prepared: Prepared):
    """The per-triangle arrays the kernel reads, contiguous, in one float dtype (float32
    or float64); None when the triangles mix dtypes (the numpy path then resolves)."""
    edges, s, screen = prepared.edges, prepared.screen.setup(), prepared.screen
    if not same_float_dtype(edges.edge, screen.q, s.qa, s.qb, s.x0, s.y0):
        return None
    return tuple(np.ascontiguousarray(a) for a in (
        edges.edge, edges.long_left.view(np.uint8), edges.row_top, edges.row_mid,
        edges.row_bottom, screen.q, s.qa, s.qb, s.x0, s.y0))


# ---------------------------------------------------------------------------------------
# Transmitting surfaces (the contract in hsr.layers)

def prepare_layers(screen: ScreenTriangles, bands, context: HsrContext,
                   kt: np.ndarray) -> Prepared:
    """`prepare`, and the transmission coefficient of every triangle (kt : (f,) per face)."""
    prepared = Prepared(screen, bands, context.pool, context.threads)
    prepared.kt = tri_kt(screen, kt)
    return prepared


def resolve_layers(prepared: Prepared, band: Band, rows: Band,
                   context: HsrContext) -> Layers:
    """The opaque surfaces by the depth buffer, then the transmitting fragments in front of
    each pixel's opaque depth, sorted per pixel nearest first, the opaque one last."""
    frags = rasterize_band(prepared.screen, prepared.edges, prepared.bins[band.y0], rows)
    if context.stats is not None:
        context.stats.add("fragments", len(frags.tri))
    n_pixels = rows.shape[0] * rows.shape[1]
    opaque = np.take(prepared.kt, frags.tri) == 0
    keep = ~opaque
    if opaque.any():
        o = np.flatnonzero(opaque)
        covered, winner = nearest_at_pixels(frags.pixel[o], frags.tri[o], frags.q[o],
                                            n_pixels)
        depth_q = np.full(n_pixels, -np.inf, frags.q.dtype)      # the opaque depth buffer
        np.maximum.at(depth_q, frags.pixel[o], frags.q[o])
        winner_of = np.full(n_pixels, np.iinfo(np.int64).max, np.int64)
        winner_of[covered] = winner
        front_q, front_tri = depth_q[frags.pixel], winner_of[frags.pixel]
        # transmitting fragments in front of the opaque depth (at it: lower index first,
        # the z-buffer's tie rule), and the opaque winner itself
        keep &= (frags.q > front_q) | ((frags.q == front_q) & (frags.tri < front_tri))
        keep |= frags.tri == front_tri
    kept = np.flatnonzero(keep)               # still in ascending triangle order
    pixel, tri = frags.pixel[kept], frags.tri[kept]
    order = order_by_depth(pixel, frags.q[kept])
    return layers_of(prepared.screen, rows, pixel[order], tri[order],
                     context.perspective)
