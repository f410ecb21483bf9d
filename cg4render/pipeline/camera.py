"""Camera: lookat, perspective and viewport, as OpenGL names them; auto-framing.

Right-handed world, the camera looks down -z with +y up; clip space is OpenGL's, with
w = -z_camera, so w is the eye-space depth along the view axis.
"""

from __future__ import annotations

import math

import numpy as np

from cg4render.geometry.mesh import points_box
from cg4render.kernels import kernel
from cg4render.scene import Camera

AUTO_FOV = 45.0

#: Automatic framing fits the bounding sphere grown by this fraction of its radius: the
#: sphere's image then spans tan(asin(sin(22.5 deg) / 1.15)) / tan(22.5 deg) = 85% of the
#: field of view, leaving at least 7% of the image height free above and below it.
FRAME_MARGIN = 0.15


def direction(v: np.ndarray) -> np.ndarray:
    """v / |v| for a nonzero (3,) vector, scaled to a largest component of 1 first so
    that |v| can neither underflow (a subnormal `up`) nor overflow."""
    v = v / np.max(np.abs(v))
    return v / np.linalg.norm(v)


def lookat(eye, target, up) -> np.ndarray:
    """(4, 4) camera_from_world: eye at the origin, looking down -z, up along +y."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    forward = direction(target - eye)
    right = direction(np.cross(forward, direction(up)))
    true_up = np.cross(right, forward)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, true_up, -forward
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """(4, 4) clip_from_camera (OpenGL): x, y in [-w, w] on screen, z in [-w, w] in depth."""
    f = 1.0 / math.tan(math.radians(fov_y_degrees) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def viewport(ndc_xy: np.ndarray, width: int, height: int) -> np.ndarray:
    """NDC (..., 2) in [-1, 1] -> pixel coordinates, row 0 at the top, centres at +0.5."""
    x = (ndc_xy[..., 0] + 1.0) * (width * 0.5)
    y = (1.0 - ndc_xy[..., 1]) * (height * 0.5)
    return np.stack([x, y], axis=-1)


def frame_bounding_sphere(points: np.ndarray, width: int, height: int) -> Camera:
    """A camera on +z that frames the bounding sphere of `points` (n, 3).

    The sphere (centre: the bounding box's centre), grown by FRAME_MARGIN of its radius,
    fits inside a 45 degree vertical field of view, and inside the horizontal one for
    portrait images: the eye is at distance (1 + margin) r / sin(fov / 2), where the
    grown sphere's silhouette cone just fills the view.
    """
    lo, hi = points_box(points)
    centre = (lo + hi) / 2.0
    compiled = kernel("mesh") if points.dtype == np.float64 else None
    if compiled is None:
        radius = float(np.sqrt(((points - centre) ** 2).sum(axis=1).max()))
    else:                                       # the same, without (n, 3) temporaries
        radius = math.sqrt(compiled.largest_squared_distance(np.ascontiguousarray(points),
                                                             centre))
    # a point (radius 0) still gets a frame: relative to its distance from the origin
    radius = max(radius, 1e-12 * float(np.abs(centre).max()), np.finfo(np.float64).tiny)
    half = math.radians(AUTO_FOV) / 2.0
    if width < height:  # the horizontal field of view is the narrower one
        half = math.atan(math.tan(half) * width / height)
    distance = radius * (1.0 + FRAME_MARGIN) / math.sin(half)
    eye = centre + np.array([0.0, 0.0, distance])
    near = max(distance - radius * 1.5, distance * 1e-3)
    far = distance + radius * 1.5
    return Camera(eye=tuple(eye), look_at=tuple(centre), up=(0.0, 1.0, 0.0), fov=AUTO_FOV,
                  near=near, far=far)
