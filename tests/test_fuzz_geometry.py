"""Fuzzers of the mesh readers' geometry: polygon faces (concave, collinear runs, any
starting corner, through an OBJ file) tile exactly the polygon; PLY files of random
meshes (ASCII, binary little and big endian, mixed face sizes, extra per-face and
per-vertex properties, several count and index types) read back as the same mesh as
the OBJ of it (the other reader)."""

from __future__ import annotations

import math
import struct

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_polygon import check_tiles, shoelace, star_polygons

from cg4render.geometry.mesh import load_mesh_file

FUZZ = settings(max_examples=40, deadline=None,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])


@st.composite
def polygons_with_collinear_runs(draw):
    """A star-shaped polygon with 0..3 extra corners on some of its edges: runs of
    collinear corners (ears of zero area that an ear clipper must get past)."""
    xy = draw(star_polygons())
    runs = draw(st.lists(st.integers(0, 3), min_size=len(xy), max_size=len(xy)))
    out = []
    for k, extra in enumerate(runs):
        a, b = xy[k], xy[(k + 1) % len(xy)]
        out.append(a)
        out += [a + (b - a) * (j + 1) / (extra + 1) for j in range(extra)]
    return np.array(out)


@settings(FUZZ, max_examples=15)         # every rotation of up to 96 corners each
@given(polygons_with_collinear_runs())
def test_polygons_with_collinear_runs_are_tiled_from_every_corner(xy):
    check_tiles(xy)


def unsigned_area(mesh) -> float:
    c = mesh.vertices[mesh.faces].astype(np.float64)
    return float(0.5 * np.linalg.norm(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]),
                                      axis=1).sum())


@FUZZ
@given(polygons_with_collinear_runs(), st.integers(0, 1000))
def test_an_obj_polygon_face_covers_the_polygon_from_any_corner(tmp_path, xy, start):
    """The face line starts at any corner; the triangles' areas sum to the polygon's
    (so they neither overlap nor fill a notch) and all face the polygon's way."""
    k = len(xy)
    order = np.roll(np.arange(k), -(start % k))
    path = tmp_path / "poly.obj"
    path.write_text("".join(f"v {x!r} {y!r} 0\n" for x, y in xy.tolist())
                    + "f " + " ".join(str(i + 1) for i in order) + "\n")
    mesh = load_mesh_file(str(path), "scene.yaml", 1)
    c = mesh.vertices[mesh.faces].astype(np.float64)
    nz = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])[:, 2]
    assert np.all(nz > -1e-9)
    assert math.isclose(unsigned_area(mesh), shoelace(xy), rel_tol=1e-5)


# ---------------------------------------------------------------------------------------
# PLY variants

@st.composite
def polygon_meshes(draw):
    """Vertices (v, 3) and faces: convex polygons of 3..6 corners (regular, jittered in
    radius only, so convex) on random planes, each with its own corners."""
    n = draw(st.integers(1, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    vertices, faces = [], []
    for _ in range(n):
        k = int(rng.integers(3, 7))
        angle = np.arange(k) * 2 * np.pi / k
        radius = rng.uniform(0.9, 1.1) * np.ones(k)
        local = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.zeros(k)])
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        corners = local @ q.T + rng.uniform(-5, 5, 3)
        faces.append(list(range(len(vertices), len(vertices) + k)))
        vertices += corners.tolist()
    return np.array(vertices, np.float32), faces


def obj_text(vertices, faces) -> str:
    return "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in vertices.tolist()) + \
        "".join("f " + " ".join(str(i + 1) for i in f) + "\n" for f in faces)


PLY_BINARY = {"binary_little_endian": "<", "binary_big_endian": ">"}
STRUCT = {"uchar": "B", "ushort": "H", "int": "i", "uint": "I", "float": "f", "double": "d"}


def ply_bytes(vertices, faces, fmt: str, count_type: str, index_type: str,
              extra_before: bool, extra_list: bool, vertex_extra: bool) -> bytes:
    """A PLY of the mesh: vertex x, y, z (and a `quality` double when vertex_extra);
    face: an optional uchar `flags` before the indices, the `vertex_indices` list of
    `count_type` lengths and `index_type` indices, an optional `texcoord` float list."""
    head = [f"ply\nformat {fmt} 1.0\ncomment fuzz\nelement vertex {len(vertices)}\n",
            "property float x\nproperty float y\nproperty float z\n"]
    if vertex_extra:
        head.append("property double quality\n")
    head.append(f"element face {len(faces)}\n")
    if extra_before:
        head.append("property uchar flags\n")
    head.append(f"property list {count_type} {index_type} vertex_indices\n")
    if extra_list:
        head.append("property list uchar float texcoord\n")
    head.append("end_header\n")
    data = "".join(head).encode()
    if fmt == "ascii":
        lines = [" ".join([repr(float(c)) for c in v] + (["0.5"] if vertex_extra else []))
                 for v in vertices.astype(np.float64)]
        for k, f in enumerate(faces):
            words = ([str(k % 7)] if extra_before else []) + [str(len(f))] + \
                [str(i) for i in f] + (["2", "0.25", "0.75"] if extra_list else [])
            lines.append(" ".join(words))
        return data + ("\n".join(lines) + "\n").encode()
    bo = PLY_BINARY[fmt]
    out = [data]
    for v in vertices:
        out.append(struct.pack(f"{bo}fff", *v.tolist()))
        if vertex_extra:
            out.append(struct.pack(f"{bo}d", 0.5))
    for k, f in enumerate(faces):
        if extra_before:
            out.append(struct.pack("B", k % 7))
        out.append(struct.pack(f"{bo}{STRUCT[count_type]}", len(f)))
        out.append(struct.pack(f"{bo}{len(f)}{STRUCT[index_type]}", *f))
        if extra_list:
            out.append(struct.pack(f"{bo}B2f", 2, 0.25, 0.75))
    return b"".join(out)


@FUZZ
@given(polygon_meshes(), st.sampled_from(["ascii", *PLY_BINARY]),
       st.sampled_from(["uchar", "ushort", "int"]), st.sampled_from(["int", "uint"]),
       st.booleans(), st.booleans(), st.booleans())
def test_ply_variants_read_as_the_obj_of_the_same_mesh(tmp_path, mesh, fmt, count_type,
                                                       index_type, extra_before, extra_list,
                                                       vertex_extra):
    vertices, faces = mesh
    obj = tmp_path / "m.obj"
    obj.write_text(obj_text(vertices, faces))
    ply = tmp_path / "m.ply"
    ply.write_bytes(ply_bytes(vertices, faces, fmt, count_type, index_type, extra_before,
                              extra_list, vertex_extra))
    want = load_mesh_file(str(obj), "scene.yaml", 1)
    got = load_mesh_file(str(ply), "scene.yaml", 1)
    assert len(got.faces) == sum(len(f) - 2 for f in faces)
    np.testing.assert_array_equal(got.vertices[got.faces], want.vertices[want.faces])
