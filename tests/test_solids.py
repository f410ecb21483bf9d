"""cg4render.geometry.solids against trimesh.creation, its oracle: the same vertices, faces
and face normals, bit for bit, over a range of sizes and section counts (the primitives
were trimesh's, so every image of a scene with one stays the same)."""

import numpy as np
import pytest

from cg4render.geometry import solids

tc = pytest.importorskip("trimesh.creation")


def assert_same_arrays(ours, theirs):
    for a, b in zip(ours, theirs):
        b = np.asarray(b)
        assert a.dtype == b.dtype and a.shape == b.shape, (a.dtype, b.dtype, a.shape, b.shape)
        assert np.array_equal(a, b)


@pytest.mark.parametrize("size", [1.0, 2.5, 0.3, 1e-3, 1e-6, 1e-7, 1e-9, 7e5])
def test_cube_is_trimesh_s_box(size):
    theirs = tc.box(extents=[size] * 3)
    assert_same_arrays(solids.cube(size), (theirs.vertices, theirs.faces,
                                           theirs.face_normals))


@pytest.mark.parametrize("subdivisions", [0, 1, 2, 3, 4, 5])
def test_icosphere_is_trimesh_s(subdivisions):
    theirs = tc.icosphere(subdivisions=subdivisions)
    assert_same_arrays(solids.icosphere(subdivisions), (theirs.vertices, theirs.faces))


@pytest.mark.parametrize("radius, height, sections", [
    (1.0, 2.0, 32), (0.5, 1.0, 3), (2.0, 0.1, 64), (1e-5, 2e-5, 16), (1e-3, 5.0, 7),
    (300.0, 40.0, 128), (0.25, 1e-4, 12)])
def test_cylinder_is_trimesh_s(radius, height, sections):
    theirs = tc.cylinder(radius=radius, height=height, sections=sections)
    assert_same_arrays(solids.cylinder(radius, height, sections),
                       (theirs.vertices, theirs.faces))
    assert_same_arrays([solids.face_normals(*solids.cylinder(radius, height, sections))],
                       [theirs.face_normals])


@pytest.mark.parametrize("minor, major_sections, minor_sections", [
    (0.25, 32, 32), (0.5, 3, 3), (0.1, 64, 16), (0.9, 12, 48), (1e-4, 8, 8)])
def test_torus_is_trimesh_s(minor, major_sections, minor_sections):
    # at unit major radius, as cg4render.geometry.primitives builds it
    theirs = tc.torus(major_radius=1.0, minor_radius=minor, major_sections=major_sections,
                      minor_sections=minor_sections)
    assert_same_arrays(solids.torus(1.0, minor, major_sections, minor_sections),
                       (theirs.vertices, theirs.faces))


@pytest.mark.parametrize("seed", [0, 1])
def test_midpoint_subdivision_is_trimesh_s(seed):
    """Of a random mesh (faces sharing edges in any order) and of a flat-shaded cube."""
    import trimesh.remesh

    rng = np.random.default_rng(seed)
    vertices = rng.normal(size=(40, 3))
    faces = np.array([rng.choice(40, 3, replace=False) for _ in range(70)], np.int64)
    cube_vertices, cube_faces, _ = solids.cube(2.0)
    unwelded = cube_vertices[cube_faces].reshape(-1, 3), np.arange(36).reshape(-1, 3)
    for v, f in [(vertices, faces), unwelded]:
        assert_same_arrays(solids.subdivided(v, f), trimesh.remesh.subdivide(v, f))


def test_face_normals_are_zero_where_a_face_has_no_direction():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], np.float64)
    faces = np.array([[0, 1, 2], [0, 1, 3]])           # the second is a segment
    assert np.array_equal(solids.face_normals(vertices, faces), [[0, 0, 1], [0, 0, 0]])


def test_merged_corners_keeps_the_first_occurrence_order():
    vertices = np.array([[1, 0, 0], [0, 1, 0], [1, 1e-10, 0], [5, 5, 5], [0, 1, 0]],
                        np.float64)
    faces = np.array([[0, 1, 2], [2, 4, 0]])           # vertex 3 unused: dropped
    merged, reindexed = solids.merged_corners(vertices, faces)
    assert np.array_equal(merged, [[1, 0, 0], [0, 1, 0]])
    assert np.array_equal(reindexed, [[0, 1, 0], [0, 1, 0]])
