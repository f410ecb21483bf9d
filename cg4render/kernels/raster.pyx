# cython: language_level=3
"""The scanline core's per-triangle tables: the edge table, the setup, the bins.

The twins of `pipeline.raster.edge_table`, `triangle_setup` and `bands_of_rows`, one
triangle at a time in one pass instead of a dozen whole-array temporaries. Every value
is computed by the numpy stage's formulas, in its operation order and in the triangles'
precision (`floating`), so the tables hold the numpy stage's bits.
"""

from libc.stdint cimport int64_t, uint8_t

from cython cimport floating

from cg4render.kernels.scanline cimport (
    LONG,
    LOWER,
    PX,
    PY,
    QX,
    QY,
    SLOPE,
    UPPER,
    clip_int,
    first_centre_at_or_after,
)


cdef inline void put_edge(floating *e, const floating *upper,
                          const floating *lower) noexcept nogil:
    """One edge row (px, py, qx, qy, dx/dy) from its upper and lower endpoints; a
    horizontal edge (no row between its ends) gets slope 0."""
    e[PX], e[PY], e[QX], e[QY] = upper[0], upper[1], lower[0], lower[1]
    cdef floating dy = e[QY] - e[PY]
    e[SLOPE] = (e[QX] - e[PX]) / dy if dy > 0 else 0


def edge_table(const floating[:, :, ::1] xy, floating[:, :, ::1] edge,
               uint8_t[::1] long_left, floating[::1] y_top, floating[::1] y_mid,
               floating[::1] y_bottom, int64_t[::1] row_top, int64_t[::1] row_mid,
               int64_t[::1] row_bottom):
    """The EdgeTable's arrays of triangles xy : (n, 3, 2), wound with positive area2.

    Writes edge : (n, 3, 5), long_left : (n,) uint8 (a bool), y_top, y_mid, y_bottom :
    (n,) and row_top, row_mid, row_bottom : (n,) int64, as raster.edge_table does.
    """
    cdef Py_ssize_t i, n = xy.shape[0]
    cdef int top, bottom, mid
    cdef floating y0, y1, y2
    cdef const floating *t
    cdef const floating *m
    cdef const floating *b
    with nogil:
        for i in range(n):
            y0, y1, y2 = xy[i, 0, 1], xy[i, 1, 1], xy[i, 2, 1]
            # rank the corners by y: top the first lowest, bottom the last highest
            if y1 < y0:
                top = 2 if y2 < y1 else 1
            else:
                top = 2 if y2 < y0 else 0
            if y1 > y2:
                bottom = 0 if y0 > y1 else 1
            else:
                bottom = 0 if y0 > y2 else 2
            mid = 3 - top - bottom
            t, m, b = &xy[i, top, 0], &xy[i, mid, 0], &xy[i, bottom, 0]
            # per slot: the long edge top-bottom, the upper top-middle, the lower
            # middle-bottom, each from its upper endpoint to its lower one
            put_edge(&edge[i, LONG, 0], t, b)
            put_edge(&edge[i, UPPER, 0], t, m)
            put_edge(&edge[i, LOWER, 0], m, b)
            # positive area2 with y down: the long edge bounds the left side unless
            # the bottom corner follows the top one in winding order
            long_left[i] = bottom != (top + 1) % 3
            y_top[i], y_mid[i], y_bottom[i] = t[1], m[1], b[1]
            row_top[i] = first_centre_at_or_after(t[1])
            row_mid[i] = first_centre_at_or_after(m[1])
            row_bottom[i] = first_centre_at_or_after(b[1])


def triangle_setup(const floating[:, :, ::1] xy, const floating[:, ::1] q,
                   floating[:, ::1] grad, floating[::1] x0, floating[::1] y0,
                   floating[::1] qa, floating[::1] qb):
    """The TriangleSetup's arrays of triangles xy : (n, 3, 2) with 1/w q : (n, 3).

    Writes grad : (n, 4) the screen-space barycentric gradients (d lambda_1/dx,
    d lambda_1/dy, d lambda_2/dx, d lambda_2/dy), x0, y0 : (n,) corner 0 and qa, qb :
    (n,) dq/dx and dq/dy, as raster.triangle_setup does:
    lambda_1 = ((x - x0)(y2 - y0) - (y - y0)(x2 - x0)) / D,
    lambda_2 = ((y - y0)(x1 - x0) - (x - x0)(y1 - y0)) / D, D = area2.
    """
    cdef Py_ssize_t i, n = xy.shape[0]
    cdef floating e1x, e1y, e2x, e2y, inv_d, a1, b1, a2, b2, dq1, dq2
    with nogil:
        for i in range(n):
            e1x, e1y = xy[i, 1, 0] - xy[i, 0, 0], xy[i, 1, 1] - xy[i, 0, 1]
            e2x, e2y = xy[i, 2, 0] - xy[i, 0, 0], xy[i, 2, 1] - xy[i, 0, 1]
            inv_d = <floating>1.0 / (e1x * e2y - e2x * e1y)
            a1, b1 = e2y * inv_d, (-e2x) * inv_d
            a2, b2 = (-e1y) * inv_d, e1x * inv_d
            grad[i, 0], grad[i, 1], grad[i, 2], grad[i, 3] = a1, b1, a2, b2
            x0[i], y0[i] = xy[i, 0, 0], xy[i, 0, 1]
            # q is affine in screen space: dq = dq1 dlambda_1 + dq2 dlambda_2
            dq1, dq2 = q[i, 1] - q[i, 0], q[i, 2] - q[i, 0]
            qa[i] = dq1 * a1 + dq2 * a2
            qb[i] = dq1 * b1 + dq2 * b2



def count_per_band(const int64_t[::1] row_top, const int64_t[::1] row_bottom,
                   Py_ssize_t height, Py_ssize_t rows, int64_t[::1] cuts):
    """The first half of raster.bands_of_rows, a counting sort of (band, triangle) pairs.

    row_top, row_bottom : (n,) int64, the rows [row_top, row_bottom) each triangle
    covers in an image `height` rows tall, cut in bands of `rows` rows; cuts : (b + 1,)
    int64 (b at least the number of bands the rows reach), written with the first
    position of each band's triangles in the list fill_bands writes, and the total.
    """
    cdef Py_ssize_t t, band, n_bands = cuts.shape[0] - 1
    cdef int64_t first, end
    with nogil:
        cuts[:] = 0
        for t in range(row_top.shape[0]):
            first, end = clip_int(row_top[t], 0, height), clip_int(row_bottom[t], 0, height)
            if end > first:          # listed in every band holding one of its rows
                for band in range(first // rows, (end - 1) // rows + 1):
                    cuts[band + 1] += 1
        for band in range(n_bands):
            cuts[band + 1] += cuts[band]


def fill_bands(const int64_t[::1] row_top, const int64_t[::1] row_bottom,
               Py_ssize_t height, Py_ssize_t rows, int64_t[::1] at, int64_t[::1] tri):
    """The second half: each triangle index into its bands, ascending within each.

    at : (b,) int64, count_per_band's cuts without the total (advanced as it fills);
    tri : (cuts[b],) int64, written band after band.
    """
    cdef Py_ssize_t t, band
    cdef int64_t first, end
    with nogil:
        for t in range(row_top.shape[0]):
            first, end = clip_int(row_top[t], 0, height), clip_int(row_bottom[t], 0, height)
            if end > first:
                for band in range(first // rows, (end - 1) // rows + 1):
                    tri[at[band]] = t
                    at[band] += 1
