"""The command line as a user meets it: outputs, EXR channels, errors, same bytes twice."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import MESHES, SCENES, write_scene

from cg4render.io.image import read_image

SMALL = """
    image: {width: 48, height: 36}
    objects:
      - primitive: icosphere
        subdivisions: 2
    """


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cg4render", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd)


def test_renders_png_as_typed_in_the_readme(tmp_path):
    scene = write_scene(tmp_path, SMALL)
    out = tmp_path / "out.png"
    r = run(scene, "--hsr", "zbuffer", "--shade", "phong", "-o", out)
    assert r.returncode == 0, r.stderr
    img = read_image(str(out))
    assert img.shape == (36, 48, 3)
    assert img.max() > 0.5 and img[0, 0].max() == 0       # a lit sphere on black


def test_width_height_override_and_exr_channels(tmp_path):
    scene = write_scene(tmp_path, SMALL)
    out = tmp_path / "out.exr"
    r = run(scene, "--shade", "gouraud", "-o", out, "--width", 64, "--height", 40)
    assert r.returncode == 0, r.stderr
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(str(out))
    spec = inp.spec()
    pixels = inp.read_image(format=oiio.FLOAT)
    inp.close()
    assert (spec.width, spec.height) == (64, 40)
    names = list(spec.channelnames)   # EXR stores channels in its own (sorted) order
    assert sorted(names) == sorted(["R", "G", "B", "A", "Z", "primid", "objectid"])
    a, z, prim, obj = (pixels[..., names.index(k)] for k in ("A", "Z", "primid", "objectid"))
    empty = a == 0
    assert empty.any() and (~empty).any()
    assert np.all(np.isinf(z[empty])) and np.all(prim[empty] == -1) and np.all(obj[empty] == -1)
    assert np.all(np.isfinite(z[~empty])) and np.all(prim[~empty] >= 0) and np.all(obj[~empty] == 0)
    assert np.all(prim == np.round(prim))
    # the camera frames the unit sphere from +z: depth in (d - 1, d + 1)
    oiiotool = shutil.which("oiiotool", path=os.path.dirname(sys.executable))
    if oiiotool:
        info = subprocess.run([oiiotool, "--info", "-v", str(out)], capture_output=True, text=True)
        assert info.returncode == 0 and "primid" in info.stdout and "objectid" in info.stdout


def test_same_scene_same_bytes(tmp_path):
    scene = write_scene(tmp_path, f"""
        image: {{width: 96, height: 72}}
        objects:
          - mesh: {MESHES}/spot.obj
            transform: {{rotate: [0, 140, 0]}}
        """)
    for ext in ("png", "exr"):
        a, b = tmp_path / f"a.{ext}", tmp_path / f"b.{ext}"
        assert run(scene, "-o", a).returncode == 0
        assert run(scene, "-o", b).returncode == 0
        assert a.read_bytes() == b.read_bytes()


def test_stats_name_the_stages_and_what_was_skipped(tmp_path):
    scene = write_scene(tmp_path, """
        image: {width: 40, height: 30}
        lights: [{type: directional, direction: [0, 0, -1]}]
        objects:
          - {primitive: cube, material: {ks: 0}}
        """)
    r = run(scene, "--shade", "flat", "--stats", "-o", tmp_path / "o.png")
    assert r.returncode == 0, r.stderr
    for text in ("load scene", "cull", "transform and clip", "visibility (zbuffer)",
                 "shading (flat)", "write", "triangles", "fragments",
                 "skipped (flat shading)", "skipped (ks = 0)"):
        assert text in r.stdout, text
    assert "spot" not in r.stdout


def test_only_what_the_scene_needs_runs(tmp_path, monkeypatch):
    """No spot factor without spotlights, no specular where ks = 0, no EXR for a PNG."""
    from cg4render.io import image
    from cg4render.render import RenderOptions, render_to_file
    from cg4render.shading import light

    called = []
    monkeypatch.setattr(light, "warn_spot_factor", lambda *a: called.append("spot"))
    monkeypatch.setattr(light, "specular", lambda *a: called.append("specular"))
    monkeypatch.setattr(image, "write_exr", lambda *a: called.append("exr"))
    scene = write_scene(tmp_path, """
        image: {width: 24, height: 24}
        lights: [{type: point, position: [0, 0, 5]}]
        objects: [{primitive: icosphere, material: {ks: 0}}]
        """)
    render_to_file(scene, str(tmp_path / "o.png"), RenderOptions())
    assert called == []


def test_demo_scene_renders(tmp_path):
    r = run(os.path.join(SCENES, "default.yaml"), "-o", tmp_path / "d.png", "--width", 64,
            "--height", 48)
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout


ERRORS = [
    ("missing mesh", "objects:\n  - mesh: nowhere.obj\n", ":2: mesh nowhere.obj: file not found"),
    ("unknown key", "objects:\n  - primitive: cube\n    matrial: {ka: 1}\n",
     ":3: unknown key 'matrial' in objects[0] (cube) (did you mean 'material'?)"),
    ("wrong type", "image:\n  width: wide\nobjects: [{primitive: cube}]\n",
     ":2: image.width must be a number, not a string"),
    ("broken yaml", "objects: [primitive: cube\n", "invalid YAML"),
    ("undefined material", "objects:\n  - {primitive: cube, material: clya}\nmaterials: {clay: {}}\n",
     ":2: objects[0].material 'clya' is not defined (did you mean 'clay'?)"),
]


@pytest.mark.parametrize("name,text,message", ERRORS, ids=[e[0] for e in ERRORS])
def test_user_errors_are_one_line_exit_2_and_leave_nothing(tmp_path, name, text, message):
    scene = tmp_path / "bad.yaml"
    scene.write_text(text)
    out = tmp_path / "out.png"
    r = run(scene, "-o", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert str(scene) in lines[0] and message in lines[0]
    assert "Traceback" not in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["bad.yaml"]


def test_bad_option_and_unwritable_output(tmp_path):
    scene = write_scene(tmp_path, SMALL)
    r = run(scene, "--shade", "toon")
    assert r.returncode == 2 and "toon" in r.stderr
    r = run(scene, "-o", tmp_path / "missing" / "out.png")
    assert r.returncode == 2 and "output folder does not exist" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = run(scene, "-o", tmp_path / "out.tga")
    assert r.returncode == 2 and "unsupported output format" in r.stderr
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    if not os.access(ro, os.W_OK):  # root can write anywhere; the check is moot then
        r = run(scene, "-o", ro / "out.png")
        assert r.returncode == 2 and "not writable" in r.stderr


def test_a_failed_render_keeps_the_good_file(tmp_path):
    good = write_scene(tmp_path, SMALL, "good.yaml")
    bad = write_scene(tmp_path, "objects: [{mesh: gone.obj}]\n", "bad.yaml")
    out = tmp_path / "out.png"
    assert run(good, "-o", out).returncode == 0
    before = out.read_bytes()
    assert run(bad, "-o", out).returncode == 2
    assert out.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["bad.yaml", "good.yaml", "out.png"]


def test_debug_shows_the_traceback(tmp_path):
    scene = write_scene(tmp_path, "objects: [{mesh: gone.obj}]\n")
    r = run(scene, "--debug", "-o", tmp_path / "o.png")
    assert r.returncode != 0 and "Traceback" in r.stderr


def test_bad_halftone_and_oversized_output_fail_before_rendering(tmp_path):
    scene = write_scene(tmp_path, SMALL)
    r = run(scene, "--halftone", "dots", "-o", tmp_path / "o.png")
    assert r.returncode == 2 and "valid methods" in r.stderr
    # 48 x 36 fits 2000 pixels, but the grown 3x3 halftone (144 x 108) does not
    r = run(scene, "--halftone", "3x3", "--max-pixels", 2000, "-o", tmp_path / "o.png")
    assert r.returncode == 2 and "144x108" in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["scene.yaml"]


def test_exr_with_samples_is_premultiplied_with_coverage_alpha(tmp_path):
    """--samples 16 to EXR: A is the covered fraction (sixteenths), RGB premultiplied
    (so PNG = RGB + (1 - A) background), Z and primid from the central sample."""
    scene = write_scene(tmp_path, SMALL.replace("36}", "36, background: [0.2, 0.4, 0.6]}"))
    exr, png = tmp_path / "out.exr", tmp_path / "out.png"
    for out in (exr, png):
        r = run(scene, "--samples", 16, "--linear", "-o", out)
        assert r.returncode == 0, r.stderr
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(str(exr))
    names = list(inp.spec().channelnames)
    pixels = inp.read_image(format=oiio.FLOAT)
    inp.close()
    rgb = pixels[..., [names.index(c) for c in "RGB"]]
    a, z, prim = (pixels[..., names.index(k)] for k in ("A", "Z", "primid"))
    assert np.array_equal(a * 16, np.round(a * 16)) and ((a > 0) & (a < 1)).any()
    assert np.all(rgb[a == 0] == 0)                                   # premultiplied
    assert np.all(rgb <= a[..., None] + 1e-6)                         # colour <= 1 times A
    # the central sample decides the ids: never an id without coverage
    assert np.all(prim[a == 0] == -1) and np.all(np.isinf(z[prim == -1]))
    background = read_image(str(png))[0, 0]
    over = rgb + (1 - a[..., None]) * background
    assert np.abs(read_image(str(png)) - over).max() <= 0.5 / 255 + 1e-6
