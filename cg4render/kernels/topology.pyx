"""Whether a mesh is closed, as plain loops: one key per directed edge of the faces that
keep an area and three distinct welded corners, then the check of the sorted keys.

The twins of geometry.mesh.face_has_area and edges_paired (the same cross product in the
same operation order, vector.cross_rows; the same keys), reading the corners through the
face indices instead of gathering (f, 3, 3) copies of them. numpy sorts the keys between
the two.
"""

# cython: language_level=3

from libc.stdint cimport int64_t

include "vector.pxi"


def edge_keys(const int64_t[::1] position, const int64_t[:, ::1] faces,
              const double[:, ::1] vertices, int64_t n, int64_t[::1] keys):
    """Write 2 (lo n + hi) + [a < b] for each edge a -> b (lo, hi the smaller and larger
    welded id) of each kept face into keys (>= 3f,); returns how many were written.

    position : (v,) welded id (< n, with 2 n^2 within int64) of each vertex; faces :
    (f, 3); vertices : (v, 3). A face is kept where (b - a) x (c - a) has a component
    other than zero (NaN counts as one, as numpy's `!= 0` has it) and its three welded
    ids differ.
    """
    cdef Py_ssize_t n_faces = faces.shape[0], f, m = 0
    cdef int64_t ids[3]
    cdef int64_t a, b
    cdef double e1[3]
    cdef double e2[3]
    cdef double normal[3]
    cdef int k
    with nogil:
        for f in range(n_faces):
            for k in range(3):
                ids[k] = position[faces[f, k]]
            if ids[0] == ids[1] or ids[1] == ids[2] or ids[2] == ids[0]:
                continue
            face_edges(&vertices[0, 0], faces[f, 0], faces[f, 1], faces[f, 2], e1, e2)
            cross3(e1, e2, normal)
            if normal[0] == 0.0 and normal[1] == 0.0 and normal[2] == 0.0:
                continue
            for k in range(3):          # the edges a -> b, b -> c, c -> a
                a, b = ids[k], ids[(k + 1) % 3]
                keys[m] = 2 * (a * n + b if a < b else b * n + a) + (1 if a < b else 0)
                m += 1
    return m


def keys_paired(const int64_t[::1] keys):
    """Whether the sorted keys (m,) run in pairs (2k, 2k + 1), increasing: each undirected
    edge exactly twice, once each way (mesh.edges_paired)."""
    cdef Py_ssize_t m = keys.shape[0], j
    cdef bint paired = m % 2 == 0
    with nogil:
        j = 0
        while paired and j < m:
            if keys[j] & 1 or keys[j + 1] != keys[j] + 1 or (j and keys[j] <= keys[j - 1]):
                paired = False
            j += 2
    return paired
