"""Warnock's area subdivision: all open areas of one level classified and decided at once.

Trade-off: the textbook recursion makes one call per area; here a level's areas and
their (area, triangle) pairs are arrays, classified together, and only the undecided
areas are split into the next level's arrays. Each band is subdivided on its own, from
the band's rectangle, depth first over batches of at most MAX_BATCH_PAIRS pairs whose
children are made a batch at a time, so memory is bounded by the band and the batch
whatever the depth complexity.
Decisions that fill pixels reuse the scanline core's coverage rule and its q
arithmetic, so wherever Warnock decides, it decides exactly what the z-buffer would.

Classification is against the rectangle of the area's pixel centres (the samples): a
triangle is *disjoint* when a separating axis (x, y or one of its edge normals) keeps
every centre strictly outside; *surrounding* when all four corner centres are strictly
inside it (so every centre is); *contained* when it lies inside the area's pixel
rectangle; otherwise *intersecting*. "Strictly" means by more than the pixel tolerance,
so a centre on an edge never decides an area: it goes down to its pixel, where the
top-left rule decides it.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np

from cg4render.hsr.contract import HsrContext
from cg4render.hsr.layers import (
    Layers,
    layers_of,
    list_positions,
    order_nearest_first,
    tri_kt,
    up_to_first_opaque,
)
from cg4render.hsr.layers import layer_rows as layer_rows  # the layered contract
from cg4render.hsr.planes import depth_planes, depth_tolerance, pixel_tolerance
from cg4render.hsr.visibility import VisibilityBuffer, visibility_from_winners
from cg4render.hsr.zbuffer import nearest_per_pixel
from cg4render.pipeline.raster import (
    Band,
    ScreenTriangles,
    bands_of_rows,
    edge_table,
    first_centre_at_or_after,
    spans,
)

DISJOINT, INTERSECTING, CONTAINED, SURROUNDING = 0, 1, 2, 3
# how an area was decided (--stats names: "warnock <decision>")
# empty: all disjoint; lone surround: one surrounding polygon and no other; lone inside:
# one intersecting or contained polygon; front surround: a surrounding polygon in front
# of all others; pixel: nearest at the centre of a one-pixel area; split: into four;
# ordered (transmitting scenes): every polygon surrounds, in a depth order known over
# the whole area
DECISIONS = ("empty", "lone surround", "lone inside", "front surround", "pixel", "split",
             "ordered")
# (area, triangle) pairs per batch: a level larger than this is processed in pieces,
# and a batch's children are made from areas of at most a quarter of this many pairs
MAX_BATCH_PAIRS = 1 << 17


@dataclass
class TriangleTable:
    """Per triangle: edge functions E_k(x, y) = ex_k (y - py_k) - ey_k (x - px_k) (> 0
    inside, corners counter-clockwise on screen with y down), bounds and depth plane.
    Each field is a list of contiguous (n,) arrays, one per edge (or per coordinate)."""

    px: list            # 3 x (n,) edge start
    py: list
    ex: list            # 3 x (n,) edge vector
    ey: list
    margin: list        # 3 x (n,) tol * |edge|: E beyond it is strictly in or out
    lo: np.ndarray      # (n, 2) bounding box
    hi: np.ndarray
    tol: float          # the pixel tolerance (planes.pixel_tolerance)


def triangle_table(screen: ScreenTriangles) -> TriangleTable:
    xy = screen.xy
    tol = pixel_tolerance(screen)
    e = np.roll(xy, -1, axis=1) - xy                                      # (n, 3, 2)
    col = lambda v: [np.ascontiguousarray(v[:, k]) for k in range(3)]    # noqa: E731
    return TriangleTable(col(xy[..., 0]), col(xy[..., 1]), col(e[..., 0]), col(e[..., 1]),
                         col(tol * np.hypot(e[..., 0], e[..., 1])),
                         xy.min(axis=1), xy.max(axis=1), tol)


@dataclass
class Areas:
    """Rectangles of pixels [x0, x1) x [y0, y1): rect (a, 4) int64 columns x0, y0, x1, y1."""

    rect: np.ndarray

    def __len__(self):
        return len(self.rect)

    def samples(self):
        """Corners of the rectangle of pixel centres: (X0, Y0, X1, Y1), each (a,) float."""
        r = self.rect.astype(np.float64)
        return r[:, 0] + 0.5, r[:, 1] + 0.5, r[:, 2] - 0.5, r[:, 3] - 0.5


def classify(t: TriangleTable, areas: Areas, area: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(m,) int8 class of triangle `tri` against area `area`, exactly (see module notes).

    The x and y axes are tried first, on all pairs; the three edge normals only on the
    pairs whose bounding box meets the area (most of a level's pairs do not).
    """
    X0, Y0, X1, Y1 = areas.samples()
    lo, hi = t.lo[tri], t.hi[tri]
    a = area
    cls = np.full(len(tri), DISJOINT, np.int8)
    tol = t.tol
    near = np.flatnonzero(~((hi[:, 0] < X0[a] - tol) | (lo[:, 0] > X1[a] + tol) |
                            (hi[:, 1] < Y0[a] - tol) | (lo[:, 1] > Y1[a] + tol)))
    a, tr = area[near], tri[near]
    x0, y0 = X0.take(a), Y0.take(a)
    wx, wy = (X1 - X0).take(a), (Y1 - Y0).take(a)     # the rectangle of centres' sides
    disjoint = np.zeros(len(near), bool)
    inside = np.ones(len(near), bool)
    for k in range(3):
        ex, ey = t.ex[k].take(tr), t.ey[k].take(tr)
        e00 = ex * (y0 - t.py[k].take(tr)) - ey * (x0 - t.px[k].take(tr))  # E at (X0, Y0)
        dx, dy = -ey * wx, ex * wy                                          # E is affine
        e_min = e00 + np.minimum(dx, 0) + np.minimum(dy, 0)
        e_max = e00 + np.maximum(dx, 0) + np.maximum(dy, 0)
        margin = t.margin[k].take(tr)
        disjoint |= e_max < -margin          # every centre outside edge k: separated
        inside &= e_min > margin             # every corner centre strictly inside edge k
    rect = areas.rect[a]
    l, h = lo[near], hi[near]
    contained = (l[:, 0] >= rect[:, 0]) & (h[:, 0] <= rect[:, 2]) & \
        (l[:, 1] >= rect[:, 1]) & (h[:, 1] <= rect[:, 3])
    sub = np.full(len(near), INTERSECTING, np.int8)
    sub[contained] = CONTAINED
    sub[inside] = SURROUNDING
    sub[disjoint] = DISJOINT
    cls[near] = sub
    return cls


# ---------------------------------------------------------------------------------------
# Filling decided areas

def triangle_rows(screen: ScreenTriangles, tri: np.ndarray):
    """(m,) first and end rows of each triangle's pixel centres, unclamped: row y is
    covered when ymin <= y + 0.5 < ymax (the scanline core's row rule)."""
    ys = screen.xy[tri, :, 1]
    return (first_centre_at_or_after(ys.min(axis=1)).astype(np.int64),
            first_centre_at_or_after(ys.max(axis=1)).astype(np.int64))


def fill_areas(winner: np.ndarray, width: int, rect: np.ndarray, tri: np.ndarray):
    """Every pixel of each rectangle (a, 4) gets its triangle (a,)."""
    if not len(rect):
        return
    w, h = rect[:, 2] - rect[:, 0], rect[:, 3] - rect[:, 1]
    row_area = np.repeat(np.arange(len(rect)), h)                     # one entry per row
    row = np.repeat(rect[:, 1] - np.cumsum(h) + h, h) + np.arange(int(h.sum()))
    rw = w[row_area]
    pix_row = np.repeat(np.arange(len(row_area)), rw)
    col = np.repeat(rect[row_area, 0] - np.cumsum(rw) + rw, rw) + np.arange(int(rw.sum()))
    winner[row[pix_row] * width + col] = tri[row_area[pix_row]]


def raster_in_areas(screen, edges, width: int, winner: np.ndarray, rect: np.ndarray,
                    tri: np.ndarray):
    """Scan-convert triangle `tri` (a,) inside rectangle `rect` (a, 4), by the core's rule."""
    if not len(rect):
        return
    first, end = triangle_rows(screen, tri)
    first = np.clip(first, rect[:, 1], rect[:, 3])
    end = np.clip(end, rect[:, 1], rect[:, 3])
    h = np.maximum(end - first, 0)
    pair = np.repeat(np.arange(len(rect)), h)
    row = np.repeat(first - np.cumsum(h) + h, h) + np.arange(int(h.sum()))
    lo, hi = spans(screen, edges, tri[pair], row, width)
    lo = np.maximum(lo, rect[pair, 0])
    hi = np.minimum(hi, rect[pair, 2])
    n = np.maximum(hi - lo, 0)
    frag_pair = np.repeat(np.arange(len(pair)), n)
    col = np.repeat(lo - np.cumsum(n) + n, n) + np.arange(int(n.sum()))
    winner[row[frag_pair] * width + col] = tri[pair[frag_pair]]


def covering_at_pixels(screen, edges, planes, width: int, rect: np.ndarray,
                       area: np.ndarray, tri: np.ndarray):
    """The pairs (area, tri) whose triangle covers the centre of its one-pixel area (the
    core's rule), and q there: three (k,) arrays."""
    x, y = rect[area, 0], rect[area, 1]
    first, end = triangle_rows(screen, tri)
    in_rows = (first <= y) & (y < end)          # the row rule first: spans needs it
    area, tri, x, y = area[in_rows], tri[in_rows], x[in_rows], y[in_rows]
    lo, hi = spans(screen, edges, tri, y, width)
    covers = (lo <= x) & (x < hi)
    area, tri, x, y = area[covers], tri[covers], x[covers], y[covers]
    return area, tri, planes.at(tri, x + 0.5, y + 0.5)    # the scanline core's q arithmetic


def nearest_at_pixels(screen, edges, planes, width: int, winner: np.ndarray,
                      rect: np.ndarray, area: np.ndarray, tri: np.ndarray):
    """One-pixel areas: of the triangles covering the centre (the core's rule), the one
    with the largest q there wins (ties: the lowest index), as in the z-buffer."""
    area, tri, q = covering_at_pixels(screen, edges, planes, width, rect, area, tri)
    best = nearest_per_pixel(area, tri, q, len(rect))
    hit = best >= 0
    winner[rect[hit, 1] * width + rect[hit, 0]] = best[hit]


# ---------------------------------------------------------------------------------------
# One level of one batch

@dataclass
class LevelTally:
    """Areas decided each way, per level: {level: (len(DECISIONS),) int64}."""

    per_level: dict = field(default_factory=dict)

    lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, level: int, counts: np.ndarray):
        with self.lock:
            self.per_level[level] = self.per_level.get(level, 0) + counts

    def report(self, stats):
        if stats is None:
            return
        total = sum(self.per_level.values()) if self.per_level else np.zeros(len(DECISIONS))
        for name, count in zip(DECISIONS, total):
            stats.add(f"warnock {name}", int(count))
        stats.add("warnock areas", int(np.sum(total)))
        stats.add("warnock levels", len(self.per_level))
        lines = []
        for level in sorted(self.per_level):
            c = self.per_level[level]
            parts = ", ".join(f"{n} {name}" for name, n in zip(DECISIONS, c.tolist()) if n)
            lines.append(f"L{level}: {int(c.sum())} ({parts})")
        stats.note("warnock per level", "; ".join(lines))


class BandWinner:
    """The winner of every pixel of a band, written with the image's pixel indices
    (row * width + column) by the fill helpers; int32 while triangle indices fit."""

    def __init__(self, band: Band, n_tri: int):
        self.offset = band.y0 * band.width
        small = n_tri < np.iinfo(np.int32).max
        self.array = np.full(band.shape[0] * band.shape[1], -1,
                             np.int32 if small else np.int64)

    def __setitem__(self, pixel, tri):
        self.array[np.asarray(pixel) - self.offset] = tri


class Subdivision:
    """The subdivision of one band: the triangles' tables, and the winner of its pixels."""

    def __init__(self, prepared: Prepared, band: Band):
        self.screen, self.table, self.edges = prepared.screen, prepared.table, prepared.edges
        self.planes, self.eps = prepared.planes, prepared.eps
        self.width, self.band = band.width, band
        self.winner = BandWinner(band, len(prepared.screen))
        self.tally = LevelTally()

    def resolve(self, tris: np.ndarray):
        """Subdivide the band from its rectangle, its triangles `tris` (k,)."""
        b = self.band
        x0, x1 = b.columns
        root = Areas(np.array([[x0, b.y0, x1, b.y1]], np.int64))
        self.run_stack((0, root, np.zeros(len(tris), np.int64), tris))

    def run_stack(self, root: tuple):
        """Depth first over batches, each batch (level, areas, area, tri) decided with
        array ops. The stack holds per level one generator of the children still to
        come: it keeps its parent batch's split areas and makes their children a
        batch at a time, so the stack holds at most a batch per level."""
        stack = [iter([root])]
        while stack:
            batch = next(stack[-1], None)
            if batch is None:
                stack.pop()
                continue
            split = self.decide(*batch)
            if split is not None:
                stack.append(child_batches(self.table, batch[0] + 1, *split))

    def decide(self, level: int, areas: Areas, area: np.ndarray, tri: np.ndarray):
        """Classify, decide what can be decided, return the children of the rest."""
        cls = classify(self.table, areas, area, tri)
        keep = cls != DISJOINT
        area, tri, cls = area[keep], tri[keep], cls[keep]
        a = len(areas)
        count = np.bincount(area, minlength=a)
        surrounding = cls == SURROUNDING
        n_sur = np.bincount(area[surrounding], minlength=a)
        rect = areas.rect
        decision = np.full(a, -1, np.int8)
        decision[count == 0] = 0                                  # all disjoint
        single = count == 1
        only = np.full(a, -1, np.int64)
        only[area[single[area]]] = tri[single[area]]
        only_sur = np.zeros(a, bool)
        only_sur[area[single[area] & surrounding]] = True
        decision[single & only_sur] = 1                           # one surrounding, no other
        decision[single & ~only_sur] = 2                          # one inside or crossing
        front, front_tri = self.surrounding_in_front(areas, area, tri, surrounding,
                                                     (count >= 2) & (n_sur >= 1))
        decision[front] = 3
        pixel = (rect[:, 2] - rect[:, 0] == 1) & (rect[:, 3] - rect[:, 1] == 1)
        decision[(decision < 0) & pixel] = 4
        decision[decision < 0] = 5
        self.tally.add(level, np.bincount(decision, minlength=len(DECISIONS)))
        # fill
        d1 = decision == 1
        fill_areas(self.winner, self.width, rect[d1], only[d1])
        d3 = decision == 3
        fill_areas(self.winner, self.width, rect[d3], front_tri[d3])
        d2 = np.flatnonzero(decision == 2)
        raster_in_areas(self.screen, self.edges, self.width, self.winner, rect[d2], only[d2])
        at_pixel = decision[area] == 4
        if at_pixel.any():
            local = np.cumsum(decision == 4) - 1
            nearest_at_pixels(self.screen, self.edges, self.planes, self.width, self.winner,
                              rect[decision == 4], local[area[at_pixel]], tri[at_pixel])
        split = decision == 5
        if not split.any():
            return None
        return areas, split, area, tri

    def surrounding_in_front(self, areas: Areas, area, tri, surrounding, candidate):
        """Areas (a,) bool where a surrounding triangle is nearer than every other plane at
        the four corner centres (planes are affine, so then over the whole area), and it."""
        a = len(areas)
        front = np.zeros(a, bool)
        front_tri = np.full(a, -1, np.int64)
        pick = candidate[area] & surrounding
        if not pick.any():
            return front, front_tri
        X0, Y0, X1, Y1 = areas.samples()
        s_area, s_tri = area[pick], tri[pick]
        qc = self.planes.at(s_tri, (X0[s_area] + X1[s_area]) / 2, (Y0[s_area] + Y1[s_area]) / 2)
        order = np.lexsort((s_tri, -qc, s_area))         # nearest at the centre first
        s_area, s_tri = s_area[order], s_tri[order]
        first = np.r_[True, s_area[1:] != s_area[:-1]]
        front_tri[s_area[first]] = s_tri[first]
        others = candidate[area] & (tri != front_tri[area])
        o_area, o_tri = area[others], tri[others]
        s_of = front_tri[o_area]
        ok = np.ones(len(o_area), bool)
        for x, y in ((X0, Y0), (X1, Y0), (X0, Y1), (X1, Y1)):
            xs, ys = x[o_area], y[o_area]
            ok &= self.planes.at(s_of, xs, ys) - self.planes.at(o_tri, xs, ys) > self.eps
        failed = np.bincount(o_area[~ok], minlength=a) > 0
        front = candidate & ~failed & (front_tri >= 0)
        return front, front_tri


def split_areas(table: TriangleTable, areas: Areas, split: np.ndarray, area: np.ndarray,
                tri: np.ndarray):
    """Quarter the areas marked `split` at their integer midpoints (empty quarters of
    one-pixel-wide areas dropped); each pair goes to the quarters its triangle's bounding
    box reaches. Returns (Areas, area, tri)."""
    rect = areas.rect[split]
    x0, y0, x1, y1 = rect.T
    mx, my = (x0 + x1) // 2, (y0 + y1) // 2
    kids = np.stack([np.stack(c, axis=1) for c in (
        (x0, y0, mx, my), (mx, y0, x1, my), (x0, my, mx, y1), (mx, my, x1, y1))], axis=1)
    valid = (kids[..., 2] > kids[..., 0]) & (kids[..., 3] > kids[..., 1])    # (s, 4)
    child_id = np.cumsum(valid.ravel()).reshape(valid.shape) - 1
    new_index = np.full(len(areas), -1, np.int64)
    new_index[split] = np.arange(int(split.sum()))
    moving = new_index[area] >= 0
    s, t = new_index[area[moving]], tri[moving]
    # a pair goes only to the quarters its triangle's bounding box reaches (the x / y
    # axis test of `classify`, done here to avoid making pairs that are surely disjoint)
    lo, hi = table.lo[t], table.hi[t]
    tol = table.tol
    left = lo[:, 0] <= mx[s] - 0.5 + tol
    right = hi[:, 0] >= mx[s] + 0.5 - tol
    top = lo[:, 1] <= my[s] - 0.5 + tol
    bottom = hi[:, 1] >= my[s] + 0.5 - tol
    reach = np.stack([left & top, right & top, left & bottom, right & bottom], axis=1)
    reach &= valid[s]                                                     # (m, 4)
    pair, j = np.nonzero(reach)
    return Areas(kids[valid]), child_id[s[pair], j], t[pair]


def child_batches(table: TriangleTable, level: int, areas: Areas, split: np.ndarray,
                  area: np.ndarray, tri: np.ndarray):
    """The next level's batches from the areas marked `split` (a,) bool and their pairs:
    the split areas are taken in runs of at most MAX_BATCH_PAIRS / 4 pairs, quartered
    (`split_areas`), and cut into batches (`batches`), one run at a time."""
    moving = split[area]
    parents = Areas(areas.rect[split])
    index = np.cumsum(split) - 1
    area, tri = index[area[moving]], tri[moving]
    for _, sub, sub_area, sub_tri in batches(level, parents, area, tri,
                                             limit=max(MAX_BATCH_PAIRS // 4, 1)):
        children = split_areas(table, sub, np.ones(len(sub), bool), sub_area, sub_tri)
        yield from batches(level, *children)


def batches(level: int, areas: Areas, area: np.ndarray, tri: np.ndarray,
            limit: int | None = None):
    """Cut a level into batches of about `limit` (default MAX_BATCH_PAIRS) pairs at most,
    whole areas each."""
    limit = MAX_BATCH_PAIRS if limit is None else limit
    if len(area) <= limit:
        yield level, areas, area, tri
        return
    order = np.argsort(area, kind="stable")
    area, tri = area[order], tri[order]
    per_area = np.bincount(area, minlength=len(areas))
    cum = np.cumsum(per_area)
    cut_areas = np.searchsorted(cum, np.arange(limit, cum[-1], limit))
    bounds = np.r_[0, np.unique(cut_areas + 1), len(areas)]
    bounds = np.unique(np.clip(bounds, 0, len(areas)))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        p0, p1 = (cum[lo - 1] if lo else 0), cum[hi - 1]
        yield level, Areas(areas.rect[lo:hi]), area[p0:p1] - lo, tri[p0:p1]


# ---------------------------------------------------------------------------------------
# The plug-in interface

@dataclass
class Prepared:
    """The whole-image state: the triangles' tables and bins; the subdivision itself
    runs per band (`resolve_band`), so memory is bounded by the band."""

    screen: ScreenTriangles
    table: TriangleTable
    edges: object
    planes: object
    eps: float
    bins: dict
    bands: int = 1
    tally: LevelTally = field(default_factory=LevelTally)
    done: list = field(default_factory=list)      # bands subdivided (under tally.lock)
    kt: np.ndarray | None = None      # (n,) kt of each triangle (transmitting scenes)


def prepare(screen: ScreenTriangles, bands, context: HsrContext) -> Prepared:
    """The triangles' tables and bins (no subdivision yet)."""
    edges = edge_table(screen)
    bins = bands_of_rows(edges, bands) if len(screen) else \
        {b.y0: np.zeros(0, np.int64) for b in bands}
    return Prepared(screen, triangle_table(screen), edges, depth_planes(screen),
                    depth_tolerance(screen), bins, len(bands))


def band_triangles(prepared: Prepared, band: Band, rows: Band | None = None) -> np.ndarray:
    """The triangles binned to `band` whose pixel-centre rows reach `rows` (a slice of
    the band; default all of it)."""
    rows = band if rows is None else rows
    tris = prepared.bins[band.y0]
    first, end = triangle_rows(prepared.screen, tris)
    return tris[(end > rows.y0) & (first < rows.y1)]


def resolve_band(prepared: Prepared, band: Band, context: HsrContext) -> VisibilityBuffer:
    """Subdivide the band, from its rectangle down to pixels where needed; the last
    band done reports the levels of all."""
    sub = Subdivision(prepared, band)
    sub.resolve(band_triangles(prepared, band))
    for level, counts in sub.tally.per_level.items():
        prepared.tally.add(level, counts)
    with prepared.tally.lock:
        prepared.done.append(band.y0)
        last = len(prepared.done) == prepared.bands
    if last and context.stats is not None:
        prepared.tally.report(context.stats)
    return visibility_from_winners(prepared.screen, sub.winner.array, band,
                                   context.perspective)


# ---------------------------------------------------------------------------------------
# Transmitting surfaces (the contract in hsr.layers): subdivided per row slice

class PairSink:
    """Stands in for the winner array of the fill helpers: `sink[pixels] = tris` records
    (pixel, tri, key) triples, key being the position of tri in its pixel's list."""

    def __init__(self):
        self.parts = []
        self.key = 0

    def __setitem__(self, pixel, tri):
        pixel = np.asarray(pixel, np.int64)
        self.parts.append((pixel, np.broadcast_to(np.asarray(tri, np.int64), pixel.shape),
                           np.broadcast_to(np.asarray(self.key, np.int64), pixel.shape)))

    def arrays(self):
        if not self.parts:
            empty = np.zeros(0, np.int64)
            return empty, empty, empty
        return tuple(np.concatenate(a) for a in zip(*self.parts))


class LayerSubdivision(Subdivision):
    """Warnock's subdivision of one row slice for transmitting surfaces.

    An area is decided when nothing is in it; when one polygon is; when an opaque
    polygon surrounds it in front of all others; or when every polygon surrounds it and
    their depth order is strict at the four corner centres (planes are affine, so the
    order then holds over the whole area): the order of every surface is known. Any
    other area is split, down to the pixel, where the polygons covering its centre are
    sorted by depth (largest q first, then the lowest index).
    """

    def __init__(self, prepared: Prepared, rows: Band):
        self.screen, self.table, self.edges = prepared.screen, prepared.table, prepared.edges
        self.planes, self.eps, self.kt = prepared.planes, prepared.eps, prepared.kt
        self.width, self.band = rows.width, rows
        self.tally = LevelTally()
        self.pairs = PairSink()

    def decide(self, level: int, areas: Areas, area: np.ndarray, tri: np.ndarray):
        cls = classify(self.table, areas, area, tri)
        keep = cls != DISJOINT
        area, tri, cls = area[keep], tri[keep], cls[keep]
        a, rect = len(areas), areas.rect
        count = np.bincount(area, minlength=a)
        surrounding = cls == SURROUNDING
        n_sur = np.bincount(area[surrounding], minlength=a)
        decision = np.full(a, -1, np.int8)
        decision[count == 0] = 0
        single = count == 1
        only = np.full(a, -1, np.int64)
        only[area[single[area]]] = tri[single[area]]
        only_sur = np.zeros(a, bool)
        only_sur[area[single[area] & surrounding]] = True
        decision[single & only_sur] = 1
        decision[single & ~only_sur] = 2
        front, front_tri = self.surrounding_in_front(areas, area, tri, surrounding,
                                                     (count >= 2) & (n_sur >= 1))
        front &= self.kt[np.maximum(front_tri, 0)] == 0           # an opaque front only
        decision[front] = 3
        ordered = self.ordered_surround(areas, area, tri, (decision < 0) & (n_sur == count))
        decision[ordered[0]] = 6
        pixel = (rect[:, 2] - rect[:, 0] == 1) & (rect[:, 3] - rect[:, 1] == 1)
        decision[(decision < 0) & pixel] = 4
        decision[decision < 0] = 5
        self.tally.add(level, np.bincount(decision, minlength=len(DECISIONS)))
        sink = self.pairs
        sink.key = 0
        for d, winners in ((1, only), (3, front_tri)):
            chosen = decision == d
            fill_areas(sink, self.width, rect[chosen], winners[chosen])
        d2 = np.flatnonzero(decision == 2)
        raster_in_areas(self.screen, self.edges, self.width, sink, rect[d2], only[d2])
        o_area, o_tri, o_key = ordered[1:]
        for key in np.unique(o_key):           # one fill per list position (few)
            sink.key = int(key)
            at = o_key == key
            fill_areas(sink, self.width, rect[o_area[at]], o_tri[at])
        at_pixel = decision[area] == 4
        if at_pixel.any():
            local = np.cumsum(decision == 4) - 1
            one = rect[decision == 4]
            p_area, p_tri, p_q = covering_at_pixels(self.screen, self.edges, self.planes,
                                                    self.width, one, local[area[at_pixel]],
                                                    tri[at_pixel])
            order = order_nearest_first(p_area, p_tri, p_q)
            p_area, p_tri = p_area[order], p_tri[order]
            sink.parts.append((one[p_area, 1] * self.width + one[p_area, 0], p_tri,
                               list_positions(p_area)))
        split = decision == 5
        if not split.any():
            return None
        return areas, split, area, tri

    def ordered_surround(self, areas: Areas, area, tri, candidate):
        """Areas (a,) bool whose polygons (all surrounding) have a strict depth order at
        the four corner centres; and, for them, (area, tri, position) of every polygon
        up to the first opaque one, nearest first."""
        pick = candidate[area]
        s_area, s_tri = area[pick], tri[pick]
        X0, Y0, X1, Y1 = areas.samples()
        qc = self.planes.at(s_tri, (X0[s_area] + X1[s_area]) / 2,
                            (Y0[s_area] + Y1[s_area]) / 2)
        order = order_nearest_first(s_area, s_tri, qc)
        s_area, s_tri = s_area[order], s_tri[order]
        ok = np.ones(len(s_area), bool)
        same = s_area[1:] == s_area[:-1]            # consecutive polygons of one area
        for x, y in ((X0, Y0), (X1, Y0), (X0, Y1), (X1, Y1)):
            xs, ys = x[s_area], y[s_area]
            q = self.planes.at(s_tri, xs, ys)
            ok[1:] &= ~same | (q[:-1] - q[1:] > self.eps)
        ordered = candidate & (np.bincount(s_area[~ok], minlength=len(areas)) == 0)
        keep = ordered[s_area]
        s_area, s_tri = s_area[keep], s_tri[keep]
        position = list_positions(s_area)
        seen = up_to_first_opaque(s_area, self.kt[s_tri] == 0)
        return ordered, s_area[seen], s_tri[seen], position[seen]

    def resolve(self, tris: np.ndarray) -> tuple:
        """Subdivide the slice; (pixel, tri) in each pixel's order, pixel in the slice."""
        super().resolve(tris)
        pixel, tri, key = self.pairs.arrays()
        order = np.lexsort((key, pixel))
        return pixel[order] - self.band.y0 * self.band.width, tri[order]


def prepare_layers(screen: ScreenTriangles, bands, context: HsrContext,
                   kt: np.ndarray) -> Prepared:
    """`prepare`, and every triangle's kt; the subdivision runs per row slice."""
    prepared = prepare(screen, bands, context)
    prepared.kt = tri_kt(screen, kt)
    return prepared


def resolve_layers(prepared: Prepared, band: Band, rows: Band,
                   context: HsrContext) -> Layers:
    """Subdivide the rows, then each pixel's list up to its first opaque surface."""
    sub = LayerSubdivision(prepared, rows)
    pixel, tri = sub.resolve(band_triangles(prepared, band, rows))
    stats = context.stats
    if stats is not None:
        total = sum(sub.tally.per_level.values(), np.zeros(len(DECISIONS), np.int64))
        for name, count in zip(DECISIONS, total.tolist()):
            stats.add(f"warnock {name}", count)
        stats.peak("warnock levels", len(sub.tally.per_level))
    seen = up_to_first_opaque(pixel, prepared.kt[tri] == 0)
    return layers_of(prepared.screen, rows, pixel[seen], tri[seen], context.perspective)
