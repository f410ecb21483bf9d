"""The cube, the icosphere and the solids of revolution (cylinder, torus), built by numpy.

They are built exactly as trimesh 5 builds them (`trimesh.creation.box`, `icosphere`,
`cylinder` and `torus`): the same corners in the same order, the same faces, the same
bits, so that scenes keep the triangles and the images they had while trimesh built
them, without trimesh's import (0.5-0.8 s, more than a small render) in every command
that draws a primitive. tests/test_solids.py compares every array with trimesh's over a
range of parameters.

Each step follows trimesh's rule, named where it is applied: subdivision takes the edge
midpoints in the order of the sorted edges (hi, lo); a solid of revolution drops the
profile's triangles of area <= MERGE (those on the axis) and then merges the corners
whose coordinates agree to MERGE_DIGITS decimals, first occurrence first; a face's
normal is the unit cross product (v1 - v0) x (v2 - v1), zero where its length is at
most UNIT_ZERO.
"""

from __future__ import annotations

import numpy as np

MERGE = 1e-8              # trimesh's tol.merge: smaller areas are degenerate
MERGE_DIGITS = 8          # ... and corners equal to 8 decimals are one vertex
UNIT_ZERO = 1e-13         # trimesh's TOL_ZERO: a shorter vector has no direction

# The unit cube [0, 1]^3 and the icosahedron inscribed in the unit sphere, as trimesh's
# resources/creation.json holds them (the same numbers, corners and face order).
CUBE_CORNERS = np.array([[0, 0, 0], [0, 0, 1], [0, 1, 0], [0, 1, 1], [1, 0, 0], [1, 0, 1],
                         [1, 1, 0], [1, 1, 1]], np.float64)
CUBE_FACES = np.array([[1, 3, 0], [4, 1, 0], [0, 3, 2], [2, 4, 0], [1, 7, 3], [5, 1, 4],
                       [5, 7, 1], [3, 7, 2], [6, 4, 2], [2, 7, 6], [6, 5, 4], [7, 5, 6]],
                      np.int64)
CUBE_FACE_NORMALS = np.array([[-1, 0, 0], [0, -1, 0], [-1, 0, 0], [0, 0, -1], [0, 0, 1],
                              [0, -1, 0], [0, 0, 1], [0, 1, 0], [0, 0, -1], [0, 1, 0],
                              [1, 0, 0], [1, 0, 0]], np.float64)
_A, _B = 0.5257311121191336, 0.85065080835204     # 1 / sqrt(1 + phi^2), phi / sqrt(...)
ICOSAHEDRON_CORNERS = np.array([
    [-_A, _B, 0.0], [_A, _B, 0.0], [-_A, -_B, 0.0], [_A, -_B, 0.0],
    [0.0, -_A, _B], [0.0, _A, _B], [0.0, -_A, -_B], [0.0, _A, -_B],
    [_B, 0.0, -_A], [_B, 0.0, _A], [-_B, 0.0, -_A], [-_B, 0.0, _A]], np.float64)
ICOSAHEDRON_FACES = np.array([
    [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
    [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
    [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], np.int64)


# ---------------------------------------------------------------------------------------
# Faces

def face_crosses(corners: np.ndarray) -> np.ndarray:
    """corners (f, 3, 3) -> (f, 3) cross products (v1 - v0) x (v2 - v1)."""
    edges = corners[:, 1:, :] - corners[:, :2, :]
    return np.cross(edges[:, 0], edges[:, 1])


def unit_rows(vectors: np.ndarray) -> tuple:
    """((k, 3) unit rows of the valid vectors, (n,) valid): a row is valid when its length
    exceeds UNIT_ZERO; scaled by the reciprocal of its length (trimesh's unitize)."""
    norm = np.sqrt(np.dot(vectors * vectors, [1.0] * vectors.shape[1]))
    valid = norm > UNIT_ZERO
    norm[valid] **= -1
    return (vectors * norm.reshape((-1, 1)))[valid], valid


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(f, 3) unit normals of the faces, (0, 0, 0) for those of no direction."""
    unit, valid = unit_rows(face_crosses(vertices[faces]))
    if valid.all():
        return unit
    padded = np.zeros((len(faces), 3), np.float64)
    padded[valid] = unit
    return padded


# ---------------------------------------------------------------------------------------
# The cube and the icosphere

def cube(size: float) -> tuple:
    """(vertices (8, 3), faces (12, 3), face normals (12, 3)) of the cube of side `size`
    centred at the origin. The table's axis normals are kept where the faces' own agree
    with them (np.allclose); a cube too small for its faces to have a direction gets the
    computed ones (zero)."""
    vertices = (CUBE_CORNERS - 0.5) * np.asarray([size] * 3, np.float64)
    own = face_normals(vertices, CUBE_FACES)
    normals = CUBE_FACE_NORMALS.copy() if np.allclose(own, CUBE_FACE_NORMALS) else own
    return vertices, CUBE_FACES.copy(), normals


def subdivided(vertices: np.ndarray, faces: np.ndarray) -> tuple:
    """Each face cut into four at its edge midpoints: (v + e, 3) vertices, (4f, 3) faces.

    The midpoints follow the vertices in the order of their edges (lo, hi) sorted by
    (hi, lo); face (a, b, c) with midpoints (ab, bc, ca) gives (a, ab, ca), (ab, b, bc),
    (ca, bc, c), (ab, bc, ca).
    """
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape((-1, 2)), axis=1)   # (3f, 2)
    key = (edges[:, 1] << 32) | edges[:, 0]                      # sorts by (hi, lo)
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    mid = vertices[edges[first]].mean(axis=1)
    m = inverse.reshape((-1, 3)) + len(vertices)                 # (f, 3): ab, bc, ca
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    new_faces = np.column_stack([a, m[:, 0], m[:, 2], m[:, 0], b, m[:, 1],
                                 m[:, 2], m[:, 1], c, m[:, 0], m[:, 1], m[:, 2]])
    return np.vstack((vertices, mid)), new_faces.reshape((-1, 3))


def onto_sphere(vertices: np.ndarray, radius: float = 1.0) -> np.ndarray:
    """The vertices moved along their directions to distance `radius` from the origin."""
    scalar = np.sqrt(np.dot(vertices ** 2, [1, 1, 1]))
    unit = vertices / scalar.reshape((-1, 1))
    return vertices + unit * (radius - scalar).reshape((-1, 1))


def icosphere(subdivisions: int) -> tuple:
    """(vertices (v, 3), faces (20 4^s, 3)) of the unit icosphere: the icosahedron cut
    `subdivisions` times, its vertices put back on the sphere after each cut."""
    vertices, faces = ICOSAHEDRON_CORNERS.copy(), ICOSAHEDRON_FACES.copy()
    for _ in range(subdivisions):
        vertices, faces = subdivided(vertices, faces)
        vertices = onto_sphere(vertices)
    if subdivisions <= 0:
        vertices = onto_sphere(vertices)
    return vertices, faces


# ---------------------------------------------------------------------------------------
# Solids of revolution

def revolved(profile: np.ndarray, sections: int) -> tuple:
    """(vertices, faces) of the closed surface swept by the profile (p, 2) of (radius,
    height) points about the z axis in `sections` steps, its equal corners merged.

    Slice j holds the profile turned by 2 pi j / sections; each pair of neighbouring
    profile points and slices makes two triangles, those of the first slice with area
    <= MERGE dropped (on the axis) and the same ones dropped in every slice.
    """
    profile = np.asarray(profile, np.float64)
    theta = np.linspace(0, np.pi * 2.0, sections + 1)
    points = np.column_stack((np.cos(theta), np.sin(theta)))               # (s + 1, 2)
    per = len(profile)
    radius, height = profile[:, 0], profile[:, 1]
    vertices = np.column_stack((np.tile(points, (1, per)).reshape((-1, 2))
                                * np.tile(radius, len(points)).reshape((-1, 1)),
                                np.tile(height, len(points))))
    vertices = vertices[:-per]                      # the last slice is the first again
    quad = np.array([0, per, 1, 1, per, per + 1])
    single = np.tile(quad, per - 1).reshape((-1, 3)) + \
        np.tile(np.arange(per - 1), (2, 1)).T.reshape((-1, 1))
    single = single[triangle_areas(vertices[single]) > MERGE]
    offset = np.tile(np.arange(sections) * per, (len(single), 1)).T.reshape((-1, 1))
    faces = (np.tile(single.ravel(), sections).reshape((-1, 3)) + offset) % len(vertices)
    return merged_corners(vertices, faces)


def triangle_areas(corners: np.ndarray) -> np.ndarray:
    """corners (f, 3, 3) -> (f,) areas, half the length of the cross product."""
    return np.sqrt((face_crosses(corners) ** 2).sum(axis=1)) / 2.0


def merged_corners(vertices: np.ndarray, faces: np.ndarray) -> tuple:
    """The used vertices (all of them when there is no face) whose coordinates agree to
    MERGE_DIGITS decimals made one, in the order of their first occurrence: (vertices
    (u, 3), faces reindexed)."""
    used = np.zeros(len(vertices), dtype=bool) if len(faces) else \
        np.ones(len(vertices), dtype=bool)
    used[faces] = True
    rounded = (vertices * (10 ** MERGE_DIGITS)).round().astype(np.int64)[used]
    _, first, inverse = np.unique(rounded, axis=0, return_index=True, return_inverse=True)
    order = first.argsort()                                  # first occurrence first
    index = np.zeros(len(vertices), dtype=np.int64)
    index[used] = order.argsort()[inverse.reshape(-1)]
    keep = np.nonzero(used)[0][first[order]]
    return vertices[keep], index[faces.reshape(-1)].reshape((-1, 3))


def cylinder(radius: float, height: float, sections: int) -> tuple:
    """(vertices, faces) of the closed cylinder about z: the profile from the axis out
    to the rim and up, at heights -height/2 and height/2."""
    half = abs(float(height)) / 2.0
    return revolved([[0, -half], [radius, -half], [radius, half], [0, half]], sections)


def torus(major_radius: float, minor_radius: float, major_sections: int,
          minor_sections: int) -> tuple:
    """(vertices, faces) of the torus about z: the circle of `minor_radius` centred at
    distance `major_radius` from the axis, in `minor_sections` steps, swept."""
    phi = np.linspace(0, 2 * np.pi, minor_sections + 1, endpoint=True)
    circle = np.column_stack((minor_radius * np.cos(phi), minor_radius * np.sin(phi))) \
        + [major_radius, 0]
    return revolved(circle, major_sections)
