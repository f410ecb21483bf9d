"""The compiled kernel `front` against the numpy front end: the same screen triangles.

`visible_screen_triangles` (the clip-space transform, clip test and projection of every
vertex, then per face the corner gathers, the unclipped test, the signed area and the
rewinding) runs both ways (CG4RENDER_KERNELS=numpy is the reference) on the repository's
scenes and the stress scenes, on random meshes seen from random eyes (triangles behind
the camera, across the near plane, outside the frustum), on degenerate and sliver
triangles and at extreme scales, culling on and off, in float32 and float64, on one and
two threads; every array of the ScreenTriangles, the clipper's pieces and the counts must
agree to the bit, dtype included, and whole renders must give the same bytes.
"""

from __future__ import annotations

import glob
import os
import types
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from conftest import SCENES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_kernel_normals import both_ways

from cg4render.geometry.mesh import load_object_mesh, recentred, vertex_boxes
from cg4render.geometry.primitives import make_primitive
from cg4render.kernels import KERNELS_ENV, kernel, kernels_mode
from cg4render.pipeline.camera import lookat, perspective
from cg4render.pipeline.raster import GENERAL, IDENTITY, SWAP12, bary_kinds
from cg4render.pipeline.screen import front_faces, scene_to_screen, visible_screen_triangles
from cg4render.render import RenderOptions, Stats, render_scene
from cg4render.scene import load_scene
from cg4render.tools.stress import sliver_slab

DTYPES = (np.float64, np.float32)
FIELDS = ("xy", "q", "z", "face", "bary", "bary_kind")


def test_the_kernel_is_built():
    """CI tests the compiled path, not the numpy one twice."""
    if kernels_mode() == "numpy":
        pytest.skip(f"{KERNELS_ENV}=numpy")
    assert kernel("front") is not None


def assert_same_screen(ref, got):
    """Every array of two ScreenTriangles equal, to the bit and the dtype."""
    assert len(ref) == len(got)
    for name in FIELDS:
        a, b = getattr(ref, name), getattr(got, name)
        assert a.dtype == b.dtype and a.shape == b.shape, name
        assert np.array_equal(a, b), name
    assert np.array_equal(got.bary_kind, bary_kinds(got.bary))


def front_end(g, clip_from_world, eye, camera, width, height, cull, workers=1, front=None):
    """(ScreenTriangles, counts) of visible_screen_triangles on `workers` threads."""
    stats = Stats()
    with ThreadPoolExecutor(max_workers=workers) as pool:
        screen = visible_screen_triangles(g, clip_from_world, eye, camera, width, height,
                                          cull, stats, front, pool, workers)
    return screen, stats.counts


def check_view(monkeypatch, vertices, faces, eye, look_at, near=0.1, far=100.0, fov=60.0,
               width=97, height=61, dtype=np.float64, workers=(1, 2)):
    """The front end of one mesh seen from `eye` agrees both ways, culling on and off,
    with the front faces given or computed, on every thread count. Returns the numpy
    path's screen triangles (culling off)."""
    g = types.SimpleNamespace(positions=np.ascontiguousarray(vertices, dtype),
                              faces=np.ascontiguousarray(faces, np.int64))
    camera = types.SimpleNamespace(near=near, far=far)
    up = (0.0, 1.0, 0.0) if abs(np.subtract(look_at, eye)[[0, 2]]).max() > 0 else (1, 0, 0)
    clip_from_world = perspective(fov, width / height, near, far) @ lookat(eye, look_at, up)
    view = np.asarray(eye, dtype)
    with np.errstate(all="ignore"):
        for cull in (True, False):
            for n in workers:
                for given_front in (False, True) if cull else (False,):
                    def run(n=n, cull=cull, given_front=given_front):
                        front = front_faces(g, view) if given_front else None
                        return front_end(g, clip_from_world, view, camera, width, height,
                                         cull, n, front)
                    (ref, ref_counts), (got, got_counts) = both_ways(monkeypatch, run)
                    assert_same_screen(ref, got)
                    assert ref_counts == got_counts
    return ref


def scene_paths():
    """Every scene of the repository and of the stress suite whose meshes are at hand
    (the stress suite's generated meshes are made by its own run)."""
    paths = sorted(glob.glob(os.path.join(SCENES, "*.yaml"))
                   + glob.glob(os.path.join(SCENES, "stress", "*.yaml")))
    return [p for p in paths if not any("generated" in line and ".ply" in line
                                        for line in open(p))]


@pytest.mark.parametrize("path", scene_paths(), ids=lambda p: os.path.relpath(p, SCENES))
def test_scenes_agree(monkeypatch, path):
    """scene_to_screen of every scene (its own camera, glass kept two-sided), both ways."""
    scene = load_scene(path)
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    scene = recentred(scene, meshes, vertex_boxes(meshes))
    width, height = min(scene.image.width, 320), min(scene.image.height, 240)
    for dtype in DTYPES:
        for cull in (True, False):
            def run(dtype=dtype, cull=cull):
                stats = Stats()
                with ThreadPoolExecutor(max_workers=2) as pool:
                    seen = scene_to_screen(scene, meshes, width, height, np.dtype(dtype),
                                           cull, stats=stats, pool=pool, workers=2)
                return seen, stats.counts
            with np.errstate(all="ignore"):
                (ref, ref_counts), (got, got_counts) = both_ways(monkeypatch, run)
            assert_same_screen(ref.screen, got.screen)
            assert ref_counts == got_counts
            for name in ("kt", "lit_behind"):
                a, b = getattr(ref, name), getattr(got, name)
                assert (a is None) == (b is None) and (a is None or np.array_equal(a, b))


def sphere(subdivisions=3):
    m = make_primitive("icosphere", {"subdivisions": subdivisions, "radius": 1.0})
    return m.vertices, m.faces


# eyes and targets: outside the sphere looking at it, inside it (every face crosses or is
# behind), on its surface (faces through the eye), beside it (most outside the frustum)
VIEWS = {
    "outside": ((0.3, 0.4, 3.0), (0.0, 0.0, 0.0)),
    "inside": ((0.1, -0.2, 0.3), (1.0, 0.3, -2.0)),
    "on the surface": ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0)),
    "beside": ((2.5, 0.0, 1.0), (4.0, 0.5, 0.0)),
    "grazing": ((0.0, 1.02, 1.02), (0.0, 0.0, -1.0)),
}


@pytest.mark.parametrize("view", list(VIEWS))
@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_views_agree(monkeypatch, view, dtype):
    """Triangles behind the eye, across the near plane and outside the frustum (the
    clipper's input) and inside it (the kernel's), split where numpy splits them."""
    vertices, faces = sphere(4)
    eye, look_at = VIEWS[view]
    ref = check_view(monkeypatch, vertices, faces, eye, look_at, near=0.05, dtype=dtype)
    if view == "outside":       # the common case: every triangle unclipped, both windings
        assert set(ref.bary_kind.tolist()) == {IDENTITY, SWAP12}
    if view == "inside":
        assert GENERAL in set(ref.bary_kind.tolist())


def degenerate_mesh():
    """Slivers (aspect 1e6), collapsed and collinear faces, a face through one vertex
    thrice, a face edge-on to the eye and coincident vertices."""
    v, f = sphere(2)
    extra_v = np.array([[0, 0, 1.5], [1e-6, 0, 1.5], [0, 1, 1.5],         # sliver
                        [0.2, 0.2, 1.2], [0.4, 0.4, 1.2], [0.6, 0.6, 1.2],  # collinear
                        [0.5, -0.5, 1.1], [0.5, -0.5, 1.1],                 # coincident
                        [0, -0.5, 0.5], [0, -0.3, 0.9]])                    # edge-on
    n = len(v)
    extra_f = np.array([[0, 1, 2], [2, 1, 0], [3, 4, 5], [6, 7, 0], [6, 6, 6],
                        [8, 9, 2], [0, 0, 1]]) + n
    return np.vstack([v, extra_v]), np.vstack([f, extra_f])


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_degenerate_and_sliver_triangles_agree(monkeypatch, dtype):
    vertices, faces = degenerate_mesh()
    check_view(monkeypatch, vertices, faces, (0.0, 0.0, 4.0), (0.0, 0.0, 0.0), dtype=dtype)
    check_view(monkeypatch, vertices, faces, (0.0, 0.0, 4.0), (0.0, 0.0, 0.0), dtype=dtype,
               width=4000, height=3)            # sub-pixel heights: zero areas on screen


@pytest.mark.parametrize("scale", [1e-300, 1e-30, 1e-6, 1.0, 1e6, 1e30, 1e300])
@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_extreme_scales_agree(monkeypatch, scale, dtype):
    """Huge and tiny coordinates (and the camera with them): overflow to inf and NaN,
    underflow to zero area, where the dtype cannot hold them, as numpy gives them."""
    vertices, faces = sphere(2)
    with np.errstate(all="ignore"):
        check_view(monkeypatch, vertices * scale, faces, (0.3 * scale, 0.2 * scale,
                   3.0 * scale), (0.0, 0.0, 0.0), near=0.1 * scale, far=100.0 * scale,
                   dtype=dtype, workers=(1,))


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: d.__name__)
def test_stress_sliver_slab_agrees(monkeypatch, dtype):
    """The stress suite's slab of 1e6-aspect strips (tools.stress.sliver_slab), seen
    from above, edge-on and from inside its end."""
    vertices, faces = sliver_slab(2000)
    for eye, look_at in (((0.5, 1e-3, 2.0), (0.5, 1e-3, 0.0)),
                         ((0.5, 5.0, 1e-7), (0.5, 0.0, 0.0)),
                         ((0.999, 1e-3, 0.0), (0.0, 1e-3, 0.0))):
        check_view(monkeypatch, vertices, faces, eye, look_at, near=1e-4, dtype=dtype,
                   width=320, height=240)


def test_empty_and_all_culled_agree(monkeypatch):
    vertices, faces = sphere(1)
    check_view(monkeypatch, vertices[:0], faces[:0], (0, 0, 3), (0, 0, 0))
    check_view(monkeypatch, vertices, faces[:1], (0, 0, -3), (0, 0, 0))   # seen from behind


@st.composite
def random_views(draw):
    """A random mesh of up to 40 faces around the origin and a random eye among it."""
    n_vertices = draw(st.integers(3, 16))
    coordinate = st.floats(-3.0, 3.0, allow_nan=False, width=32)
    vertices = draw(st.lists(st.tuples(coordinate, coordinate, coordinate),
                             min_size=n_vertices, max_size=n_vertices))
    n_faces = draw(st.integers(1, 40))
    faces = draw(st.lists(st.tuples(*[st.integers(0, n_vertices - 1)] * 3),
                          min_size=n_faces, max_size=n_faces))
    eye = draw(st.tuples(coordinate, coordinate, coordinate))
    look_at = draw(st.tuples(coordinate, coordinate, coordinate).filter(
        lambda p: np.linalg.norm(np.subtract(p, eye)) > 0.1))
    near = draw(st.sampled_from([1e-3, 0.1, 1.0]))
    return (np.array(vertices, float).reshape(-1, 3), np.array(faces, np.int64),
            eye, look_at, near)


@settings(max_examples=120, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(view=random_views(), dtype=st.sampled_from(DTYPES))
def test_random_meshes_agree(monkeypatch, view, dtype):
    vertices, faces, eye, look_at, near = view
    check_view(monkeypatch, vertices, faces, eye, look_at, near=near, far=20.0,
               dtype=dtype, workers=(1,))


def test_many_chunks_agree(monkeypatch):
    """A mesh of many row chunks on two threads: the chunks' triangles in face order."""
    vertices, faces = sphere(6)                       # 81920 faces, 40962 vertices
    check_view(monkeypatch, vertices, faces, (0.2, 0.1, 2.2), (0.0, 0.0, 0.0), near=0.5,
               width=640, height=480, workers=(2, 3))


@pytest.mark.parametrize("scene_name", ["bunny.yaml", "glass.yaml", "pierce.yaml"])
@pytest.mark.parametrize("threads", [1, 2])
def test_renders_agree(monkeypatch, scene_name, threads):
    """Whole renders, float64 and float32, give the same bytes both ways."""
    scene = load_scene(os.path.join(SCENES, scene_name))
    for precision in ("float64", "float32"):
        options = RenderOptions(width=160, height=120, precision=precision, threads=threads)
        ref, got = both_ways(monkeypatch, lambda o=options: render_scene(scene, o))
        assert ref.rgb.dtype == got.rgb.dtype
        assert ref.rgb.tobytes() == got.rgb.tobytes()
        assert np.array_equal(ref.face, got.face)
