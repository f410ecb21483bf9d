"""Transmitting surfaces with k x k samples per pixel: every HSR against the brute-force
oracle run on the samples, known answers at edge pixels, the EXR's convention.

The oracle (tests/transparency_oracle.py) collects every fragment of every sample (the
scanline core on the k-times finer grid) and sorts each sample's list in Python; its
samples are shaded and box-resolved as the z-buffer's, painter's and Warnock's are. The
A-buffer resolves per-pixel lists with coverage masks instead, by its own code
(`hsr.abuffer.resolve_coverage`, `shading.composite.composite_coverage`).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import render_text, write_scene
from test_transparency import (
    ALGORITHMS,
    BG,
    GREEN,
    RED,
    TWO,
    cli_peak_mib,
    quads_scene,
    spheres_scene,
    stack_scene,
    translucent_copy,
)

from cg4render import hsr as hsr_registry
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene


@pytest.fixture
def with_oracle(monkeypatch):
    monkeypatch.setitem(hsr_registry.REGISTRY, "oracle", "transparency_oracle")


def exr_planes(path) -> dict:
    """{channel name: (h, w) float32} of an EXR file."""
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    pixels = buf.get_pixels(oiio.FLOAT)
    return {name: pixels[..., c] for c, name in enumerate(buf.spec().channelnames)}


def assert_agrees_with_oracle(path, hsr, shade, samples, aa, width=None, height=None):
    """RGB (over the background) and A to 1e-6 at every pixel, the same nearest face and
    depth at the central sample, and the same edge pixels."""
    scene = load_scene(path)
    options = dict(shade=shade, width=width, height=height, samples=samples, aa=aa)
    expected = render_scene(scene, RenderOptions(hsr="oracle", **options))
    actual = render_scene(scene, RenderOptions(hsr=hsr, **options))
    partial = (expected.alpha > 0) & (expected.alpha < 1)
    assert partial.sum() > 20                          # translucent and edge pixels are seen
    np.testing.assert_allclose(actual.rgb, expected.rgb, atol=1e-6, rtol=0)
    np.testing.assert_allclose(actual.alpha, expected.alpha, atol=1e-6, rtol=0)
    assert np.array_equal(actual.face, expected.face)
    assert np.array_equal(actual.depth, expected.depth)
    assert np.array_equal(actual.mixed, expected.mixed)
    return actual


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("name", ["pierce", "cyclic"])
@pytest.mark.parametrize("samples, aa", [(4, "msaa"), (16, "ssaa")])
def test_piercing_and_cyclic_translucent_triangles(tmp_path, with_oracle, hsr, name,
                                                   samples, aa):
    path = translucent_copy(tmp_path, name, 0.5)
    for shade in ("flat", "phong"):
        assert_agrees_with_oracle(path, hsr, shade, samples, aa, 48, 48)


@pytest.mark.parametrize("hsr", ["abuffer", "zbuffer"])
def test_sixty_four_samples(tmp_path, with_oracle, hsr):
    """N = 64: the A-buffer's masks use every bit of their uint64."""
    path = translucent_copy(tmp_path, "pierce", 0.5)
    assert_agrees_with_oracle(path, hsr, "phong", 64, "msaa", 24, 24)


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("samples, aa", [(4, "ssaa"), (16, "msaa")])
def test_translucent_bunny(tmp_path, with_oracle, hsr, samples, aa):
    assert_agrees_with_oracle(translucent_copy(tmp_path, "bunny", 0.3), hsr, "phong",
                              samples, aa, 60, 45)


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("samples, aa", [(4, "msaa"), (16, "ssaa")])
def test_overlapping_translucent_spheres(tmp_path, with_oracle, hsr, samples, aa):
    assert_agrees_with_oracle(spheres_scene(tmp_path, n=20), hsr, "gouraud", samples, aa,
                              48, 36)


CROSSING = """
    image: {width: 41, height: 30, background: [0.1, 0.2, 0.3]}
    camera: {eye: [0, 0, 4], look_at: [0, 0, 0], fov: 50}
    objects:
      - primitive: plane
        size: 3
        material: {color: [0.9, 0.3, 0.1], opacity: 0.6}
        transform: {rotate: [90, 30, 0]}
      - primitive: plane
        size: 3
        material: {color: [0.1, 0.5, 0.9], opacity: 0.5}
        transform: {rotate: [90, -30, 0]}
    """


def test_abuffer_cuts_interpenetrating_pixels_to_samples(tmp_path, with_oracle,
                                                         monkeypatch):
    """Two translucent planes piercing each other along a line: the A-buffer finds the
    pixels where the merged order is not exact at every sample (the line's), and only
    there cuts fragments to one sample each. Cutting every pixel gives the same image;
    cutting none gives a wrong one along the line."""
    import cg4render.hsr.abuffer as abuffer

    path = write_scene(tmp_path, CROSSING)
    found = assert_agrees_with_oracle(path, "abuffer", "phong", 16, "msaa")
    tangled = found.stats.counts["abuffer tangled pixels"]
    rows = np.count_nonzero((found.alpha > 0.7).any(axis=1))   # rows where both are seen
    assert rows >= 20 and rows <= tangled <= 2 * rows            # the line's pixels
    out_of_order = abuffer.out_of_order
    monkeypatch.setattr(abuffer, "out_of_order",
                        lambda start, *args: np.arange(len(start) - 1))
    assert_agrees_with_oracle(path, "abuffer", "phong", 16, "msaa")
    monkeypatch.setattr(abuffer, "out_of_order",
                        lambda *args: out_of_order(*args)[:0])
    wrong = render_scene(load_scene(path), RenderOptions(hsr="abuffer", samples=16))
    assert np.abs(wrong.rgb - found.rgb).max() > 1e-3


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("aa", ["msaa", "ssaa"])
def test_edge_pixels_mix_the_two_answers_by_coverage(tmp_path, hsr, aa):
    """Red (kt 0.5) over green (kt 0.75), flat ambient colours: inside the red quad
    C = (0.575, 0.275, 0.225), A = 0.625, beside it over green alone (0.15, 0.55, 0.45),
    A = 0.25; at a pixel on the red quad's edge with a share c of its samples covered
    (the opaque red quad's coverage there), C and A are c times the first plus (1 - c)
    times the second."""
    inside, beside = np.array([0.575, 0.275, 0.225]), np.array([0.15, 0.55, 0.45])
    glass = render_text(tmp_path, quads_scene(TWO), hsr=hsr, shade="flat", samples=16,
                        aa=aa)
    red_alone = render_text(tmp_path, quads_scene([(0.5, 1, RED, 1)]), hsr="zbuffer",
                            shade="flat", samples=16)
    green_alone = render_text(tmp_path, quads_scene([(0.0, 2, GREEN, 1)]), hsr="zbuffer",
                              shade="flat", samples=16)
    c = red_alone.alpha[..., None]
    on_green = green_alone.alpha == 1                  # the green quad covers these
    edge = (c[..., 0] > 0) & (c[..., 0] < 1)
    assert edge.sum() > 20
    expected = c * inside + (1 - c) * beside
    np.testing.assert_allclose(glass.rgb[on_green], expected[on_green], atol=1e-6)
    np.testing.assert_allclose(glass.alpha[on_green], (c[..., 0] * 0.625 + (1 - c[..., 0])
                                                       * 0.25)[on_green], atol=1e-6)
    banded = render_text(tmp_path, quads_scene(TWO), hsr=hsr, shade="flat", samples=16,
                         aa=aa, band_pixels=64 * 16 * 2)      # 2 rows a band, some empty
    assert banded.rgb.tobytes() == glass.rgb.tobytes()
    assert banded.alpha.tobytes() == glass.alpha.tobytes()


def test_exr_is_premultiplied_with_the_most_layers(tmp_path):
    """With samples the EXR holds A = the mean over samples of 1 - prod kt, RGB
    premultiplied (the mean of each sample's sum_i (prod_{j<i} kt_j) (1 - kt_i) I_i, no
    background), so RGB + (1 - A) background is the PNG's composite; `layers` is the
    most surfaces composited at one of the pixel's samples (2 all over the red quad's
    edge pixels on green)."""
    from cg4render.render import render_to_file

    path = write_scene(tmp_path, quads_scene(TWO), "glass.yaml")
    options = dict(hsr="abuffer", shade="flat", samples=16)
    render_to_file(path, str(tmp_path / "glass.exr"), RenderOptions(**options))
    planes = exr_planes(tmp_path / "glass.exr")
    rgb = np.stack([planes[n] for n in "RGB"], axis=-1)
    alpha, layers = planes["A"], planes["layers"]
    composite = render_scene(load_scene(path), RenderOptions(**options))
    np.testing.assert_allclose(alpha, composite.alpha, atol=1e-7)
    np.testing.assert_allclose(rgb + (1 - alpha[..., None]) * BG, composite.rgb, atol=1e-6)
    np.testing.assert_allclose(rgb[24, 32], [0.575, 0.275, 0.225] - 0.375 * BG, atol=1e-6)
    assert rgb[0, 0].tolist() == [0, 0, 0] and alpha[0, 0] == 0
    red_alone = render_text(tmp_path, quads_scene([(0.5, 1, RED, 1)]), shade="flat",
                            samples=16)
    edge = (red_alone.alpha > 0) & (red_alone.alpha < 1)
    assert edge.sum() > 20 and (layers[edge] == 2).all()
    assert set(np.unique(layers).tolist()) == {0, 1, 2}


@pytest.mark.parametrize("aa", ["msaa", "ssaa"])
def test_opaque_surfaces_through_the_glass_path_are_the_opaque_path(tmp_path, aa):
    """An opaque quad beside a translucent one: the opaque quad's pixels (those the
    translucent quad does not reach) are those of the opaque scene alone, in colour,
    coverage, id and depth, for every algorithm (the glass path shades a face once per
    pixel at the centroid of its samples seen, as the opaque path does)."""
    opaque = [(0.0, 1.5, GREEN, 1)]
    alone = render_text(tmp_path, quads_scene(opaque), shade="phong", samples=16, aa=aa)
    away = alone.alpha > 0
    for hsr in ALGORITHMS:
        both = render_text(tmp_path, quads_scene(opaque + [(0.5, 0.3, RED, 0.5)]),
                           hsr=hsr, shade="phong", samples=16, aa=aa)
        away_from_glass = away & ~(render_text(
            tmp_path, quads_scene([(0.5, 0.4, RED, 1)]), samples=16).alpha > 0)
        assert away_from_glass.sum() > 100
        for name in ("rgb", "alpha", "face", "depth", "mixed"):
            np.testing.assert_allclose(getattr(both, name)[away_from_glass],
                                       getattr(alone, name)[away_from_glass], atol=1e-6,
                                       rtol=0, err_msg=f"{hsr} {name}")


@pytest.mark.slow
def test_two_hundred_layers_with_samples_in_bounded_memory(tmp_path):
    """200 translucent full-width strips (kt 0.99) at 480x270 with 16 samples per pixel
    (1920x1080 samples), through the command line to EXR: peak RSS under 2 GiB, and the
    strip's centre is the 200-fold composite, A = 1 - 0.99^200, premultiplied RGB 0.5 A."""
    from cg4render.io.image import read_image

    out = tmp_path / "stack.exr"
    scene = stack_scene(tmp_path, 480, 270, samples=16)
    for hsr in ("abuffer", "zbuffer"):
        peak_mib = cli_peak_mib(scene, "-o", str(out), "--shade", "flat", "--hsr", hsr, "-q")
        print(f"200 layers at 480x270 x 16 samples, {hsr}: peak RSS {peak_mib:.0f} MiB")
        assert peak_mib < 2048
        image = read_image(str(out))
        a = 1 - 0.99 ** 200
        np.testing.assert_allclose(image[135, 240, :4], [0.5 * a] * 3 + [a], atol=1e-5)
        assert image[0, 240, 3] == 0


@pytest.mark.parametrize("samples", [1, 4])
def test_streamed_halftone_of_glass_is_the_whole_image_halftone(tmp_path, samples):
    """The command line's halftone (bands halftoned as they stream into the file) of a
    glass scene (and of the opaque one) with samples has the bytes of the whole-image
    halftone: the bands are halftoned as composited over the background (not as the
    EXR's premultiplied colour); an EXR of the render's size keeps the `layers` channel,
    a grown halftone's drops it."""
    import OpenImageIO as oiio

    from cg4render.render import post_process, render_to_file, write_result

    path = write_scene(tmp_path, quads_scene(TWO), "glass.yaml")
    opaque = write_scene(tmp_path, quads_scene([(z, s, c, 1) for z, s, c, _ in TWO]),
                         "opaque.yaml")
    for method, scene in (("bayer4", path), ("floyd-steinberg", path), ("bayer4", opaque)):
        kw = dict(halftone=method, samples=samples, shade="flat")
        streamed, whole = tmp_path / "streamed.png", tmp_path / "whole.png"
        render_to_file(scene, str(streamed), RenderOptions(band_pixels=64 * 8, **kw))
        options = RenderOptions(keep_buffers=False, **kw)
        result = render_scene(load_scene(scene), options)
        post_process(result, options)
        write_result(str(whole), result, options)
        assert streamed.read_bytes() == whole.read_bytes()
    for method, kept in (("bayer4", True), ("3x3", False)):
        out = tmp_path / f"{method}.exr"
        render_to_file(path, str(out), RenderOptions(halftone=method, samples=samples))
        names = oiio.ImageBuf(str(out)).spec().channelnames
        assert ("layers" in names) == kept
        if kept:
            pixels = oiio.ImageBuf(str(out)).get_pixels(oiio.FLOAT)
            layers = pixels[..., list(names).index("layers")]
            assert (layers[24, 32], layers[24, 21], layers[0, 0]) == (2, 1, 0)


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_same_bytes_whatever_the_threads_and_bands(tmp_path, hsr):
    """Glass with 4 samples: one thread or two, whole bands or bands of 3 rows (many row
    slices), run after run: the same bytes."""
    scene = load_scene(spheres_scene(tmp_path, n=8))
    images = [render_scene(scene, RenderOptions(hsr=hsr, samples=4, width=40, height=30,
                                                threads=threads, band_pixels=band))
              for threads, band in ((1, 40 * 30 * 4), (2, 40 * 3 * 4), (2, 40 * 3 * 4))]
    for other in images[1:]:
        for name in ("rgb", "alpha", "face", "depth"):
            assert getattr(other, name).tobytes() == getattr(images[0], name).tobytes()


@pytest.mark.parametrize("shade, aa", [("flat", "msaa"), ("phong", "ssaa")])
def test_glass_with_samples_composites_as_the_ray_caster_does(tmp_path, shade, aa):
    """The held-out glass scene of tests/test_raycast_oracle.py (Suzanne and a torus,
    opacity 0.5 and 0.3) at 16 samples: every algorithm's RGB and A equal the
    independent multi-hit ray caster's box-filtered over operator at every pixel, to
    float32 rounding."""
    from oracles.raycast import raycast
    from test_raycast_oracle import FLOAT32, GLASS, H, W

    import cg4render.render

    scene = write_scene(tmp_path, GLASS)
    ray = raycast(scene, W, H, 16, shade)
    assert ((ray.alpha > 0) & (ray.alpha < 1)).sum() > 100
    for name in ALGORITHMS:
        image = cg4render.render(scene, hsr=name, shade=shade, samples=16, aa=aa, threads=1)
        assert np.abs(image.alpha - ray.alpha).max() <= FLOAT32, name
        assert np.abs(image.rgb - ray.rgb).max() <= FLOAT32, name


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("samples", [1, 4])
def test_tiny_windows_give_the_same_bytes(tmp_path, monkeypatch, hsr, samples):
    """Glass with LAYER_FRAGMENTS cut to 40 (row slices cut by columns, down to single
    pixels): the same bytes as with the default windows; the windows of a band tile it
    exactly, each of whole pixels."""
    from cg4render.hsr import layers

    scene = load_scene(spheres_scene(tmp_path, n=8))
    options = RenderOptions(hsr=hsr, samples=samples, width=40, height=30, threads=1)
    whole = render_scene(scene, options)
    tilings = []

    def recorded(state, band, k=1):
        windows = layer_rows(state, band, k)
        tilings.append((band, k, windows))
        return windows

    layer_rows = layers.layer_rows
    monkeypatch.setattr(layers, "LAYER_FRAGMENTS", 40)
    for module in ("zbuffer", "painter", "warnock", "abuffer"):
        monkeypatch.setattr(f"cg4render.hsr.{module}.layer_rows", recorded)
    tiny = render_scene(scene, options)
    assert sum(w.x1 is not None for _, _, windows in tilings for w in windows) > 20
    assert any(w.columns[1] - w.x0 == w.y1 - w.y0 == k            # single pixels
               for _, k, windows in tilings for w in windows)
    for band, k, windows in tilings:
        covered = np.zeros(band.shape, np.int64)
        for w in windows:
            x0, x1 = w.columns
            assert x0 % k == x1 % k == (w.y0 - band.y0) % k == (w.y1 - band.y0) % k == 0
            covered[w.y0 - band.y0:w.y1 - band.y0, x0:x1] += 1
        assert (covered == 1).all()
    for name in ("rgb", "alpha", "face", "depth"):
        assert getattr(tiny, name).tobytes() == getattr(whole, name).tobytes(), name
