"""The compiled z-buffer resolve (kernels/zbuffer.pyx) against the numpy path it twins.

Every comparison is bitwise (np.array_equal and the dtype): the VisibilityBuffer of a
band (covered pixels, winning triangles, faces, depths, barycentrics) and the fragment
count, on triangle soups built to hit the rules (shared edges and vertices on pixel
centres, coplanar duplicates, slivers, triangles far off screen, NaN and infinite
depth slopes), under every band layout (bands of one row to the whole image, column
windows, fragment chunks); and whole renders of the repo's scenes and the stress
scenes, both precisions, culling on and off, both interpolations, samples, threads.
"""

from __future__ import annotations

import glob
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cg4render.hsr import zbuffer
from cg4render.hsr.contract import HsrContext
from cg4render.kernels import KERNELS_ENV, kernel, kernels_mode
from cg4render.pipeline.raster import Band, ScreenTriangles, image_bands
from cg4render.render import RenderOptions, Stats, render_scene
from cg4render.scene import load_scene
from cg4render.tools.stress import ensure_generated

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_kernel_is_built():
    """CI tests the compiled path, not the numpy one twice."""
    if kernels_mode() == "numpy":
        pytest.skip(f"{KERNELS_ENV}=numpy asks for the numpy path")
    assert kernel("zbuffer") is not None


def soup(xy, q, dtype=np.float64) -> ScreenTriangles:
    """Screen triangles (n, 3, 2) pixel xy, (n, 3) q, rewound to positive area and the
    zero-area ones dropped, as pipeline.raster.to_screen leaves them."""
    xy, q = np.asarray(xy, dtype), np.asarray(q, dtype)
    e1, e2 = xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]
    with np.errstate(over="ignore", invalid="ignore"):
        area = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1]
    keep = np.isfinite(area) & (area != 0)
    xy, q, area = xy[keep], q[keep], area[keep]
    order = np.where((area < 0)[:, None], [0, 2, 1], [0, 1, 2])
    rows = np.arange(len(xy))[:, None]
    xy, q = xy[rows, order], q[rows, order]
    n = len(xy)
    bary = np.broadcast_to(np.eye(3, dtype=dtype), (n, 3, 3))
    return ScreenTriangles(xy, q, np.zeros_like(q), np.arange(n, dtype=np.int64), bary)


def resolved(screen, bands, mode, monkeypatch, perspective=True):
    """Every band's (pixels, tri, face, depth, bary) and the fragment count, in `mode`."""
    monkeypatch.setenv(KERNELS_ENV, mode)
    fresh = ScreenTriangles(screen.xy, screen.q, screen.z, screen.face, screen.bary)
    stats = Stats()
    context = HsrContext(stats=stats, perspective=perspective)
    rows = {b.y0: Band(b.y0, b.y1, b.width) for b in bands}     # windows share rows
    with np.errstate(all="ignore"):
        state = zbuffer.prepare(fresh, list(rows.values()), context)
        out = []
        for band in bands:
            vb = zbuffer.resolve_band(state, band, context)
            out.append((vb.pixels, vb.pixel_tri, vb.pixel_face, vb.pixel_depth,
                        vb.pixel_bary))
    return out, stats.counts.get("fragments", 0)


def assert_same_resolve(screen, bands, monkeypatch, perspective=True):
    """Both paths give the same arrays, band by band, and the same fragment count."""
    numpy_out, numpy_count = resolved(screen, bands, "numpy", monkeypatch, perspective)
    compiled_out, compiled_count = resolved(screen, bands, "compiled", monkeypatch,
                                            perspective)
    assert compiled_count == numpy_count
    for band, expected, actual in zip(bands, numpy_out, compiled_out):
        for name, e, a in zip(("pixels", "tri", "face", "depth", "bary"), expected,
                              actual):
            assert a.dtype == e.dtype, (band, name)
            assert np.array_equal(a, e, equal_nan=True), (band, name)
    return numpy_out, numpy_count


def layouts(width, height):
    """Band layouts of an image: one band, bands of 1, 3 and 17 rows, column windows."""
    yield [Band(0, height, width)]
    for rows in (1, 3, 17):
        yield image_bands(width, height, rows * width)
    third = max(1, width // 3)
    yield [Band(y, min(y + 5, height), width, x0, min(x0 + third, width))
           for y in range(0, height, 5) for x0 in range(0, width, third)]


def random_soup(rng, n, width, height, spread=1.5):
    """n triangles scattered over and around the image: corners on a half-pixel grid
    (centres on edges and vertices), some far off screen, q in (0.1, 1]."""
    xy = rng.integers(-int(spread * width), int(spread * width) * 2, (n, 3, 2)) / 2.0
    xy[..., 1] *= height / width
    return xy, rng.uniform(0.1, 1.0, (n, 3))


EXTREME_XY = [[(0.3, 0.2), (47.9, 35.1), (47.9001, 35.1002)],          # a diagonal needle
              [(-1e6, -3e5), (1e6, 20.5), (-1e6, 4e5)],                  # far off screen
              [(10.5, -1e30), (30.5, 18.5), (11.5, 1e30)],               # corners at 1e30
              [(5.0, 5.0), (5.0 + 1e-12, 30.0), (5.0 + 2e-12, 5.0)],     # a sliver
              [(0.0, 0.0), (1e-160, 0.0), (0.0, 1e-160)],                # 1/area is inf
              [(-5.5, 10.5), (60.5, 10.5), (20.5, 10.5 + 1e-9)],         # one row, or none
              [(12.25, 3.75), (12.75, 3.25), (12.5, 4.25)],              # inside one pixel
              [(1.0, 1.0), (np.inf, 5.0), (3.0, 9.0)],                   # an infinite corner
              [(1.0, np.nan), (7.0, 5.0), (3.0, 9.0)],                   # a NaN corner
              [(0.5, 0.5), (20.5, 0.5), (10.5, 0.5)]]                    # all on one row
EXTREME_Q = [[0.5, 0.6, 0.7], [0.2, 0.2, 0.2], [0.9, 0.1, 0.5], [0.3, 0.8, 0.3],
             [0.4, 0.9, 0.1], [0.6, 0.6, 0.6], [1.0, 1.0, 1.0], [0.5, np.inf, 0.5],
             [np.nan, 0.5, 0.5], [0.5, 0.5, 0.5]]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("seed", range(3))
def test_edge_table_and_setup_are_the_numpy_tables(seed, dtype, monkeypatch):
    """raster.edge_table, the triangle setup and the bins per band (kernels/raster.pyx)
    field by field, on random soups and on corners at infinity, NaN, 1e30 and on one
    row (kept here unfiltered, as the kernels must take whatever a caller builds), on
    one thread and in chunks over two."""
    from concurrent.futures import ThreadPoolExecutor
    from dataclasses import fields

    from cg4render.pipeline import chunks
    from cg4render.pipeline.raster import bands_of_rows, edge_table, triangle_setup

    rng = np.random.default_rng(seed)
    xy, q = random_soup(rng, 200, 64, 48)
    xy = np.concatenate([xy, EXTREME_XY]).astype(dtype)
    q = np.concatenate([q, EXTREME_Q]).astype(dtype)
    screen = ScreenTriangles(xy, q, np.zeros_like(q), np.arange(len(q)),
                             np.broadcast_to(np.eye(3, dtype=dtype), (len(q), 3, 3)))
    monkeypatch.setattr(chunks, "CHUNK_ROWS", 37)      # several chunks over the pool
    tables = {}
    with ThreadPoolExecutor(2) as pool:
        for mode, workers in (("numpy", 1), ("compiled", 1), ("compiled", 2)):
            monkeypatch.setenv(KERNELS_ENV, mode)
            with np.errstate(all="ignore"):
                edges = edge_table(screen, pool, workers)
                tables[mode, workers] = edges, triangle_setup(screen, pool, workers), [
                    bands_of_rows(edges, image_bands(64, 48, rows * 64))
                    for rows in (1, 5, 48)]
    reference = tables["numpy", 1]
    for workers in (1, 2):
        compiled = tables["compiled", workers]
        for expected, actual in zip(reference[:2], compiled[:2]):
            for f in fields(expected):
                e, a = getattr(expected, f.name), getattr(actual, f.name)
                assert a.dtype == e.dtype and np.array_equal(a, e, equal_nan=True), f.name
        for expected, actual in zip(reference[2], compiled[2]):
            assert list(actual) == list(expected)
            for y0, tris in expected.items():
                assert actual[y0].dtype == tris.dtype and np.array_equal(actual[y0], tris)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("seed", range(6))
def test_random_soups_every_band_layout(seed, dtype, monkeypatch):
    rng = np.random.default_rng(seed)
    width, height = 57, 41
    xy, q = random_soup(rng, 60, width, height)
    screen = soup(xy, q, dtype)
    for corners in (screen.xy, screen.q):
        corners.setflags(write=False)         # the kernels only read their inputs
    for bands in layouts(width, height):
        assert_same_resolve(screen, bands, monkeypatch)


corner = st.tuples(st.integers(-40, 120).map(lambda v: v / 4),
                   st.integers(-40, 100).map(lambda v: v / 4))
depth = st.sampled_from([0.25, 0.5, 0.75]) | st.floats(0.01, 10.0)


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(triangles=st.lists(st.tuples(st.tuples(corner, corner, corner),
                                    st.tuples(depth, depth, depth)), min_size=1, max_size=25),
       dtype=st.sampled_from([np.float64, np.float32]), rows=st.integers(1, 25))
def test_hypothesis_soups(triangles, dtype, rows, monkeypatch):
    """Soups with corners on a quarter-pixel grid (on centres, edges and between) and
    repeated depths (ties), in bands of `rows` rows."""
    xy = np.array([t[0] for t in triangles])
    q = np.array([t[1] for t in triangles])
    assert_same_resolve(soup(xy, q, dtype), image_bands(25, 19, rows * 25), monkeypatch)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_shared_edges_coplanar_duplicates_and_ties(dtype, monkeypatch):
    """A grid of quads split on alternating diagonals, vertices on pixel centres and
    corners, every triangle listed twice at one depth (ties go to the lower index) and a
    third time at some corners nearer: the tie rule and the top-left rule both decide."""
    width, height = 40, 30
    corners = []
    for i in range(8):
        for j in range(6):
            x0, y0, x1, y1 = 5.0 * i, 5.0 * j + 0.5, 5.0 * i + 5.0, 5.0 * j + 5.5
            a, b, c, d = (x0, y0), (x1, y0), (x1, y1), (x0, y1)
            corners += [(a, b, c), (a, c, d)] if (i + j) % 2 else [(a, b, d), (b, c, d)]
    xy = np.array(corners * 2)
    q = np.full((len(xy), 3), 0.5)
    nearer = np.array(corners[::5])
    q_near = np.tile([0.5, 0.25, 0.75], (len(nearer), 1))
    screen = soup(np.concatenate([xy, nearer]), np.concatenate([q, q_near]), dtype)
    for bands in layouts(width, height):
        out, count = assert_same_resolve(screen, bands, monkeypatch)
        # the grid is watertight: each pixel once per copy, and the nearer ones again
        assert sum(len(o[0]) for o in out) == width * height
        assert count > 2 * width * height


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_slivers_huge_and_off_screen_triangles(dtype, monkeypatch):
    """Needles thinner than a pixel, triangles a million pixels wide, corners at 1e30,
    and a triangle whose area is so small that its depth slopes are infinite or NaN."""
    width, height = 48, 36
    screen = soup(EXTREME_XY[:7], EXTREME_Q[:7], dtype)
    assert len(screen) >= 4                   # float32 rounds three slivers to nothing
    for bands in layouts(width, height):
        assert_same_resolve(screen, bands, monkeypatch)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_nan_and_infinite_depths(dtype, monkeypatch):
    """Fragments of q = NaN, +inf and -inf: a NaN makes the pixel's largest q NaN (no
    winner), -inf still covers where nothing else does, in one run and in several."""
    width, height = 32, 24
    xy = np.array([[(1.0, 1.0), (30.0, 2.0), (3.0, 22.0)]] * 4 +
                  [[(4.0, 3.0), (28.0, 6.0), (9.0, 20.0)]] * 12)
    q = np.array([[np.nan, 0.5, 0.5], [np.inf, 0.5, 0.5], [-np.inf, -np.inf, -np.inf],
                  [0.2, 0.3, 0.4]] + [[0.1 + 0.01 * i] * 3 for i in range(12)])
    screen = soup(xy, q, dtype)
    for bands in layouts(width, height):
        assert_same_resolve(screen, bands, monkeypatch)
    # with a NaN triangle last, the numpy merge of several runs keeps the earlier ones
    screen = soup(xy[::-1], q[::-1], dtype)
    for bands in layouts(width, height):
        assert_same_resolve(screen, bands, monkeypatch)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_deep_stacks_resolve_in_runs(dtype, monkeypatch):
    """Forty overlapping screen-filling triangles: more fragments than a band's bound,
    so the band is rasterised in runs (raster.fragment_chunks) merged nearest first."""
    rng = np.random.default_rng(7)
    width, height = 50, 40
    n = 40
    xy = np.stack([rng.uniform(-60, -1, n), rng.uniform(-50, -1, n),
                   rng.uniform(100, 160, n), rng.uniform(-5, 45, n),
                   rng.uniform(-60, 20, n), rng.uniform(80, 120, n)], axis=1).reshape(n, 3, 2)
    q = rng.uniform(0.1, 1.0, (n, 3))
    q[::4] = 0.5                                    # coplanar ties across the runs
    screen = soup(xy, q, dtype)
    from cg4render.pipeline.raster import edge_table, fragment_chunks

    edges = edge_table(screen)
    band = Band(0, height, width)
    assert len(fragment_chunks(edges, np.arange(len(screen)), band)) > 4
    for bands in layouts(width, height):
        _, count = assert_same_resolve(screen, bands, monkeypatch)
    assert count > 4 * width * height


def test_screen_space_interpolation(monkeypatch):
    rng = np.random.default_rng(11)
    xy, q = random_soup(rng, 40, 33, 27)
    assert_same_resolve(soup(xy, q), [Band(0, 27, 33)], monkeypatch, perspective=False)


def test_empty_bands_and_no_triangles(monkeypatch):
    """Bands no triangle reaches, and an image without triangles."""
    xy = [[(1.0, 1.0), (9.0, 1.5), (2.0, 3.5)]]
    screen = soup(xy, [[0.5, 0.5, 0.5]])
    out, count = assert_same_resolve(screen, image_bands(12, 20, 12 * 4), monkeypatch)
    assert count > 0 and [len(o[0]) for o in out][1:] == [0] * 4
    out, count = assert_same_resolve(soup(np.zeros((0, 3, 2)), np.zeros((0, 3))),
                                     image_bands(12, 20, 12 * 4), monkeypatch)
    assert count == 0


# ---------------------------------------------------------------------------------------
# Whole renders: the image, depth and face buffers of both paths

def render_both(scene, monkeypatch, **options):
    results = []
    for mode in ("numpy", "compiled"):
        monkeypatch.setenv(KERNELS_ENV, mode)
        results.append(render_scene(scene, RenderOptions(**options)))
    return results


def assert_same_render(expected, actual):
    for name in ("rgb", "alpha", "depth", "face", "obj"):
        e, a = getattr(expected, name), getattr(actual, name)
        assert a.dtype == e.dtype and np.array_equal(a, e, equal_nan=True), name
    assert actual.stats.counts.get("fragments") == expected.stats.counts.get("fragments")


# the glass scene too: its layered path is numpy, its edge table and setup compiled
SCENES = sorted(glob.glob(os.path.join(REPO, "scenes", "*.yaml")))
STRESS_SCENES = [p for p in sorted(glob.glob(os.path.join(REPO, "scenes", "stress",
                                                          "*.yaml")))
                 if not p.endswith(("huge_image.yaml", "subpixel.yaml"))]


@pytest.mark.parametrize("path", SCENES + STRESS_SCENES,
                         ids=lambda p: os.path.relpath(p, REPO))
def test_scenes_render_the_same(path, monkeypatch):
    scene = load_scene(path)
    ensure_generated(scene)
    for precision, cull in (("float64", True), ("float32", False)):
        assert_same_render(*render_both(scene, monkeypatch, width=96, height=72,
                                        precision=precision, cull=cull, threads=1))


@pytest.mark.parametrize("options", [
    {"interp": "screen", "precision": "float32"},
    {"samples": 4},
    {"threads": 2, "band_pixels": 96 * 5},
    {"shade": "gouraud", "cull": False, "band_pixels": 1000},
], ids=["screen-float32", "samples-4", "threads-2", "gouraud-no-cull"])
def test_bunny_renders_the_same(options, monkeypatch):
    scene = load_scene(os.path.join(REPO, "scenes", "bunny.yaml"))
    assert_same_render(*render_both(scene, monkeypatch, width=160, height=120, **options))
