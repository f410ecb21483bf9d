"""Hand-made HSR cases: piercing and cyclic overlap for all three algorithms, back-face
culling, and the pieces of the painter's and Warnock's machinery against oracles."""

import numpy as np
import pytest
from hsr_scenes import ALGORITHMS, cyclic_sticks, piercing_pair, render_soup

from cg4render.hsr import available
from cg4render.hsr.painter import Surfaces, projections_disjoint, split_by_planes
from cg4render.hsr.planes import depth_planes
from cg4render.hsr.warnock import (
    CONTAINED,
    DISJOINT,
    INTERSECTING,
    SURROUNDING,
    Areas,
    classify,
    triangle_table,
)
from cg4render.pipeline.raster import ScreenTriangles


def test_all_algorithms_available():
    assert set(ALGORITHMS) <= set(available())


def coverage(corners) -> np.ndarray:
    """(h, w) bool pixels each single triangle covers (one triangle: no HSR question)."""
    return np.stack([render_soup(corners[k:k + 1], "zbuffer")[0].face >= 0
                     for k in range(len(corners))])


def expected_faces(cover: np.ndarray, over: dict) -> np.ndarray:
    """Face ids from coverage masks (k, h, w) and the hand-made rule `over`:
    {(i, j): winner} for pixels both i and j cover; no pixel may be covered three times."""
    count = cover.sum(axis=0)
    assert count.max() <= 2
    face = np.where(count == 1, np.argmax(cover, axis=0), -1)
    for (i, j), winner in over.items():
        face[cover[i] & cover[j]] = winner
    return face


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_piercing_triangles(hsr):
    corners = piercing_pair()
    cover = coverage(corners)
    a, b = 0, 1
    both = cover[a] & cover[b]
    assert both.sum() > 100 and not (cover[b] & ~cover[a]).any()   # B lies inside A
    # B is nearer where x < 0: pixel centres of columns 0..31 (x_ndc < 0) of 64
    expected = np.where(cover[a], a, -1)
    columns = np.arange(64)[None, :]
    expected[both & (columns < 32)] = b
    result, stats = render_soup(corners, hsr)
    np.testing.assert_array_equal(result.face, expected)
    if hsr == "painter":
        # a 2-cycle (each straddles the other's plane); A is cut once by B's plane, and
        # A's top corner lies on that plane: two pieces, 3 surfaces painted
        assert stats.counts["painter conflict"] == 1
        assert stats.counts["painter splits"] == 1
        assert stats.counts["painter pieces"] == 3
    if hsr == "warnock":
        assert stats.counts["warnock pixel"] + stats.counts["warnock front surround"] > 0


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_cyclic_overlap(hsr):
    corners = cyclic_sticks()
    cover = coverage(corners)
    expected = expected_faces(cover, {(0, 1): 1, (1, 2): 2, (2, 0): 0})
    for i, j in ((0, 1), (1, 2), (2, 0)):
        assert (cover[i] & cover[j]).sum() >= 10          # each pair really overlaps
    result, stats = render_soup(corners, hsr)
    np.testing.assert_array_equal(result.face, expected)
    if hsr == "painter":
        # every pair is settled by a test (no conflicts); the three edges close a cycle,
        # broken by one cut of stick 1 by the plane of stick 0 (no corner on it: 3
        # pieces, so 3 - 1 + 3 = 5 surfaces)
        assert stats.counts["painter conflict"] == 0
        assert stats.counts["painter cycles"] == 1
        assert stats.counts["painter splits"] == 1
        assert stats.counts["painter pieces"] == 5


@pytest.mark.parametrize("interp", ["perspective", "screen"])
@pytest.mark.parametrize("scene", [piercing_pair, cyclic_sticks])
def test_split_pieces_shade_like_their_triangle(scene, interp):
    """Painter's pieces hand their original triangle to shading, so the image, not just
    the ids, is the z-buffer's, in both interpolation modes (Phong, all attributes)."""
    images = [render_soup(scene(), hsr, interp=interp)[0].rgb for hsr in ALGORITHMS]
    for image in images[1:]:
        np.testing.assert_array_equal(image, images[0])


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_backface_culling_on_closed_mesh(hsr, tmp_path):
    from hsr_scenes import mesh_scene, render_file
    path = mesh_scene(tmp_path, "spot", 96, 72, rotate=(10, 40, 0))
    culled, s_culled = render_file(path, hsr)
    kept, _ = render_file(path, hsr, cull=False)
    front, total = s_culled.counts["front-facing"], s_culled.counts["triangles"]
    assert 0.4 < front / total < 0.6                         # about half are back faces
    assert (culled.face >= 0).sum() > 1000
    np.testing.assert_array_equal(culled.face, kept.face)    # and no pixel changes
    np.testing.assert_array_equal(culled.rgb, kept.rgb)


# ---------------------------------------------------------------------------------------
# Pieces against oracles

def random_screen(rng, n, size=40.0) -> ScreenTriangles:
    xy = rng.uniform(0, size, (n, 3, 2))
    e1, e2 = xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]
    flip = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1] < 0
    xy[flip] = xy[flip][:, [0, 2, 1]]
    q = rng.uniform(0.1, 0.3, (n, 3))
    return ScreenTriangles(xy, q, q.copy(), np.arange(n), np.broadcast_to(np.eye(3),
                                                                          (n, 3, 3)).copy())


def inside(xy, points):
    """(m, k) bool: points (k, 2) strictly inside triangles xy (m, 3, 2) (positive area)."""
    x, y = points[:, 0][None], points[:, 1][None]
    ok = np.ones((len(xy), len(points)), bool)
    for k in range(3):
        a, b = xy[:, k], xy[:, (k + 1) % 3]
        ok &= (b[:, 0:1] - a[:, 0:1]) * (y - a[:, 1:2]) - (b[:, 1:2] - a[:, 1:2]) * \
            (x - a[:, 0:1]) > 0
    return ok


def test_projection_overlap_matches_sampling():
    rng = np.random.default_rng(1)
    s = random_screen(rng, 400)
    a, b = np.arange(0, 400, 2), np.arange(1, 400, 2)
    disjoint = projections_disjoint(s.xy[a], s.xy[b], 1e-7)
    grid = (np.stack(np.meshgrid(np.arange(200), np.arange(200)), -1).reshape(-1, 2) + 0.5) / 5
    both = inside(s.xy[a], grid) & inside(s.xy[b], grid)
    sampled_overlap = both.any(axis=1)
    # a sampled common point proves overlap; a sampled miss of a thin overlap is possible,
    # so only one direction is exact, and the other is checked to be rare
    assert not (disjoint & sampled_overlap).any()
    assert (~disjoint & ~sampled_overlap).sum() <= 3
    assert 20 < disjoint.sum() < 180


def test_split_pieces_tile_the_triangle_on_each_side():
    rng = np.random.default_rng(2)
    screen = random_screen(rng, 200)
    s = Surfaces(screen.xy.copy(), screen.q.copy(), screen.z.copy(), np.arange(200),
                 np.ones(200, bool))
    planes = depth_planes(screen)
    tri, cutter = np.arange(0, 200, 2), np.arange(1, 200, 2)
    xy, q, z, parent, did = split_by_planes(s, planes, tri, cutter, 1e-12)
    assert len(did) > 10
    def area(t):
        return 0.5 * ((t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1]) -
                      (t[:, 2, 0] - t[:, 0, 0]) * (t[:, 1, 1] - t[:, 0, 1]))
    piece_area = np.bincount(parent, area(xy), minlength=200)
    np.testing.assert_allclose(piece_area[did], area(screen.xy[did]), rtol=1e-9)
    assert (area(xy) > 0).all()                                   # winding kept
    # every piece is wholly on one side of its cutter's plane, and q stays on its
    # parent's plane (q is affine: the cut points interpolate it exactly)
    cut_of = dict(zip(tri.tolist(), cutter.tolist()))
    c = np.array([cut_of[p] for p in parent.tolist()])
    d = q - planes.at(c[:, None], xy[..., 0], xy[..., 1])
    assert ((d >= -1e-12).all(axis=1) | (d <= 1e-12).all(axis=1)).all()
    on_parent = q - planes.at(parent[:, None], xy[..., 0], xy[..., 1])
    assert np.abs(on_parent).max() < 1e-12


def test_warnock_classification_matches_sampling():
    rng = np.random.default_rng(3)
    screen = random_screen(rng, 300, size=32.0)
    t = triangle_table(screen)
    rect = rng.integers(0, 32, (300, 2))
    size = rng.integers(1, 12, (300, 2))
    areas = Areas(np.concatenate([rect, rect + size], axis=1).astype(np.int64))
    idx = np.arange(300)
    cls = classify(t, areas, idx, idx)
    for k in range(300):
        x0, y0, x1, y1 = areas.rect[k]
        centres = np.stack(np.meshgrid(np.arange(x0, x1), np.arange(y0, y1)), -1)
        centres = centres.reshape(-1, 2) + 0.5
        hit = inside(screen.xy[k:k + 1], centres)[0]
        if cls[k] == SURROUNDING:
            assert hit.all()
        elif cls[k] == DISJOINT:
            assert not hit.any()
        elif cls[k] == CONTAINED:
            assert (screen.xy[k].min(0) >= [x0, y0]).all() and \
                (screen.xy[k].max(0) <= [x1, y1]).all()
        # and the classes are tight, not merely safe: a triangle covering every centre
        # is surrounding; one that meets the rectangle of centres anywhere (dense
        # sampling, 0.1 px) is not disjoint
        if hit.all():
            assert cls[k] == SURROUNDING
        fx = np.linspace(x0 + 0.5, x1 - 0.5, 10 * (x1 - x0 - 1) + 1)
        fy = np.linspace(y0 + 0.5, y1 - 0.5, 10 * (y1 - y0 - 1) + 1)
        dense = np.stack(np.meshgrid(fx, fy), -1).reshape(-1, 2)
        if inside(screen.xy[k:k + 1], dense)[0].any():
            assert cls[k] != DISJOINT
    assert {DISJOINT, SURROUNDING, INTERSECTING} <= set(cls.tolist())


# ---------------------------------------------------------------------------------------
# The command line: --stats, same bytes

def run_cli(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "cg4render", *map(str, args)],
                          capture_output=True, text=True)


def test_cli_stats_report_tests_splits_and_levels(tmp_path):
    import os
    scene = os.path.join(os.path.dirname(__file__), os.pardir, "scenes", "cyclic.yaml")
    r = run_cli(scene, "--hsr", "painter", "--stats", "-o", tmp_path / "p.png")
    assert r.returncode == 0, r.stderr
    counts = {}
    for line in r.stdout.splitlines():
        name, _, value = line.rpartition(" ")
        if value.isdigit():
            counts[name.strip()] = int(value)
    assert counts["painter splits"] == 1 and counts["painter cycles"] == 1
    assert counts["painter pairs"] == sum(counts[f"painter {t}"] for t in (
        "t0 depth", "t1 x", "t1 y", "t2 behind", "t3 front", "t4 projection", "reordered",
        "conflict"))
    r = run_cli(scene, "--hsr", "warnock", "--stats", "-o", tmp_path / "w.png")
    assert r.returncode == 0, r.stderr
    assert "warnock per level" in r.stdout and "L0: 1 (1 split)" in r.stdout
    # the three algorithms write the same bytes for this scene
    r = run_cli(scene, "--hsr", "zbuffer", "-o", tmp_path / "z.png")
    assert r.returncode == 0, r.stderr
    z = (tmp_path / "z.png").read_bytes()
    assert (tmp_path / "p.png").read_bytes() == z == (tmp_path / "w.png").read_bytes()


@pytest.mark.parametrize("hsr", ["painter", "warnock"])
def test_same_scene_same_bytes(tmp_path, hsr):
    import os
    scene = os.path.join(os.path.dirname(__file__), os.pardir, "scenes", "teapot.yaml")
    outs = [tmp_path / f"{k}.exr" for k in range(2)]
    for out in outs:
        assert run_cli(scene, "--hsr", hsr, "-o", out).returncode == 0
    assert outs[0].read_bytes() == outs[1].read_bytes()


@pytest.mark.parametrize("threads, batch", [(2, 1 << 21), (1, 300), (2, 300)])
def test_warnock_threads_and_batches_give_the_same_answer(tmp_path, monkeypatch, threads,
                                                          batch):
    """Two threads, and levels cut into batches of 300 pairs (memory bound), decide every
    area as one thread with whole levels does."""
    from hsr_scenes import mesh_scene, render_file

    from cg4render.hsr import warnock
    path = mesh_scene(tmp_path, "teapot", 160, 120)
    ref, ref_stats = render_file(path, "warnock", threads=1)
    monkeypatch.setattr(warnock, "MAX_BATCH_PAIRS", batch)
    other, stats = render_file(path, "warnock", threads=threads)
    np.testing.assert_array_equal(ref.face, other.face)
    for name in warnock.DECISIONS:
        assert stats.counts[f"warnock {name}"] == ref_stats.counts[f"warnock {name}"]


def test_warnock_bands_of_any_height_give_the_same_answer(tmp_path):
    """Each band is subdivided from its own rectangle; every decision is exact, so bands
    of 7 rows (areas cut anywhere) give the face ids of one band for the whole image."""
    from hsr_scenes import mesh_scene, render_file
    path = mesh_scene(tmp_path, "teapot", 160, 120)
    whole, _ = render_file(path, "warnock", band_pixels=160 * 120)
    thin, stats = render_file(path, "warnock", band_pixels=160 * 7)
    np.testing.assert_array_equal(whole.face, thin.face)
    assert stats.counts["warnock split"] > 0
