"""Face normals, crease-angle smoothing groups and their normal sums, as plain loops.

The twin of cg4render.geometry.mesh.face_normals and geometry.normals.corner_groups and
its per-group sums: the same formulas in the same operation order (float32 in float32,
float64 in float64), so the results are the numpy stage's, bit for bit.
"""

# cython: language_level=3

from libc.math cimport frexp, frexpf, isnan, ldexp, ldexpf, sqrt, sqrtf
from libc.stdint cimport int64_t
from libc.stdlib cimport qsort

ctypedef fused real:
    float
    double


cdef inline real largest_magnitude(real x, real y, real z) noexcept nogil:
    """max(max(|x|, |y|), |z|) with np.maximum's rule: a NaN wins."""
    cdef real a = x if x >= 0 else -x
    cdef real b = y if y >= 0 else -y
    cdef real c = z if z >= 0 else -z
    if not (a >= b or isnan(a)):
        a = b
    if not (a >= c or isnan(a)):
        a = c
    return a


cdef inline void binade_scale(real *v) noexcept nogil:
    """v (3,) times 2^-k, k the binary exponent of its largest |component| (frexp, ldexp:
    exact; zero, inf and NaN rows unchanged, as frexp gives them the exponent 0)."""
    cdef int exponent = 0
    cdef real largest = largest_magnitude(v[0], v[1], v[2])
    cdef int k
    if real is float:
        frexpf(largest, &exponent)
        for k in range(3):
            v[k] = ldexpf(v[k], -exponent)
    else:
        frexp(largest, &exponent)
        for k in range(3):
            v[k] = ldexp(v[k], -exponent)


cdef inline real dot3(const real *a, const real *b) noexcept nogil:
    """a . b in np.einsum's order for rows of 3: (x0 y0 + x2 y2) + x1 y1 in float64,
    left to right in float32 (geometry.vector.dot_rows3)."""
    if real is double:
        return (a[0] * b[0] + a[2] * b[2]) + a[1] * b[1]
    return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]


cdef inline real root(real x) noexcept nogil:
    if real is float:
        return sqrtf(x)
    return sqrt(x)


def face_normals(const real[:, ::1] positions, const int64_t[:, ::1] faces, real tol,
                 real[:, ::1] out):
    """Unit face normals N = (b - a) x (c - a) / |...| of the faces (a, b, c), into out.

    positions : (v, 3); faces : (f, 3) int64; out : (f, 3) of positions' dtype.
    tol : DEGENERATE_SIN_ULPS eps of the dtype: a face with |e1 x e2| <= tol |e1| |e2|
        (collinear up to rounding) gets the zero normal, as does a zero-area face.
    Each edge is binade-scaled first (mesh.binade_scaled), so nothing under- or overflows.
    """
    cdef Py_ssize_t n_faces = faces.shape[0], f
    cdef int64_t ia, ib, ic
    cdef real e1[3]
    cdef real e2[3]
    cdef real n[3]
    cdef real length, size
    cdef int k
    with nogil:
        for f in range(n_faces):
            ia, ib, ic = faces[f, 0], faces[f, 1], faces[f, 2]
            for k in range(3):
                e1[k] = positions[ib, k] - positions[ia, k]
                e2[k] = positions[ic, k] - positions[ia, k]
            binade_scale(e1)
            binade_scale(e2)
            # the cross product e1 x e2, component by component (vector.cross_rows)
            n[0] = e1[1] * e2[2] - e1[2] * e2[1]
            n[1] = e1[2] * e2[0] - e1[0] * e2[2]
            n[2] = e1[0] * e2[1] - e1[1] * e2[0]
            length = root(dot3(n, n))
            size = root(dot3(e1, e1)) * root(dot3(e2, e2))
            if length > tol * size:           # mesh.nondegenerate: sin of the angle > tol
                for k in range(3):
                    out[f, k] = n[k] / length
            else:
                for k in range(3):
                    out[f, k] = 0.0


cdef inline int64_t next_corner(int64_t c) noexcept nogil:
    """Corner k + 1 (mod 3) of the face of corner c = 3 face + k."""
    return c - 2 if c % 3 == 2 else c + 1


cdef inline int64_t previous_corner(int64_t c) noexcept nogil:
    """Corner k - 1 (mod 3) of the face of corner c = 3 face + k."""
    return c + 2 if c % 3 == 0 else c - 1


cdef struct EdgeEnd:
    int64_t other       # the welded position at the edge's far end
    int64_t slot        # the edge slot: it runs from corner `slot` to next_corner(slot)
    int64_t corner      # the slot's corner at this end, as an index into this position's


cdef inline bint edge_before(EdgeEnd a, EdgeEnd b) noexcept nogil:
    """Order of the ends at one position: by far end, then by slot."""
    return a.other < b.other or (a.other == b.other and a.slot < b.slot)


cdef int compare_ends(const void *a, const void *b) noexcept nogil:
    """qsort's comparison for edge_before."""
    cdef EdgeEnd x = (<EdgeEnd *> a)[0], y = (<EdgeEnd *> b)[0]
    return -1 if edge_before(x, y) else (1 if edge_before(y, x) else 0)


cdef void sort_ends(EdgeEnd *ends, Py_ssize_t k) noexcept nogil:
    """Sort k edge ends by (far end, slot): insertion sort for the few ends of an ordinary
    vertex, qsort for a large fan."""
    cdef Py_ssize_t i, j
    cdef EdgeEnd e
    if k > 32:
        qsort(ends, k, sizeof(EdgeEnd), compare_ends)
        return
    for i in range(1, k):
        e = ends[i]
        j = i
        while j > 0 and edge_before(e, ends[j - 1]):
            ends[j] = ends[j - 1]
            j -= 1
        ends[j] = e


cdef inline int64_t find_root(int64_t *parent, int64_t i) noexcept nogil:
    """The root of node i's tree, halving the path on the way."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def position_corners(const int64_t[::1] position, int64_t[::1] start, int64_t[::1] corners):
    """The corners at each welded position, in corner order (a counting sort).

    position : (3f,) welded position of each corner, in 0..p-1; start : (p + 1,) int64,
    out: the corners at position P are corners[start[P]:start[P + 1]]; corners : (3f,)
    int64, out. Returns the largest number of corners at one position.
    """
    cdef Py_ssize_t n = position.shape[0], n_positions = start.shape[0] - 1, c, i
    cdef int64_t most = 0
    with nogil:
        start[:] = 0
        for c in range(n):
            start[position[c] + 1] += 1
        for i in range(n_positions):
            if start[i + 1] > most:
                most = start[i + 1]
            start[i + 1] += start[i]
        for c in range(n):
            corners[start[position[c]]] = c
            start[position[c]] += 1
        for i in range(n_positions, 0, -1):       # back to each position's first corner
            start[i] = start[i - 1]
        start[0] = 0
    return most


def corner_groups(const int64_t[::1] position, const real[:, ::1] face_n, double cos_min,
                  const int64_t[::1] start, const int64_t[::1] corners,
                  int64_t[::1] ends, int64_t[::1] parent, int64_t[::1] group):
    """Smoothing-group id of every face corner (normals.corner_groups), into group.

    position : (3f,) welded position of each corner; face_n : (f, 3) unit face normals,
    zero for degenerate faces; cos_min : the cosine of the crease angle (less the
    tolerance); start, corners : the corners at each position (position_corners);
    ends, parent : int64 scratch of 6 and 1 times the most corners at one position
    (ends holds an EdgeEnd, three int64, for each of two slots per corner);
    group : (3f,) int64, out. Returns the number of groups.

    Faces on an edge are smooth when N_1 . N_2 >= cos_min, or when either normal is zero.
    The slots of one edge, in slot order, are paired neighbour with neighbour (k faces
    on an edge: a chain of k - 1 pairs, as shared_edges pairs them); collapsed edges pair
    with nothing. A smooth pair joins the slots' corners at each end, so a group never
    leaves its position: each position's corners are grouped on their own (union-find,
    the lower corner the root), and groups are numbered by their lowest corner.
    """
    cdef Py_ssize_t n = position.shape[0], n_positions = start.shape[0] - 1
    cdef Py_ssize_t p, i, j, k, m
    cdef int64_t c, other, s1, s2, n_groups = 0
    cdef EdgeEnd *end = <EdgeEnd *> &ends[0]
    cdef int64_t *up = &parent[0]
    cdef double cos
    cdef const real *n1
    cdef const real *n2
    with nogil:
        for p in range(n_positions):
            k = start[p + 1] - start[p]
            # the two edge slots through each corner here: the one leaving it and the
            # one arriving at it; a collapsed edge (far end here too) has no neighbour
            m = 0
            for i in range(k):
                c = corners[start[p] + i]
                up[i] = i
                other = position[next_corner(c)]
                if other != p:
                    end[m].other, end[m].slot, end[m].corner = other, c, i
                    m += 1
                other = position[previous_corner(c)]
                if other != p:
                    end[m].other, end[m].slot, end[m].corner = other, previous_corner(c), i
                    m += 1
            sort_ends(end, m)
            for j in range(m - 1):
                if end[j].other != end[j + 1].other:
                    continue
                s1, s2 = end[j].slot, end[j + 1].slot
                n1 = &face_n[s1 // 3, 0]
                n2 = &face_n[s2 // 3, 0]
                # the dihedral test N_1 . N_2 >= cos(angle), in float64 (smooth_edges)
                cos = (<double> n1[0] * n2[0] + <double> n1[2] * n2[2]) + \
                    <double> n1[1] * n2[1]
                if not (cos >= cos_min or (n1[0] == 0 and n1[1] == 0 and n1[2] == 0)
                        or (n2[0] == 0 and n2[1] == 0 and n2[2] == 0)):
                    continue
                # join, under the lower root: corners here run in corner order, so a
                # root is its tree's lowest corner
                i, c = find_root(up, end[j].corner), find_root(up, end[j + 1].corner)
                if i < c:
                    up[c] = i
                elif c < i:
                    up[i] = c
            for i in range(k):          # each corner's lowest corner of its group, for now
                group[corners[start[p] + i]] = corners[start[p] + find_root(up, i)]
        # number the groups by their lowest corner (each precedes the rest of its group)
        for c in range(n):
            if group[c] == c:
                group[c] = n_groups
                n_groups += 1
            else:
                group[c] = group[group[c]]
    return n_groups


def group_sums(const int64_t[::1] group, const real[:, ::1] face_n, double[:, ::1] total,
               real[:, ::1] out):
    """Sum of N_i over the corners of each group, in corner order, into out (g, 3).

    np.bincount(group, weights=np.repeat(face_n[:, axis], 3)) per axis: a float64
    accumulator per group (total, (g, 3), zeroed here) added to corner after corner, then
    rounded to face_n's dtype.
    """
    cdef Py_ssize_t n = group.shape[0], g = out.shape[0], c, i
    cdef int k
    with nogil:
        total[:, :] = 0.0
        for c in range(n):
            for k in range(3):
                total[group[c], k] += face_n[c // 3, k]
        for i in range(g):
            for k in range(3):
                out[i, k] = <real> total[i, k]
