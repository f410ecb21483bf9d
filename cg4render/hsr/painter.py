"""Painter's algorithm (Newell-Newell-Sancha depth sort): array pair tests, a loop only on cycles.

Trade-off: the classical algorithm walks a list and tests one surface against the next;
here every pair of surfaces that could conflict is tested at once (array ops), the
answers become "paint before" edges of a graph, and the paint order is a topological
order of that graph, found level by level. Only the cyclic core of the graph (the
surfaces the classical algorithm would move twice: cyclic overlap, piercing) is walked
in Python, to pick the splits; everything else is numpy. Painting reuses the scanline
core on the original triangles: per pixel the fragment with the highest paint rank wins,
a fragment of a split triangle taking the rank of the piece that holds it. Only
triangles that cover a pixel centre are ordered (the others paint nothing), and candidate
pairs are generated and tested a bounded chunk at a time. In a deep scene, pairs whose
depth ranges are apart are not listed at all (depth windows per grid cell): they follow
the depth sort, and only those the order found breaks get an edge, so a stack of n
layers costs O(n log n), not n^2 / 2 pairs.

The tests run in the space (x_pix, y_pix, q), q = 1/w (see `planes`): larger q is
nearer, and a triangle's plane is q(x, y).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.hsr.contract import HsrContext
from cg4render.hsr.layers import Layers, from_last_opaque, layers_of, tri_kt
from cg4render.hsr.layers import layer_rows as layer_rows  # the layered contract
from cg4render.hsr.planes import DepthPlanes, depth_planes, depth_tolerance, pixel_tolerance
from cg4render.hsr.visibility import VisibilityBuffer, visibility_from_winners
from cg4render.pipeline.raster import (
    Band,
    ScreenTriangles,
    bands_of_rows,
    edge_table,
    expand_runs,
    fragment_chunks,
    rasterize_band,
    spans,
)

# grid cells used to find candidate pairs: MIN..MAX pixels on a side
MIN_CELL, MAX_CELL = 2.0, 512.0
# candidate pairs generated and tested at a time, (triangle, row) pairs scanned at a
# time for coverage, and (triangle, grid cell) entries at most (cells grow to fit): they
# bound the memory of the pair search
PAIR_CHUNK = 1 << 20
ROW_CHUNK = 1 << 21
CELL_ENTRIES = 1 << 20
# candidate pairs a scene may have for all to be tested; past this many (a deep scene),
# pairs whose depth ranges are apart are not listed but follow the depth sort (checked
# once the order is known), so a stack of n layers needs no n^2 / 2 pairs
PAIR_LIMIT = 1 << 22
# cycles up to this long are searched for any member straddling any other's plane
MAX_CYCLE_SEARCH = 64
# splitting budget: rounds, and surfaces per triangle; past it cycles are cut by the
# depth sort instead (counted as "cycles unsplit")
MAX_SPLIT_ROUNDS = 256
MAX_PIECES_PER_TRIANGLE = 32

# --stats names (<= 22 characters, the width of the stats table)
TEST_NAMES = ("t0 depth", "t1 x", "t1 y", "t2 behind", "t3 front", "t4 projection",
              "reordered", "conflict")


# ---------------------------------------------------------------------------------------
# Surfaces: the triangles, and the pieces that splits make of them

@dataclass
class Surfaces:
    """The surfaces being ordered: triangles of the screen and pieces of them.

    xy : (n, 3, 2) float, q : (n, 3) float, z : (n, 3) float, as in ScreenTriangles
    orig : (n,) int64, the screen triangle each surface is (a piece of); its plane
    alive : (n,) bool, False once a surface has been split into pieces
    """

    xy: np.ndarray
    q: np.ndarray
    z: np.ndarray
    orig: np.ndarray
    alive: np.ndarray

    def __len__(self):
        return len(self.orig)

    def extents(self):
        """(n,) contiguous qlo, qhi, xlo, xhi, ylo, yhi of every surface (cached)."""
        if getattr(self, "_extents", None) is None or len(self._extents[0]) != len(self):
            q, x, y = self.q, self.xy[..., 0], self.xy[..., 1]
            self._extents = tuple(np.ascontiguousarray(f(a, axis=1)) for a in (q, x, y)
                                  for f in (np.min, np.max))
        return self._extents

    def append(self, xy, q, z, orig) -> np.ndarray:
        """Add pieces; returns their indices."""
        start = len(self)
        self.xy = np.concatenate([self.xy, xy])
        self.q = np.concatenate([self.q, q])
        self.z = np.concatenate([self.z, z])
        self.orig = np.concatenate([self.orig, orig])
        self.alive = np.concatenate([self.alive, np.ones(len(orig), bool)])
        return np.arange(start, len(self))


def surfaces_of(screen: ScreenTriangles) -> Surfaces:
    return Surfaces(screen.xy.copy(), screen.q.copy(), screen.z.copy(),
                    np.arange(len(screen), dtype=np.int64), np.ones(len(screen), bool))


# ---------------------------------------------------------------------------------------
# Depth sort and candidate pairs

def depth_sort(s: Surfaces) -> np.ndarray:
    """(n,) position of each surface when sorted farthest first.

    Key: the farthest point (smallest q), then the nearest point, then the index
    descending, so of surfaces at one depth the lower index is painted last (the
    z-buffer's tie rule, as `pair_tests` orders coplanar pairs).
    """
    qlo, qhi = s.extents()[:2]
    order = np.lexsort((-np.arange(len(s)), qhi, qlo))
    position = np.empty(len(s), np.int64)
    position[order] = np.arange(len(s))
    return position


def sorted_unique(values: np.ndarray) -> np.ndarray:
    """np.unique by sorting (numpy's hash-based unique is slower on large int arrays)."""
    values = np.sort(values)
    return values[np.r_[True, values[1:] != values[:-1]]] if len(values) else values


def chunk_starts(counts: np.ndarray, limit: int) -> np.ndarray:
    """Cut a list into runs whose counts sum to at most `limit` (a single item over the
    limit is a run of its own): (r + 1,) the runs' first items, then len(counts)."""
    ends = np.cumsum(counts)
    starts = [0]
    while starts[-1] < len(counts):
        base = ends[starts[-1] - 1] if starts[-1] else 0
        starts.append(max(starts[-1] + 1, int(np.searchsorted(ends, base + limit, "right"))))
    return np.array(starts, np.int64)


def covered_centres(screen: ScreenTriangles, edges, width: int, height: int):
    """The triangles that cover a pixel centre, and the box of the centres each covers.

    A triangle that covers no pixel centre paints nothing: it needs no place in the
    paint order. Coverage is the scanline core's own rule (`raster.spans` on each of a
    triangle's rows, clipped to the image), taken (triangle, row) pairs ROW_CHUNK at a
    time. Returns seen (k,) int64 ascending, and lo, hi (k, 2) int64: the (column, row)
    of the first and last covered centre, so two triangles that cover a common centre
    have overlapping boxes.
    """
    first = np.clip(edges.row_top, 0, height)
    rows = np.clip(edges.row_bottom, 0, height) - first
    cand = np.flatnonzero(rows > 0)
    parts = []
    bounds = chunk_starts(rows[cand], ROW_CHUNK)
    for c0, c1 in zip(bounds[:-1], bounds[1:]):
        tri_c, rows_c = cand[c0:c1], rows[cand[c0:c1]]
        tri = np.repeat(tri_c, rows_c)
        row = expand_runs(first[tri_c], rows_c)
        x_lo, x_hi = spans(screen, edges, tri, row, width)
        hit = np.flatnonzero(x_hi > x_lo)
        if not len(hit):
            continue
        tri, row, x_lo, x_hi = tri[hit], row[hit], x_lo[hit], x_hi[hit]
        # spans come by triangle, rows ascending: reduce each triangle's run
        start = np.flatnonzero(np.r_[True, tri[1:] != tri[:-1]])
        end = np.r_[start[1:], len(tri)] - 1
        parts.append((tri[start], np.stack([np.minimum.reduceat(x_lo, start), row[start]], 1),
                      np.stack([np.maximum.reduceat(x_hi, start) - 1, row[end]], 1)))
    if not parts:
        empty = np.zeros((0, 2), np.int64)
        return np.zeros(0, np.int64), empty, empty
    return tuple(np.concatenate(a) for a in zip(*parts))


def grid_cells(lo: np.ndarray, hi: np.ndarray, width: int, height: int):
    """The grid of the pair search: the cells' side (pixels), and per box its first
    cell (n, 2) and its cells across, nx and ny (n,).

    The side is the median box's extent, so a typical triangle falls in one to four
    cells and a cell holds only its near neighbours; it doubles while the boxes would
    make more than CELL_ENTRIES (triangle, cell) entries (many large triangles among
    small ones), up to one cell for the whole image, where there is one entry per box.
    """
    extent = float(np.median((hi - lo + 1).max(axis=1)))
    cell = int(np.clip(extent, MIN_CELL, min(MAX_CELL, max(width, height))))
    while True:
        c_lo, c_hi = lo // cell, hi // cell                              # (n, 2)
        nx, ny = c_hi[:, 0] - c_lo[:, 0] + 1, c_hi[:, 1] - c_lo[:, 1] + 1
        if int((nx * ny).sum()) <= CELL_ENTRIES or cell >= max(width, height):
            return cell, c_lo, nx, ny
        cell *= 2


@dataclass
class CellEntries:
    """One entry per (triangle, grid cell its box reaches), sorted by cell.

    tri, cx, cy : (e,) int64 the triangle and the cell's column and row; group_end :
    (e,) int64 one past the last entry of the entry's cell; c_lo : (n, 2) int64 the
    first cell of each triangle's box.
    """

    tri: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    group_end: np.ndarray
    c_lo: np.ndarray


def cell_entries(lo: np.ndarray, hi: np.ndarray, width: int, height: int,
                 key: np.ndarray | None = None) -> CellEntries:
    """The (triangle, cell) entries of the boxes lo, hi (n, 2); within a cell by
    triangle index, or by `key` (n,) if given."""
    n = len(lo)
    cell, c_lo, nx, ny = grid_cells(lo, hi, width, height)
    ncx = max(1, -(-width // cell))
    per = nx * ny
    # the k-th cell of a triangle is (k % nx, k // nx) from its first
    tri = np.repeat(np.arange(n), per)
    k = expand_runs(np.zeros(n, np.int64), per)
    cx = c_lo[tri, 0] + k % nx[tri]
    cy = c_lo[tri, 1] + k // nx[tri]
    cell_id = cy * ncx + cx
    del k
    # entries come by triangle, so a stable sort keeps index order within a cell
    order = np.argsort(cell_id, kind="stable") if key is None else \
        np.lexsort((key[tri], cell_id))
    tri, cell_id, cx, cy = tri[order], cell_id[order], cx[order], cy[order]
    del order
    starts = np.flatnonzero(np.r_[True, cell_id[1:] != cell_id[:-1]])
    sizes = np.diff(np.r_[starts, len(cell_id)])
    return CellEntries(tri, cx, cy, np.repeat(starts + sizes, sizes), c_lo)


def entry_pairs(e: CellEntries, first: np.ndarray, count: np.ndarray, chunk: int):
    """Entry i paired with entries first[i] .. first[i] + count[i] - 1 of its cell,
    about `chunk` pairs at a time, each pair of triangles once: a pair shares a
    rectangle of cells and is kept only in its first (top-left) one, so no sort of the
    pairs is needed. Yields (a, b) pairs of (p,) int64 triangle arrays, a from entry i."""
    bounds = chunk_starts(count, chunk)
    for e0, e1 in zip(bounds[:-1], bounds[1:]):
        c = count[e0:e1]
        one = np.repeat(np.arange(e0, e1), c)
        other = expand_runs(first[e0:e1], c)
        a, b = e.tri[one], e.tri[other]
        once = (e.cx[one] == np.maximum(e.c_lo[a, 0], e.c_lo[b, 0])) & \
            (e.cy[one] == np.maximum(e.c_lo[a, 1], e.c_lo[b, 1]))
        if once.any():
            yield a[once], b[once]


def candidate_pairs(lo: np.ndarray, hi: np.ndarray, width: int, height: int,
                    chunk: int | None = None):
    """Pairs (a, b), a < b, of triangles whose boxes of covered centres share a cell.

    Two triangles that cover a common pixel centre share the cell holding it; the
    others paint no pixel in common and need no order. lo, hi : (n, 2) int64, the
    boxes' first and last (column, row). Each pair is listed once, in the first cell the
    two boxes share; pairs are generated about `chunk` (default PAIR_CHUNK) at a time
    (each cell's entries pair with the later entries of the cell), so memory stays
    bounded however many triangles share a cell. Yields pairs of (p,) int64 arrays.
    """
    if len(lo) < 2:
        return
    e = cell_entries(lo, hi, width, height)
    i = np.arange(len(e.tri))
    yield from entry_pairs(e, i + 1, e.group_end - i - 1,
                           PAIR_CHUNK if chunk is None else chunk)


def candidate_count(lo: np.ndarray, hi: np.ndarray, width: int, height: int) -> int:
    """How many pairs `candidate_pairs` generates before keeping each once (an upper
    bound on the pairs it yields)."""
    if len(lo) < 2:
        return 0
    e = cell_entries(lo, hi, width, height)
    return int((e.group_end - np.arange(len(e.tri)) - 1).sum())


def first_where(holds, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Per item, the first index k in [lo, hi) where holds(k, item) (a condition that,
    once true, stays true up to hi), else hi: a bisection of all items at once.

    holds : function of (k (m,) indices, items (m,) their items) -> (m,) bool.
    """
    lo, hi = lo.copy(), hi.copy()
    items = np.arange(len(lo))
    open_ = np.flatnonzero(lo < hi)
    while len(open_):
        mid = (lo[open_] + hi[open_]) // 2
        yes = holds(mid, items[open_])
        hi[open_[yes]] = mid[yes]
        lo[open_[~yes]] = mid[~yes] + 1
        open_ = open_[lo[open_] < hi[open_]]
    return lo


@dataclass
class TriangleDepths:
    """The triangles' depth ranges (k,) and depth sort, as the pair search began."""

    qlo: np.ndarray
    qhi: np.ndarray
    position: np.ndarray
    eps: float


@dataclass
class DepthWindows:
    """The pair search by depth, for deep scenes: cell entries sorted by the depth sort,
    and per entry i (triangle p) the ranges of the later entries of its cell (q, by
    the sort at or nearer than p):

    - [i + 1, overlap): q's depth range overlaps p's (not test 0): tested, as usual;
    - [overlap, end): separated (test 0 passes, the farther painted first), except in
      [coplanar, flat_end), where both are flat at one depth within the tolerance and
      not of equal extents: there the lower index is painted last, so those pairs are
      tested too. Equal extents (copies) follow the sort, whose ties put the higher
      index first.

    overlap, coplanar, flat_end : (e,) int64 entry indices, bounds of those ranges.
    """

    entries: CellEntries
    overlap: np.ndarray
    coplanar: np.ndarray
    flat_end: np.ndarray


def depth_windows(lo, hi, width: int, height: int, triangles: TriangleDepths) -> DepthWindows:
    """The DepthWindows of the boxes lo, hi (n, 2) of covered centres."""
    e = cell_entries(lo, hi, width, height, key=triangles.position)
    qlo, qhi, eps = triangles.qlo[e.tri], triangles.qhi[e.tri], triangles.eps
    i = np.arange(len(e.tri))
    # qlo ascends within a cell (the sort's first key): each bound is a bisection
    overlap = first_where(lambda k, j: qlo[k] >= qhi[j] - eps, i + 1, e.group_end)
    same_end = first_where(lambda k, j: (qlo[k] > qlo[j]) | (qhi[k] > qhi[j]), i + 1,
                           e.group_end)
    coplanar = np.maximum(overlap, same_end)
    flat_end = first_where(lambda k, j: qlo[k] > qlo[j] + eps, coplanar, e.group_end)
    return DepthWindows(e, overlap, coplanar, flat_end)


def layered_pairs(w: DepthWindows, triangles: TriangleDepths, chunk: int | None = None):
    """The pairs a deep scene tests (see DepthWindows): those whose depth ranges overlap,
    and flat coplanar ones where the lower index is the farther by the sort. Yields
    (a, b) pairs of (p,) int64 arrays, a chunk at a time."""
    chunk = PAIR_CHUNK if chunk is None else chunk
    i = np.arange(len(w.entries.tri))
    yield from entry_pairs(w.entries, i + 1, w.overlap - i - 1, chunk)
    for a, b in entry_pairs(w.entries, w.coplanar, w.flat_end - w.coplanar, chunk):
        tie = (triangles.qhi[b] <= triangles.qlo[a] + triangles.eps) & (a < b)
        if tie.any():
            yield a[tie], b[tie]


def separated_violations(w: DepthWindows, triangles: TriangleDepths, first_rank: np.ndarray,
                         last_rank: np.ndarray, chunk: int | None = None):
    """Separated pairs left out of the graph that an order breaks: (u, v) (k,) int64
    triangles, u to be painted first (the farther), yet some surface of u is painted
    after some surface of v. first_rank, last_rank : (n,) the first and last paint rank
    of each triangle's surfaces. A suffix minimum of first_rank over each cell finds the
    entries with a broken pair at once; only their pairs are listed."""
    chunk = PAIR_CHUNK if chunk is None else chunk
    e = w.entries
    first = first_rank[e.tri]
    # suffix minimum within each cell, vectorised: reversed, cell g (counted from the
    # end) is shifted down by g * R (R = more than any rank), so a running minimum over
    # the whole array never reaches back into the cell before
    rev_group = np.cumsum(np.r_[True, e.group_end[::-1][1:] != e.group_end[::-1][:-1]])
    big = int(first_rank.max(initial=0)) + 1
    shifted = first[::-1] - rev_group * big
    suffix = np.minimum.accumulate(shifted)[::-1] + rev_group[::-1] * big
    suffix = np.r_[suffix, big]                            # suffix[k]: min over [k, end)
    start = np.maximum(w.overlap, np.arange(len(e.tri)) + 1)   # the separated ones
    broken = np.flatnonzero((start < e.group_end) & (suffix[start] < last_rank[e.tri]))
    found = [(np.zeros(0, np.int64),) * 2]
    if len(broken):
        count = np.zeros(len(e.tri), np.int64)
        count[broken] = e.group_end[broken] - start[broken]
        for u, v in entry_pairs(e, start, count, chunk):
            bad = last_rank[u] > first_rank[v]
            # the tested flat coplanar ties are edges of the graph, not separated pairs
            tie = (triangles.qhi[v] <= triangles.qlo[u] + triangles.eps) & (u < v)
            bad &= ~tie
            if bad.any():
                found.append((u[bad], v[bad]))
    return tuple(np.concatenate(f) for f in zip(*found))


# ---------------------------------------------------------------------------------------
# The pair tests

def projections_disjoint(xy_a: np.ndarray, xy_b: np.ndarray, tol: float) -> np.ndarray:
    """(m,) True where two triangles' projections do not overlap (separating axis test).

    xy_a, xy_b : (m, 3, 2). For two convex polygons the interiors are disjoint exactly
    when the normal of one of their six edges separates them; touching (a shared edge
    or vertex, or an overlap thinner than `tol` pixels) counts as disjoint. Each axis
    is tried only on the pairs no earlier axis separated.
    """
    separated = np.zeros(len(xy_a), bool)
    todo = np.arange(len(xy_a))
    for first in (True, False):
        for k in range(3):
            a, b = xy_a[todo], xy_b[todo]
            edge_of = a if first else b
            # axis: the normal (ey, -ex) of edge k; the six corners projected on it
            nx = edge_of[:, (k + 1) % 3, 1] - edge_of[:, k, 1]
            ny = edge_of[:, k, 0] - edge_of[:, (k + 1) % 3, 0]
            pa = [a[:, i, 0] * nx + a[:, i, 1] * ny for i in range(3)]
            pb = [b[:, i, 0] * nx + b[:, i, 1] * ny for i in range(3)]
            slack = tol * np.hypot(nx, ny)
            a_max = np.maximum(np.maximum(pa[0], pa[1]), pa[2])
            a_min = np.minimum(np.minimum(pa[0], pa[1]), pa[2])
            b_max = np.maximum(np.maximum(pb[0], pb[1]), pb[2])
            b_min = np.minimum(np.minimum(pb[0], pb[1]), pb[2])
            apart = (a_max <= b_min + slack) | (b_max <= a_min + slack)
            separated[todo[apart]] = True
            todo = todo[~apart]
            if not len(todo):
                return separated
    return separated


def side_of_plane(s: Surfaces, planes: DepthPlanes, tri: np.ndarray, plane_of: np.ndarray):
    """(m, 3) q of surface `tri`'s corners minus the plane of `plane_of` there (> 0: in front)."""
    x, y = s.xy[tri, :, 0], s.xy[tri, :, 1]
    return s.q[tri] - planes.at(plane_of[:, None], x, y)


@dataclass
class PairVerdict:
    """The tests on pairs (p, q), p the farther by the depth sort.

    settled : (m,) int8, index into TEST_NAMES of the first test that passed (6: the
    reverse tests passed, a reorder; 7: all failed both ways, a conflict)
    p_first, q_first : (m,) bool, "paint p before q" / "q before p" edges
    """

    settled: np.ndarray
    p_first: np.ndarray
    q_first: np.ndarray


def pair_tests(s: Surfaces, planes: DepthPlanes, p: np.ndarray, q: np.ndarray,
               eps: float, tol: float) -> PairVerdict:
    """Tests 0-4 on each pair, in order, cheapest first; each runs only on pairs still open.

    Edges are made only where the projections overlap (test 4 fails): only there does
    the order matter, and only there is every test's answer the truth about which
    surface is nearer, so the graph has no cycles but real ones.
    """
    m = len(p)
    settled = np.full(m, -1, np.int8)
    qlo, qhi, xlo, xhi, ylo, yhi = s.extents()
    # 0: depth extents do not overlap (all of p at or beyond the farthest point of q)
    t0 = qhi.take(p) <= qlo.take(q) + eps
    settled[t0] = 0
    # 1: bounding rectangles do not overlap, x then y
    t1x = (xhi.take(p) <= xlo.take(q) + tol) | (xhi.take(q) <= xlo.take(p) + tol)
    settled[~t0 & t1x] = 1
    t1y = (yhi.take(p) <= ylo.take(q) + tol) | (yhi.take(q) <= ylo.take(p) + tol)
    settled[~t0 & ~t1x & t1y] = 2
    boxes = ~(t1x | t1y)
    # the rest runs on pairs whose boxes overlap; the plane tests only where test 0 failed
    idx = np.flatnonzero(boxes)
    pi, qi = p[idx], q[idx]
    overlap = ~projections_disjoint(s.xy[pi], s.xy[qi], tol)
    p_behind = np.zeros(len(idx), bool)
    q_front, q_behind, p_front = p_behind.copy(), p_behind.copy(), p_behind.copy()
    deep = np.flatnonzero(~t0[idx])
    pd, qd = pi[deep], qi[deep]
    p_vs_q = side_of_plane(s, planes, pd, s.orig[qd])                     # (k, 3)
    q_vs_p = side_of_plane(s, planes, qd, s.orig[pd])
    p_behind[deep] = (p_vs_q <= eps).all(axis=1)   # 2: p wholly behind the plane of q
    q_front[deep] = (q_vs_p >= -eps).all(axis=1)   # 3: q wholly in front of the plane of p
    q_behind[deep] = (q_vs_p <= eps).all(axis=1)   # reverse 2: q behind the plane of p
    p_front[deep] = (p_vs_q >= -eps).all(axis=1)   # reverse 3: p in front of the plane of q
    sub = settled[idx]
    sub[(sub < 0) & p_behind] = 3
    sub[(sub < 0) & q_front] = 4
    sub[(sub < 0) & ~overlap] = 5
    forward = t0[idx] | p_behind | q_front
    # (where test 0 passed, only a reverse test 0 can also hold: a flat, coplanar pair)
    reverse = (qhi[qi] <= qlo[pi] + eps) | q_behind | p_front
    sub[(sub < 0) & reverse] = 6
    sub[sub < 0] = 7
    settled[idx] = sub
    # edges where the order matters
    p_first = np.zeros(m, bool)
    q_first = np.zeros(m, bool)
    pf = overlap & forward & ~reverse
    qf = overlap & reverse & ~forward
    # coplanar (both hold): the lower triangle index is painted last, as the z-buffer's
    # tie rule keeps the lower index
    tie = overlap & forward & reverse & (s.orig[pi] != s.orig[qi])
    pf |= tie & (s.orig[pi] > s.orig[qi])
    qf |= tie & (s.orig[pi] < s.orig[qi])
    conflict = overlap & ~forward & ~reverse     # a 2-cycle: both edges
    p_first[idx] = pf | conflict
    q_first[idx] = qf | conflict
    return PairVerdict(settled, p_first, q_first)


# ---------------------------------------------------------------------------------------
# The order: topological sort, cycles, splits

def topological_order(n: int, alive: np.ndarray, src: np.ndarray, dst: np.ndarray,
                      position: np.ndarray):
    """Kahn's algorithm, one level (all surfaces with nothing left to wait for) at a time.

    Returns (order (k,) int64 of the surfaces placed, levels). Surfaces in or behind a
    cycle are left out.
    """
    indegree = np.bincount(dst, minlength=n)
    by_src = np.argsort(src, kind="stable")
    out_dst = dst[by_src]
    out_start = np.searchsorted(src[by_src], np.arange(n + 1))
    frontier = np.flatnonzero(alive & (indegree == 0))
    placed, levels = [], 0
    while len(frontier):
        frontier = frontier[np.argsort(position[frontier], kind="stable")]
        placed.append(frontier)
        levels += 1
        counts = out_start[frontier + 1] - out_start[frontier]
        edge = np.repeat(out_start[frontier] - np.cumsum(counts) + counts, counts) + \
            np.arange(int(counts.sum()))
        targets = out_dst[edge]
        np.subtract.at(indegree, targets, 1)
        frontier = sorted_unique(targets[indegree[targets] == 0])
    order = np.concatenate(placed) if placed else np.zeros(0, np.int64)
    return order, levels


def cyclic_core(n: int, left: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """(n,) bool: the surfaces that lie on a cycle or on a path between cycles.

    `left` are those Kahn could not place (each has an edge in from `left`); peel off,
    level by level, those with no edge out into what remains.
    """
    core = left.copy()
    while True:
        inside = core[src] & core[dst]
        has_out = np.zeros(n, bool)
        has_out[src[inside]] = True
        drop = core & ~has_out
        if not drop.any():
            return core
        core &= ~drop


def find_cycles(core: np.ndarray, src: np.ndarray, dst: np.ndarray) -> list:
    """Node-disjoint cycles of the core, one per cycle of its "first edge out" map.

    Every core surface has an edge out into the core, so following the first one from
    any surface must come back round; a Python walk, but over the core only.
    """
    inside = core[src] & core[dst]
    s_in, d_in = src[inside], dst[inside]
    order = np.lexsort((d_in, s_in))
    s_in, d_in = s_in[order], d_in[order]
    first = np.flatnonzero(np.r_[True, s_in[1:] != s_in[:-1]])
    nxt = dict(zip(s_in[first].tolist(), d_in[first].tolist()))
    state: dict = {}
    cycles = []
    for start in np.flatnonzero(core).tolist():
        if start in state:
            continue
        path, node = [], start
        while node not in state:
            state[node] = start
            path.append(node)
            node = nxt[node]
        if state[node] == start:          # came back into this walk: a new cycle
            cycles.append(path[path.index(node):])
    return cycles


def choose_split(s: Surfaces, planes: DepthPlanes, cycle: list, eps: float):
    """(surface, plane owner) to cut a cycle: a surface that straddles the plane of its
    neighbour on the cycle (either way round), else, for cycles of up to
    MAX_CYCLE_SEARCH surfaces, of any other member; the smallest such surface. None if
    no member straddles another's plane."""
    start = cycle.index(min(cycle))               # a canonical rotation: deterministic
    ring = np.array(cycle[start:] + cycle[:start], np.int64)
    nxt = np.roll(ring, -1)
    candidates = [(np.concatenate([ring, nxt]), np.concatenate([nxt, ring]))]
    if len(ring) <= MAX_CYCLE_SEARCH:
        i, j = np.nonzero(~np.eye(len(ring), dtype=bool))
        candidates.append((ring[i], ring[j]))
    for a, b in candidates:
        d = side_of_plane(s, planes, a, s.orig[b])
        straddle = (d.max(axis=1) > eps) & (d.min(axis=1) < -eps) & (s.orig[a] != s.orig[b])
        if straddle.any():
            area = np.where(straddle, surface_area(s)[a], np.inf)
            k = int(np.argmin(area))              # the first of the smallest
            return int(a[k]), int(b[k])
    return None


def surface_area(s: Surfaces) -> np.ndarray:
    """(n,) twice the projected area of each surface (positive: corners are wound so)."""
    e1 = s.xy[:, 1] - s.xy[:, 0]
    e2 = s.xy[:, 2] - s.xy[:, 0]
    return e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1]


def split_by_planes(s: Surfaces, planes: DepthPlanes, tri: np.ndarray, plane_of: np.ndarray,
                    eps: float):
    """Cut surfaces `tri` by the planes of surfaces `plane_of` (all at once).

    The cut points lie on edges where the signed distance d = q - plane(x, y) changes
    sign, at t = d_i / (d_i - d_k); x, y, q and z are all affine in screen space, so
    each is interpolated linearly in t. A corner alone on its side gives a triangle and
    a quadrilateral (3 pieces); a corner on the plane gives two triangles. Winding is
    kept (pieces follow the parent's corner order). Returns (pieces' xy, q, z, parent).
    """
    d = side_of_plane(s, planes, tri, s.orig[plane_of])                  # (m, 3)
    d = np.where(np.abs(d) <= eps, 0.0, d)
    sign = np.sign(d).astype(np.int64)
    attrs = np.concatenate([s.xy[tri], s.q[tri][..., None], s.z[tri][..., None]], axis=2)
    zeros = (sign == 0).sum(axis=1)
    total = sign.sum(axis=1)
    lone = np.where(total > 0, np.argmin(sign, axis=1), np.argmax(sign, axis=1))
    case_a = (zeros == 0) & (np.abs(total) == 1)         # one corner alone on its side
    case_b = (zeros == 1) & (total == 0)                 # one corner on the plane
    pivot = np.where(case_b, np.argmin(np.abs(sign), axis=1), lone)
    rot = (pivot[:, None] + np.arange(3)) % 3                            # (m, 3)
    rows = np.arange(len(tri))[:, None]
    v = attrs[rows, rot]                                                 # (m, 3, 4)
    dv = d[rows, rot]

    def cut(i, k):
        t = dv[:, i] / np.where(dv[:, i] != dv[:, k], dv[:, i] - dv[:, k], 1.0)
        return v[:, i] + t[:, None] * (v[:, k] - v[:, i])

    pieces, parent = [], []
    ia = np.flatnonzero(case_a)
    if len(ia):
        a, b, c = v[ia, 0], v[ia, 1], v[ia, 2]
        pab, pac = cut(0, 1)[ia], cut(0, 2)[ia]
        for corners in ((a, pab, pac), (pab, b, c), (pab, c, pac)):
            pieces.append(np.stack(corners, axis=1))
            parent.append(tri[ia])
    ib = np.flatnonzero(case_b)
    if len(ib):
        zc, b, c = v[ib, 0], v[ib, 1], v[ib, 2]
        pbc = cut(1, 2)[ib]
        for corners in ((zc, b, pbc), (zc, pbc, c)):
            pieces.append(np.stack(corners, axis=1))
            parent.append(tri[ib])
    if not pieces:
        empty = np.zeros((0, 3, 4), s.xy.dtype)
        return empty[..., :2], empty[..., 2], empty[..., 3], np.zeros(0, np.int64), \
            np.zeros(0, np.int64)
    pieces = np.concatenate(pieces)
    parent = np.concatenate(parent)
    e1 = pieces[:, 1, :2] - pieces[:, 0, :2]
    e2 = pieces[:, 2, :2] - pieces[:, 0, :2]
    keep = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1] > 0                 # drop slivers
    pieces, parent = pieces[keep], parent[keep]
    did_split = np.flatnonzero(case_a | case_b)
    return pieces[..., :2], pieces[..., 2], pieces[..., 3], parent, tri[did_split]


def replace_in_pairs(pa: np.ndarray, pb: np.ndarray, alive: np.ndarray, piece_of: dict):
    """The pairs that split surfaces were in, with each split surface replaced by its pieces.

    pa, pb : (m,) the pairs that involve a surface no longer alive. Returns new pairs.
    """
    def expand(x):
        return [piece_of.get(int(v), [int(v)]) for v in x]

    ea, eb = expand(pa), expand(pb)
    na = np.array([len(e) for e in ea], np.int64)
    nb = np.array([len(e) for e in eb], np.int64)
    if not len(na) or not (na * nb).sum():
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    flat_a = np.concatenate([np.asarray(e, np.int64) for e in ea])
    flat_b = np.concatenate([np.asarray(e, np.int64) for e in eb])
    start_a, start_b = np.cumsum(na) - na, np.cumsum(nb) - nb
    pair = np.repeat(np.arange(len(na)), na * nb)
    k = np.arange(int((na * nb).sum())) - np.repeat(np.cumsum(na * nb) - na * nb, na * nb)
    new_a = flat_a[start_a[pair] + k // nb[pair]]
    new_b = flat_b[start_b[pair] + k % nb[pair]]
    keep = alive[new_a] & alive[new_b]
    return new_a[keep], new_b[keep]


# ---------------------------------------------------------------------------------------
# The whole-image step

@dataclass
class Prepared:
    """The paint order, per original triangle.

    screen : the original triangles: they are scan-converted (so coverage is exactly the
    z-buffer's) and shading reads them. tri_rank : (n,) paint rank of each triangle, or
    SPLIT for a triangle painted as pieces. piece_start : (n + 1,) the pieces of
    triangle t are piece_xy[piece_start[t]:piece_start[t + 1]] (k, 3, 2), with ranks
    piece_rank. orig_of_rank : (r + 1,) the triangle painted at each rank, then -1.
    """

    screen: ScreenTriangles
    edges: object
    bins: dict
    tri_rank: np.ndarray
    piece_start: np.ndarray
    piece_xy: np.ndarray
    piece_rank: np.ndarray
    orig_of_rank: np.ndarray
    kt: np.ndarray | None = None      # (n,) kt of each triangle (transmitting scenes)


SPLIT = -2
UNSEEN = -1        # covers no pixel centre (so rank -1: never painted over anything)
# pixels: a point this close to a piece's bounding box counts as in it
PIECE_TOL = 1e-6


class PainterStats:
    """Counters of one depth sort (reported through render.Stats)."""

    def __init__(self):
        self.tests = np.zeros(len(TEST_NAMES), np.int64)
        self.pairs = 0
        self.splits = 0
        self.cycles = 0
        self.unresolved = 0
        self.core = 0
        self.rounds = 0
        self.levels = 0
        self.unseen = 0
        self.layered = False

    def count(self, verdict: PairVerdict):
        self.pairs += len(verdict.settled)
        self.tests += np.bincount(verdict.settled, minlength=len(TEST_NAMES))

    def report(self, stats, n_tri: int, n_pieces: int):
        if stats is None:
            return
        stats.add("painter unseen", self.unseen)
        stats.add("painter pairs", self.pairs)
        for name, count in zip(TEST_NAMES, self.tests):
            stats.add(f"painter {name}", count)
        stats.add("painter cycles", self.cycles)
        stats.add("painter splits", self.splits)
        stats.add("painter pieces", n_pieces)
        stats.add("painter in cycles", self.core)
        stats.add("painter unsplit cycles", self.unresolved)
        stats.note("painter order", f"{n_tri} triangles ({self.unseen} cover no pixel "
                                    f"centre) -> {n_pieces} surfaces painted, "
                                    f"{self.levels} topological levels, {self.rounds} "
                                    f"split rounds"
                                    + (", pairs by depth windows" if self.layered else ""))


def depth_sort_order(screen: ScreenTriangles, width: int, height: int, tally: PainterStats,
                     edges=None):
    """The triangles that cover a pixel centre (`seen`, (k,) int64 indices into screen),
    their surfaces (triangles and pieces; `orig` indexes `seen`) and the surfaces' paint
    order, farthest first. Triangles covering no centre paint nothing and are not
    ordered. edges : the EdgeTable of `screen` (computed if None).

    Round by round: order what can be ordered; in the cyclic core, cut the smaller
    surface of each conflicting pair (each straddles the other's plane: piercing, or
    tests that cannot tell) by the other's plane, at most one cut per surface per round;
    with no conflict left, walk the cycles and cut one surface of each. Past the budget
    (MAX_SPLIT_ROUNDS rounds, or MAX_PIECES_PER_TRIANGLE live surfaces per triangle),
    the core's edges that run against the depth sort are dropped: the graph is then
    acyclic.
    """
    eps, tol = depth_tolerance(screen), pixel_tolerance(screen)       # the whole scene's
    seen, lo, hi = covered_centres(screen, edge_table(screen) if edges is None else edges,
                                   width, height)
    tally.unseen = len(screen) - len(seen)
    screen = screen.take(seen)
    s = surfaces_of(screen)
    planes = depth_planes(screen)
    position = depth_sort(s)                  # recomputed whenever surfaces are added
    triangles = TriangleDepths(*(e.copy() for e in s.extents()[:2]), position, eps)
    windows = None
    if len(seen) < 2 or candidate_count(lo, hi, width, height) <= PAIR_LIMIT:
        pairs = candidate_pairs(lo, hi, width, height)
    else:       # deep: the pairs of separated depth ranges follow the depth sort
        windows = depth_windows(lo, hi, width, height, triangles)
        pairs = layered_pairs(windows, triangles)
        tally.layered = True
    # candidate pairs, a chunk at a time: only the pairs that got an edge are kept
    tested = [_test_pairs(s, planes, pa, pb, eps, tol, position, tally)
              for pa, pb in pairs]
    none = np.zeros(0, np.int64)
    pair_p, pair_q, p_first, q_first = [np.concatenate(f) for f in zip(*tested)] if tested \
        else (none, none, none.astype(bool), none.astype(bool))
    explicit = none                   # separated triangle pairs tested since, as keys
    budget = MAX_PIECES_PER_TRIANGLE * len(screen) + 4096
    while True:
        src = np.concatenate([pair_p[p_first], pair_q[q_first]])
        dst = np.concatenate([pair_q[p_first], pair_p[q_first]])
        order, levels = topological_order(len(s), s.alive, src, dst, position)
        tally.levels = levels
        if len(order) == int(s.alive.sum()):
            if windows is None or not len(src):
                # every pair was tested, or no edge at all: then the order is the depth
                # sort itself, which every separated pair follows
                return seen, s, order
            tri = s.orig[order]
            first_rank = np.full(len(seen), len(order), np.int64)
            last_rank = np.full(len(seen), -1, np.int64)
            np.minimum.at(first_rank, tri, np.arange(len(order)))
            np.maximum.at(last_rank, tri, np.arange(len(order)))
            u, v = separated_violations(windows, triangles, first_rank, last_rank)
            key = np.minimum(u, v) * len(seen) + np.maximum(u, v)
            new = ~np.isin(key, explicit)
            if not new.any():
                return seen, s, order
            # the separated pairs the order breaks get their edges, farther first, with
            # no test: their pieces are as far apart in depth, and an edge is right
            # even where the projections only touch (a pixel centre on a shared edge
            # can fall to both by rounding: the depth order then decides it)
            explicit = sorted_unique(np.concatenate([explicit, key[new]]))
            sa, sb = surface_pairs(s, len(seen), u[new], v[new])
            pair_p = np.concatenate([pair_p, sa])
            pair_q = np.concatenate([pair_q, sb])
            p_first = np.concatenate([p_first, np.ones(len(sa), bool)])
            q_first = np.concatenate([q_first, np.zeros(len(sa), bool)])
            continue
        left = s.alive.copy()
        left[order] = False
        core = cyclic_core(len(s), left, src, dst)
        tally.core += int(core.sum())
        tally.rounds += 1
        if tally.rounds > MAX_SPLIT_ROUNDS or int(s.alive.sum()) > budget:
            # give up: inside the core keep only edges that follow the depth sort
            back_p = p_first & core[pair_p] & core[pair_q] & \
                (position[pair_p] > position[pair_q])
            back_q = q_first & core[pair_p] & core[pair_q] & \
                (position[pair_q] > position[pair_p])
            tally.unresolved += int(back_p.sum() + back_q.sum())
            p_first, q_first = p_first & ~back_p, q_first & ~back_q
            continue
        conflict = p_first & q_first & core[pair_p] & core[pair_q]
        if conflict.any():
            # cut the smaller of the two (a large surface that conflicts with many, such
            # as a floor a mesh stands in, is then cut only where it must be)
            k = np.flatnonzero(conflict)
            area = surface_area(s)
            p_small = area[pair_p[k]] <= area[pair_q[k]]
            cut = np.where(p_small, pair_p[k], pair_q[k])
            by = np.where(p_small, pair_q[k], pair_p[k])
            first = np.unique(cut, return_index=True)[1]             # one cut per surface
            tri, plane_of = cut[first], by[first]
        else:
            cycles = find_cycles(core, src, dst)
            tally.cycles += len(cycles)
            choices = [choose_split(s, planes, c, eps) for c in cycles]
            for c, ch in zip(cycles, choices):
                if ch is None:     # no surface of the cycle straddles: cut the ring
                    tally.unresolved += 1
                    p_first, q_first = _drop_edge(pair_p, pair_q, p_first, q_first, c[0],
                                                  c[1 % len(c)])
            chosen = [ch for ch in choices if ch is not None]
            if not chosen:
                continue
            tri = np.array([c[0] for c in chosen], np.int64)
            plane_of = np.array([c[1] for c in chosen], np.int64)
        xy, q, z, parent, did = split_by_planes(s, planes, tri, plane_of, eps)
        for cu, cv in zip(tri[~np.isin(tri, did)].tolist(),
                          plane_of[~np.isin(tri, did)].tolist()):
            # the straddle was within the tolerance: no cut, so give up the pair's edges
            tally.unresolved += 1
            p_first, q_first = _drop_edge(pair_p, pair_q, p_first, q_first, cu, cv)
            p_first, q_first = _drop_edge(pair_p, pair_q, p_first, q_first, cv, cu)
        if not len(did):
            continue
        tally.splits += len(did)
        new = s.append(xy, q, z, s.orig[parent])
        s.alive[did] = False
        piece_of: dict = {}
        for piece, par in zip(new.tolist(), parent.tolist()):
            piece_of.setdefault(par, []).append(piece)
        touched = ~s.alive[pair_p] | ~s.alive[pair_q]
        na, nb = replace_in_pairs(pair_p[touched], pair_q[touched], s.alive, piece_of)
        keep = ~touched
        pair_p, pair_q, p_first, q_first = (pair_p[keep], pair_q[keep], p_first[keep],
                                            q_first[keep])
        position = depth_sort(s)
        new_p, new_q, new_pf, new_qf = _test_pairs(s, planes, na, nb, eps, tol, position,
                                                   tally)
        pair_p = np.concatenate([pair_p, new_p])
        pair_q = np.concatenate([pair_q, new_q])
        p_first = np.concatenate([p_first, new_pf])
        q_first = np.concatenate([q_first, new_qf])


def _drop_edge(pair_p, pair_q, p_first, q_first, u: int, v: int):
    """Remove the edge u -> v (a cycle that no split can break is cut there)."""
    return (p_first & ~((pair_p == u) & (pair_q == v)),
            q_first & ~((pair_q == u) & (pair_p == v)))


def _test_pairs(s: Surfaces, planes: DepthPlanes, a: np.ndarray, b: np.ndarray, eps: float,
                tol: float, position: np.ndarray, tally: PainterStats):
    """Orient pairs (p farther by the depth sort), test them, count; (p, q, p_first,
    q_first) of the pairs that got an edge."""
    swap = position[a] > position[b]
    p, q = np.where(swap, b, a), np.where(swap, a, b)
    verdict = pair_tests(s, planes, p, q, eps, tol)
    tally.count(verdict)
    # only pairs with an edge matter again: a piece can overlap only what its parent does
    keep = verdict.p_first | verdict.q_first
    return p[keep], q[keep], verdict.p_first[keep], verdict.q_first[keep]


def surface_pairs(s: Surfaces, n_tri: int, u: np.ndarray, v: np.ndarray):
    """Every pair (surface of triangle u, surface of triangle v) of live surfaces:
    two (k,) int64 arrays."""
    alive = np.flatnonzero(s.alive)
    by_tri = alive[np.argsort(s.orig[alive], kind="stable")]
    start = np.searchsorted(s.orig[by_tri], np.arange(n_tri + 1))
    nu, nv = start[u + 1] - start[u], start[v + 1] - start[v]
    count = nu * nv
    pair = np.repeat(np.arange(len(u)), count)
    k = expand_runs(np.zeros(len(u), np.int64), count)
    return (by_tri[start[u][pair] + k // nv[pair]],
            by_tri[start[v][pair] + k % nv[pair]])


def prepare(screen: ScreenTriangles, bands, context: HsrContext) -> Prepared:
    """Depth sort, pair tests, reordering and splitting: the paint order of the image."""
    width, height = bands[0].width, bands[-1].y1
    tally = PainterStats()
    edges = edge_table(screen)
    seen, s, order = depth_sort_order(screen, width, height, tally, edges)
    tally.report(context.stats, len(screen), len(order))
    orig = seen[s.orig[order]]                            # (r,) triangle at each rank
    pieces = np.bincount(orig, minlength=len(screen))
    # a triangle covering no centre has no rank; it is not even scan-converted
    tri_rank = np.full(len(screen), UNSEEN, np.int64)
    tri_rank[pieces > 1] = SPLIT
    whole = pieces[orig] == 1
    tri_rank[orig[whole]] = np.flatnonzero(whole)
    by_tri = np.flatnonzero(~whole)
    by_tri = by_tri[np.argsort(orig[by_tri], kind="stable")]          # ranks of pieces
    piece_start = np.r_[0, np.cumsum(np.where(pieces > 1, pieces, 0))]
    bins = {y0: tris[tri_rank[tris] != UNSEEN]
            for y0, tris in bands_of_rows(edges, bands).items()}
    return Prepared(screen, edges, bins, tri_rank, piece_start, s.xy[order[by_tri]], by_tri,
                    np.r_[orig, -1])


def piece_ranks(prepared: Prepared, tri: np.ndarray, x: np.ndarray, y: np.ndarray):
    """(m,) paint rank of the piece of triangle `tri` that holds the point (x, y).

    The point is a covered pixel centre, so it lies in the triangle, hence in (or, by
    rounding, on the edge of) one of its pieces: of the pieces whose bounding box holds
    it, the one it is deepest inside (largest smallest distance to an edge) is taken.
    On a cut line the two pieces meet at the depth of the cutting plane, so either
    answer is right within the depth tolerance.
    """
    start = prepared.piece_start[tri]
    count = prepared.piece_start[tri + 1] - start
    frag = np.repeat(np.arange(len(tri)), count)
    piece = np.repeat(start - np.cumsum(count) + count, count) + np.arange(int(count.sum()))
    xy = prepared.piece_xy[piece]                                          # (p, 3, 2)
    px, py = x[frag], y[frag]
    depth_in = np.full(len(piece), np.inf)
    for k in range(3):
        a, b = xy[:, k], xy[:, (k + 1) % 3]
        ex, ey = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
        # signed distance inside edge k (positive area2 with y down: inside is E > 0)
        e = (ex * (py - a[:, 1]) - ey * (px - a[:, 0])) / np.maximum(np.hypot(ex, ey), 1e-300)
        depth_in = np.minimum(depth_in, e)
    # how far the point is outside the piece's bounding box: for a sliver seen edge on
    # (all edges nearly collinear, every distance ~0), the box still tells along the line
    lo, hi = xy.min(axis=1), xy.max(axis=1)
    outside = np.maximum.reduce([lo[:, 0] - px, px - hi[:, 0], lo[:, 1] - py, py - hi[:, 1]])
    outside = np.maximum(outside - PIECE_TOL, 0.0)
    best = np.lexsort((-depth_in, outside, frag))   # per fragment: in its box, deepest in
    first = best[np.r_[True, frag[best][1:] != frag[best][:-1]]]
    return prepared.piece_rank[piece[first]]


def fragment_ranks(prepared: Prepared, frags, band: Band) -> np.ndarray:
    """(m,) paint rank of each fragment of `band`: its triangle's, or for a split
    triangle the rank of the piece holding the pixel centre.

    The original triangles are scan-converted (their coverage is the z-buffer's, with no
    seams along cuts), so a fragment of a split triangle takes the rank of the piece that
    holds its pixel centre.
    """
    rank = prepared.tri_rank[frags.tri]
    split = np.flatnonzero(rank == SPLIT)
    if len(split):
        pixel = frags.pixel[split]
        dtype = prepared.screen.xy.dtype
        x = (pixel % band.width).astype(dtype) + 0.5
        y = (pixel // band.width + band.y0).astype(dtype) + 0.5
        rank[split] = piece_ranks(prepared, frags.tri[split], x, y)
    return rank


def painted_fragments(prepared: Prepared, band: Band, rows: Band, stats):
    """The fragments of `rows` (triangles binned to `band`) and their paint ranks."""
    frags = rasterize_band(prepared.screen, prepared.edges, prepared.bins[band.y0], rows)
    if stats is not None:
        stats.add("fragments", len(frags.tri))
    return frags, fragment_ranks(prepared, frags, rows)


def resolve_band(prepared: Prepared, band: Band, context: HsrContext) -> VisibilityBuffer:
    """Paint back to front: per pixel, the fragment with the highest paint rank is seen.

    Each run's ranks are merged into the band's highest so far, so the answer is the one
    all fragments at once would give. The winner's original triangle goes to the VisibilityBuffer, so depth and
    barycentrics come from exactly the arithmetic the z-buffer uses.
    """
    last = np.full(band.shape[0] * band.shape[1], -1, np.int64)
    # the band's triangles in runs of bounded fragment count (raster.fragment_chunks)
    for tris in fragment_chunks(prepared.edges, prepared.bins[band.y0], band):
        frags = rasterize_band(prepared.screen, prepared.edges, tris, band)
        if context.stats is not None:
            context.stats.add("fragments", len(frags.tri))
        rank = fragment_ranks(prepared, frags, band)
        np.maximum.at(last, frags.pixel, rank)            # the last painted wins
    winner = prepared.orig_of_rank[last]        # rank -1 (nothing painted) -> the -1 sentinel
    return visibility_from_winners(prepared.screen, winner, band, context.perspective)


# ---------------------------------------------------------------------------------------
# Transmitting surfaces (the contract in hsr.layers): painted back to front, blended

def prepare_layers(screen: ScreenTriangles, bands, context: HsrContext,
                   kt: np.ndarray) -> Prepared:
    """`prepare` (the paint order, with its splits), and every triangle's kt."""
    prepared = prepare(screen, bands, context)
    prepared.kt = tri_kt(screen, kt)
    return prepared


def resolve_layers(prepared: Prepared, band: Band, rows: Band,
                   context: HsrContext) -> Layers:
    """Per pixel, the fragments in paint order (back to front) from the last opaque one
    painted on: what blending each surface over the painted image leaves visible."""
    frags, rank = painted_fragments(prepared, band, rows, context.stats)
    order = np.lexsort((rank, frags.pixel))
    pixel, tri = frags.pixel[order], frags.tri[order]
    seen = from_last_opaque(pixel, np.take(prepared.kt, tri) == 0)
    return layers_of(prepared.screen, rows, pixel[seen], tri[seen], context.perspective,
                     front_first=False)
