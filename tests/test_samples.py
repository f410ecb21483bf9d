"""Anti-aliasing: the k x k sample grid, coverage, the box resolve, SSAA against MSAA.

Known answers: the covered fraction of a pixel is the count of grid points inside the
triangle (worked out here from the grid offsets and the edge equations, independently of
the scanline core); a constant colour resolves to itself bit for bit; flat shading makes
SSAA and MSAA the same computation. Then agreement: the three HSR algorithms per sample,
and the same bytes whatever the thread count and band size.
"""

import os

import numpy as np
import pytest
from conftest import write_scene
from hsr_scenes import ALGORITHMS, lift, render_soup

from cg4render import render as render_module
from cg4render.pipeline.samples import (
    box_resolve,
    central_sample,
    face_groups,
    grid_side,
    pixel_of_sample,
    pixel_samples,
    resolve_samples,
    sample_offsets,
)
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

SCENES = os.path.join(os.path.dirname(__file__), os.pardir, "scenes")
SIZE = 16       # the hand-made scenes' square image; pixel x = (ndc_x + 1) * SIZE / 2


def to_world(pixel_xy, depth=4.0):
    """Eye-space corner seen at pixel coordinates (x, y) of the SIZE x SIZE image."""
    x, y = pixel_xy
    return lift((2.0 * x / SIZE - 1.0, 1.0 - 2.0 * y / SIZE), depth)


def grid_coverage(corners_xy, samples):
    """(SIZE, SIZE) fraction of each pixel's grid points strictly inside the triangle.

    The oracle: every grid point (x + dx, y + dy) tested against the three edge
    functions E_i(p) = (b - a) x (p - a), none of them within 1e-9 of zero.
    """
    offsets = sample_offsets(samples)
    y, x = np.mgrid[0:SIZE, 0:SIZE]
    px = x[..., None] + offsets[:, 0]                    # (SIZE, SIZE, N)
    py = y[..., None] + offsets[:, 1]
    c = np.asarray(corners_xy, np.float64)
    edge = []
    for i in range(3):
        a, b = c[i], c[(i + 1) % 3]
        edge.append((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]))
    edge = np.stack(edge)
    assert np.abs(edge).min() > 1e-9, "a grid point on an edge: not a known answer"
    inside = (edge > 0).all(axis=0) | (edge < 0).all(axis=0)
    return inside.mean(axis=2)


def render_pixels(corners_xy, samples, **options):
    corners = np.array([[to_world(p) for p in corners_xy]])
    result, _ = render_soup(corners, options.pop("hsr", "zbuffer"), SIZE, SIZE,
                            samples=samples, shade="flat", **options)
    return result


# ---------------------------------------------------------------------------------------
# The grid itself

def test_offsets_are_the_strata_centres():
    assert sample_offsets(1).tolist() == [[0.5, 0.5]]
    assert sample_offsets(4).tolist() == [[0.25, 0.25], [0.75, 0.25],
                                          [0.25, 0.75], [0.75, 0.75]]
    assert central_sample(16) == 10 and sample_offsets(16)[10].tolist() == [0.625, 0.625]
    with pytest.raises(ValueError):
        grid_side(9)


def test_pixel_of_sample_inverts_the_block_layout():
    k, width = 4, 3
    index = np.arange(k * 2 * k * width)            # a 2-row band's whole sample image
    pixel, slot = pixel_of_sample(index, width, k)
    row, col = np.divmod(index, k * width)
    assert np.array_equal(pixel, (row // k) * width + col // k)
    assert np.array_equal(np.bincount(pixel), np.full(2 * width, k * k))
    assert np.array_equal(slot[:k], np.arange(k))   # the top row of pixel 0


def test_box_resolve_is_the_block_mean_and_exact_on_constants():
    rng = np.random.default_rng(1)
    values = rng.random((8, 12, 3))
    assert np.allclose(box_resolve(values, 4), values.reshape(2, 4, 3, 4, 3).mean(axis=(1, 3)))
    constant = np.full((16, 16, 3), 0.1)             # 0.1 + 0.1 + 0.1 is not 0.3 in binary
    assert np.array_equal(box_resolve(constant, 8), np.full((2, 2, 3), 0.1))


@pytest.mark.parametrize("k", [2, 4, 8])
def test_block_layout_resolve_is_the_sample_image_resolve_bit_for_bit(k):
    """The resolve over each covered pixel's k x k block (samples gathered by pixel)
    gives the bits of box_resolve over the whole (k h, k w) sample image: random
    coverage and colours, some pixels whole (one colour at every sample), some empty."""
    rng = np.random.default_rng(k)
    rows, width, n = 5, 7, k * k
    shade = rng.random((rows * k, width * k, 3)).astype(np.float32)
    covered = rng.random((rows * k, width * k)) < 0.6
    blocks = shade.reshape(rows, k, width, k, 3)
    blocks[1] = blocks[1, :1, :, :1]                 # row 1: one colour per pixel
    cover = covered.reshape(rows, k, width, k)
    cover[1], cover[2, :, 3] = True, False           # row 1 whole; pixel (2, 3) empty
    index = np.flatnonzero(covered)                  # ascending, row-major
    layout = pixel_samples(index, width, rows, k)
    dense = np.where(covered[..., None], shade, 0.0).astype(np.float64)
    expected = box_resolve(dense, k).reshape(-1, 3).astype(np.float32)
    count = cover.sum(axis=(1, 3)).reshape(-1)
    assert np.array_equal(layout.pixels, np.flatnonzero(count))
    rgb = shade.reshape(-1, 3)[index]                # one colour per covered sample
    which = layout.sample.astype(np.int64)
    face = np.arange(len(index))
    r = resolve_samples(layout, k, rgb, which, face, lambda rows: np.ones(len(rows)))
    assert np.array_equal(r.rgb, expected[layout.pixels])
    assert np.array_equal(r.coverage, (count[layout.pixels] / n).astype(np.float32))
    whole = np.searchsorted(layout.pixels, np.arange(width, 2 * width))   # row 1
    assert np.array_equal(r.rgb[whole], blocks[1, 0, :, 0])


@pytest.mark.parametrize("n", [4, 16, 64])
def test_face_groups_are_the_distinct_pixel_face_pairs(n):
    """MSAA's groups against np.unique of (pixel, face) keys: the same groups, in the
    same order, each with its first slot and its sample count."""
    rng = np.random.default_rng(n)
    p = 300
    face = rng.integers(-1, 5, (p, n))
    face[:100] = rng.integers(0, 5, (100, 1))        # pixels that see one face
    face[(face < 0).all(axis=1)] = 9                 # every pixel has a covered sample
    group, first, count = face_groups(face)
    pixel, flat = np.repeat(np.arange(p), n), face.reshape(-1)
    seen = flat >= 0
    _, at, inverse, counts = np.unique(pixel[seen] * 10 + flat[seen], return_index=True,
                                       return_inverse=True, return_counts=True)
    expected = np.full(p * n, -1)
    expected[seen] = inverse
    assert np.array_equal(group.reshape(-1), expected)
    assert np.array_equal(first, np.flatnonzero(seen)[at])
    assert np.array_equal(count, counts)


# ---------------------------------------------------------------------------------------
# Coverage: known answers

@pytest.mark.parametrize("samples", [4, 16, 64])
def test_straight_edge_covers_the_grid_fraction(samples):
    """A triangle whose sloped edges cross many pixels: every pixel's alpha is the count
    of grid points inside over N, exactly."""
    corners = [(1.3, 2.1), (14.7, 5.35), (4.1, 14.6)]
    result = render_pixels(corners, samples)
    assert np.array_equal(result.alpha, grid_coverage(corners, samples).astype(np.float32))


@pytest.mark.parametrize("k_inside", [1, 3, 6])
def test_vertical_edge_at_a_known_position(k_inside):
    """An edge at x = 5 + t with (k_inside - 0.5) / k < t < (k_inside + 0.5) / k covers
    k_inside of the k columns of grid points of pixel column 5: alpha = k_inside / k."""
    k = 8
    t = (k_inside + 0.1) / k
    corners = [(5 + t, -20.0), (5 + t, 40.0), (-20.0, 10.0)]   # inside: x < 5 + t
    result = render_pixels(corners, k * k)
    assert np.all(result.alpha[:, 5] == np.float32(k_inside / k))
    assert np.all(result.alpha[:, :5] == 1.0) and np.all(result.alpha[:, 6:] == 0.0)


def test_sub_pixel_triangle_covers_m_of_n():
    """Right triangle with legs 0.05..0.6 inside pixel (5, 7): of the 16 grid points
    (0.125 + i / 4, 0.125 + j / 4) those with dx + dy < 0.65 and dx, dy > 0.05 are
    (0.125, 0.125), (0.375, 0.125), (0.125, 0.375): 3 of 16."""
    corners = [(5.05, 7.05), (5.6, 7.05), (5.05, 7.6)]
    result = render_pixels(corners, 16)
    expected = np.zeros((SIZE, SIZE), np.float32)
    expected[7, 5] = 3 / 16
    assert np.array_equal(result.alpha, expected)
    # premultiplied over a black background: the colour is the face's times 3/16
    full = render_pixels([(0.0, 0.0), (40.0, 0.0), (0.0, 40.0)], 16).rgb[7, 5]
    assert np.allclose(result.rgb[7, 5], full * 3 / 16, rtol=1e-6)


# ---------------------------------------------------------------------------------------
# Shading and resolve

@pytest.mark.parametrize("aa", ["msaa", "ssaa"])
def test_constant_colour_region_resolves_exactly(aa):
    """Flat shading of one big triangle: every fully covered pixel has the colour of the
    one-sample render, bit for bit."""
    corners = [(1.3, 2.1), (14.7, 5.35), (4.1, 14.6)]
    one = render_pixels(corners, 1)
    many = render_pixels(corners, 16, aa=aa)
    full = many.alpha == 1.0
    assert full.sum() > 40
    assert np.array_equal(many.rgb[full], one.rgb[full])


@pytest.mark.parametrize("samples", [4, 16])
def test_ssaa_equals_msaa_with_flat_shading(scene_dir, samples):
    path = write_scene(scene_dir, """
        image: {width: 64, height: 48}
        objects:
          - {primitive: icosphere, subdivisions: 2}
          - {primitive: cube, transform: {translate: [0.8, 0.3, -1], rotate: [20, 30, 0]}}
        """)
    scene = load_scene(path)
    ssaa, msaa = (render_scene(scene, RenderOptions(shade="flat", samples=samples, aa=aa))
                  for aa in ("ssaa", "msaa"))
    assert 0 < (ssaa.alpha % 1).astype(bool).sum()          # some edge pixels
    assert np.array_equal(ssaa.rgb, msaa.rgb) and np.array_equal(ssaa.alpha, msaa.alpha)


def test_msaa_phong_differs_from_ssaa_only_by_shading(scene_dir):
    """Same coverage; Phong's colours differ where the normal varies, but little."""
    path = write_scene(scene_dir, """
        image: {width: 64, height: 48}
        objects: [{primitive: icosphere, subdivisions: 3}]
        """)
    scene = load_scene(path)
    ssaa, msaa = (render_scene(scene, RenderOptions(shade="phong", samples=16, aa=aa))
                  for aa in ("ssaa", "msaa"))
    assert np.array_equal(ssaa.alpha, msaa.alpha)
    assert not np.array_equal(ssaa.rgb, msaa.rgb)
    assert np.abs(ssaa.rgb - msaa.rgb).max() < 0.05


def test_one_sample_is_the_unsampled_render(scene_dir):
    """samples: 1 in the scene is the default: the same bytes."""
    text = """
        image: {width: 64, height: 48%s}
        objects: [{primitive: torus}]
        """
    plain = render_scene(load_scene(write_scene(scene_dir, text % "", "a.yaml")),
                         RenderOptions())
    one = render_scene(load_scene(write_scene(scene_dir, text % ", samples: 1", "b.yaml")),
                       RenderOptions())
    assert np.array_equal(plain.rgb, one.rgb) and np.array_equal(plain.face, one.face)


def test_scene_samples_key_is_used_and_the_option_overrides_it(scene_dir):
    text = """
        image: {width: 32, height: 24, samples: 16}
        objects: [{primitive: icosphere}]
        """
    scene = load_scene(write_scene(scene_dir, text))
    assert scene.image.samples == 16
    from_scene = render_scene(scene, RenderOptions())
    assert set(np.unique(from_scene.alpha) * 16) > {0.0, 16.0}  # sixteenths at the edge
    overridden = render_scene(scene, RenderOptions(samples=1))
    assert set(np.unique(overridden.alpha)) == {0.0, 1.0}


# ---------------------------------------------------------------------------------------
# Per sample: the three HSR algorithms, determinism

def per_sample_visibility(monkeypatch, scene, **options):
    """(samples, face, depth) of every covered sample, by band, as the resolve sees them."""
    seen = {}
    resolved_band = render_module.resolved_band

    def spy(vb, band, *args):
        seen[band.y0] = (vb.pixels.copy(), vb.pixel_face.copy(), vb.pixel_depth.copy())
        return resolved_band(vb, band, *args)

    monkeypatch.setattr(render_module, "resolved_band", spy)
    render_scene(scene, RenderOptions(threads=1, **options))
    monkeypatch.undo()
    return [seen[b] for b in sorted(seen)]


@pytest.mark.parametrize("name", ["teapot", "cyclic", "pierce"])
def test_three_hsr_agree_at_every_sample(monkeypatch, name):
    """As tests/test_hsr_agreement.py per pixel: the same coverage at every sample, the
    same face at >= 99.9% of samples, and within 1e-6 in depth where faces differ."""
    scene = load_scene(os.path.join(SCENES, f"{name}.yaml"))
    answers = {hsr: per_sample_visibility(monkeypatch, scene, hsr=hsr, samples=4,
                                          width=80, height=60, shade="flat")
               for hsr in ALGORITHMS}
    reference = answers["zbuffer"]
    for hsr in ALGORITHMS[1:]:
        same = total = 0
        for (index, face, depth), (o_index, o_face, o_depth) in zip(reference, answers[hsr]):
            assert np.array_equal(index, o_index), f"{hsr}: coverage"
            differ = face != o_face
            assert (np.abs(depth[differ] - o_depth[differ]) <= 1e-6 * depth[differ]).all()
            same += int((~differ).sum())
            total += len(face)
        assert total > 0 and same >= 0.999 * total, f"{hsr}: {same} of {total}"


@pytest.mark.parametrize("samples", [4, 16])
def test_same_bytes_at_any_thread_count_and_band_size(scene_dir, samples):
    path = write_scene(scene_dir, """
        image: {width: 96, height: 72}
        objects:
          - {mesh: "{meshes}/teapot.obj"}
        """)
    scene = load_scene(path)
    runs = [render_scene(scene, RenderOptions(samples=samples, threads=t, band_pixels=b))
            for t, b in ((1, 1 << 17), (2, 1 << 17), (2, 2048), (1, 2048))]
    for other in runs[1:]:
        assert np.array_equal(runs[0].rgb, other.rgb)
        assert np.array_equal(runs[0].alpha, other.alpha)
        assert np.array_equal(runs[0].face, other.face)


@pytest.mark.parametrize("aa", ["msaa", "ssaa"])
def test_streamed_exr_holds_the_assembled_render(tmp_path, aa):
    """The file path (bands streamed, no edge pixels computed, depth only at the central
    sample) and the in-memory path agree bit for bit: RGB over the background, A, Z and
    the ids, with 16 samples on the teapot."""
    from cg4render.io.image import read_pixels
    from cg4render.render import render_to_file

    path = os.path.join(SCENES, "teapot.yaml")
    options = dict(samples=16, aa=aa, width=96, height=72, precision="float32")
    memory = render_scene(load_scene(path), RenderOptions(**options))
    render_to_file(path, str(tmp_path / "t.exr"), RenderOptions(**options))
    pixels, spec = read_pixels(tmp_path / "t.exr")
    channel = {name: pixels[..., c] for c, name in enumerate(spec.channelnames)}
    rgb = np.stack([channel[c] for c in "RGB"], axis=-1)
    alpha, depth, primid = channel["A"], channel["Z"], channel["primid"]
    background = np.asarray(load_scene(path).image.background, np.float32)
    assert 0 < np.count_nonzero((alpha > 0) & (alpha < 1))
    assert np.array_equal(rgb + (1.0 - alpha)[..., None] * background, memory.rgb)
    assert np.array_equal(alpha, memory.alpha) and np.array_equal(depth, memory.depth)
    assert np.array_equal(primid, memory.primid)


def test_mixed_pixels_are_the_edges_of_surfaces():
    """One triangle: mixed exactly where it covers part of the pixel. A square of two
    triangles (one surface): not along the shared diagonal, where coverage is full; a
    second square far in front: mixed along its outline, inside the first."""
    corners = [(1.3, 2.1), (14.7, 5.35), (4.1, 14.6)]
    one = render_pixels(corners, 16)
    assert np.array_equal(one.mixed, (one.alpha > 0) & (one.alpha < 1))

    def square(lo, hi, depth):
        a, b, c, d = (lo, lo), (hi, lo), (hi, hi), (lo, hi)
        return [[to_world(p, depth) for p in (a, b, c)], [to_world(p, depth) for p in (a, c, d)]]

    back = np.array(square(2.2, 13.8, 8.0))
    result, _ = render_soup(back, "zbuffer", SIZE, SIZE, samples=16, shade="flat")
    inside = result.alpha == 1
    assert inside.sum() == 10 * 10 and not result.mixed[inside].any()
    both = np.array(square(2.2, 13.8, 8.0) + square(5.5, 9.5, 4.0))
    result, _ = render_soup(both, "zbuffer", SIZE, SIZE, samples=16, shade="flat")
    outline = np.zeros((SIZE, SIZE), bool)
    outline[5:10, 5:10] = True
    outline[6:9, 6:9] = False                     # the front square's interior pixels
    assert np.array_equal(result.mixed & (result.alpha == 1), outline)


# ---------------------------------------------------------------------------------------
# The ideal surfaces of smooth primitives (the analytic reference's normals)

def test_ideal_surface_by_hand():
    """Rays from (0, 0, 5) down -z through points of the tessellations meet the ideal
    surfaces where worked out by hand: the unit sphere at (0.6, 0, 0.8), normal the same;
    the torus R = 1, r = 0.3 at (1, 0, 0.3), normal +z; the cylinder r = 1 seen from +x
    at (1, 0.0, 0.2), normal +x; a cap point stays where it is."""
    from cg4render.geometry.mesh import ideal_surface

    down = np.array([[0.0, 0.0, -1.0]])
    up = np.array([[0.0, 0.0, 1.0]])
    p, n = ideal_surface("icosphere", {"radius": 1.0}, np.array([[0.6, 0.0, 0.7]]), down, up)
    assert np.allclose(p, [[0.6, 0, 0.8]]) and np.allclose(n, [[0.6, 0, 0.8]])
    p, n = ideal_surface("torus", {"major_radius": 1.0, "minor_radius": 0.3},
                         np.array([[1.0, 0.0, 0.25]]), down, up)
    assert np.allclose(p, [[1, 0, 0.3]]) and np.allclose(n, [[0, 0, 1]])
    side = np.array([[1.0, 0.0, 0.0]])
    p, n = ideal_surface("cylinder", {"radius": 1.0}, np.array([[0.95, 0.0, 0.2]]),
                         -side, side)
    assert np.allclose(p, [[1, 0, 0.2]]) and np.allclose(n, [[1, 0, 0]])
    cap = np.array([[0.2, 0.1, 1.0]])
    p, n = ideal_surface("cylinder", {"radius": 1.0}, cap, down, up)
    assert np.array_equal(p, cap) and np.allclose(n, up)


def test_ideal_normals_make_the_tessellation_irrelevant_inside(scene_dir):
    """Phong on the ideal sphere: a 20-face and a 5120-face icosphere (rotated, scaled and
    moved) shade their common pixels alike, but for a few at the silhouette; with the
    mesh points and normals they differ wherever the coarse facets do."""
    text = """
        image: {width: 64, height: 48}
        objects:
          - primitive: icosphere
            subdivisions: %d
            transform: {scale: 1.3, rotate: [10, 20, 30], translate: [0.2, 0, 0]}
        """
    coarse, fine = (load_scene(write_scene(scene_dir, text % n, f"s{n}.yaml")) for n in (0, 4))
    inside = None
    diffs = {}
    for normals in ("ideal", "mesh"):
        a, b = (render_scene(s, RenderOptions(normals=normals)) for s in (coarse, fine))
        if inside is None:
            inside = (a.face >= 0) & (b.face >= 0)
        # share of the common pixels whose colours agree within 0.01
        diffs[normals] = (np.abs(a.rgb - b.rgb).max(axis=2)[inside] < 0.01).mean()
    assert inside.sum() > 500
    assert diffs["ideal"] > 0.95 and diffs["mesh"] < 0.6, diffs
