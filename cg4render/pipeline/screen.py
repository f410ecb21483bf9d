"""Scene -> screen triangles: the camera, back-face culling, clipping and the viewport.

`scene_to_screen` is the whole front end in one call (render, stress and compare use
it); its stages are `camera_matrices`, `front_faces` and `visible_screen_triangles`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render import stages
from cg4render.geometry.mesh import apply_affine
from cg4render.geometry.vector import cross_rows
from cg4render.geometry.world import Geometry, geometry_without_normals
from cg4render.kernels import kernel
from cg4render.pipeline.camera import frame_bounding_sphere, lookat, perspective
from cg4render.pipeline.chunks import map_chunks
from cg4render.pipeline.clip import ClipTriangles, clip_planes, clip_triangles, inside_planes
from cg4render.pipeline.cull import front_facing, front_facing_cross
from cg4render.pipeline.raster import (
    SWAP12,
    ScreenTriangles,
    project_vertices,
    screen_from_vertices,
    to_screen,
    unclipped_bary,
)
from cg4render.scene import Scene


class _NoStats:
    """Stats that record nothing (for callers that time nothing)."""

    def stage(self, name):
        from contextlib import nullcontext
        return nullcontext()

    def add(self, name, count):
        pass


@dataclass
class ScreenScene:
    """A scene seen from its camera.

    geometry : the world-space Geometry (its normals still None: see `normals`)
    normals : () -> (face normals (f, 3), vertex normals (v, 3) or None), computed apart
        because only shading needs them
    camera : the scene's Camera, or the one framing the objects' bounding sphere
    camera_from_world, clip_from_world : (4, 4) float64
    eye : (3,) the eye in the core's precision
    screen : ScreenTriangles (n,), the front-facing (unless cull=False) clipped triangles;
        transmitting faces are kept whichever way they face
    kt : (f,) transmission coefficient kt = 1 - opacity per face ((f, 3) per channel with
        coloured glass), None if all are opaque
    lit_behind : (f,) bool, transmitting faces seen from behind (lit two-sided), or None
    """

    geometry: Geometry
    normals: object
    camera: object
    camera_from_world: np.ndarray
    clip_from_world: np.ndarray
    eye: np.ndarray
    screen: ScreenTriangles
    kt: np.ndarray | None = None
    lit_behind: np.ndarray | None = None


def scene_to_screen(scene: Scene, meshes, width: int, height: int, dtype, cull: bool = True,
                    need_vertex_normals: bool = False, stats=None, pool=None, workers: int = 1,
                    on_geometry=None) -> ScreenScene:
    """World transforms, camera, culling, clipping and the viewport for a whole scene.

    scene : a Scene already recentred (geometry.mesh.recentred) if far from the origin
    meshes : the objects' Meshes, in scene order
    on_geometry : called with the `normals` function as soon as the geometry is built,
        so the caller can compute the normals on another thread meanwhile
    """
    stats = stats or _NoStats()
    with stats.stage(stages.GEOMETRY):
        g, normals = geometry_without_normals(scene, meshes, need_vertex_normals, dtype)
        if on_geometry is not None:
            on_geometry(normals)
    camera, camera_from_world, clip_from_world = camera_matrices(scene, g.positions,
                                                                 width, height)
    eye = np.asarray(camera.eye, dtype)
    kt = g.face_kt()                    # None: every surface opaque
    front = lit_behind = None
    if cull or kt is not None:
        with stats.stage(stages.CULL):
            front = front_faces(g, eye, pool, workers)
    if kt is not None:  # transmitting faces: never culled, lit two-sided from behind
        transmits = kt > 0 if kt.ndim == 1 else (kt > 0).any(axis=1)
        lit_behind = ~front & transmits
        front |= transmits
    screen = visible_screen_triangles(g, clip_from_world, eye, camera, width, height, cull,
                                      stats, front, pool, workers)
    return ScreenScene(g, normals, camera, camera_from_world, clip_from_world, eye, screen,
                       kt, lit_behind)


def camera_matrices(scene: Scene, positions: np.ndarray, width: int, height: int):
    """(camera, camera_from_world, clip_from_world)."""
    camera = scene.camera or frame_bounding_sphere(np.asarray(positions, np.float64), width,
                                                   height)
    camera_from_world = lookat(camera.eye, camera.look_at, camera.up)
    clip_from_world = perspective(camera.fov, width / height, camera.near, camera.far) @ \
        camera_from_world
    return camera, camera_from_world, clip_from_world


def front_faces(g: Geometry, eye, pool=None, workers: int = 1) -> np.ndarray:
    """(f,) front_facing of every face, in row chunks: the corners are gathered per
    chunk and never stored (the face normals are computed apart, by mesh.face_normals).
    The compiled kernel `mesh` reads them through the face indices (the same bytes)."""
    front = np.empty(len(g.faces), bool)
    compiled = kernel("mesh", g.positions)
    if compiled is not None:
        positions = np.ascontiguousarray(g.positions)
        faces = np.ascontiguousarray(g.faces, np.int64)
        view = np.ascontiguousarray(eye, positions.dtype)
        flags = front.view(np.uint8)

        def chunk(a, b):
            compiled.front_faces(positions, faces[a:b], view, flags[a:b])
    else:
        def chunk(a, b):
            c0, c1, c2 = (np.take(g.positions, g.faces[a:b, k], axis=0) for k in range(3))
            front[a:b] = front_facing_cross(c0, cross_rows(c1 - c0, c2 - c0), eye)

    map_chunks(pool, workers, chunk, len(g.faces))
    return front


def visible_screen_triangles(g: Geometry, clip_from_world, eye, camera, width, height,
                             cull, stats, front=None, pool=None,
                             workers: int = 1) -> ScreenTriangles:
    """Cull, clip and project: culling, clip_triangles on every triangle, then to_screen,
    with the same result (tests/test_speed_machinery.py keeps that plain path as its oracle).

    Only triangles with a corner outside a clip plane go through the clipper; the rest
    (almost all) are projected from per-vertex values, by the compiled kernel `front`
    when it is built (`compiled_unclipped_triangles`, the same bytes). The result lists
    the unclipped triangles first, in face order, then the clipper's output: exactly the
    order the plane-by-plane clipper gives, which keeps every unclipped triangle in place.
    front : (f,) front_facing of every face, if at hand (see front_faces).
    """
    stats.add("triangles", len(g.faces))
    compiled = kernel("front", g.positions)
    if compiled is not None:
        if cull and front is None:
            with stats.stage(stages.CULL):
                front = front_faces(g, eye, pool, workers)
        screen, crossing = compiled_unclipped_triangles(
            compiled, g, clip_from_world, camera, width, height, front if cull else None,
            stats, pool, workers)
        with stats.stage(stages.TRANSFORM_AND_CLIP):  # the corners to clip space again
            corners = np.take(g.faces, crossing, axis=0).reshape(-1)          # (3c,)
            clip = apply_affine(clip_from_world, np.take(g.positions, corners, axis=0))
            pieces = clipped_pieces(clip.reshape(-1, 3, 4), crossing, camera, width,
                                    height, stats)
        stats.add("after clipping", len(pieces))
        with stats.stage(stages.PROJECT):
            return ScreenTriangles.concat([screen, to_screen(pieces, width, height)]
                                          if len(pieces) else [screen])
    face_id = np.arange(len(g.faces))
    if cull:
        with stats.stage(stages.CULL):
            face_id = face_id[front_facing(g.positions[g.faces], eye) if front is None
                              else front]
        stats.add("front-facing", len(face_id))
    with stats.stage(stages.TRANSFORM_AND_CLIP):
        planes = clip_planes(camera.near, camera.far, width, height)

        def transform_and_test(a, b):
            clip = apply_affine(clip_from_world, g.positions[a:b])      # (k, 4) per vertex
            return clip, inside_planes(clip, planes)

        parts = map_chunks(pool, workers, transform_and_test, len(g.positions))
        clip_v, inside_v = parts[0] if len(parts) == 1 else (
            np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))
        corners = np.take(g.faces, face_id, axis=0)                        # (n, 3)
        unclipped = np.take(inside_v, corners[:, 0])
        unclipped &= np.take(inside_v, corners[:, 1])
        unclipped &= np.take(inside_v, corners[:, 2])
        crossing = np.flatnonzero(~unclipped)
        pieces = clipped_pieces(clip_v[corners[crossing]], face_id[crossing], camera,
                                width, height, stats)
    stats.add("after clipping", int(unclipped.sum()) + len(pieces))
    with stats.stage(stages.PROJECT):
        projected = project_vertices(clip_v, width, height)
        if len(crossing):
            keep = np.flatnonzero(unclipped)
            kept_corners, kept_face = np.take(corners, keep, axis=0), face_id[keep]
        else:
            kept_corners, kept_face, keep = corners, face_id, face_id
        screen = ScreenTriangles.concat(map_chunks(
            pool, workers, lambda a, b: screen_from_vertices(
                *projected, kept_corners[a:b], kept_face[a:b]), len(keep)))
        if len(pieces):
            screen = ScreenTriangles.concat([screen, to_screen(pieces, width, height)])
    return screen


def compiled_unclipped_triangles(compiled, g: Geometry, clip_from_world, camera, width,
                                 height, front, stats, pool=None, workers: int = 1):
    """The unclipped path of visible_screen_triangles by the kernel `front`, in two
    passes over row chunks: every vertex to clip space, tested against the clip planes
    and projected (`project_vertices`); then every taken face whose corners are all
    inside to its screen triangle (`screen_from_vertices`).

    front : (f,) bool, the faces to take (the front faces), or None for every face.
    Returns (ScreenTriangles of the unclipped triangles, (c,) int64 ids of the taken
    faces with a corner outside a clip plane, in face order).
    """
    positions = np.ascontiguousarray(g.positions)
    dtype, n_vertices = positions.dtype, len(positions)
    n_taken = len(g.faces) if front is None else int(np.count_nonzero(front))
    if front is not None:
        stats.add("front-facing", n_taken)
    with stats.stage(stages.TRANSFORM_AND_CLIP):  # and the projection of every vertex
        planes = clip_planes(camera.near, camera.far, width, height)
        plane_rows = np.array([plane for _, plane, _ in planes], dtype)      # (p, 4)
        offsets = np.array([offset for _, _, offset in planes], dtype)     # (p,)
        m = np.ascontiguousarray(clip_from_world, dtype)
        xy_v, q_v, z_v = np.empty((n_vertices, 2), dtype), np.empty(n_vertices, dtype), \
            np.empty(n_vertices, dtype)
        inside_v = np.empty(n_vertices, np.uint8)
        map_chunks(pool, workers, lambda a, b: compiled.project_vertices(
            m, positions[a:b], plane_rows, offsets, width * 0.5, height * 0.5, xy_v[a:b],
            q_v[a:b], z_v[a:b], inside_v[a:b]), n_vertices)
    with stats.stage(stages.PROJECT):
        faces = np.ascontiguousarray(g.faces, np.int64)
        flags = np.empty(0, np.uint8) if front is None else front.view(np.uint8)

        def chunk(a, b):
            rows = b - a if front is None else np.count_nonzero(front[a:b])
            out = ScreenTriangles(np.empty((rows, 3, 2), dtype), np.empty((rows, 3), dtype),
                                  np.empty((rows, 3), dtype), np.empty(rows, np.int64),
                                  None, np.empty(rows, np.int8))
            crossing = np.empty(rows, np.int64)
            k, c = compiled.screen_triangles(
                faces[a:b], a, flags if front is None else flags[a:b], inside_v, xy_v, q_v,
                z_v, out.xy, out.q, out.z, out.face, out.bary_kind, crossing)
            kind = out.bary_kind[:k]
            return ScreenTriangles(out.xy[:k], out.q[:k], out.z[:k], out.face[:k],
                                   unclipped_bary(kind == SWAP12, dtype), kind), crossing[:c]

        parts = map_chunks(pool, workers, chunk, len(faces))
        screen = ScreenTriangles.concat([p[0] for p in parts])
        crossing = parts[0][1] if len(parts) == 1 else np.concatenate([p[1] for p in parts])
    stats.add("after clipping", n_taken - len(crossing))   # the unclipped, zero area too
    return screen, crossing


def clipped_pieces(clip: np.ndarray, face: np.ndarray, camera, width, height,
                   stats) -> ClipTriangles:
    """The clipper's output for whole triangles: clip (c, 3, 4) corners, face (c,) ids."""
    whole = np.broadcast_to(np.eye(3, dtype=clip.dtype), (len(face), 3, 3)).copy()
    return clip_triangles(ClipTriangles(clip, face, whole), camera.near, camera.far, width,
                          height, stats)
