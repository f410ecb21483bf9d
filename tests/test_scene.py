"""Scene defaults: the smallest scene is framed and lit; lights add up."""

import numpy as np
from conftest import MESHES, render_text, write_scene

from cg4render.pipeline.camera import lookat
from cg4render.scene import Material, load_scene
from cg4render.shading.light import default_lights


def test_smallest_scene_has_every_default(tmp_path):
    scene = load_scene(write_scene(tmp_path, f"objects:\n  - mesh: {MESHES}/bunny.obj\n"))
    assert (scene.image.width, scene.image.height) == (640, 480)
    assert scene.camera is None and scene.default_lights
    assert scene.objects[0].material == Material()


def test_auto_camera_frames_the_bounding_sphere(tmp_path):
    for w, h in [(64, 48), (48, 64)]:
        result = render_text(tmp_path, f"""
            image: {{width: {w}, height: {h}}}
            objects:
              - mesh: {MESHES}/bunny.obj
              - {{primitive: cube, transform: {{scale: 0.05, translate: [0.3, 0.1, 0]}}}}
            """)
        covered = result.alpha > 0
        rows, cols = np.nonzero(covered)
        # the objects span the sphere's diameter one way: a good share of the view
        extent = max(np.ptp(cols) + 1, np.ptp(rows) + 1) / min(w, h)
        assert extent > 0.6
        # nothing touches the border: the whole bounding sphere is in view
        assert not covered[0].any() and not covered[-1].any()
        assert not covered[:, 0].any() and not covered[:, -1].any()


def test_default_light_comes_over_the_cameras_shoulder():
    camera_from_world = lookat((0, 0, 3), (0, 0, 0), (0, 1, 0))
    ambient, key = default_lights(camera_from_world)
    assert ambient.type == "ambient" and key.type == "directional"
    travel = np.asarray(key.direction)
    # it travels forward (away from the camera, -z), downward and leftward in view
    assert travel[2] < 0 and travel[1] < 0 and travel[0] < 0


def test_lights_of_every_kind_add_up(tmp_path):
    """Without ambient, the image under lights A + B is the sum of the images under each."""
    lights = {
        "directional": "{type: directional, direction: [-1, -0.5, -1], color: [0.5, 0.4, 0.3]}",
        "point": "{type: point, position: [1, 2, 2], color: [0.6, 0.6, 0.6], attenuation: [1, 0.1, 0.05]}",
        "spot": "{type: spot, position: [-1, 2, 2], direction: [0.4, -0.8, -0.8], cutoff: 35, "
                "exponent: 4, color: [0.3, 0.6, 0.9]}",
    }

    def render(names):
        return render_text(tmp_path, f"""
            image: {{width: 48, height: 48}}
            camera: {{eye: [0, 0.5, 3], look_at: [0, 0, 0]}}
            lights: [{", ".join(lights[n] for n in names)}]
            objects: [{{primitive: icosphere, subdivisions: 3}}]
            """).rgb.astype(np.float64)

    parts = [render([n]) for n in lights]
    np.testing.assert_allclose(render(list(lights)), sum(parts), atol=1e-6)
    assert all(p.max() > 0.05 for p in parts)


def test_auto_camera_leaves_the_stated_margin_around_a_sphere(tmp_path):
    """A unit sphere framed automatically: the sphere grown by FRAME_MARGIN just fills
    the 45 degree view, so the sphere's silhouette (half-angle asin(sin 22.5 / 1.15))
    spans tan(that) / tan(22.5) of the half-height: 85.2 of 100 pixels."""
    import math

    from cg4render.pipeline.camera import FRAME_MARGIN

    result = render_text(tmp_path, """
        image: {width: 300, height: 200}
        objects: [{primitive: icosphere, subdivisions: 4}]
        """)
    rows = np.flatnonzero((result.alpha > 0).any(axis=1))
    half = math.radians(22.5)
    expected = 100 * math.tan(math.asin(math.sin(half) / (1 + FRAME_MARGIN))) / math.tan(half)
    assert abs(expected - 85.2) < 0.1
    # the icosphere is inscribed in the sphere: its extent is within a pixel (and 0.5 %) below
    assert expected * 0.995 - 1 <= (np.ptp(rows) + 1) / 2 <= expected + 1
    assert rows.min() > 14 and rows.max() < 200 - 14   # 7 % of the height free each side
