"""Subdivision of a scene's meshes to a level: primitives re-tessellated, mesh files Loop-subdivided.

Loop subdivision (Loop 1987) runs on the mesh as the renderer sees it: coincident
vertices welded into one (a file's patch seams are one surface, as the vertex normals
treat them), so a seam is subdivided as surface, not as two borders.
"""

from __future__ import annotations

import dataclasses

import numpy as np


def subdivided(scene, meshes, level: int):
    """The scene at sweep level `level` (absolute, not relative to the file).

    icosphere: subdivisions = level; cylinder and torus: sections x 2^level; plane and
    cube: `level` midpoint subdivisions (flat faces keep their shape); mesh files:
    `level` Loop subdivisions of the welded mesh (`loop_subdivide`; level 0 is the file;
    the file's normals are dropped, since they no longer match the vertices).

    Returns
    -------
    scene, meshes : the new scene (primitive parameters changed) and its meshes.
    """
    from cg4render.geometry.mesh import Mesh, flipped
    from cg4render.geometry.primitives import make_primitive
    from cg4render.geometry.solids import subdivided as midpoint_subdivided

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
                    v, f = midpoint_subdivided(v, f)
            else:
                v, f = welded(v, f)
                for _ in range(level):
                    v, f = loop_subdivide(v, f)
            mesh = Mesh(np.asarray(v, np.float64), np.asarray(f, np.int64), None)
        objects.append(obj)
        out.append(mesh)
    return dataclasses.replace(scene, objects=tuple(objects)), out


def welded(vertices: np.ndarray, faces: np.ndarray):
    """The mesh with coincident vertices merged and the faces that collapse dropped.

    vertices : (v, 3) float; faces : (f, 3) int.
    Returns (u, 3) vertices (each group's first, in file order) and (g, 3) int64 faces
    with three distinct corners.
    """
    from cg4render.geometry.mesh import coincident_groups

    group = coincident_groups(np.asarray(vertices))
    _, first, index = np.unique(group, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")          # keep the file's vertex order
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    f = rank[index.reshape(-1)][np.asarray(faces)]
    distinct = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])
    return np.asarray(vertices, np.float64)[first[order]], f[distinct].astype(np.int64)


def loop_subdivide(vertices: np.ndarray, faces: np.ndarray):
    """One step of Loop subdivision: every triangle into four, every vertex smoothed.

    vertices : (v, 3) float64; faces : (f, 3) int64.
    Returns (v + e, 3) vertices (the v moved "even" vertices, then one "odd" vertex per
    edge e) and (4 f, 3) faces. Masks (Loop 1987):

    - odd, interior edge (two faces): 3/8 (a + b) + 1/8 (c + d), c and d opposite;
      boundary edge (one face, or a non-manifold one of three or more): (a + b) / 2;
    - even, interior vertex of valence n: (1 - n beta) v + beta sum(neighbours), with
      beta = (5/8 - (3/8 + 1/4 cos(2 pi / n))^2) / n; on a boundary (two boundary
      edges): 3/4 v + 1/8 (b0 + b1), b0 and b1 its neighbours along the boundary; any
      other vertex on a boundary edge (where boundaries meet) stays where it is.
    """
    n_v = len(vertices)
    corner = np.asarray(faces, np.int64)
    # (f, 3, 2) the face's edges (0 1), (1 2), (2 0), opposite corners 2, 0, 1
    edge_of_face = corner[:, [[0, 1], [1, 2], [2, 0]]]
    opposite = corner[:, [2, 0, 1]].reshape(-1)
    ends = np.sort(edge_of_face.reshape(-1, 2), axis=1)
    edges, edge_id, uses = np.unique(ends[:, 0] * n_v + ends[:, 1], return_inverse=True,
                                     return_counts=True)
    edge_id = edge_id.reshape(-1)
    a, b = edges // n_v, edges % n_v                               # (e,) edge ends
    interior = uses == 2

    def summed(index, values, size):                               # (size, 3) sums
        return np.stack([np.bincount(index, values[:, c], minlength=size)
                         for c in range(3)], axis=1)

    opposite_sum = summed(edge_id, vertices[opposite], len(edges))
    odd = 0.5 * (vertices[a] + vertices[b])
    odd[interior] = 0.375 * (vertices[a[interior]] + vertices[b[interior]]) \
        + 0.125 * opposite_sum[interior]

    both = np.concatenate([a, b])                                  # each edge at both ends
    other = np.concatenate([b, a])
    valence = np.bincount(both, minlength=n_v)
    ring = summed(both, vertices[other], n_v)
    edge_on_boundary = np.concatenate([~interior, ~interior])
    boundary_edges = np.bincount(both[edge_on_boundary], minlength=n_v)
    boundary_ring = summed(both[edge_on_boundary], vertices[other[edge_on_boundary]], n_v)
    n = np.maximum(valence, 1)[:, None]
    beta = (0.625 - (0.375 + 0.25 * np.cos(2.0 * np.pi / n)) ** 2) / n
    even = (1.0 - n * beta) * vertices + beta * ring
    on_boundary = boundary_edges == 2
    even[on_boundary] = 0.75 * vertices[on_boundary] + 0.125 * boundary_ring[on_boundary]
    fixed = ((boundary_edges > 0) & ~on_boundary) | (valence == 0)
    even[fixed] = vertices[fixed]

    mid = n_v + edge_id.reshape(-1, 3)                             # (f, 3) odd of 01 12 20
    c0, c1, c2 = corner[:, 0], corner[:, 1], corner[:, 2]
    m01, m12, m20 = mid[:, 0], mid[:, 1], mid[:, 2]
    new_faces = np.stack([np.stack([c0, m01, m20], 1), np.stack([m01, c1, m12], 1),
                          np.stack([m20, m12, c2], 1), np.stack([m01, m12, m20], 1)], 1)
    return np.concatenate([even, odd]), new_faces.reshape(-1, 3)
