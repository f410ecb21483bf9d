"""No cracks, no double hits: a closed mesh covers each covered pixel exactly once per layer.

Along the ray through a pixel centre a closed, outward-wound surface seen from outside is
entered through a front face and left through a back face as often as it is entered, so
with culling off #front == #back at every pixel, and the convex icosphere has #front <= 1.
A crack in the raster makes #front < #back somewhere; a double hit on a shared edge makes
#front > #back.
"""

import numpy as np
import pytest
from conftest import write_scene
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cg4render.geometry.mesh import apply_affine, load_object_mesh
from cg4render.geometry.world import build_geometry
from cg4render.pipeline.clip import ClipTriangles, clip_triangles
from cg4render.pipeline.cull import front_facing
from cg4render.pipeline.raster import (
    ScreenTriangles,
    edge_table,
    image_bands,
    rasterize_band,
    to_screen,
)
from cg4render.pipeline.samples import grid_side
from cg4render.pipeline.screen import camera_matrices
from cg4render.render import sample_screen
from cg4render.scene import load_scene


def layer_counts(scene_path, width, height, samples=1):
    """(front, back) fragment counts per pixel, (h, w) int each, with culling off.

    With samples = k * k > 1, per sample: the counts of the (k h, k w) sample image
    (the triangles scaled by k, as the renderer samples them).
    """
    scene = load_scene(scene_path)
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    g = build_geometry(scene, meshes, False, np.float64)
    camera, _, clip_from_world = camera_matrices(scene, g.positions, width, height)
    front = front_facing(g.positions[g.faces], np.asarray(camera.eye))
    clip_v = apply_affine(clip_from_world, g.positions)
    ids = np.arange(len(g.faces))
    tris = ClipTriangles(clip_v[g.faces], ids, np.broadcast_to(np.eye(3), (len(ids), 3, 3)).copy())
    screen = to_screen(clip_triangles(tris, camera.near, camera.far, width, height), width, height)
    k = grid_side(samples)
    screen, width, height = sample_screen(screen, k), k * width, k * height
    edges = edge_table(screen)
    counts = {True: np.zeros(width * height, np.int64), False: np.zeros(width * height, np.int64)}
    for band in image_bands(width, height, 1 << 14):
        frags = rasterize_band(screen, edges, np.arange(len(screen)), band)
        is_front = front[screen.face[frags.tri]]
        for side in (True, False):
            pix = frags.pixel[is_front == side] + band.y0 * width
            counts[side] += np.bincount(pix, minlength=width * height)
    return counts[True].reshape(height, width), counts[False].reshape(height, width)


@pytest.mark.parametrize("samples", [1, 16])
@pytest.mark.parametrize("subdivisions", [1, 3])
def test_icosphere_each_covered_pixel_once(tmp_path, subdivisions, samples):
    path = write_scene(tmp_path, f"""
        camera: {{eye: [0.3, 0.2, 3], look_at: [0, 0, 0], fov: 45}}
        objects:
          - primitive: icosphere
            subdivisions: {subdivisions}
        """)
    front, back = layer_counts(path, 160, 120, samples)
    assert front.max() == 1
    assert np.array_equal(front, back)
    # the silhouette is solid: every pixel whose centre is well inside the disc is hit
    assert front.sum() > 0.1 * front.size


@pytest.mark.parametrize("samples", [1, 4])
def test_armadillo_front_equals_back_everywhere(tmp_path, samples):
    path = write_scene(tmp_path, """
        image: {width: 200, height: 200}
        objects:
          - mesh: {meshes}/armadillo.obj
            transform: {rotate: [10, 150, 0]}
        """)
    front, back = layer_counts(path, 200, 200, samples)
    assert front.sum() > 5000 * samples
    bad = np.count_nonzero(front != back)
    assert bad == 0, f"{bad} pixels with cracks or double hits"


def screen_triangles(xy):
    """ScreenTriangles straight from pixel coordinates (n, 3, 2), at unit depth."""
    xy = np.asarray(xy, dtype=np.float64)
    n = len(xy)
    return ScreenTriangles(xy, np.ones((n, 3)), np.zeros((n, 3)), np.arange(n),
                           np.broadcast_to(np.eye(3), (n, 3, 3)).copy())


def coverage(xy, width, height):
    """(h, w) number of triangles covering each pixel centre."""
    screen = screen_triangles(xy)
    # rewind to positive area as to_screen does
    area = screen.area2
    flip = area < 0
    screen.xy[flip] = screen.xy[flip][:, [0, 2, 1]]
    keep = area != 0
    screen = screen.take(keep)
    band = image_bands(width, height, width * height)[0]
    frags = rasterize_band(screen, edge_table(screen), np.arange(len(screen)), band)
    return np.bincount(frags.pixel, minlength=width * height).reshape(height, width)


def test_grid_with_vertices_and_diagonals_on_pixel_centres():
    """Vertices on pixel centres, diagonals through centres: each centre exactly once.

    The grid spans centres x in [2.5, 18.5], y in [3.5, 19.5]; by the top-left rule the
    left and top borders are in, the right and bottom ones out: 16 x 16 centres.
    """
    tris = []
    for j in range(4):
        for i in range(4):
            x0, y0 = 2.5 + 4 * i, 3.5 + 4 * j
            a, b, c, d = (x0, y0), (x0 + 4, y0), (x0 + 4, y0 + 4), (x0, y0 + 4)
            tris += [(a, b, c), (a, c, d)] if (i + j) % 2 else [(a, b, d), (b, c, d)]
    cover = coverage(tris, 24, 24)
    assert cover.max() == 1
    assert cover.sum() == 16 * 16
    assert np.all(cover[3:19, 2:18] == 1)


def convex_hull(pts):
    """Andrew's monotone chain, counter-clockwise, collinear points dropped."""
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 160), st.integers(0, 160)), min_size=3, max_size=12,
                unique=True))
def test_two_triangulations_of_a_polygon_cover_the_same_centres_once(points):
    """Fan from a corner and fan from the centroid of a convex polygon (vertices on a
    quarter-pixel grid, so many centres lie exactly on edges): the same set, each once."""
    hull = convex_hull(np.array(points, dtype=np.float64) / 4.0)
    assume(len(hull) >= 3)
    hull_area = 0.5 * abs(np.sum(hull[:, 0] * np.roll(hull[:, 1], -1)
                                 - np.roll(hull[:, 0], -1) * hull[:, 1]))
    assume(hull_area > 1.0)
    fan_corner = [(hull[0], hull[i], hull[i + 1]) for i in range(1, len(hull) - 1)]
    mid = hull.mean(axis=0)
    fan_centre = [(mid, hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))]
    a = coverage(fan_corner, 48, 48)
    b = coverage(fan_centre, 48, 48)
    assert a.max() <= 1 and b.max() <= 1
    assert np.array_equal(a, b)
