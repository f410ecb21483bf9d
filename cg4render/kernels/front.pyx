# cython: language_level=3
"""The front end's two passes over an indexed mesh: every vertex to clip space, its clip
test and its projection; then every front face to a screen triangle (or to the clipper).

The twins of the unclipped path of `pipeline.screen.visible_screen_triangles`:
`geometry.mesh.apply_affine`, `pipeline.clip.inside_planes` and `pipeline.raster.
project_vertices` (with `camera.viewport`) per vertex; the unclipped test, the corner
gathers and `raster.screen_from_vertices` per face. The same formulas in the same
operation order and precision (`real`), so the screen triangles hold the numpy stage's
bits; each face is read once, its corners through the face indices, and its screen
triangle written once, in face order.
"""

from libc.math cimport isfinite
from libc.stdint cimport int8_t, int64_t

include "vector.pxi"

# ScreenTriangles.bary_kind of an unclipped triangle (pipeline.raster.IDENTITY, SWAP12)
cdef enum:
    IDENTITY = 0
    SWAP12 = 1
    MAX_PLANES = 8      # clip.clip_planes gives six


def project_vertices(const real[:, ::1] clip_from_world, const real[:, ::1] points,
                     const real[:, ::1] planes, const real[::1] offsets,
                     real half_width, real half_height, real[:, ::1] xy, real[::1] q,
                     real[::1] z, unsigned char[::1] inside):
    """Clip space, clip test and projection of every vertex.

    clip_from_world : (4, 4); points : (v, 3) world positions; planes : (p, 4) and
    offsets : (p,) the clip planes (clip.clip_planes, p <= MAX_PLANES); half_width,
    half_height : the viewport's width * 0.5 and height * 0.5. Writes xy : (v, 2) pixel
    coordinates, q : (v,) 1 / w, z : (v,) NDC depth and inside : (v,) bool viewed as
    uint8. Projections of vertices behind the eye (w <= 0) are written too, never read.
    """
    cdef Py_ssize_t n = points.shape[0], n_planes = planes.shape[0], j
    cdef real m[4][4]
    cdef real plane[MAX_PLANES][4]
    cdef real offset[MAX_PLANES]
    cdef real c[4]
    cdef real px, py, pz, w
    cdef real one = 1
    cdef bint keep
    cdef int i, k
    if n_planes > MAX_PLANES:
        raise ValueError(f"at most {MAX_PLANES} clip planes")
    with nogil:
        for i in range(4):                 # the constants in locals, loaded once
            for k in range(4):
                m[i][k] = clip_from_world[i, k]
        for i in range(n_planes):
            offset[i] = offsets[i]
            for k in range(4):
                plane[i][k] = planes[i, k]
        for j in range(n):
            # the affine map, each row x m_i0 + y m_i1 + z m_i2 + m_i3 left to right
            px, py, pz = points[j, 0], points[j, 1], points[j, 2]
            for i in range(4):
                c[i] = px * m[i][0] + py * m[i][1] + pz * m[i][2] + m[i][3]
            # inside every plane: ((x p0 + y p1) + z p2 + w p3) + offset >= 0
            keep = True
            for i in range(n_planes):
                keep = keep & ((c[0] * plane[i][0] + c[1] * plane[i][1]
                                + c[2] * plane[i][2] + c[3] * plane[i][3]
                                + offset[i]) >= 0)
            # the perspective divide (q = 1/w, ndc = clip q), then the viewport: row 0 at
            # the top, x = (ndc_x + 1) width/2, y = (1 - ndc_y) height/2
            w = one / c[3]
            q[j] = w
            xy[j, 0] = (c[0] * w + one) * half_width
            xy[j, 1] = (one - c[1] * w) * half_height
            z[j] = c[2] * w
            inside[j] = keep


def screen_triangles(const int64_t[:, ::1] faces, int64_t first_face,
                     const unsigned char[::1] front, const unsigned char[::1] inside,
                     const real[:, ::1] xy_v, const real[::1] q_v, const real[::1] z_v,
                     real[:, :, ::1] xy, real[:, ::1] q, real[:, ::1] z,
                     int64_t[::1] face, int8_t[::1] kind, int64_t[::1] crossing):
    """The screen triangles of faces whose corners are all inside the clip planes.

    faces : (f, 3) int64 vertex indices, face ids first_face, first_face + 1, ...;
    front : (f,) bool viewed as uint8, the faces to take (the front faces), or empty
    for every face; inside, xy_v, q_v, z_v : per vertex (project_vertices).
    Writes, for the k taken faces inside every plane with a finite nonzero signed area,
    in face order: xy (k, 3, 2), q (k, 3), z (k, 3), face (k,) and kind (k,) int8;
    and the ids of the taken faces with a corner outside a plane into crossing.
    Returns (k, the number of crossing faces); each output holds at least as many rows
    as there are taken faces.
    """
    cdef Py_ssize_t n_faces = faces.shape[0], f, k = 0, n_crossing = 0
    cdef bint every_face = front.shape[0] == 0
    cdef int64_t c0, c1, c2, v
    cdef int64_t corner[3]
    cdef real area
    cdef int i
    with nogil:
        for f in range(n_faces):
            if not every_face and not front[f]:
                continue
            c0, c1, c2 = faces[f, 0], faces[f, 1], faces[f, 2]
            if not (inside[c0] and inside[c1] and inside[c2]):
                crossing[n_crossing] = first_face + f    # to the clipper
                n_crossing += 1
                continue
            # twice the signed area, (x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0)
            area = ((xy_v[c1, 0] - xy_v[c0, 0]) * (xy_v[c2, 1] - xy_v[c0, 1])
                    - (xy_v[c2, 0] - xy_v[c0, 0]) * (xy_v[c1, 1] - xy_v[c0, 1]))
            if not isfinite(area) or area == 0:
                continue                                 # degenerate on screen: dropped
            if area < 0:    # wound clockwise: swap corners 1 and 2, the same triangle
                c1, c2 = c2, c1
                kind[k] = SWAP12
            else:
                kind[k] = IDENTITY
            corner[0], corner[1], corner[2] = c0, c1, c2
            for i in range(3):                          # the corners' projections
                v = corner[i]
                xy[k, i, 0], xy[k, i, 1] = xy_v[v, 0], xy_v[v, 1]
                q[k, i], z[k, i] = q_v[v], z_v[v]
            face[k] = first_face + f
            k += 1
    return k, n_crossing

