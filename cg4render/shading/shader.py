"""Shading over a VisibilityBuffer: flat (constant), Gouraud and Phong.

Flat lights each polygon once, at its centroid with its face normal. Gouraud lights each
vertex with its averaged normal, clamps to [0, 1], and interpolates the colour. Phong
interpolates the normal, renormalises it and lights every pixel. All three read the same
VisibilityBuffer, so any HSR algorithm combines with any shading.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from cg4render.geometry.mesh import ideal_surface
from cg4render.geometry.vector import unit
from cg4render.geometry.world import Geometry
from cg4render.hsr.visibility import VisibilityBuffer, face_barycentrics
from cg4render.kernels import kernel, same_float_dtype
from cg4render.pipeline.samples import PixelSamples, face_groups, sample_positions
from cg4render.shading.light import (
    SPOT_KIND,
    Material,
    Surface,
    illuminate,
    illuminate_rows,
    light_table,
    unit_rows,
)

SHADINGS = ("flat", "gouraud", "phong")
# anti-aliasing: shade every sample, or once per (pixel, primitive)
AA_MODES = ("msaa", "ssaa")

# Phong shades this many points at a time: the dozen (m,) temporaries of the
# illumination model then stay in a core's L2 cache (16384 float64 = 128 KiB each)
PHONG_BLOCK = 16384


def surface(g: Geometry, position, normal, obj) -> Surface:
    """A Surface for points of objects `obj` (m,) of the world geometry `g`."""
    return Surface(position, normal, g.material_color[obj], g.material_ka[obj],
                   g.material_kd[obj], g.material_ks[obj], g.material_shininess[obj])


def material_of(g: Geometry, face: np.ndarray) -> Material:
    """The Material of points on faces `face` (m,): scalars when every object shares one."""
    tables = (g.material_color, g.material_ka, g.material_kd, g.material_ks,
              g.material_shininess)
    if len(g.material_ka) == 1:   # one object: its material, broadcast
        return Material(tables[0][0][:, None], *(t[0] for t in tables[1:]))
    obj = np.take(g.face_object, face)
    return Material(np.take(tables[0], obj, axis=0).T, *(np.take(t, obj) for t in tables[1:]))


class Shader:
    """Shades bands of a VisibilityBuffer with one shading model.

    Work that does not depend on the pixel (Gouraud's vertex colours) is done once here.

    ideal : per object, None or (primitive name, params, (4, 4) world_from_object): Phong
        then lights the point where the view ray meets the ideal surface the primitive
        tessellates, with that surface's exact normal (geometry.mesh.ideal_surface), not
        the mesh point and its interpolated normal: the analytic reference.
    lit_behind : (f,) bool, faces lit two-sided from behind (transmitting faces seen from
        their back: their normals are flipped toward the eye), or None (no such faces).
    """

    def __init__(self, model: str, geometry: Geometry, lights, eye: np.ndarray, stats=None,
                 ideal=None, lit_behind: np.ndarray | None = None):
        if model not in SHADINGS:
            raise ValueError(f"unknown shading {model!r}")
        self.model, self.g, self.lights, self.eye, self.stats = model, geometry, lights, eye, stats
        self.ideal = ideal if ideal and any(i is not None for i in ideal) else None
        self.lit_behind = lit_behind if lit_behind is not None and lit_behind.any() else None
        self.vertex_colors = self.vertex_colors_behind = None
        if model == "phong":   # the compiled kernel's inputs (kernels/shade.pyx), or None
            self.light_table = self._compiled_phong_inputs()
        if model == "gouraud":
            g = geometry
            # lit once per vertex (a vertex split along a crease: once per side), clamped
            # to [0, 1] per vertex (Gouraud 1971)
            at = slice(None) if g.normal_vertex is None else g.normal_vertex
            lit = illuminate(surface(g, g.positions[at], g.vertex_normals, g.vertex_object[at]),
                             lights, eye, stats)
            self.vertex_colors = np.clip(lit, 0.0, 1.0)
            if self.lit_behind is not None:   # the same, with every normal flipped
                lit = illuminate(surface(g, g.positions[at], -g.vertex_normals,
                                         g.vertex_object[at]), lights, eye, stats)
                self.vertex_colors_behind = np.clip(lit, 0.0, 1.0)

    def shade_points(self, face: np.ndarray, bary: np.ndarray) -> np.ndarray:
        """(m, 3) linear RGB of m visible points: face (m,) ids, bary (m, 3) in the face."""
        if len(face) == 0:
            return np.zeros((0, 3), dtype=bary.dtype)
        return getattr(self, "_" + self.model)(face, bary)

    def shade_samples(self, vb: VisibilityBuffer, blocks: PixelSamples, screen, band,
                      k: int, aa: str, perspective: bool = True):
        """Colours of the covered samples of a band's sample image, and which sample
        takes which colour.

        vb : the band's per-sample VisibilityBuffer (with pixel_tri); blocks : its
        covered samples by pixel; screen : the ScreenTriangles it indexes, in
        sample-image coordinates; band : the band of the sample image; k : samples per
        pixel side. Returns rgb (g, 3) and which (p, N) int64, the row of rgb each sample
        of `blocks` takes (-1: empty).

        ssaa shades every sample. msaa shades once per (pixel, primitive), at the
        centroid of the primitive's covered samples in that pixel, and gives every one
        of those samples that colour: the centroid of points of a convex face lies in
        the face, so it never shades outside the surface, as the pixel centre can
        (for a face that only grazes the pixel).
        """
        if aa == "ssaa":
            return self.shade_points(vb.pixel_face, vb.pixel_bary), blocks.sample.astype(np.int64)
        if aa not in AA_MODES:
            raise ValueError(f"unknown anti-aliasing {aa!r}")
        if len(vb.pixels) == 0:
            return np.zeros((0, 3), dtype=vb.dtype), np.full(blocks.sample.shape, -1)
        group, first, count = face_groups(blocks.of(vb.pixel_face, -1))
        sample = blocks.sample.reshape(-1)[first]        # (g,) each group's first sample
        # sums of sample positions (half-integers) are exact in float64, so the centroid
        # does not depend on the order of the sum
        x, y = sample_positions(blocks, band, k, vb.dtype)
        valid = group >= 0
        centroid_x = np.bincount(group[valid], x[valid], len(first)) / count
        centroid_y = np.bincount(group[valid], y[valid], len(first)) / count
        return self.shade_centroids(screen, vb.pixel_tri[sample], vb.pixel_face[sample],
                                    centroid_x, centroid_y, perspective), group

    def shade_centroids(self, screen, tri: np.ndarray, face: np.ndarray, x: np.ndarray,
                        y: np.ndarray, perspective: bool = True) -> np.ndarray:
        """(g, 3) linear RGB of MSAA's shading points: face (g,) shaded at the centroid
        (x, y) (g,) float64 of its samples in one pixel, found in screen triangle tri
        (g,), that of the group's first sample (for a face cut by clipping, the
        barycentrics are clamped to that piece: still on the face)."""
        dtype = screen.xy.dtype
        bary, _ = face_barycentrics(screen, tri, x.astype(dtype), y.astype(dtype),
                                    perspective)
        return self.shade_points(face, bary)

    def toward_eye(self, normal: np.ndarray, face: np.ndarray) -> np.ndarray:
        """(m, 3) normals of faces `face` (m,), flipped where the face is lit from behind."""
        if self.lit_behind is None:
            return normal
        return np.where(self.lit_behind[face][:, None], -normal, normal)

    def _flat(self, face, bary):
        g = self.g
        visible, index = np.unique(face, return_inverse=True)
        centroid = np.take(g.positions, np.take(g.faces, visible, axis=0), axis=0).mean(axis=1)
        obj = g.face_object[visible]
        normal = self.toward_eye(g.face_normals[visible], visible)
        color = illuminate(surface(g, centroid, normal, obj), self.lights, self.eye,
                           self.stats)
        return color[index.reshape(-1)]

    def _gouraud(self, face, bary):
        shade = kernel("shade")
        if shade is not None and bary.dtype == self.vertex_colors.dtype:
            return self._gouraud_compiled(shade, face, bary)
        corners = self.g.shading_corners(face)                             # (m, 3)
        rgb = np.einsum("mk,mkc->mc", bary, np.take(self.vertex_colors, corners, axis=0))
        if self.lit_behind is not None:
            behind = np.flatnonzero(self.lit_behind[face])
            rgb[behind] = np.einsum("mk,mkc->mc", bary[behind],
                                    self.vertex_colors_behind[corners[behind]])
        return rgb

    def _gouraud_compiled(self, shade, face, bary):
        """_gouraud by the compiled kernel (the same sums in the same order)."""
        g = self.g
        corners = g.faces if g.normal_corners is None else g.normal_corners   # (f, 3)
        behind = self.vertex_colors_behind
        out = np.empty((len(face), 3), bary.dtype)
        shade.gouraud(np.ascontiguousarray(face, np.int64), np.ascontiguousarray(bary),
                      np.ascontiguousarray(corners, np.int64), self.vertex_colors,
                      np.zeros((0, 3), bary.dtype) if behind is None else behind,
                      np.zeros(0, np.uint8) if behind is None else
                      np.ascontiguousarray(self.lit_behind).view(np.uint8), out)
        return out

    # The numpy Phong path's coordinate rows (3, n), each gather one contiguous take:
    # made on first use, since the compiled kernel reads the (n, 3) arrays themselves
    # (their copies cost 25 ms for a 1.3M-triangle mesh, one thread's, before any band
    # could be shaded). Two threads may both make one; they make the same array.

    @cached_property
    def corner_rows(self) -> np.ndarray:
        """(3, f) int: the vertex of each face corner."""
        return np.ascontiguousarray(self.g.faces.T)

    @cached_property
    def normal_corner_rows(self) -> np.ndarray:
        """(3, f) int: the row of vertex_normals of each face corner (a vertex split along
        a crease has one normal per side); corner_rows itself where none is split."""
        corners = self.g.normal_corners
        return self.corner_rows if corners is None else np.ascontiguousarray(corners.T)

    @cached_property
    def position_rows(self) -> np.ndarray:
        """(3, v) float: the vertex positions by coordinate."""
        return np.ascontiguousarray(self.g.positions.T)

    @cached_property
    def normal_rows(self) -> np.ndarray:
        """(3, n) float: the vertex normals by coordinate."""
        return np.ascontiguousarray(self.g.vertex_normals.T)

    def _phong(self, face, bary):
        out = np.empty((len(face), 3), dtype=bary.dtype)
        for a in range(0, len(face), PHONG_BLOCK):
            b = min(a + PHONG_BLOCK, len(face))
            self._phong_block(face[a:b], bary[a:b], out[a:b])
        return out

    def _phong_block(self, face, bary, out):
        """Phong at m points: position and normal interpolated, the normal renormalised."""
        shade = kernel("shade") if self.light_table is not None else None
        if shade is not None and bary.dtype == self.g.positions.dtype:
            return self._phong_block_compiled(shade, face, bary, out)
        corners = np.take(self.corner_rows, face, axis=1)                  # (3, m) vertex ids
        normal_corners = corners if self.normal_corner_rows is self.corner_rows else \
            np.take(self.normal_corner_rows, face, axis=1)                 # (3, m) normal rows
        weights = np.ascontiguousarray(bary.T)                             # (3, m)
        position = interpolate_rows(self.position_rows, corners, weights)  # (3, m)
        normal = unit_rows(interpolate_rows(self.normal_rows, normal_corners, weights))
        if self.ideal is not None:   # the analytic reference: points on the ideal surface
            p, n = self._ideal_points(np.ascontiguousarray(position.T),
                                      np.ascontiguousarray(normal.T), face,
                                      self.g.face_object[face])
            position, normal = np.ascontiguousarray(p.T), np.ascontiguousarray(n.T)
        if self.lit_behind is not None:   # transmitting faces seen from behind
            np.negative(normal, out=normal, where=self.lit_behind[face][None, :])
        illuminate_rows(position, normal, material_of(self.g, face), self.lights, self.eye,
                        self.stats, out)

    def _compiled_phong_inputs(self):
        """The LightTable of the compiled Phong kernel, or None where it does not apply:
        the analytic reference (ideal surfaces), a light position the dtype cannot hold,
        a geometry not all in one float dtype."""
        g = self.g
        tables = (g.positions, g.vertex_normals, g.material_color, g.material_ka, g.material_kd,
                  g.material_ks, g.material_shininess)
        if self.ideal is not None or not same_float_dtype(*tables) or \
                not all(t.flags.c_contiguous for t in tables):
            return None
        # (f, 3) and (v, 3) rows: a face's corners, a vertex's coordinates in one cache line
        self.corners64 = np.ascontiguousarray(g.faces, np.int64)
        self.normal_corners64 = self.corners64 if g.normal_corners is None else \
            np.ascontiguousarray(g.normal_corners, np.int64)
        # one object: no gather of its id per point
        self.face_object64 = np.ascontiguousarray(g.face_object, np.int64) \
            if len(g.material_ka) > 1 else np.zeros(0, np.int64)
        self.lit_behind8 = np.zeros(0, np.uint8) if self.lit_behind is None else \
            np.ascontiguousarray(self.lit_behind).view(np.uint8)
        return light_table(self.lights, g.positions.dtype)

    def _phong_block_compiled(self, shade, face, bary, out):
        """_phong_block by the compiled kernel: its first pass, numpy's pow (the bits
        of numpy's SIMD pow), its second pass."""
        g, t = self.g, self.light_table
        dtype = bary.dtype
        face = np.ascontiguousarray(face, np.int64)
        bary = np.ascontiguousarray(bary)
        lights, m = len(t.kind), len(face)
        n_dot_l, r_dot_v, gain, warn = (np.empty((lights, m), dtype) for _ in range(4))
        mask = np.empty((lights, m), np.uint8)
        specular = shade.phong_light_terms(
            face, bary, self.corners64, self.normal_corners64, g.positions, g.vertex_normals,
            self.lit_behind8, self.face_object64, g.material_ks,
            self.eye.astype(dtype), t.kind, t.flags, t.vector, t.attenuation, t.spot_axis,
            t.cutoff_cos, t.frame, t.flap_range, t.flap_axis, n_dot_l, r_dot_v, gain, warn,
            mask)
        if self.stats is not None and lights:   # as illuminate_rows counts them
            self.stats.add("lit points", m)
            self.stats.add("specular points", specular)
        if specular:   # max(R.V, 0)^n: a scalar n for one material, as material_of gives
            shininess = g.material_shininess[0] if len(g.material_ka) == 1 else \
                np.take(g.material_shininess, np.take(g.face_object, face))
            for j in range(lights):
                np.power(r_dot_v[j], shininess, out=r_dot_v[j])
        for j in np.flatnonzero(t.kind == SPOT_KIND):   # Warn: max(-L.S, 0)^m
            warn[j] = np.power(warn[j], t.exponent[j])
        shade.phong_combine(face, self.face_object64, g.material_color, g.material_ka,
                            g.material_kd, g.material_ks, g.material_shininess, t.ambient,
                            t.kind, t.flags, t.color, n_dot_l, r_dot_v, gain, warn,
                            t.warn_exponent, mask, bool(specular), out)

    def _ideal_points(self, position, normal, face, obj):
        """`position` and `normal` moved onto the ideal surface of smooth primitives."""
        for k, ideal in enumerate(self.ideal):             # per object, not per point
            if ideal is None:
                continue
            rows = np.flatnonzero(obj == k)
            if not len(rows):
                continue
            name, params, world_from_object = ideal
            m = np.asarray(world_from_object, np.float64)
            object_from_world = np.linalg.inv(m)
            linear = object_from_world[:3, :3]
            p_obj = (position[rows] - m[:3, 3]) @ linear.T
            d_obj = (position[rows] - self.eye) @ linear.T           # the view rays
            # normals map by the inverse transpose: n_obj = n_world M, n_world = n_obj M^-1
            n_face = self.g.face_normals[face[rows]] @ m[:3, :3]
            p_ideal, n_ideal = ideal_surface(name, params, p_obj, d_obj, n_face)
            position[rows] = (p_ideal @ m[:3, :3].T + m[:3, 3]).astype(position.dtype)
            normal[rows] = unit(n_ideal @ linear).astype(normal.dtype)
        return position, normal


def interpolate_rows(table: np.ndarray, corners: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(3, m) sum_k weights[k] table[:, corners[k]]: a vertex attribute at m points.

    table : (3, v) coordinate rows of a vertex attribute; corners : (3, m) vertex ids of
    each point's face; weights : (3, m) its barycentrics. Summed corner 0, 1, 2 in order.
    """
    out = np.empty((3, corners.shape[1]), dtype=weights.dtype)
    term = np.empty(corners.shape[1], dtype=weights.dtype)
    for c in range(3):
        np.multiply(weights[0], np.take(table[c], corners[0]), out=out[c])
        for k in (1, 2):
            out[c] += np.multiply(weights[k], np.take(table[c], corners[k]), out=term)
    return out
