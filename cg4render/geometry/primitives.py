"""Built-in test meshes, centred at the origin, with outward counter-clockwise faces.

Primitives with true edges carry their own vertex normals, so the edges are sharp by
construction whatever the crease angle: the plane's are +y, the cube's are its face
normals, the cylinder's are radial on the side and axial on the caps. The icosphere and
the torus approximate smooth surfaces and leave their normals to the crease angle.
"""

from __future__ import annotations

import numpy as np

from cg4render.geometry import solids
from cg4render.geometry.meshdata import Mesh


def make_primitive(name: str, params: dict) -> Mesh:
    """The primitive `name` (one of scene.PRIMITIVES) built from its parameters (by
    cg4render.geometry.solids: trimesh's constructions, bit for bit, without its import)."""
    if name == "plane":
        return plane(params["size"], int(params.get("subdivisions", 0)))
    if name == "cube":
        return flat_shaded(*solids.cube(params["size"]))
    if name == "cylinder":
        return cylinder(params["radius"], params["height"], int(params["sections"]))
    # built at unit scale, then scaled: the vertex merging (to 1e-8) and the sphere's
    # normalisation would collapse a primitive a few micrometres across
    if name == "icosphere":
        (vertices, faces), scale = solids.icosphere(int(params["subdivisions"])), params["radius"]
    elif name == "torus":
        scale = params["major_radius"]
        vertices, faces = solids.torus(1.0, params["minor_radius"] / scale,
                                       int(params["major_sections"]),
                                       int(params["minor_sections"]))
    else:  # the scene loader only lets known names through
        raise ValueError(f"unknown primitive {name!r}")
    return Mesh(vertices * scale, faces)


def plane(size: float, subdivisions: int = 0) -> Mesh:
    """A square of side `size` in the xz plane, facing +y, cut into 2^s x 2^s quads.

    Each quad (a, b, c, d) = corners (i, j), (i+1, j), (i+1, j+1), (i, j+1) of the grid
    is split along a-c into (a, c, b) and (a, d, c): 2 * 4^s triangles.
    """
    n = 2 ** subdivisions
    s = size / 2.0
    t = np.linspace(-s, s, n + 1)
    z, x = np.meshgrid(t, t, indexing="ij")                     # (n+1, n+1), row j, column i
    vertices = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    a = (j * (n + 1) + i).ravel()
    b, c, d = a + 1, a + n + 2, a + n + 1
    faces = np.stack([np.stack([a, c, b], 1), np.stack([a, d, c], 1)], 1).reshape(-1, 3)
    normals = np.tile([0.0, 1.0, 0.0], (len(vertices), 1))
    return Mesh(vertices, faces.astype(np.int64), normals)


def flat_shaded(vertices: np.ndarray, faces: np.ndarray, face_normals: np.ndarray) -> Mesh:
    """The mesh with its vertices unwelded: each face corner its own vertex and the face's
    normal, so every edge is sharp. Faces keep their rows.

    vertices (v, 3), faces (f, 3), face_normals (f, 3) -> a Mesh of 3f vertices.
    """
    corners = vertices[faces].reshape(-1, 3)                              # (3f, 3)
    normals = np.repeat(face_normals, 3, axis=0)
    return Mesh(corners, np.arange(3 * len(faces), dtype=np.int64).reshape(-1, 3), normals)


def cylinder(radius: float, height: float, sections: int) -> Mesh:
    """The cylinder along z, with radial normals (x, y, 0) / r on its side and
    (0, 0, +-1) on its caps, so the rims are sharp and the side is smooth."""
    vertices, faces = solids.cylinder(radius, height, sections)
    m = flat_shaded(vertices, faces, solids.face_normals(vertices, faces))
    side = np.abs(m.vertex_normals[:, 2]) < 0.5                          # (3f,) corners
    rim = m.vertices[side, :2]                                           # (s, 2), |rim| = r
    normals = m.vertex_normals.copy()
    normals[side] = np.column_stack([rim / np.linalg.norm(rim, axis=1, keepdims=True),
                                     np.zeros(len(rim))])
    return Mesh(m.vertices, m.faces, normals)
