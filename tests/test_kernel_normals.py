"""The compiled kernels `normals` and `mesh` against their numpy stages: the same arrays.

Face normals, crease-angle vertex normals (with their vertex splits), the back-face test
and the signed volume are computed both ways (CG4RENDER_KERNELS=numpy is the reference)
on the repository's meshes and primitives, on meshes built to break the common case
(open, non-manifold, inconsistently wound, unwelded, degenerate, a fan of thousands of
faces, extreme scales) and on random meshes, in float32 and float64, and must agree to
the bit, dtype included; whole renders must give the same bytes.
"""

from __future__ import annotations

import glob
import os
import types

import numpy as np
import pytest
from conftest import SCENES
from hypothesis import given, settings
from hypothesis import strategies as st

from cg4render.geometry.mesh import (
    affine_points_into,
    apply_affine,
    coincident_groups,
    coordinate_bits,
    inside_out,
    load_mesh_file,
    mesh_face_normals,
    points_box,
    position_hash,
    signed_volume,
)
from cg4render.geometry.normals import crease_normals
from cg4render.geometry.primitives import make_primitive
from cg4render.kernels import KERNELS_ENV, kernel, kernels_mode
from cg4render.pipeline.camera import frame_bounding_sphere, lookat, perspective
from cg4render.pipeline.clip import clip_planes, inside_planes
from cg4render.pipeline.screen import front_faces
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene
from cg4render.scene.model import PRIMITIVES

DTYPES = (np.float64, np.float32)
ANGLES = (0.0, 30.0, 180.0)


def test_the_kernels_are_built():
    """CI tests the compiled path, not the numpy one twice."""
    if kernels_mode() == "numpy":
        pytest.skip(f"{KERNELS_ENV}=numpy")
    assert kernel("normals") is not None and kernel("mesh") is not None


def both_ways(monkeypatch, compute):
    """compute() on the numpy path, then on the compiled one."""
    monkeypatch.setenv(KERNELS_ENV, "numpy")
    reference = compute()
    monkeypatch.setenv(KERNELS_ENV, "compiled")
    return reference, compute()


def assert_same(a, b):
    """The same array, to the bit and the dtype (NaN where NaN)."""
    assert a.dtype == b.dtype and a.shape == b.shape
    assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


def check_mesh(monkeypatch, vertices, faces, dtype=np.float64, angles=ANGLES):
    """Face normals and crease normals of one mesh agree both ways, at every angle."""
    v = np.ascontiguousarray(vertices, dtype)
    f = np.ascontiguousarray(faces, np.int64)
    fn_ref, fn = both_ways(monkeypatch, lambda: mesh_face_normals(v, f))
    assert_same(fn_ref, fn)
    for angle in angles:
        ref, got = both_ways(monkeypatch, lambda a=angle: crease_normals(v, f, fn, a))
        for name in ("normals", "corners", "vertex"):
            assert_same(getattr(ref, name), getattr(got, name))
        assert (ref.corners is f) == (got.corners is f)    # "nothing split" said alike


def check_faces(monkeypatch, vertices, faces, dtype=np.float64):
    """The back-face test from several eyes and the signed volume agree both ways."""
    v = np.ascontiguousarray(vertices, dtype)
    g = types.SimpleNamespace(positions=v, faces=np.ascontiguousarray(faces, np.int64))
    centre = v.mean(axis=0) if len(v) else np.zeros(3, dtype)
    for eye in (centre + 5.0, centre, centre - [0.0, 0.0, 3.0]):
        ref, got = both_ways(monkeypatch, lambda e=eye: front_faces(g, np.asarray(e, dtype)))
        assert_same(ref, got)
    ref, got = both_ways(monkeypatch, lambda: signed_volume(vertices, faces))
    assert ref == got or (np.isnan(ref) and np.isnan(got))


def repository_meshes():
    """(name, path) of every mesh file kept under scenes/ (not the stress scenes'
    generated ones, which their render covers), and (name, None) of every primitive."""
    paths = sorted(p for p in glob.glob(os.path.join(SCENES, "**", "*.obj"), recursive=True)
                   + glob.glob(os.path.join(SCENES, "**", "*.ply"), recursive=True)
                   if os.sep + "generated" + os.sep not in p)
    found = [(os.path.relpath(p, SCENES), p) for p in paths]
    return found + [(name, None) for name in PRIMITIVES]


@pytest.mark.parametrize("name, path", repository_meshes(), ids=lambda x: x)
def test_repository_meshes_agree(monkeypatch, name, path):
    mesh = load_mesh_file(path, path, None) if path else make_primitive(name, PRIMITIVES[name])
    for dtype in DTYPES:
        check_mesh(monkeypatch, mesh.vertices, mesh.faces, dtype)
        check_faces(monkeypatch, mesh.vertices, mesh.faces, dtype)
    ref, got = both_ways(monkeypatch, lambda: inside_out(mesh))
    assert ref == got


def icosphere(subdivisions=2):
    m = make_primitive("icosphere", {"subdivisions": subdivisions, "radius": 1.0})
    return m.vertices, m.faces


def fin():
    """Four faces on one edge (0, 1): a non-manifold edge, two of them wound against."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1],
                  [0.5, 0, -1]], float)
    f = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [0, 1, 5]])
    return v, f


def special_meshes():
    """Meshes outside the closed, consistently wound, welded common case."""
    v, f = icosphere()
    flipped = f.copy()
    flipped[::7] = flipped[::7, ::-1]                        # inconsistent winding
    unwelded_v = v[f].reshape(-1, 3)                         # every corner its own vertex
    unwelded_f = np.arange(len(unwelded_v)).reshape(-1, 3)
    n = 4096                                                 # a fan of n faces around 0
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    fan_v = np.vstack([[0, 0, 0], np.stack([np.cos(t), np.sin(t), 0.3 * np.sin(5 * t)], 1)])
    fan_f = np.stack([np.zeros(n, int), 1 + np.arange(n), 1 + (np.arange(n) + 1) % n], 1)
    degenerate_f = np.vstack([f, [[0, 0, 1], [2, 2, 2], [3, 4, 3]]])     # collapsed edges
    line_v = np.vstack([v, [[0, 0, 0], [1, 1, 1], [2, 2, 2]]])           # collinear face
    line_f = np.vstack([f, [[len(v), len(v) + 1, len(v) + 2]]])
    unused_v = np.vstack([v, [[5.0, 5.0, 5.0]]])                         # a vertex of no face
    # fans of 16 and 17 faces (32 and 34 edge ends at the centre, either side of the
    # kernel's table of ends), with doubled faces (edges of three and four faces),
    # faces wound against the rest, and sharp folds
    fans = {}
    for m in (16, 17):
        t = np.linspace(0, 2 * np.pi, m, endpoint=False)
        ring = np.stack([np.cos(t), np.sin(t), 0.8 * (np.arange(m) % 3 == 0)], 1)
        ring_f = np.stack([np.zeros(m, int), 1 + np.arange(m), 1 + (np.arange(m) + 1) % m], 1)
        ring_f = np.vstack([ring_f, ring_f[[2, 5]], ring_f[[9]][:, ::-1]])
        ring_f[7] = ring_f[7, ::-1]
        fans[f"fan of {m}"] = (np.vstack([[0, 0, 0], ring]), ring_f)
    return {
        "open": (v, f[: len(f) // 2]),
        "non-manifold": fin(),
        "inconsistent winding": (v, flipped),
        "coincident vertices": (unwelded_v, unwelded_f),
        "fan of 4096": (fan_v, fan_f),
        **fans,
        "degenerate faces": (v, degenerate_f),
        "collinear face": (line_v, line_f),
        "unused vertex": (unused_v, f),
        "one face": (v, f[:1]),
        "empty": (v[:0], f[:0]),
    }


@pytest.mark.parametrize("name", list(special_meshes()))
@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_meshes_outside_the_common_case_agree(monkeypatch, name, dtype):
    vertices, faces = special_meshes()[name]
    check_mesh(monkeypatch, vertices, faces, dtype, angles=(0.0, 30.0, 89.0, 180.0))
    check_faces(monkeypatch, vertices, faces, dtype)


@pytest.mark.parametrize("scale", [1e-300, 1e-30, 1e-9, 1.0, 1e9, 1e30, 1e300])
@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_extreme_scales_agree(monkeypatch, scale, dtype):
    """Edges whose binade scaling leaves the fast path (subnormal or near-overflow
    components, inf and NaN where the dtype cannot hold the mesh) give numpy's bits."""
    vertices, faces = icosphere(1)
    with np.errstate(all="ignore"):
        v = (vertices * scale + [scale, 0.0, 0.0]).astype(dtype)
        check_mesh(monkeypatch, v, faces, dtype, angles=(30.0,))
        check_faces(monkeypatch, v, faces, dtype)


def test_subnormal_and_non_finite_edges_agree(monkeypatch):
    v = np.array([[0, 0, 0], [4e-320, 0, 0], [0, 3e-321, 0], [np.inf, 0, 0], [0, np.nan, 0],
                  [1e308, 0, 0], [-1e308, 1e308, 0]], float)
    f = np.array([[0, 1, 2], [0, 1, 3], [0, 4, 2], [0, 5, 6], [3, 4, 5], [1, 2, 6]])
    with np.errstate(all="ignore"):
        for dtype in DTYPES:
            ref, got = both_ways(monkeypatch,
                                 lambda d=dtype: mesh_face_normals(v.astype(d), f))
            assert_same(ref, got)


def edges_of_every_binade(dtype, n=4000, seed=3):
    """(2n + 1, 3) vertices and (n, 3) faces (0, b, c) whose edges b, c have components
    of random sign and mantissa in every binade of the dtype: zeros of either sign,
    subnormals, the least and the largest normals, inf and NaN; per edge, the largest
    component's exponent anywhere (binade_factor's power of two, or frexp's rows)."""
    info = np.finfo(dtype)
    rng = np.random.default_rng(seed)
    low, high = info.minexp - info.nmant - 1, info.maxexp
    exponent = rng.integers(low, high + 1, size=(2 * n, 3))
    # one edge in four has all three components within a few binades of each other
    near = rng.random(2 * n) < 0.25
    exponent[near] = exponent[near, :1] - rng.integers(0, 4, size=(near.sum(), 3))
    with np.errstate(all="ignore"):
        values = (rng.random((2 * n, 3)) + 0.5) * np.ldexp(1.0, np.maximum(exponent, -1074))
        values *= rng.choice([-1.0, 1.0], size=(2 * n, 3))
        values = values.astype(dtype)
    special = rng.random((2 * n, 3))
    values[special < 0.04] = 0.0
    values[(special >= 0.04) & (special < 0.06)] = -0.0
    values[(special >= 0.06) & (special < 0.07)] = np.inf
    values[(special >= 0.07) & (special < 0.08)] = np.nan
    values[(special >= 0.08) & (special < 0.1)] = info.max
    values[(special >= 0.1) & (special < 0.12)] = info.tiny
    vertices = np.vstack([np.zeros((1, 3), dtype), values])
    faces = np.stack([np.zeros(n, np.int64), 1 + np.arange(n), 1 + n + np.arange(n)], 1)
    return vertices, faces


def nearly_collinear_faces(dtype, n=2000, seed=4):
    """Faces (a, a + e, a + t e + d) with d a tiny offset across the edge, so that
    |e1 x e2| falls on either side of DEGENERATE_SIN_ULPS eps |e1| |e2|."""
    rng = np.random.default_rng(seed)
    eps = np.finfo(dtype).eps
    a = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-3, 4, size=(n, 1))
    e = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-3, 4, size=(n, 1))
    t = rng.random((n, 1)) * 2.0
    d = rng.normal(size=(n, 3)) * np.linalg.norm(e, axis=1, keepdims=True)
    d *= eps * rng.choice([0.0, 1.0, 2.0, 4.0, 6.0, 16.0, 1e3], size=(n, 1))
    vertices = np.concatenate([a, a + e, a + t * e + d], axis=1).reshape(-1, 3)
    return vertices.astype(dtype), np.arange(3 * n, dtype=np.int64).reshape(-1, 3)


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_face_normals_of_edges_in_every_binade_agree(monkeypatch, dtype):
    """The binade scaling from the exponent bits, frexp's rows (zero, subnormal, inf,
    NaN, the top binades), and the test against collinearity without the two roots,
    against numpy's face_normals, bit for bit."""
    with np.errstate(all="ignore"):
        for vertices, faces in (edges_of_every_binade(dtype), nearly_collinear_faces(dtype)):
            ref, got = both_ways(monkeypatch,
                                 lambda v=vertices, f=faces: mesh_face_normals(v, f))
            assert_same(ref, got)
            kept = np.any(ref != 0, axis=1)
            assert 0.05 < kept.mean() < 0.95        # both outcomes of the test occur


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_position_hashes_and_coincident_groups_agree(monkeypatch, dtype):
    """The compiled hash of the coordinate bits is position_hash's (negative float32
    coordinates sign-extended, -0.0 as +0.0, NaN and inf), and the groups of positions
    with repeats (zeros of either sign, NaN rows, which equal nothing) and without are
    the same arrays both ways."""
    rng = np.random.default_rng(5)
    with np.errstate(all="ignore"):
        v = (rng.normal(size=(3000, 3)) * 10.0 ** rng.integers(-40, 40, size=(3000, 1)))
        v = v.astype(dtype)
    v[::17] = -v[::17]
    v[5::23, 1] = -0.0
    v[7::31, 2] = 0.0
    v[11::97] = [np.nan, 1.0, 2.0]            # NaN rows of one bit pattern: one group
    v[13::89, 0] = np.inf
    hashes = np.empty(len(v), np.uint64)
    kernel("normals").position_hashes(v, hashes)
    assert np.array_equal(hashes, position_hash(coordinate_bits(v).astype(np.uint64)))
    signed = v.copy()
    signed[::2] *= -1.0                       # the same positions, zeros' signs flipped
    signed[::2][signed[::2] != 0] *= -1.0
    repeated = np.vstack([v, v[::-3], signed])
    groups = {}
    distinct = rng.normal(size=(2000, 3)).astype(dtype)
    for name, points in (("distinct", distinct), ("special", v), ("repeated", repeated),
                         ("one", v[:1]), ("none", v[:0])):
        ref, groups[name] = both_ways(monkeypatch, lambda p=points: coincident_groups(p))
        assert_same(ref, groups[name])
    assert np.array_equal(groups["distinct"], np.arange(len(distinct)))
    assert groups["repeated"].max() + 1 < len(repeated)


@st.composite
def random_meshes(draw):
    """Small meshes on a coarse grid: coincident vertices, shared and non-manifold edges,
    collapsed and zero-area faces, random winding."""
    n_vertices = draw(st.integers(1, 12))
    grid = draw(st.lists(st.tuples(*[st.integers(-2, 2)] * 3), min_size=n_vertices,
                         max_size=n_vertices))
    n_faces = draw(st.integers(1, 24))      # a mesh of no faces is refused at load
    faces = draw(st.lists(st.tuples(*[st.integers(0, n_vertices - 1)] * 3),
                          min_size=n_faces, max_size=n_faces))
    return (np.array(grid, float).reshape(-1, 3) * 0.5,
            np.array(faces, np.int64).reshape(-1, 3))


@settings(max_examples=150, deadline=None)
@given(mesh=random_meshes(), angle=st.sampled_from([0.0, 30.0, 45.0, 90.0, 180.0]),
       dtype=st.sampled_from(DTYPES))
def test_random_meshes_agree(mesh, angle, dtype):
    with pytest.MonkeyPatch.context() as monkeypatch:
        check_mesh(monkeypatch, *mesh, dtype, angles=(angle,))
        check_faces(monkeypatch, *mesh, dtype)


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_affine_maps_and_the_framing_sphere_agree(monkeypatch, dtype):
    """World and clip transforms of a mesh (and of NaN, inf and huge points), their clip
    test, bounding boxes and the automatic camera framing them give numpy's bits."""
    vertices, _ = icosphere(3)
    rng = np.random.default_rng(7)
    with np.errstate(over="ignore"):     # 1e300 is inf in float32
        points = np.vstack([vertices * 3.7 + [1e3, -2.0, 0.5], rng.normal(size=(50, 3)) * 1e5,
                            [[np.nan, 0, 0], [np.inf, 1, 2], [1e300, -1e300, 0]]]).astype(dtype)
    world = np.array([[0.3, -1.2, 0.5, 4.0], [0.9, 0.1, -0.7, -3.0], [0.2, 0.8, 1.1, 0.25],
                      [0, 0, 0, 1]])
    clip = perspective(40.0, 1.5, 0.1, 100.0) @ lookat((3, 2, 5), (0, 0, 0), (0, 1, 0))
    planes = clip_planes(0.1, 100.0, 64, 48)
    with np.errstate(all="ignore"):
        for m in (world, clip):
            ref, got = both_ways(monkeypatch, lambda m=m: apply_affine(m, points))
            assert_same(ref, got)
            ref, got = both_ways(monkeypatch, lambda c=got: inside_planes(c, planes))
            assert_same(ref, got)
    # the world positions written straight into a slice of the joined array: the bits of
    # apply_affine's first three columns, on both paths
    for path in ("numpy", "compiled"):
        monkeypatch.setenv(KERNELS_ENV, path)
        joined = np.full((len(points) + 4, 3), -7.0, dtype)
        with np.errstate(all="ignore"):
            affine_points_into(world, points, joined[2:-2])
            assert_same(apply_affine(world, points)[:, :3], joined[2:-2])
        assert (joined[:2] == -7).all() and (joined[-2:] == -7).all()
    # boxes: without zeros (the kernel's answer), with zeros of either sign and NaN
    # (numpy's own), and the framing sphere around them
    for part in (vertices * 3.7 + [1e3, -2.0, 0.5], rng.normal(size=(1000, 3)), vertices,
                 np.vstack([vertices, [[-0.0, 0.0, -0.0]]]), points, points[::-1],
                 np.vstack([[[1.0, np.nan, 2.0]], vertices + 5.0])):
        part = part.astype(dtype)
        ref, got = both_ways(monkeypatch, lambda p=part: points_box(p))
        assert_same(ref, got)
        if np.isfinite(part).all():
            ref, got = both_ways(monkeypatch,
                                 lambda p=part: frame_bounding_sphere(p.astype(float), 64, 48))
            assert ref == got


def scene_files():
    return sorted(glob.glob(os.path.join(SCENES, "*.yaml")) +
                  glob.glob(os.path.join(SCENES, "stress", "*.yaml")))


@pytest.mark.parametrize("path", scene_files(), ids=os.path.basename)
def test_renders_give_the_same_bytes(monkeypatch, path):
    """Every scene, small, in both precisions, culled and not: the same images."""
    scene = load_scene(path)
    for precision, cull, shade in (("float64", True, "phong"), ("float32", False, "gouraud")):
        options = RenderOptions(width=96, height=72, precision=precision, cull=cull,
                                shade=shade, threads=1)
        results = []
        for mode in ("numpy", "compiled"):
            monkeypatch.setenv(KERNELS_ENV, mode)
            try:
                results.append(render_scene(scene, options))
            except Exception as error:   # a scene refused: refused alike on both paths
                results.append(type(error))
        ref, got = results
        if isinstance(ref, type):
            assert ref is got
            continue
        assert_same(ref.rgb, got.rgb)
        assert_same(ref.face, got.face)
        assert ref.stats.warnings == got.stats.warnings
