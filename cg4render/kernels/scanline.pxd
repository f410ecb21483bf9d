# cython: language_level=3
"""The scanline core's layout and exact rules, shared by the kernels that cimport it.

The columns and slots of pipeline.raster.EdgeTable.edge, numpy's clip of one value, and
raster.first_centre_at_or_after, each in the triangles' precision (`floating`).
"""

from libc.math cimport ceil
from libc.stdint cimport int64_t

from cython cimport floating

# the columns of EdgeTable.edge (px, py, qx, qy, dx/dy) and its edge slots
cdef enum:
    PX = 0
    PY = 1
    QX = 2
    QY = 3
    SLOPE = 4
    LONG = 0
    UPPER = 1
    LOWER = 2


cdef inline int64_t clip_int(int64_t v, int64_t lo, int64_t hi) noexcept nogil:
    """np.clip of one integer: min(max(v, lo), hi)."""
    if v < lo:
        v = lo
    if v > hi:
        v = hi
    return v


cdef inline floating clip_float(floating v, floating lo, floating hi) noexcept nogil:
    """np.clip of one number: a NaN stays NaN."""
    if v < lo:
        v = lo
    if v > hi:
        v = hi
    return v


cdef inline int64_t first_centre_at_or_after(floating v) noexcept nogil:
    """Smallest integer k with k + 0.5 >= v, exactly (not up to rounding of v - 0.5);
    a NaN or out-of-range k converts as numpy's astype(int64) does on x86-64."""
    cdef floating k = ceil(v - <floating>0.5)
    if k + <floating>0.5 < v:
        k = k + <floating>1.0
    if k - <floating>0.5 >= v:
        k = k - <floating>1.0
    return <int64_t>k
