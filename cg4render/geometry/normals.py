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

from cg4render.geometry.mesh import shared_position_groups
from cg4render.geometry.vector import unit
from cg4render.kernels import kernel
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
    position = shared_position_groups(vertices)            # (v,), None: all distinct
    compiled = kernel("normals", face_n)
    if compiled is not None and 0 < 3 * len(faces) < 2 ** 31 and len(vertices) < 2 ** 31:
        return compiled_crease_normals(compiled, len(vertices), faces, position, face_n,
                                       crease_angle)
    if position is None:
        position = np.arange(len(vertices), dtype=np.int64)
    corner_position = position[faces]                                 # (f, 3)
    group = corner_groups(corner_position, face_n, crease_angle)      # (3f,) ids
    n_groups = int(group.max()) + 1 if len(group) else 0
    summed = np.zeros((n_groups, 3), dtype=face_n.dtype)
    for axis in range(3):  # sum N_i per group, in corner order (the plain average's order)
        summed[:, axis] = np.bincount(group, weights=np.repeat(face_n[:, axis], 3),
                                      minlength=n_groups)
    group_n = unit(summed)                                            # (g, 3)
    corner_vertex = faces.reshape(-1)                                 # (3f,)
    vertex_group = np.zeros(len(vertices), np.int64)
    vertex_group[corner_vertex] = group
    if np.array_equal(vertex_group[corner_vertex], group):            # nothing to split
        normals = np.take(group_n, vertex_group, axis=0)              # (v, 3)
        used = np.zeros(len(vertices), bool)
        used[corner_vertex] = True
        normals[~used] = 0.0
        return ShadingNormals(normals, faces, np.arange(len(vertices), dtype=np.int64))
    return split_vertices(corner_vertex, group, group_n)


def split_vertices(corner_vertex: np.ndarray, group: np.ndarray,
                   group_n: np.ndarray) -> ShadingNormals:
    """One new vertex per (mesh vertex, group) pair, in vertex order, then group order.

    corner_vertex, group : (3f,) int64 mesh vertex and smoothing group of each corner;
    group_n : (g, 3) the groups' unit normals.
    """
    n_groups = len(group_n)
    key = corner_vertex * n_groups + group
    unique_key, row = unique_inverse(key)
    return ShadingNormals(group_n[unique_key % n_groups], row.reshape(-1, 3).astype(np.int64),
                          (unique_key // n_groups).astype(np.int64))


def compiled_crease_normals(compiled, n_vertices: int, faces: np.ndarray,
                            vertex_position: np.ndarray | None, face_n: np.ndarray,
                            crease_angle: float) -> ShadingNormals:
    """crease_normals by the compiled kernel `normals`, the same bytes: the corners are
    listed by welded position and grouped position by position.

    Its groups are numbered by position, then by lowest corner (corner_groups numbers
    them by lowest corner): the two orders agree on the groups of any one vertex, the
    only order the result keeps.
    vertex_position : (v,) int64 the welded position of each vertex
    (shared_position_groups), or None where every vertex is its own.
    """
    corner_position = faces if vertex_position is None else vertex_position[faces]
    position = np.ascontiguousarray(corner_position).reshape(-1)       # (3f,)
    corner_vertex = np.ascontiguousarray(faces).reshape(-1)
    n = len(position)
    face_n = np.ascontiguousarray(face_n)
    start = np.empty(int(position.max()) + 2, np.int64)
    order = np.empty(n, np.int32)                       # the corners by position
    most = compiled.position_corners(position, start, order)
    # room for two groups per position (more only where many vertices split)
    group_n = np.empty((2 * len(start) + 64, 3), face_n.dtype)
    while True:
        grouped = kernel_corner_groups(compiled, start, order, position, corner_vertex,
                                       face_n, crease_angle, n_vertices, most, group_n)
        n_groups, split, row_group, vertex_group, vertex_n, vertex_split = grouped
        if not split:
            return ShadingNormals(vertex_n, faces, np.arange(n_vertices, dtype=np.int64))
        if n_groups <= len(group_n):
            break
        group_n = np.empty((n_groups, 3), face_n.dtype)         # once more, with room
    return numbered_split(compiled, start, order, corner_vertex, row_group, group_n,
                          vertex_group, vertex_n, vertex_split, vertex_position, most)


def kernel_corner_groups(compiled, start, order, position, corner_vertex, face_n,
                         crease_angle: float, n_vertices: int, most: int, group_n):
    """One call of the kernel's corner_groups, its scratch and outputs made here.

    start, order : the corners by position (position_corners, `most` at one position at
    most); position, corner_vertex : (3f,); face_n : (f, 3); group_n : (capacity, 3),
    out. Returns (number of groups, whether a vertex splits, row_group (3f,) int32,
    vertex_group (v,) int64, vertex_n (v, 3), vertex_split (v,) uint8).
    """
    row_group = np.empty(len(position), np.int32)
    vertex_group = np.full(n_vertices, -1, np.int64)
    vertex_n = np.zeros((n_vertices, 3), face_n.dtype)
    vertex_split = np.zeros(n_vertices, np.uint8)
    n_groups, split = compiled.corner_groups(
        start, order, position, corner_vertex, face_n, smooth_cosine(crease_angle),
        np.empty((most + 1) * compiled.CORNER_BYTES, np.uint8),
        np.empty(6 * most + 1, np.int64), np.empty(most + 1, np.int64),
        np.empty((most + 1, 3)), np.empty((most + 1, 3), face_n.dtype), row_group,
        group_n, vertex_group, vertex_n, vertex_split)
    return n_groups, split, row_group, vertex_group, vertex_n, vertex_split


def numbered_split(compiled, start, order, corner_vertex, row_group, group_n, vertex_group,
                   vertex_n, vertex_split, vertex_position, most) -> ShadingNormals:
    """split_vertices' numbering (one new vertex per (vertex, group) pair, in vertex
    order, then group order) from corner_groups' results.

    A vertex with one group, at a position with no vertex to split (almost all of them),
    gets one new vertex with its group's normal (vertex_n), and its corners that row, in
    one pass over the vertices and one over the corners (the kernel's plain_vertices).
    The kernel's split_vertices numbers only the positions of the vertices to split
    (vertex_split), which are few: along the creases.
    """
    split_vertex = np.flatnonzero(vertex_split)
    if vertex_position is None:             # each vertex its own position
        at, at_split = split_vertex, vertex_split
    else:
        at = np.unique(vertex_position[split_vertex])
        position_split = np.zeros(int(vertex_position.max()) + 1, np.uint8)
        position_split[at] = 1
        at_split = position_split[vertex_position]              # (v,) the kernel's
    row_start = np.zeros(len(vertex_group) + 1, np.int64)
    pairs, none = np.empty(3 * most + 3, np.int64), np.empty(0, np.int64)
    counting = np.empty((0, 3), group_n.dtype)
    compiled.split_vertices(start, order, corner_vertex, row_group, group_n, pairs, at,
                            row_start, counting, none, none)
    n_rows = compiled.plain_vertices(vertex_group, at_split, row_start, vertex_n,
                                     corner_vertex, counting, none, none)
    normals, vertex = np.empty((n_rows, 3), group_n.dtype), np.empty(n_rows, np.int64)
    corners = np.empty(len(corner_vertex), np.int64)
    compiled.plain_vertices(vertex_group, at_split, row_start, vertex_n, corner_vertex,
                            normals, corners, vertex)
    compiled.split_vertices(start, order, corner_vertex, row_group, group_n, pairs, at,
                            row_start, normals, corners, vertex)
    return ShadingNormals(normals, corners.reshape(-1, 3), vertex)


def smooth_cosine(crease_angle: float) -> float:
    """The least N_1 . N_2 of two faces smooth across their edge: cos(angle), less a
    rounding margin."""
    return float(np.cos(np.radians(crease_angle)) - 1e-12)


def unique_inverse(key: np.ndarray):
    """np.unique(key, return_inverse=True) of (n,) non-negative int64 keys: the sorted
    distinct keys and each key's rank among them. With key and index packed into one
    int64 it is one sort of values (several times faster than numpy's argsort)."""
    n = len(key)
    index_bits = max(n - 1, 1).bit_length()
    if n == 0 or int(key.max()).bit_length() + index_bits > 63:
        unique, inverse = np.unique(key, return_inverse=True)
        return unique, inverse.reshape(-1)
    packed = np.sort((key << index_bits) | np.arange(n))
    ranked = packed >> index_bits                                     # (n,) keys, sorted
    new = np.empty(n, bool)
    new[0] = True
    np.not_equal(ranked[1:], ranked[:-1], out=new[1:])
    inverse = np.empty(n, np.int64)
    inverse[packed & ((1 << index_bits) - 1)] = np.cumsum(new) - 1
    return ranked[new], inverse


def corner_groups(corner_position: np.ndarray, face_n: np.ndarray,
                  crease_angle: float) -> np.ndarray:
    """(3f,) int64 smoothing-group id of each face corner, numbered 0..g-1.

    Corners at one position are joined when their faces share an edge there whose
    dihedral angle acos(N_1 . N_2) is at most `crease_angle`. Groups are numbered in the
    order of their lowest corner index.

    corner_position : (f, 3) int, the welded position of each corner; face_n : (f, 3).
    """
    n_corners = corner_position.size
    twins = twin_slots(corner_position)     # a closed mesh wound alike: its fans are walks
    e1, e2 = smooth_edges(*(shared_edges(corner_position) if twins is None else twins),
                          face_n, crease_angle)
    if twins is not None or fans_are_walks(corner_position, e1, e2):
        label = fan_labels(corner_position, e1, e2)
    else:
        a, b = joined_corners(corner_position, e1, e2)
        label = connected_labels(n_corners, a, b)
    # a component's label is its lowest corner (a root, label[c] == c); rank the roots
    root = label == np.arange(n_corners, dtype=label.dtype)
    rank = np.cumsum(root, dtype=np.int64)
    rank -= 1
    return np.take(rank, label)


def edge_slots(corner_position: np.ndarray):
    """(3f,) int64 welded endpoints (p, q) of every edge slot s = 3 face + k, which runs
    from corner k to corner k + 1 (mod 3) of its face."""
    p = corner_position.reshape(-1)
    q = np.empty_like(p)
    q[:-1] = p[1:]          # corner k + 1 of the same face, and for k = 2 ...
    q[2::3] = p[0::3]       # ... corner 0
    return p, q


def next_corner(slot: np.ndarray) -> np.ndarray:
    """The corner an edge slot runs to: corner k + 1 (mod 3) of the same face."""
    one, minus_two = slot.dtype.type(1), slot.dtype.type(-2)
    return slot + np.where(slot % 3 == 2, minus_two, one)


def shared_edges(corner_position: np.ndarray):
    """(e1, e2) int64 slot pairs of faces that share an edge, e1 < e2, in sorted order.

    An edge is the unordered pair of welded positions of two consecutive corners; slots
    are sorted by (lower, higher) position, ties by slot, and neighbours in that order
    with equal keys are paired (k faces on one edge: k - 1 pairs, a chain). Collapsed
    edges (both ends at one position) pair with nothing.
    """
    p, q = edge_slots(corner_position)
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    slot = np.arange(len(p))
    collapsed = lo == hi
    if collapsed.any():
        slot = np.flatnonzero(~collapsed)
        lo, hi = np.take(lo, slot), np.take(hi, slot)
    n_positions = int(hi.max()) + 1 if len(hi) else 1
    position_bits = (n_positions - 1).bit_length()
    slot_bits = max(len(p) - 1, 1).bit_length()
    if 2 * position_bits + slot_bits <= 63:
        # one sort of packed (lo, hi, slot) keys: the order of a stable sort by (lo, hi)
        key = lo * n_positions + hi
        packed = np.sort((key << slot_bits) | slot)
        key, slot = packed >> slot_bits, packed & ((1 << slot_bits) - 1)
    else:
        order = np.lexsort((hi, lo))
        key, slot = lo[order] * n_positions + hi[order], slot[order]
    same = np.flatnonzero(key[1:] == key[:-1])
    return slot[same], slot[same + 1]


def twin_slots(corner_position: np.ndarray):
    """(e1, e2) int64 slot pairs of a closed mesh wound alike, or None for any other.

    Where every edge joins exactly two faces that run along it in opposite directions,
    each slot p -> q with p < q has one twin q -> p: the slots running up, sorted by
    (p, q), and those running down, sorted by (q, p), list the same keys once each, and
    pair index by index. Two sorts of half the slots, against shared_edges' one sort of
    all of them and the walk test; the pairs are shared_edges' (each pair's slots may
    come in the other order, which neither smooth_edges nor fan_labels tells apart).
    """
    p, q = edge_slots(corner_position)
    n = len(p)
    up, down = np.flatnonzero(p < q), np.flatnonzero(p > q)
    if n == 0 or 2 * len(up) != n or len(down) != len(up):   # collapsed, or unmatched
        return None
    n_positions = int(corner_position.max()) + 1
    position_bits = (n_positions - 1).bit_length()
    slot_bits = (n - 1).bit_length()
    if 2 * position_bits + slot_bits > 63:
        return None

    def sorted_keys(first, second, slot):
        """Packed (first, second, slot) keys, sorted: by edge, then slot (in place,
        every temporary of 3f / 2 values made once)."""
        key = np.take(first, slot)
        key *= n_positions
        key += np.take(second, slot)
        key <<= slot_bits
        key |= slot
        key.sort()
        return key

    up_key, down_key = sorted_keys(p, q, up), sorted_keys(q, p, down)
    edge = up_key >> slot_bits
    if not np.array_equal(edge, down_key >> slot_bits) or np.any(edge[1:] == edge[:-1]):
        return None
    mask = (1 << slot_bits) - 1
    return up_key & mask, down_key & mask


def smooth_edges(e1: np.ndarray, e2: np.ndarray, face_n: np.ndarray, crease_angle: float):
    """The slot pairs (e1, e2) whose faces' normals are within `crease_angle` degrees:
    N_1 . N_2 >= cos(angle); a zero (degenerate) normal is smooth with any face."""
    f1, f2 = e1 // 3, e2 // 3
    n1 = np.take(face_n, f1, axis=0).astype(np.float64, copy=False)
    n2 = np.take(face_n, f2, axis=0).astype(np.float64, copy=False)
    cos = np.einsum("si,si->s", n1, n2)
    smooth = cos >= smooth_cosine(crease_angle)
    if smooth.all():
        return e1, e2
    degenerate = (face_n[:, 0] == 0) & (face_n[:, 1] == 0) & (face_n[:, 2] == 0)  # (f,)
    if degenerate.any():
        smooth |= np.take(degenerate, f1)
        smooth |= np.take(degenerate, f2)
    return e1[smooth], e2[smooth]


def joined_corners(corner_position: np.ndarray, e1: np.ndarray, e2: np.ndarray):
    """(a, b) int64 corner pairs to join: for each slot pair, the corners at either end."""
    p, q = edge_slots(corner_position)
    first1, second1 = e1, next_corner(e1)
    first2, second2 = e2, next_corner(e2)
    lo1 = p[e1] < q[e1]
    lo2 = p[e2] < q[e2]
    at_lo1, at_hi1 = np.where(lo1, first1, second1), np.where(lo1, second1, first1)
    at_lo2, at_hi2 = np.where(lo2, first2, second2), np.where(lo2, second2, first2)
    return np.concatenate([at_lo1, at_hi1]), np.concatenate([at_lo2, at_hi2])


def fans_are_walks(corner_position: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> bool:
    """True when the corner graph is a set of walks around positions (see fan_labels):
    no slot is paired twice (no edge of three faces or more) and paired slots run in
    opposite directions (neighbouring faces wound the same way)."""
    if len(e1) and (np.any(e1[1:] == e2[:-1])):   # a slot paired with both neighbours
        return False
    runs_up = np.less(*edge_slots(corner_position))                   # (3f,) p < q
    return bool(np.all(np.take(runs_up, e1) != np.take(runs_up, e2)))


def fan_labels(corner_position: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """(3f,) lowest corner index of each corner's component, for graphs that are walks
    (int32, int64 from 2^31 corners on).

    Where each slot is paired once and neighbours are wound alike, a corner's two edges
    through its position (the slot leaving it, the slot arriving at it) each lead to at
    most one corner at the same position: leaving corner `first(e1)` across e1 arrives
    at `second(e2)`, and the other way round. So every component is a path or a cycle
    (the fan of faces around a position, cut at sharp edges), and `forward` steps along
    it. Pointer doubling (forward := forward[forward], and the same backwards) takes the
    minimum over 2^k steps either way after k rounds: ceil(log2(L)) rounds for walks of
    at most L corners, and L is at most the number of corners at one position.
    """
    n = corner_position.size
    index = np.int32 if n < 2 ** 31 else np.int64
    e1, e2 = e1.astype(index, copy=False), e2.astype(index, copy=False)
    forward = np.arange(n, dtype=index)
    forward[e1], forward[e2] = next_corner(e2), next_corner(e1)
    # every slot paired (a closed mesh without sharp edges): all walks are cycles, and
    # steps forward alone reach every corner of one
    steps = [forward]
    if 2 * len(e1) < n:
        backward = np.arange(n, dtype=index)
        backward[next_corner(e2)], backward[next_corner(e1)] = e1, e2
        steps.append(backward)
    longest = int(np.bincount(corner_position.reshape(-1)).max()) if n else 1
    rounds = max(longest - 1, 0).bit_length()
    label = np.arange(n, dtype=index)
    for r in range(rounds):
        for step in steps:     # the first round's label[step] is step itself
            np.minimum(label, np.take(label, step) if r else step, out=label)
        if r + 1 < rounds:
            steps = [np.take(step, step) for step in steps]
    return label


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
        local = faces[f0:f1] - v0 if v0 else faces[f0:f1]    # the first object: a view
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
