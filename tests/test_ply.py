"""PLY read by numpy: valid variants accepted, malformed ASCII refused with one line, and
agreement with trimesh's reader where trimesh reads the file."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from conftest import MESHES

from cg4render.errors import UserError
from cg4render.geometry.mesh import load_mesh_file

SQUARE_AND_TRIANGLE = ([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]],
                       [[0, 1, 2, 3], [1, 4, 2]])
# the quad as two triangles, then the triangle: what any correct reader gives
EXPECTED = [[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]],
            [[1, 0, 0], [2, 0, 0], [1, 1, 0]]]


def header(fmt, n_vertices, n_faces, face_props="property list uchar int vertex_indices\n"):
    return (f"ply\nformat {fmt} 1.0\ncomment a test\nelement vertex {n_vertices}\n"
            "property float x\nproperty float y\nproperty float z\n"
            f"element face {n_faces}\n{face_props}end_header\n").encode()


def load(tmp_path, data: bytes):
    path = tmp_path / "m.ply"
    path.write_bytes(data)
    return load_mesh_file(str(path), "scene.yaml", 1)


def corners(m):
    return m.vertices[m.faces].tolist()


@pytest.mark.parametrize("order", ["<", ">"])
def test_binary_ply_mixing_triangles_and_quads(tmp_path, order):
    vertices, faces = SQUARE_AND_TRIANGLE
    fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
    body = b"".join(struct.pack(order + "3f", *v) for v in vertices)
    body += b"".join(struct.pack(order + f"B{len(f)}i", len(f), *f) for f in faces)
    assert corners(load(tmp_path, header(fmt, 5, 2) + body)) == EXPECTED


def test_binary_ply_with_a_list_beside_the_indices(tmp_path):
    vertices, faces = SQUARE_AND_TRIANGLE
    props = "property uchar flags\nproperty list uchar int vertex_indices\n" \
            "property list uchar float texcoord\n"
    body = b"".join(struct.pack("<3f", *v) for v in vertices)
    for f in faces:
        uv = [0.5] * (2 * len(f))
        body += struct.pack(f"<BB{len(f)}iB{len(uv)}f", 7, len(f), *f, len(uv), *uv)
    assert corners(load(tmp_path, header("binary_little_endian", 5, 2, props) + body)) == \
        EXPECTED


def test_ascii_ply_with_a_list_beside_the_indices(tmp_path):
    props = "property list uchar int vertex_indices\nproperty list uchar float texcoord\n"
    text = header("ascii", 5, 2, props) + b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n" \
        b"4 0 1 2 3 2 0.5 0.5\n3 1 4 2 0\n"
    assert corners(load(tmp_path, text)) == EXPECTED


VERTS = b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n"


@pytest.mark.parametrize("body, message", [
    (VERTS + b"4 0 1 2 3\n", "the header says 2 face lines, the file has 1"),
    (VERTS + b"4 0 1 2 3\n3 1 4\n", "line 17: a face line has fewer values"),
    (VERTS + b"4 0 1 2 3\n3 1 4 2.5\n", "not an integer"),
    (VERTS + b"4 0 1 2 3\n3 1 4 2 9\n", "line 17: face has 1 values more"),
    (VERTS[:-3] + b"\n4 0 1 2 3\n3 1 4 2\n", "line 15: a vertex line has fewer values"),
])
def test_malformed_ascii_ply_is_refused_naming_the_line(tmp_path, body, message):
    with pytest.raises(UserError, match=message):
        load(tmp_path, header("ascii", 5, 2) + body)


def test_truncated_binary_ply_with_mixed_faces_is_refused(tmp_path):
    vertices, faces = SQUARE_AND_TRIANGLE
    body = b"".join(struct.pack("<3f", *v) for v in vertices)
    body += b"".join(struct.pack(f"<B{len(f)}i", len(f), *f) for f in faces)
    with pytest.raises(UserError, match="truncated"):
        load(tmp_path, header("binary_little_endian", 5, 2) + body[:-3])


@pytest.mark.parametrize("encoding", ["binary", "ascii"])
def test_the_numpy_ply_reader_agrees_with_trimesh(tmp_path, encoding):
    """Oracle: the bunny written by trimesh (with normals) and read back by trimesh."""
    import trimesh

    m = trimesh.load(f"{MESHES}/bunny.obj", process=False, force="mesh")
    path = tmp_path / "bunny.ply"
    path.write_bytes(trimesh.exchange.ply.export_ply(m, encoding=encoding,
                                                     include_attributes=False))
    theirs = trimesh.load(str(path), process=False)
    ours = load_mesh_file(str(path), "scene.yaml", 1)
    assert np.array_equal(ours.faces, np.asarray(theirs.faces))
    assert np.allclose(ours.vertices, np.asarray(theirs.vertices), rtol=0, atol=1e-6)
