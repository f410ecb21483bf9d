"""Homogeneous clipping (Sutherland-Hodgman, one plane at a time, all triangles at once).

Triangles are clipped before the perspective divide against the near and far planes
(so nothing behind the eye wraps around) and a wide guard band (so a triangle a million
times larger than the view keeps its pixel coordinates small). Only triangles that
cross a plane are touched; each output triangle carries the barycentric coordinates of
its corners in the face it came from, so shading still reads the original vertices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.kernels import kernel

# guard band: pixel coordinates stay within this many pixels outside the image
GUARD_BAND_PIXELS = 8192.0


@dataclass
class ClipTriangles:
    """Triangles in clip space.

    clip : (n, 3, 4) float, homogeneous corners (x, y, z, w)
    face : (n,) int64, the face each triangle comes from (global primitive id)
    bary : (n, 3, 3) float, row k = barycentric coordinates of corner k in that face
    """

    clip: np.ndarray
    face: np.ndarray
    bary: np.ndarray

    def __len__(self):
        return len(self.face)

    def take(self, index) -> ClipTriangles:
        return ClipTriangles(self.clip[index], self.face[index], self.bary[index])

    @staticmethod
    def concat(parts) -> ClipTriangles:
        parts = list(parts)
        return ClipTriangles(np.concatenate([p.clip for p in parts]),
                             np.concatenate([p.face for p in parts]),
                             np.concatenate([p.bary for p in parts]))


def clip_planes(near: float, far: float, width: int, height: int):
    """The planes as (4,) coefficient vectors p, inside where p . (x, y, z, w) >= 0."""
    gx = 1.0 + 2.0 * GUARD_BAND_PIXELS / width    # NDC extent of the guard band
    gy = 1.0 + 2.0 * GUARD_BAND_PIXELS / height
    return [
        ("near", np.array([0.0, 0.0, 0.0, 1.0]), -near),   # w >= near
        ("far", np.array([0.0, 0.0, 0.0, -1.0]), far),     # w <= far
        ("guard -x", np.array([1.0, 0.0, 0.0, gx]), 0.0),  # x >= -gx w
        ("guard +x", np.array([-1.0, 0.0, 0.0, gx]), 0.0),
        ("guard -y", np.array([0.0, 1.0, 0.0, gy]), 0.0),
        ("guard +y", np.array([0.0, -1.0, 0.0, gy]), 0.0),
    ]


def clip_triangles(tris: ClipTriangles, near: float, far: float, width: int,
                   height: int, stats=None) -> ClipTriangles:
    """Clip all triangles against the near, far and guard-band planes."""
    for name, plane, offset in clip_planes(near, far, width, height):
        # (n, 3) signed distances; a corner with d >= 0 is inside
        d = plane_distance(tris.clip, plane, offset)
        inside = d >= 0
        n_in = inside.sum(axis=1)
        crossing = (n_in > 0) & (n_in < 3)
        if not crossing.any():
            if (n_in == 0).any():
                tris = tris.take(n_in == 3)
            continue
        kept = tris.take(n_in == 3)
        snap = {"near": near, "far": far}.get(name)   # w on those planes, exactly
        one = _clip_one_inside(tris.take(n_in == 1), d[n_in == 1], inside[n_in == 1], snap)
        two = _clip_two_inside(tris.take(n_in == 2), d[n_in == 2], inside[n_in == 2], snap)
        if stats is not None:
            stats.add("clipped triangles", int(crossing.sum()))
        tris = ClipTriangles.concat([kept, one, two])
    return tris


def plane_distance(clip: np.ndarray, plane: np.ndarray, offset: float) -> np.ndarray:
    """Signed distance p . v + offset of (..., 4) points, written out term by term.

    Elementwise (not a BLAS product), so a vertex shared by two triangles gets the same
    distance bits in both, and both clip their shared edge at the same point.
    """
    dt = clip.dtype.type
    return (clip[..., 0] * dt(plane[0]) + clip[..., 1] * dt(plane[1])
            + clip[..., 2] * dt(plane[2]) + clip[..., 3] * dt(plane[3]) + dt(offset))


def inside_planes(clip: np.ndarray, planes) -> np.ndarray:
    """(n,) bool: the clip-space points (n, 4) with plane_distance >= 0 for every plane
    of `planes` (clip_planes' list); by the compiled kernel `mesh` when built."""
    compiled = kernel("mesh", clip)
    if compiled is None:
        inside = np.ones(len(clip), dtype=bool)
        for _, plane, offset in planes:
            inside &= plane_distance(clip, plane, offset) >= 0
        return inside
    inside = np.empty(len(clip), bool)
    compiled.inside_planes(np.ascontiguousarray(clip),
                           np.array([plane for _, plane, _ in planes], clip.dtype),
                           np.array([offset for _, _, offset in planes], clip.dtype),
                           inside.view(np.uint8))
    return inside


def _rotate_to(tris: ClipTriangles, d: np.ndarray, first: np.ndarray):
    """Rotate each triangle's corners (keeping the winding) so corner `first` is 0."""
    order = (first[:, None] + np.arange(3)[None, :]) % 3                   # (m, 3)
    rows = np.arange(len(first))[:, None]
    return tris.clip[rows, order], tris.bary[rows, order], d[rows, order]


def _edge_point(clip_a, bary_a, d_a, clip_b, bary_b, d_b, snap_w=None):
    """Where edge a-b meets the plane; a is the inside corner, b the outside one.

    t = d_a / (d_a - d_b) from the inside corner: both triangles that share the edge
    compute the same point from the same corners, so the clipped edge stays shared.
    Computed in float64 whatever the core's precision: w_a + t (w_b - w_a) cancels
    (w_a ~ 1e6 to a point at w = near ~ 1e-2 loses every float32 digit, and can land
    at w <= 0, behind the eye). `snap_w` puts the point exactly on a near/far plane.
    """
    dtype = clip_a.dtype
    d_a, d_b = d_a.astype(np.float64), d_b.astype(np.float64)
    clip_a, clip_b = clip_a.astype(np.float64), clip_b.astype(np.float64)
    bary_a, bary_b = bary_a.astype(np.float64), bary_b.astype(np.float64)
    t = (d_a / (d_a - d_b))[:, None]
    clip = clip_a + t * (clip_b - clip_a)
    if snap_w is not None:
        clip[:, 3] = snap_w
    return clip.astype(dtype), (bary_a + t * (bary_b - bary_a)).astype(dtype)


def _clip_one_inside(tris: ClipTriangles, d, inside, snap_w=None) -> ClipTriangles:
    """Corner A inside, B and C outside -> one triangle (A, AB, AC)."""
    if len(tris) == 0:
        return tris
    c, b, dd = _rotate_to(tris, d, np.argmax(inside, axis=1))
    ab = _edge_point(c[:, 0], b[:, 0], dd[:, 0], c[:, 1], b[:, 1], dd[:, 1], snap_w)
    ac = _edge_point(c[:, 0], b[:, 0], dd[:, 0], c[:, 2], b[:, 2], dd[:, 2], snap_w)
    clip = np.stack([c[:, 0], ab[0], ac[0]], axis=1)
    bary = np.stack([b[:, 0], ab[1], ac[1]], axis=1)
    return ClipTriangles(clip, tris.face, bary)


def _clip_two_inside(tris: ClipTriangles, d, inside, snap_w=None) -> ClipTriangles:
    """Corners A, B inside, C outside -> quad (A, B, BC, CA) -> triangles (A, B, BC), (A, BC, CA)."""
    if len(tris) == 0:
        return tris
    outside = np.argmin(inside, axis=1)
    c, b, dd = _rotate_to(tris, d, (outside + 1) % 3)   # corners A, B inside; C = corner 2
    bc = _edge_point(c[:, 1], b[:, 1], dd[:, 1], c[:, 2], b[:, 2], dd[:, 2], snap_w)
    ca = _edge_point(c[:, 0], b[:, 0], dd[:, 0], c[:, 2], b[:, 2], dd[:, 2], snap_w)
    clip = np.concatenate([np.stack([c[:, 0], c[:, 1], bc[0]], axis=1),
                           np.stack([c[:, 0], bc[0], ca[0]], axis=1)])
    bary = np.concatenate([np.stack([b[:, 0], b[:, 1], bc[1]], axis=1),
                           np.stack([b[:, 0], bc[1], ca[1]], axis=1)])
    return ClipTriangles(clip, np.concatenate([tris.face, tris.face]), bary)
