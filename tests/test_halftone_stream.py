"""Halftones streamed band by band: the same pixels as the whole image, in a band's memory.

The oracle is apply_halftone on the whole image (itself checked against the sequential
Floyd-Steinberg and the pattern tables in test_halftone.py).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from cg4render.cli import main
from cg4render.io.image import read_image, write_pixels
from cg4render.post.halftone import METHODS, BandHalftone, apply_halftone
from cg4render.render import (
    RenderOptions,
    post_process,
    render_scene,
    render_to_file,
    write_result,
)
from cg4render.scene import load_scene

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = """\
image: {width: 61, height: 37, background: [0.2, 0.3, 0.4]}
lights:
  - {type: ambient, color: [1, 1, 1]}
  - {type: directional, direction: [-1, -1, -1], color: [0.8, 0.8, 0.8]}
objects:
  - primitive: icosphere
"""


@pytest.mark.parametrize("rows", [1, 5, 16, 37])
@pytest.mark.parametrize("method", METHODS)
def test_bands_give_the_whole_image(method, rows):
    """Bands of any height, halftoned in order, equal the whole image bit for bit
    (and so do the CMYK plates)."""
    rgb = np.random.default_rng(7).random((37, 61, 3)) * 1.2 - 0.1   # some out of [0, 1]
    whole = apply_halftone(rgb, method)
    tone = BandHalftone(method)
    parts, plates = [], []
    for y in range(0, 37, rows):
        parts.append(tone(rgb[y:y + rows]))
        plates.append(tone.separations)
    assert np.array_equal(np.vstack(parts), whole)
    if method == "cmyk":
        from cg4render.post.halftone import cmyk_separations
        assert np.array_equal(np.vstack(plates), cmyk_separations(rgb))


@pytest.fixture
def scene_path(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE)
    return str(path)


@pytest.mark.parametrize("ext", [".png", ".exr"])
@pytest.mark.parametrize("method, keep_size", [("floyd-steinberg", False), ("3x3", False),
                                               ("2x2", True), ("bayer4", False),
                                               ("cmyk", False)])
def test_streamed_halftone_file_has_the_bytes_of_a_whole_image_write(
        scene_path, tmp_path, ext, method, keep_size):
    """render_to_file (bands of 300 pixels, halftoned as they come) writes the bytes
    of the whole-image render, post_process and write_result."""
    streamed = tmp_path / ("streamed" + ext)
    kw = dict(halftone=method, keep_size=keep_size)
    render_to_file(scene_path, str(streamed), RenderOptions(band_pixels=300, **kw))
    options = RenderOptions(keep_buffers=ext == ".exr", **kw)
    whole = tmp_path / ("whole" + ext)
    result = render_scene(load_scene(scene_path), options)
    post_process(result, options)
    write_result(str(whole), result, options)
    assert streamed.read_bytes() == whole.read_bytes()


def test_streamed_separations_are_the_whole_image_plates(scene_path, tmp_path):
    from cg4render.post.halftone import cmyk_separations

    result = CliRunner().invoke(main, [scene_path, "-o", str(tmp_path / "print.png"),
                                       "--halftone", "cmyk", "--separations",
                                       str(tmp_path / "plate")])
    assert result.exit_code == 0, result.stderr
    shaded = render_scene(load_scene(scene_path), RenderOptions()).rgb
    seps = cmyk_separations(shaded.astype(np.float64))
    for ink, name in enumerate("cmyk"):
        plate = read_image(str(tmp_path / f"plate_{name}.png"))[..., 0]
        assert np.array_equal(plate == 0, seps[..., ink] > 0.5), name


def test_halftone_command_streams_the_same_pixels(tmp_path):
    """`cg4render halftone` (bands of the input file) equals apply_halftone of the whole."""
    rgb = np.random.default_rng(3).random((300, 257, 3)).astype(np.float32)
    exr = str(tmp_path / "in.exr")
    write_pixels(exr, rgb, ("R", "G", "B"))
    out = str(tmp_path / "fs.png")
    result = CliRunner().invoke(main, ["halftone", exr, "-m", "floyd-steinberg", "-o", out])
    assert result.exit_code == 0, result.stderr
    expected = apply_halftone(rgb.astype(np.float64), "floyd-steinberg")[..., 0]
    assert np.array_equal(read_image(out)[..., 0], expected)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_halftone_refuses_non_finite_values(tmp_path, value):
    """NaN and infinities are refused (one line, the first pixel named, nothing written);
    negative and over-range values are clamped, as apply_halftone documents."""
    rgb = np.full((40, 30, 3), 0.5, np.float32)
    rgb[23, 11, 1] = value
    exr = str(tmp_path / "in.exr")
    write_pixels(exr, rgb, ("R", "G", "B"))
    result = CliRunner().invoke(main, ["halftone", exr, "-o", str(tmp_path / "o.png")])
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2 and len(lines) == 1, result.stderr
    assert "x=11, y=23" in lines[0] and exr in lines[0]
    assert sorted(os.listdir(tmp_path)) == ["in.exr"]


def test_halftone_clamps_negative_and_large_values(tmp_path):
    rgb = np.full((8, 8, 3), -3.0, np.float32)
    rgb[:, 4:] = 1e30
    exr = str(tmp_path / "in.exr")
    write_pixels(exr, rgb, ("R", "G", "B"))
    out = str(tmp_path / "o.png")
    result = CliRunner().invoke(main, ["halftone", exr, "-m", "floyd-steinberg", "-o", out])
    assert result.exit_code == 0, result.stderr
    on = read_image(out)[..., 0]
    assert np.all(on[:, :4] == 0) and np.all(on[:, 4:] == 1)   # no error spreads


def test_halftone_command_refuses_an_image_over_max_pixels(tmp_path):
    exr = str(tmp_path / "in.exr")
    write_pixels(exr, np.zeros((20, 20, 3), np.float32), ("R", "G", "B"))
    result = CliRunner().invoke(main, ["halftone", exr, "-m", "3x3", "--max-pixels", "3000",
                                       "-o", str(tmp_path / "o.png")])
    assert result.exit_code == 2 and "60x60 = 3600 pixels" in result.stderr
    assert sorted(os.listdir(tmp_path)) == ["in.exr"]


LIMITED = """\
import resource, sys
limit = int(sys.argv[1]) << 20
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
from cg4render.cli import main
sys.argv = ["cg4render", *sys.argv[2:]]
main()
"""


@pytest.mark.slow
def test_floyd_steinberg_render_fits_a_band_sized_memory_limit(tmp_path):
    """A 2896 x 2896 Floyd-Steinberg render (8.4 M pixels) under a 1 GiB address-space
    limit: the whole-image halftone needed about 85 bytes per pixel (710 MB) on top of
    the ~450 MB the process maps at rest, so it ran out; the streamed one holds a band."""
    scene = tmp_path / "far.yaml"
    scene.write_text("image: {width: 64, height: 48, background: [0.4, 0.5, 0.6]}\n"
                     "camera: {eye: [0, 0, 10], look_at: [0, 0, 0], fov: 30}\n"
                     "lights: [{type: ambient, color: [1, 1, 1]}]\n"
                     "objects: [{primitive: cube}]\n")
    out = tmp_path / "fs.png"
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-c", LIMITED, "1024", str(scene), "-o", str(out),
                           "--halftone", "floyd-steinberg", "--width", "2896",
                           "--height", "2896", "-q"], capture_output=True, text=True,
                          cwd=REPO, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert read_image(str(out)).shape == (2896, 2896, 3)
