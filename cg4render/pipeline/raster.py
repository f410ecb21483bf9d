"""The scanline core: screen triangles -> fragments, vectorised over all triangles of a band.

Edges -> spans per scanline -> fragments, expanded with `repeat`/`cumsum`. Exactness:
pixels are sampled at their centres (x + 0.5, y + 0.5); the top-left rule decides
centres that lie on an edge; and each edge's crossing of a scanline is computed from
its two endpoints in a canonical order (upper endpoint first), so the two triangles
that share an edge compute the same bits and split the scanline at the same pixel:
a closed mesh has no cracks and no double hits.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from cg4render.kernels import kernel
from cg4render.pipeline.camera import viewport
from cg4render.pipeline.clip import ClipTriangles

# pixels per band: bands bound the memory of fragments and of the visibility buffer
BAND_PIXELS = 1 << 17
# fragments rasterised at once, per sample of the band: a band's triangles go through
# the scanline core in runs whose fragment bound is under this many per band sample
# plus one triangle's (itself at most one per sample), so a band holds at most
# (FRAGMENTS_PER_SAMPLE + 1) x band samples fragments, whatever the depth complexity
FRAGMENTS_PER_SAMPLE = 4


@dataclass
class ScreenTriangles:
    """Triangles after the perspective divide, wound so that `area2` > 0.

    xy : (n, 3, 2) float, pixel coordinates (row 0 at the top)
    q : (n, 3) float, 1 / w (w = eye-space depth); affine in screen space
    z : (n, 3) float, NDC depth in [-1, 1]; affine in screen space
    face : (n,) int64, global primitive id
    bary : (n, 3, 3) float, corner k's barycentric coordinates in its face
    """

    xy: np.ndarray
    q: np.ndarray
    z: np.ndarray
    face: np.ndarray
    bary: np.ndarray
    # (n,) int8 what `bary` is per triangle (IDENTITY, SWAP12 or GENERAL), None: not known
    bary_kind: np.ndarray | None = None
    # per-triangle constants, computed once on first use (see `setup`)
    _setup: TriangleSetup | None = field(default=None, init=False, repr=False,
                                           compare=False)

    def __len__(self):
        return len(self.face)

    def take(self, index) -> ScreenTriangles:
        return ScreenTriangles(self.xy[index], self.q[index], self.z[index],
                               self.face[index], self.bary[index],
                               None if self.bary_kind is None else self.bary_kind[index])

    @staticmethod
    def concat(parts) -> ScreenTriangles:
        """The triangles of `parts`, in order."""
        parts = list(parts)
        if len(parts) == 1:
            return parts[0]
        kinds = [p.bary_kind if p.bary_kind is not None else bary_kinds(p.bary)
                 for p in parts]
        return ScreenTriangles(*(np.concatenate([getattr(p, name) for p in parts])
                                 for name in ("xy", "q", "z", "face", "bary")),
                               np.concatenate(kinds))

    @property
    def area2(self) -> np.ndarray:
        """(n,) twice the signed area (x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0)."""
        e1 = self.xy[:, 1] - self.xy[:, 0]
        e2 = self.xy[:, 2] - self.xy[:, 0]
        return e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1]

    def setup(self, pool=None, workers: int = 1) -> TriangleSetup:
        """The per-triangle constants of interpolation (computed once, then reused).

        Two threads may race to compute it; both get the same values.
        """
        if self._setup is None:
            self._setup = triangle_setup(self, pool, workers)
        return self._setup


@dataclass
class TriangleSetup:
    """Per-triangle constants, so per-pixel work is a gather and a multiply-add.

    grad : (n, 4) float, (d lambda_1/dx, d lambda_1/dy, d lambda_2/dx, d lambda_2/dy)
    x0, y0 : (n,) float, corner 0 (the origin of every affine interpolation)
    qa, qb : (n,) float, dq/dx and dq/dy of q = 1/w
    clipped : (n,) bool, corners' barycentrics in the face are not the identity
    """

    grad: np.ndarray
    x0: np.ndarray
    y0: np.ndarray
    qa: np.ndarray
    qb: np.ndarray
    bary_kind: np.ndarray


# what a triangle's corner barycentrics (in its face) are: the identity (an unclipped
# triangle), the identity with corners 1 and 2 swapped (an unclipped triangle rewound),
# or anything else (a piece of a clipped triangle)
IDENTITY, SWAP12, GENERAL = 0, 1, 2


def bary_kinds(bary: np.ndarray) -> np.ndarray:
    """(n,) int8 kind of each (n, 3, 3) corner-barycentric matrix."""
    identity = np.eye(3, dtype=bary.dtype)
    kind = np.full(len(bary), GENERAL, np.int8)
    kind[(bary == identity[[0, 2, 1]]).all(axis=(1, 2))] = SWAP12
    kind[(bary == identity).all(axis=(1, 2))] = IDENTITY
    return kind


def concat_fields(parts):
    """One dataclass of the parts' array fields concatenated, in order."""
    parts = list(parts)
    if len(parts) == 1:
        return parts[0]
    cls = type(parts[0])
    return cls(*(np.concatenate([getattr(p, f.name) for p in parts])
                 for f in fields(cls) if f.init))


def triangle_setup(screen: ScreenTriangles, pool=None, workers: int = 1) -> TriangleSetup:
    """Gradients and corner-0 values of every triangle, in row chunks over `pool`."""
    from cg4render.pipeline.chunks import map_chunks

    kind = screen.bary_kind if screen.bary_kind is not None else bary_kinds(screen.bary)
    compiled = kernel("raster", screen.xy, screen.q)
    if compiled is not None:
        n, dtype = len(screen), screen.xy.dtype
        s = TriangleSetup(np.empty((n, 4), dtype), *(np.empty(n, dtype) for _ in range(4)),
                          kind)
        xy, q = np.ascontiguousarray(screen.xy), np.ascontiguousarray(screen.q)
        map_chunks(pool, workers, lambda a, b: compiled.triangle_setup(
            xy[a:b], q[a:b], s.grad[a:b], s.x0[a:b], s.y0[a:b], s.qa[a:b], s.qb[a:b]), n)
        return s
    if pool is not None and workers > 1:
        return concat_fields(map_chunks(pool, workers, lambda a, b: triangle_setup(
            screen.take(slice(a, b))), len(screen)))
    # the gradients and corner-0 values of every triangle (the same bits as per pixel)
    everything = slice(None)
    (a1, b1), (a2, b2) = barycentric_gradients(screen, everything)
    q = screen.q
    dq1, dq2 = q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]
    return TriangleSetup(np.stack([a1, b1, a2, b2], axis=1), screen.xy[:, 0, 0].copy(),
                         screen.xy[:, 0, 1].copy(), dq1 * a1 + dq2 * a2, dq1 * b1 + dq2 * b2,
                         kind)


@dataclass(frozen=True)
class Band:
    """Rows [y0, y1) of an image `width` columns wide; pixels are indexed row-major over
    the whole width from row y0. A band holds all columns; a window of it (x0, x1 set:
    columns [x0, x1)) limits which fragments are emitted, not how pixels are indexed."""

    y0: int
    y1: int
    width: int
    x0: int = 0
    x1: int | None = None

    @property
    def shape(self):
        return (self.y1 - self.y0, self.width)

    @property
    def columns(self) -> tuple:
        """(x0, x1): the columns the band's fragments lie in."""
        return self.x0, self.width if self.x1 is None else self.x1


def image_bands(width: int, height: int, band_pixels: int = BAND_PIXELS):
    """Cut the image into horizontal bands of about `band_pixels` pixels."""
    rows = max(1, min(height, band_pixels // max(width, 1)))
    return [Band(y, min(y + rows, height), width) for y in range(0, height, rows)]


# ---------------------------------------------------------------------------------------
# Screen mapping

def to_screen(tris: ClipTriangles, width: int, height: int) -> ScreenTriangles:
    """Perspective divide and viewport; triangles rewound to positive area, zero-area dropped."""
    w = tris.clip[..., 3]                                        # (n, 3) eye depth, > 0
    q = 1.0 / w
    ndc = tris.clip[..., :3] * q[..., None]
    screen = ScreenTriangles(viewport(ndc[..., :2], width, height), q, ndc[..., 2],
                             tris.face, tris.bary)
    area = screen.area2
    keep = np.isfinite(area) & (area != 0)
    if not keep.all():
        screen = screen.take(keep)
        area = area[keep]
    flip = area < 0
    if flip.any():  # swap corners 1 and 2: the same triangle, wound the other way
        order = np.where(flip[:, None], np.array([0, 2, 1]), np.array([0, 1, 2]))
        rows = np.arange(len(order))[:, None]
        screen = ScreenTriangles(screen.xy[rows, order], screen.q[rows, order],
                                 screen.z[rows, order], screen.face, screen.bary[rows, order])
    return screen


def project_vertices(clip_v: np.ndarray, width: int, height: int):
    """Per vertex: (v, 2) pixel xy, (v,) q = 1/w and (v,) NDC z (as to_screen per corner).

    Only meaningful for vertices with w > 0 (in front of the near plane).
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = 1.0 / clip_v[:, 3]
        ndc = clip_v[:, :3] * q[:, None]
        return viewport(ndc[:, :2], width, height), q, ndc[:, 2]


def screen_from_vertices(xy_v, q_v, z_v, corners: np.ndarray,
                         face: np.ndarray) -> ScreenTriangles:
    """to_screen for unclipped triangles, from per-vertex projections (the same bits).

    corners : (n, 3) int vertex indices; face : (n,) primitive ids. Zero-area triangles
    are dropped and negative ones rewound by swapping corners 1 and 2, as in to_screen.
    """
    x0, x1, x2 = (np.take(xy_v, corners[:, k], axis=0) for k in range(3))  # (n, 2) each
    e1, e2 = x1 - x0, x2 - x0
    area = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1]
    keep = np.isfinite(area) & (area != 0)
    if not keep.all():
        corners, face, area = corners[keep], face[keep], area[keep]
    flip = area < 0
    if flip.any():  # swap corners 1 and 2: the same triangle, wound the other way
        corners = np.where(flip[:, None], corners[:, [0, 2, 1]], corners)
    return ScreenTriangles(np.take(xy_v, corners, axis=0), np.take(q_v, corners),
                           np.take(z_v, corners), face, unclipped_bary(flip, xy_v.dtype),
                           np.where(flip, SWAP12, IDENTITY).astype(np.int8))


def unclipped_bary(flip: np.ndarray, dtype) -> np.ndarray:
    """(n, 3, 3) corner barycentrics of unclipped triangles: the identity, with rows 1
    and 2 swapped where flip (n,) bool (rewound)."""
    identity = np.eye(3, dtype=dtype)
    if flip.all() or not flip.any():  # (culled scenes: all rewound) one read-only view
        return np.broadcast_to(identity[[0, 2, 1]] if len(flip) and flip[0] else identity,
                               (len(flip), 3, 3))
    return np.where(flip[:, None, None], identity[[0, 2, 1]], identity)


# ---------------------------------------------------------------------------------------
# Exact sample placement

def first_centre_at_or_after(v: np.ndarray) -> np.ndarray:
    """Smallest integer k with k + 0.5 >= v, exactly (not up to rounding of v - 0.5)."""
    k = np.ceil(v - 0.5)
    k = k + (k + 0.5 < v)
    k = k - (k - 0.5 >= v)
    return k


# edge slots in EdgeTable.edge: the long edge (top to bottom corner), the short upper
# edge (top to middle) and the short lower edge (middle to bottom)
LONG, UPPER, LOWER = 0, 1, 2
# columns of EdgeTable.edge
PX, PY, QX, QY, SLOPE = range(5)


@dataclass
class EdgeTable:
    """Per triangle, its three edges sorted by role, with canonical endpoints.

    Corners are ranked by y into top, middle and bottom. The long edge (top-bottom)
    bounds one side of every covered row; the upper short edge (top-middle) bounds the
    other side above the middle corner, the lower one (middle-bottom) below it. Each
    edge runs from its upper endpoint (px, py) to its lower one (qx, qy), whichever way
    the triangle is wound, so two triangles that share it compute the same crossings.

    edge : (n, 3, 5) float, per slot (LONG, UPPER, LOWER): px, py, qx, qy, dx/dy
    long_left : (n,) bool, the long edge is the left bound (the short edges the right)
    y_top, y_mid, y_bottom : (n,) float, the corners' y, ascending
    row_top, row_mid, row_bottom : (n,) int64, the first pixel row whose centre is at or
        below each corner: the triangle covers rows [row_top, row_bottom), the upper
        edge bounds rows [row_top, row_mid), the lower one rows [row_mid, row_bottom)
    """

    edge: np.ndarray
    long_left: np.ndarray
    y_top: np.ndarray
    y_mid: np.ndarray
    y_bottom: np.ndarray
    row_top: np.ndarray
    row_mid: np.ndarray
    row_bottom: np.ndarray


def edge_table(screen: ScreenTriangles, pool=None, workers: int = 1) -> EdgeTable:
    """The long and two short edges of triangles wound with positive area2.

    pool, workers : a thread pool to compute it on, in row chunks (the same values).
    """
    from cg4render.pipeline.chunks import map_chunks

    compiled = kernel("raster", screen.xy)
    if compiled is not None:
        n, dtype = len(screen), screen.xy.dtype
        edges = EdgeTable(np.empty((n, 3, 5), dtype), np.empty(n, bool),
                          *(np.empty(n, dtype) for _ in range(3)),
                          *(np.empty(n, np.int64) for _ in range(3)))
        xy, long_left = np.ascontiguousarray(screen.xy), edges.long_left.view(np.uint8)
        map_chunks(pool, workers, lambda a, b: compiled.edge_table(
            xy[a:b], edges.edge[a:b], long_left[a:b], edges.y_top[a:b], edges.y_mid[a:b],
            edges.y_bottom[a:b], edges.row_top[a:b], edges.row_mid[a:b],
            edges.row_bottom[a:b]), n)
        return edges
    if pool is not None and workers > 1:
        return concat_fields(map_chunks(pool, workers, lambda a, b: edge_table(
            ScreenTriangles(screen.xy[a:b], screen.q[a:b], screen.z[a:b],
                            screen.face[a:b], screen.bary[a:b])), len(screen)))
    xy = screen.xy                                      # (n, 3, 2)
    y0, y1, y2 = xy[:, 0, 1], xy[:, 1, 1], xy[:, 2, 1]
    # rank the corners by y: top = the first lowest y, bottom = the last highest y (so
    # they differ unless all three tie); a tied pair's edge is horizontal, never bounds
    # a span, and its rows go to the other two edges, so any order of the pair works
    top = np.where(y1 < y0, np.where(y2 < y1, 2, 1), np.where(y2 < y0, 2, 0))
    bottom = np.where(y1 > y2, np.where(y0 > y1, 0, 1), np.where(y0 > y2, 0, 2))
    mid = 3 - top - bottom
    corner = xy.reshape(-1, 2)
    base = np.arange(0, 3 * len(xy), 3)
    t, m, b = (np.take(corner, base + k, axis=0) for k in (top, mid, bottom))   # (n, 2)
    # (n, 3, 5) per slot: upper endpoint p (top, top, mid), lower q (bottom, mid, bottom)
    edge = np.empty((len(xy), 3, 5), dtype=xy.dtype)
    for slot, (upper, lower) in enumerate(((t, b), (t, m), (m, b))):
        edge[:, slot, PX:PY + 1] = upper
        edge[:, slot, QX:QY + 1] = lower
    dy = edge[..., QY] - edge[..., PY]
    active = dy > 0
    edge[..., SLOPE] = np.where(active, (edge[..., QX] - edge[..., PX]) /
                                np.where(active, dy, 1), 0)
    # positive area2 with y down: an edge running down (in winding order) has the
    # interior on its left, so it is a right edge; the long edge runs down when the
    # bottom corner follows the top one, and the short edges run the other way round
    long_left = bottom != (top + 1) % 3
    y_top, y_mid, y_bottom = t[:, 1], m[:, 1], b[:, 1]
    row_top, row_mid, row_bottom = (first_centre_at_or_after(y).astype(np.int64)
                                    for y in (y_top, y_mid, y_bottom))
    return EdgeTable(edge, long_left, y_top, y_mid, y_bottom, row_top, row_mid, row_bottom)


def bands_of_rows(edges: EdgeTable, bands) -> dict:
    """Triangle indices per band, {band.y0: (k,) int64 ascending}, by the rows covered.

    A triangle is listed in exactly the bands holding one of its rows
    [row_top, row_bottom); bands are `rows` tall (the last may be shorter).
    """
    height = bands[-1].y1
    rows = bands[0].y1 - bands[0].y0
    compiled = kernel("raster")
    if compiled is not None:
        # a counting sort by band: the same lists, without the (pairs,) temporaries
        cuts = np.empty(max(len(bands), (height - 1) // rows + 1) + 1, np.int64)
        row_top, row_bottom = (np.ascontiguousarray(edges.row_top),
                               np.ascontiguousarray(edges.row_bottom))
        compiled.count_per_band(row_top, row_bottom, height, rows, cuts)
        tri = np.empty(cuts[-1], np.int64)
        compiled.fill_bands(row_top, row_bottom, height, rows, cuts[:-1].copy(), tri)
        return {b.y0: tri[cuts[i]:cuts[i + 1]] for i, b in enumerate(bands)}
    first = np.clip(edges.row_top, 0, height)
    end = np.clip(edges.row_bottom, 0, height)
    index = np.flatnonzero(end > first)
    lo, hi = first[index] // rows, (end[index] - 1) // rows
    n_bins = hi - lo + 1
    tri = np.repeat(index, n_bins)
    band_of = expand_runs(lo, n_bins)
    # a stable sort keeps each band's triangles ascending; 16-bit keys sort by radix
    key = band_of.astype(np.int16) if len(bands) < 2 ** 15 else band_of
    tri = tri[np.argsort(key, kind="stable")]
    cuts = np.concatenate([[0], np.cumsum(np.bincount(band_of, minlength=len(bands)))])
    return {b.y0: tri[cuts[i]:cuts[i + 1]] for i, b in enumerate(bands)}


# ---------------------------------------------------------------------------------------
# Spans and fragments

@dataclass
class Fragments:
    """The samples covered in one band.

    pixel : (m,) int64, row-major index in the band
    tri : (m,) int64, index into the band's ScreenTriangles
    q : (m,) float, 1 / w at the pixel centre (larger is nearer)
    """

    pixel: np.ndarray
    tri: np.ndarray
    q: np.ndarray


def edge_crossing(edge: np.ndarray, yc: np.ndarray, width: int) -> np.ndarray:
    """First pixel centre at or right of where each edge crosses its scanline.

    edge : (p, 5) px, py, qx, qy, dx/dy; yc : (p,) scanline y (a pixel centre).
    The crossing is measured from the nearer endpoint, so it is exact at both.
    """
    above, below = yc - edge[:, PY], edge[:, QY] - yc
    slope = edge[:, SLOPE]
    x = np.where(above <= below, edge[:, PX] + above * slope, edge[:, QX] - below * slope)
    return first_centre_at_or_after(np.clip(x, -2.0, width + 2.0)).astype(np.int64)


def bounded_span(k_long: np.ndarray, k_short: np.ndarray, long_left: np.ndarray,
                 width: int):
    """[x_lo, x_hi) from the two bounding crossings; empty spans have x_hi = x_lo."""
    lo = np.clip(np.where(long_left, k_long, k_short), 0, width)
    hi = np.clip(np.where(long_left, k_short, k_long), 0, width)
    return lo, np.maximum(hi, lo)


def windowed_span(x_lo: np.ndarray, x_hi: np.ndarray, x0: int, x1: int):
    """Spans [x_lo, x_hi) (p,) cut to the columns [x0, x1); empty spans have x_hi = x_lo."""
    lo = np.clip(x_lo, x0, x1)
    return lo, np.maximum(np.clip(x_hi, x0, x1), lo)


def spans(screen: ScreenTriangles, edges: EdgeTable, tri: np.ndarray, row: np.ndarray,
          width: int):
    """Covered column range [x_lo, x_hi) of each (triangle, row) pair.

    tri, row : (p,) int64 pairs, each row inside its triangle's row range.
    Returns two (p,) int64 arrays.
    """
    yc = row.astype(screen.xy.dtype) + 0.5
    short = np.where(yc < edges.y_mid[tri], UPPER, LOWER)
    k_long = edge_crossing(edges.edge[tri, LONG], yc, width)
    k_short = edge_crossing(edges.edge[tri, short], yc, width)
    return bounded_span(k_long, k_short, edges.long_left[tri], width)


def expand_runs(start: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenated ranges [start_i, start_i + counts_i): the repeat/cumsum expansion."""
    total = int(counts.sum())
    offsets = np.cumsum(counts) - counts
    return np.repeat(start - offsets, counts) + np.arange(total, dtype=np.int64)


def rasterize_band(screen: ScreenTriangles, edges: EdgeTable, tris: np.ndarray,
                   band: Band) -> Fragments:
    """All fragments of triangles `tris` (indices into screen) inside `band`.

    Fragments come in the order (triangle as listed in `tris`, row, column).
    Each triangle is cut at its middle corner into an upper and a lower segment, and
    each segment's rows are bounded by the long edge and one short edge.
    """
    dtype = screen.xy.dtype
    first = np.clip(np.take(edges.row_top, tris), band.y0, band.y1)
    end = np.clip(np.take(edges.row_bottom, tris), band.y0, band.y1)
    mid = np.clip(np.take(edges.row_mid, tris), first, end)
    # (2k,) segments: upper rows [first, mid), lower rows [mid, end), interleaved;
    # each is named by its short edge's row in the flat (3n, 5) edge table
    seg = np.empty((len(tris), 3, 2), np.int64)
    seg[:, 0, 0], seg[:, 0, 1] = first, mid
    seg[:, 1, 0], seg[:, 1, 1] = mid - first, end - mid
    seg[:, 2, 0] = 3 * tris + UPPER
    seg[:, 2, 1] = seg[:, 2, 0] + (LOWER - UPPER)
    live = np.flatnonzero(seg[:, 1].reshape(-1) > 0)
    seg_first = np.take(seg[:, 0].reshape(-1), live)
    seg_rows = np.take(seg[:, 1].reshape(-1), live)
    seg_short = np.take(seg[:, 2].reshape(-1), live)
    seg_tri = seg_short // 3
    # (p,) one pair per segment row
    pair_row = expand_runs(seg_first, seg_rows)
    yc = pair_row.astype(dtype) + 0.5
    flat = edges.edge.reshape(-1, 5)
    long_edge = np.repeat(np.take(flat, 3 * seg_tri + LONG, axis=0), seg_rows, axis=0)
    short_edge = np.repeat(np.take(flat, seg_short, axis=0), seg_rows, axis=0)  # (p, 5)
    long_left = np.repeat(np.take(edges.long_left, seg_tri), seg_rows)
    x_lo, x_hi = bounded_span(edge_crossing(long_edge, yc, band.width),
                              edge_crossing(short_edge, yc, band.width), long_left,
                              band.width)
    if band.x1 is not None or band.x0:                  # a window: its columns only
        x_lo, x_hi = windowed_span(x_lo, x_hi, *band.columns)
    counts = x_hi - x_lo
    nonempty = np.flatnonzero(counts > 0)
    pair_tri = np.take(np.repeat(seg_tri, seg_rows), nonempty)
    pair_row, x_lo, counts = (np.take(a, nonempty) for a in (pair_row, x_lo, counts))
    # q = q0 + dq/dx (x - x0) + dq/dy (y - y0): per pair, then one step per column
    s = screen.setup()
    qa, x0 = np.take(s.qa, pair_tri), np.take(s.x0, pair_tri)
    q0 = np.take(screen.q.reshape(-1), 3 * pair_tri)
    q_row = q0 + np.take(s.qb, pair_tri) * (pair_row + 0.5 - np.take(s.y0, pair_tri))
    column = expand_runs(x_lo, counts)
    q = np.repeat(q_row, counts) + np.repeat(qa, counts) * (column + 0.5 -
                                                            np.repeat(x0, counts))
    pixel = column + np.repeat((pair_row - band.y0) * band.width, counts)
    return Fragments(pixel, np.repeat(pair_tri, counts), q)


def fragment_bounds(edges: EdgeTable, tris: np.ndarray, band: Band) -> np.ndarray:
    """(k,) int64 upper bound of each triangle's fragments in `band`: its rows in the
    band times the columns of its x extent (inside the band's width)."""
    first = np.clip(np.take(edges.row_top, tris), band.y0, band.y1)
    end = np.clip(np.take(edges.row_bottom, tris), band.y0, band.y1)
    # the corners' x: top and bottom (the long edge's ends) and middle (the upper
    # edge's lower end), (k,) each
    flat = edges.edge.reshape(-1, 5)
    long_edge = np.take(flat, 3 * tris + LONG, axis=0)                  # (k, 5)
    x_top, x_bottom = long_edge[:, PX], long_edge[:, QX]
    x_mid = np.take(flat, 3 * tris + UPPER, axis=0)[:, QX]
    lo = np.clip(np.floor(np.minimum(np.minimum(x_top, x_mid), x_bottom)), 0, band.width)
    hi = np.clip(np.ceil(np.maximum(np.maximum(x_top, x_mid), x_bottom)) + 1, 0,
                 band.width)
    return (end - first) * (hi - lo).astype(np.int64)


def fragment_chunks(edges: EdgeTable, tris: np.ndarray, band: Band,
                    per_sample: int = FRAGMENTS_PER_SAMPLE) -> list:
    """`tris` cut, in order, into runs of at most per_sample * band samples fragments.

    Each run's bound is under the limit plus one triangle's (a triangle is never cut).
    Returns a list of (j,) int64 arrays whose concatenation is `tris`.
    """
    limit = per_sample * band.shape[0] * band.shape[1]
    bound = fragment_bounds(edges, tris, band)
    if len(tris) == 0 or bound.sum() <= limit:
        return [tris]
    chunk = (np.cumsum(bound) - bound) // max(limit, 1)       # run of each triangle
    cuts = np.flatnonzero(np.diff(chunk)) + 1
    return np.split(tris, cuts)


def barycentric_gradients(screen: ScreenTriangles, tri: np.ndarray):
    """Gradients (d/dx, d/dy) of the screen-space barycentrics lambda_1 and lambda_2.

    lambda_1 = ((x - x0)(y2 - y0) - (y - y0)(x2 - x0)) / D,
    lambda_2 = ((y - y0)(x1 - x0) - (x - x0)(y1 - y0)) / D, D = area2.
    """
    xy = screen.xy[tri]
    e1 = xy[:, 1] - xy[:, 0]
    e2 = xy[:, 2] - xy[:, 0]
    inv_d = 1.0 / (e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1])
    return (e2[:, 1] * inv_d, -e2[:, 0] * inv_d), (-e1[:, 1] * inv_d, e1[:, 0] * inv_d)


def barycentrics_at(screen: ScreenTriangles, tri: np.ndarray, x: np.ndarray, y: np.ndarray,
                    perspective: bool = True):
    """Barycentric coordinates of points (x, y) in triangles `tri`, and 1/w there.

    Perspective-correct (b_i = lambda_i q_i / sum lambda_j q_j) or, with
    perspective=False, the textbook screen-space lambda_i. Clamped to the triangle.
    Returns ((m, 3) barycentrics, (m,) q).

    Computed column by column (sums left to right, as numpy sums three numbers).
    """
    s = screen.setup()
    grad = np.take(s.grad, tri, axis=0)                                    # (m, 4)
    dx = x - np.take(s.x0, tri)
    dy = y - np.take(s.y0, tri)
    lam1 = grad[:, 0] * dx + grad[:, 1] * dy
    lam2 = grad[:, 2] * dx + grad[:, 3] * dy
    lam0 = 1.0 - lam1 - lam2
    lam = [np.clip(v, 0.0, 1.0) for v in (lam0, lam1, lam2)]
    total = lam[0] + lam[1] + lam[2]
    positive = total > 0
    safe = np.where(positive, total, 1.0)
    lam = [np.where(positive, v / safe, 1.0 / 3.0) for v in lam]
    q_corner = np.take(screen.q, tri, axis=0)                              # (m, 3)
    lq = [lam[k] * q_corner[:, k] for k in range(3)]
    q = lq[0] + lq[1] + lq[2]
    out = np.empty((len(tri), 3), dtype=screen.xy.dtype)
    for k in range(3):
        if perspective:
            np.divide(lq[k], q, out=out[:, k])
        else:
            out[:, k] = lam[k]
    return out, q
