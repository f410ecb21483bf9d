"""Per-pixel fragment lists for transmitting surfaces: every HSR algorithm's answer when a
scene holds glass.

An opaque scene needs one surface per pixel (the VisibilityBuffer); a scene with
transmitting surfaces (kt = 1 - opacity > 0) needs, per pixel, every surface on the view
ray up to and including the first opaque one, in order. `Layers` holds those lists for a
slice of band rows, compact and ordered pixel by pixel; `shading.composite` turns them
into colour with the over operator. The lists of a band grow with its depth complexity,
so a band is resolved in windows (row slices, cut again into column ranges when wide
or deep) of about LAYER_FRAGMENTS fragments (`layer_rows`): memory is bounded by that,
not by the image, the number of samples or the number of layers.

The transmitting contract of an HSR algorithm, beside `prepare` / `resolve_band`
(`hsr.contract.LayeredHsrAlgorithm`): `prepare_layers(screen, bands, context, kt) ->
state`, `layer_rows(state, band, k) -> [Band]` and
`resolve_layers(state, band, rows, context) -> Layers`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.hsr.visibility import VisibilityBuffer, visibility_at_pixels
from cg4render.pipeline.raster import Band, EdgeTable, ScreenTriangles, expand_runs

# fragments resolved at a time: a band is cut into row slices of about this many (an
# estimate from the triangles' bounding boxes, so never fewer rows than one)
LAYER_FRAGMENTS = 1 << 20


@dataclass
class Layers:
    """The surfaces seen at each covered pixel of `rows`, in order.

    screen : the triangles; rows : Band, the slice of rows the lists cover (a window of
        them when its columns are set)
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

    @property
    def fragments(self) -> int:
        """Surfaces listed, over every pixel."""
        return len(self.tri)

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


def cut_runs(per_unit: np.ndarray, limit: float) -> np.ndarray:
    """(c + 1,) offsets cutting units 0..n into consecutive runs of at most `limit` in
    total each, one unit at least (a unit over `limit` is a run of its own).
    per_unit : (n,) estimate per unit."""
    total = np.cumsum(per_unit)
    cuts = [0]
    while cuts[-1] < len(total):
        base = total[cuts[-1] - 1] if cuts[-1] else 0.0
        cuts.append(max(cuts[-1] + 1, int(np.searchsorted(total, base + limit, "right"))))
    cuts[-1] = min(cuts[-1], len(total))
    return np.array(cuts, np.int64)


def estimated_column_fragments(edges: EdgeTable, tris: np.ndarray, xy: np.ndarray,
                               rows: Band) -> np.ndarray:
    """(width,) an upper bound of the fragments on each column of `rows`: every
    triangle of `tris` counted over its rows in `rows` on each column of its bounding
    box."""
    first = np.clip(np.take(edges.row_top, tris), rows.y0, rows.y1)
    height = np.clip(np.take(edges.row_bottom, tris), rows.y0, rows.y1) - first
    x = xy[tris, :, 0]
    lo = np.clip(np.floor(x.min(axis=1)), 0, rows.width).astype(np.int64)
    hi = np.clip(np.ceil(x.max(axis=1)) + 1, 0, rows.width).astype(np.int64)
    step = np.zeros(rows.width + 1)
    np.add.at(step, lo, height)
    np.add.at(step, hi, -height)
    return np.cumsum(step[:-1])


def pixel_windows(band: Band, edges: EdgeTable, tris: np.ndarray, xy: np.ndarray, k: int,
                  limit: int | None = None) -> list:
    """Windows of `band` (a band of the sample image, k x k samples a pixel) holding
    whole pixels and about `limit` (default LAYER_FRAGMENTS) estimated fragments each.

    The band is cut at whole pixel rows (k sample rows) by the rows' estimates; a row
    slice over the limit is cut again at whole pixel columns (k sample columns) by the
    columns' estimates. Both estimates bound the fragments from above (bounding boxes),
    so a window's fragments stay under the limit whatever the width, k and depth
    complexity, unless one pixel's k x k samples alone exceed it: that pixel is then a
    window of its own, resolved whole.
    """
    limit = LAYER_FRAGMENTS if limit is None else limit
    per_row = estimated_row_fragments(edges, tris, xy, band)
    per_pixel_row = per_row.reshape(-1, k).sum(axis=1)
    windows = []
    cuts = k * cut_runs(per_pixel_row, limit)
    for a, b in zip(cuts[:-1], cuts[1:]):
        rows = Band(band.y0 + int(a), band.y0 + int(b), band.width)
        if per_row[a:b].sum() <= limit:
            windows.append(rows)
            continue
        per_column = estimated_column_fragments(edges, tris, xy, rows)
        columns = k * cut_runs(per_column.reshape(-1, k).sum(axis=1), limit)
        windows += [Band(rows.y0, rows.y1, rows.width, int(x0), int(x1))
                    for x0, x1 in zip(columns[:-1], columns[1:])]
    return windows


def layer_rows(state, band: Band, k: int = 1) -> list:
    """The windows of `band` to resolve at a time (see LAYER_FRAGMENTS and
    `pixel_windows`), for a state holding the triangles (`screen`), their `edges` and
    their `bins` per band; k : samples per pixel side of the band's image."""
    tris = state.bins[band.y0]
    if not len(tris):
        return [band]
    return pixel_windows(band, state.edges, tris, state.screen.xy, k)


def rank_major(start: np.ndarray):
    """Elements of lists grouped by list position: (by_length (m,), perm (k,), live (R,)).

    start : (m + 1,) list offsets (list i is elements [start[i], start[i + 1])).
    Lists are ranked by length, longest first (by_length (m,)); then
    perm = [the r-th element of lists by_length[:live[r]] for r = 0, 1, ...], where
    live[r] counts the lists longer than r. So position r of every list is one slice
    perm[offset[r]:offset[r + 1]], in by_length order, and a loop over list positions
    (the depth layers) runs over slices only, never over pixels.
    """
    counts = np.diff(start)
    by_length = np.argsort(-counts, kind="stable")                      # (m,)
    depth = int(counts.max(initial=0))
    live = len(counts) - np.searchsorted(np.sort(counts), np.arange(depth), side="right")
    first = start[:-1][by_length]
    rank = np.repeat(np.arange(depth), live)                             # (k,)
    position = expand_runs(np.zeros(depth, np.int64), live)   # the list's place in by_length
    return by_length, first[position] + rank, live


def by_position(start: np.ndarray):
    """(by_length (m,), steps): the lists' elements position by position, for loops over
    depth layers. steps[r] = (n, index): the n lists longer than r are by_length[:n],
    and index (n,) their r-th elements, in that order (see rank_major)."""
    by_length, perm, live = rank_major(start)
    offset = np.r_[0, np.cumsum(live)]
    return by_length, [(n, perm[offset[r]:offset[r + 1]]) for r, n in enumerate(live)]


@dataclass
class CoverageLists:
    """Per-pixel fragment lists with coverage masks (the A-buffer's), for a slice of rows
    of the sample image (k x k samples per pixel, k > 1).

    screen : the triangles, in sample-image coordinates; rows : Band of sample rows (a
        whole number of pixel rows); k : samples per pixel side
    pixel, tri : (u,) int64 each fragment's pixel (row-major in the slice's pixel rows,
        ascending) and index into `screen`; mask : (u,) uint64, bit j k + i set for the
        fragment's samples (i, j) that no opaque fragment earlier in the list covers
        (never 0)
    start : (m + 1,) int64 list offsets, as Layers.start

    A pixel's list runs front to back *per sample*: at each sample, the fragments whose
    mask holds it are in depth order, nearest first.
    """

    screen: ScreenTriangles
    rows: Band
    k: int
    pixel: np.ndarray
    tri: np.ndarray
    mask: np.ndarray
    start: np.ndarray
    perspective: bool = True

    @property
    def fragments(self) -> int:
        """Surfaces listed, over every sample (the masks' bits)."""
        return int(np.take(BITS_IN_BYTE, self.mask.view(np.uint8)).sum())


# number of bits set in each byte value 0..255
BITS_IN_BYTE = np.unpackbits(np.arange(256, dtype=np.uint8)[:, None], axis=1).sum(axis=1)


def mask_bits(mask: np.ndarray, n: int) -> np.ndarray:
    """(u, n) bool: bit s of each (u,) uint64 mask, s < n."""
    little = np.ascontiguousarray(mask, "<u8").view(np.uint8).reshape(-1, 8)
    return np.unpackbits(little, axis=1, bitorder="little")[:, :n].astype(bool)


def report(stats, fragments: int, layers: np.ndarray) -> None:
    """--stats: fragments composited (one per listed surface at each pixel, or at each
    sample), and the longest list. layers : (m,) surfaces composited per pixel (with
    samples, the most at one of its samples)."""
    if stats is None:
        return
    stats.add("layer fragments", fragments)
    stats.peak("max layers", int(layers.max()) if len(layers) else 0)
