"""The Mesh record: vertices, faces and the file's normals, in object space (a leaf)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Mesh:
    """A triangle mesh in object space.

    vertices : (v, 3) float64
    faces : (f, 3) int64, counter-clockwise seen from outside
    vertex_normals : (v, 3) float64 unit normals from the file, or None
    """

    vertices: np.ndarray
    faces: np.ndarray
    vertex_normals: np.ndarray | None = None
