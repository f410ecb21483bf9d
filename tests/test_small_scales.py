"""Numerics at small scales: right where the precision allows, refused in one line beyond.

Oracles: rendering is invariant under a uniform scale of the scene (auto framing) and
under a camera move below rounding; scaling edges by powers of two is exact.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import render_text

from cg4render.geometry.mesh import face_normals

SPHERE = """\
image: {{width: 64, height: 48}}
{camera}
lights:
  - {{type: ambient, color: [0.1, 0.1, 0.1]}}
  - {{type: directional, direction: [-1, -1, -1], color: [0.8, 0.8, 0.8]}}
objects:
  - primitive: icosphere
    transform: {{scale: {scale}}}
"""


def render(tmp_path, scale=1.0, camera="", **options):
    with warnings.catch_warnings():
        warnings.simplefilter("error")      # no RuntimeWarning on the way
        return render_text(tmp_path, SPHERE.format(scale=scale, camera=camera), **options).rgb


@pytest.mark.parametrize("precision, scale", [("float32", 1e-9), ("float32", 1e-11),
                                              ("float64", 1e-30), ("float64", 1e-70)])
def test_a_tiny_scene_renders_as_the_unit_one(tmp_path, precision, scale):
    """Auto-framed, a sphere 1e-9 (float32) or 1e-30 (float64) across gives the unit
    sphere's image: the face normals no longer underflow to ambient-only."""
    unit = render(tmp_path, 1.0, precision=precision)
    tiny = render(tmp_path, scale, precision=precision)
    assert np.count_nonzero(unit != unit[0, 0]) > 1000            # the sphere is there
    assert np.mean(np.abs(tiny - unit) > 1 / 255) < 0.01
    assert np.abs(tiny - unit).mean() < 1e-3


PRIMITIVE = """\
image: {{width: 64, height: 48}}
lights:
  - {{type: ambient, color: [0.1, 0.1, 0.1]}}
  - {{type: directional, direction: [-1, -1, -1], color: [0.8, 0.8, 0.8]}}
objects:
  - {{primitive: {name}, {size}}}
"""


@pytest.mark.parametrize("name, size", [
    ("icosphere", "radius: {s}"), ("torus", "major_radius: {s}, minor_radius: {t}")])
@pytest.mark.parametrize("scale", [1e-9, 1e-60])
def test_a_tiny_primitive_renders_as_the_unit_one(tmp_path, name, size, scale):
    """A primitive built a nanometre (or 1e-60) across is the unit one scaled, not a
    collapsed mesh: the primitives are built at unit scale and scaled afterwards."""
    def image(s):
        text = PRIMITIVE.format(name=name, size=size.format(s=s, t=s / 4))
        return render_text(tmp_path, text).rgb
    unit, tiny = image(1.0), image(scale)
    assert np.count_nonzero(unit != unit[0, 0]) > 300
    assert np.mean(np.abs(tiny - unit) > 1 / 255) < 0.01


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_face_normals_are_exact_under_power_of_two_scales(dtype):
    """N of corners x 2^-k has the bits of N of the corners, down to scales where
    (b - a) x (c - a) itself would be subnormal or zero."""
    rng = np.random.default_rng(5)
    corners = rng.normal(size=(500, 3, 3)).astype(dtype)
    normals = face_normals(corners)
    exponent = -40 if dtype == np.float32 else -300
    scaled = face_normals(np.ldexp(corners, exponent).astype(dtype))
    assert np.array_equal(scaled, normals)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)


def test_subnormal_up_vector_is_the_unit_one(tmp_path):
    """up: [0, 1e-320, 0] is the direction [0, 1, 0]: the same image, no warning."""
    plain = render(tmp_path, camera="camera: {eye: [0, 0, 3], look_at: [0, 0, 0]}")
    tiny = render(tmp_path, camera="camera: {eye: [0, 0, 3], look_at: [0, 0, 0], "
                                   "up: [0, 1.0e-320, 0]}")
    assert np.array_equal(plain, tiny)


def test_subnormal_view_distance_is_a_real_camera(tmp_path):
    """eye 1e-320 from look_at: the view direction is still -z; the image is the one
    of a camera at the origin looking down -z (the eye differs below rounding)."""
    scene = "camera: {{eye: [0, 0, {z}], look_at: [0, 0, {t}], near: 0.01}}"
    plain = render(tmp_path, 0.5, scene.format(z=0, t=-1))
    tiny = render(tmp_path, 0.5, scene.format(z=1.0e-320, t=0))
    assert np.array_equal(plain, tiny)


@pytest.mark.parametrize("precision, fov", [("float32", 1e-8), ("float64", 1e-15)])
def test_narrowest_fov_renders_one_colour(tmp_path, precision, fov):
    """At the narrowest fov allowed the image is the colour of the pixel at the view's
    centre: uniform (to 1e-3: interpolation rounds), and equal to the centre pixel of
    a normal render."""
    camera = "camera: {{eye: [0.1, 0.2, 3], look_at: [0, 0, 0], fov: {fov}}}"
    narrow = render(tmp_path, camera=camera.format(fov=fov), precision=precision)
    wide = render(tmp_path, camera=camera.format(fov=0.001), precision="float64")
    assert np.abs(narrow - narrow[0, 0]).max() < 1e-3
    assert np.allclose(narrow[0, 0], wide[24, 32], atol=2e-3)
