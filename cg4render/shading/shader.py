"""Shading over a VisibilityBuffer: flat (constant), Gouraud and Phong.

Flat lights each polygon once, at its centroid with its face normal. Gouraud lights each
vertex with its averaged normal, clamps to [0, 1], and interpolates the colour. Phong
interpolates the normal, renormalises it and lights every pixel. All three read the same
VisibilityBuffer, so any HSR algorithm combines with any shading.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.hsr.visibility import VisibilityBuffer
from cg4render.shading.light import Surface, illuminate
from cg4render.geometry.mesh import unit

SHADINGS = ("flat", "gouraud", "phong")


@dataclass
class Geometry:
    """All objects of the scene in world space, as one mesh.

    positions : (v, 3) float; faces : (f, 3) int64 into positions
    face_object : (f,) int64 object index; object_face_start : (k + 1,) int64 offsets
    face_normals : (f, 3) unit; vertex_normals : (n, 3) unit or None (flat needs none)
    normal_corners : (f, 3) int64 rows of vertex_normals per face corner, or None when
        they are `faces` (no vertex split along a crease)
    normal_vertex : (n,) int64 row of positions per row of vertex_normals, or None when
        it is arange(v)
    materials : per object (color (k, 3), ka, kd, ks, shininess (k,))
    """

    positions: np.ndarray
    faces: np.ndarray
    face_object: np.ndarray
    object_face_start: np.ndarray
    face_normals: np.ndarray
    vertex_normals: np.ndarray | None
    vertex_object: np.ndarray
    material_color: np.ndarray
    material_ka: np.ndarray
    material_kd: np.ndarray
    material_ks: np.ndarray
    material_shininess: np.ndarray
    normal_corners: np.ndarray | None = None
    normal_vertex: np.ndarray | None = None

    def set_normals(self, face_normals: np.ndarray, shading) -> None:
        """Store face normals (f, 3) and a ShadingNormals (or None for flat shading)."""
        self.face_normals = face_normals
        if shading is None:
            self.vertex_normals = self.normal_corners = self.normal_vertex = None
            return
        self.vertex_normals = shading.normals
        split = shading.corners is not self.faces
        self.normal_corners = shading.corners if split else None
        self.normal_vertex = shading.vertex if split else None

    def surface(self, position, normal, obj) -> Surface:
        """A Surface for points of objects `obj` (m,)."""
        return Surface(position, normal, self.material_color[obj], self.material_ka[obj],
                       self.material_kd[obj], self.material_ks[obj],
                       self.material_shininess[obj])


class Shader:
    """Shades bands of a VisibilityBuffer with one shading model.

    Work that does not depend on the pixel (Gouraud's vertex colours) is done once here.
    """

    def __init__(self, model: str, geometry: Geometry, lights, eye: np.ndarray, stats=None):
        if model not in SHADINGS:
            raise ValueError(f"unknown shading {model!r}")
        self.model, self.g, self.lights, self.eye, self.stats = model, geometry, lights, eye, stats
        self.vertex_colors = None
        if model == "gouraud":
            g = geometry
            # lit once per vertex (a vertex split along a crease: once per side), clamped
            # to [0, 1] per vertex (Gouraud 1971)
            at = slice(None) if g.normal_vertex is None else g.normal_vertex
            lit = illuminate(g.surface(g.positions[at], g.vertex_normals, g.vertex_object[at]),
                             lights, eye, stats)
            self.vertex_colors = np.clip(lit, 0.0, 1.0)

    def shade(self, vb: VisibilityBuffer) -> np.ndarray:
        """(h, w, 3) linear RGB of the covered pixels (zero elsewhere)."""
        h, w = vb.face.shape
        rgb = np.zeros((h * w, 3), dtype=vb.bary.dtype)
        covered = np.flatnonzero(vb.face.reshape(-1) >= 0)
        if len(covered) == 0:
            return rgb.reshape(h, w, 3)
        face = vb.face.reshape(-1)[covered]
        bary = vb.bary.reshape(-1, 3)[covered]
        rgb[covered] = self.shade_points(face, bary)
        return rgb.reshape(h, w, 3)

    def shade_points(self, face: np.ndarray, bary: np.ndarray) -> np.ndarray:
        """(m, 3) linear RGB of m visible points: face (m,) ids, bary (m, 3) in the face."""
        if len(face) == 0:
            return np.zeros((0, 3), dtype=bary.dtype)
        return getattr(self, "_" + self.model)(face, bary)

    def _flat(self, face, bary):
        g = self.g
        visible, index = np.unique(face, return_inverse=True)
        centroid = g.positions[g.faces[visible]].mean(axis=1)             # (u, 3)
        obj = g.face_object[visible]
        color = illuminate(g.surface(centroid, g.face_normals[visible], obj),
                           self.lights, self.eye, self.stats)
        return color[index.reshape(-1)]

    def _normal_corners(self, face):
        """(m, 3) rows of vertex_normals (and Gouraud's vertex colours) of faces `face`."""
        g = self.g
        return (g.faces if g.normal_corners is None else g.normal_corners)[face]

    def _gouraud(self, face, bary):
        corners = self._normal_corners(face)                               # (m, 3)
        return np.einsum("mk,mkc->mc", bary, self.vertex_colors[corners])

    def _phong(self, face, bary):
        g = self.g
        corners = g.faces[face]                                            # (m, 3)
        position = np.einsum("mk,mkc->mc", bary, g.positions[corners])
        normal = unit(np.einsum("mk,mkc->mc", bary,
                                g.vertex_normals[self._normal_corners(face)]))
        return illuminate(g.surface(position, normal, g.face_object[face]),
                          self.lights, self.eye, self.stats)
