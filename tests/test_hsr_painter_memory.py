"""Painter's pair search: triangles covering no pixel centre are dropped (against the
scanline core's fragments and a hand-made scene), and the candidate pairs are complete,
listed once, and generated in chunks of bounded memory whatever the depth complexity."""

import tracemalloc

import numpy as np
import pytest
from hsr_scenes import render_soup

from cg4render.hsr import painter
from cg4render.hsr.painter import candidate_pairs, covered_centres
from cg4render.pipeline.raster import Band, ScreenTriangles, edge_table, rasterize_band


def screen_of(xy: np.ndarray) -> ScreenTriangles:
    """Triangles (n, 3, 2) in pixels, rewound to positive area, at random depths."""
    xy = np.array(xy, np.float64)
    e1, e2 = xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]
    flip = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1] < 0
    xy[flip] = xy[flip][:, [0, 2, 1]]
    n = len(xy)
    q = np.random.default_rng(0).uniform(0.1, 0.3, (n, 3))
    return ScreenTriangles(xy, q, q.copy(), np.arange(n),
                           np.broadcast_to(np.eye(3), (n, 3, 3)).copy())


def mixed_triangles(rng, n: int, width: int, height: int) -> np.ndarray:
    """(n, 3, 2) a mix: sub-pixel triangles, triangles snapped to half pixels (centres on
    edges and corners), large ones reaching off the image."""
    tiny = rng.uniform(0, 1, (n, 1, 2)) * [width, height] + rng.uniform(-0.7, 0.7, (n, 3, 2))
    snapped = np.round(rng.uniform(-4, [width + 4, height + 4], (n, 3, 2)) * 2) / 2
    snapped = snapped[:, :1] + (snapped - snapped[:, :1]) * 0.15
    large = rng.uniform(-20, [width + 20, height + 20], (n, 3, 2))
    xy = np.concatenate([tiny, snapped, large])
    e1, e2 = xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]
    return xy[e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1] != 0]


def fragments_of(screen: ScreenTriangles, width: int, height: int):
    """The oracle: every (triangle, column, row) the scanline core covers."""
    frags = rasterize_band(screen, edge_table(screen), np.arange(len(screen)),
                           Band(0, height, width))
    return frags.tri, frags.pixel % width, frags.pixel // width


@pytest.mark.parametrize("row_chunk", [1 << 21, 5])
def test_covered_centres_match_the_scanline_core(monkeypatch, row_chunk):
    """A triangle is kept exactly when the core gives it fragments, and its box is the
    box of those fragments; the same in small (triangle, row) chunks."""
    monkeypatch.setattr(painter, "ROW_CHUNK", row_chunk)
    width, height = 37, 29
    screen = screen_of(mixed_triangles(np.random.default_rng(3), 400, width, height))
    tri, col, row = fragments_of(screen, width, height)
    seen, lo, hi = covered_centres(screen, edge_table(screen), width, height)
    expected = np.unique(tri)
    np.testing.assert_array_equal(seen, expected)
    assert 0 < len(seen) < len(screen)           # some triangles cover no centre
    box_lo = np.full((len(screen), 2), np.iinfo(np.int64).max)
    box_hi = np.full((len(screen), 2), -1)
    for axis, v in enumerate((col, row)):
        np.minimum.at(box_lo[:, axis], tri, v)
        np.maximum.at(box_hi[:, axis], tri, v)
    np.testing.assert_array_equal(lo, box_lo[seen])
    np.testing.assert_array_equal(hi, box_hi[seen])


@pytest.mark.parametrize("chunk", [1 << 20, 7])
def test_candidate_pairs_hold_every_pair_sharing_a_centre_once(chunk):
    """Every pair of triangles that cover a common pixel centre (from the core's
    fragments) is a candidate, and no pair is listed twice, in large or tiny chunks."""
    width, height = 37, 29
    screen = screen_of(mixed_triangles(np.random.default_rng(5), 150, width, height))
    seen, lo, hi = covered_centres(screen, edge_table(screen), width, height)
    pairs = [(a, b) for a, b in candidate_pairs(lo, hi, width, height, chunk)]
    a = np.concatenate([p[0] for p in pairs])
    b = np.concatenate([p[1] for p in pairs])
    assert (a < b).all()
    key = a * len(seen) + b
    assert len(np.unique(key)) == len(key)                  # listed once
    # the oracle: pairs of triangles with a fragment at the same pixel
    tri, col, row = fragments_of(screen, width, height)
    local = np.searchsorted(seen, tri)
    pixel = row * width + col
    order = np.lexsort((local, pixel))
    local, pixel = local[order], pixel[order]
    shared = set()
    for p in np.unique(pixel):
        at = local[pixel == p]
        shared.update((int(i), int(j)) for k, i in enumerate(at) for j in at[k + 1:])
    assert len(shared) > 100
    assert shared <= set(zip(a.tolist(), b.tolist()))


def test_pair_generation_memory_is_bounded_by_the_chunk():
    """4000 triangles covering the same pixels (one cell): all 7 998 000 pairs are
    generated, each once, yet the generator never holds more than a chunk of them
    (tracemalloc peak against the 128 MB that the pairs' two int64 arrays would take)."""
    n = 4000
    lo = np.tile([[10, 10]], (n, 1)).astype(np.int64)
    hi = lo + 1
    tracemalloc.start()
    try:
        total = 0
        for a, _ in candidate_pairs(lo, hi, 64, 64, chunk=1 << 16):
            assert len(a) <= (1 << 16) + n
            total += len(a)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert total == n * (n - 1) // 2
    assert peak < 16 * 2 ** 20, peak


def pixel_to_ndc(px, py, size=64):
    """NDC of a pixel-space point on the square test image (row 0 at the top)."""
    return (2 * px / size - 1, 1 - 2 * py / size)


def lift(ndc, depth):
    return [ndc[0] * depth, ndc[1] * depth, -depth]


def test_triangles_between_centres_are_dropped_and_the_answer_holds(monkeypatch):
    """A large far triangle; before it, 2 x 900 sub-pixel triangles in the lower right
    of a pixel, away from its centre (they cover none: by construction), and 40 small
    ones around a centre. Painter's drops exactly the 1 800, and equals the z-buffer:
    the 40 win their pixel, the large triangle the rest. Also in tiny pair chunks."""
    tris = [[lift(pixel_to_ndc(x, y), 20.0) for x, y in ((-5, -5), (140, -5), (-5, 140))]]
    for i in range(30):
        for j in range(30):
            x, y = 2 + i + 0.6, 2 + j + 0.6          # within [0.6, 0.9] of the pixel
            for corners in (((x, y), (x + 0.3, y), (x, y + 0.3)),
                            ((x + 0.3, y), (x + 0.3, y + 0.3), (x, y + 0.3))):
                tris.append([lift(pixel_to_ndc(*c), 3.0 + 0.01 * i) for c in corners])
    centres = [(40 + k % 8 * 2, 40 + k // 8 * 3) for k in range(40)]
    for cx, cy in centres:
        corners = ((cx + 0.3, cy + 0.2), (cx + 0.8, cy + 0.4), (cx + 0.4, cy + 0.9))
        tris.append([lift(pixel_to_ndc(*c), 4.0) for c in corners])
    corners = np.array(tris)
    ref, _ = render_soup(corners, "zbuffer")
    expected = np.zeros((64, 64), np.int64)
    for k, (cx, cy) in enumerate(centres):
        expected[cy, cx] = 1 + 1800 + k
    np.testing.assert_array_equal(ref.face, expected)          # the construction holds
    for chunk in (painter.PAIR_CHUNK, 3):
        monkeypatch.setattr(painter, "PAIR_CHUNK", chunk)
        result, stats = render_soup(corners, "painter")
        np.testing.assert_array_equal(result.face, expected)
        assert stats.counts["painter unseen"] == 1800
        assert stats.counts["painter pieces"] == 41
        # the 40 small ones pair only with the large one (they share no centre)
        assert stats.counts["painter pairs"] <= 40 + 40 * 39 // 2
