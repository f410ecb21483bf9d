"""The normals of a render, part by part: face normals, welded positions, the corners by
position and their smoothing groups (the compiled kernel `normals`).

    python benchmarks/bench_normals.py            # icosphere (1.3M faces), bunny (welded
                                                  # and not), Nefertiti
    python benchmarks/bench_normals.py --quick    # fewer repeats

CPU ms of one thread (medians), the world positions of bench_llvmpipe.py's view (rotated
20, 30, 0 degrees), crease angle 30 degrees; a table, no assertion.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_llvmpipe import icosphere_mesh  # noqa: E402
from common import BUNNY, MESHES, format_table, median_time  # noqa: E402

CREASE_ANGLE = 30.0


def world_meshes():
    """(name, vertices (v, 3) float64, faces (f, 3) int64) in bench_llvmpipe's view."""
    from cg4render.geometry.mesh import load_mesh_file, rotation_xyz

    rotation = rotation_xyz((20.0, 30.0, 0.0))
    ico = icosphere_mesh(8)
    yield "icosphere", ico.vertices @ rotation.T, ico.faces
    for name, path in (("bunny", BUNNY), ("Nefertiti", os.path.join(MESHES, "nefertiti.obj"))):
        m = load_mesh_file(path, path, None)
        vertices = np.asarray(m.vertices, np.float64) @ rotation.T
        yield name, vertices, np.asarray(m.faces, np.int64)
        if name == "bunny":   # every face its own vertices: the weld's repeated positions
            yield ("bunny unwelded", vertices[m.faces].reshape(-1, 3),
                   np.arange(3 * len(m.faces), dtype=np.int64).reshape(-1, 3))


def part_times(vertices, faces, repeat: int) -> dict:
    """CPU ms of each part of the normals of one mesh."""
    from cg4render.geometry.mesh import mesh_face_normals, shared_position_groups
    from cg4render.geometry.normals import crease_normals, kernel_corner_groups
    from cg4render.kernels import kernel

    def ms(fn):
        return 1e3 * median_time(fn, repeat=repeat, clock=time.process_time)[0]

    compiled = kernel("normals")
    face_n = mesh_face_normals(vertices, faces)
    welded = shared_position_groups(vertices)
    position = (faces if welded is None else welded[faces]).reshape(-1)
    start = np.empty(int(position.max()) + 2, np.int64)
    order = np.empty(len(position), np.int32)
    most = compiled.position_corners(position, start, order)

    def groups():
        return kernel_corner_groups(compiled, start, order, position, faces.reshape(-1),
                                    face_n, CREASE_ANGLE, len(vertices), most,
                                    np.empty((2 * len(start) + 64, 3), face_n.dtype))

    return {
        "face normals": ms(lambda: mesh_face_normals(vertices, faces)),
        "welded positions": ms(lambda: shared_position_groups(vertices)),
        "corners by position": ms(lambda: compiled.position_corners(position, start, order)),
        "smoothing groups": ms(groups),
        "crease_normals": ms(lambda: crease_normals(vertices, faces, face_n, CREASE_ANGLE)),
        "all": ms(lambda: crease_normals(vertices, faces, mesh_face_normals(vertices, faces),
                                         CREASE_ANGLE)),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 repeats instead of 7")
    args = parser.parse_args()
    from cg4render.kernels import kernel

    if kernel("normals") is None:
        print("normals: skipped (the compiled kernel is not built, or CG4RENDER_KERNELS=numpy)")
        return
    repeat = 3 if args.quick else 7
    rows, header = [], None
    for name, vertices, faces in world_meshes():
        for dtype in (np.float64, np.float32):
            if dtype is np.float32 and name != "icosphere":
                continue
            times = part_times(np.ascontiguousarray(vertices, dtype), faces, repeat)
            header = header or ["mesh", "precision", *times]
            rows.append([name, np.dtype(dtype).name, *(f"{t:.1f}" for t in times.values())])
    print(f"normals, CPU ms of one thread (medians of {repeat}), crease angle {CREASE_ANGLE:g}")
    print(format_table(header, rows))


if __name__ == "__main__":
    main()
