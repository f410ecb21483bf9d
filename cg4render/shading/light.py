"""Illumination: the Phong model with ambient, directional, point and Warn spot lights.

    I = ka Ia C + sum_l f_att Il [ kd C max(N.L, 0) + ks max(R.V, 0)^n ]

per channel, specular only where N.L > 0, R = 2 (N.L) N - L; f_att = 1 / (a0 + a1 d +
a2 d^2) for point and spot lights; a Warn spot scales Il by max(-L.S, 0)^m inside its
cutoff cone (0 outside) and Warn's flaps cut the light off outside a box in the light's
frame. Everything is vectorised over points, on coordinate rows: a vector field over m
points is held as (3, m), one contiguous row per axis, so every step is a contiguous
ufunc (no einsum, no strided column); the only loop is over the scene's lights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.geometry.vector import dot_rows3, unit
from cg4render.scene import Light

# a light exactly on the surface (d = 0, a0 = 0) would give f_att = inf: cap it
MAX_ATTENUATION_GAIN = 1e12


@dataclass
class Surface:
    """Points to light, with their material (one row per point).

    position : (m, 3) world; normal : (m, 3) unit (or zero: lit by ambient only)
    color : (m, 3) C; ka, kd, ks, shininess : (m,)
    """

    position: np.ndarray
    normal: np.ndarray
    color: np.ndarray
    ka: np.ndarray
    kd: np.ndarray
    ks: np.ndarray
    shininess: np.ndarray


@dataclass
class Material:
    """The material of m points: color (3, m) or (3, 1); ka, kd, ks, shininess (m,) or
    scalars (one material for every point)."""

    color: np.ndarray
    ka: np.ndarray
    kd: np.ndarray
    ks: np.ndarray
    shininess: np.ndarray


def illuminate(s: Surface, lights, eye: np.ndarray, stats=None) -> np.ndarray:
    """(m, 3) linear RGB intensity of each point under all lights (not clamped)."""
    m = len(s.position)
    out = np.empty((m, 3), dtype=s.position.dtype)
    material = Material(s.color.T, s.ka, s.kd, s.ks, s.shininess)
    illuminate_rows(np.ascontiguousarray(s.position.T), np.ascontiguousarray(s.normal.T),
                    material, lights, eye, stats, out)
    return out


def illuminate_rows(position: np.ndarray, normal: np.ndarray, material: Material, lights,
                    eye: np.ndarray, stats=None, out: np.ndarray | None = None) -> np.ndarray:
    """(m, 3) linear RGB intensity (not clamped) of m points given as coordinate rows.

    position : (3, m) world; normal : (3, m) unit (or zero: lit by ambient only).
    out : (m, 3), written in place if given. The arithmetic is the formula's, term by
    term in a fixed order, so a point's bits do not depend on the batch it is in.
    """
    dtype = position.dtype
    m = position.shape[1]
    if out is None:
        out = np.empty((m, 3), dtype)
    ambient = sum((np.asarray(l.color, dtype) for l in lights if l.type == "ambient"),
                  np.zeros(3, dtype))
    color = np.broadcast_to(np.asarray(material.color, dtype), (3, m))
    # ambient: ka Ia C
    intensity = [np.multiply(material.ka * ambient[c], color[c], dtype=dtype) for c in range(3)]
    direct = [l for l in lights if l.type != "ambient"]
    ks = np.broadcast_to(material.ks, (m,))
    specular_rows = np.flatnonzero(ks > 0) if direct else np.zeros(0, np.int64)
    if stats is not None and direct:   # summed over every batch of the render
        stats.add("lit points", m)
        stats.add("specular points", len(specular_rows))
    if direct:
        view = unit_rows(eye.astype(dtype)[:, None] - position)            # V, (3, m)
        term = np.empty(m, dtype)
        for light in direct:
            to_light, gain = light_direction_and_gain(light, position)      # L (3, m), (m,) or None
            n_dot_l = dot3(normal, to_light)
            # diffuse (Lambert): kd C max(N.L, 0)
            kd_lit = np.maximum(n_dot_l, 0.0)
            kd_lit *= material.kd
            highlight = None
            if len(specular_rows):
                highlight = specular(normal, to_light, n_dot_l, view, material.ks,
                                               material.shininess, specular_rows)
            for c in range(3):
                np.multiply(kd_lit, color[c], out=term)
                if highlight is not None:
                    term += highlight
                # f_att Il [ ... ]; a directional light's gain is 1
                term *= light.color[c] if gain is None else gain * dtype.type(light.color[c])
                intensity[c] += term
    for c in range(3):
        out[:, c] = intensity[c]
    return out


def specular(normal, to_light, n_dot_l, view, ks, shininess, rows) -> np.ndarray:
    """(m,) ks max(R.V, 0)^n with R = 2 (N.L) N - L, only where N.L > 0, only at `rows`.

    normal, to_light, view : (3, m); n_dot_l : (m,); ks, shininess : (m,) or scalars.
    """
    m = len(n_dot_l)
    everywhere = len(rows) == m
    if everywhere:
        n, l, v, ndl = normal, to_light, view, n_dot_l
    else:  # gather the rows that have a highlight
        n, l, v, ndl, ks, shininess = (np.take(np.broadcast_to(a, shape), rows, axis=-1)
                                       for a, shape in ((normal, (3, m)), (to_light, (3, m)),
                                                        (view, (3, m)), (n_dot_l, (m,)),
                                                        (ks, (m,)), (shininess, (m,))))
    twice = 2.0 * ndl
    reflected = twice * n                                                    # (3, k)
    reflected -= l
    r_dot_v = dot3(reflected, v)
    np.maximum(r_dot_v, 0.0, out=r_dot_v)
    np.minimum(r_dot_v, 1.0, out=r_dot_v)
    # x^0 = 1 (shininess 0 is a constant highlight); 0^n = 0 for n > 0
    highlight = np.power(r_dot_v, shininess, out=r_dot_v)
    highlight = np.multiply(ks, highlight, out=highlight)
    highlight[~(ndl > 0)] = 0.0
    if everywhere:
        return highlight
    out = np.zeros(m, dtype=highlight.dtype)
    out[rows] = highlight
    return out


def dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(m,) a . b of coordinate rows a, b (3, m) (or (3, 1)), summed in a fixed order.

    The order is np.einsum's for length-3 rows (geometry.vector.dot_rows3), so the
    images keep the bits they had when the dot products were einsums; any fixed order
    keeps a point's bits independent of the batch it is in.
    """
    return dot_rows3(a.T, b.T)


def dot_vector(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(m,) a . v for coordinate rows a (3, m) and one vector v (3,), term by term.

    Not a BLAS product (v @ a): BLAS kernels round differently in their vector body and
    their tail, so a point's bits would depend on where it falls in the batch (the band
    size), and streamed and whole-image renders would differ in the last bit.
    """
    return (a[0] * v[0] + a[1] * v[1]) + a[2] * v[2]


def unit_rows(v: np.ndarray) -> np.ndarray:
    """(3, m) v normalised in place, per column; zero-length vectors stay zero (no NaN)."""
    return normalise_rows(v, np.sqrt(dot3(v, v)))


def normalise_rows(v: np.ndarray, length: np.ndarray) -> np.ndarray:
    """(3, m) v / length in place where length > 0, zero where it is not."""
    positive = length > 0
    if positive.all():
        v /= length
    else:
        v /= np.where(positive, length, 1.0)
        v[:, ~positive] = 0.0
    return v


def light_direction_and_gain(light: Light, position: np.ndarray):
    """Unit vectors L (3, m) (or (3, 1)) from each point towards the light, and its gain.

    position : (3, m). gain : (m,) f_att, times the Warn spot factor and flaps for spot
    lights; None for a directional light (a gain of 1).
    """
    dtype = position.dtype
    m = position.shape[1]
    if light.type == "directional":
        # normalised in float64: a direction such as (1e300, 0, 0) overflows float32
        return -unit_direction(light.direction).astype(dtype)[:, None], None
    with np.errstate(over="ignore"):
        representable = np.all(np.isfinite(np.asarray(light.position, dtype)))
    if not representable:
        # a light farther than the precision reaches (1e300 in float32): work this light
        # out in float64; its direction and gain are small numbers again
        to_light, gain = light_direction_and_gain(light, position.astype(np.float64))
        return to_light.astype(dtype), gain.astype(dtype)
    offset = np.asarray(light.position, dtype)[:, None] - position          # (3, m)
    # |offset| scaled by its largest component, so d^2 cannot overflow (d ~ 1e200)
    magnitude = np.abs(offset)
    scale = np.maximum(np.maximum(magnitude[0], magnitude[1]), magnitude[2])  # (m,)
    offset /= np.where(scale > 0, scale, 1.0)
    length = np.sqrt(dot3(offset, offset))
    distance = scale * length
    to_light = normalise_rows(offset, length)                 # zero where d = 0
    a0, a1, a2 = light.attenuation
    # f_att = 1 / (a0 + a1 d + a2 d^2); a zero coefficient drops its term, so 0 * inf
    # never makes a NaN; a d^2 that overflows to inf gives f_att = 0 (too far to light)
    with np.errstate(over="ignore"):   # a term that overflows to inf: f_att = 0, rightly
        denominator = np.full(m, a0, dtype)
        if a1:
            denominator += a1 * distance
        if a2:
            denominator += a2 * distance * distance
    gain = np.maximum(denominator, 1.0 / MAX_ATTENUATION_GAIN, out=denominator)
    gain = np.divide(1.0, gain, out=gain)
    if light.type == "spot":
        gain *= warn_spot_factor(light, to_light)
    if light.flaps:
        gain *= inside_flaps(light, position)
    return to_light, gain


def unit_direction(direction) -> np.ndarray:
    """(3,) float64 unit vector of a scene direction, scaled first so it cannot overflow."""
    d = np.asarray(direction, dtype=np.float64)
    return unit(d / max(float(np.max(np.abs(d))), np.finfo(np.float64).tiny))


def warn_spot_factor(light: Light, to_light: np.ndarray) -> np.ndarray:
    """(m,) Warn model: max(-L.S, 0)^m inside the cutoff cone about S, 0 outside; L (3, m)."""
    s = unit_direction(light.direction).astype(to_light.dtype)
    cos_angle = -dot_vector(to_light, s)
    inside = cos_angle >= np.cos(np.radians(light.cutoff))
    return np.where(inside, np.power(np.maximum(cos_angle, 0.0), light.exponent), 0.0)


def light_frame(light: Light) -> np.ndarray:
    """(3, 3) rows = the light's x, y, z axes in world space, a right-handed orthonormal frame.

    For a spot, z is its direction, y is its `up` made perpendicular to z (Gram-Schmidt:
    y = (u - (u.z) z) / |u - (u.z) z|) and x = y cross z = (u cross z) / |u cross z|, so
    the frame turns continuously with the direction and exactly as `up` says; `up` must
    not be parallel to z (the loader refuses it). A point light uses the world axes.
    """
    if light.type != "spot":
        return np.eye(3)
    z = unit_direction(light.direction)
    x = unit(np.cross(unit_direction(light.up), z))
    return np.stack([x, np.cross(z, x), z])


def inside_flaps(light: Light, position: np.ndarray) -> np.ndarray:
    """(m,) 1 where the point lies within every flap range [lo, hi] in the light's frame.

    position : (3, m).
    """
    offset = position - np.asarray(light.position, position.dtype)[:, None]
    frame = light_frame(light).astype(position.dtype)
    ok = np.ones(position.shape[1], dtype=bool)
    for axis, (lo, hi) in light.flaps.items():
        coord = dot_vector(offset, frame["xyz".index(axis)])   # the point in the light's frame
        ok &= (coord >= lo) & (coord <= hi)
    return ok.astype(position.dtype)


def default_lights(camera_from_world: np.ndarray) -> tuple:
    """A white directional light over the camera's right shoulder, plus a little ambient."""
    world_from_camera = np.linalg.inv(camera_from_world)
    # travels from above-right-behind the camera towards the scene, in camera space
    travel = world_from_camera[:3, :3] @ -unit(np.array([0.5, 0.7, 1.0]))
    return (Light(type="ambient", color=(1.0, 1.0, 1.0)),
            Light(type="directional", color=(1.0, 1.0, 1.0), direction=tuple(travel)))


@dataclass
class LightTable:
    """The scene's lights as arrays in one dtype, for the compiled Phong kernel
    (kernels/shade.pyx): every value as `illuminate_rows` casts it.

    ambient : (3,) sum of the ambient lights' Ia. Per light l that is not ambient:
    kind (l,) int64 (KERNEL_KINDS), flags (l,) int64 (ATTENUATION_LINEAR, ...); vector
    (l, 3) the unit vector towards a directional light, else the light's position;
    color (l, 3) Il; attenuation (l, 3) a0, a1, a2; spot_axis (l, 3) unit S; cutoff_cos
    (l,) float64; frame (l, 3, 3) light_frame; flap_range (l, 3, 2) lo, hi; flap_axis
    (l, 3) uint8; exponent: Warn's m per light (Python floats, numpy's pow takes them),
    and as warn_exponent (l,) float64.
    """

    ambient: np.ndarray
    kind: np.ndarray
    flags: np.ndarray
    vector: np.ndarray
    color: np.ndarray
    attenuation: np.ndarray
    spot_axis: np.ndarray
    cutoff_cos: np.ndarray
    frame: np.ndarray
    flap_range: np.ndarray
    flap_axis: np.ndarray
    exponent: tuple
    warn_exponent: np.ndarray


KERNEL_KINDS = {"directional": 0, "point": 1, "spot": 2}
SPOT_KIND = KERNEL_KINDS["spot"]
ATTENUATION_LINEAR, ATTENUATION_QUADRATIC, HAS_FLAPS = 1, 2, 4


def light_table(lights, dtype) -> LightTable | None:
    """The LightTable of `lights` in `dtype`, or None where the kernel does not apply: a
    light position that `dtype` cannot hold (light_direction_and_gain then works that
    light out in float64)."""
    dtype = np.dtype(dtype)
    direct = [l for l in lights if l.type != "ambient"]
    with np.errstate(over="ignore"):
        if any(not np.all(np.isfinite(np.asarray(l.position, dtype)))
               for l in direct if l.type != "directional"):
            return None
    n = len(direct)
    table = LightTable(
        ambient=sum((np.asarray(l.color, dtype) for l in lights if l.type == "ambient"),
                    np.zeros(3, dtype)),
        kind=np.array([KERNEL_KINDS[l.type] for l in direct], np.int64),
        flags=np.zeros(n, np.int64), vector=np.zeros((n, 3), dtype),
        color=np.array([np.asarray(l.color, dtype) for l in direct], dtype).reshape(n, 3),
        attenuation=np.zeros((n, 3), dtype), spot_axis=np.zeros((n, 3), dtype),
        cutoff_cos=np.zeros(n, np.float64), frame=np.zeros((n, 3, 3), dtype),
        flap_range=np.zeros((n, 3, 2), dtype), flap_axis=np.zeros((n, 3), np.uint8),
        exponent=tuple(l.exponent for l in direct),
        warn_exponent=np.array([l.exponent for l in direct], np.float64))
    for j, light in enumerate(direct):
        if light.type == "directional":
            table.vector[j] = -unit_direction(light.direction).astype(dtype)
            continue
        table.vector[j] = np.asarray(light.position, dtype)
        a0, a1, a2 = light.attenuation
        table.attenuation[j] = [np.asarray(a, dtype) for a in (a0, a1, a2)]
        table.flags[j] = (ATTENUATION_LINEAR if a1 else 0) | \
            (ATTENUATION_QUADRATIC if a2 else 0) | (HAS_FLAPS if light.flaps else 0)
        if light.type == "spot":
            table.spot_axis[j] = unit_direction(light.direction).astype(dtype)
            table.cutoff_cos[j] = np.cos(np.radians(light.cutoff))
        if light.flaps:
            table.frame[j] = light_frame(light).astype(dtype)
            for axis, (lo, hi) in light.flaps.items():
                a = "xyz".index(axis)
                table.flap_axis[j, a] = 1
                table.flap_range[j, a] = [np.asarray(lo, dtype), np.asarray(hi, dtype)]
    return table
