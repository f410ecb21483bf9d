"""Back-face culling: drop faces whose normal points away from the eye (V . N >= 0)."""

from __future__ import annotations

import numpy as np


def front_facing(corners: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(f,) bool: True where the face is seen from its front.

    corners : (f, 3, 3) float world-space corners, counter-clockwise seen from the front.
    eye : (3,) float. V = a - eye runs from the eye to the face; N = (b - a) x (c - a);
    the face is a back face when V . N >= 0 (edge-on faces, V . N = 0, are culled too).
    """
    n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    v = corners[:, 0] - eye.astype(corners.dtype)
    return np.einsum("fi,fi->f", v, n) < 0


def front_facing_cross(a: np.ndarray, n: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """front_facing of faces with first corners a (f, 3) and N = (b - a) x (c - a) (f, 3)."""
    v = a - eye.astype(a.dtype)
    return np.einsum("fi,fi->f", v, n) < 0
