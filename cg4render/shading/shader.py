"""Shading over a VisibilityBuffer: flat (constant), Gouraud and Phong.

Flat lights each polygon once, at its centroid with its face normal. Gouraud lights each
vertex with its averaged normal, clamps to [0, 1], and interpolates the colour. Phong
interpolates the normal, renormalises it and lights every pixel. All three read the same
VisibilityBuffer, so any HSR algorithm combines with any shading.
"""

from __future__ import annotations

import numpy as np

from cg4render.geometry.vector import unit
from cg4render.geometry.world import Geometry
from cg4render.shading.light import Surface, illuminate

SHADINGS = ("flat", "gouraud", "phong")


def surface(g: Geometry, position, normal, obj) -> Surface:
    """A Surface for points of objects `obj` (m,) of the world geometry `g`."""
    return Surface(position, normal, g.material_color[obj], g.material_ka[obj],
                   g.material_kd[obj], g.material_ks[obj], g.material_shininess[obj])


class Shader:
    """Shades bands of a VisibilityBuffer with one shading model.

    Work that does not depend on the pixel (Gouraud's vertex colours) is done once here.
    lit_behind : (f,) bool, faces lit two-sided from behind (transmitting faces seen from
    their back: their normals are flipped toward the eye), or None (no such faces).
    """

    def __init__(self, model: str, geometry: Geometry, lights, eye: np.ndarray, stats=None,
                 lit_behind: np.ndarray | None = None):
        if model not in SHADINGS:
            raise ValueError(f"unknown shading {model!r}")
        self.model, self.g, self.lights, self.eye, self.stats = model, geometry, lights, eye, stats
        self.lit_behind = lit_behind if lit_behind is not None and lit_behind.any() else None
        self.vertex_colors = self.vertex_colors_behind = None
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

    def toward_eye(self, normal: np.ndarray, face: np.ndarray) -> np.ndarray:
        """(m, 3) normals of faces `face` (m,), flipped where the face is lit from behind."""
        if self.lit_behind is None:
            return normal
        return np.where(self.lit_behind[face][:, None], -normal, normal)

    def _flat(self, face, bary):
        g = self.g
        visible, index = np.unique(face, return_inverse=True)
        centroid = g.positions[g.faces[visible]].mean(axis=1)             # (u, 3)
        obj = g.face_object[visible]
        normal = self.toward_eye(g.face_normals[visible], visible)
        color = illuminate(surface(g, centroid, normal, obj), self.lights, self.eye,
                           self.stats)
        return color[index.reshape(-1)]

    def _gouraud(self, face, bary):
        corners = self.g.shading_corners(face)                             # (m, 3)
        rgb = np.einsum("mk,mkc->mc", bary, self.vertex_colors[corners])
        if self.lit_behind is not None:
            behind = np.flatnonzero(self.lit_behind[face])
            rgb[behind] = np.einsum("mk,mkc->mc", bary[behind],
                                    self.vertex_colors_behind[corners[behind]])
        return rgb

    def _phong(self, face, bary):
        g = self.g
        corners = g.faces[face]                                            # (m, 3)
        position = np.einsum("mk,mkc->mc", bary, g.positions[corners])
        normal = unit(np.einsum("mk,mkc->mc", bary, g.vertex_normals[g.shading_corners(face)]))
        return illuminate(surface(g, position, self.toward_eye(normal, face),
                                  g.face_object[face]), self.lights, self.eye, self.stats)
