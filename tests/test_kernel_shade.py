"""The compiled shading kernel (kernels/shade.pyx) gives the numpy stage's bits.

Each case renders the same scene twice, CG4RENDER_KERNELS=numpy (the reference) and
compiled, and asserts identical arrays: the shaded points as shade_points returns them
(before the cast to float32, so a last-bit difference in float64 shows), the image's
colour, alpha, depth and primitive ids.
"""

import glob
import os

import numpy as np
import pytest
from conftest import write_scene

from cg4render.kernels import KERNELS_ENV, kernel, kernels_mode
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene
from cg4render.shading.shader import Shader

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# the repository's scenes whose meshes are in the repository (slivers and subpixel
# read generated meshes; huge_image is too large for a test)
SCENES = sorted(p for p in glob.glob(os.path.join(ROOT, "scenes", "*.yaml"))
                + glob.glob(os.path.join(ROOT, "scenes", "stress", "*.yaml"))
                if os.path.basename(p) not in ("slivers.yaml", "subpixel.yaml",
                                               "huge_image.yaml"))
SIZE = {"width": 96, "height": 72}


def render_both(monkeypatch, path, **options):
    """{mode: (RenderResult, (n, 3) every point shade_points returned, in order)}, and
    "kernel points": how many points the compiled Phong kernel shaded."""
    shaded, compiled = [], []
    original, original_block = Shader.shade_points, Shader._phong_block_compiled

    def recorded(self, face, bary):
        rgb = original(self, face, bary)
        shaded.append(rgb.copy())
        return rgb

    def counted(self, shade, face, bary, out):
        compiled.append(len(face))
        return original_block(self, shade, face, bary, out)

    monkeypatch.setattr(Shader, "shade_points", recorded)
    monkeypatch.setattr(Shader, "_phong_block_compiled", counted)
    out = {}
    for mode in ("numpy", "compiled"):
        monkeypatch.setenv(KERNELS_ENV, mode)
        shaded.clear()
        result = render_scene(load_scene(path), RenderOptions(threads=1, **{**SIZE, **options}))
        out[mode] = result, np.concatenate(shaded) if shaded else np.zeros((0, 3))
    out["kernel points"] = sum(compiled)
    return out


def assert_same(out):
    """The compiled render equals the numpy one, bit for bit, dtype included."""
    (a, shaded_a), (b, shaded_b) = out["numpy"], out["compiled"]
    assert shaded_a.dtype == shaded_b.dtype
    assert np.array_equal(shaded_a, shaded_b, equal_nan=True)
    assert shaded_a.tobytes() == shaded_b.tobytes()          # signed zeros too
    for name in ("rgb", "alpha", "depth", "face", "mixed", "layers"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), name
    assert a.stats.counts == b.stats.counts          # lit and specular points counted alike


def test_kernel_is_built(monkeypatch):
    """CI tests the compiled path: the kernel is there unless the environment says numpy."""
    monkeypatch.delenv(KERNELS_ENV, raising=False)
    assert kernels_mode() == "compiled"
    assert kernel("shade") is not None
    monkeypatch.setenv(KERNELS_ENV, "numpy")
    assert kernel("shade") is None


def test_ideal_normals_stay_numpy(monkeypatch):
    """The analytic reference (--normals ideal) is not the kernel's: its scenes run the
    numpy code whatever the environment says, with the same bytes."""
    out = render_both(monkeypatch, os.path.join(ROOT, "scenes", "lights.yaml"),
                      normals="ideal")
    assert_same(out)
    assert out["kernel points"] == 0 and len(out["numpy"][1]) > 1000


def test_two_threads(monkeypatch):
    """Bands shaded on two threads at once (the kernel releases the GIL) give the bytes
    of the numpy path on one."""
    path = os.path.join(ROOT, "scenes", "lights.yaml")
    monkeypatch.setenv(KERNELS_ENV, "numpy")
    reference = render_scene(load_scene(path), RenderOptions(threads=1, band_pixels=2000))
    monkeypatch.setenv(KERNELS_ENV, "compiled")
    both = render_scene(load_scene(path), RenderOptions(threads=2, band_pixels=2000))
    for name in ("rgb", "depth", "face"):
        assert getattr(reference, name).tobytes() == getattr(both, name).tobytes(), name


@pytest.mark.parametrize("path", SCENES, ids=lambda p: os.path.relpath(p, ROOT))
def test_every_scene(monkeypatch, path):
    out = render_both(monkeypatch, path)
    assert_same(out)
    assert out["kernel points"] == len(out["numpy"][1])    # Phong: all by the kernel


@pytest.mark.parametrize("options", [
    {"precision": "float32"}, {"interp": "screen"}, {"cull": False},
    {"samples": 4, "aa": "msaa"}, {"samples": 4, "aa": "ssaa"},
    {"samples": 16, "aa": "msaa"}, {"samples": 16, "aa": "ssaa", "precision": "float32"},
    {"shade": "gouraud"}, {"interp": "screen", "precision": "float32", "cull": False}],
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
@pytest.mark.parametrize("scene", ["lights.yaml", "glass.yaml", "stress/camera_plane.yaml",
                                   "stress/zero_normals.yaml"])
def test_options(monkeypatch, scene, options):
    """Every light kind (lights.yaml), glass lit from behind, triangles cut by the near
    plane (general corner barycentrics), degenerate normals; both precisions, both
    interpolations, culling off, MSAA and SSAA."""
    assert_same(render_both(monkeypatch, os.path.join(ROOT, "scenes", scene), **options))


def lit_scene(tmp_path, lights: str, materials=("{ks: 0.4, shininess: 32}",)) -> str:
    """A sphere and a floor (one material each, or all the same) under `lights`."""
    objects = [f"""
  - primitive: icosphere
    subdivisions: 3
    radius: 0.8
    material: {materials[0]}
    transform: {{translate: [0, 0.8, 0]}}"""]
    objects.append(f"""
  - primitive: plane
    size: 6
    material: {materials[-1]}""")
    return write_scene(tmp_path, f"""
image: {{width: 96, height: 72}}
camera: {{eye: [0, 2.5, 4], look_at: [0, 0.5, 0], fov: 50}}
lights:
{lights}
objects:{"".join(objects)}
""")


LIGHTS = {
    "directional only": "  - {type: directional, direction: [0.3, -1, -0.4]}",
    "ambient only": "  - {type: ambient, color: [0.5, 0.4, 0.3]}",
    "point, attenuated": "  - {type: point, position: [1, 2, 1.5], attenuation: [0.1, 0.5, 0.25]}",
    "point, quadratic only": "  - {type: point, position: [0, 1.7, 0.4], attenuation: [0, 0, 1]}",
    "spot, narrow cone": "  - {type: spot, position: [0, 3, 0], direction: [0, -1, 0], "
                         "cutoff: 15, exponent: 40}",
    "spot, 90 degrees, no exponent": "  - {type: spot, position: [0.5, 2, 1], "
                                     "direction: [-0.2, -1, -0.5], cutoff: 90}",
    # a cone wider than a half-space: points behind the spot are inside it, max(-L.S, 0)
    # is 0 there, and 0^m is 0 (m > 0) or 1 (m = 0)
    "spot, 150 degrees": "  - {type: spot, position: [0, 0.8, 1.2], direction: [0, 0, -1], "
                         "cutoff: 150, exponent: 3}",
    "spot, 150 degrees, no exponent": "  - {type: spot, position: [0, 0.8, 1.2], "
                                      "direction: [0, 0, -1], cutoff: 150}",
    "spot, flaps": "  - {type: spot, position: [0, 3, 1], direction: [0, -1, -0.3], "
                   "cutoff: 40, exponent: 2, flaps: {x: [-0.5, 0.3], y: [-1, 1], z: [0, 3.5]}}",
    "point, flaps": "  - {type: point, position: [0, 2, 1], flaps: {x: [-0.4, 0.4]}}",
    "several": "  - {type: ambient, color: [0.1, 0.1, 0.1]}\n"
               "  - {type: ambient, color: [0.05, 0.1, 0.0]}\n"
               "  - {type: directional, direction: [-1, -1, -1], color: [0.5, 0.5, 0.4]}\n"
               "  - {type: directional, direction: [1, -0.2, 0.1], color: [0.2, 0.3, 0.4]}\n"
               "  - {type: point, position: [-1, 1, 2], color: [0.8, 0.2, 0.2]}\n"
               "  - {type: spot, position: [1, 2, 1], direction: [-0.5, -1, -0.5], "
               "cutoff: 30, exponent: 5, color: [0.3, 0.9, 0.3]}",
    "light inside the sphere": "  - {type: point, position: [0, 0.8, 0], attenuation: [0, 1, 0]}",
    "point light at 1e30": "  - {type: point, position: [1.0e30, 1.0e30, 1.0e30]}",
    "point light at 1e300 (float32: numpy)": "  - {type: point, position: [0, 1.0e300, 0]}",
}


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("lights", list(LIGHTS), ids=str)
def test_light_kinds(monkeypatch, tmp_path, lights, precision):
    """Each light kind and its edges: attenuation terms, cones, flaps, a light inside
    the surface, lights far away (1e300: float32 cannot hold it, numpy works it out)."""
    path = lit_scene(tmp_path, LIGHTS[lights] + "\n  - {type: ambient, color: [0.1, 0.1, 0.1]}")
    out = render_both(monkeypatch, path, precision=precision)
    assert_same(out)
    # the kernel shades every point, but where float32 cannot hold the light's position
    numpy_only = "float32: numpy" in lights and precision == "float32"
    assert (out["kernel points"] == 0) == numpy_only
    assert out["kernel points"] in (0, len(out["numpy"][1]))


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("materials", [
    ("{ks: 0}",), ("{ks: 0.5, shininess: 0}",), ("{ks: 0.5, shininess: 0.5}",),
    ("{ks: 0.5, shininess: 1}",), ("{ks: 0.5, shininess: 2}",), ("{ks: 1, shininess: 3}",),
    ("{ks: 0.9, shininess: 10000}",), ("{ks: 0.5, shininess: 2}", "{ks: 0.3, shininess: 0.5}"),
    ("{ks: 0, kd: 0, ka: 0}", "{ks: 0.7, shininess: 7.5, color: [2, 0.5, 0]}"),
    ("{ks: 0.4, shininess: 1}", "{ks: 0}")], ids=str)
def test_materials(monkeypatch, tmp_path, materials, precision):
    """ks = 0, shininess from 0 (a constant highlight) to 1e4, the special exponents of
    numpy's pow (2, 0.5 for one material), one material or two (per-point exponents)."""
    path = lit_scene(tmp_path, LIGHTS["several"], materials)
    out = render_both(monkeypatch, path, precision=precision)
    assert_same(out)
    assert out["kernel points"] == len(out["numpy"][1]) > 1000


def test_back_lit_pixels(monkeypatch, tmp_path):
    """Surfaces lit from behind (N.L <= 0 at most pixels): no diffuse, no highlight."""
    path = lit_scene(tmp_path, "  - {type: directional, direction: [0, 1, 0.2]}\n"
                     "  - {type: point, position: [0, -1, 0]}")
    out = render_both(monkeypatch, path)
    assert_same(out)
    assert np.count_nonzero(out["numpy"][0].face >= 0) > 1000


@pytest.mark.parametrize("seed", range(4))
def test_random_meshes(monkeypatch, tmp_path, seed):
    """Random triangle soups (slivers, crossings, faces cut by the near plane), random
    transforms, materials and lights, in both precisions."""
    rng = np.random.default_rng(seed)
    vertices = rng.normal(scale=1.5, size=(60, 3))
    faces = rng.integers(0, len(vertices), size=(80, 3))
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
                  & (faces[:, 0] != faces[:, 2])]
    with open(tmp_path / "soup.obj", "w") as fh:
        fh.writelines(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in vertices)
        fh.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
    angles = rng.uniform(-180, 180, 3).round(2).tolist()
    near = float(rng.choice([0.01, 0.5, 3.0]))   # 3.0 cuts faces by the near plane
    spot_dir = rng.normal(size=3).round(3).tolist()
    path = write_scene(tmp_path, f"""
image: {{width: 80, height: 60}}
camera: {{eye: [0, 0, 5], look_at: [0, 0, 0], fov: 60, near: {near}}}
lights:
  - {{type: ambient, color: [0.1, 0.1, 0.1]}}
  - {{type: directional, direction: {rng.normal(size=3).round(3).tolist()}}}
  - {{type: point, position: {rng.normal(scale=3, size=3).round(3).tolist()},
     attenuation: [{rng.uniform(0, 1):.3f}, {rng.uniform(0, 1):.3f}, {rng.uniform(0, 1):.3f}]}}
  - {{type: spot, position: [0, 0, 4], direction: {spot_dir}, cutoff: 35, exponent: 3}}
objects:
  - mesh: soup.obj
    material: {{ks: {rng.uniform(0, 1):.3f}, shininess: {rng.uniform(0, 200):.2f}}}
    transform: {{rotate: {angles}, scale: {rng.uniform(0.3, 3):.3f}}}
""")
    for precision in ("float64", "float32"):
        for cull in (True, False):
            assert_same(render_both(monkeypatch, path, precision=precision, cull=cull))
        assert_same(render_both(monkeypatch, path, precision=precision, shade="gouraud"))
