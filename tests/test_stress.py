"""The stress suite (scenes/stress): no NaN/Inf anywhere, closed meshes watertight, float32 close.

Every scene runs with every HSR algorithm present, every shading model and both
precisions (cg4render.tools.stress.check_scene, the code behind `cg4render check`). The
16384 x 16384 image is the slow case: rendered once through the command line, its
peak memory measured.
"""

from __future__ import annotations

import glob
import os
import subprocess
import sys

import numpy as np
import pytest

from cg4render import hsr
from cg4render.geometry.mesh import load_object_mesh
from cg4render.scene import scene_from_bytes
from cg4render.tools.stress import (
    PRECISIONS,
    SHADINGS,
    check_scene,
    depth_resolution,
    mesh_topology,
    watertight_check,
)

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STRESS = os.path.join(REPO, "scenes", "stress")
SCENES = sorted(p for p in glob.glob(os.path.join(STRESS, "*.yaml"))
                if not p.endswith("huge_image.yaml"))
NAMES = [os.path.basename(p)[:-5] for p in SCENES]
# scenes whose closed meshes are cut by the near plane inside the view (parity does not
# hold there by construction): the eye sits on the torus and inside the cube
CUT_BY_NEAR = {"camera_plane"}
# scenes with no closed 2-manifold (the pillow's four faces share its diagonal)
NO_CLOSED = {"coplanar", "zero_normals"}
# float32 is not exact where a feature is ~1e-6 of the coordinates: sliver normals
FLOAT32_ROUGH = {"slivers": 0.1}
FLOAT32_TOLERANCE = 2e-3
MAX_PIXELS = 16384 * 16384


HSRS = hsr.available()
def scene_hsr_cases():
    """(scene, hsr) parameters, one per stress scene and algorithm."""
    return [pytest.param(path, h, id=f"{name}-{h}") for path, name in zip(SCENES, NAMES)
            for h in HSRS]


@pytest.fixture(scope="module")
def reports():
    """Each (scene, HSR) checked once, every shading and precision, shared by the tests;
    an HSR other than the z-buffer runs beside it, for the agreement column."""
    cache = {}

    def get(path, h="zbuffer"):
        if (path, h) not in cache:
            hsrs = ["zbuffer"] if h == "zbuffer" else ["zbuffer", h]
            cache[(path, h)] = check_scene(path, hsrs, SHADINGS, PRECISIONS, MAX_PIXELS)
        return cache[(path, h)]
    return get


@pytest.mark.parametrize("path, h", scene_hsr_cases())
def test_every_render_is_finite(path, h, reports):
    """Zero NaN or Inf in every image, depth and pixel count, every HSR algorithm and
    shading, both precisions (the final guard in render repaired nothing: it counts
    what it repairs); no render crashed."""
    runs = [r for r in reports(path, h).runs if r.hsr == h]
    assert len(runs) == len(SHADINGS) * len(PRECISIONS)
    assert [(r.shade, r.precision, r.error) for r in runs if r.error] == []
    assert [(r.shade, r.precision, r.nonfinite) for r in runs if r.nonfinite] == []
    assert all(r.covered > 0 for r in runs if r.precision == "float64")


@pytest.mark.parametrize("path", SCENES, ids=NAMES)
def test_closed_meshes_watertight(path, reports):
    """Along each pixel's ray, as many front as back fragments of the closed meshes."""
    rep = reports(path)
    name = os.path.basename(path)[:-5]
    for precision, w in rep.watertight.items():
        if name in CUT_BY_NEAR:
            assert w.status == "clipped"
        elif name in NO_CLOSED:
            assert w.status == "no closed mesh"
        else:
            assert w.status == "ok", (precision, w)
            assert (w.cracks, w.double) == (0, 0), (precision, w)
            assert w.pixels > 0


@pytest.mark.parametrize("path, h", scene_hsr_cases())
def test_float32_close_to_float64(path, h, reports):
    """After recentring and float64 clipping, float32 differs from float64 by at most
    2e-3 per channel (relative above 1), slivers aside; the visible face agrees on
    >= 99.5% of the pixels."""
    rep = reports(path, h)
    limit = FLOAT32_ROUGH.get(rep.name, FLOAT32_TOLERANCE)
    rows = [row for row in rep.rows if row["hsr"] == h]
    assert len(rows) == len(SHADINGS)
    for row in rows:
        assert "errors" not in row, row
        assert row["f32 err"] <= limit, row
        assert row["f32 ids"] <= 0.005, row


@pytest.mark.parametrize("path, h", [c for c in scene_hsr_cases() if c.values[1] != "zbuffer"])
def test_hsr_algorithms_agree(path, h, reports):
    """Each HSR algorithm sees the same face as the z-buffer on >= 99% of the covered
    pixels, except where coplanar polygons tie (coplanar, degenerate_faces' twins)."""
    rep = reports(path, h)
    rows = [row for row in rep.rows if row["hsr"] == h]
    assert rows and all("errors" not in row for row in rows), rows
    for row in rows:
        if rep.name not in ("coplanar", "degenerate_faces"):
            assert row["agree"] >= 0.99, row


def test_inside_out_mesh_has_negative_volume():
    """The inside-out octahedron's signed volume is -4/3 (by hand: 8 faces of the unit
    octahedron, volume 4/3), and flipping its winding makes it +4/3."""
    text = b"objects:\n  - mesh: meshes/inside_out_octahedron.obj\n"
    scene = scene_from_bytes(text, os.path.join(STRESS, "x.yaml"))
    mesh = load_object_mesh(scene.objects[0], scene.path)
    closed, volume = mesh_topology(mesh.vertices, mesh.faces)
    assert closed and volume == pytest.approx(-4.0 / 3.0)
    assert mesh_topology(mesh.vertices, mesh.faces[:, ::-1])[1] == pytest.approx(4.0 / 3.0)


# (scene, nearer object, farther object nested just behind it, z_ndc fails in float32)
NESTED = [("near_1e-6", 0, 1, True), ("far_1e7", 0, 1, True), ("near_far_extreme", 1, 2, True),
          ("zfight_normal", 0, 1, False), ("zfight_normal", 2, 3, False)]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("name, nearer, farther, extreme", NESTED,
                         ids=[f"{n}-{a}-{b}" for n, a, b, _ in NESTED])
def test_depth_buffer_q_resolves_nested_surfaces(name, nearer, farther, extreme, precision):
    """Comparing q = 1/w, a surface nested just behind another never shows through, for
    near = 1e-6, far/near = 1e7 and 1e13, in both precisions. The same comparison on
    z_ndc (a classic depth buffer's key) fails in float32 on most such pixels of the
    extreme scenes, so the scenes do stress depth precision; on the normal camera
    (near 0.1, far 100) z_ndc holds too."""
    scene = scene_from_bytes(open(os.path.join(STRESS, name + ".yaml"), "rb").read(),
                             os.path.join(STRESS, name + ".yaml"))
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    r = depth_resolution(scene, meshes, precision, nearer, farther)
    assert r["pixels"] > 500
    assert r["q"] == 0, r
    if precision == "float32" and extreme:
        assert r["z_ndc"] > 0.3 * r["pixels"], r
    elif precision == "float64" or not extreme:
        assert r["z_ndc"] == 0, r


def test_visibility_does_not_depend_on_near_and_far():
    """q = 1/w does not involve near or far: moving the near plane from 1 to 1e-3 and
    the far plane from 1e7 to 1e8 (no object crosses either) leaves the visible face of
    every pixel bit-identical, in both precisions."""
    from cg4render.render import RenderOptions, Stats, render_scene

    path = os.path.join(STRESS, "far_1e7.yaml")
    text = open(path, "rb").read()
    moved = text.replace(b"near: 1, far: 1.0e7", b"near: 1.0e-3, far: 1.0e8")
    assert moved != text
    for precision in PRECISIONS:
        faces = []
        for data in (text, moved):
            scene = scene_from_bytes(data, path)
            result = render_scene(scene, RenderOptions(shade="flat", precision=precision),
                                  Stats())
            faces.append(result.face)
        assert np.count_nonzero(faces[0] >= 0) > 1000
        assert np.array_equal(faces[0], faces[1])


TRANSFORMS = {
    "far from the origin": "{translate: [1.0e+6, -1.0e+6, 1.0e+6]}",
    "tiny": "{scale: 1.0e-6}",
    "tiny and far": "{scale: 1.0e-6, translate: [1.0e+6, 1.0e+6, 0]}",
    "huge": "{scale: 1.0e+6, rotate: [10, 20, 30]}",
    "sliver": "{scale: [1, 1.0e-6, 1], rotate: [30, 40, 0]}",
    "mirrored": "{scale: [-1, 1, 1], rotate: [0, 60, 0]}",
    "rotated": "{rotate: [123.4, -56.7, 89.1]}",
}


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("mesh", ["primitive: icosphere\n    subdivisions: 3",
                                  "mesh: ../meshes/armadillo.obj"], ids=["icosphere", "armadillo"])
@pytest.mark.parametrize("transform", list(TRANSFORMS), ids=list(TRANSFORMS))
def test_watertight_under_extreme_transforms(transform, mesh, precision):
    """A closed mesh, auto-framed, under each extreme transform: no crack, no double hit."""
    text = (f"image: {{width: 96, height: 72}}\nobjects:\n  - {mesh}\n"
            f"    transform: {TRANSFORMS[transform]}\n").encode()
    scene = scene_from_bytes(text, os.path.join(STRESS, "x.yaml"))
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    w = watertight_check(scene, meshes, precision, MAX_PIXELS, [True])
    assert w.status == "ok" and w.pixels > 100, w
    assert (w.cracks, w.double) == (0, 0), w


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("transform", ["sliver", "tiny and far", "rotated"])
def test_watertight_at_every_sample(transform, precision):
    """With 16 samples per pixel the parity is taken along the ray through every sample:
    no crack, no double hit, and about 16 times the pixels' count of covered rays."""
    text = (f"image: {{width: 64, height: 48}}\nobjects:\n  - primitive: icosphere\n"
            f"    subdivisions: 3\n    transform: {TRANSFORMS[transform]}\n").encode()
    scene = scene_from_bytes(text, os.path.join(STRESS, "x.yaml"))
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    per_pixel = watertight_check(scene, meshes, precision, MAX_PIXELS, [True])
    per_sample = watertight_check(scene, meshes, precision, MAX_PIXELS, [True], k=4)
    assert per_sample.status == "ok" and (per_sample.cracks, per_sample.double) == (0, 0)
    assert 15 * per_pixel.pixels < per_sample.pixels < 17 * per_pixel.pixels


def test_check_command_with_samples(tmp_path):
    """`cg4render check --samples 16 --aa ssaa` renders every case at 16 samples, counts
    cracks per sample and says so; a closed mesh stays sound."""
    proc = subprocess.run([sys.executable, "-m", "cg4render", "check",
                           os.path.join(STRESS, "inside_out.yaml"), "--samples", "16",
                           "--aa", "ssaa", "--shade", "flat", "--precision", "float64"],
                          capture_output=True, text=True, cwd=REPO, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "x 16 samples per pixel (ssaa)" in proc.stdout
    assert "no cracks, no double hits" in proc.stdout and " 0/0 " in proc.stdout


def test_check_command_exit_status(tmp_path):
    """`cg4render check` exits 0 on sound scenes and prints both tables."""
    proc = subprocess.run([sys.executable, "-m", "cg4render", "check",
                           os.path.join(STRESS, "one_pixel.yaml"),
                           os.path.join(STRESS, "inside_out.yaml")],
                          capture_output=True, text=True, cwd=REPO, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "crack/double" in proc.stdout and "NaN/Inf" in proc.stdout
    assert "set `flip_winding: true`" in proc.stdout
    assert "no cracks, no double hits" in proc.stdout


def test_hdr_values_kept_in_exr_clamped_in_png(tmp_path):
    """hdr_colors: EXR keeps values far above 1 (ambient alone is ka Ia C = 1 * 1000 *
    50 = 5e4 in red), PNG clamps them to 255; nothing overflows."""
    from cg4render.io.image import read_image

    scene = os.path.join(STRESS, "hdr_colors.yaml")
    for ext in ("exr", "png"):
        subprocess.run([sys.executable, "-m", "cg4render", scene, "-o",
                        str(tmp_path / f"hdr.{ext}"), "-q", "--shade", "flat"],
                       check=True, cwd=REPO, timeout=120)
    exr = read_image(str(tmp_path / "hdr.exr"))
    png = read_image(str(tmp_path / "hdr.png"))
    covered = exr[..., 3] > 0
    assert np.all(np.isfinite(exr[..., :4]))    # Z is +inf where empty, by design
    assert exr[..., 0][covered].min() >= 5e4 * (1 - 1e-6)
    assert np.all(png[..., :3][covered] == 1.0)


@pytest.mark.slow
def test_16384_square_image(tmp_path):
    """The 16384 x 16384 image renders through the command line to PNG, with no NaN
    (the pixels read back are finite and the torus is there), in bounded memory: peak
    RSS under 8 GiB (the float RGB image alone is 3 GiB)."""
    out = tmp_path / "huge.png"
    # the child reports its own peak, VmHWM (ru_maxrss would carry this test process's
    # peak across fork and exec, and RUSAGE_CHILDREN earlier children's)
    wrapper = ("import sys\nfrom cg4render.cli import main\n"
               "from cg4render.tools.stress import peak_rss_mb\n"
               "try:\n    main(sys.argv[1:])\nexcept SystemExit as exc:\n    status = exc.code\n"
               "print('peak-mib', peak_rss_mb(), file=sys.stderr)\nsys.exit(status)\n")
    proc = subprocess.run([sys.executable, "-c", wrapper,
                           os.path.join(STRESS, "huge_image.yaml"), "-o", str(out),
                           "--shade", "flat", "--precision", "float32", "-q"],
                          capture_output=True, text=True, cwd=REPO, timeout=1800)
    assert proc.returncode == 0, proc.stderr
    peak_mib = float(proc.stderr.split("peak-mib")[1].split()[0])
    print(f"16384^2 render: peak RSS {peak_mib:.0f} MiB")
    assert peak_mib < 8 * 1024
    import OpenImageIO as oiio

    from cg4render.io.image import quantize, srgb_encode

    inp = oiio.ImageInput.open(str(out))
    spec = inp.spec()
    assert (spec.width, spec.height, spec.nchannels) == (16384, 16384, 3)
    row = inp.read_scanlines(8192, 8193, 0, 0, 3, oiio.UINT8).reshape(16384, 3)
    inp.close()
    background = quantize(srgb_encode(np.array([0.05, 0.05, 0.1])), 8)
    # the centre pixel looks through the torus' hole; the ring crosses the centre row
    assert np.array_equal(row[8192], background)
    assert np.count_nonzero(np.any(row != background, axis=1)) > 1000


@pytest.mark.parametrize("fault", ["drop", "duplicate"])
def test_watertight_check_sees_missing_and_extra_fragments(monkeypatch, fault):
    """The crack detector itself: with the fragments of every 7th triangle dropped (holes)
    or duplicated (double coverage), the check must count over 50 bad pixels; with the
    raster as it is, none."""
    import cg4render.pipeline.raster as raster
    from cg4render.pipeline.raster import Fragments

    original = raster.rasterize_band

    def faulty(*args, **kwargs):
        f = original(*args, **kwargs)
        hit = f.tri % 7 == 0
        if fault == "drop":
            return Fragments(f.pixel[~hit], f.tri[~hit], f.q[~hit])
        return Fragments(np.concatenate([f.pixel, f.pixel[hit]]),
                         np.concatenate([f.tri, f.tri[hit]]), np.concatenate([f.q, f.q[hit]]))

    text = b"image: {width: 96, height: 72}\nobjects:\n  - {primitive: icosphere, subdivisions: 3}\n"
    scene = scene_from_bytes(text, os.path.join(STRESS, "x.yaml"))
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    sound = watertight_check(scene, meshes, "float64", MAX_PIXELS, [True])
    assert (sound.cracks, sound.double) == (0, 0) and sound.pixels > 1000
    monkeypatch.setattr(raster, "rasterize_band", faulty)
    w = watertight_check(scene, meshes, "float64", MAX_PIXELS, [True])
    assert w.cracks + w.double > 50, w
    w = watertight_check(scene, meshes, "float64", MAX_PIXELS, [True], k=2)   # per sample
    assert w.cracks + w.double > 4 * 50, w


def test_check_reports_a_crashing_render_and_goes_on(monkeypatch):
    """A render that crashes (a bug, not a UserError) is an ERROR row and fails the
    scene; the other renders of the scene still run."""
    import cg4render.tools.stress as stress

    original = stress.render_run

    def crash_in_float32(scene, meshes, hsr_name, shade, precision, *args):
        if precision == "float32" and shade == "phong":
            raise MemoryError("Unable to allocate 49.7 GiB")
        return original(scene, meshes, hsr_name, shade, precision, *args)

    monkeypatch.setattr(stress, "render_run", crash_in_float32)
    rep = check_scene(os.path.join(STRESS, "one_pixel.yaml"), ["zbuffer"], SHADINGS,
                      PRECISIONS, MAX_PIXELS)
    assert rep.failed
    assert len(rep.runs) == 6 and sum(bool(r.error) for r in rep.runs) == 1
    phong = next(r for r in rep.rows if r["shade"] == "phong")
    assert phong["nan float32"] == "ERROR" and "MemoryError" in phong["errors"][0]
    assert all(r["nan float64"] == 0 for r in rep.rows)


def test_generated_meshes_made_on_demand(tmp_path):
    """A scene listing generated/sliver_strips.ply gets it written when missing (closed,
    8004 faces: 1000 strips x 2 x 4 sides + 4), the same bytes as the suite's copy;
    unknown names are left alone (no script from the scene folder ever runs)."""
    from cg4render.tools.stress import ensure_generated, generate_meshes

    text = (b"objects:\n  - mesh: generated/sliver_strips.ply\n"
            b"  - mesh: generated/unknown.ply\n")
    scene = scene_from_bytes(text, str(tmp_path / "s.yaml"))
    written = ensure_generated(scene)
    assert written == [str(tmp_path / "generated" / "sliver_strips.ply")]
    assert not (tmp_path / "generated" / "unknown.ply").exists()
    mesh = load_object_mesh(scene.objects[0], scene.path)
    assert len(mesh.faces) == 8004 and mesh_topology(mesh.vertices, mesh.faces)[0]
    again = generate_meshes(str(tmp_path / "again"), names={"sliver_strips.ply"})
    assert open(again[0], "rb").read() == open(written[0], "rb").read()
