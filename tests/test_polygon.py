"""Polygons triangulated honestly: the triangles tile the polygon, whatever corner a face
line starts at; OBJ variants read alike; the numpy OBJ reader agrees with trimesh's."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import MESHES
from hypothesis import given
from hypothesis import strategies as st

from cg4render.errors import UserError
from cg4render.geometry.mesh import load_mesh_file
from cg4render.geometry.polygon import triangulate_polygons

# a C: the notch between x = 1..3, y = 1..2 is outside (a fan from most corners fills it)
C_SHAPE = np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 2], [3, 2], [3, 3], [0, 3]], float)
C_AREA = 9.0 - 2.0


def shoelace(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def signed_areas(points3: np.ndarray, triangles: np.ndarray, normal) -> np.ndarray:
    """(t,) areas of the triangles, signed along `normal` (positive: counter-clockwise)."""
    c = points3[triangles]
    return 0.5 * np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]) @ np.asarray(normal, float)


def check_tiles(xy: np.ndarray, rotate_3d=None):
    """Every rotation of the corner list: k - 2 triangles, all counter-clockwise, areas
    summing to the polygon's (so none overlaps another nor leaves the polygon)."""
    k = len(xy)
    rotate_3d = np.eye(3) if rotate_3d is None else rotate_3d
    points = np.column_stack([xy, np.zeros(k)]) @ rotate_3d.T
    normal = rotate_3d @ [0, 0, 1]
    for r in range(k):
        order = np.roll(np.arange(k), -r)
        tri = triangulate_polygons(points, order, np.array([k]))
        assert tri.shape == (k - 2, 3)
        area = signed_areas(points, order[tri], normal)
        assert np.all(area > -1e-12)
        assert math.isclose(area.sum(), shoelace(xy), rel_tol=1e-9), r


def test_a_c_shaped_octagon_is_tiled_from_every_starting_corner():
    assert shoelace(C_SHAPE) == C_AREA
    check_tiles(C_SHAPE)


def test_a_fan_would_fill_the_notch():
    """The reproduction: the fan (0, i, i+1) from corner 2 covers more than the C."""
    k = len(C_SHAPE)
    order = np.roll(np.arange(k), -2)
    fan = np.array([[0, i, i + 1] for i in range(1, k - 1)])
    points = np.column_stack([C_SHAPE, np.zeros(k)])
    assert np.abs(signed_areas(points, order[fan], [0, 0, 1])).sum() > C_AREA + 1


@st.composite
def star_polygons(draw):
    """Simple polygons: corners at increasing angles around the origin, random radii
    (star-shaped, so simple, and concave wherever a radius dips)."""
    k = draw(st.integers(4, 24))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=k, max_size=k)))
    angles = np.cumsum(gaps) / gaps.sum() * 2 * math.pi
    radii = np.array(draw(st.lists(st.floats(0.2, 2.0), min_size=k, max_size=k)))
    return np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])


@given(star_polygons(), st.floats(0, 2 * math.pi), st.floats(0, math.pi))
def test_simple_polygons_are_tiled_in_any_plane(xy, yaw, tilt):
    cz, sz, cx, sx = math.cos(yaw), math.sin(yaw), math.cos(tilt), math.sin(tilt)
    rotate = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ \
        np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    check_tiles(xy, rotate)


def write(tmp_path, name, text: bytes) -> str:
    path = tmp_path / name
    path.write_bytes(text)
    return str(path)


def c_obj(start: int) -> bytes:
    lines = [f"v {x} {y} 0" for x, y in C_SHAPE]
    corners = np.roll(np.arange(1, 9), -start)
    return ("\n".join(lines) + "\nf " + " ".join(map(str, corners)) + "\n").encode()


@pytest.mark.parametrize("start", range(8))
def test_an_obj_c_face_covers_the_c_from_every_starting_corner(tmp_path, start):
    m = load_mesh_file(write(tmp_path, "c.obj", c_obj(start)), "scene.yaml", 1)
    area = signed_areas(m.vertices, m.faces, [0, 0, 1])
    assert len(m.faces) == 6 and np.all(area > 0) and math.isclose(area.sum(), C_AREA)


@pytest.mark.parametrize("variant", ["bom", "tabs", "crlf", "slashes", "relative",
                                     "comments and groups"])
def test_obj_variants_read_to_the_same_mesh(tmp_path, variant):
    plain = c_obj(3)
    text = {
        "bom": b"\xef\xbb\xbf" + plain,
        "tabs": plain.replace(b" ", b"\t"),
        "crlf": plain.replace(b"\n", b"\r\n"),
        "slashes": plain.replace(b"f 4 5 6 7 8 1 2 3", b"f 4/1 5/1 6/1 7//1 8/1/1 1 2 3"),
        "relative": plain.replace(b"f 4 5 6 7 8 1 2 3", b"f -5 -4 -3 -2 -1 -8 -7 -6"),
        "comments and groups": b"# C\nmtllib c.mtl\no C\ng part\ns off\nvt 0 0\n" + plain +
                               b"usemtl clay\n",
    }[variant]
    want = load_mesh_file(write(tmp_path, "plain.obj", plain), "scene.yaml", 1)
    got = load_mesh_file(write(tmp_path, "v.obj", text), "scene.yaml", 1)
    assert np.array_equal(got.vertices, want.vertices)
    assert np.array_equal(got.faces, want.faces)


def test_obj_normals_are_kept_and_split_a_vertex_with_two():
    """Two triangles sharing an edge, each corner with its own face's normal: the shared
    vertices are split, and the file's normals come back as written."""
    import os
    import tempfile

    text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nvn 0 1 0\n" \
           b"f 1//1 2//1 3//1\nf 2//2 4//2 3//2\n"
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "n.obj")
        with open(path, "wb") as fh:
            fh.write(text)
        m = load_mesh_file(path, "scene.yaml", 1)
    assert len(m.vertices) == 6
    assert np.array_equal(m.vertex_normals[m.faces[0]], [[0, 0, 1]] * 3)
    assert np.array_equal(m.vertex_normals[m.faces[1]], [[0, 1, 0]] * 3)
    assert np.array_equal(m.vertices[m.faces], [[[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                                                [[1, 0, 0], [1, 1, 0], [0, 1, 0]]])


@pytest.mark.parametrize("name", ["bunny", "spot"])
def test_the_numpy_obj_reader_agrees_with_trimesh(name):
    """Oracle: trimesh's own OBJ reader, same triangles corner for corner."""
    import trimesh

    path = f"{MESHES}/{name}.obj"
    ours = load_mesh_file(path, "scene.yaml", 1)
    theirs = trimesh.load(path, process=False, force="mesh")
    assert np.array_equal(ours.vertices[ours.faces],
                          np.asarray(theirs.vertices)[np.asarray(theirs.faces)])


def test_faces_between_vertices_and_indices_written_as_floats(tmp_path):
    """Face numbers are read apart from vertex numbers (as integers when they all are):
    lines interleaved, `2.0` or `3e0` for an index, and a vertex after the faces."""
    plain = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"
    mixed = b"v 0 0 0\nv 1 0 0\n# c 9 9\nv 0 1 0\nf 1 2.0 3e0\nv 1 1 0\nf 2 -1 3\n"
    a = load_mesh_file(write(tmp_path, "a.obj", plain), "scene.yaml", 1)
    b = load_mesh_file(write(tmp_path, "b.obj", mixed), "scene.yaml", 1)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    assert a.faces.tolist() == [[0, 1, 2], [1, 3, 2]]


@pytest.mark.parametrize("text, message", [
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3.5\n", "line 4: a face corner is not an integer"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 x\nf 1 2 3\n", "line 3: not a number"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "line 4: a face needs at least 3 corners"),
    # the first bad line of the file, whether a face or a vertex line comes first
    (b"v 0 0 0\nv 1 0 0\nf 1 2 y\nv 0 1 x\nf 1 2 3\n", "line 3: not a number"),
    (b"v 0 0 0\nv 1 0 z\nf 1 2 y\nv 0 1 0\nf 1 2 3\n", "line 2: not a number"),
    (b"v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", "line 2: a vertex needs 3 coordinates"),
])
def test_malformed_obj_lines_are_named(tmp_path, text, message):
    with pytest.raises(UserError, match=message):
        load_mesh_file(write(tmp_path, "bad.obj", text), "scene.yaml", 1)
