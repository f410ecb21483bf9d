"""An independent renderer for the tests: a multi-hit ray caster with a box filter.

It shares the scene, the world geometry, the camera and the lighting model with
cg4render, and nothing of the scanline core, the HSR algorithms, the sample grid's code
or the compositing: one ray per sample from the eye through (x + (i + 0.5) / k,
y + (j + 0.5) / k) of pixel (x, y), intersected with every triangle by Moller-Trumbore
(1997), every hit kept, sorted nearest first and composited with the over operator

    I = sum_i (prod_{j<i} kt_j) (1 - kt_i) I_i + (prod_all kt_j) I_background,

then the N samples of each pixel averaged (the box filter). Coloured glass has a kt
per channel, and the operator runs per channel. Hits are accepted between
the near and far planes, edges inclusive (a sample exactly on an edge shared by two
triangles hits both: the ties the scanline core's top-left rule settles). Opaque back
faces are culled as the renderer culls them; transmitting faces are kept and lit from
the side the eye sees. Each hit is shaded by cg4render's Shader (flat, Gouraud or
Phong) at the barycentrics Moller-Trumbore gives it: the hit's own (1 - u - v, u, v) in
world space, which is what perspective-correct interpolation recovers on the screen.

Vectorised per screen tile: the triangles whose projected bounding box meets the tile
(every triangle reaching behind the eye plane meets every tile), against all the tile's
rays at once, in chunks of at most CHUNK ray-triangle pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.geometry.mesh import load_object_mesh, recentred
from cg4render.geometry.world import geometry_without_normals
from cg4render.pipeline.screen import camera_matrices
from cg4render.scene import Scene, load_scene
from cg4render.shading.light import default_lights
from cg4render.shading.shader import Shader

TILE = 8                 # pixels per tile side
CHUNK = 1 << 20          # ray-triangle pairs per vectorised step
EPS_DET = 1e-300         # |det| below this: the ray is parallel to the triangle's plane


@dataclass
class RayImage:
    """The ray caster's answer for an (h, w) image at N = k * k samples per pixel.

    rgb : (h, w, 3) float64 box-filtered colour over the background
    alpha : (h, w) float64 mean over the samples of 1 - prod kt (the coverage when opaque;
        through coloured glass the mean of the channels' alphas)
    channel_alpha : (h, w, 3) float64 the same per channel, 1 - prod kt_c
    face : (k h, k w) int64 the nearest face hit by each sample (row in the scene's
        geometry), -1 where the ray hits nothing
    hits : (k h, k w) int64 surfaces composited per sample (up to the first opaque one)
    face_start : (objects,) int64 first geometry row of each object (primid = face - it)
    """

    rgb: np.ndarray
    alpha: np.ndarray
    channel_alpha: np.ndarray
    face: np.ndarray
    hits: np.ndarray
    face_start: np.ndarray

    def primid(self) -> np.ndarray:
        """(k h, k w) int64 the nearest face's row in its own mesh, -1 on the background."""
        obj = np.searchsorted(self.face_start, self.face, side="right") - 1
        return np.where(self.face < 0, -1, self.face - self.face_start[np.maximum(obj, 0)])


def raycast(scene: Scene | str, width: int, height: int, samples: int = 1,
            shade: str = "flat", cull: bool = True) -> RayImage:
    """Ray-cast `scene` at width x height pixels, `samples` (a square) rays per pixel,
    every hit shaded with `shade` (flat, gouraud or phong) at its own point."""
    if isinstance(scene, str):
        scene = load_scene(scene)
    k = int(round(samples ** 0.5))
    assert k * k == samples, samples
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    scene = recentred(scene, meshes)
    g, normals = geometry_without_normals(scene, meshes, shade != "flat", np.float64)
    face_normals, shading = normals()
    g.set_normals(face_normals, shading)
    camera, camera_from_world, _ = camera_matrices(scene, g.positions, width, height)
    eye = np.asarray(camera.eye, np.float64)
    corners = g.positions[g.faces]                                   # (f, 3, 3)
    kt = g.face_kt()
    kt = np.zeros(len(g.faces)) if kt is None else kt.astype(np.float64)
    kt = kt if kt.ndim == 2 else np.repeat(kt[:, None], 3, axis=1)   # (f, 3) per channel
    transmits = kt.max(axis=1) > 0
    # the side the eye sees: (E - P0) . (e1 x e2) > 0 is the front (counter-clockwise)
    n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    front = np.einsum("fc,fc->f", eye - corners[:, 0], n) > 0
    keep = np.flatnonzero(front | transmits | (not cull))
    lights = default_lights(camera_from_world) if scene.default_lights else scene.lights
    shader = Shader(shade, g, lights, eye, lit_behind=~front & transmits)

    # (k h, k w, 3) world directions of the sample rays (camera looks down -z: depth = t)
    tan_y = np.tan(np.radians(camera.fov) / 2.0)
    sx = (np.arange(width * k) + 0.5) / k
    sy = (np.arange(height * k) + 0.5) / k
    ndc_x, ndc_y = 2.0 * sx / width - 1.0, 1.0 - 2.0 * sy / height
    cam = np.stack(np.broadcast_arrays(ndc_x[None, :] * tan_y * width / height,
                                       ndc_y[:, None] * tan_y, -1.0), axis=-1)
    world_from_camera = np.linalg.inv(camera_from_world)[:3, :3]
    direction = cam @ world_from_camera.T

    box = screen_boxes(corners[keep], camera_from_world, tan_y, width, height,
                       camera.near)                                  # (n, 4) pixels
    rgb = np.empty((height * k, width * k, 3))
    alpha = np.empty((height * k, width * k, 3))
    face = np.full((height * k, width * k), -1, np.int64)
    hits = np.zeros((height * k, width * k), np.int64)
    bg = np.asarray(scene.image.background, np.float64)
    for y0 in range(0, height, TILE):
        for x0 in range(0, width, TILE):
            y1, x1 = min(y0 + TILE, height), min(x0 + TILE, width)
            meets = (box[:, 0] <= x1) & (box[:, 2] >= x0) & (box[:, 1] <= y1) & \
                (box[:, 3] >= y0)
            tris = keep[meets]
            rows, cols = slice(y0 * k, y1 * k), slice(x0 * k, x1 * k)
            d = direction[rows, cols].reshape(-1, 3)
            ray, t, tri, bary = all_hits(eye, d, corners[tris], camera.near, camera.far)
            color = shader.shade_points(tris[tri], bary)                 # (hits, 3)
            shape = ((y1 - y0) * k, (x1 - x0) * k)
            tile_rgb, tile_alpha, tile_face, tile_hits = composite(
                len(d), ray, t, tris[tri], kt, color, bg)
            rgb[rows, cols] = tile_rgb.reshape(*shape, 3)
            alpha[rows, cols] = tile_alpha.reshape(*shape, 3)
            face[rows, cols] = tile_face.reshape(shape)
            hits[rows, cols] = tile_hits.reshape(shape)
    channel_alpha = box_filter(alpha, k)
    return RayImage(box_filter(rgb, k), channel_alpha.mean(axis=2), channel_alpha, face, hits,
                    np.asarray(g.object_face_start, np.int64))


def box_filter(samples: np.ndarray, k: int) -> np.ndarray:
    """(h, w, ...) mean of each pixel's k x k block of a (k h, k w, ...) sample image."""
    kh, kw = samples.shape[:2]
    return samples.reshape(kh // k, k, kw // k, k, *samples.shape[2:]).mean(axis=(1, 3))


def screen_boxes(corners, camera_from_world, tan_y, width, height, near):
    """(n, 4) float64 (x0, y0, x1, y1) pixel bounding boxes of triangles (n, 3, 3), one
    pixel wider on every side; a triangle with a corner closer to the eye plane than
    near / 2 (or behind it) gets the whole screen."""
    cam = corners @ camera_from_world[:3, :3].T + camera_from_world[:3, 3]   # (n, 3, 3)
    depth = -cam[..., 2]
    safe = np.where(depth > near / 2, depth, 1.0)
    x = (cam[..., 0] / (safe * tan_y * width / height) + 1.0) * width / 2
    y = (1.0 - cam[..., 1] / (safe * tan_y)) * height / 2
    box = np.stack([x.min(1) - 1, y.min(1) - 1, x.max(1) + 1, y.max(1) + 1], axis=1)
    whole = (depth <= near / 2).any(axis=1)
    box[whole] = (-np.inf, -np.inf, np.inf, np.inf)
    return box


def all_hits(origin, direction, corners, near, far):
    """Every ray-triangle hit with near <= t <= far (Moller-Trumbore, edges inclusive).

    origin : (3,); direction : (r, 3); corners : (n, 3, 3).
    Returns ray (h,) int64, t (h,) float64, tri (h,) int64 (index into corners) and
    bary (h, 3) float64, the hit's barycentrics (1 - u - v, u, v) in its triangle.
    """
    e1 = corners[:, 1] - corners[:, 0]                               # (n, 3)
    e2 = corners[:, 2] - corners[:, 0]
    s = origin - corners[:, 0]
    q = np.cross(s, e1)                                              # (n, 3) ray-free
    out = [], [], [], []
    step = max(1, CHUNK // max(1, len(corners)))
    for a in range(0, len(direction), step):
        d = direction[a:a + step]                                    # (r, 3)
        p = np.cross(d[:, None, :], e2[None])                        # (r, n, 3)
        det = np.einsum("rnc,nc->rn", p, e1)
        ok = np.abs(det) > EPS_DET
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        u = np.einsum("rnc,nc->rn", p, s) * inv
        v = (d @ q.T) * inv
        t = (q * e2).sum(axis=1)[None, :] * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= near) & (t <= far)
        r, n = np.nonzero(hit)
        out[0].append(r + a)
        out[1].append(t[r, n])
        out[2].append(n)
        uv = np.stack([u[r, n], v[r, n]], axis=1)
        out[3].append(np.concatenate([1.0 - uv.sum(axis=1, keepdims=True), uv], axis=1))
    return tuple(np.concatenate(part) for part in out)


def composite(rays, ray, t, face, kt, color, background):
    """The over operator along each ray, nearest hit first (ties: lower face first).

    rays : how many rays; ray, t, face : (h,) each hit's ray, distance and face; kt :
    (f, 3) transmission per face and channel; color : (h, 3) each hit's shaded colour.

    Returns rgb (rays, 3), alpha (rays, 3) per channel, nearest face (rays,) (-1: none)
    and the number of surfaces composited (rays,), up to and including the first opaque
    one (kt 0 in every channel).
    """
    order = np.lexsort((face, t, ray))
    ray, face, color = ray[order].astype(np.int64), face[order].astype(np.int64), color[order]
    start = np.searchsorted(ray, np.arange(rays))
    count = np.bincount(ray, minlength=rays)
    rank = np.arange(len(ray)) - start[ray]
    depth = int(count.max()) if len(ray) else 0
    kt_dense = np.ones((rays, depth, 3))
    rgb_dense = np.zeros((rays, depth, 3))
    kt_dense[ray, rank] = kt[face]
    rgb_dense[ray, rank] = color
    rgb = np.zeros((rays, 3))
    through = np.ones((rays, 3))                # prod_{j<i} kt_j, per channel
    seen = np.zeros(rays, np.int64)
    for i in range(depth):                      # a loop over depth layers, not pixels
        seen += through.max(axis=1) > 0
        rgb += through * (1.0 - kt_dense[:, i]) * rgb_dense[:, i]
        through = through * kt_dense[:, i]
    rgb += through * background
    nearest = np.full(rays, -1, np.int64)
    nearest[count > 0] = face[start[count > 0]]
    return rgb, 1.0 - through, nearest, np.minimum(seen, count)
