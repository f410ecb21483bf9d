"""The speed machinery changes the time, never the image.

Each fast path is checked against the plain path it replaces: streamed files against
whole-image writes, band size and thread count against one band on one thread, the
two-edge spans against the three-edge formulation, the per-vertex clip fast path
against clipping every triangle, the lexsort vertex groups against np.unique, the
numpy OBJ reader against trimesh, and row binning against a brute-force listing.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import MESHES, write_scene

import cg4render.pipeline.chunks as chunks
from cg4render.geometry.mesh import (
    apply_affine,
    coincident_groups,
    load_object_mesh,
    world_from_object,
)
from cg4render.geometry.objfast import read_obj_file
from cg4render.geometry.world import build_geometry
from cg4render.hsr.zbuffer import bands_of_rows
from cg4render.pipeline.clip import ClipTriangles, clip_triangles
from cg4render.pipeline.cull import front_facing
from cg4render.pipeline.raster import (
    GENERAL,
    IDENTITY,
    SWAP12,
    ScreenTriangles,
    bary_kinds,
    edge_table,
    first_centre_at_or_after,
    image_bands,
    rasterize_band,
    spans,
    to_screen,
)
from cg4render.pipeline.screen import camera_matrices, visible_screen_triangles
from cg4render.render import RenderOptions, Stats, render_scene, render_to_file, write_result
from cg4render.scene import load_scene

# the bunny in clay under every light kind, seen from close up (triangles cross the
# near plane) plus a floor plane that passes under the camera (clipped, guard band)
SCENE = """
image: {width: 203, height: 157, background: [0.1, 0.2, 0.3]}
camera: {eye: [0, 0.05, 0.16], look_at: [0, 0.1, 0], up: [0, 1, 0], fov: 60,
         near: 0.01, far: 10}
lights:
  - {type: ambient, color: [1, 1, 1]}
  - {type: directional, direction: [-1, -1, -1], color: [0.5, 0.5, 0.5]}
  - {type: point, position: [0.3, 0.4, 0.4], color: [0.3, 0.3, 0.3], attenuation: [1, 0, 0]}
  - {type: spot, position: [0, 0.6, 0.2], direction: [0, -1, -0.3], cutoff: 25,
     exponent: 8, color: [0.4, 0.4, 0.4]}
materials:
  clay: {color: [0.8, 0.5, 0.3], ka: 0.15, kd: 0.7, ks: 0.25, shininess: 32}
objects:
  - mesh: {meshes}/bunny.obj
    material: clay
    transform: {rotate: [0, 20, 0]}
  - primitive: plane
    size: 20
    transform: {translate: [0, 0.03, 0]}
"""


@pytest.fixture(scope="module")
def scene_path(tmp_path_factory):
    return write_scene(tmp_path_factory.mktemp("speed"), SCENE)


def render(scene_path, **kw):
    kw.setdefault("keep_buffers", True)
    return render_scene(load_scene(scene_path), RenderOptions(**kw))


def assert_same_image(a, b):
    for name in ("rgb", "alpha", "depth", "face", "obj"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert np.array_equal(x.view(np.uint8), y.view(np.uint8)), name


# ---------------------------------------------------------------------------------------
# Bands, threads and chunks do not change the image

def test_band_size_thread_count_and_chunks_do_not_change_the_image(scene_path, monkeypatch):
    one = render(scene_path, band_pixels=1 << 30, threads=1)
    assert 0.2 < one.alpha.mean() < 1.0            # the scene shows bunny and floor
    assert one.stats.counts["clipped triangles"] > 0
    monkeypatch.setattr(chunks, "CHUNK_ROWS", 97)  # many chunks even for small meshes
    for band_pixels, threads in [(1 << 30, 2), (4096, 1), (4096, 2), (999, 3)]:
        other = render(scene_path, band_pixels=band_pixels, threads=threads)
        assert len(image_bands(203, 157, band_pixels)) > 1 or band_pixels == 1 << 30
        assert_same_image(one, other)


def plain_visible_triangles(g, clip_from_world, eye, camera, width, height, cull, stats):
    """The oracle: cull, transform every vertex, clip every triangle (no fast path)."""
    face_id = np.arange(len(g.faces))
    if cull:
        face_id = face_id[front_facing(g.positions[g.faces], eye)]
    clip_v = apply_affine(clip_from_world, g.positions)                    # (v, 4)
    tris = ClipTriangles(clip_v[g.faces[face_id]], face_id,
                         np.broadcast_to(np.eye(3, dtype=clip_v.dtype),
                                         (len(face_id), 3, 3)).copy())
    return clip_triangles(tris, camera.near, camera.far, width, height, stats)


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_clip_fast_path_equals_clipping_every_triangle(scene_path, precision):
    """Unclipped triangles first, then the clipper's pieces: the plain path's order."""
    scene = load_scene(scene_path)
    dtype = np.dtype(precision)
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    g = build_geometry(scene, meshes, False, dtype)
    w, h = 203, 157
    camera, _, clip_from_world = camera_matrices(scene, g.positions, w, h)
    eye = np.asarray(camera.eye, dtype)
    for cull in (True, False):
        fast = visible_screen_triangles(g, clip_from_world, eye, camera, w, h, cull, Stats())
        plain = to_screen(plain_visible_triangles(g, clip_from_world, eye, camera, w, h, cull,
                                            Stats()), w, h)
        assert len(fast) == len(plain) > 1000
        for name in ("xy", "q", "z", "face", "bary"):
            assert np.array_equal(getattr(fast, name), getattr(plain, name)), name
        assert np.array_equal(fast.bary_kind, bary_kinds(plain.bary))
        kinds = set(fast.bary_kind.tolist())
        assert GENERAL in kinds and (SWAP12 in kinds or IDENTITY in kinds)


JOINED_SCENE = """
objects:
  - primitive: icosphere
    subdivisions: 2
    transform: {translate: [-1.2, 0.7, 0]}
  - primitive: torus
    transform: {scale: [-0.6, 0.6, 0.6], rotate: [60, 0, 20]}
  - primitive: cube
    transform: {scale: 0.8, rotate: [0, 35, 0], translate: [0.2, 0.4, -1.6]}
"""


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_joined_geometry_is_each_object_moved_and_offset(tmp_path, precision):
    """The joined mesh, worked out object by object: rows k of the positions are object
    k's vertices under its world matrix, its faces are its own rows plus the number of
    vertices before it (wound the other way under the torus's mirror), and the object
    indices and offsets say which rows are whose."""
    path = tmp_path / "joined.yaml"
    path.write_text(JOINED_SCENE)
    scene = load_scene(str(path))
    dtype = np.dtype(precision)
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    g = build_geometry(scene, meshes, True, dtype)
    v0 = f0 = 0
    for k, (obj, mesh) in enumerate(zip(scene.objects, meshes)):
        v1, f1 = v0 + len(mesh.vertices), f0 + len(mesh.faces)
        world = apply_affine(world_from_object(obj.transform), mesh.vertices.astype(dtype))
        assert g.positions.dtype == dtype
        assert np.array_equal(g.positions[v0:v1], world[:, :3])
        wound = mesh.faces[:, ::-1] if k == 1 else mesh.faces
        assert np.array_equal(g.faces[f0:f1], wound + v0)
        assert (g.face_object[f0:f1] == k).all() and (g.vertex_object[v0:v1] == k).all()
        assert g.object_face_start[k] == f0
        v0, f0 = v1, f1
    assert len(g.positions) == v0 and len(g.faces) == g.object_face_start[-1] == f0


def test_one_object_s_faces_are_its_mesh_s_rows_read_only(tmp_path):
    """One object, not mirrored: the joined faces are the mesh's own rows, not a copy,
    and a stage that wrote to them would fail at once instead of changing the mesh."""
    path = tmp_path / "one.yaml"
    path.write_text("objects:\n  - {primitive: icosphere, subdivisions: 2}\n")
    scene = load_scene(str(path))
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    g = build_geometry(scene, meshes, True, np.dtype("float64"))
    assert np.shares_memory(g.faces, meshes[0].faces)
    assert np.array_equal(g.faces, meshes[0].faces)
    with pytest.raises(ValueError):
        g.faces[0, 0] = 1
    assert meshes[0].faces.flags.writeable


# ---------------------------------------------------------------------------------------
# Streaming writes

@pytest.mark.parametrize("ext, kw", [(".png", {}), (".png", {"bit_depth": 16}),
                                     (".png", {"linear": True}), (".exr", {}),
                                     (".exr", {"precision": "float32"})])
def test_streamed_file_has_the_bytes_of_a_whole_image_write(scene_path, tmp_path, ext, kw):
    streamed = tmp_path / ("streamed" + ext)
    render_to_file(scene_path, str(streamed), RenderOptions(band_pixels=3000, **kw))
    options = RenderOptions(keep_buffers=ext == ".exr", **kw)
    whole = tmp_path / ("whole" + ext)
    write_result(str(whole), render_scene(load_scene(scene_path), options), options)
    assert streamed.read_bytes() == whole.read_bytes()
    assert sorted(os.listdir(tmp_path)) == sorted([streamed.name, whole.name])


def test_a_failed_streamed_render_leaves_no_file(scene_path, tmp_path, monkeypatch):
    import cg4render.io.bands as output

    calls = []

    def failing_commit(self, band, payload):
        calls.append(band)
        if len(calls) == 3:
            raise RuntimeError("disk on fire")
        return original(self, band, payload)

    original = output.ScanlineWriter.commit
    monkeypatch.setattr(output.ScanlineWriter, "commit", failing_commit)
    target = tmp_path / "out.png"
    with pytest.raises(RuntimeError, match="disk on fire"):
        render_to_file(scene_path, str(target), RenderOptions(band_pixels=2000))
    assert os.listdir(tmp_path) == []


# ---------------------------------------------------------------------------------------
# The raster: two-edge spans against the three-edge formulation

def three_edge_spans(screen, tri, row, width):
    """The plain formulation: every edge that spans the scanline bounds the span."""
    xy = screen.xy
    a, b = xy, np.roll(xy, -1, axis=1)
    down = b[..., 1] > a[..., 1]
    upper = np.where(down[..., None], a, b)
    lower = np.where(down[..., None], b, a)
    dy = lower[..., 1] - upper[..., 1]
    active = dy > 0
    slope = np.where(active, (lower[..., 0] - upper[..., 0]) / np.where(active, dy, 1), 0)
    yc = row.astype(xy.dtype) + 0.5
    lo = np.full(len(tri), 0, np.int64)
    hi = np.full(len(tri), width, np.int64)
    for e in range(3):
        py, qy = upper[tri, e, 1], lower[tri, e, 1]
        above, below = yc - py, qy - yc
        on = active[tri, e] & (above >= 0) & (below >= 0)
        x = np.where(above <= below, upper[tri, e, 0] + above * slope[tri, e],
                     lower[tri, e, 0] - below * slope[tri, e])
        k = first_centre_at_or_after(np.clip(x, -2.0, width + 2.0)).astype(np.int64)
        lo = np.where(on & ~down[tri, e], np.maximum(lo, k), lo)
        hi = np.where(on & down[tri, e], np.minimum(hi, k), hi)
    lo, hi = np.clip(lo, 0, width), np.clip(hi, 0, width)
    return lo, np.maximum(hi, lo)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_two_edge_spans_agree_with_three_edge_spans(dtype):
    rng = np.random.default_rng(5)
    n, width = 3000, 64
    xy = rng.uniform(-10, 74, size=(n, 3, 2))
    xy[: n // 4, 1, 1] = xy[: n // 4, 0, 1]              # flat tops / bottoms
    xy[n // 4: n // 2] = np.round(xy[n // 4: n // 2] * 2) / 2   # corners on centres
    xy = xy.astype(dtype)
    e1, e2 = xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]
    area = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1]
    xy = np.where((area < 0)[:, None, None], xy[:, [0, 2, 1]], xy)[area != 0]
    m = len(xy)
    screen = ScreenTriangles(xy, np.ones((m, 3), dtype), np.zeros((m, 3), dtype),
                             np.arange(m), np.broadcast_to(np.eye(3, dtype=dtype), (m, 3, 3)))
    edges = edge_table(screen)
    first, end = edges.row_top, edges.row_bottom
    tri = np.repeat(np.arange(m), np.maximum(end - first, 0))
    row = np.concatenate([np.arange(a, b) for a, b in zip(first, end) if b > a])
    assert len(row) > 10000
    lo, hi = spans(screen, edges, tri, row, width)
    lo3, hi3 = three_edge_spans(screen, tri, row, width)
    covered = hi3 > lo3
    assert covered.mean() > 0.3
    assert np.array_equal(np.where(covered, lo, 0), np.where(covered, lo3, 0))
    assert np.array_equal(hi - lo, hi3 - lo3)
    # and the band rasteriser emits exactly these spans, in (triangle, row, column) order
    band = image_bands(width, 80, 1 << 20)[0]
    frags = rasterize_band(screen, edges, np.arange(m), band)
    inside = (row >= 0) & (row < 80)
    assert len(frags.pixel) == int((hi3 - lo3)[inside].sum())
    keys = frags.tri * (80 * width) + frags.pixel
    assert np.all(np.diff(keys) > 0)


def test_bins_list_each_triangle_in_exactly_the_bands_it_covers():
    rng = np.random.default_rng(2)
    n, width, height = 2000, 50, 300
    xy = rng.uniform(-20, 320, size=(n, 3, 2))
    xy[..., 0] = rng.uniform(0, 50, size=(n, 3))
    screen = ScreenTriangles(xy, np.ones((n, 3)), np.zeros((n, 3)), np.arange(n),
                             np.broadcast_to(np.eye(3), (n, 3, 3)))
    edges = edge_table(screen)
    bands = image_bands(width, height, 7 * width)
    bins = bands_of_rows(edges, bands)
    for band in bands:
        expect = np.flatnonzero(np.clip(edges.row_bottom, band.y0, band.y1) >
                                 np.clip(edges.row_top, band.y0, band.y1))
        assert np.array_equal(bins[band.y0], expect)


# ---------------------------------------------------------------------------------------
# Vertex groups and the OBJ fast path

@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_coincident_groups_are_the_partition_of_unique(dtype):
    rng = np.random.default_rng(3)
    v = rng.integers(-3, 4, size=(5000, 3)).astype(dtype) * dtype(0.5)
    v[::7] = -0.0 * v[::7]                                # signed zeros
    _, inverse = np.unique(v, axis=0, return_inverse=True)
    group = coincident_groups(v)
    pairs = np.unique(np.stack([inverse.reshape(-1), group], axis=1), axis=0)
    assert len(pairs) == inverse.max() + 1 == group.max() + 1 < 400
    distinct = rng.normal(size=(3000, 3)).astype(dtype)
    assert np.array_equal(coincident_groups(distinct), np.arange(3000))


@pytest.mark.parametrize("name", ["bunny", "teapot", "armadillo"])
def test_numpy_obj_reader_gives_trimeshs_arrays(name):
    import trimesh

    path = os.path.join(MESHES, name + ".obj")
    vertices, faces, _ = read_obj_file(path)
    with open(path, "rb") as fh:
        ref = trimesh.load(fh, file_type="obj", process=False)
    assert np.array_equal(vertices.view(np.int64), np.asarray(ref.vertices).view(np.int64))
    assert np.array_equal(faces, np.asarray(ref.faces))


@pytest.mark.parametrize("text", [
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1 2 3\n",            # texture coordinates
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n",                # relative indices
    "v 0 0 0 1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",                 # a w coordinate
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/2 3/3\n",             # slashes
    "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n",           # CR line ends
    "o thing\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",          # other keywords
])
def test_numpy_obj_reader_agrees_with_trimesh_on_the_other_forms(tmp_path, text):
    import trimesh

    path = tmp_path / "m.obj"
    path.write_text(text)
    vertices, faces, _ = read_obj_file(str(path))
    ref = trimesh.load(str(path), process=False, force="mesh")
    assert np.array_equal(vertices[faces], np.asarray(ref.vertices)[np.asarray(ref.faces)])


def test_numpy_obj_reader_drops_unused_vertices_like_trimesh(tmp_path):
    path = tmp_path / "m.obj"
    path.write_text("# c\nv 9 9 9\nv 0 0 0\nv 1 0 0\n\nv 7 7 7\nv 0 1 0\nf 2 3 5\nf 5 3 2\n")
    vertices, faces, _ = read_obj_file(str(path))
    assert np.array_equal(vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    assert np.array_equal(faces, [[0, 1, 2], [2, 1, 0]])


def test_chunks_cover_the_range_in_order():
    assert chunks.chunk_bounds(10, 3, 1) == [(0, 3), (3, 6), (6, 10)]
    assert chunks.chunk_bounds(10, 4, 6) == [(0, 10)]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as pool:
        out = chunks.map_chunks(pool, 2, lambda a, b: list(range(a, b)), 1000, 10)
    assert sum(out, []) == list(range(1000)) and len(out) == 4
