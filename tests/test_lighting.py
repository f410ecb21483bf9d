"""Known answers: pixel intensities worked out by hand for each kind of light.

A 4 x 4 plane at z = 0 faces the camera at (0, 0, 3); the ray through a pixel centre
meets it at P = eye + 3 d, d = (dx, dy, -1). The renderer writes a linear EXR; each
value is checked to 1e-6 against I = ka Ia C + sum f_att Il [kd C N.L + ks (R.V)^n].
"""

import math

import numpy as np
import pytest
from conftest import pixel_ray_depth, write_scene

from cg4render.io.image import read_image
from cg4render.render import RenderOptions, render_to_file

C = np.array([0.8, 0.5, 0.3])
KA, KD, KS, N_SHINE = 0.1, 0.7, 0.2, 32.0
W = H = 33
EYE = np.array([0.0, 0.0, 3.0])


def render_plane(tmp_path, lights_yaml, shade="phong", rotate=(90, 0, 0), size=(W, H)):
    path = write_scene(tmp_path, f"""
        image: {{width: {size[0]}, height: {size[1]}}}
        camera: {{eye: [0, 0, 3], look_at: [0, 0, 0], fov: 45, near: 0.1, far: 10}}
        lights: {lights_yaml}
        objects:
          - primitive: plane
            size: 4
            material: {{color: [0.8, 0.5, 0.3], ka: 0.1, kd: 0.7, ks: 0.2, shininess: 32}}
            transform: {{rotate: {list(rotate)}}}
        """)
    out = str(tmp_path / "out.exr")
    render_to_file(path, out, RenderOptions(shade=shade))
    return read_image(out)


def phong_by_hand(P, N, lights):
    """The illumination equation, one point, written out scalar by scalar."""
    V = (EYE - P) / np.linalg.norm(EYE - P)
    total = np.zeros(3)
    for light in lights:
        Il = np.array(light["color"], float)
        if light["type"] == "ambient":
            total += KA * Il * C
            continue
        if light["type"] == "directional":
            L = -np.array(light["direction"], float)
            L /= np.linalg.norm(L)
            f = 1.0
        else:
            to = np.array(light["position"], float) - P
            d = np.linalg.norm(to)
            L = to / d
            a0, a1, a2 = light.get("attenuation", (1, 0, 0))
            f = 1.0 / (a0 + a1 * d + a2 * d * d)
            if light["type"] == "spot":
                S = np.array(light["direction"], float)
                S /= np.linalg.norm(S)
                cos_a = -L @ S
                inside = cos_a >= math.cos(math.radians(light["cutoff"]))
                f *= cos_a ** light["exponent"] if inside else 0.0
        ndl = N @ L
        term = KD * C * max(ndl, 0.0)
        if ndl > 0:
            R = 2 * ndl * N - L
            term = term + KS * max(R @ V, 0.0) ** N_SHINE
        total += f * Il * term
    return total


def lights_to_yaml(lights):
    """A flow-style YAML list (one line, so it drops into the scene text anywhere)."""
    return "[" + ", ".join(str(l).replace("'", "") for l in lights) + "]"


def plane_point(x, y, normal=(0.0, 0.0, 1.0)):
    """Where the ray through pixel (x, y) meets the plane through the origin with `normal`."""
    normal = np.asarray(normal, dtype=np.float64)
    d = pixel_ray_depth(x, y, W, H, 45.0)
    t = -(EYE @ normal) / (d @ normal)
    return EYE + t * d


LIGHT_CASES = {
    "ambient": [{"type": "ambient", "color": [1.0, 0.5, 0.25]}],
    "directional head-on": [{"type": "directional", "direction": [0, 0, -1],
                             "color": [0.6, 0.6, 0.6]}],
    "directional oblique": [{"type": "directional", "direction": [-1, 0, -1],
                             "color": [0.9, 0.7, 0.5]}],
    "point with attenuation": [{"type": "point", "position": [1, 0, 2], "color": [1, 1, 1],
                                "attenuation": [1, 0.5, 0.25]}],
    "spot inside its cone": [{"type": "spot", "position": [1, 0, 2], "direction": [0, 0, -1],
                              "cutoff": 30, "exponent": 8, "color": [1, 0.9, 0.8]}],
    "spot outside its cone": [{"type": "spot", "position": [1, 0, 2], "direction": [0, 0, -1],
                               "cutoff": 20, "exponent": 8, "color": [1, 1, 1]}],
    "every kind at once": [
        {"type": "ambient", "color": [0.5, 0.5, 0.5]},
        {"type": "directional", "direction": [-1, -1, -1], "color": [0.3, 0.3, 0.3]},
        {"type": "point", "position": [-1, 1, 1], "color": [0.4, 0.4, 0.4],
         "attenuation": [1, 0.2, 0.1]},
        {"type": "spot", "position": [0, 1, 2], "direction": [0, -0.5, -1], "cutoff": 40,
         "exponent": 4, "color": [0.5, 0.5, 0.5]}],
}


@pytest.mark.parametrize("case", list(LIGHT_CASES))
def test_centre_pixel_matches_hand_computation(tmp_path, case):
    lights = LIGHT_CASES[case]
    img = render_plane(tmp_path, lights_to_yaml(lights))
    expected = phong_by_hand(np.zeros(3), np.array([0.0, 0.0, 1.0]), lights)
    np.testing.assert_allclose(img[16, 16, :3], expected, rtol=0, atol=1e-6)
    if case == "spot outside its cone":
        assert np.all(expected == 0)


@pytest.mark.parametrize("pixel", [(24, 10), (3, 29), (30, 2)])
def test_off_centre_phong_pixels_match(tmp_path, pixel):
    lights = LIGHT_CASES["every kind at once"]
    img = render_plane(tmp_path, lights_to_yaml(lights))
    x, y = pixel
    expected = phong_by_hand(plane_point(x, y), np.array([0.0, 0.0, 1.0]), lights)
    np.testing.assert_allclose(img[y, x, :3], expected, rtol=0, atol=1e-6)


def test_tilted_plane_is_interpolated_perspective_correctly(tmp_path):
    """Rotated 50 degrees about x: w varies across the plane, so a screen-space
    interpolation of position would miss the point the ray actually hits."""
    lights = LIGHT_CASES["point with attenuation"]
    img = render_plane(tmp_path, lights_to_yaml(lights), rotate=(50, 0, 0))
    a = math.radians(50)
    normal = np.array([0.0, math.cos(a), math.sin(a)])    # Rx(50) applied to +y
    for x, y in [(16, 16), (20, 8), (9, 25)]:
        expected = phong_by_hand(plane_point(x, y, normal), normal, lights)
        np.testing.assert_allclose(img[y, x, :3], expected, rtol=0, atol=1e-6)


def test_warn_flaps_cut_the_light_off_outside_their_range(tmp_path):
    spot = {"type": "spot", "position": [1, 0, 2], "direction": [0, 0, -1], "cutoff": 30,
            "exponent": 8, "color": [1, 1, 1]}
    # in the spot's frame (z along its direction, x = up x z = -x world) P - light = (1, 0, 2)
    outside = dict(spot, flaps="{x: [-0.5, 0.5]}")
    inside = dict(spot, flaps="{x: [0.5, 1.5], z: [0, 3]}")
    assert np.all(render_plane(tmp_path, lights_to_yaml([outside]))[16, 16, :3] == 0)
    img = render_plane(tmp_path, lights_to_yaml([inside]))
    expected = phong_by_hand(np.zeros(3), np.array([0.0, 0.0, 1.0]), [spot])
    np.testing.assert_allclose(img[16, 16, :3], expected, rtol=0, atol=1e-6)


def test_flat_shading_lights_the_polygon_at_its_centroid(tmp_path):
    lights = LIGHT_CASES["point with attenuation"]
    img = render_plane(tmp_path, lights_to_yaml(lights), shade="flat")
    # plane corners after Rx(90): (-2, 2), (2, 2), (2, -2), (-2, -2); faces (0, 2, 1), (0, 3, 2)
    upper_right = np.array([[-2, 2, 0], [2, -2, 0], [2, 2, 0]], float).mean(axis=0)
    lower_left = np.array([[-2, 2, 0], [-2, -2, 0], [2, -2, 0]], float).mean(axis=0)
    n = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(img[8, 24, :3], phong_by_hand(upper_right, n, lights), atol=1e-6)
    np.testing.assert_allclose(img[24, 8, :3], phong_by_hand(lower_left, n, lights), atol=1e-6)
    # constant over the polygon
    assert np.all(img[4:10, 22:30, :3] == img[8, 24, :3])


def test_gouraud_interpolates_clamped_vertex_colours(tmp_path):
    lights = LIGHT_CASES["every kind at once"]
    img = render_plane(tmp_path, lights_to_yaml(lights), shade="gouraud")
    corners = np.array([[-2, 2, 0], [2, 2, 0], [2, -2, 0], [-2, -2, 0]], float)
    n = np.array([0.0, 0.0, 1.0])
    vertex = np.array([np.clip(phong_by_hand(c, n, lights), 0, 1) for c in corners])
    for x, y in [(24, 10), (6, 27)]:
        P = plane_point(x, y)
        tri = [0, 2, 1] if P[0] > P[1] * -1 else [0, 3, 2]   # which side of the diagonal
        a, b, c = corners[tri][:, :2]
        m = np.array([b - a, c - a]).T
        l1, l2 = np.linalg.solve(m, P[:2] - a)
        expected = (1 - l1 - l2) * vertex[tri[0]] + l1 * vertex[tri[1]] + l2 * vertex[tri[2]]
        np.testing.assert_allclose(img[y, x, :3], expected, rtol=0, atol=1e-6)


def test_screen_space_interpolation_differs_only_under_perspective(tmp_path):
    """With the plane parallel to the image, w is constant and both interpolations agree;
    tilted, the textbook screen-space interpolation drifts from the true hit point."""
    lights = lights_to_yaml(LIGHT_CASES["point with attenuation"])

    def both(rotate):
        path = write_scene(tmp_path, f"""
            image: {{width: {W}, height: {H}}}
            camera: {{eye: [0, 0, 3], look_at: [0, 0, 0], fov: 45}}
            lights: {lights}
            objects:
              - {{primitive: plane, size: 4, transform: {{rotate: {list(rotate)}}}}}
            """)
        out = []
        for interp in ("perspective", "screen"):
            render_to_file(path, str(tmp_path / f"{interp}.exr"), RenderOptions(interp=interp))
            out.append(read_image(str(tmp_path / f"{interp}.exr"))[..., :3])
        return out

    flat_p, flat_s = both((90, 0, 0))
    np.testing.assert_allclose(flat_p, flat_s, atol=1e-6)
    tilt_p, tilt_s = both((35, 0, 0))
    assert np.abs(tilt_p - tilt_s).max() > 1e-3


def spot_frame(direction, up=(0.0, 1.0, 0.0)):
    from cg4render.scene import Light
    from cg4render.shading.light import light_frame

    return light_frame(Light(type="spot", direction=tuple(direction), up=tuple(up)))


@pytest.mark.parametrize("up, axis", [((0, 1, 0), 1), ((1, 0, 0), 0)])
def test_a_flap_edge_falls_where_the_up_vector_puts_the_light_frame_y_axis(tmp_path, up, axis):
    """Spot at (0.3, -0.2, 2) pointing -z; y = up made perpendicular to z, so with up = +y
    the flap y <= 0.55 lights world y <= 0.35 and with up = +x it lights world x <= 0.85.
    Every pixel is lit exactly where its plane point P satisfies that (no ambient)."""
    position = np.array([0.3, -0.2, 2.0])
    spot = {"type": "spot", "position": position.tolist(), "direction": [0, 0, -1], "cutoff": 80,
            "exponent": 0, "color": [1, 1, 1], "up": list(up), "flaps": "{y: [-9, 0.55]}"}
    img = render_plane(tmp_path, lights_to_yaml([spot]))
    points = np.array([[plane_point(x, y) for x in range(W)] for y in range(H)])  # (H, W, 3)
    expected = points[..., axis] - position[axis] <= 0.55
    on_plane = np.abs(points[..., :2]).max(axis=-1) < 2
    lit = img[..., :3].max(axis=-1) > 0
    assert expected[on_plane].any() and (~expected[on_plane]).any()
    np.testing.assert_array_equal(lit[on_plane], expected[on_plane])


def test_the_light_frame_is_orthonormal_right_handed_and_follows_up():
    direction = np.array([0.4, -1.0, 0.7])
    z = direction / np.linalg.norm(direction)
    up = np.array([0.2, 1.0, -0.1])
    frame = spot_frame(direction, up)
    np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(np.cross(frame[0], frame[1]), frame[2], atol=1e-15)
    np.testing.assert_allclose(frame[2], z, atol=1e-15)
    # y is up with its component along z removed (Gram-Schmidt), then normalised
    y = up - (up @ z) * z
    np.testing.assert_allclose(frame[1], y / np.linalg.norm(y), atol=1e-15)


def test_the_light_frame_turns_continuously_across_the_old_switch_over_at_y_0_9():
    """Directions (0, -1, -t) cross |z_y| = 0.9 at t = 0.4843; a step of 1e-6 in t turns
    the frame by about 1e-6, not by 90 degrees."""
    t0 = math.sqrt(1 / 0.81 - 1)
    below, above = spot_frame((0, -1, -(t0 - 1e-6))), spot_frame((0, -1, -(t0 + 1e-6)))
    assert np.abs(below - above).max() < 1e-5
    # x = up x z stays -x world for up = +y and z in the y-z plane below the horizon: no turn
    for t in np.linspace(0.1, 3.0, 30):
        np.testing.assert_allclose(spot_frame((0, -1, -t))[0], [-1, 0, 0], atol=1e-15)


def test_a_flapped_floor_bar_keeps_its_orientation_either_side_of_the_old_switch_over(tmp_path):
    """A spot over a floor with flaps x: [-0.3, 0.3] lights a bar along the spot's y axis:
    at [0, -1, -0.45] (|y| = 0.912) and [0, -1, -0.5] (|y| = 0.894) the same vertical bar."""
    shapes = []
    for tilt in (0.45, 0.5):
        path = write_scene(tmp_path, f"""
            image: {{width: 64, height: 64}}
            camera: {{eye: [0, 6, 0.01], look_at: [0, 0, 0], up: [0, 0, -1], fov: 60}}
            lights:
              - {{type: spot, position: [0, 2, 1], direction: [0, -1, -{tilt}], cutoff: 60,
                 color: [1, 1, 1], flaps: {{x: [-0.3, 0.3]}}}}
            objects:
              - primitive: plane
                size: 8
            """)
        out = str(tmp_path / f"floor{tilt}.exr")
        render_to_file(path, out, RenderOptions(shade="phong"))
        lit = read_image(out)[..., :3].max(axis=-1) > 0.2
        rows, cols = np.nonzero(lit)
        shapes.append((np.ptp(rows) + 1, np.ptp(cols) + 1))
    for height, width in shapes:
        assert height > 3 * width   # taller than wide: the bar runs along the image's y
