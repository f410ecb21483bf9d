"""A-buffer (Carpenter 1984): per-pixel lists of fragments, merged by depth, resolved front
to back; with one sample per pixel each fragment covers its pixel's single sample.

Trade-off: the z-buffer keeps one surface per pixel and needs a second pass for what it
can see through; the A-buffer keeps every fragment of the band in one list per pixel
(one sort by (pixel, depth) of all of them, np.lexsort), so opaque and transmitting
surfaces are resolved in one pass, at the cost of sorting every fragment even in an
opaque scene. Ties go to the lowest triangle index, as in the z-buffer.
"""

from __future__ import annotations

import numpy as np

from cg4render.hsr.contract import HsrContext
from cg4render.hsr.layers import Layers, layers_of, order_by_depth, up_to_first_opaque
from cg4render.hsr.visibility import VisibilityBuffer, visibility_at_pixels
from cg4render.hsr.zbuffer import Prepared, layer_rows, prepare, prepare_layers  # noqa: F401
from cg4render.pipeline.raster import Band, rasterize_band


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
