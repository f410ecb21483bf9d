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
    face_normals : (f, 3) unit; vertex_normals : (v, 3) unit or None (flat needs none)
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
    material_opacity: np.ndarray | None = None     # (k,) 1 - kt; None: all opaque

    def face_kt(self) -> np.ndarray | None:
        """(f,) transmission coefficient kt = 1 - opacity of every face, or None when
        every surface is opaque (the scene then needs no layers)."""
        if self.material_opacity is None or (self.material_opacity >= 1).all():
            return None
        return 1 - self.material_opacity[self.face_object]

    def surface(self, position, normal, obj) -> Surface:
        """A Surface for points of objects `obj` (m,)."""
        return Surface(position, normal, self.material_color[obj], self.material_ka[obj],
                       self.material_kd[obj], self.material_ks[obj],
                       self.material_shininess[obj])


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
            # lit once per vertex, clamped to [0, 1] per vertex (Gouraud 1971)
            lit = illuminate(g.surface(g.positions, g.vertex_normals, g.vertex_object),
                             lights, eye, stats)
            self.vertex_colors = np.clip(lit, 0.0, 1.0)
            if self.lit_behind is not None:   # the same, with every normal flipped
                lit = illuminate(g.surface(g.positions, -g.vertex_normals, g.vertex_object),
                                 lights, eye, stats)
                self.vertex_colors_behind = np.clip(lit, 0.0, 1.0)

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
        color = illuminate(g.surface(centroid, normal, obj), self.lights, self.eye,
                           self.stats)
        return color[index.reshape(-1)]

    def _gouraud(self, face, bary):
        corners = self.g.faces[face]                                       # (m, 3)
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
        normal = unit(np.einsum("mk,mkc->mc", bary, g.vertex_normals[corners]))
        return illuminate(g.surface(position, self.toward_eye(normal, face),
                                    g.face_object[face]), self.lights, self.eye, self.stats)
