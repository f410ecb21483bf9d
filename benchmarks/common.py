"""Shared benchmark helpers: generated meshes, scenes, median timings, peak memory."""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MESHES = os.path.join(ROOT, "scenes", "meshes")
BUNNY = os.path.join(MESHES, "bunny.obj")


def torus_mesh(n_triangles: int, major: float = 1.0, minor: float = 0.4):
    """A closed torus of about `n_triangles` triangles (2 per grid quad), as a Mesh.

    The grid is u x v quads with u = 2 v, so the triangles are close to equilateral.
    """
    from cg4render.geometry.mesh import Mesh

    v_sections = max(3, int(round(np.sqrt(n_triangles / 4.0))))
    u_sections = 2 * v_sections
    u = np.arange(u_sections) * (2 * np.pi / u_sections)
    v = np.arange(v_sections) * (2 * np.pi / v_sections)
    uu, vv = np.meshgrid(u, v, indexing="ij")                       # (U, V)
    ring = major + minor * np.cos(vv)
    vertices = np.stack([ring * np.cos(uu), minor * np.sin(vv), ring * np.sin(uu)],
                        axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(u_sections), np.arange(v_sections), indexing="ij")
    a = i * v_sections + j
    b = ((i + 1) % u_sections) * v_sections + j
    c = ((i + 1) % u_sections) * v_sections + (j + 1) % v_sections
    d = i * v_sections + (j + 1) % v_sections
    # outward counter-clockwise: (a, d, c) and (a, c, b)
    faces = np.concatenate([np.stack([a, d, c], -1).reshape(-1, 3),
                            np.stack([a, c, b], -1).reshape(-1, 3)])
    return Mesh(vertices, faces.astype(np.int64))


def scene_for(mesh_path: str | None = None, width: int = 1920, height: int = 1080,
              rotate=(20.0, 30.0, 0.0)):
    """A Scene with one object (the mesh file, or a placeholder for a generated mesh)."""
    import yaml

    from cg4render.scene import parse_yaml, scene_from_document

    obj = {"mesh": mesh_path} if mesh_path else {"primitive": "cube"}
    obj["material"] = {"color": [0.8, 0.5, 0.3], "ka": 0.1, "kd": 0.7, "ks": 0.25,
                       "shininess": 32}
    obj["transform"] = {"rotate": list(rotate)}
    doc = {"image": {"width": width, "height": height}, "objects": [obj]}
    path = os.path.join(ROOT, "scenes", "bench.yaml")
    return scene_from_document(parse_yaml(yaml.safe_dump(doc), path), path)


def median_time(fn, repeat: int = 5, warmup: int = 1, clock=time.perf_counter):
    """(median seconds, last result) of `repeat` calls after `warmup` calls.

    clock : time.perf_counter (wall) or time.process_time (CPU of this process).
    """
    result = None
    for _ in range(warmup):
        result = fn()
    times = []
    for _ in range(repeat):
        t0 = clock()
        result = fn()
        times.append(clock() - t0)
    return statistics.median(times), result


def format_table(header, rows) -> str:
    """A plain-text table with right-aligned columns."""
    cells = [[str(h) for h in header]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in
                       enumerate(zip(r, widths))) for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
