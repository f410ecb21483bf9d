"""The geometry stage: every object of a scene moved to world space and joined into one mesh."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.geometry.mesh import (
    affine_points_into,
    mesh_face_normals,
    world_from_object,
)
from cg4render.geometry.normals import joined_shading_normals
from cg4render.geometry.vector import unit
from cg4render.scene import Scene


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
    materials : per object (color (k, 3), ka, kd, ks, shininess, opacity (k,), or (k, 3)
        when some material is coloured glass)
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
    material_opacity: np.ndarray | None = None     # (k,) or (k, 3) 1 - kt; None: opaque
    normal_corners: np.ndarray | None = None
    normal_vertex: np.ndarray | None = None

    def face_kt(self) -> np.ndarray | None:
        """(f,) transmission coefficient kt = 1 - opacity of every face ((f, 3), per
        channel, when some material is coloured glass), or None when every surface is
        opaque (the scene then needs no layers)."""
        if self.material_opacity is None or (self.material_opacity >= 1).all():
            return None
        return 1 - self.material_opacity[self.face_object]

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

    def shading_corners(self, face: np.ndarray) -> np.ndarray:
        """(m, 3) rows of vertex_normals (and of Gouraud's vertex colours) of faces `face`."""
        return (self.faces if self.normal_corners is None else self.normal_corners)[face]


def build_geometry(scene: Scene, meshes, need_vertex_normals: bool, dtype) -> Geometry:
    """All objects transformed to world space and joined into one Geometry."""
    g, normals = geometry_without_normals(scene, meshes, need_vertex_normals, dtype)
    g.set_normals(*normals())
    return g


def geometry_without_normals(scene: Scene, meshes, need_vertex_normals: bool, dtype):
    """(Geometry whose normals are None, a function computing (face normals, ShadingNormals)).

    The normals are only needed by shading, so render_scene computes them on a second
    thread while culling, clipping and binning run on the first.
    """
    vertex_start = np.cumsum([0] + [len(m.vertices) for m in meshes])
    face_start = np.cumsum([0] + [len(m.faces) for m in meshes])
    positions = np.empty((vertex_start[-1], 3), dtype)
    winding, normals_from_file = [], []
    for k, (obj, mesh) in enumerate(zip(scene.objects, meshes)):
        m = world_from_object(obj.transform)
        affine_points_into(m, np.asarray(mesh.vertices, dtype),
                           positions[vertex_start[k]:vertex_start[k + 1]])
        mirrored = np.linalg.det(m[:3, :3]) < 0   # a mirror flips the winding: restore it
        winding.append(mesh.faces[:, ::-1] if mirrored else mesh.faces)
        if mesh.vertex_normals is not None:  # normals transform by the inverse transpose
            n = mesh.vertex_normals @ np.linalg.inv(m[:3, :3])
            normals_from_file.append(unit(n.astype(dtype)))
        else:
            normals_from_file.append(None)
    faces = joined_faces(winding, vertex_start)
    objects = np.arange(len(meshes), dtype=np.int64)

    def normals():
        """(face normals (f, 3), ShadingNormals or None when no vertex normals are needed)."""
        fn = mesh_face_normals(positions, faces)
        if not need_vertex_normals:
            return fn, None
        return fn, joined_shading_normals(
            positions, faces, fn, vertex_start, face_start,
            [o.crease_angle for o in scene.objects], normals_from_file)

    mats = [o.material for o in scene.objects]
    return Geometry(
        positions=positions, faces=faces, face_object=np.repeat(objects, np.diff(face_start)),
        object_face_start=face_start, face_normals=None, vertex_normals=None,
        vertex_object=np.repeat(objects, np.diff(vertex_start)),
        material_color=np.array([m.color for m in mats], dtype),
        material_ka=np.array([m.ka for m in mats], dtype),
        material_kd=np.array([m.kd for m in mats], dtype),
        material_ks=np.array([m.ks for m in mats], dtype),
        material_shininess=np.array([m.shininess for m in mats], dtype),
        material_opacity=material_opacity(mats, dtype)), normals


def joined_faces(faces: list, vertex_start: np.ndarray) -> np.ndarray:
    """(f, 3) every object's faces, each offset by its first row of the joined positions.

    faces : per object its (f_k, 3) face rows, in their world winding; vertex_start :
    (k + 1,) offsets. One object's own rows are passed as a read-only view, not copied
    (f + 0 would be the same values): nothing downstream writes to the faces.
    """
    if len(faces) == 1 and faces[0].flags.c_contiguous:
        joined = faces[0].view()
        joined.flags.writeable = False
        return joined
    joined = np.empty((sum(len(f) for f in faces), 3), np.result_type(*faces))
    start = 0
    for f, offset in zip(faces, vertex_start):
        np.add(f, int(offset), out=joined[start:start + len(f)])
        start += len(f)
    return joined


def material_opacity(materials, dtype) -> np.ndarray:
    """(k,) opacity per material, or (k, 3) per channel when any is coloured glass (the
    others' one number in every channel)."""
    if all(np.ndim(m.opacity) == 0 for m in materials):
        return np.array([m.opacity for m in materials], dtype)
    return np.array([np.broadcast_to(m.opacity, 3) for m in materials], dtype).reshape(-1, 3)
