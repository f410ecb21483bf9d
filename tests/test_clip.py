"""Homogeneous clipping: a floor that passes under and behind the camera is drawn right.

Camera at the origin looking down -z (fov 60, 64 x 48); a 200 x 200 floor at y = -1
reaches 100 units behind the eye. The ray through a pixel centre below the horizon hits
it at eye depth w = 1 / -dy; every row below the horizon is covered (the far edge is out
of view), none above, and Z equals w to float32 precision.
"""

import numpy as np
from conftest import pixel_ray_depth, write_scene

from cg4render.io.image import read_image
from cg4render.render import RenderOptions, render_scene, render_to_file
from cg4render.scene import load_scene

FLOOR = """
    image: {width: 64, height: 48}
    camera: {eye: [0, 0, 0], look_at: [0, 0, -1], fov: 60, near: 0.1, far: 1000}
    lights: [{type: ambient, color: [1, 1, 1]}]
    objects:
      - primitive: plane
        size: 200
        transform: {translate: [0, -1, 0]}
    """


def test_floor_under_the_camera_covers_exactly_the_rows_below_the_horizon(tmp_path):
    path = write_scene(tmp_path, FLOOR)
    out = str(tmp_path / "floor.exr")
    render_to_file(path, out, RenderOptions(shade="flat"))
    img = read_image(out)
    alpha, z = img[..., 3], img[..., 4]
    assert np.all(alpha[24:] == 1) and np.all(alpha[:24] == 0)
    ys, xs = np.mgrid[24:48, 0:64]
    dy = np.array([pixel_ray_depth(x, y, 64, 48, 60)[1] for x, y in zip(xs.ravel(), ys.ravel())])
    expected = (1.0 / -dy).reshape(ys.shape)
    np.testing.assert_allclose(z[24:], expected, rtol=2e-6)
    assert np.all(np.isinf(z[:24]))


def test_the_floor_triangles_really_cross_the_camera_plane(tmp_path):
    result = render_scene(load_scene(write_scene(tmp_path, FLOOR)), RenderOptions(cull=False))
    assert result.stats.counts["clipped triangles"] >= 2
    # all of the floor in view belongs to face 0, whose corner (1, -1, 1) x 100 lies
    # behind the eye: it was clipped, not dropped
    assert set(np.unique(result.face)) == {-1, 0}


def test_triangle_wholly_behind_the_camera_draws_nothing(tmp_path):
    path = write_scene(tmp_path, """
        image: {width: 32, height: 32}
        camera: {eye: [0, 0, 0], look_at: [0, 0, -1]}
        objects:
          - {primitive: plane, size: 2, transform: {rotate: [-90, 0, 0], translate: [0, 0, 5]}}
        """)
    result = render_scene(load_scene(path), RenderOptions(cull=False))
    assert np.all(result.face == -1)
