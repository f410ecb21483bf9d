"""The Python API: cg4render.render(scene, **options) -> Image, against the CLI's own output."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import MESHES, write_scene

import cg4render
from cg4render.io.image import read_pixels
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

SCENE = """
image: {width: 48, height: 36, background: [0.1, 0.2, 0.3]}
objects:
  - {primitive: icosphere, subdivisions: 2, transform: {translate: [-0.8, 0, 0]}}
  - {primitive: cube, transform: {scale: 0.6, translate: [0.9, 0, 0], rotate: [20, 30, 0]}}
"""


@pytest.fixture
def scene(tmp_path):
    return write_scene(tmp_path, SCENE)


def exr_channels(path):
    pixels, spec = read_pixels(path)
    return {name: pixels[..., k] for k, name in enumerate(spec.channelnames)}


def test_render_gives_the_clis_exr_buffers(scene, tmp_path):
    image = cg4render.render(scene, shade="gouraud", hsr="painter")
    out = tmp_path / "cli.exr"
    r = subprocess.run([sys.executable, "-m", "cg4render", scene, "--shade", "gouraud",
                        "--hsr", "painter", "-o", str(out), "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    exr = exr_channels(out)
    np.testing.assert_array_equal(image.rgb, np.stack([exr[c] for c in "RGB"], axis=-1))
    np.testing.assert_array_equal(image.alpha, exr["A"])
    np.testing.assert_array_equal(image.depth.astype(np.float32), exr["Z"])
    np.testing.assert_array_equal(image.primid, exr["primid"])
    np.testing.assert_array_equal(image.objectid, exr["objectid"])


def test_image_arrays_are_as_documented(scene):
    image = cg4render.render(scene)
    h, w = 36, 48
    assert (image.height, image.width) == (h, w)
    assert image.rgb.shape == (h, w, 3) and image.rgb.dtype == np.float32
    assert image.alpha.shape == (h, w) and image.alpha.dtype == np.float32
    assert image.depth.shape == (h, w) and image.depth.dtype == np.float64
    assert image.primid.dtype == np.int64 and image.objectid.dtype == np.int64
    empty = image.alpha == 0
    assert empty.any() and (~empty).any()
    assert np.all(np.isinf(image.depth[empty])) and np.all(np.isfinite(image.depth[~empty]))
    assert np.all(image.primid[empty] == -1) and np.all(image.objectid[empty] == -1)
    np.testing.assert_allclose(image.rgb[empty], np.broadcast_to([0.1, 0.2, 0.3], (empty.sum(), 3)))
    # the cube's rows in its own mesh (12 faces), the sphere's in its own (320)
    assert set(np.unique(image.objectid)) == {-1, 0, 1}
    assert image.primid[image.objectid == 1].max() < 12
    assert image.primid[image.objectid == 0].max() < 320
    assert cg4render.render(scene, precision="float32").depth.dtype == np.float32
    assert "shading" in image.stats.format_table()


def test_a_dict_a_path_and_a_scene_give_the_same_image(scene, tmp_path, monkeypatch):
    from_path = cg4render.render(scene, shade="flat")
    doc = yaml.safe_load(SCENE)
    from_dict = cg4render.render(doc, shade="flat")
    from_scene = cg4render.render(load_scene(scene), shade="flat")
    oracle = render_scene(load_scene(scene), RenderOptions(shade="flat")).rgb
    for image in (from_path, from_dict, from_scene):
        np.testing.assert_array_equal(image.rgb, oracle)
    # a dict's relative mesh paths start from the working folder
    monkeypatch.chdir(MESHES)
    bunny = cg4render.render({"objects": [{"mesh": "bunny.obj"}]}, width=32, height=24)
    assert bunny.alpha.sum() > 50


def test_save_writes_what_the_cli_writes(scene, tmp_path):
    image = cg4render.render(scene)
    for ext in (".png", ".exr", ".jpg"):
        saved = image.save(tmp_path / f"api{ext}")
        cli = tmp_path / f"cli{ext}"
        subprocess.run([sys.executable, "-m", "cg4render", scene, "-o", str(cli), "-q"],
                       check=True)
        np.testing.assert_array_equal(read_pixels(saved)[0], read_pixels(cli)[0])
    with pytest.raises(cg4render.UserError, match="unsupported output format"):
        image.save(tmp_path / "x.gif")
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("api")) == \
        ["api.exr", "api.jpg", "api.png"]


def test_repr_png_is_the_8_bit_srgb_image(scene, tmp_path):
    image = cg4render.render(scene)
    data = image._repr_png_()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    shown = tmp_path / "shown.png"
    shown.write_bytes(data)
    np.testing.assert_array_equal(read_pixels(shown)[0], read_pixels(image.save(tmp_path / "s.png"))[0])


def test_errors_carry_the_clis_one_line_message(tmp_path):
    bad = write_scene(tmp_path, "objects:\n  - primitive: cube\n    material: {color: redd}\n",
                      name="bad.yaml")
    with pytest.raises(cg4render.UserError) as caught:
        cg4render.render(bad)
    r = subprocess.run([sys.executable, "-m", "cg4render", bad, "-o", str(tmp_path / "o.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr == f"cg4render: {caught.value}\n"
    assert "bad.yaml:3" in str(caught.value)


@pytest.mark.parametrize("options, message", [
    ({"shde": "flat"}, "did you mean 'shade'"),
    ({"hsr": "zbufer"}, "is not one of 'zbuffer', 'painter', 'warnock'"),
    ({"width": 0}, "whole number >= 1"),
    ({"cull": "no"}, "True or False"),
    ({"bit_depth": 12}, "is not one of 8, 16"),
])
def test_bad_options_are_one_line_user_errors(scene, options, message):
    with pytest.raises(cg4render.UserError, match=message) as caught:
        cg4render.render(scene, **options)
    assert "\n" not in str(caught.value)


def test_a_grown_halftone_has_no_buffers(scene):
    image = cg4render.render(scene, halftone="2x2")
    assert image.rgb.shape == (72, 96, 3) and image.depth is None and image.primid is None
    assert set(np.unique(image.rgb)) <= {0.0, 1.0}


def test_the_package_still_holds_its_modules():
    import cg4render.render as module

    assert module.RenderOptions is RenderOptions and callable(cg4render.render)
    assert cg4render.Image.__name__ == "Image"


def test_the_public_face_loads_in_a_fresh_interpreter(scene):
    """`import cg4render; cg4render.render(...)` with nothing else imported first (the
    README's first lines), and `cg4render.Image` likewise."""
    code = ("import sys, cg4render\n"
            "assert 'cg4render.render' not in sys.modules\n"
            "image = cg4render.render(sys.argv[1], width=8, height=6)\n"
            "assert isinstance(image, cg4render.Image) and image.rgb.shape == (6, 8, 3)\n")
    r = subprocess.run([sys.executable, "-c", code, scene], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
