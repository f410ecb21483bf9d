"""Scenes for the HSR tests: triangle soups and the bundled meshes, built in Python."""

from __future__ import annotations

import os

import numpy as np

from cg4render.geometry.mesh import Mesh
from cg4render.render import RenderOptions, Stats, render_scene
from cg4render.scene import Camera, ImageSpec, Material, Scene, SceneObject, Transform, load_scene

MESHES = os.path.join(os.path.dirname(__file__), os.pardir, "scenes", "meshes")
ALGORITHMS = ("zbuffer", "painter", "warnock")


def soup_scene(width: int, height: int, camera: Camera | None = None) -> Scene:
    """A scene of one object whose mesh is passed to render_scene (see `render_soup`)."""
    obj = SceneObject(mesh=None, primitive=None, params={}, material=Material(),
                      transform=Transform(), line=0)
    return Scene(path="<test>", image=ImageSpec(width, height), camera=camera, lights=(),
                 objects=(obj,), default_lights=True)


def render_soup(corners: np.ndarray, hsr: str, width: int = 64, height: int = 64,
                camera: Camera | None = None, cull: bool = False, **options):
    """Render triangles given by their world corners (f, 3, 3); returns (result, stats)."""
    corners = np.asarray(corners, np.float64)
    mesh = Mesh(corners.reshape(-1, 3), np.arange(corners.shape[0] * 3).reshape(-1, 3))
    stats = Stats()
    camera = camera or Camera(eye=(0, 0, 0), look_at=(0, 0, -1), fov=90, near=0.5, far=50)
    result = render_scene(soup_scene(width, height, camera),
                          RenderOptions(hsr=hsr, cull=cull, width=width, height=height,
                                        **{"threads": 1, **options}), stats, meshes=[mesh])
    return result, stats


def mesh_scene(tmp_dir, name: str, width: int, height: int, rotate=(0, 30, 0)) -> str:
    """Write a scene file framing scenes/meshes/<name>.obj; returns its path."""
    path = os.path.join(str(tmp_dir), f"{name}.yaml")
    mesh = os.path.abspath(os.path.join(MESHES, f"{name}.obj"))
    with open(path, "w") as f:
        f.write(f"image: {{width: {width}, height: {height}}}\n"
                f"objects:\n  - mesh: {mesh}\n"
                f"    transform: {{rotate: {list(rotate)}}}\n")
    return path


def floor_scene(tmp_dir, width: int, height: int) -> str:
    """The bunny sunk into a large floor (two triangles that pierce hundreds of the
    bunny's, seen at a grazing angle and passing under the camera), and a torus."""
    path = os.path.join(str(tmp_dir), "floor.yaml")
    mesh = os.path.abspath(os.path.join(MESHES, "bunny.obj"))
    with open(path, "w") as f:
        f.write(f"image: {{width: {width}, height: {height}}}\n"
                "camera: {eye: [0, 0.3, 1.2], look_at: [0, 0.1, 0], fov: 60, near: 0.05, "
                "far: 100}\n"
                f"objects:\n  - mesh: {mesh}\n"
                "    transform: {rotate: [0, 30, 0], scale: 5}\n"
                "  - {primitive: plane, size: 40, transform: {translate: [0, 0.17, 0]}}\n"
                "  - primitive: torus\n"
                "    transform: {translate: [0.3, 0.3, -0.5], rotate: [60, 0, 0], "
                "scale: 0.2}\n")
    return path


def render_file(path: str, hsr: str, **options):
    stats = Stats()
    result = render_scene(load_scene(path), RenderOptions(hsr=hsr, **options), stats)
    return result, stats


# ---------------------------------------------------------------------------------------
# Hand-made scenes. The camera sits at the origin looking down -z with a 90 degree field
# of view on a square image, so the eye-space point (x w, y w, -w) is seen at NDC (x, y)
# at eye depth w: scenes are laid out in NDC and lifted to the depth wanted.

def lift(ndc, depth) -> list:
    """The eye-space point seen at NDC `ndc` (x, y) at eye depth `depth`."""
    return [ndc[0] * depth, ndc[1] * depth, -depth]


def piercing_pair() -> np.ndarray:
    """Two triangles that pierce each other along the line x = 0 (the image's middle).

    A (face 0) faces the camera at depth 4; B (face 1) lies in the plane z = -4 - x, so
    it is nearer than A left of x = 0 and farther right of it; B's projection lies
    inside A's, and A's top corner is on B's plane (so one cut splits A in two).
    """
    a = [[-3, -3, -4], [3, -3, -4], [0, 3, -4]]
    b = [[-1, -1, -3], [1, -1, -5], [0, 1.5, -4]]
    return np.array([a, b], np.float64)


def cyclic_sticks(radius=0.6, half_width=0.2, extend=0.3) -> np.ndarray:
    """Three long triangles along the sides of an equilateral triangle, each over the next.

    Stick k runs from corner k to corner k + 1 (extended past both), wide at its start.
    Their depth planes in (x, y, q) are q_0 = 0.2, q_1 = q_0 + s l_0, q_2 = q_1 + s l_1,
    where l_k(p) = n_k . p, n_k the outward normal of side k (l_k is about the inradius,
    > 0, all along stick k). So stick 0 is wholly behind the plane of stick 1 (q_1 - q_0
    = s l_0 > 0 on it), stick 1 behind the plane of stick 2 (s l_1 > 0), and stick 2
    behind the plane of stick 0 (q_0 - q_2 = -s (l_0 + l_1) = s l_2 > 0, as the three
    normals sum to zero): no two intersect, and 1 is over 0, 2 over 1, 0 over 2, a cycle.
    l_0 changes sign along stick 1 (positive at corner 1, where stick 0 is, negative at
    corner 2, where stick 2 is), so one cut of stick 1 by the plane of stick 0 breaks it.
    """
    angle = np.radians(90 + 120 * np.arange(3))
    corner = radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    middle = (corner + np.roll(corner, -1, axis=0)) / 2
    normal = middle / np.linalg.norm(middle, axis=1)[:, None]

    def q_of(k, p):
        return 0.2 + 0.05 * sum(normal[j] @ p for j in range(k))

    sticks = []
    for k in range(3):
        a, b = corner[k], corner[(k + 1) % 3]
        d = b - a
        side = np.array([-d[1], d[0]]) / np.linalg.norm(d) * half_width
        start, end = a - extend * d, b + extend * d
        sticks.append([lift(p, 1.0 / q_of(k, p)) for p in (start + side, start - side, end)])
    return np.array(sticks, np.float64)


def facing_camera(corners: np.ndarray) -> np.ndarray:
    """The triangles rewound, where needed, to be counter-clockwise seen from the origin."""
    n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    back = np.einsum("fi,fi->f", corners[:, 0], n) >= 0       # V . N >= 0, eye at 0
    out = corners.copy()
    out[back] = out[back][:, [0, 2, 1]]
    return out


CASE_SCENES = {"pierce": piercing_pair, "cyclic": cyclic_sticks}
CASE_COLORS = ["#d24d3c", "#3c8dd2", "#e0b83a"]


def case_scene_text(name: str) -> str:
    """scenes/<name>.yaml: the hand-made case, one object (own colour) per triangle."""
    n = len(CASE_SCENES[name]())
    lines = [f"# HSR case '{name}' (tests/hsr_scenes.py): try --hsr painter --stats",
             "image: {width: 256, height: 256, background: [0.02, 0.02, 0.02]}",
             "camera: {eye: [0, 0, 0], look_at: [0, 0, -1], fov: 90, near: 0.5, far: 50}",
             "lights:",
             "  - {type: ambient, color: [1, 1, 1]}",
             "  - {type: directional, direction: [0.3, -0.4, -1], color: [0.8, 0.8, 0.8]}",
             "objects:"]
    for k in range(n):
        lines += [f"  - mesh: meshes/hsr/{name}_{k}.obj",
                  f"    material: {{color: \"{CASE_COLORS[k]}\", ka: 0.3, kd: 0.7, ks: 0}}"]
    return "\n".join(lines) + "\n"


def case_obj_text(corners: np.ndarray) -> str:
    """One triangle as OBJ text, coordinates written exactly (repr of the floats)."""
    return "".join(f"v {float(x)!r} {float(y)!r} {float(z)!r}\n" for x, y, z in corners) + \
        "f 1 2 3\n"


def write_case_scenes(scenes_dir: str):
    """(Re)write scenes/<case>.yaml and scenes/meshes/hsr/<case>_<k>.obj."""
    os.makedirs(os.path.join(scenes_dir, "meshes", "hsr"), exist_ok=True)
    for name, make in CASE_SCENES.items():
        for k, tri in enumerate(facing_camera(make())):
            with open(os.path.join(scenes_dir, "meshes", "hsr", f"{name}_{k}.obj"), "w") as f:
                f.write(case_obj_text(tri))
        with open(os.path.join(scenes_dir, f"{name}.yaml"), "w") as f:
            f.write(case_scene_text(name))


if __name__ == "__main__":   # python tests/hsr_scenes.py: regenerate the case scenes
    write_case_scenes(os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir,
                                   "scenes"))
