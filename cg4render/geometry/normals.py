"""Vertex normals with a crease angle: smooth where faces meet gently, sharp where they do not.

At each position (coincident vertices welded), the faces around it fall into smoothing
groups: two faces that share an edge through the position are in one group when their
normals are within `crease_angle` degrees of each other, and groups are closed under that
relation (as in Blender's auto smooth and trimesh's `smooth_shaded`). Each group gets the
averaged normal N = sum N_i / |sum N_i| of its faces; a vertex whose corners fall into
several groups is split into one vertex per group. With no sharp edge anywhere the result
is the plain average over coincident positions, to the bit.

Everything is vectorised: edges are matched by one sort, groups are connected components
found by pointer jumping (O(log n) passes over the smooth edges), never a loop per vertex.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.geometry.mesh import coincident_groups
from cg4render.geometry.vector import unit
from cg4render.scene.model import DEFAULT_CREASE_ANGLE


@dataclass
class ShadingNormals:
    """Vertex normals that may split vertices along sharp edges.

    normals : (n, 3) unit normals (zero where the faces' normals cancel)
    corners : (f, 3) int64, for each face corner its row in `normals`
    vertex : (n,) int64, for each row of `normals` the mesh vertex it belongs to
    """

    normals: np.ndarray
    corners: np.ndarray
    vertex: np.ndarray


def crease_normals(vertices: np.ndarray, faces: np.ndarray, face_n: np.ndarray,
                   crease_angle: float = DEFAULT_CREASE_ANGLE) -> ShadingNormals:
    """Vertex normals averaged only across edges flatter than `crease_angle` degrees.

    vertices : (v, 3) float; faces : (f, 3) int; face_n : (f, 3) unit face normals, zero
    for degenerate faces (rounding, not geometry, sets their direction, so they count as
    smooth with every neighbour: they add nothing to a sum and take their neighbours').
    crease_angle : degrees in [0, 180]; 180 averages every face at a position (no edge is
    sharp), 0 keeps every face flat.

    Returns a ShadingNormals; where no vertex is split, `corners` is `faces` itself and
    `vertex` is arange(v).
    """
    faces = np.asarray(faces, np.int64)
    n_faces = len(faces)
    position = coincident_groups(vertices)                            # (v,)
    corner_position = position[faces]                                 # (f, 3)
    group = corner_groups(corner_position, face_n, crease_angle)      # (3f,) ids
    n_groups = int(group.max()) + 1 if n_faces else 0
    summed = np.zeros((n_groups, 3), dtype=face_n.dtype)
    for axis in range(3):  # sum N_i per group, in corner order (the plain average's order)
        summed[:, axis] = np.bincount(group, weights=np.repeat(face_n[:, axis], 3),
                                      minlength=n_groups)
    group_n = unit(summed)                                            # (g, 3)
    corner_vertex = faces.reshape(-1)                                 # (3f,)
    vertex_group = np.zeros(len(vertices), np.int64)
    vertex_group[corner_vertex] = group
    if np.array_equal(vertex_group[corner_vertex], group):            # nothing to split
        used = np.zeros(len(vertices), bool)
        used[corner_vertex] = True
        normals = np.where(used[:, None], group_n[vertex_group], 0.0).astype(face_n.dtype)
        return ShadingNormals(normals, faces, np.arange(len(vertices), dtype=np.int64))
    # one new vertex per (mesh vertex, group) pair, in vertex order
    key = corner_vertex * n_groups + group
    unique_key, row = np.unique(key, return_inverse=True)
    return ShadingNormals(group_n[unique_key % n_groups], row.reshape(-1, 3).astype(np.int64),
                          (unique_key // n_groups).astype(np.int64))


def corner_groups(corner_position: np.ndarray, face_n: np.ndarray,
                  crease_angle: float) -> np.ndarray:
    """(3f,) int64 smoothing-group id of each face corner, numbered 0..g-1.

    Corners at one position are joined when their faces share an edge there whose
    dihedral angle acos(N_1 . N_2) is at most `crease_angle`.

    corner_position : (f, 3) int, the welded position of each corner; face_n : (f, 3).
    """
    n_faces = len(corner_position)
    smooth_a, smooth_b = smooth_corner_pairs(corner_position, face_n, crease_angle)
    label = connected_labels(3 * n_faces, smooth_a, smooth_b)
    # a group is a component; corners at different positions are never joined
    _, group = np.unique(label, return_inverse=True)
    return group.reshape(-1).astype(np.int64)


def smooth_corner_pairs(corner_position: np.ndarray, face_n: np.ndarray,
                        crease_angle: float):
    """(a, b) int64 arrays of corner indices to join: both ends of every smooth edge.

    An edge is the unordered pair of welded positions of two consecutive corners; faces
    sharing it are found by sorting the edge keys (k faces on one edge: k - 1 pairs of
    neighbours in the sort, so non-manifold edges join their faces in a chain).
    """
    n_faces = len(corner_position)
    if n_faces == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    first = np.arange(n_faces)[:, None] * 3 + np.array([0, 1, 2])     # (f, 3) corner ids
    second = np.roll(first, -1, axis=1)                               # the edge's other end
    p, q = corner_position.reshape(-1), corner_position[:, [1, 2, 0]].reshape(-1)
    lo, hi = np.minimum(p, q), np.maximum(p, q)                       # (3f,) edge keys
    c_lo = np.where(p <= q, first.reshape(-1), second.reshape(-1))    # corner at lo
    c_hi = np.where(p <= q, second.reshape(-1), first.reshape(-1))    # corner at hi
    order = np.lexsort((hi, lo))
    same = (lo[order][1:] == lo[order][:-1]) & (hi[order][1:] == hi[order][:-1])
    same &= lo[order][1:] != hi[order][1:]                            # not a collapsed edge
    e1, e2 = order[:-1][same], order[1:][same]                        # (s,) edge slots
    f1, f2 = e1 // 3, e2 // 3
    cos = np.einsum("si,si->s", face_n[f1].astype(np.float64), face_n[f2].astype(np.float64))
    # within the angle: N_1 . N_2 >= cos(angle); a zero (degenerate) normal joins any face
    smooth = (cos >= np.cos(np.radians(crease_angle)) - 1e-12) | \
        ~np.any(face_n[f1] != 0, axis=1) | ~np.any(face_n[f2] != 0, axis=1)
    e1, e2 = e1[smooth], e2[smooth]
    return np.concatenate([c_lo[e1], c_hi[e1]]), np.concatenate([c_lo[e2], c_hi[e2]])


def connected_labels(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) int64 component label of each node of the graph with edges (a[i], b[i]).

    Label propagation with pointer jumping (hook each root to the smallest root it
    touches, then compress paths): each pass at least halves the rounds still needed,
    so a fan of 4096 faces around a cylinder's cap centre takes about a dozen passes.
    """
    label = np.arange(n, dtype=np.int64)
    while len(a):
        la, lb = label[a], label[b]
        apart = la != lb
        if not apart.any():
            break
        lo, hi = np.minimum(la[apart], lb[apart]), np.maximum(la[apart], lb[apart])
        np.minimum.at(label, hi, lo)                 # hook: a root points to a smaller root
        while True:                                  # compress: point at the root
            jumped = label[label]
            if np.array_equal(jumped, label):
                break
            label = jumped
        keep = label[a] != label[b]
        a, b = a[keep], b[keep]
    return label


def joined_shading_normals(positions: np.ndarray, faces: np.ndarray, face_n: np.ndarray,
                           vertex_start, face_start, crease_angles,
                           given) -> ShadingNormals:
    """The ShadingNormals of several objects joined into one mesh.

    Each object's normals are its own: `given[k]` (the file's or the primitive's, (v_k, 3))
    where not None, else crease_normals over its faces with `crease_angles[k]`.

    positions : (v, 3); faces : (f, 3) into positions; face_n : (f, 3) unit face normals;
    vertex_start, face_start : (k + 1,) int offsets of each object's rows.
    """
    parts = []
    for k, normals in enumerate(given):
        v0, v1, f0, f1 = vertex_start[k], vertex_start[k + 1], face_start[k], face_start[k + 1]
        local = faces[f0:f1] - v0
        if normals is None:
            parts.append(crease_normals(positions[v0:v1], local, face_n[f0:f1],
                                        crease_angles[k]))
        else:
            parts.append(ShadingNormals(normals, local, np.arange(v1 - v0, dtype=np.int64)))
    if len(parts) == 1:
        return parts[0]
    rows = np.cumsum([0] + [len(p.normals) for p in parts])
    return ShadingNormals(
        np.concatenate([p.normals for p in parts]),
        np.concatenate([p.corners + rows[k] for k, p in enumerate(parts)]),
        np.concatenate([p.vertex + vertex_start[k] for k, p in enumerate(parts)]))
