# Shared by the kernels (included, not compiled on its own): rows of three, in numpy's
# operation order, so a kernel gives the numpy stage's bits.

from libc.math cimport sqrt, sqrtf
from libc.stdint cimport int64_t

ctypedef fused real:
    float
    double


cdef inline real dot3(const real *a, const real *b) noexcept nogil:
    """a . b in np.einsum's order for rows of 3: (x0 y0 + x2 y2) + x1 y1 in float64,
    left to right in float32 (geometry.vector.dot_rows3)."""
    if real is double:
        return (a[0] * b[0] + a[2] * b[2]) + a[1] * b[1]
    return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]


cdef inline void cross3(const real *u, const real *v, real *out) noexcept nogil:
    """out = u x v, component by component (geometry.vector.cross_rows)."""
    out[0] = u[1] * v[2] - u[2] * v[1]
    out[1] = u[2] * v[0] - u[0] * v[2]
    out[2] = u[0] * v[1] - u[1] * v[0]


cdef inline real root(real x) noexcept nogil:
    """The correctly rounded square root in x's precision (np.sqrt)."""
    if real is float:
        return sqrtf(x)
    return sqrt(x)


cdef inline void face_edges(const real *positions, int64_t ia, int64_t ib, int64_t ic,
                            real *e1, real *e2) noexcept nogil:
    """The edges e1 = b - a and e2 = c - a of the face (a, b, c), corners read through
    their indices into positions (v, 3), C order."""
    cdef int k
    for k in range(3):
        e1[k] = positions[3 * ib + k] - positions[3 * ia + k]
        e2[k] = positions[3 * ic + k] - positions[3 * ia + k]
