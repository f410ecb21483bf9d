"""Built-in test meshes, centred at the origin, with outward counter-clockwise faces.

Primitives with true edges carry their own vertex normals, so the edges are sharp by
construction whatever the crease angle: the plane's are +y, the cube's are its face
normals, the cylinder's are radial on the side and axial on the caps. The icosphere and
the torus approximate smooth surfaces and leave their normals to the crease angle.
"""

from __future__ import annotations

import signal

import numpy as np

from cg4render.geometry.meshdata import Mesh


def trimesh_creation():
    """trimesh.creation, imported with SIGINT held back until the import is done.

    trimesh guards its optional imports with `except BaseException`, which would swallow
    a Ctrl-C (or a SIGINT from a test) that arrives during the import: held back, it is
    delivered as KeyboardInterrupt right after.
    """
    block = getattr(signal, "pthread_sigmask", None)
    if block is None:
        import trimesh.creation as tc

        return tc
    old = block(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        import trimesh.creation as tc
    finally:
        block(signal.SIG_SETMASK, old)
    return tc


def make_primitive(name: str, params: dict) -> Mesh:
    """The primitive `name` (one of scene.PRIMITIVES) built from its parameters; all but
    the plane by trimesh (imported on first use: it takes longer than a small render)."""
    if name == "plane":
        return plane(params["size"], int(params.get("subdivisions", 0)))
    tc = trimesh_creation()
    if name == "cube":
        return flat_shaded(tc.box(extents=[params["size"]] * 3))
    if name == "cylinder":
        return cylinder(params["radius"], params["height"], int(params["sections"]))
    # trimesh builds at unit scale, then we scale: its vertex merging (tolerance 1e-8) and
    # its sphere's normalisation would collapse a primitive a few micrometres across
    if name == "icosphere":
        m, scale = tc.icosphere(subdivisions=params["subdivisions"]), params["radius"]
    elif name == "torus":
        scale = params["major_radius"]
        m = tc.torus(major_radius=1.0, minor_radius=params["minor_radius"] / scale,
                     major_sections=params["major_sections"],
                     minor_sections=params["minor_sections"])
    else:  # the scene loader only lets known names through
        raise ValueError(f"unknown primitive {name!r}")
    return Mesh(np.asarray(m.vertices, np.float64) * scale, np.asarray(m.faces, np.int64))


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


def flat_shaded(m) -> Mesh:
    """A trimesh with its vertices unwelded: each face corner its own vertex and the face's
    normal, so every edge is sharp. Faces keep their rows."""
    faces = np.asarray(m.faces, np.int64)
    vertices = np.asarray(m.vertices, np.float64)[faces].reshape(-1, 3)   # (3f, 3)
    normals = np.repeat(np.asarray(m.face_normals, np.float64), 3, axis=0)
    return Mesh(vertices, np.arange(3 * len(faces), dtype=np.int64).reshape(-1, 3), normals)


def cylinder(radius: float, height: float, sections: int) -> Mesh:
    """trimesh's cylinder along z, with radial normals (x, y, 0) / r on its side and
    (0, 0, +-1) on its caps, so the rims are sharp and the side is smooth."""
    m = flat_shaded(trimesh_creation().cylinder(radius=radius, height=height, sections=sections))
    side = np.abs(m.vertex_normals[:, 2]) < 0.5                          # (3f,) corners
    rim = m.vertices[side, :2]                                           # (s, 2), |rim| = r
    normals = m.vertex_normals.copy()
    normals[side] = np.column_stack([rim / np.linalg.norm(rim, axis=1, keepdims=True),
                                     np.zeros(len(rim))])
    return Mesh(m.vertices, m.faces, normals)
