"""Transmitting surfaces: the over operator by hand, every HSR against a brute-force oracle.

Known answers use flat ambient-only materials (ka = 1, kd = ks = 0, white ambient), so
each surface's intensity is exactly its colour and the composite is worked out by hand.
The oracle (tests/transparency_oracle.py) collects every fragment of every pixel from
the scanline core and sorts each pixel's list in Python.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import MESHES, SCENES, render_text, write_scene

from cg4render import hsr as hsr_registry
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

ALGORITHMS = ("zbuffer", "abuffer", "painter", "warnock")
BG = np.array([0.2, 0.4, 0.6])
RED, GREEN, BLUE = np.eye(3)


def quads_scene(quads, width=64, height=48) -> str:
    """YAML of square quads facing the camera: quads = [(z, size, colour, opacity)]."""
    objects = "".join(
        f"""
          - primitive: plane
            size: {size}
            material: {{color: {color.tolist()}, ka: 1, kd: 0, ks: 0, opacity: {opacity}}}
            transform: {{rotate: [90, 0, 0], translate: [0, 0, {z}]}}"""
        for z, size, color, opacity in quads)
    return f"""
        image: {{width: {width}, height: {height}, background: {BG.tolist()}}}
        camera: {{eye: [0, 0, 5], look_at: [0, 0, 0], fov: 40}}
        lights: [{{type: ambient, color: [1, 1, 1]}}]
        objects:{objects}
        """


def centre(result):
    h, w = result.rgb.shape[:2]
    return result.rgb[h // 2, w // 2], result.alpha[h // 2, w // 2]


TWO = [(0.5, 1, RED, 0.5), (0.0, 2, GREEN, 0.25)]


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("reverse", [False, True])
def test_two_quads_in_both_draw_orders(tmp_path, hsr, reverse):
    """Red (kt 0.5) in front of green (kt 0.75): I = 0.5 R + 0.5 * 0.25 G + 0.5 * 0.75 bg
    = (0.575, 0.275, 0.225), A = 1 - 0.375; beside the red quad, green alone over the
    background: 0.25 G + 0.75 bg = (0.15, 0.55, 0.45), A = 0.25."""
    quads = TWO[::-1] if reverse else TWO
    r = render_text(tmp_path, quads_scene(quads), hsr=hsr, shade="flat")
    rgb, alpha = centre(r)
    np.testing.assert_allclose(rgb, [0.575, 0.275, 0.225], atol=1e-6)
    assert abs(alpha - 0.625) < 1e-6
    np.testing.assert_allclose(r.rgb[24, 21], [0.15, 0.55, 0.45], atol=1e-6)
    assert abs(r.alpha[24, 21] - 0.25) < 1e-6
    np.testing.assert_allclose(r.rgb[0, 0], BG, atol=1e-7)
    assert r.alpha[0, 0] == 0
    assert r.obj[24, 32] == quads.index(TWO[0])                 # the nearest surface
    assert abs(r.depth[24, 32] - 4.5) < 1e-9


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_three_quads(tmp_path, hsr):
    """Red kt 0.5, green kt 0.75, blue kt 0.2: I = 0.5 R + 0.125 G + 0.3 B + 0.075 bg
    = (0.515, 0.155, 0.345), A = 0.925."""
    quads = [(0.0, 2, GREEN, 0.25), (-0.5, 3, BLUE, 0.8), (0.5, 1, RED, 0.5)]
    rgb, alpha = centre(render_text(tmp_path, quads_scene(quads), hsr=hsr, shade="phong"))
    np.testing.assert_allclose(rgb, [0.515, 0.155, 0.345], atol=1e-6)
    assert abs(alpha - 0.925) < 1e-6


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_an_opaque_quad_hides_what_is_behind_it(tmp_path, hsr):
    """Red kt 0.5 over opaque green over blue kt 0.2: 0.5 R + 0.5 G; blue and the
    background are hidden, A = 1."""
    quads = [(-0.5, 3, BLUE, 0.8), (0.5, 1, RED, 0.5), (0.0, 2, GREEN, 1)]
    r = render_text(tmp_path, quads_scene(quads), hsr=hsr, shade="gouraud")
    rgb, alpha = centre(r)
    np.testing.assert_allclose(rgb, [0.5, 0.5, 0.0], atol=1e-6)
    assert alpha == 1
    np.testing.assert_allclose(r.rgb[24, 21], GREEN, atol=1e-6)   # opaque green alone


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_back_face_is_not_culled_and_lit_from_the_eye_side(tmp_path, hsr):
    """A quad turned away from the camera (kt 0.5, kd 1, a light along -z): not culled,
    and its normal flipped toward the eye gives N.L = 1, so 0.5 C + 0.5 bg."""
    text = f"""
        image: {{width: 32, height: 32, background: {BG.tolist()}}}
        camera: {{eye: [0, 0, 5], look_at: [0, 0, 0], fov: 40}}
        lights: [{{type: directional, direction: [0, 0, -1], color: [1, 1, 1]}}]
        objects:
          - primitive: plane
            size: 2
            material: {{color: [1, 0.5, 0], ka: 0, kd: 1, ks: 0, opacity: 0.5}}
            transform: {{rotate: [-90, 0, 0]}}
        """
    for shade in ("flat", "gouraud", "phong"):
        rgb, _ = centre(render_text(tmp_path, text, hsr=hsr, shade=shade))
        np.testing.assert_allclose(rgb, 0.5 * np.array([1, 0.5, 0]) + 0.5 * BG, atol=1e-6)


def test_an_opaque_scene_builds_no_layers(tmp_path, monkeypatch):
    """opacity: 1 is the opaque path: no layer machinery runs (it is booby-trapped here)
    and the image is the same bytes as without the key."""
    import cg4render.render as render

    text = quads_scene([(0.5, 1, RED, 1), (0.0, 2, GREEN, 1)])
    plain = render_text(tmp_path, text.replace(", opacity: 1", ""), hsr="zbuffer")

    def trap(*args, **kwargs):
        raise AssertionError("the layered path ran for an opaque scene")

    monkeypatch.setattr(render, "layered_band", trap)
    for name in ALGORITHMS:
        monkeypatch.setattr(hsr_registry.algorithm(name), "prepare_layers", trap)
        r = render_text(tmp_path, text, hsr=name)
        assert r.rgb.tobytes() == plain.rgb.tobytes()
        assert r.alpha.tobytes() == plain.alpha.tobytes()


# ---------------------------------------------------------------------------------------
# Every algorithm against the brute-force oracle

@pytest.fixture
def with_oracle(monkeypatch):
    monkeypatch.setitem(hsr_registry.REGISTRY, "oracle", "transparency_oracle")


def translucent_copy(tmp_path, name: str, opacity: float) -> str:
    """scenes/NAME.yaml with every material at `opacity`, written to tmp_path."""
    with open(os.path.join(SCENES, f"{name}.yaml")) as f:
        text = f.read()
    text = text.replace("meshes/", MESHES + "/").replace("ks: 0}", f"ks: 0, opacity: {opacity}}}")
    text = text.replace("shininess: 40}", f"shininess: 40, opacity: {opacity}}}")
    assert f"opacity: {opacity}" in text
    return write_scene(tmp_path, text, f"{name}.yaml")


def spheres_scene(tmp_path, n=50, seed=5) -> str:
    """n overlapping icospheres, opacity 0.2..0.8, random colours (fixed seed)."""
    rng = np.random.default_rng(seed)
    objects = "".join(
        f"""
          - primitive: icosphere
            subdivisions: 1
            radius: {r:.3f}
            material: {{color: {np.round(c, 3).tolist()}, opacity: {o:.3f}}}
            transform: {{translate: {np.round(t, 3).tolist()}}}"""
        for r, c, o, t in zip(rng.uniform(0.2, 0.5, n), rng.uniform(0, 1, (n, 3)),
                              rng.uniform(0.2, 0.8, n), rng.uniform(-1, 1, (n, 3))))
    return write_scene(tmp_path, f"""
        image: {{width: 96, height: 72, background: [0.1, 0.2, 0.3]}}
        objects:{objects}
        """, "spheres.yaml")


def assert_agrees_with_oracle(path, hsr, shade, width=None, height=None):
    scene = load_scene(path)
    options = dict(shade=shade, width=width, height=height)
    expected = render_scene(scene, RenderOptions(hsr="oracle", **options))
    actual = render_scene(scene, RenderOptions(hsr=hsr, **options))
    assert expected.alpha.max() > 0.5                  # something translucent is seen
    np.testing.assert_allclose(actual.rgb, expected.rgb, atol=1e-6, rtol=0)
    np.testing.assert_allclose(actual.alpha, expected.alpha, atol=1e-6, rtol=0)
    assert np.array_equal(actual.face, expected.face)  # the nearest surface
    assert np.array_equal(actual.depth, expected.depth)


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("name", ["pierce", "cyclic"])
def test_piercing_and_cyclic_translucent_triangles(tmp_path, with_oracle, hsr, name):
    path = translucent_copy(tmp_path, name, 0.5)
    for shade in ("flat", "phong"):
        assert_agrees_with_oracle(path, hsr, shade, 96, 96)


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_translucent_bunny(tmp_path, with_oracle, hsr):
    assert_agrees_with_oracle(translucent_copy(tmp_path, "bunny", 0.3), hsr, "phong",
                              120, 90)


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_fifty_translucent_spheres(tmp_path, with_oracle, hsr):
    assert_agrees_with_oracle(spheres_scene(tmp_path), hsr, "gouraud")


def stack_scene(tmp_path, width: int, height: int, samples: int = 1) -> str:
    """200 translucent full-width strips (kt 0.99, grey 0.5 ambient) over a 0.1 grey."""
    quads = "".join(
        f"\n  - {{primitive: plane, size: 1, material: {{color: [0.5, 0.5, 0.5], ka: 1,"
        f" kd: 0, ks: 0, opacity: 0.01}}, transform: {{scale: [8, 1, 1],"
        f" rotate: [90, 0, 0], translate: [0, 0, {-k * 0.01:.2f}]}}}}" for k in range(200))
    return write_scene(tmp_path, f"image: {{width: {width}, height: {height}, samples: "
                       f"{samples}, background: [0.1, 0.1, 0.1]}}\ncamera: {{eye: [0, 0, 5],"
                       " look_at: [0, 0, 0], fov: 40}\nlights: [{type: ambient, color:"
                       " [1, 1, 1]}]\nobjects:" + quads + "\n")


def cli_peak_mib(*args) -> float:
    """Run `cg4render ARGS` in a child process; its peak RSS in MiB (it must succeed)."""
    import subprocess
    import sys

    wrapper = ("import sys\nfrom cg4render.cli import main\n"
               "from cg4render.tools.stress import peak_rss_mb\n"
               "try:\n    main(sys.argv[1:])\nexcept SystemExit as exc:\n    status = exc.code\n"
               "print('peak-mib', peak_rss_mb(), file=sys.stderr)\nsys.exit(status)\n")
    proc = subprocess.run([sys.executable, "-c", wrapper, *args], capture_output=True,
                          text=True, timeout=1200)
    assert proc.returncode == 0, proc.stderr
    return float(proc.stderr.split("peak-mib")[1].split()[0])


@pytest.mark.slow
def test_two_hundred_layers_in_bounded_memory(tmp_path):
    """200 translucent full-width strips (kt 0.99) at 1920x1080, through the command line
    to EXR: peak RSS under 2 GiB (the 94 million fragments alone would take 2.2 GiB as
    pixel, triangle and depth arrays), and the strip's centre is the 200-fold composite:
    A = 1 - 0.99^200, I = 0.5 A + 0.1 (1 - A)."""
    from cg4render.io.image import read_image

    out = tmp_path / "stack.exr"
    peak_mib = cli_peak_mib(stack_scene(tmp_path, 1920, 1080), "-o", str(out), "--shade",
                            "flat", "-q")
    print(f"200 layers at 1920x1080: peak RSS {peak_mib:.0f} MiB")
    assert peak_mib < 2048
    image = read_image(str(out))
    a = 1 - 0.99 ** 200
    np.testing.assert_allclose(image[540, 960, :4], [0.5 * a + 0.1 * (1 - a)] * 3 + [a],
                               atol=1e-5)
    assert image[0, 960, 3] == 0


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_two_translucent_planes_crossing_over_the_whole_image(tmp_path, with_oracle, hsr):
    """Two tilted quads that pierce each other along a vertical line, each covering the
    whole image: every area of Warnock's is surrounded by both, and their order flips
    across the line, so no area holding the line may be decided by one order."""
    text = f"""
        image: {{width: 64, height: 48, background: {BG.tolist()}}}
        camera: {{eye: [0, 0, 5], look_at: [0, 0, 0], fov: 40}}
        objects:
          - primitive: plane
            size: 8
            material: {{color: [1, 0.2, 0.1], opacity: 0.5}}
            transform: {{rotate: [90, 30, 0]}}
          - primitive: plane
            size: 8
            material: {{color: [0.1, 0.3, 1], opacity: 0.4}}
            transform: {{rotate: [90, -30, 0], translate: [0.3, 0, 0]}}
        """
    assert_agrees_with_oracle(write_scene(tmp_path, text), hsr, "phong")


@pytest.mark.parametrize("name", ["teapot", "pierce", "cyclic"])
def test_abuffer_is_the_zbuffer_on_opaque_scenes(name):
    """With opaque surfaces only, the head of each sorted list is the depth buffer's
    winner (largest q, then the lowest index): the same ids and the same bytes."""
    scene = load_scene(os.path.join(SCENES, f"{name}.yaml"))
    z = render_scene(scene, RenderOptions(hsr="zbuffer", width=160, height=120))
    a = render_scene(scene, RenderOptions(hsr="abuffer", width=160, height=120))
    assert (z.face >= 0).sum() > 1000
    assert np.array_equal(a.face, z.face)
    assert a.rgb.tobytes() == z.rgb.tobytes() and a.alpha.tobytes() == z.alpha.tobytes()


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_stats_count_the_layers(tmp_path, hsr):
    """--stats: the longest list is 3 where three quads overlap, and the fragments
    composited are the quads' pixels summed (each quad rendered alone, opaque)."""
    from cg4render.render import Stats

    quads = [(0.0, 2, GREEN, 0.25), (-0.5, 3, BLUE, 0.8), (0.5, 1, RED, 0.5)]
    alone = sum(int(render_text(tmp_path, quads_scene([(z, s, c, 1)])).alpha.sum())
                for z, s, c, _ in quads)
    stats = Stats()
    render_scene(load_scene(write_scene(tmp_path, quads_scene(quads))),
                 RenderOptions(hsr=hsr), stats)
    assert stats.counts["max layers"] == 3
    assert stats.counts["layer fragments"] == alone


def test_exr_layers_channel(tmp_path):
    """Through glass the EXR holds `layers`: 2 where both quads are seen, 1 where one is,
    0 on the background; an opaque scene's EXR has no such channel."""
    import OpenImageIO as oiio

    from cg4render.render import RenderOptions as Options
    from cg4render.render import render_to_file

    glass = write_scene(tmp_path, quads_scene(TWO), "glass.yaml")
    opaque = write_scene(tmp_path, quads_scene([(z, s, c, 1) for z, s, c, _ in TWO]),
                         "opaque.yaml")
    for path, name in ((glass, "glass.exr"), (opaque, "opaque.exr")):
        render_to_file(path, str(tmp_path / name), Options(hsr="painter", shade="flat"))
    spec = oiio.ImageBuf(str(tmp_path / "glass.exr")).spec()
    pixels = oiio.ImageBuf(str(tmp_path / "glass.exr")).get_pixels(oiio.FLOAT)
    layers = pixels[..., list(spec.channelnames).index("layers")]
    assert (layers[24, 32], layers[24, 21], layers[0, 0]) == (2, 1, 0)
    names = oiio.ImageBuf(str(tmp_path / "opaque.exr")).spec().channelnames
    assert names == ("R", "G", "B", "A", "Z", "objectid", "primid")
