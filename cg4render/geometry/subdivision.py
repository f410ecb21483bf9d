"""Subdivision of a scene's meshes to a level: primitives re-tessellated, mesh files Loop-subdivided."""

from __future__ import annotations

import dataclasses

import numpy as np


def subdivided(scene, meshes, level: int):
    """The scene at sweep level `level` (absolute, not relative to the file).

    icosphere: subdivisions = level; cylinder and torus: sections x 2^level; plane and
    cube: `level` midpoint subdivisions (flat faces keep their shape); mesh files:
    `level` Loop subdivisions (level 0 is the file; the file's normals are dropped,
    since they no longer match the vertices).

    Returns
    -------
    scene, meshes : the new scene (primitive parameters changed) and its meshes.
    """
    import trimesh.remesh

    from cg4render.geometry.mesh import Mesh, flipped
    from cg4render.geometry.primitives import make_primitive

    objects, out = [], []
    for obj, mesh in zip(scene.objects, meshes):
        params = dict(obj.params or {})
        if obj.primitive == "icosphere":
            params["subdivisions"] = level
        elif obj.primitive == "cylinder":
            params["sections"] = int(params["sections"]) * 2 ** level
        elif obj.primitive == "torus":
            params["major_sections"] = int(params["major_sections"]) * 2 ** level
            params["minor_sections"] = int(params["minor_sections"]) * 2 ** level
        if obj.primitive in ("icosphere", "cylinder", "torus"):
            obj = dataclasses.replace(obj, params=params)
            mesh = make_primitive(obj.primitive, params)
            if obj.flip_winding:
                mesh = flipped(mesh)
        elif level > 0:
            v, f = mesh.vertices, mesh.faces
            if obj.primitive in ("plane", "cube"):
                for _ in range(level):
                    v, f = trimesh.remesh.subdivide(v, f)
            else:
                v, f = trimesh.remesh.subdivide_loop(v, f, iterations=level)
            mesh = Mesh(np.asarray(v, np.float64), np.asarray(f, np.int64), None)
        objects.append(obj)
        out.append(mesh)
    return dataclasses.replace(scene, objects=tuple(objects)), out
