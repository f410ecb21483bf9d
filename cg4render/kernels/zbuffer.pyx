# cython: language_level=3
"""The z-buffer's opaque resolve of one band: spans and depth test in one pass.

The twin of `pipeline.raster.rasterize_band` followed by `hsr.zbuffer.nearest_dense`:
per triangle of the band, per row of its upper and lower segments, the span between
the long edge's and the short edge's crossings (the top-left rule through
first_centre_at_or_after), and per pixel of the span q = 1/w tested against the depth
buffer. No fragment arrays: each fragment is made, tested and forgotten.

Every value is computed by the numpy stage's formulas in its operation order and
precision (`floating` is the triangles' dtype; q is float64 in both precisions, as numpy
promotes it), so the buffer holds the numpy stage's bits.
"""

from libc.math cimport INFINITY, ceil, floor
from libc.stdint cimport int64_t, uint8_t, uint64_t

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
    clip_float,
    clip_int,
    first_centre_at_or_after,
)

# the winner of a pixel no fragment covers (hsr.zbuffer.NONE)
cdef int64_t NONE = 0x7FFFFFFFFFFFFFFF


cdef inline floating nan_min(floating a, floating b) noexcept nogil:
    """np.minimum of two numbers: NaN if either is."""
    if a != a or b != b:
        return a + b
    return a if a < b else b


cdef inline floating nan_max(floating a, floating b) noexcept nogil:
    """np.maximum of two numbers: NaN if either is."""
    if a != a or b != b:
        return a + b
    return a if a > b else b


cdef inline int64_t edge_crossing(const floating *e, floating yc,
                                  floating right) noexcept nogil:
    """First pixel centre at or right of where edge e (px, py, qx, qy, dx/dy) crosses
    the row of pixel centres yc.

    raster.edge_crossing: measured from the nearer endpoint, clipped to [-2, width + 2],
    then raster.first_centre_at_or_after (smallest k with k + 0.5 >= x, exactly).
    """
    cdef floating above = yc - e[PY]
    cdef floating below = e[QY] - yc
    cdef floating x
    if above <= below:
        x = e[PX] + above * e[SLOPE]
    else:
        x = e[QX] - below * e[SLOPE]
    return first_centre_at_or_after(clip_float(x, -2.0, right))


def fragment_bound(const floating[:, :, ::1] edge, const int64_t[::1] row_top,
                   const int64_t[::1] row_bottom, const int64_t[::1] tris,
                   Py_ssize_t band_y0, Py_ssize_t band_y1, Py_ssize_t width):
    """The sum of raster.fragment_bounds: per triangle, its rows in the band times the
    columns of its x extent (inside the width), in int64 arithmetic as numpy's sum."""
    cdef Py_ssize_t i, t
    cdef int64_t first, end
    cdef floating x_top, x_mid, x_bottom, lo, hi, w = <floating>width
    cdef uint64_t total = 0                      # wraps as numpy's int64 does
    with nogil:
        for i in range(tris.shape[0]):
            t = tris[i]
            first = clip_int(row_top[t], band_y0, band_y1)
            end = clip_int(row_bottom[t], band_y0, band_y1)
            # the corners' x: the long edge's ends, the upper edge's lower end
            x_top, x_bottom = edge[t, LONG, PX], edge[t, LONG, QX]
            x_mid = edge[t, UPPER, QX]
            lo = clip_float(<floating>floor(nan_min(nan_min(x_top, x_mid), x_bottom)),
                            0, w)
            hi = clip_float(<floating>ceil(nan_max(nan_max(x_top, x_mid), x_bottom)) +
                            <floating>1, 0, w)
            total += <uint64_t>(end - first) * <uint64_t><int64_t>(hi - lo)
    return <int64_t>total


def covered_rows(const int64_t[::1] row_top, const int64_t[::1] row_bottom,
                 const int64_t[::1] tris, Py_ssize_t band_y0, Py_ssize_t band_y1):
    """(row_lo, row_hi): the image rows [row_lo, row_hi) that triangles `tris` cover in
    rows [band_y0, band_y1) of the band (row_lo = row_hi: none)."""
    cdef Py_ssize_t i, t
    cdef int64_t first, end, lo_row = band_y1, hi_row = band_y0
    with nogil:
        for i in range(tris.shape[0]):
            t = tris[i]
            first = clip_int(row_top[t], band_y0, band_y1)
            end = clip_int(row_bottom[t], band_y0, band_y1)
            if end > first:
                lo_row = min(lo_row, first)
                hi_row = max(hi_row, end)
    if hi_row <= lo_row:
        return band_y0, band_y0
    return lo_row, hi_row


def nearest_in_band(const floating[:, :, ::1] edge, const uint8_t[::1] long_left,
                    const int64_t[::1] row_top, const int64_t[::1] row_mid,
                    const int64_t[::1] row_bottom, const floating[:, ::1] q_corner,
                    const floating[::1] qa, const floating[::1] qb,
                    const floating[::1] x0, const floating[::1] y0,
                    const int64_t[::1] tris, Py_ssize_t band_y0,
                    Py_ssize_t band_y1, Py_ssize_t width, Py_ssize_t col0,
                    Py_ssize_t col1, Py_ssize_t row_lo, double[::1] best_q,
                    int64_t[::1] winner):
    """The depth buffer of triangles `tris` in one band (or a window of its columns).

    edge : (n, 3, 5) the EdgeTable's edges; long_left : (n,) uint8; row_top, row_mid,
    row_bottom : (n,) int64; q_corner : (n, 3) 1/w at the corners; qa, qb, x0, y0 : (n,)
    the TriangleSetup's dq/dx, dq/dy and corner 0; tris : (k,) int64 triangle indices;
    rows [band_y0, band_y1) of an image `width` wide, fragments in columns [col0, col1).
    best_q, winner : ((row_hi - row_lo) width,) float64 and int64, the pixels of rows
    [row_lo, row_hi) (covered_rows), row-major: per pixel, as hsr.zbuffer.nearest_dense
    with empty = NONE, the largest q (-inf: none, NaN: a NaN fragment) and its lowest
    triangle index (NONE: none, or the largest q is NaN).

    Returns the number of fragments: covered pixel-triangle pairs.
    """
    cdef Py_ssize_t i, t, n_tris = tris.shape[0], n_pixels = best_q.shape[0]
    cdef int64_t first, mid, end, row, seg_end, k_long, k_short
    cdef int64_t lo, hi, col, pixel, base, fragments = 0
    cdef int slot
    cdef floating yc, right = <floating>(width + 2.0)
    cdef double q_row, q, b, tqa, tx0
    cdef bint poisoned = False
    with nogil:
        for pixel in range(n_pixels):
            best_q[pixel] = -INFINITY
            winner[pixel] = NONE
        for i in range(n_tris):
            t = tris[i]
            first = clip_int(row_top[t], band_y0, band_y1)
            end = clip_int(row_bottom[t], band_y0, band_y1)
            mid = clip_int(row_mid[t], first, end)
            tqa, tx0 = qa[t], x0[t]
            # the upper segment [first, mid) is bounded by the upper short edge, the
            # lower one [mid, end) by the lower short edge; the long edge bounds both
            row, slot, seg_end = first, UPPER, mid
            while True:
                if row >= seg_end:
                    if slot == LOWER:
                        break
                    slot, seg_end = LOWER, end
                    continue
                yc = <floating>row + <floating>0.5             # the row's pixel centres
                k_long = edge_crossing(&edge[t, LONG, 0], yc, right)
                k_short = edge_crossing(&edge[t, slot, 0], yc, right)
                # raster.bounded_span: the long edge is the left bound or the right one
                if long_left[t]:
                    lo, hi = clip_int(k_long, 0, width), clip_int(k_short, 0, width)
                else:
                    lo, hi = clip_int(k_short, 0, width), clip_int(k_long, 0, width)
                hi = max(hi, lo)
                # raster.windowed_span: the window's columns only
                lo = clip_int(lo, col0, col1)
                hi = max(clip_int(hi, col0, col1), lo)
                if hi > lo:
                    fragments += hi - lo
                    # q = q0 + dq/dy (y - y0) + dq/dx (x - x0), at the pixel centres
                    q_row = <double>q_corner[t, 0] + <double>qb[t] * (
                        (<double>row + 0.5) - <double>y0[t])
                    base = (row - row_lo) * width
                    for col in range(lo, hi):
                        q = q_row + tqa * ((<double>col + 0.5) - tx0)
                        pixel = base + col
                        b = best_q[pixel]
                        # the depth test: larger q is nearer; a tie goes to the lower
                        # triangle index; a NaN q poisons the pixel (np.maximum)
                        if q > b:
                            best_q[pixel] = q
                            winner[pixel] = t
                        elif q == b:
                            if t < winner[pixel]:
                                winner[pixel] = t
                        elif q != q:
                            best_q[pixel] = q
                            poisoned = True
                row += 1
        if poisoned:   # nearest_dense: no fragment equals a NaN maximum, so no winner
            for pixel in range(n_pixels):
                if best_q[pixel] != best_q[pixel]:
                    winner[pixel] = NONE
    return fragments
