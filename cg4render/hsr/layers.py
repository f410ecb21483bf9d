"""Per-pixel fragment lists for transmitting surfaces: every HSR algorithm's answer when a
scene holds glass.

An opaque scene needs one surface per pixel (the VisibilityBuffer); a scene with
transmitting surfaces (kt = 1 - opacity > 0) needs, per pixel, every surface on the view
ray up to and including the first opaque one, in order. `Layers` holds those lists for a
slice of band rows, compact and ordered pixel by pixel; `shading.composite` turns them
into colour with the over operator. The lists of a band grow with its depth complexity,
so a band is resolved in row slices of about LAYER_FRAGMENTS fragments (`layer_rows`):
memory is bounded by that, not by the image or by the number of layers.

The transmitting contract of an HSR algorithm, beside `prepare` / `resolve_band`
(`hsr.contract.LayeredHsrAlgorithm`): `prepare_layers(screen, bands, context, kt) ->
state`, `layer_rows(state, band) -> [Band]` and
`resolve_layers(state, band, rows, context) -> Layers`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.hsr.visibility import VisibilityBuffer, visibility_at_pixels
from cg4render.pipeline.raster import Band, EdgeTable, ScreenTriangles

# fragments resolved at a time: a band is cut into row slices of about this many (an
# estimate from the triangles' bounding boxes, so never fewer rows than one)
LAYER_FRAGMENTS = 1 << 20


@dataclass
class Layers:
    """The surfaces seen at each covered pixel of `rows`, in order.

    screen : the triangles; rows : Band, the slice of rows the lists cover
    pixel, tri : (k,) int64 fragments, row-major pixel index in `rows` (ascending) and
        index into `screen`; each pixel's run is its list
    start : (m + 1,) int64, pixel i's list is fragments [start[i], start[i + 1])
    perspective : interpolation of the barycentrics (see `surfaces`)
    front_first : True when each list runs nearest first (the over operator front to
        back); False when it runs back to front (the painter's order of blending)
    """

    screen: ScreenTriangles
    rows: Band
    pixel: np.ndarray
    tri: np.ndarray
    start: np.ndarray
    perspective: bool = True
    front_first: bool = True

    @property
    def pixels(self) -> np.ndarray:
        """(m,) the covered pixels, ascending."""
        return self.pixel[self.start[:-1]]

    @property
    def counts(self) -> np.ndarray:
        """(m,) list length of each covered pixel."""
        return np.diff(self.start)

    def faces(self, index: np.ndarray) -> np.ndarray:
        """(j,) global primitive ids of fragments `index`."""
        return np.take(self.screen.face, np.take(self.tri, index))

    def surfaces(self, index: np.ndarray) -> VisibilityBuffer:
        """Face, depth and barycentrics of fragments `index` (j,), from the arithmetic
        every HSR uses for its visible surface (`visibility_at_pixels`), so two
        algorithms that order alike agree bit for bit."""
        return visibility_at_pixels(self.screen, np.take(self.pixel, index),
                                    np.take(self.tri, index), self.rows, self.perspective)

    def nearest(self) -> VisibilityBuffer:
        """The nearest surface of each covered pixel (its face and depth go to the EXR)."""
        return self.surfaces(self.start[:-1] if self.front_first else self.start[1:] - 1)


def segment_starts(pixel: np.ndarray) -> np.ndarray:
    """(m + 1,) offsets of the runs of equal values in a sorted (k,) array, then k."""
    if not len(pixel):
        return np.zeros(1, np.int64)
    return np.r_[np.flatnonzero(np.r_[True, pixel[1:] != pixel[:-1]]), len(pixel)]


def list_positions(pixel: np.ndarray) -> np.ndarray:
    """(k,) each element's position in its run of equal values (pixel : (k,) sorted)."""
    start = segment_starts(pixel)
    return np.arange(len(pixel)) - np.repeat(start[:-1], np.diff(start))


def exclusive_segment_sum(values: np.ndarray, start: np.ndarray) -> np.ndarray:
    """(k,) per element, the sum of the earlier elements of its segment (a segmented
    exclusive cumsum). values : (k,) int; start : (m + 1,) segment offsets."""
    total = np.cumsum(values)
    before = total - values
    seg_base = before[start[:-1]]                                          # (m,)
    return before - np.repeat(seg_base, np.diff(start))


def up_to_first_opaque(pixel: np.ndarray, opaque: np.ndarray) -> np.ndarray:
    """(k,) bool: the fragments of lists ordered nearest first that no opaque fragment
    hides, i.e. up to and including each pixel's first opaque one.

    pixel : (k,) sorted by pixel; opaque : (k,) bool.
    """
    start = segment_starts(pixel)
    return exclusive_segment_sum(opaque.astype(np.int64), start) == 0


def from_last_opaque(pixel: np.ndarray, opaque: np.ndarray) -> np.ndarray:
    """(k,) bool: for lists ordered back to front (paint order), the fragments painted
    over nothing opaque later, i.e. from each pixel's last opaque one on."""
    start = segment_starts(pixel)
    o = opaque.astype(np.int64)
    later = np.repeat(np.add.reduceat(o, start[:-1]) if len(o) else o, np.diff(start)) - \
        exclusive_segment_sum(o, start) - o
    return later == 0


def order_nearest_first(pixel: np.ndarray, tri: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(k,) permutation: by pixel, then nearest first (largest q = 1/w), then the lowest
    triangle index (the z-buffer's tie rule)."""
    return np.lexsort((tri, -q, pixel))


def order_by_depth(pixel: np.ndarray, q: np.ndarray) -> np.ndarray:
    """order_nearest_first for fragments in ascending triangle order (as the scanline
    core emits them): a stable sort by pixel, then depth, keeps that order on ties."""
    return np.lexsort((-q, pixel))


def layers_of(screen: ScreenTriangles, rows: Band, pixel: np.ndarray, tri: np.ndarray,
              perspective: bool, front_first: bool = True) -> Layers:
    """Layers from fragments already ordered per pixel (pixel : (k,) sorted, tri : (k,))."""
    return Layers(screen, rows, pixel, tri, segment_starts(pixel), perspective, front_first)


def tri_kt(screen: ScreenTriangles, kt: np.ndarray) -> np.ndarray:
    """(n,) transmission coefficient of each screen triangle from kt : (f,) per face."""
    return np.take(kt, screen.face) if len(screen) else np.zeros(0, kt.dtype)


def estimated_row_fragments(edges: EdgeTable, tris: np.ndarray, xy: np.ndarray,
                            band: Band) -> np.ndarray:
    """(h,) an upper bound of the fragments on each row of `band`: every triangle of
    `tris` counted over its bounding box's width on each of its rows."""
    h = band.shape[0]
    first = np.clip(np.take(edges.row_top, tris), band.y0, band.y1) - band.y0
    end = np.clip(np.take(edges.row_bottom, tris), band.y0, band.y1) - band.y0
    x = xy[tris, :, 0]
    width = np.clip(np.ceil(x.max(axis=1)) - np.floor(x.min(axis=1)) + 1, 0, band.width)
    step = np.zeros(h + 1)
    np.add.at(step, first, width)
    np.add.at(step, end, -width)
    return np.cumsum(step[:h])


def row_slices(band: Band, per_row: np.ndarray, limit: int | None = None) -> list:
    """Cut `band` into consecutive row slices of about `limit` (default LAYER_FRAGMENTS)
    estimated fragments each, one row at least. per_row : (h,) estimate per row."""
    limit = LAYER_FRAGMENTS if limit is None else limit
    h = band.shape[0]
    total = np.cumsum(per_row)
    cuts = [0]
    while cuts[-1] < h:
        base = total[cuts[-1] - 1] if cuts[-1] else 0.0
        cuts.append(max(cuts[-1] + 1, int(np.searchsorted(total, base + limit, "right"))))
    cuts[-1] = min(cuts[-1], h)
    return [Band(band.y0 + a, band.y0 + b, band.width) for a, b in zip(cuts[:-1], cuts[1:])]


def layer_rows(state, band: Band) -> list:
    """The row slices of `band` to resolve at a time (see LAYER_FRAGMENTS), for a state
    holding the triangles (`screen`), their `edges` and their `bins` per band."""
    tris = state.bins[band.y0]
    if not len(tris):
        return [band]
    return row_slices(band, estimated_row_fragments(state.edges, tris, state.screen.xy, band))


def report(stats, layers: Layers) -> None:
    """--stats: composited fragments, and the longest list."""
    if stats is None:
        return
    counts = layers.counts
    stats.add("layer fragments", int(counts.sum()))
    stats.peak("max layers", int(counts.max()) if len(counts) else 0)
