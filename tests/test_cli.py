"""The command line as a user meets it: outputs, EXR channels, errors, same bytes twice."""

import os
import re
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


def test_threads_change_the_time_not_the_bytes(tmp_path):
    """640x480 is three bands of 2^17 pixels: the threads share them and the front end."""
    scene = write_scene(tmp_path, f"""
        image: {{width: 640, height: 480}}
        objects:
          - mesh: {MESHES}/spot.obj
        """)
    outputs = [tmp_path / f"t{n}.exr" for n in (1, 3)]
    for n, out in zip((1, 3), outputs):
        assert run(scene, "-o", out, "--threads", n).returncode == 0
    assert outputs[0].read_bytes() == outputs[1].read_bytes()
    assert run(scene, "-o", tmp_path / "x.png", "--threads", 0).returncode == 2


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
    r = run(scene, "-o", tmp_path / "out.gif")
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


def test_stats_count_specular_points_over_every_batch(tmp_path):
    """A small band size splits the shading into many batches; the count is the sum:
    every visible pixel of a ks > 0 cube under one light is a specular point."""
    from cg4render.render import RenderOptions, Stats, render_scene
    from cg4render.scene import load_scene

    scene = write_scene(tmp_path, """
        image: {width: 64, height: 48}
        lights: [{type: directional, direction: [-1, -1, -1]}]
        objects:
          - {primitive: cube, material: {ks: 0.5}}
        """)
    stats = Stats()
    result = render_scene(load_scene(scene), RenderOptions(band_pixels=256), stats)
    visible = int(np.count_nonzero(result.face >= 0))
    assert visible > 256
    assert stats.counts["specular points"] == stats.counts["lit points"] == visible


@pytest.mark.parametrize("band_pixels", [None, 300])
def test_exr_primid_is_the_faces_row_in_its_own_mesh(tmp_path, band_pixels):
    """Two cubes of 12 faces: the second cube's primid runs 0..11 (its own rows), and is
    the scene-wide face index minus 12, whole-image and streamed alike."""
    from cg4render.render import RenderOptions, render_scene, render_to_file
    from cg4render.scene import load_scene

    scene = write_scene(tmp_path, """
        image: {width: 64, height: 32}
        camera: {eye: [0, 1.5, 6], look_at: [0, 0, 0]}
        objects:
          - {primitive: cube, transform: {translate: [-1.2, 0, 0]}}
          - {primitive: cube, transform: {translate: [1.2, 0, 0], rotate: [0, 30, 0]}}
        """)
    options = RenderOptions() if band_pixels is None else RenderOptions(band_pixels=band_pixels)
    out = str(tmp_path / "ids.exr")
    render_to_file(scene, out, options)
    from cg4render.io.image import read_pixels as read_with_names

    exr, spec = read_with_names(out)
    names = list(spec.channelnames)
    primid, objectid = exr[..., names.index("primid")], exr[..., names.index("objectid")]
    face = render_scene(load_scene(scene), RenderOptions()).face
    second = objectid == 1
    assert second.any() and (objectid == 0).any()
    np.testing.assert_array_equal(primid[second], face[second] - 12)
    np.testing.assert_array_equal(primid[objectid == 0], face[objectid == 0])
    assert primid.max() < 12 and np.all(primid[objectid < 0] == -1)


def test_options_that_do_nothing_are_warned_in_one_line_each(tmp_path):
    scene = write_scene(tmp_path, SMALL)
    r = run(scene, "-o", tmp_path / "o.exr", "--linear", "--bit-depth", "16", "--keep-size")
    assert r.returncode == 0, r.stderr
    warnings = r.stderr.strip().splitlines()
    assert [w.split("warning: ")[1].split()[0] for w in warnings] == \
        ["--keep-size", "--linear", "--bit-depth"]
    # the same flags where they act: no word
    r = run(scene, "-o", tmp_path / "o.png", "--linear", "--bit-depth", "16",
            "--halftone", "3x3", "--keep-size")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    r = run(scene, "-o", tmp_path / "q.exr", "--linear", "-q")
    assert r.returncode == 0 and r.stderr == "" and r.stdout == ""


def test_group_help_says_where_the_render_options_are():
    r = run("--help")
    assert r.returncode == 0 and "`cg4render render --help` lists every render option" in r.stdout
    r = run("render", "--help")
    assert "--shade" in r.stdout and "--hsr" in r.stdout


@pytest.fixture(scope="module")
def format_renders(tmp_path_factory):
    """The same small render written as every output format, twice (in-process)."""
    from cg4render.io.image import OUTPUT_FORMATS
    from cg4render.render import RenderOptions, render_to_file

    folder = tmp_path_factory.mktemp("formats")
    scene = write_scene(folder, SMALL)
    for run_no in (1, 2):
        for ext in OUTPUT_FORMATS:
            render_to_file(scene, str(folder / f"out{run_no}{ext}"), RenderOptions())
    return folder


@pytest.mark.parametrize("ext", [".tif", ".tiff", ".ppm", ".bmp", ".tga", ".jpg", ".jpeg"])
def test_display_formats_hold_the_png_codes(format_renders, ext):
    png = read_image(str(format_renders / "out1.png"))
    other = read_image(str(format_renders / f"out1{ext}"))
    assert other.shape[:2] == png.shape[:2]
    if ext in (".jpg", ".jpeg"):   # lossy: the codes within a few steps on average
        assert np.abs(other[..., :3] - png[..., :3]).mean() < 3 / 255
    else:
        np.testing.assert_array_equal(other[..., :3], png[..., :3])
    assert (format_renders / f"out1{ext}").read_bytes() == \
        (format_renders / f"out2{ext}").read_bytes()


def test_hdr_holds_the_exr_colour_to_rgbe_precision(format_renders):
    exr = read_image(str(format_renders / "out1.exr"))[..., :3]
    hdr = read_image(str(format_renders / "out1.hdr"))
    assert hdr.shape == exr.shape
    # RGBE: an 8-bit mantissa per channel under a shared exponent (1/256 of the largest)
    np.testing.assert_allclose(hdr, exr, rtol=0, atol=exr.max() / 128)
    assert (format_renders / "out1.hdr").read_bytes() == (format_renders / "out2.hdr").read_bytes()


def test_other_formats_follow_the_same_error_rules(tmp_path):
    scene = write_scene(tmp_path, SMALL)
    r = run(scene, "-o", tmp_path / "o.jpg", "--bit-depth", "16")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "hold 8 bits" in r.stderr
    r = run(scene, "-o", tmp_path / "missing" / "o.tif")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "folder does not exist" in r.stderr
    r = run(scene, "-o", tmp_path / "o.gif")
    assert r.returncode == 2 and ".hdr" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]


class FakeTerminal:
    def __init__(self):
        self.text = ""

    def isatty(self):
        return True

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_progress_line_counts_bands_on_a_terminal_and_is_erased(tmp_path, monkeypatch):
    from cg4render.cli.progress import BandProgress, progress_wanted
    from cg4render.render import RenderOptions, render_to_file

    monkeypatch.delenv("CI", raising=False)
    monkeypatch.setenv("TERM", "xterm")
    terminal = FakeTerminal()
    assert progress_wanted(terminal) and not progress_wanted(terminal, quiet=True)
    progress = BandProgress(terminal, delay=0.0)
    scene = write_scene(tmp_path, SMALL)
    render_to_file(scene, str(tmp_path / "o.png"), RenderOptions(band_pixels=48 * 4),
                   progress=progress)
    progress.close()
    shown = re.findall(r"band (\d+)/(\d+)", terminal.text)
    assert shown[-1] == ("9", "9")                  # 36 rows in bands of 4 rows
    assert [int(d) for d, _ in shown] == list(range(1, 10))
    # erased: the last write blanks the line and returns to its start
    assert terminal.text.endswith("\r") and terminal.text[:-1].split("\r")[-1].strip() == ""


def test_no_progress_line_in_logs_in_ci_or_before_the_first_second(monkeypatch):
    import io

    from cg4render.cli.progress import BandProgress, progress_wanted

    assert not progress_wanted(io.StringIO())          # a log file or a pipe
    monkeypatch.setenv("CI", "true")
    assert not progress_wanted(FakeTerminal())         # a CI service, even with a terminal
    monkeypatch.delenv("CI")
    monkeypatch.setenv("TERM", "dumb")
    assert not progress_wanted(FakeTerminal())
    terminal = FakeTerminal()
    quick = BandProgress(terminal)                     # a render under a second
    quick(1, 2), quick(2, 2), quick.close()
    assert terminal.text == ""
