"""Per visible point: barycentrics at the pixel, Phong and Gouraud shading.

The twins of hsr.visibility.face_barycentrics (pipeline.raster.barycentrics_at), of
shading.shader's Phong block (shader.interpolate_rows, light.illuminate_rows) and of its
Gouraud interpolation: the same formulas, term by term in numpy's order and dtype, so
the bits are the numpy stage's. `floating` is float32 or float64 (the render's
precision); every constant is cast to it, as numpy casts a Python scalar to the array's
dtype.

The powers of the illumination model (Phong's max(R.V, 0)^n, Warn's max(-L.S, 0)^m) are
not here: numpy computes them with its own SIMD pow, whose last bit a C pow does not
always give. So Phong shading is two passes over a block of points, with numpy's pow in
between: `phong_light_terms` writes, per light and point, N.L, the clamped R.V, the
attenuation and Warn's base; `phong_combine` sums the model's terms from them.
"""

from libc.math cimport fabs, sqrt, sqrtf
from libc.stdint cimport int8_t, int64_t, uint8_t

ctypedef fused floating:
    float
    double

cdef enum:
    # light kinds of `light_kind` (only the lights that are not ambient; light.KERNEL_KINDS)
    DIRECTIONAL = 0
    POINT = 1
    SPOT = 2
    # bits of `light_flags`: the terms of f_att = 1 / (a0 + a1 d + a2 d^2) present, flaps
    LINEAR_TERM = 1
    QUADRATIC_TERM = 2
    HAS_FLAPS = 4
    # bits of the per-point `light_mask`: inside Warn's cone, inside every flap; the
    # base of max(R.V, 0)^n or of max(-L.S, 0)^m is 0 (its power, exactly 0^n = 0 for
    # n > 0 and 1 for n = 0, is taken here: numpy's pow is slow at 0)
    IN_CONE = 1
    IN_FLAPS = 2
    ZERO_HIGHLIGHT = 4
    ZERO_WARN = 8
    # pipeline.raster's triangle kinds: how the clipped triangle's corners sit in the face
    SWAP12 = 1
    GENERAL = 2
    # points per step of phong_light_terms (its coordinate rows stay in the L1 cache)
    CHUNK = 256


cdef inline floating root(floating x) noexcept nogil:
    """sqrt in the dtype (IEEE, correctly rounded, as np.sqrt)."""
    if floating is float:
        return sqrtf(x)
    else:
        return sqrt(x)


cdef inline floating at_least_zero(floating x) noexcept nogil:
    """np.maximum(x, 0.0): NaN stays NaN, -0.0 becomes +0.0."""
    if x > 0 or x != x:
        return x
    return 0


cdef inline floating at_most_one(floating x) noexcept nogil:
    """np.minimum(x, 1.0): NaN stays NaN."""
    if x < 1 or x != x:
        return x
    return 1


cdef inline floating clip01(floating x) noexcept nogil:
    """np.clip(x, 0.0, 1.0): NaN and -0.0 stay as they are."""
    if x < 0:
        return 0
    if x > 1:
        return 1
    return x


cdef inline floating larger(floating a, floating b) noexcept nogil:
    """np.maximum(a, b): NaN if either is NaN."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


cdef inline floating dot3(floating a0, floating a1, floating a2,
                          floating b0, floating b1, floating b2) noexcept nogil:
    """a . b in light.dot3's order (np.einsum's: (x0 y0 + x2 y2) + x1 y1 in float64,
    left to right in float32)."""
    if floating is double:
        return (a0 * b0 + a2 * b2) + a1 * b1
    else:
        return (a0 * b0 + a1 * b1) + a2 * b2


cdef inline floating dot_vector(floating a0, floating a1, floating a2,
                                floating b0, floating b1, floating b2) noexcept nogil:
    """a . v term by term, left to right (light.dot_vector)."""
    return (a0 * b0 + a1 * b1) + a2 * b2


# --------------------------------------------------------------------------- barycentrics

cdef inline void barycentric(floating x, floating y, int64_t t, const floating* grad,
                             const floating* x0, const floating* y0,
                             const floating* q_corner, const int8_t* kind,
                             bint perspective, floating* b, floating* q_out) noexcept nogil:
    """b (3,) barycentrics of (x, y) in the face of triangle t, and q = 1/w there.

    raster.barycentrics_at: lambda from the triangle's gradients, clamped to the triangle
    and renormalised (1/3 each where all three clamp to 0); perspective-correct
    b_k = lambda_k q_k / sum lambda_j q_j, or the screen-space lambda. Then in the face
    (visibility.face_barycentrics): a rewound triangle (SWAP12) swaps corners 1 and 2; a
    clipped piece (GENERAL) is left to the caller's product with its corner matrix.
    """
    cdef floating one = 1, third = <floating>(1.0 / 3.0)
    cdef floating dx = x - x0[t]
    cdef floating dy = y - y0[t]
    cdef floating lam1 = grad[4 * t] * dx + grad[4 * t + 1] * dy
    cdef floating lam2 = grad[4 * t + 2] * dx + grad[4 * t + 3] * dy
    cdef floating lam0 = one - lam1 - lam2
    lam0, lam1, lam2 = clip01(lam0), clip01(lam1), clip01(lam2)
    cdef floating total = lam0 + lam1 + lam2
    if total > 0:
        lam0, lam1, lam2 = lam0 / total, lam1 / total, lam2 / total
    else:
        lam0 = lam1 = lam2 = third
    cdef floating lq0 = lam0 * q_corner[3 * t]
    cdef floating lq1 = lam1 * q_corner[3 * t + 1]
    cdef floating lq2 = lam2 * q_corner[3 * t + 2]
    cdef floating q = lq0 + lq1 + lq2
    if perspective:
        lam0, lam1, lam2 = lq0 / q, lq1 / q, lq2 / q
    b[0] = lam0
    if kind[t] == SWAP12:
        b[1], b[2] = lam2, lam1
    else:
        b[1], b[2] = lam1, lam2
    q_out[0] = q


def pixel_barycentrics(const int64_t[::1] pixels, int64_t width, int64_t band_y0,
                       const int64_t[::1] tri, const floating[:, ::1] grad,
                       const floating[::1] x0, const floating[::1] y0,
                       const floating[:, ::1] q_corner, const int8_t[::1] kind,
                       bint perspective, floating[:, ::1] bary, floating[::1] q):
    """Barycentrics in the face and q = 1/w at the centres of m covered pixels.

    pixels : (m,) row-major indices in a band `width` wide whose first row is image row
    band_y0; tri : (m,) index into the ScreenTriangles, whose setup gives grad (n, 4),
    x0, y0 (n,), q_corner (n, 3) (the corners' 1/w) and kind (n,) int8. Writes bary
    (m, 3) and q (m,); returns how many points lie in GENERAL (clipped) triangles.
    """
    cdef Py_ssize_t i, m = pixels.shape[0]
    cdef int64_t p, general = 0
    cdef floating half = 0.5
    if m == 0:
        return 0
    with nogil:
        for i in range(m):
            p = pixels[i]
            # the pixel centre (x + 0.5, y + 0.5)
            barycentric(<floating>(p % width) + half, <floating>(p // width + band_y0) + half,
                        tri[i], &grad[0, 0], &x0[0], &y0[0], &q_corner[0, 0], &kind[0],
                        perspective, &bary[i, 0], &q[i])
            general += kind[tri[i]] == GENERAL
    return general


def point_barycentrics(const floating[::1] x, const floating[::1] y, const int64_t[::1] tri,
                       const floating[:, ::1] grad, const floating[::1] x0,
                       const floating[::1] y0, const floating[:, ::1] q_corner,
                       const int8_t[::1] kind, bint perspective, floating[:, ::1] bary,
                       floating[::1] q):
    """pixel_barycentrics at points (x, y) (m,) of the screen instead of pixel centres."""
    cdef Py_ssize_t i, m = x.shape[0]
    cdef int64_t general = 0
    if m == 0:
        return 0
    with nogil:
        for i in range(m):
            barycentric(x[i], y[i], tri[i], &grad[0, 0], &x0[0], &y0[0], &q_corner[0, 0],
                        &kind[0], perspective, &bary[i, 0], &q[i])
            general += kind[tri[i]] == GENERAL
    return general


# --------------------------------------------------------------------------- Phong

cdef inline void normalise_rows(floating* x, floating* y, floating* z,
                                Py_ssize_t count) noexcept nogil:
    """Vectors (x, y, z) (count,) / their length, zero where it is not > 0
    (light.unit_rows)."""
    cdef Py_ssize_t k
    cdef floating length, safe, zero = 0
    for k in range(count):
        length = root(dot3(x[k], y[k], z[k], x[k], y[k], z[k]))
        safe = length if length > 0 else 1
        x[k] = x[k] / safe if length > 0 else zero
        y[k] = y[k] / safe if length > 0 else zero
        z[k] = z[k] / safe if length > 0 else zero


def phong_light_terms(const int64_t[::1] face, const floating[:, ::1] bary,
                      const int64_t[:, ::1] corners, const int64_t[:, ::1] normal_corners,
                      const floating[:, ::1] positions, const floating[:, ::1] normals,
                      const uint8_t[::1] lit_behind, const int64_t[::1] face_object,
                      const floating[::1] ks_table, const floating[::1] eye,
                      const int64_t[::1] light_kind, const int64_t[::1] light_flags,
                      const floating[:, ::1] light_vector, const floating[:, ::1] attenuation,
                      const floating[:, ::1] spot_axis, const double[::1] cutoff_cos,
                      const floating[:, :, ::1] frame, const floating[:, :, ::1] flap_range,
                      const uint8_t[:, ::1] flap_axis, floating[:, ::1] n_dot_l,
                      floating[:, ::1] r_dot_v, floating[:, ::1] gain, floating[:, ::1] warn_base,
                      uint8_t[:, ::1] light_mask):
    """The first pass of Phong shading at m points: the geometry of each light.

    face : (m,) face ids; bary : (m, 3) barycentrics in them. corners, normal_corners :
    (f, 3) rows of positions (v, 3) and normals (v', 3) per face corner (a face's or a
    vertex's values in one cache line, as the points' gathers want them); lit_behind :
    (f,) 1 where the normal is flipped toward the eye, or (0,); face_object : (f,), or
    (0,) for one object; ks_table : (objects,); eye : (3,). Per light l that is not
    ambient: light_kind, light_flags; light_vector (l, 3), the unit vector towards a
    directional light or a point light's position; attenuation (l, 3) a0, a1, a2;
    spot_axis (l, 3) the spot's unit direction S, cutoff_cos (l,) float64; frame
    (l, 3, 3) the light's axes as rows, flap_range (l, 3, 2) lo and hi, flap_axis (l, 3)
    which axes have flaps.

    Writes (l, m): n_dot_l N.L; r_dot_v min(max(R.V, 0), 1) with R = 2 (N.L) N - L where
    ks > 0; gain f_att = 1 / max(a0 + a1 d + a2 d^2, 1e-12) (point, spot); warn_base
    max(-L.S, 0) inside a spot's cone; light_mask IN_CONE, IN_FLAPS, ZERO_HIGHLIGHT,
    ZERO_WARN bits. Where a base is 0 or not used, it is 1 (a fast pow). Returns the number
    of points with ks > 0.

    The points go CHUNK at a time, each step a short loop over the chunk's points held
    as coordinate rows, so the steps of neighbouring points overlap in the CPU (one
    point's chain of divisions and roots alone would leave it idle).
    """
    cdef Py_ssize_t start, i, k, j, c, count, a, lights = light_kind.shape[0]
    cdef Py_ssize_t m = face.shape[0]
    cdef int64_t f, i0, i1, i2, specular_points = 0
    cdef floating p[3][CHUNK]           # position, normal, V and L of the chunk's points
    cdef floating n[3][CHUNK]
    cdef floating v[3][CHUNK]
    cdef floating to_light[3][CHUNK]
    cdef uint8_t specular[CHUNK]
    cdef floating w0, w1, w2, o0, o1, o2, scale, divisor, length, distance, denominator
    cdef floating ndl, twice, r0, r1, r2, cos_angle, coord, base
    cdef floating smallest = <floating>(1.0 / 1e12)   # light.MAX_ATTENUATION_GAIN
    cdef uint8_t mask
    if m == 0:
        return 0
    with nogil:
        start = 0
        while start < m:
            count = min(<Py_ssize_t>CHUNK, m - start)
            # position and normal interpolated (Phong 1975)
            for k in range(count):
                i = start + k
                f = face[i]
                w0, w1, w2 = bary[i, 0], bary[i, 1], bary[i, 2]
                # summed corner 0, 1, 2 in order (shader.interpolate_rows)
                i0, i1, i2 = corners[f, 0], corners[f, 1], corners[f, 2]
                for c in range(3):
                    p[c][k] = w0 * positions[i0, c]
                    p[c][k] += w1 * positions[i1, c]
                    p[c][k] += w2 * positions[i2, c]
                i0, i1, i2 = normal_corners[f, 0], normal_corners[f, 1], normal_corners[f, 2]
                for c in range(3):
                    n[c][k] = w0 * normals[i0, c]
                    n[c][k] += w1 * normals[i1, c]
                    n[c][k] += w2 * normals[i2, c]
                specular[k] = ks_table[face_object[f] if face_object.shape[0] else 0] > 0
                specular_points += specular[k]
            # the normal renormalised, flipped toward the eye on a face lit from behind
            normalise_rows(n[0], n[1], n[2], count)
            if lit_behind.shape[0]:
                for k in range(count):
                    if lit_behind[face[start + k]]:
                        for c in range(3):
                            n[c][k] = -n[c][k]
            # V, towards the eye
            for c in range(3):
                for k in range(count):
                    v[c][k] = eye[c] - p[c][k]
            normalise_rows(v[0], v[1], v[2], count)
            for j in range(lights):
                if light_kind[j] == DIRECTIONAL:
                    for c in range(3):
                        for k in range(count):
                            to_light[c][k] = light_vector[j, c]
                    for k in range(count):
                        light_mask[j, start + k] = IN_CONE | IN_FLAPS
                else:
                    for k in range(count):
                        i = start + k
                        # the offset scaled by its largest component: d^2 cannot overflow
                        o0 = light_vector[j, 0] - p[0][k]
                        o1 = light_vector[j, 1] - p[1][k]
                        o2 = light_vector[j, 2] - p[2][k]
                        scale = larger(larger(fabs(o0), fabs(o1)), fabs(o2))
                        divisor = scale if scale > 0 else 1
                        o0, o1, o2 = o0 / divisor, o1 / divisor, o2 / divisor
                        length = root(dot3(o0, o1, o2, o0, o1, o2))
                        if length > 0:
                            to_light[0][k] = o0 / length
                            to_light[1][k] = o1 / length
                            to_light[2][k] = o2 / length
                        else:
                            to_light[0][k] = to_light[1][k] = to_light[2][k] = 0
                        distance = scale * length
                        # f_att = 1 / (a0 + a1 d + a2 d^2), an absent term dropped (no 0 inf)
                        denominator = attenuation[j, 0]
                        if light_flags[j] & LINEAR_TERM:
                            denominator = denominator + attenuation[j, 1] * distance
                        if light_flags[j] & QUADRATIC_TERM:
                            denominator = denominator + attenuation[j, 2] * distance * distance
                        gain[j, i] = 1 / larger(denominator, smallest)
                    for k in range(count):
                        i = start + k
                        mask = IN_CONE | IN_FLAPS
                        if light_kind[j] == SPOT:
                            # Warn: max(-L.S, 0)^m inside the cutoff cone (the power: numpy's)
                            cos_angle = -dot_vector(to_light[0][k], to_light[1][k],
                                                    to_light[2][k], spot_axis[j, 0],
                                                    spot_axis[j, 1], spot_axis[j, 2])
                            base = at_least_zero(cos_angle)
                            if not (<double>cos_angle >= cutoff_cos[j]):
                                mask &= ~IN_CONE
                                base = 1                     # not used: outside, 0
                            elif base == 0:
                                mask |= ZERO_WARN
                                base = 1
                            warn_base[j, i] = base
                        if light_flags[j] & HAS_FLAPS:
                            # Warn's flaps: lo <= the point's coordinate <= hi, light frame
                            o0 = p[0][k] - light_vector[j, 0]
                            o1 = p[1][k] - light_vector[j, 1]
                            o2 = p[2][k] - light_vector[j, 2]
                            for a in range(3):
                                if flap_axis[j, a]:
                                    coord = dot_vector(o0, o1, o2, frame[j, a, 0],
                                                       frame[j, a, 1], frame[j, a, 2])
                                    if not (coord >= flap_range[j, a, 0]
                                            and coord <= flap_range[j, a, 1]):
                                        mask &= ~IN_FLAPS
                        light_mask[j, i] = mask
                for k in range(count):
                    i = start + k
                    ndl = dot3(n[0][k], n[1][k], n[2][k],
                               to_light[0][k], to_light[1][k], to_light[2][k])
                    n_dot_l[j, i] = ndl
                    if specular[k]:
                        # Phong's reflection vector R = 2 (N.L) N - L
                        twice = 2 * ndl
                        r0 = twice * n[0][k] - to_light[0][k]
                        r1 = twice * n[1][k] - to_light[1][k]
                        r2 = twice * n[2][k] - to_light[2][k]
                        base = at_most_one(at_least_zero(
                            dot3(r0, r1, r2, v[0][k], v[1][k], v[2][k])))
                        if base == 0:
                            light_mask[j, i] |= ZERO_HIGHLIGHT
                            base = 1
                        r_dot_v[j, i] = base
                    else:
                        r_dot_v[j, i] = 1                # not used: no highlight
            start += CHUNK
    return specular_points


def phong_combine(const int64_t[::1] face, const int64_t[::1] face_object,
                  const floating[:, ::1] color_table, const floating[::1] ka_table,
                  const floating[::1] kd_table, const floating[::1] ks_table,
                  const floating[::1] shininess_table, const floating[::1] ambient,
                  const int64_t[::1] light_kind, const int64_t[::1] light_flags,
                  const floating[:, ::1] light_color,
                  const floating[:, ::1] n_dot_l, const floating[:, ::1] highlight_power,
                  const floating[:, ::1] gain, const floating[:, ::1] warn_power,
                  const double[::1] warn_exponent, const uint8_t[:, ::1] light_mask,
                  bint any_specular, floating[:, ::1] out):
    """The second pass of Phong shading: out (m, 3) linear RGB (not clamped),

        I = ka Ia C + sum_l f_att Il [ kd C max(N.L, 0) + ks max(R.V, 0)^n ]

    per channel, the specular term only where N.L > 0 and ks > 0, each light's Il scaled
    by its Warn factor (warn_power inside the cone, 0 outside) and flaps. face_object
    (f,), or (0,) for one object; color_table (objects, 3), ka, kd, ks, shininess
    tables (objects,); ambient (3,) the sum of the ambient lights; light_color (l, 3);
    n_dot_l, gain, light_mask as phong_light_terms wrote them; highlight_power (l, m)
    max(R.V, 0)^n, warn_power (l, m) max(-L.S, 0)^m (numpy's pow of its bases),
    warn_exponent (l,) m. any_specular: whether some point has ks > 0 (else the
    specular term is not added at all).
    """
    cdef Py_ssize_t i, j, c, lights = light_kind.shape[0], m = face.shape[0]
    cdef int64_t obj
    cdef floating intensity[3]
    cdef floating kd_lit, highlight, g, term, ks, power, zero = 0, one = 1
    with nogil:
        for i in range(m):
            obj = face_object[face[i]] if face_object.shape[0] else 0
            ks = ks_table[obj]
            for c in range(3):                           # ambient: ka Ia C
                intensity[c] = (ka_table[obj] * ambient[c]) * color_table[obj, c]
            for j in range(lights):
                kd_lit = at_least_zero(n_dot_l[j, i]) * kd_table[obj]   # Lambert
                highlight = zero
                if ks > 0 and n_dot_l[j, i] > 0:         # Phong's highlight
                    power = highlight_power[j, i]
                    if light_mask[j, i] & ZERO_HIGHLIGHT:   # 0^n
                        power = zero if shininess_table[obj] > 0 else one
                    highlight = ks * power
                g = gain[j, i]
                if light_kind[j] == SPOT:
                    power = zero                         # outside the cone
                    if light_mask[j, i] & IN_CONE:
                        power = warn_power[j, i]
                        if light_mask[j, i] & ZERO_WARN:     # 0^m
                            power = zero if warn_exponent[j] > 0 else one
                    g = g * power
                if light_flags[j] & HAS_FLAPS:
                    g = g * (<floating>1 if light_mask[j, i] & IN_FLAPS else zero)
                for c in range(3):
                    term = kd_lit * color_table[obj, c]
                    if any_specular:
                        term = term + highlight
                    # f_att Il [ ... ]; a directional light's gain is 1
                    if light_kind[j] == DIRECTIONAL:
                        term = term * light_color[j, c]
                    else:
                        term = term * (g * light_color[j, c])
                    intensity[c] += term
            for c in range(3):
                out[i, c] = intensity[c]


# --------------------------------------------------------------------------- Gouraud

def gouraud(const int64_t[::1] face, const floating[:, ::1] bary,
            const int64_t[:, ::1] corners, const floating[:, ::1] colors,
            const floating[:, ::1] colors_behind, const uint8_t[::1] lit_behind,
            floating[:, ::1] out):
    """Gouraud shading at m points: out (m, 3) = sum_k bary[:, k] colors[corner k].

    face : (m,) face ids; bary : (m, 3); corners : (f, 3) rows of colors (v, 3), the
    vertices' clamped colours; colors_behind : (v, 3) those lit with flipped normals,
    taken where lit_behind (f,) is 1 (both (0, ...) when no face is lit from behind).
    Summed as np.einsum("mk,mkc->mc") sums: from 0, corner 0, 1, 2 in order.
    """
    cdef Py_ssize_t i, c, m = face.shape[0]
    cdef int64_t f, i0, i1, i2
    cdef floating w0, w1, w2, total
    cdef const floating* table
    if m == 0:
        return
    with nogil:
        for i in range(m):
            f = face[i]
            w0, w1, w2 = bary[i, 0], bary[i, 1], bary[i, 2]
            i0, i1, i2 = corners[f, 0], corners[f, 1], corners[f, 2]
            table = &colors_behind[0, 0] if lit_behind.shape[0] and lit_behind[f] \
                else &colors[0, 0]
            for c in range(3):
                total = 0
                total += w0 * table[3 * i0 + c]
                total += w1 * table[3 * i1 + c]
                total += w2 * table[3 * i2 + c]
                out[i, c] = total
