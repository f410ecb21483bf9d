"""Face normals, crease-angle smoothing groups, their normals and the split vertices, as
plain loops.

The twin of cg4render.geometry.mesh.face_normals and geometry.normals.crease_normals
(corner_groups, the per-group sums, vector.unit, split_vertices): the same formulas in
the same operation order (float32 in float32, float64 in float64), the same groups, so
the results are the numpy stage's, bit for bit.
"""

# cython: language_level=3

from libc.math cimport frexp, frexpf, isnan, ldexp, ldexpf
from libc.stdint cimport int32_t, int64_t, uint32_t, uint64_t
from libc.stdlib cimport qsort
from libc.string cimport memcpy

include "vector.pxi"

cdef extern from *:
    # a hint that the line at addr is read soon (GCC, Clang); no effect on any result
    void prefetch "__builtin_prefetch" (const void *addr) noexcept nogil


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


cdef inline uint32_t exponent_field(real x) noexcept nogil:
    """The biased exponent bits of x: 0 for zero and subnormals, all ones for inf, NaN."""
    cdef uint64_t bits
    cdef uint32_t bits32
    if real is double:
        memcpy(&bits, &x, 8)
        return <uint32_t> ((bits >> 52) & 0x7FF)
    memcpy(&bits32, &x, 4)
    return (bits32 >> 23) & 0xFF


cdef inline real binade_factor(real x, real y, real z) noexcept nogil:
    """2^-k, k the frexp exponent of the largest of |x|, |y|, |z|, read from the exponent
    bits; 0 where that component is not normal or 2^-k would not be (frexp then).

    The largest magnitude has the largest exponent field: m 2^(e - bias) with m in [1, 2)
    is (m / 2) 2^k for k = e - bias + 1, so 2^-k has the field 2 bias - e - 1 + bias.
    """
    cdef uint32_t e = exponent_field(x)
    cdef uint32_t ey = exponent_field(y), ez = exponent_field(z)
    cdef uint64_t bits
    cdef uint32_t bits32
    cdef double scale
    cdef float scale32
    if ey > e:
        e = ey
    if ez > e:
        e = ez
    if real is double:
        if 1 <= e <= 2044:
            bits = (<uint64_t> (2045 - e)) << 52
            memcpy(&scale, &bits, 8)
            return scale
        return 0
    if 1 <= e <= 252:
        bits32 = (253 - e) << 23
        memcpy(&scale32, &bits32, 4)
        return scale32
    return 0


cdef void binade_scale_by_frexp(real *v) noexcept nogil:
    """v (3,) times 2^-k by frexp and ldexp, k the exponent of its largest |component|:
    the rows binade_factor leaves (zero, subnormal, inf and NaN rows, as frexp gives
    those the exponent 0, stay unchanged)."""
    cdef int exponent = 0
    cdef int k
    cdef real largest = largest_magnitude(v[0], v[1], v[2])
    if real is float:
        frexpf(largest, &exponent)
        for k in range(3):
            v[k] = ldexpf(v[k], -exponent)
    else:
        frexp(largest, &exponent)
        for k in range(3):
            v[k] = ldexp(v[k], -exponent)


cdef inline bint binade_scale(real *x, real *y, real *z) noexcept nogil:
    """(x, y, z) times 2^-k, k the binary exponent of the largest |component| (exact:
    the product by a power of two is ldexp's result, rounded alike where a small
    component turns subnormal). True where binade_factor gave the power of two (every
    component then below 1), False for the rows left to frexp."""
    cdef real scale = binade_factor(x[0], y[0], z[0])
    cdef real v[3]
    if scale != 0:
        x[0], y[0], z[0] = x[0] * scale, y[0] * scale, z[0] * scale
        return True
    v[0], v[1], v[2] = x[0], y[0], z[0]
    binade_scale_by_frexp(v)
    x[0], y[0], z[0] = v[0], v[1], v[2]
    return False


cdef inline real squared_length(real x, real y, real z) noexcept nogil:
    """x^2 + y^2 + z^2 in dot3's order (np.einsum's for rows of 3)."""
    if real is double:
        return (x * x + z * z) + y * y
    return (x * x + y * y) + z * z


# how many faces ahead face_normals asks for the corners it will read (random rows of
# positions: the loop is bound by their latency)
cdef enum:
    PREFETCH_FACES = 16


def face_normals(const real[:, ::1] positions, const int64_t[:, ::1] faces, real tol,
                 real[:, ::1] out):
    """Unit face normals N = (b - a) x (c - a) / |...| of the faces (a, b, c), into out.

    positions : (v, 3); faces : (f, 3) int64; out : (f, 3) of positions' dtype.
    tol : DEGENERATE_SIN_ULPS eps of the dtype: a face with |e1 x e2| <= tol |e1| |e2|
        (collinear up to rounding) gets the zero normal, as does a zero-area face.
    Each edge is binade-scaled first (mesh.binade_scaled), so nothing under- or overflows.
    """
    cdef Py_ssize_t n_faces = faces.shape[0], f
    cdef const real *p = &positions[0, 0]
    cdef const int64_t *a
    cdef real ux, uy, uz, vx, vy, vz, nx, ny, nz, length, size
    # an edge scaled by binade_factor has components below 1, |e| below sqrt(3), so
    # |e1| |e2| rounds below 4: above 4 tol a face is kept without the two roots
    cdef real keep_above = 4 * tol
    cdef bint scaled
    with nogil:
        for f in range(n_faces):
            a = &faces[f, 0]
            if f + PREFETCH_FACES < n_faces:     # the corners of a face some way ahead
                prefetch(&p[3 * a[3 * PREFETCH_FACES]])
                prefetch(&p[3 * a[3 * PREFETCH_FACES + 1]])
                prefetch(&p[3 * a[3 * PREFETCH_FACES + 2]])
            # the edges e1 = b - a and e2 = c - a (face_edges), binade-scaled
            ux, uy, uz = p[3 * a[1]] - p[3 * a[0]], p[3 * a[1] + 1] - p[3 * a[0] + 1], \
                p[3 * a[1] + 2] - p[3 * a[0] + 2]
            vx, vy, vz = p[3 * a[2]] - p[3 * a[0]], p[3 * a[2] + 1] - p[3 * a[0] + 1], \
                p[3 * a[2] + 2] - p[3 * a[0] + 2]
            scaled = binade_scale(&ux, &uy, &uz)
            scaled = binade_scale(&vx, &vy, &vz) and scaled
            # N = e1 x e2 (cross3)
            nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            length = root(squared_length(nx, ny, nz))
            if not (scaled and length > keep_above):
                size = root(squared_length(ux, uy, uz)) * root(squared_length(vx, vy, vz))
                if not length > tol * size:   # mesh.nondegenerate: sin of the angle <= tol
                    out[f, 0], out[f, 1], out[f, 2] = 0.0, 0.0, 0.0
                    continue
            out[f, 0], out[f, 1], out[f, 2] = nx / length, ny / length, nz / length


cdef inline uint64_t coordinate_bits(real x) noexcept nogil:
    """The bits of x + 0.0 (-0.0 folded into +0.0) as mesh.coincident_groups reads them:
    float64's as uint64, float32's as int32 taken to uint64 (sign-extended, as numpy's
    astype does)."""
    cdef double folded64
    cdef float folded32
    cdef uint64_t bits
    cdef int32_t bits32
    if real is double:
        folded64 = x + 0.0
        memcpy(&bits, &folded64, 8)
        return bits
    folded32 = x + <float> 0.0
    memcpy(&bits32, &folded32, 4)
    return <uint64_t> <int64_t> bits32


def position_hashes(const real[:, ::1] vertices, uint64_t[::1] out):
    """mesh.position_hash of each vertex's coordinate bits, into out (v,) uint64.

    Multiply-xorshift rounds, coordinate after coordinate: h = (h + u_k) c_k, then
    h ^= h >> 31 (uint64 arithmetic, modulo 2^64).
    """
    cdef Py_ssize_t n = vertices.shape[0], i
    cdef uint64_t h
    with nogil:
        for i in range(n):
            h = coordinate_bits(vertices[i, 0]) * 0x9E3779B97F4A7C15ULL
            h ^= h >> 31
            h = (h + coordinate_bits(vertices[i, 1])) * 0xC2B2AE3D27D4EB4FULL
            h ^= h >> 31
            h = (h + coordinate_bits(vertices[i, 2])) * 0x165667B19E3779F9ULL
            h ^= h >> 31
            out[i] = h


def has_repeats(const uint64_t[::1] ordered):
    """Whether two neighbours of the sorted keys (n,) are equal."""
    cdef Py_ssize_t i
    cdef bint repeated = False
    with nogil:
        for i in range(1, ordered.shape[0]):
            if ordered[i] == ordered[i - 1]:
                repeated = True
                break
    return repeated


cdef inline int64_t next_corner(int64_t c) noexcept nogil:
    """Corner k + 1 (mod 3) of the face of corner c = 3 face + k."""
    return c - 2 if c % 3 == 2 else c + 1


cdef inline int64_t previous_corner(int64_t c) noexcept nogil:
    """Corner k - 1 (mod 3) of the face of corner c = 3 face + k."""
    return c + 2 if c % 3 == 0 else c - 1


cdef struct Entry:
    # an entry of a list sorted at one position, by (major, minor, member): an edge end
    # (major: the welded position at the edge's far end; minor: the edge slot s, which
    # runs from corner s to next_corner(s)), or a corner's (major: vertex, minor: group)
    int64_t major
    int64_t minor
    int64_t member      # the corner's index among the corners at this position


cdef struct CornerAt:
    # one face corner, in the list of the corners at its welded position
    int32_t corner      # c = 3 face + k
    int32_t vertex      # the mesh vertex of the corner, faces[face, k]
    int32_t next        # the welded positions of corners k + 1 and k - 1 of the face:
    int32_t previous    # the far ends of the edge slots leaving and arriving at c
    double normal[3]    # the face's normal


cdef inline bint entry_before(Entry a, Entry b) noexcept nogil:
    """Lexicographic order of (major, minor, member)."""
    return a.major < b.major or (a.major == b.major and (
        a.minor < b.minor or (a.minor == b.minor and a.member < b.member)))


cdef int compare_entries(const void *a, const void *b) noexcept nogil:
    """qsort's comparison for entry_before."""
    cdef Entry x = (<Entry *> a)[0], y = (<Entry *> b)[0]
    return -1 if entry_before(x, y) else (1 if entry_before(y, x) else 0)


cdef void sort_entries(Entry *entries, Py_ssize_t k) noexcept nogil:
    """Sort k entries: insertion sort for the dozen of an ordinary vertex, qsort for a
    large fan."""
    cdef Py_ssize_t i, j
    cdef Entry e
    if k > 32:
        qsort(entries, k, sizeof(Entry), compare_entries)
        return
    for i in range(1, k):
        e = entries[i]
        j = i
        while j > 0 and entry_before(e, entries[j - 1]):
            entries[j] = entries[j - 1]
            j -= 1
        entries[j] = e


cdef inline int64_t find_root(int64_t *parent, int64_t i) noexcept nogil:
    """The root of node i's tree, halving the path on the way."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


CORNER_AT_BYTES = sizeof(CornerAt)


def position_corners(const int64_t[::1] position, const int64_t[::1] vertex,
                     const real[:, ::1] face_n, int64_t[::1] start, unsigned char[::1] table):
    """The corners at each welded position, in corner order (a counting sort).

    position : (3f,) welded position of each corner, in 0..p-1; vertex : (3f,) its mesh
    vertex (faces flattened); face_n : (f, 3); start : (p + 1,) int64, out: the corners at
    position P are the CornerAt rows start[P]:start[P + 1] of table, (3f CORNER_AT_BYTES,)
    bytes, out. Returns the largest number of corners at one position.
    """
    cdef Py_ssize_t n = position.shape[0], n_positions = start.shape[0] - 1, c, i
    cdef int64_t most = 0
    cdef CornerAt *at = <CornerAt *> &table[0]
    cdef CornerAt *row
    cdef int k
    with nogil:
        start[:] = 0
        for c in range(n):
            start[position[c] + 1] += 1
        for i in range(n_positions):
            if start[i + 1] > most:
                most = start[i + 1]
            start[i + 1] += start[i]
        for c in range(n):
            row = &at[start[position[c]]]
            start[position[c]] += 1
            row.corner, row.vertex = <int32_t> c, <int32_t> vertex[c]
            row.next = <int32_t> position[next_corner(c)]
            row.previous = <int32_t> position[previous_corner(c)]
            for k in range(3):
                row.normal[k] = face_n[c // 3, k]
        for i in range(n_positions, 0, -1):       # back to each position's first corner
            start[i] = start[i - 1]
        start[0] = 0
    return most


def corner_groups(const int64_t[::1] start, const unsigned char[::1] table, double cos_min,
                  int64_t[::1] ends, int64_t[::1] parent, double[:, ::1] total,
                  real[:, ::1] unit_n, int32_t[::1] row_group, real[:, ::1] group_n,
                  int64_t[::1] vertex_group, real[:, ::1] vertex_n):
    """The smoothing groups of the corners (normals.corner_groups), their unit normals,
    and each vertex's group and normal.

    start, table : the corners at each position (position_corners); cos_min : the cosine
    of the crease angle (less the tolerance); ends, parent, total, unit_n : scratch of
    6, 1, (1, 3) and (1, 3) times the most corners at one position (ends holds an
    Entry, three int64, for each of two slots per corner); row_group : (3f,) int32,
    out: the group of each row of the table; group_n : (capacity, 3), out: the groups'
    unit normals, those that fit; vertex_group : (v,) int64, -1 on entry, out: the group
    of each vertex's first corner; vertex_n : (v, 3), zero on entry, out: that group's
    normal (a vertex of no face keeps zero). Returns (number of groups, whether some
    vertex has corners in two groups and must be split).

    Faces on an edge are smooth when N_1 . N_2 >= cos_min, or when either normal is zero.
    The slots of one edge, in slot order, are paired neighbour with neighbour (k faces
    on an edge: a chain of k - 1 pairs, as shared_edges pairs them); collapsed edges pair
    with nothing. A smooth pair joins the slots' corners at each end, so a group never
    leaves its position: each position's corners are grouped on their own (union-find,
    the lower corner the root). Groups are numbered position by position, each position's
    by their lowest corner. N = sum N_i over a group's corners in corner order, in float64
    (as np.bincount adds), then rounded to vertex_n's dtype and normalised (vector.unit:
    zero where |N| = 0).
    """
    cdef Py_ssize_t n_positions = start.shape[0] - 1, capacity = group_n.shape[0]
    cdef Py_ssize_t p, i, j, k, m, r
    cdef int64_t a, b, v, g, first, n_groups = 0
    cdef const CornerAt *at = <const CornerAt *> &table[0]
    cdef const CornerAt *here
    cdef Entry *end = <Entry *> &ends[0]
    cdef int64_t *up = &parent[0]
    cdef double cos
    cdef const double *n1
    cdef const double *n2
    cdef real length
    cdef real summed[3]
    cdef bint split = False
    with nogil:
        for p in range(n_positions):
            first = start[p]
            here = &at[first]
            k = start[p + 1] - first
            # the two edge slots through each corner here: the one leaving it and the
            # one arriving at it; a collapsed edge (far end here too) has no neighbour
            m = 0
            for i in range(k):
                up[i] = i
                if here[i].next != p:
                    end[m].major, end[m].minor, end[m].member = here[i].next, here[i].corner, i
                    m += 1
                if here[i].previous != p:
                    end[m].major, end[m].member = here[i].previous, i
                    end[m].minor = previous_corner(here[i].corner)
                    m += 1
            sort_entries(end, m)        # by far end, then slot
            for j in range(m - 1):
                if end[j].major != end[j + 1].major:
                    continue
                n1 = here[end[j].member].normal
                n2 = here[end[j + 1].member].normal
                # the dihedral test N_1 . N_2 >= cos(angle), in float64 (smooth_edges)
                cos = (n1[0] * n2[0] + n1[2] * n2[2]) + n1[1] * n2[1]
                if not (cos >= cos_min or (n1[0] == 0 and n1[1] == 0 and n1[2] == 0)
                        or (n2[0] == 0 and n2[1] == 0 and n2[2] == 0)):
                    continue
                # join under the lower root: the corners here are in corner order, so
                # a root is the lowest corner of its tree
                a, b = find_root(up, end[j].member), find_root(up, end[j + 1].member)
                if a < b:
                    up[b] = a
                elif b < a:
                    up[a] = b
            # number the groups and sum their normals, corner after corner
            for i in range(k):
                r = find_root(up, i)
                up[i] = r
                if r == i:
                    row_group[first + i] = <int32_t> n_groups
                    n_groups += 1
                    total[i, 0], total[i, 1], total[i, 2] = 0.0, 0.0, 0.0
                else:
                    row_group[first + i] = row_group[first + r]
                for j in range(3):
                    total[r, j] += here[i].normal[j]
            # each group's unit normal
            for i in range(k):
                if up[i] != i:
                    continue
                for j in range(3):
                    summed[j] = <real> total[i, j]
                length = root(dot3(summed, summed))
                g = row_group[first + i]
                for j in range(3):
                    unit_n[i, j] = summed[j] / length if length > 0 else 0.0
                    if g < capacity:
                        group_n[g, j] = unit_n[i, j]
            # a vertex takes its first corner's group; a second group splits it
            for i in range(k):
                v = here[i].vertex
                if vertex_group[v] < 0:
                    vertex_group[v] = row_group[first + i]
                    for j in range(3):
                        vertex_n[v, j] = unit_n[up[i], j]
                elif vertex_group[v] != row_group[first + i]:
                    split = True
    return n_groups, split


cdef Py_ssize_t position_pairs(const CornerAt *here, const int32_t *groups, Py_ssize_t k,
                               Entry *pairs) noexcept nogil:
    """The (vertex, group, corner) entries of the k corners at one position, sorted."""
    cdef Py_ssize_t i
    for i in range(k):
        pairs[i].major, pairs[i].minor, pairs[i].member = here[i].vertex, groups[i], i
    sort_entries(pairs, k)
    return k


def split_vertices(const int64_t[::1] start, const unsigned char[::1] table,
                   const int32_t[::1] row_group, const real[:, ::1] group_n,
                   int64_t[::1] pairs, int64_t[::1] row_start, real[:, ::1] normals,
                   int64_t[::1] corners, int64_t[::1] vertex):
    """One new vertex per (mesh vertex, group) pair of the corners, in vertex order, then
    group order (normals.split_vertices), in two calls.

    start, table, row_group : the grouped corners (corner_groups); group_n : (g, 3) the
    groups' normals; pairs : int64 scratch of 3 times the most corners at one position.
    First call (normals empty): row_start (v + 1,) int64, zero on entry, out: the first
    new vertex of each mesh vertex; returns the number of new vertices. Second call:
    normals (n, 3), corners (3f,) and vertex (n,) int64, out: the new vertices' normals,
    each corner's new vertex, and each new vertex's mesh vertex.
    The groups of one vertex lie at one position, where this numbering orders them by
    their lowest corner, as normals.corner_groups does.
    """
    cdef Py_ssize_t n_positions = start.shape[0] - 1, n_vertices = row_start.shape[0] - 1
    cdef Py_ssize_t p, t, k, i
    cdef int64_t row = -1, rank = 0
    cdef const CornerAt *at = <const CornerAt *> &table[0]
    cdef Entry *pair = <Entry *> &pairs[0]
    cdef bint fill = normals.shape[0] > 0
    cdef int j
    with nogil:
        for p in range(n_positions):
            k = position_pairs(&at[start[p]], &row_group[start[p]], start[p + 1] - start[p],
                               pair)
            for t in range(k):
                if t == 0 or pair[t].major != pair[t - 1].major:
                    rank = 0                               # a vertex's first group
                elif pair[t].minor != pair[t - 1].minor:
                    rank += 1                              # its next group
                else:
                    if fill:
                        corners[at[start[p] + pair[t].member].corner] = row
                    continue
                if not fill:
                    row_start[pair[t].major + 1] += 1
                    continue
                row = row_start[pair[t].major] + rank
                for j in range(3):
                    normals[row, j] = group_n[pair[t].minor, j]
                vertex[row] = pair[t].major
                corners[at[start[p] + pair[t].member].corner] = row
        if not fill:
            for i in range(n_vertices):
                row_start[i + 1] += row_start[i]
    return row_start[n_vertices]
