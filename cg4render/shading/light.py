"""Illumination: the Phong model with ambient, directional, point and Warn spot lights.

    I = ka Ia C + sum_l f_att Il [ kd C max(N.L, 0) + ks max(R.V, 0)^n ]

per channel, specular only where N.L > 0, R = 2 (N.L) N - L; f_att = 1 / (a0 + a1 d +
a2 d^2) for point and spot lights; a Warn spot scales Il by max(-L.S, 0)^m inside its
cutoff cone (0 outside) and Warn's flaps cut the light off outside a box in the light's
frame. Everything is vectorised over points; the only loop is over the scene's lights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.geometry.vector import unit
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


def illuminate(s: Surface, lights, eye: np.ndarray, stats=None) -> np.ndarray:
    """(m, 3) linear RGB intensity of each point under all lights (not clamped)."""
    dtype = s.position.dtype
    ambient = sum((np.asarray(l.color, dtype) for l in lights if l.type == "ambient"),
                  np.zeros(3, dtype))
    # ambient: ka Ia C
    intensity = s.ka[:, None] * ambient[None, :] * s.color
    direct = [l for l in lights if l.type != "ambient"]
    if not direct:
        return intensity
    view = unit(eye.astype(dtype)[None, :] - s.position)                  # V, (m, 3)
    specular_rows = np.flatnonzero(s.ks > 0)                               # no R.V where ks = 0
    if stats is not None:   # summed over every batch of the render
        stats.add("lit points", len(s.ks))
        stats.add("specular points", len(specular_rows))
    for light in direct:
        to_light, gain = light_direction_and_gain(light, s.position)      # L (m, 3), (m,)
        n_dot_l = np.einsum("mi,mi->m", s.normal, to_light)
        lit = np.maximum(n_dot_l, 0.0)
        # diffuse (Lambert): kd C max(N.L, 0)
        term = (s.kd * lit)[:, None] * s.color
        if len(specular_rows):
            term = term + specular(s, to_light, n_dot_l, view, specular_rows)[:, None]
        intensity = intensity + (gain[:, None] * np.asarray(light.color, dtype)) * term
    return intensity


def specular(s: Surface, to_light, n_dot_l, view, rows) -> np.ndarray:
    """(m,) ks max(R.V, 0)^n with R = 2 (N.L) N - L, only where N.L > 0, only at `rows`."""
    out = np.zeros(len(n_dot_l), dtype=s.position.dtype)
    n, l, v, ndl = s.normal[rows], to_light[rows], view[rows], n_dot_l[rows]
    reflected = 2.0 * ndl[:, None] * n - l
    r_dot_v = np.clip(np.einsum("mi,mi->m", reflected, v), 0.0, 1.0)
    # x^0 = 1 (shininess 0 is a constant highlight); 0^n = 0 for n > 0
    highlight = s.ks[rows] * np.power(r_dot_v, s.shininess[rows])
    out[rows] = np.where(ndl > 0, highlight, 0.0)
    return out


def light_direction_and_gain(light: Light, position: np.ndarray):
    """Unit vector L from each point towards the light, and the light's scalar gain there.

    position : (m, 3). Returns ((m, 3), (m,)): gain = f_att, times the Warn spot factor
    and flaps for spot lights; 1 for directional lights.
    """
    dtype = position.dtype
    m = len(position)
    if light.type == "directional":
        # normalised in float64: a direction such as (1e300, 0, 0) overflows float32
        to_light = np.broadcast_to(-unit_direction(light.direction).astype(dtype), (m, 3))
        return to_light, np.ones(m, dtype)
    with np.errstate(over="ignore"):
        representable = np.all(np.isfinite(np.asarray(light.position, dtype)))
    if not representable:
        # a light farther than the precision reaches (1e300 in float32): work this light
        # out in float64; its direction and gain are small numbers again
        to_light, gain = light_direction_and_gain(light, position.astype(np.float64))
        return to_light.astype(dtype), gain.astype(dtype)
    offset = np.asarray(light.position, dtype)[None, :] - position
    # |offset| scaled by its largest component, so d^2 cannot overflow (d ~ 1e200)
    scale = np.max(np.abs(offset), axis=1)                               # (m,)
    scaled = offset / np.where(scale > 0, scale, 1.0)[:, None]
    distance = scale * np.sqrt(np.einsum("mi,mi->m", scaled, scaled))
    to_light = unit(scaled)                                  # zero where d = 0
    a0, a1, a2 = light.attenuation
    # f_att = 1 / (a0 + a1 d + a2 d^2); a zero coefficient drops its term, so 0 * inf
    # never makes a NaN; a d^2 that overflows to inf gives f_att = 0 (too far to light)
    with np.errstate(over="ignore"):   # a term that overflows to inf: f_att = 0, rightly
        denominator = np.full(m, a0, dtype)
        if a1:
            denominator = denominator + a1 * distance
        if a2:
            denominator = denominator + a2 * distance * distance
    gain = 1.0 / np.maximum(denominator, 1.0 / MAX_ATTENUATION_GAIN)
    if light.type == "spot":
        gain = gain * warn_spot_factor(light, to_light)
    if light.flaps:
        gain = gain * inside_flaps(light, position)
    return to_light, gain


def dot_rows(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(m,) a . v for rows a (m, 3) and one vector v (3,), written out term by term.

    Not a BLAS product (a @ v): BLAS kernels round differently in their vector body and
    their tail, so a row's bits would depend on where it falls in the batch (the band
    size), and streamed and whole-image renders would differ in the last bit.
    """
    return (a[:, 0] * v[0] + a[:, 1] * v[1]) + a[:, 2] * v[2]


def unit_direction(direction) -> np.ndarray:
    """(3,) float64 unit vector of a scene direction, scaled first so it cannot overflow."""
    d = np.asarray(direction, dtype=np.float64)
    return unit(d / max(float(np.max(np.abs(d))), np.finfo(np.float64).tiny))


def warn_spot_factor(light: Light, to_light: np.ndarray) -> np.ndarray:
    """Warn model: max(-L.S, 0)^m inside the cutoff cone about S, 0 outside."""
    s = unit_direction(light.direction).astype(to_light.dtype)
    cos_angle = -dot_rows(to_light, s)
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
    """(m,) 1 where the point lies within every flap range [lo, hi] in the light's frame."""
    offset = position - np.asarray(light.position, position.dtype)
    frame = light_frame(light).astype(position.dtype)
    ok = np.ones(len(position), dtype=bool)
    for axis, (lo, hi) in light.flaps.items():
        coord = dot_rows(offset, frame["xyz".index(axis)])   # the point in the light's frame
        ok &= (coord >= lo) & (coord <= hi)
    return ok.astype(position.dtype)


def default_lights(camera_from_world: np.ndarray) -> tuple:
    """A white directional light over the camera's right shoulder, plus a little ambient."""
    world_from_camera = np.linalg.inv(camera_from_world)
    # travels from above-right-behind the camera towards the scene, in camera space
    travel = world_from_camera[:3, :3] @ -unit(np.array([0.5, 0.7, 1.0]))
    return (Light(type="ambient", color=(1.0, 1.0, 1.0)),
            Light(type="directional", color=(1.0, 1.0, 1.0), direction=tuple(travel)))
