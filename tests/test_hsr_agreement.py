"""Painter's and Warnock agree with the z-buffer: random triangle scenes and real meshes.

The claim, for each scene: the same primitive id at >= 99.9% of pixels, and at every
pixel where the ids differ, the two surfaces seen lie within DEPTH_RTOL of each other
in eye depth (the same coverage everywhere: no pixel covered by one and not the other).
"""

import numpy as np
import pytest
from hsr_scenes import ALGORITHMS, floor_scene, lift, mesh_scene, render_file, render_soup
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

DEPTH_RTOL = 1e-6      # relative eye-depth tolerance for a disagreeing pixel
MIN_AGREEMENT = 0.999


def assert_agrees(reference, other, what):
    """Same ids at >= 99.9% of pixels; elsewhere both cover and depths within tolerance."""
    same = reference.face == other.face
    assert same.mean() >= MIN_AGREEMENT, f"{what}: {same.mean():.5f} agree"
    d_ref, d_other = reference.depth[~same], other.depth[~same]
    assert np.isfinite(d_ref).all() and np.isfinite(d_other).all(), f"{what}: coverage"
    assert (np.abs(d_ref - d_other) <= DEPTH_RTOL * d_ref).all(), f"{what}: depth"
    return same.mean()


# ---------------------------------------------------------------------------------------
# Random scenes

def separated(a: np.ndarray, b: np.ndarray, margin: float) -> bool:
    """True when one triangle lies strictly (by `margin`) on one side of the other's plane:
    then they do not intersect (a sufficient test; pairs it cannot vouch for are dropped)."""
    for p, o in ((a, b), (b, a)):
        n = np.cross(o[1] - o[0], o[2] - o[0])
        n = n / np.linalg.norm(n)
        d = (p - o[0]) @ n
        if (d > margin).all() or (d < -margin).all():
            return True
    return False


@st.composite
def triangle_scenes(draw, intersecting=False, snapped=False):
    """Up to 10 triangles laid out in NDC in [-1.2, 1.2]^2 at eye depths 2..12; unless
    `intersecting`, a triangle is kept only if it is separated from all kept before it.
    `snapped`: corners on a grid of 1/8 in NDC at whole depths, so triangles share
    corners and edges and edges pass through pixel centres (edge-on triangles dropped:
    their coverage of a centre on their line is a rounding accident)."""
    n = draw(st.integers(2, 10))
    if snapped:
        coord = st.integers(-9, 9).map(lambda k: k / 8)
        depth = st.integers(2, 12).map(float)
    else:
        coord = st.floats(-1.2, 1.2, allow_nan=False)
        depth = st.floats(2.0, 12.0, allow_nan=False)
    kept = []
    for _ in range(n):
        ndc = np.array([(draw(coord), draw(coord)) for _ in range(3)])
        corners = np.array([lift(p, draw(depth)) for p in ndc])
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        e1, e2 = ndc[1] - ndc[0], ndc[2] - ndc[0]
        if np.linalg.norm(normal) < 0.05 or abs(e1[0] * e2[1] - e1[1] * e2[0]) < 1e-3:
            continue
        if intersecting or all(separated(corners, k, 1e-3) for k in kept):
            kept.append(corners)
    return np.array(kept) if kept else np.zeros((0, 3, 3))


def check_scene(corners, width=48, height=40):
    ref, _ = render_soup(corners, "zbuffer", width, height)
    for hsr in ALGORITHMS[1:]:
        other, stats = render_soup(corners, hsr, width, height)
        assert_agrees(ref, other, hsr)
        if hsr == "painter":                     # every cycle was split, none given up
            assert stats.counts["painter unsplit cycles"] == 0


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(triangle_scenes())
def test_random_non_intersecting_scenes_agree(corners):
    check_scene(corners)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(triangle_scenes(snapped=True))
def test_random_snapped_scenes_agree(corners):
    # shared corners and edges: adjacent triangles touch without overlapping
    check_scene(corners)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(triangle_scenes(intersecting=True))
def test_random_intersecting_scenes_agree(corners):
    # painter's splits at the intersections and Warnock subdivides to them: the claim
    # holds beyond what the issue asks, for piercing triangles too
    check_scene(corners)


def test_many_overlapping_layers_agree():
    """30 large tilted triangles at random depths, most piercing several others: long
    chains, about 500 splits."""
    rng = np.random.default_rng(7)
    corners = np.array([[lift(rng.uniform(-1.3, 1.3, 2), rng.uniform(2, 12)) for _ in range(3)]
                        for _ in range(30)])
    check_scene(corners, 80, 64)


# ---------------------------------------------------------------------------------------
# Meshes

MESH_CASES = [("teapot", True, "float64"), ("teapot", False, "float64"),
              ("bunny", True, "float64"), ("armadillo", True, "float64"),
              ("armadillo", False, "float64"), ("teapot", True, "float32"),
              ("bunny", True, "float32")]


@pytest.mark.parametrize("name, cull, precision", MESH_CASES)
def test_meshes_agree(tmp_path, name, cull, precision):
    # float32 scenes get tolerances of a few units in the last place (planes.py); without
    # them painter's would see every shared vertex straddle its neighbour's plane
    path = mesh_scene(tmp_path, name, 200, 150)
    ref, _ = render_file(path, "zbuffer", cull=cull, precision=precision)
    assert (ref.face >= 0).sum() > 2000
    for hsr in ALGORITHMS[1:]:
        other, stats = render_file(path, hsr, cull=cull, precision=precision)
        assert_agrees(ref, other, f"{name} {hsr}")
        if hsr == "painter":
            assert stats.counts["painter unsplit cycles"] == 0


@pytest.mark.parametrize("cull", [True, pytest.param(False, marks=pytest.mark.slow)])
def test_mesh_sunk_in_a_floor_agrees(tmp_path, cull):
    path = floor_scene(tmp_path, 160, 120)
    ref, _ = render_file(path, "zbuffer", cull=cull)
    for hsr in ALGORITHMS[1:]:
        other, stats = render_file(path, hsr, cull=cull)
        assert_agrees(ref, other, f"floor {hsr}")
        if hsr == "painter":
            # the floor is pierced: cuts are made (30 culled, 77 not; 274 and 688 before
            # painter's stopped ordering the triangles that cover no pixel centre, whose
            # conflicts need no cut) and the image is still the z-buffer's
            assert stats.counts["painter splits"] > 10
            assert stats.counts["painter unsplit cycles"] == 0
