"""A-buffer (Carpenter 1984): per-pixel lists of fragments, merged by depth, resolved front
to back; with one sample per pixel each fragment covers its pixel's single sample, with
k x k samples a fragment is one triangle's samples in a pixel, held as a coverage mask.

Trade-off: the z-buffer keeps one surface per pixel and needs a second pass for what it
can see through; the A-buffer keeps every fragment of the band in one list per pixel
(one sort by (pixel, depth) of all of them, np.lexsort), so opaque and transmitting
surfaces are resolved in one pass, at the cost of sorting every fragment even in an
opaque scene. With samples its lists are the pixels', not the samples' (a fragment is
shaded once and sorted once for all its samples), and only pixels where surfaces
interpenetrate are cut to the samples. Ties go to the lowest triangle index, as in the
z-buffer.
"""

from __future__ import annotations

import numpy as np

from cg4render.hsr.contract import HsrContext
from cg4render.hsr.layers import (
    CoverageLists,
    Layers,
    by_position,
    layers_of,
    mask_bits,
    order_by_depth,
    segment_starts,
    up_to_first_opaque,
)
from cg4render.hsr.visibility import VisibilityBuffer, visibility_at_pixels
from cg4render.hsr.zbuffer import Prepared, layer_rows, prepare, prepare_layers  # noqa: F401
from cg4render.pipeline.raster import Band, rasterize_band
from cg4render.pipeline.samples import pixel_of_sample


def sorted_fragments(prepared: Prepared, band: Band, rows: Band, stats):
    """The fragments of `rows` merged into per-pixel lists, nearest first:
    (pixel, tri) (k,) int64 arrays sorted by pixel, then depth."""
    frags = rasterize_band(prepared.screen, prepared.edges, prepared.bins[band.y0], rows)
    if stats is not None:
        stats.add("fragments", len(frags.tri))
    order = order_by_depth(frags.pixel, frags.q)
    return frags.pixel[order], frags.tri[order]


def resolve_band(prepared: Prepared, band: Band, context: HsrContext) -> VisibilityBuffer:
    """Opaque surfaces: the head of each pixel's sorted list is seen."""
    pixel, tri = sorted_fragments(prepared, band, band, context.stats)
    head = np.r_[True, pixel[1:] != pixel[:-1]] if len(pixel) else np.zeros(0, bool)
    return visibility_at_pixels(prepared.screen, pixel[head], tri[head], band,
                                context.perspective)


def resolve_layers(prepared: Prepared, band: Band, rows: Band,
                   context: HsrContext) -> Layers:
    """Each pixel's sorted list, up to and including its first opaque fragment."""
    pixel, tri = sorted_fragments(prepared, band, rows, context.stats)
    seen = up_to_first_opaque(pixel, np.take(prepared.kt, tri) == 0)
    return layers_of(prepared.screen, rows, pixel[seen], tri[seen], context.perspective)


def resolve_coverage(prepared: Prepared, band: Band, rows: Band,
                     context: HsrContext) -> CoverageLists:
    """Per-pixel lists of fragments with coverage masks over the k x k samples (k > 1).

    band, rows : the sample image's band and a slice of it holding whole pixel rows.
    A fragment is one triangle's samples in one pixel: a coverage mask, and the nearest
    and farthest q = 1/w at them. Each pixel's fragments are merged into one list by
    their nearest q (one np.lexsort by (pixel, -q_near, triangle)); a fragment then
    hides, at the samples its mask shares with later ones, whatever an opaque fragment
    would. The merged order is exact at every sample where each fragment's farthest q
    is nearer than the nearest q of every later fragment sharing a sample; a pixel where
    it is not (surfaces interpenetrating or touching inside the pixel, Carpenter's
    case) has its fragments cut into one-sample fragments sorted by the depth at that
    sample, so the list is exact per sample there too.
    """
    k = context.samples
    screen = prepared.screen
    frags = rasterize_band(screen, prepared.edges, prepared.bins[band.y0], rows)
    if context.stats is not None:
        context.stats.add("fragments", len(frags.tri))
    samples = pixel_samples(frags, rows, k, len(screen))
    pixel, tri, mask, q_near, q_far = merged_fragments(samples)
    lists = segment_starts(pixel)
    tangled = np.zeros(rows.shape[0] // k * (rows.width // k), bool)
    tangled[pixel[lists[out_of_order(lists, mask, q_near, q_far, k * k)]]] = True
    # tangled pixels: one fragment per sample, sorted by the depth at it
    s_pixel, s_slot, s_tri, s_q = samples
    whole = ~tangled[pixel]
    single = np.flatnonzero(tangled[s_pixel])
    single = single[np.lexsort((s_tri[single], -s_q[single], s_pixel[single]))]
    u_pixel = np.r_[pixel[whole], s_pixel[single]]
    by_pixel = np.argsort(u_pixel, kind="stable")
    u_pixel = u_pixel[by_pixel]
    u_tri = np.r_[tri[whole], s_tri[single]][by_pixel]
    u_mask = np.r_[mask[whole], sample_bit(s_slot[single])][by_pixel]
    u_mask = unhidden(segment_starts(u_pixel), u_mask, np.take(prepared.kt, u_tri) == 0)
    seen = u_mask != 0
    if context.stats is not None:
        context.stats.add("abuffer tangled pixels", int(np.count_nonzero(tangled)))
    return CoverageLists(screen, rows, k, u_pixel[seen], u_tri[seen], u_mask[seen],
                         segment_starts(u_pixel[seen]), context.perspective)


def sample_bit(slot: np.ndarray) -> np.ndarray:
    """(j,) uint64 masks of one sample each, bit `slot`."""
    return np.left_shift(np.uint64(1), slot.astype(np.uint64))


def pixel_samples(frags, rows: Band, k: int, n_tri: int):
    """The sample fragments of `rows` grouped by (pixel, triangle): (pixel, slot, tri, q),
    each (j,), sorted by pixel, then triangle (slot j k + i of sample (i, j))."""
    pixel, slot = pixel_of_sample(frags.pixel, rows.width // k, k)
    order = np.argsort(pixel * max(n_tri, 1) + frags.tri, kind="stable")
    return pixel[order], slot[order], frags.tri[order], frags.q[order]


def merged_fragments(samples):
    """One fragment per (pixel, triangle) of the grouped samples, merged into per-pixel
    lists by depth: (pixel, tri, mask, q_near, q_far), each (u,), sorted by pixel, then
    nearest q_near first (ties: the lowest triangle). mask : uint64 the samples' bits
    ORed; q_near, q_far : the largest and smallest q = 1/w at them."""
    pixel, slot, tri, q = samples
    first = np.r_[0, np.flatnonzero((pixel[1:] != pixel[:-1]) | (tri[1:] != tri[:-1])) + 1] \
        if len(pixel) else np.zeros(0, np.int64)
    if not len(first):
        return pixel, tri, sample_bit(slot), q, q
    mask = np.bitwise_or.reduceat(sample_bit(slot), first)
    q_near, q_far = np.maximum.reduceat(q, first), np.minimum.reduceat(q, first)
    merged = np.lexsort((tri[first], -q_near, pixel[first]))        # per pixel, by depth
    return (pixel[first][merged], tri[first][merged], mask[merged], q_near[merged],
            q_far[merged])


def out_of_order(start: np.ndarray, mask: np.ndarray, q_near: np.ndarray,
                 q_far: np.ndarray, n: int) -> np.ndarray:
    """(t,) the lists (indices into start[:-1]) whose merged list may be out of depth order at a
    sample: a fragment whose nearest q is not strictly farther than the farthest q of
    every earlier fragment of its list that shares a sample with it.

    start : (m + 1,) list offsets; mask : (u,) uint64; q_near, q_far : (u,).
    Per list and sample, the running minimum of the q_far of the fragments covering it.
    """
    by_length, steps = by_position(start)
    far = np.full((len(by_length), n), np.inf, q_far.dtype)
    bad = np.zeros(len(by_length), bool)
    for size, i in steps:
        b, f = mask_bits(mask[i], n), far[:size]
        bad[:size] |= (b & (f <= q_near[i][:, None])).any(axis=1)
        far[:size] = np.where(b, np.minimum(f, q_far[i][:, None]), f)
    return by_length[bad]


def unhidden(start: np.ndarray, mask: np.ndarray, opaque: np.ndarray) -> np.ndarray:
    """(u,) uint64 each fragment's mask without the samples an earlier opaque fragment
    of its list covers (a sample is hidden behind an opaque fragment covering it).

    start : (m + 1,) list offsets of lists exact per sample; mask : (u,); opaque : (u,).
    """
    by_length, steps = by_position(start)
    hidden = np.zeros(len(by_length), np.uint64)
    out = np.empty_like(mask)
    for size, i in steps:
        out[i] = mask[i] & ~hidden[:size]
        hidden[:size] |= np.where(opaque[i], mask[i], np.uint64(0))
    return out
