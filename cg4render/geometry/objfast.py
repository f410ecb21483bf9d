"""A fast path for plain OBJ files (only `v x y z` and `f i j k` lines): numpy parsing.

trimesh's OBJ reader handles everything (texture coordinates, normals, polygons,
groups, materials) and takes most of a second on the bunny; a file that holds nothing
but vertices and triangles is read here in a few tens of milliseconds, to the same
arrays. Anything else, or anything odd (a bad number, an index out of range, a
non-finite coordinate), returns None and goes to trimesh, whose errors stay the same.
"""

from __future__ import annotations

import warnings

import numpy as np

# the whole line must be one of these (after the keyword, only numbers)
_VERTEX, _FACE = b"v ", b"f "


def read_simple_obj(path: str):
    """(vertices (v, 3) float64, faces (f, 3) int64) of a plain OBJ file, or None."""
    with open(path, "rb") as fh:
        data = fh.read()
    if b"\\" in data or b"\t" in data or b"\r" in data:
        return None  # line continuations, tabs, CR line ends: leave them to trimesh
    lines = data.split(b"\n")
    vertex_lines = [line[2:] for line in lines if line[:2] == _VERTEX]
    face_lines = [line[2:] for line in lines if line[:2] == _FACE]
    rest = len(lines) - len(vertex_lines) - len(face_lines)
    if rest != sum(1 for line in lines if not line.strip() or line[:1] == b"#"):
        return None  # other keywords (vn, vt, o, g, usemtl, ...): trimesh's job
    if not vertex_lines or not face_lines:
        return None
    # exactly three tokens on every line (no w, no vertex colours, no polygons)
    for group in (vertex_lines, face_lines):
        if set(map(len, map(bytes.split, group))) != {3}:
            return None
    vertices = _numbers(vertex_lines, np.float64)
    faces = _numbers(face_lines, np.int64)
    if vertices is None or faces is None:
        return None
    if vertices.size != 3 * len(vertex_lines) or faces.size != 3 * len(face_lines):
        return None  # a token numpy could not read
    vertices = vertices.reshape(-1, 3)
    faces = faces.reshape(-1, 3) - 1
    if faces.min() < 0 or faces.max() >= len(vertices):
        return None  # relative (negative) or out-of-range indices
    if not np.isfinite(vertices).all():
        return None
    # like trimesh, keep only the vertices some face uses (in file order)
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True
    if not used.all():
        vertices = vertices[used]
        faces = (np.cumsum(used) - 1)[faces]
    return vertices, faces


def _numbers(lines, dtype):
    """All whitespace-separated numbers of `lines`, parsed by numpy; None on any junk.

    numpy stops at the first token it cannot read (the caller checks the count).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return np.fromstring(b" ".join(lines), dtype=dtype, sep=" ")
        except (ValueError, TypeError, DeprecationWarning):
            return None
