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


cdef inline bint same_position(const real[:, ::1] vertices, Py_ssize_t i,
                               Py_ssize_t j) noexcept nogil:
    """Whether vertices i and j have equal coordinate bits (mesh.coincident_groups)."""
    return (coordinate_bits(vertices[i, 0]) == coordinate_bits(vertices[j, 0]) and
            coordinate_bits(vertices[i, 1]) == coordinate_bits(vertices[j, 1]) and
            coordinate_bits(vertices[i, 2]) == coordinate_bits(vertices[j, 2]))


def hash_groups(const real[:, ::1] vertices, const uint64_t[::1] hashes,
                int64_t[::1] table, int shift, int64_t[::1] group, int64_t[::1] first):
    """Each vertex's position (coincident_groups' partition), numbered in the order the
    positions first occur, through an open-addressing table on the position hashes.

    vertices : (v, 3); hashes : (v,) their position_hashes; table : (2^t,) int64, -1 on
    entry, 2^t >= 2 v, and shift = 64 - t (a row is the top t bits of hash times the
    golden ratio, then the next rows in turn). Two vertices are one position where their
    coordinate bits are equal: a hash shared by two positions only costs a probe.
    group : (v,) out; first : (v,) out, in its first k rows the first vertex of each
    position. Returns k, the number of positions.
    """
    cdef Py_ssize_t n = vertices.shape[0], i
    cdef uint64_t mask = table.shape[0] - 1, row
    cdef int64_t j, k = 0
    with nogil:
        for i in range(n):
            row = (hashes[i] * 0x9E3779B97F4A7C15ULL) >> shift
            while True:
                j = table[row]
                if j < 0:                              # a new position
                    table[row], group[i], first[k] = i, k, i
                    k += 1
                    break
                if hashes[j] == hashes[i] and same_position(vertices, i, j):
                    group[i] = group[j]
                    break
                row = (row + 1) & mask
    return k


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


cdef struct Corner:
    # one face corner at the position being grouped, as read from the mesh
    int64_t corner      # c = 3 face + k
    int64_t vertex      # the mesh vertex of the corner, faces[face, k]
    int64_t next        # the welded positions of corners k + 1 and k - 1 of the face:
    int64_t previous    # the far ends of the edge slots leaving and arriving at c
    double normal[3]    # the face's normal


cdef struct LastEnd:
    # a row of the table of the edge ends met so far at one position, by far end
    int64_t stamp       # the position it was written at (a row of an earlier one is free)
    int64_t major       # the far end
    int64_t end         # the latest end (in slot order) with that far end


cdef enum:
    LAST_ENDS = 64      # rows of that table, 2^6 ...
    HASHED_ENDS = 32    # ... at most half of them used: more ends are sorted instead
    PREFETCH_CORNERS = 24   # how many corners ahead corner_groups asks for their faces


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


CORNER_BYTES = sizeof(Corner)


def position_corners(const int64_t[::1] position, int64_t[::1] start, int32_t[::1] order):
    """The corners at each welded position, in corner order (a counting sort).

    position : (3f,) welded position of each corner, in 0..p-1; start : (p + 1,) int64,
    out: the corners at position P are order[start[P]:start[P + 1]]; order : (3f,) int32,
    out. Returns the largest number of corners at one position.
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
            order[start[position[c]]] = <int32_t> c
            start[position[c]] += 1
        for i in range(n_positions, 0, -1):       # back to each position's first corner
            start[i] = start[i - 1]
        start[0] = 0
    return most


cdef inline void read_corner(int64_t c, const int64_t *position, const int64_t *vertex,
                             const real *face_n, Corner *out) noexcept nogil:
    """Corner c's vertex, the far ends of its two edges and its face's normal."""
    cdef int64_t f = c // 3
    out.corner, out.vertex = c, vertex[c]
    out.next, out.previous = position[next_corner(c)], position[previous_corner(c)]
    out.normal[0], out.normal[1], out.normal[2] = face_n[3 * f], face_n[3 * f + 1], \
        face_n[3 * f + 2]


cdef inline void add_end(Entry *end, Py_ssize_t *m, int64_t p, int64_t major, int64_t slot,
                         Py_ssize_t member) noexcept nogil:
    """Append the end (major, slot, member) unless the edge collapses (far end at p)."""
    if major != p:
        end[m[0]].major, end[m[0]].minor, end[m[0]].member = major, slot, member
        m[0] += 1


cdef Py_ssize_t edge_ends(const Corner *here, Py_ssize_t k, int64_t p, Entry *end,
                          bint *in_slot_order) noexcept nogil:
    """The ends at position p of the edge slots through its k corners (in corner order):
    the slot leaving each corner c (slot c, to next) and the one arriving at it (slot
    previous_corner(c), from previous); a collapsed edge (far end p too) has none.

    The two slots of one face are listed in slot order, and the faces come in corner
    order, so the ends are in slot order unless two corners here share a face (a face
    with a collapsed edge): `in_slot_order` says which. Returns their number.
    """
    cdef Py_ssize_t m = 0, i
    cdef int64_t c, face = -1
    in_slot_order[0] = True
    for i in range(k):
        c = here[i].corner
        if c // 3 == face:
            in_slot_order[0] = False
        face = c // 3
        if c % 3 == 0:                    # slots c, then c + 2 (arriving at c)
            add_end(end, &m, p, here[i].next, c, i)
            add_end(end, &m, p, here[i].previous, c + 2, i)
        else:                             # slots c - 1 (arriving at c), then c
            add_end(end, &m, p, here[i].previous, c - 1, i)
            add_end(end, &m, p, here[i].next, c, i)
    return m


cdef inline bint is_zero(const double *n) noexcept nogil:
    return n[0] == 0 and n[1] == 0 and n[2] == 0


cdef inline bint join_if_smooth(const Corner *here, int64_t *up, Py_ssize_t a,
                                Py_ssize_t b, double cos_min) noexcept nogil:
    """Join corners a and b (under the lower root) when their faces are smooth across
    the edge: N_1 . N_2 >= cos(angle) in float64 (smooth_edges), or a zero normal.
    Whether two trees became one."""
    cdef const double *n1 = here[a].normal
    cdef const double *n2 = here[b].normal
    cdef double cos = (n1[0] * n2[0] + n1[2] * n2[2]) + n1[1] * n2[1]
    if not (cos >= cos_min or is_zero(n1) or is_zero(n2)):
        return False
    # the corners here are in corner order, so a root is the lowest corner of its tree
    a, b = find_root(up, a), find_root(up, b)
    if a < b:
        up[b] = a
    elif b < a:
        up[a] = b
    return a != b


cdef inline uint64_t last_row(int64_t major) noexcept nogil:
    """The first row of the table of ends to look at for a far end (Fibonacci hashing:
    the top 6 bits of the product, for LAST_ENDS = 2^6 rows)."""
    return (<uint64_t> major * 0x9E3779B97F4A7C15ULL) >> (64 - 6)


cdef Py_ssize_t pair_ends_in_slot_order(const Corner *here, int64_t *up, const Entry *end,
                                        Py_ssize_t m, int64_t p, LastEnd *last,
                                        double cos_min) noexcept nogil:
    """Pair each end (in slot order) with the latest earlier end of the same far end:
    the neighbours of the (far end, slot) order, as sorting would pair them, found
    through a table of LAST_ENDS rows by far end (open addressing; m <= HASHED_ENDS).
    Returns the number of joins that made two trees one."""
    cdef Py_ssize_t e, joined = 0
    cdef uint64_t row
    for e in range(m):
        row = last_row(end[e].major)
        while last[row].stamp == p and last[row].major != end[e].major:
            row = (row + 1) & (LAST_ENDS - 1)
        if last[row].stamp == p:
            joined += join_if_smooth(here, up, end[last[row].end].member, end[e].member,
                                     cos_min)
            last[row].end = e
        else:
            last[row].stamp, last[row].major, last[row].end = p, end[e].major, e
    return joined


cdef Py_ssize_t pair_sorted_ends(const Corner *here, int64_t *up, Entry *end, Py_ssize_t m,
                                 double cos_min) noexcept nogil:
    """Sort the ends by (far end, slot) and pair neighbours of one far end. Returns the
    number of joins that made two trees one."""
    cdef Py_ssize_t j, joined = 0
    sort_entries(end, m)
    for j in range(m - 1):
        if end[j].major == end[j + 1].major:
            joined += join_if_smooth(here, up, end[j].member, end[j + 1].member, cos_min)
    return joined


def corner_groups(const int64_t[::1] start, const int32_t[::1] order,
                  const int64_t[::1] position, const int64_t[::1] vertex,
                  const real[:, ::1] face_n, double cos_min, unsigned char[::1] corners,
                  int64_t[::1] ends, int64_t[::1] parent, double[:, ::1] total,
                  real[:, ::1] unit_n, int32_t[::1] row_group, real[:, ::1] group_n,
                  int64_t[::1] vertex_group, real[:, ::1] vertex_n,
                  unsigned char[::1] vertex_split):
    """The smoothing groups of the corners (normals.corner_groups), their unit normals,
    and each vertex's group and normal.

    start, order : the corners at each position (position_corners); position, vertex :
    (3f,) the welded position and the mesh vertex of each corner; face_n : (f, 3);
    cos_min : the cosine of the crease angle (less the tolerance); corners, ends, parent,
    total, unit_n : scratch of CORNER_BYTES, 6, 1, (1, 3) and (1, 3) times the most
    corners at one position (ends holds an Entry, three int64, for each of two slots per
    corner); row_group : (3f,) int32, out: the group of each row of order; group_n :
    (capacity, 3), out: the groups' unit normals, those that fit; vertex_group : (v,)
    int64, -1 on entry, out: the group of each vertex's first corner; vertex_n : (v, 3),
    zero on entry, out: that group's normal (a vertex of no face keeps zero);
    vertex_split : (v,) zero on entry, out: 1 for each vertex with corners in two groups
    or more. Returns (number of groups, whether some vertex must be split).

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
    cdef Py_ssize_t n = order.shape[0], p, i, j, k, m, r, joined, ahead = 0
    cdef int64_t v, g, c, first, n_groups = 0
    cdef Corner *here = <Corner *> &corners[0]
    cdef Entry *end = <Entry *> &ends[0]
    cdef int64_t *up = &parent[0]
    cdef const int64_t *at = &position[0]
    cdef const int64_t *vertex_of = &vertex[0]
    cdef const real *normal_of = &face_n[0, 0]
    cdef LastEnd last[LAST_ENDS]
    cdef real length
    cdef real summed[3]
    cdef bint split = False, in_slot_order
    for i in range(LAST_ENDS):
        last[i].stamp = -1
    with nogil:
        for p in range(n_positions):
            first = start[p]
            k = start[p + 1] - first
            # the faces of the corners a few positions on, read while these are grouped
            while ahead < n and ahead < first + k + PREFETCH_CORNERS:
                c = order[ahead]
                prefetch(&at[c - c % 3])
                prefetch(&normal_of[c - c % 3])
                prefetch(&vertex_of[c])
                ahead += 1
            for i in range(k):
                read_corner(order[first + i], at, vertex_of, normal_of, &here[i])
                up[i] = i
            m = edge_ends(here, k, p, end, &in_slot_order)
            if in_slot_order and m <= HASHED_ENDS:
                joined = pair_ends_in_slot_order(here, up, end, m, p, last, cos_min)
            else:
                joined = pair_sorted_ends(here, up, end, m, cos_min)
            if k and joined == k - 1:       # one group here (the common case)
                g = n_groups
                n_groups += 1
                for j in range(3):
                    total[0, j] = 0.0
                for i in range(k):
                    row_group[first + i] = <int32_t> g
                    for j in range(3):
                        total[0, j] += here[i].normal[j]
                for j in range(3):
                    summed[j] = <real> total[0, j]
                length = root(dot3(summed, summed))
                for j in range(3):
                    unit_n[0, j] = summed[j] / length if length > 0 else 0.0
                    if g < capacity:
                        group_n[g, j] = unit_n[0, j]
                for i in range(k):
                    v = here[i].vertex
                    if vertex_group[v] < 0:
                        vertex_group[v] = g
                        for j in range(3):
                            vertex_n[v, j] = unit_n[0, j]
                    elif vertex_group[v] != g:
                        split = True
                        vertex_split[v] = 1
                continue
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
                    vertex_split[v] = 1
    return n_groups, split


cdef Py_ssize_t position_pairs(const int32_t *corners, const int64_t *vertex,
                               const int32_t *groups, Py_ssize_t k,
                               Entry *pairs) noexcept nogil:
    """The (vertex, group, corner) entries of the k corners at one position, sorted."""
    cdef Py_ssize_t i
    for i in range(k):
        pairs[i].major, pairs[i].minor, pairs[i].member = vertex[corners[i]], groups[i], i
    sort_entries(pairs, k)
    return k


cdef inline int64_t one_vertex(const int32_t *corners, const int64_t *vertex,
                               Py_ssize_t k) noexcept nogil:
    """The mesh vertex of the k corners if they all share one, else -1 (or k == 0)."""
    cdef Py_ssize_t i
    if k == 0:
        return -1
    for i in range(1, k):
        if vertex[corners[i]] != vertex[corners[0]]:
            return -1
    return vertex[corners[0]]


def plain_vertices(const int64_t[::1] vertex_group, const unsigned char[::1] at_split,
                   int64_t[::1] row_start, const real[:, ::1] vertex_n,
                   const int64_t[::1] vertex, real[:, ::1] normals, int64_t[::1] corners,
                   int64_t[::1] new_vertex):
    """split_vertices' numbering at the vertices it is not asked for, in two calls.

    vertex_group : (v,) the group of each vertex's first corner, -1 for a vertex of no
    face; at_split : (v,) 1 for the vertices at the positions split_vertices numbers;
    every other vertex of a face gets one new vertex, with its group's normal vertex_n.
    First call (normals empty): row_start (v + 1,), the counts of split_vertices' first
    call, out: with a count of 1 for every such vertex, summed into the first new vertex
    of each mesh vertex; returns the number of new vertices. Second call: normals (n, 3)
    and new_vertex (n,), out at those vertices' rows; corners (3f,), out: every corner's
    vertex's first new vertex (split_vertices' second call then numbers its own).
    """
    cdef Py_ssize_t n_vertices = vertex_group.shape[0], n_corners = vertex.shape[0], v, c
    cdef int64_t row
    cdef int j
    if normals.shape[0] == 0:
        with nogil:
            for v in range(n_vertices):
                if vertex_group[v] >= 0 and not at_split[v]:
                    row_start[v + 1] = 1
            for v in range(n_vertices):
                row_start[v + 1] += row_start[v]
        return row_start[n_vertices]
    with nogil:
        for v in range(n_vertices):
            if vertex_group[v] >= 0 and not at_split[v]:
                row = row_start[v]
                for j in range(3):
                    normals[row, j] = vertex_n[v, j]
                new_vertex[row] = v
        for c in range(n_corners):
            corners[c] = row_start[vertex[c]]
    return row_start[n_vertices]


def split_vertices(const int64_t[::1] start, const int32_t[::1] order,
                   const int64_t[::1] vertex, const int32_t[::1] row_group,
                   const real[:, ::1] group_n, int64_t[::1] pairs, const int64_t[::1] at,
                   int64_t[::1] row_start, real[:, ::1] normals, int64_t[::1] corners,
                   int64_t[::1] new_vertex):
    """The new vertices of the positions `at`: one per (mesh vertex, group) pair of their
    corners, in vertex order, then group order (normals.split_vertices), in two calls.

    start, order, row_group : the grouped corners (corner_groups); vertex : (3f,) the
    mesh vertex of each corner; group_n : (g, 3) the groups' normals; pairs : int64
    scratch of 3 times the most corners at one position; at : (a,) int64 the positions
    to number (those with a vertex to split; compiled_crease_normals numbers the others).
    First call (normals empty): row_start (v + 1,) int64, zero on entry at the vertices
    of `at`, out: row_start[v + 1] = the number of new vertices of each mesh vertex
    there. Second call, with row_start the prefix sum (the first new vertex of each mesh
    vertex): normals (n, 3), corners (3f,) and new_vertex (n,) int64, out at the corners
    and new vertices of `at`: the new vertices' normals, each corner's new vertex, and
    each new vertex's mesh vertex.
    The groups of one vertex lie at one position, where this numbering orders them by
    their lowest corner, as normals.corner_groups does.
    """
    cdef Py_ssize_t n_at = at.shape[0], a, t, k
    cdef int64_t row = -1, rank = 0, v, low, p
    cdef Entry *pair = <Entry *> &pairs[0]
    cdef bint fill = normals.shape[0] > 0
    cdef int j
    with nogil:
        for a in range(n_at):
            p = at[a]
            k = start[p + 1] - start[p]
            v = one_vertex(&order[start[p]], &vertex[0], k)
            if v >= 0:
                # the position's corners all of one vertex (the common case): its groups
                # are numbered consecutively here from the lowest, so a group's rank among
                # the vertex's groups is its id less the lowest; no sort
                low = row_group[start[p]]
                for t in range(1, k):
                    low = min(low, <int64_t> row_group[start[p] + t])
                for t in range(k):
                    rank = row_group[start[p] + t] - low
                    if not fill:
                        row_start[v + 1] = max(row_start[v + 1], rank + 1)
                        continue
                    row = row_start[v] + rank
                    for j in range(3):
                        normals[row, j] = group_n[row_group[start[p] + t], j]
                    new_vertex[row] = v
                    corners[order[start[p] + t]] = row
                continue
            k = position_pairs(&order[start[p]], &vertex[0], &row_group[start[p]], k, pair)
            for t in range(k):
                if t == 0 or pair[t].major != pair[t - 1].major:
                    rank = 0                               # a vertex's first group
                elif pair[t].minor != pair[t - 1].minor:
                    rank += 1                              # its next group
                else:
                    if fill:
                        corners[order[start[p] + pair[t].member]] = row
                    continue
                if not fill:
                    row_start[pair[t].major + 1] += 1
                    continue
                row = row_start[pair[t].major] + rank
                for j in range(3):
                    normals[row, j] = group_n[pair[t].minor, j]
                new_vertex[row] = pair[t].major
                corners[order[start[p] + pair[t].member]] = row
