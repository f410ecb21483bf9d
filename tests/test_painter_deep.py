"""Painter's on deep scenes: pairs whose depth ranges are apart (test 0) are not listed
but follow the depth sort. The pairs it does list, and the broken separated pairs it
finds once the order is known, against brute force over all candidate pairs; and the
whole algorithm in that mode against the z-buffer (random piercing scenes, long chains,
a mesh in a floor)."""

import numpy as np
import pytest
from hsr_scenes import floor_scene, lift, render_file, render_soup
from hypothesis import HealthCheck, given, settings
from test_hsr_agreement import assert_agrees, triangle_scenes

from cg4render.hsr import painter
from cg4render.hsr.painter import (
    TriangleDepths,
    candidate_pairs,
    depth_windows,
    layered_pairs,
    separated_violations,
)


def deep_case(seed: int, n: int = 300, width: int = 40, height: int = 30):
    """Random boxes and depth ranges, a third flat, with exact copies and near-coplanar
    flat ones (within the tolerance), so every window of DepthWindows is exercised."""
    rng = np.random.default_rng(seed)
    lo = rng.integers(0, [width, height], (n, 2))
    hi = np.minimum(lo + rng.integers(0, 15, (n, 2)), [width - 1, height - 1])
    qlo = np.round(rng.uniform(0.1, 0.5, n), 2)
    qhi = qlo + np.where(rng.random(n) < 0.35, 0.0, rng.uniform(0, 0.1, n))
    eps = 1e-3
    near = rng.random(n) < 0.15                      # flat, within eps of another level
    qlo[near] += rng.uniform(0, 0.8 * eps, near.sum())
    qhi[near] = qlo[near]
    copies = rng.integers(0, n, n // 6)
    lo[copies[1:]], hi[copies[1:]] = lo[copies[0]], hi[copies[0]]
    qlo[copies[1:]], qhi[copies[1:]] = qlo[copies[0]], qhi[copies[0]]
    order = np.lexsort((-np.arange(n), qhi, qlo))    # painter.depth_sort's key
    position = np.empty(n, np.int64)
    position[order] = np.arange(n)
    return lo, hi, width, height, TriangleDepths(qlo, qhi, position, eps)


def all_pairs(lo, hi, width, height, t: TriangleDepths):
    """Every candidate pair as (p, q), p the farther by the sort, and whether test 0
    separates it, and whether it is a flat coplanar pair whose lower index is p."""
    a, b = (np.concatenate(x) for x in zip(*candidate_pairs(lo, hi, width, height)))
    swap = t.position[a] > t.position[b]
    p, q = np.where(swap, b, a), np.where(swap, a, b)
    separated = t.qhi[p] <= t.qlo[q] + t.eps
    tie = separated & (t.qhi[q] <= t.qlo[p] + t.eps) & (p < q)
    return p, q, separated, tie


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_layered_pairs_are_the_overlapping_and_the_coplanar_ties(seed):
    lo, hi, width, height, t = deep_case(seed)
    p, q, separated, tie = all_pairs(lo, hi, width, height, t)
    assert separated.sum() > 1000 and tie.sum() > 10 and (~separated).sum() > 100
    expected = set(zip(p[~separated | tie].tolist(), q[~separated | tie].tolist()))
    w = depth_windows(lo, hi, width, height, t)
    for chunk in (1 << 20, 5):
        got = [(int(x), int(y)) for a, b in layered_pairs(w, t, chunk)
               for x, y in zip(a, b)]
        assert len(got) == len(set(got))                        # each pair once
        assert set(got) == expected


@pytest.mark.parametrize("seed", [4, 5])
def test_separated_violations_are_the_broken_separated_pairs(seed):
    """A random order of surfaces (some triangles as two pieces): exactly the separated
    pairs (not coplanar ties) with a surface of the farther painted after one of the
    nearer."""
    lo, hi, width, height, t = deep_case(seed)
    n = len(lo)
    rng = np.random.default_rng(seed)
    # surfaces: each triangle once, a fifth of them twice (pieces), ranked near the sort
    tri = np.r_[np.arange(n), rng.choice(n, n // 5, replace=False)]
    rank_key = t.position[tri] + rng.normal(0, 6, len(tri))
    rank = np.empty(len(tri), np.int64)
    rank[np.argsort(rank_key, kind="stable")] = np.arange(len(tri))
    first_rank = np.full(n, len(tri), np.int64)
    last_rank = np.full(n, -1, np.int64)
    np.minimum.at(first_rank, tri, rank)
    np.maximum.at(last_rank, tri, rank)
    p, q, separated, tie = all_pairs(lo, hi, width, height, t)
    broken = separated & ~tie & (last_rank[p] > first_rank[q])
    assert 10 < broken.sum() < separated.sum()
    u, v = separated_violations(depth_windows(lo, hi, width, height, t), t, first_rank,
                                last_rank, chunk=7)
    assert set(zip(u.tolist(), v.tolist())) == set(zip(p[broken].tolist(),
                                                       q[broken].tolist()))


@pytest.fixture
def deep(monkeypatch):
    """Every scene is deep: no candidate pair listed but by depth windows."""
    monkeypatch.setattr(painter, "PAIR_LIMIT", -1)


def check_deep(corners, width=48, height=40):
    ref, _ = render_soup(corners, "zbuffer", width, height)
    other, stats = render_soup(corners, "painter", width, height)
    assert_agrees(ref, other, "painter")
    assert stats.counts["painter unsplit cycles"] == 0
    if stats.counts["painter pieces"] >= 2:
        assert "depth windows" in stats.notes["painter order"]
    return stats


@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(triangle_scenes(intersecting=True))
def test_deep_mode_agrees_on_random_piercing_scenes(deep, corners):
    check_deep(corners)


def test_deep_mode_agrees_on_long_chains_with_splits(deep):
    """30 large tilted triangles piercing each other: cycles are split, and the
    separated pairs the new order breaks are found and given their edges."""
    rng = np.random.default_rng(7)
    corners = np.array([[lift(rng.uniform(-1.3, 1.3, 2), rng.uniform(2, 12)) for _ in range(3)]
                        for _ in range(30)])
    stats = check_deep(corners, 80, 64)
    assert stats.counts["painter splits"] > 50


def test_deep_mode_agrees_on_a_stack_pierced_by_a_slab(deep):
    """80 parallel squares at distinct depths (separated: no pair listed), pierced by a
    tilted slab: its pairs with every square are listed, and it is cut. The squares'
    diagonals differ by rounding, so centres on them fall to both halves of some
    squares: the broken separated pairs get their edges with no projection test."""
    squares = []
    for k in range(80):
        d = 3.0 + 0.05 * k
        a, b, c, e = (lift(p, d) for p in ((-0.8, -0.8), (0.8, -0.8), (0.8, 0.8), (-0.8, 0.8)))
        squares += [[a, b, c], [a, c, e]]
    slab = [[lift((-1.0, -0.3), 2.5), lift((1.0, -0.3), 8.0), lift((0.0, 0.6), 5.0)]]
    stats = check_deep(np.array(squares + slab), 64, 64)
    assert stats.counts["painter splits"] > 0


def test_deep_mode_agrees_on_a_mesh_sunk_in_a_floor(deep, tmp_path):
    path = floor_scene(tmp_path, 160, 120)
    ref, _ = render_file(path, "zbuffer")
    other, stats = render_file(path, "painter")
    assert_agrees(ref, other, "floor")
    assert stats.counts["painter splits"] > 10
    assert "depth windows" in stats.notes["painter order"]
