"""Per-vertex and per-face passes over an indexed mesh, as plain loops: the bounding box,
the affine map, the clip-plane test, the bounding sphere's radius, the back-face test
and the terms of the signed volume.

The twins of np.min / np.max over the rows, geometry.mesh.apply_affine, the clip test of
pipeline.screen.visible_screen_triangles (clip.plane_distance), pipeline.camera.
frame_bounding_sphere's radius, pipeline.screen.front_faces and geometry.mesh.
signed_volume: the same formulas in the same operation order (vector.cross_rows,
vector.dot_rows3), reading the corners through the face indices instead of gathering
(f, 3) copies of them.
"""

# cython: language_level=3

from libc.math cimport isnan
from libc.stdint cimport int64_t

include "vector.pxi"


def bounding_box(const real[:, ::1] points, real[:, ::1] box):
    """box (2, 3) = the least and the greatest coordinate of the points (n >= 1, 3) on
    each axis. Returns False, leaving box unfinished, where numpy's own min / max must
    decide: a NaN, or a zero (whose sign bit np.min picks by its own order).

    One pass with the six bounds in registers; a NaN compares false with every bound,
    so it never enters one, and `unordered` records that it was seen."""
    cdef Py_ssize_t n = points.shape[0], j
    cdef real x, y, z, lo_x, lo_y, lo_z, hi_x, hi_y, hi_z
    cdef bint unordered = False
    with nogil:
        lo_x = hi_x = points[0, 0]
        lo_y = hi_y = points[0, 1]
        lo_z = hi_z = points[0, 2]
        for j in range(n):
            x, y, z = points[j, 0], points[j, 1], points[j, 2]
            unordered = unordered | (x != x) | (y != y) | (z != z)
            if x < lo_x:
                lo_x = x
            if x > hi_x:
                hi_x = x
            if y < lo_y:
                lo_y = y
            if y > hi_y:
                hi_y = y
            if z < lo_z:
                lo_z = z
            if z > hi_z:
                hi_z = z
        box[0, 0], box[0, 1], box[0, 2] = lo_x, lo_y, lo_z
        box[1, 0], box[1, 1], box[1, 2] = hi_x, hi_y, hi_z
    return not (unordered or lo_x == 0 or lo_y == 0 or lo_z == 0 or
                hi_x == 0 or hi_y == 0 or hi_z == 0)


def apply_affine(const real[:, ::1] m, const real[:, ::1] points, real[:, ::1] out):
    """out (n, 4) = m (4, 4) applied to points (n, 3) as (x, y, z, 1), each row of m as
    x m_i0 + y m_i1 + z m_i2 + m_i3, added left to right (mesh.apply_affine). With out
    (n, 3), its first three columns only: an affine map's points, written straight to
    their rows of the joined positions (mesh.affine_points_into)."""
    cdef Py_ssize_t n = points.shape[0], j
    cdef real x, y, z
    cdef int i, columns = out.shape[1]
    with nogil:
        for j in range(n):
            x, y, z = points[j, 0], points[j, 1], points[j, 2]
            for i in range(columns):
                out[j, i] = x * m[i, 0] + y * m[i, 1] + z * m[i, 2] + m[i, 3]


def inside_planes(const real[:, ::1] clip, const real[:, ::1] planes,
                  const real[::1] offsets, unsigned char[::1] inside):
    """inside (n,) bool viewed as uint8, out: the clip-space points (n, 4) on the inner
    side of every plane, ((x p0 + y p1) + z p2 + w p3) + offset >= 0 (clip.plane_distance,
    every term computed, as 0 * inf is NaN)."""
    cdef Py_ssize_t n = clip.shape[0], m = planes.shape[0], j, i
    cdef bint keep
    with nogil:
        for j in range(n):
            keep = True
            for i in range(m):
                keep = keep & ((clip[j, 0] * planes[i, 0] + clip[j, 1] * planes[i, 1]
                                + clip[j, 2] * planes[i, 2] + clip[j, 3] * planes[i, 3]
                                + offsets[i]) >= 0)
            inside[j] = keep


def largest_squared_distance(const double[:, ::1] points, const double[::1] centre):
    """max over the points (n, 3) of |P - centre|^2, each summed x, y, z left to right
    (((points - centre) ** 2).sum(axis=1).max(): a NaN wins)."""
    cdef Py_ssize_t n = points.shape[0], j
    cdef double dx, dy, dz, d, best = -1.0
    with nogil:
        for j in range(n):
            dx = points[j, 0] - centre[0]
            dy = points[j, 1] - centre[1]
            dz = points[j, 2] - centre[2]
            d = (dx * dx + dy * dy) + dz * dz
            if d > best or isnan(d):
                best = d
                if isnan(d):
                    break
    return best


def front_faces(const real[:, ::1] positions, const int64_t[:, ::1] faces,
                const real[::1] eye, unsigned char[::1] front):
    """Back-face culling's test of every face (cull.front_facing), into front.

    positions : (v, 3); faces : (f, 3) int64; eye : (3,) in positions' dtype;
    front : (f,) bool viewed as uint8, out. With V = a - eye and N = (b - a) x (c - a), the face (a, b, c)
    is seen from its front when V . N < 0 (edge-on faces, V . N = 0, are not).
    """
    cdef Py_ssize_t n_faces = faces.shape[0], f
    cdef int64_t ia, ib, ic
    cdef real e1[3]
    cdef real e2[3]
    cdef real n[3]
    cdef real view[3]
    cdef int k
    with nogil:
        for f in range(n_faces):
            ia, ib, ic = faces[f, 0], faces[f, 1], faces[f, 2]
            face_edges(&positions[0, 0], ia, ib, ic, e1, e2)
            for k in range(3):
                view[k] = positions[ia, k] - eye[k]
            cross3(e1, e2, n)
            front[f] = dot3(view, n) < 0


def volume_terms(const double[:, ::1] positions, const int64_t[:, ::1] faces,
                 double[::1] out):
    """a . (b x c) of every face (a, b, c), into out (f,) (mesh.signed_volume's terms,
    whose np.sum / 6 is the volume)."""
    cdef Py_ssize_t n_faces = faces.shape[0], f
    cdef int64_t ia, ib, ic
    cdef double n[3]
    with nogil:
        for f in range(n_faces):
            ia, ib, ic = faces[f, 0], faces[f, 1], faces[f, 2]
            cross3(&positions[ib, 0], &positions[ic, 0], n)
            out[f] = dot3(&positions[ia, 0], n)
