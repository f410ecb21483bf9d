"""Polygons to triangles: a fan where the polygon is convex, ear clipping where it is not.

A polygon is projected onto the plane of its Newell normal (dropping the normal's largest
axis), so a planar polygon is triangulated exactly and a non-planar one as its shadow on
that plane (its triangles keep the 3D corners, so they are not flat, and a polygon whose
shadow folds over itself comes out as well as ear clipping of a non-simple polygon can).
Polygons of one size are triangulated together: arrays of (polygons, corners), one ear of
each polygon cut per pass, never a loop per polygon or per triangle.
"""

from __future__ import annotations

import numpy as np

# ear clipping is O(k^3) work per polygon of k corners in this vectorised form; a concave
# polygon larger than this is refused (a convex one of any size is a fan)
MAX_CONCAVE_CORNERS = 256


class PolygonError(ValueError):
    """A polygon that cannot be triangulated; `polygon` is its index."""

    def __init__(self, message: str, polygon: int):
        super().__init__(message)
        self.polygon = polygon


def triangulate_polygons(vertices: np.ndarray, corners: np.ndarray,
                         size: np.ndarray) -> np.ndarray:
    """(t, 3) int64 triangles as indices into `corners`, polygon by polygon in order.

    vertices : (v, 3) float; corners : (c,) int vertex index of every polygon corner, the
    polygons one after the other; size : (p,) corners per polygon (>= 3), summing to c.
    A polygon of k corners gives k - 2 triangles, counter-clockwise as the polygon is.

    Coordinates beyond what the products of the plane fit and the turn tests hold (over
    1e154), or not finite, give some triangulation silently: the mesh checks that follow
    refuse such a mesh with their own line, so no RuntimeWarning may come first.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return polygon_triangles(vertices, corners, size)


def polygon_triangles(vertices: np.ndarray, corners: np.ndarray,
                      size: np.ndarray) -> np.ndarray:
    """triangulate_polygons without the floating-point guard."""
    size = np.asarray(size, np.int64)
    if np.all(size == 3):
        return np.arange(len(corners), dtype=np.int64).reshape(-1, 3)
    first = np.concatenate([[0], np.cumsum(size)[:-1]])                 # (p,) first corner
    tri_start = np.concatenate([[0], np.cumsum(size - 2)[:-1]])         # (p,) first triangle
    out = np.empty((int((size - 2).sum()), 3), np.int64)
    for k in np.unique(size):                      # one pass per polygon size in the file
        which = np.flatnonzero(size == k)
        ring = first[which, None] + np.arange(k)                        # (P, k) corner ids
        local = fan(len(which), k) if k == 3 else \
            triangulate_rings(vertices[corners[ring]], which)           # (P, k-2, 3)
        rows = tri_start[which, None] + np.arange(k - 2)                # (P, k-2)
        out[rows.reshape(-1)] = np.take_along_axis(
            ring[:, None, :], local.reshape(len(which), 1, -1), axis=2).reshape(-1, 3)
    return out


def fan(n_polygons: int, k: int) -> np.ndarray:
    """(P, k-2, 3) local corners of the fan (0, i, i+1)."""
    i = np.arange(1, k - 1)
    tri = np.stack([np.zeros_like(i), i, i + 1], axis=1)                # (k-2, 3)
    return np.broadcast_to(tri, (n_polygons, k - 2, 3))


def triangulate_rings(points: np.ndarray, which: np.ndarray) -> np.ndarray:
    """(P, k-2, 3) local corner triples of P polygons of k corners each.

    points : (P, k, 3) the corners in order; which : (P,) the polygons' indices (errors).
    """
    n_poly, k = points.shape[:2]
    uv = projected(points)                                              # (P, k, 2) CCW
    result = np.array(fan(n_poly, k))
    concave = ~is_convex(uv)
    if concave.any():
        if k > MAX_CONCAVE_CORNERS:
            raise PolygonError(f"a concave face of {k} corners (more than "
                               f"{MAX_CONCAVE_CORNERS} are not triangulated: split it)",
                               int(which[np.argmax(concave)]))
        result[concave] = ear_clip(uv[concave])
    return result


def projected(points: np.ndarray) -> np.ndarray:
    """(P, k, 2) corners in the plane of each polygon's Newell normal, counter-clockwise.

    Newell: N_x = sum (y_i - y_j)(z_i + z_j) over edges (i, j), and so on cyclically.
    """
    nxt = np.roll(points, -1, axis=1)
    a, b = points, nxt
    normal = np.stack([np.sum((a[..., 1] - b[..., 1]) * (a[..., 2] + b[..., 2]), axis=1),
                       np.sum((a[..., 2] - b[..., 2]) * (a[..., 0] + b[..., 0]), axis=1),
                       np.sum((a[..., 0] - b[..., 0]) * (a[..., 1] + b[..., 1]), axis=1)],
                      axis=1)                                           # (P, 3)
    axis = np.argmax(np.abs(normal), axis=1)                            # dropped axis
    u_axis, v_axis = (axis + 1) % 3, (axis + 2) % 3                     # right-handed pair
    rows = np.arange(len(points))[:, None]
    u = points[rows, :, u_axis[:, None]].reshape(points.shape[:2])
    v = points[rows, :, v_axis[:, None]].reshape(points.shape[:2])
    sign = np.where(normal[np.arange(len(points)), axis] < 0, -1.0, 1.0)[:, None]
    return np.stack([u * sign, v], axis=2)


def is_convex(uv: np.ndarray) -> np.ndarray:
    """(P,) True where no corner turns clockwise (a fan is then exact)."""
    e1 = np.roll(uv, -1, axis=1) - uv
    e2 = np.roll(uv, -2, axis=1) - np.roll(uv, -1, axis=1)
    turn = e1[..., 0] * e2[..., 1] - e1[..., 1] * e2[..., 0]           # (P, k)
    return np.all(turn >= 0, axis=1)


def ear_clip(uv: np.ndarray) -> np.ndarray:
    """(P, k-2, 3) ear-clipping triangulation of P simple counter-clockwise polygons.

    An ear is a corner i whose neighbours p, n make a counter-clockwise triangle holding
    no other remaining corner (Meisters 1975: every simple polygon has two). Each pass
    cuts the first ear of every polygon. A polygon with no ear left (not simple, or
    corners repeated) cuts its first remaining corner, so the result always has k - 2
    triangles.
    """
    n_poly, k = uv.shape[:2]
    rows = np.arange(n_poly)
    alive = np.ones((n_poly, k), bool)
    out = np.empty((n_poly, k - 2, 3), np.int64)
    index = np.arange(k)
    for step in range(k - 3):
        prev_i, next_i = neighbours(alive)                              # (P, k)
        a, b, c = uv[rows[:, None], prev_i], uv, uv[rows[:, None], next_i]
        convex = cross2(b - a, c - b) > 0                               # (P, k)
        # any other remaining corner q inside or on triangle (a, b, c) blocks the ear
        q = uv[:, None, :, :]                                           # (P, 1, k, 2)
        inside = (cross2(b[:, :, None] - a[:, :, None], q - a[:, :, None]) >= 0) & \
                 (cross2(c[:, :, None] - b[:, :, None], q - b[:, :, None]) >= 0) & \
                 (cross2(a[:, :, None] - c[:, :, None], q - c[:, :, None]) >= 0)
        other = alive[:, None, :] & (index[None, None, :] != index[None, :, None]) & \
            (index[None, None, :] != prev_i[:, :, None]) & \
            (index[None, None, :] != next_i[:, :, None])                 # (P, k, k)
        ear = alive & convex & ~np.any(inside & other, axis=2)
        pick = np.where(ear.any(axis=1), np.argmax(ear, axis=1), np.argmax(alive, axis=1))
        out[:, step] = np.stack([prev_i[rows, pick], pick, next_i[rows, pick]], axis=1)
        alive[rows, pick] = False
    out[:, k - 3] = np.argsort(~alive, axis=1, kind="stable")[:, :3]   # the last three, in order
    return out


def neighbours(alive: np.ndarray):
    """(prev, next) (P, k) indices of the nearest remaining corner before and after each
    corner, cyclically."""
    n_poly, k = alive.shape
    j = np.arange(2 * k)
    twice = np.concatenate([alive, alive], axis=1)                      # (P, 2k)
    later = np.where(twice, j, 4 * k)
    after = np.minimum.accumulate(later[:, ::-1], axis=1)[:, ::-1]      # next alive at >= j
    earlier = np.where(twice, j, -1)
    before = np.maximum.accumulate(earlier, axis=1)                     # last alive at <= j
    i = np.arange(k)
    return (before[:, i + k - 1] % k), (after[:, i + 1] % k)


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the 2D cross product a x b over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
