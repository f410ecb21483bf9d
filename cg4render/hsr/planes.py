"""Depth planes in screen space, shared by painter's and Warnock: q = 1/w is affine in (x, y).

Both list-priority algorithms reason about the space (x_pix, y_pix, q), q = 1/w: every
triangle is planar there (q is affine in screen space), "nearer" is simply "larger q"
(the eye is at q = +inf), and it is the quantity the z-buffer compares, so the three
algorithms break near-ties the same way. Tolerances live here, in one place.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.pipeline.raster import ScreenTriangles, barycentric_gradients

# relative depth tolerance: two q values closer than DEPTH_RTOL * max|q| count as equal
DEPTH_RTOL = 1e-9
# pixel tolerance: polygons that overlap by less than this many pixels count as touching
PIXEL_TOL = 1e-7
# (both are raised for float32 scenes to a few units in the last place: `*_tolerance`)


@dataclass
class DepthPlanes:
    """The plane of each triangle in (x, y, q): q(x, y) = q0 + qa (x - x0) + qb (y - y0).

    x0, y0, q0 : (n,) float, corner 0 of the triangle (the anchor)
    qa, qb : (n,) float, dq/dx and dq/dy
    """

    x0: np.ndarray
    y0: np.ndarray
    q0: np.ndarray
    qa: np.ndarray
    qb: np.ndarray

    def at(self, tri: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """q of the planes of `tri` at points (x, y); tri broadcasts against x and y."""
        return self.q0[tri] + self.qb[tri] * (y - self.y0[tri]) + \
            self.qa[tri] * (x - self.x0[tri])


def depth_planes(screen: ScreenTriangles) -> DepthPlanes:
    """Planes of all triangles; the gradients are the scanline core's (same arithmetic)."""
    tri = np.arange(len(screen))
    (l1x, l1y), (l2x, l2y) = barycentric_gradients(screen, tri)
    q = screen.q
    dq1, dq2 = q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]
    return DepthPlanes(screen.xy[:, 0, 0].copy(), screen.xy[:, 0, 1].copy(), q[:, 0].copy(),
                       dq1 * l1x + dq2 * l2x, dq1 * l1y + dq2 * l2y)


def depth_tolerance(screen: ScreenTriangles) -> float:
    """Absolute q tolerance of a scene: its largest |q| times DEPTH_RTOL, or 64 units in
    the last place of its float type if that is coarser (float32); 0 if empty."""
    if not len(screen):
        return 0.0
    rtol = max(DEPTH_RTOL, 64 * float(np.finfo(screen.q.dtype).eps))
    return rtol * float(np.abs(screen.q).max())


def pixel_tolerance(screen: ScreenTriangles) -> float:
    """Pixel tolerance of a scene: PIXEL_TOL, or 8 units in the last place of its largest
    coordinate if that is coarser (float32 coordinates of a large image)."""
    if not len(screen):
        return PIXEL_TOL
    ulp = float(np.finfo(screen.xy.dtype).eps) * max(1.0, float(np.abs(screen.xy).max()))
    return max(PIXEL_TOL, 8 * ulp)
