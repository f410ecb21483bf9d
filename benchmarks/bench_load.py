"""Mesh loading and PNG writing: wall and CPU time (medians of repeats), peak memory per byte.

    python benchmarks/bench_load.py [--repeat N]

Loading rows: the bunny OBJ (35k vertices), read by the compiled scan and by numpy
(CG4RENDER_KERNELS=numpy), a 100k-face torus as binary PLY (one list size), the same with
every other face a quad (mixed list sizes), and the torus as ASCII PLY. The peak is the
largest memory numpy and Python hold at once (tracemalloc) while a child process loads
the file, over the file's size (the cost per byte stated in docs/stability.md).

Writing rows: `io.image.write_png` of the bunny rendered at 1920x1080 (float32, as the
GL reference writes it, and float64, as `Image.save` does), split into the sRGB codes
(`png_pixels`) and the deflate and file (`write_pixels`), at the writer's zlib level and
filter and at libpng's default (level 6, adaptive filters) for the size it saves.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from common import BUNNY, format_table, median_time, torus_mesh

PEAK = """
import sys, tracemalloc
from cg4render.geometry.mesh import load_mesh_file
import cg4render.geometry.objfast, trimesh   # imported before, so not counted
tracemalloc.start()
load_mesh_file(sys.argv[1], "bench.yaml", 1)
print(tracemalloc.get_traced_memory()[1])
"""


def write_ply(path: str, vertices, faces, encoding: str) -> None:
    """faces : list of index arrays (triangles and quads)."""
    sizes = {len(f) for f in faces}
    head = (f"ply\nformat {encoding} 1.0\nelement vertex {len(vertices)}\n"
            "property float x\nproperty float y\nproperty float z\n"
            f"element face {len(faces)}\nproperty list uchar int vertex_indices\n"
            "end_header\n").encode()
    with open(path, "wb") as fh:
        fh.write(head)
        if encoding == "ascii":
            fh.write("".join(f"{x:.6g} {y:.6g} {z:.6g}\n" for x, y, z in vertices).encode())
            fh.write("".join(f"{len(f)} " + " ".join(map(str, f)) + "\n"
                             for f in faces).encode())
            return
        fh.write(np.asarray(vertices, "<f4").tobytes())
        if len(sizes) == 1:
            k = sizes.pop()
            rec = np.zeros(len(faces), [("n", "u1"), ("i", "<i4", (k,))])
            rec["n"], rec["i"] = k, np.asarray(faces)
            fh.write(rec.tobytes())
        else:
            fh.write(b"".join(np.uint8(len(f)).tobytes() + np.asarray(f, "<i4").tobytes()
                              for f in faces))


def cpu_ms(fn, repeat):
    """Median CPU milliseconds of fn()."""
    return median_time(fn, repeat=repeat, clock=time.process_time)[0] * 1e3


def png_rows(repeat: int, folder: str) -> list:
    """Rows of the PNG table: the bunny at 1920x1080, encoded and written."""
    from common import scene_for

    from cg4render.io import image
    from cg4render.render import RenderOptions, render_scene

    rgb64 = render_scene(scene_for(BUNNY), RenderOptions()).rgb
    path = os.path.join(folder, "bunny.png")
    rows = []
    for label, rgb in (("float32", rgb64.astype(np.float32)), ("float64", rgb64)):
        codes = image.png_pixels(rgb)
        encode = cpu_ms(lambda r=rgb: image.png_pixels(r), repeat)
        for level, extra in (("level 3, up filter (the writer's)", image.PNG_EXTRA),
                             ("level 6, adaptive (libpng's default)", {})):
            deflate = cpu_ms(lambda c=codes, e=extra: image.write_pixels(path, c, extra=e),
                             repeat)
            rows.append([label, level, f"{encode:.1f}", f"{deflate:.1f}",
                         f"{encode + deflate:.1f}", os.path.getsize(path)])
    return rows


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    from cg4render.errors import UserError
    from cg4render.geometry.mesh import load_mesh_file
    from cg4render.kernels import KERNELS_ENV

    torus = torus_mesh(100_000)
    tri = [f for f in torus.faces]
    # every other pair of triangles (a, d, c) + (a, c, b) as one quad (a, d, c, b)
    half = len(torus.faces) // 2
    mixed = [np.array([*torus.faces[i], torus.faces[half + i][2]]) if i % 2 else
             torus.faces[i] for i in range(half)] + \
        [torus.faces[half + i] for i in range(half) if not i % 2]
    with tempfile.TemporaryDirectory() as tmp:
        files = [("bunny OBJ, 35k vertices", BUNNY),
                 ("bunny OBJ, numpy reader", BUNNY)]
        for name, faces, encoding in [("torus binary PLY, 100k triangles", tri,
                                       "binary_little_endian"),
                                      ("torus binary PLY, triangles + quads", mixed,
                                       "binary_little_endian"),
                                      ("torus ASCII PLY, 100k triangles", tri, "ascii")]:
            path = os.path.join(tmp, name.split(",")[0].replace(" ", "_") +
                                ("_mixed" if faces is mixed else "") + ".ply")
            write_ply(path, torus.vertices, faces, encoding)
            files.append((name, path))
        rows = []
        for name, path in files:
            if "numpy" in name:
                os.environ[KERNELS_ENV] = "numpy"        # the child of PEAK inherits it
            else:
                os.environ.pop(KERNELS_ENV, None)
            try:
                load_mesh_file(path, "bench.yaml", 1)
            except UserError as exc:
                rows.append([name, f"{os.path.getsize(path) / 1e6:.2f}", "refused", "", "",
                             str(exc).rsplit(": ", 1)[-1][:30]])
                continue
            wall, mesh = median_time(lambda p=path: load_mesh_file(p, "bench.yaml", 1),
                                     repeat=args.repeat)
            cpu, _ = median_time(lambda p=path: load_mesh_file(p, "bench.yaml", 1),
                                 repeat=args.repeat, clock=time.process_time)
            size = os.path.getsize(path)
            peak = int(subprocess.run([sys.executable, "-c", PEAK, path],
                                          capture_output=True, text=True,
                                          check=True).stdout.split()[-1])
            rows.append([name, f"{size / 1e6:.2f}", len(mesh.faces), f"{wall * 1e3:.1f}",
                         f"{cpu * 1e3:.1f}", f"{peak / size:.1f}"])
        os.environ.pop(KERNELS_ENV, None)
        png = png_rows(args.repeat, tmp)
    print(f"Mesh loading (median of {args.repeat}; ms)")
    print(format_table(["file", "MB", "faces", "wall ms", "CPU ms", "peak / file size"],
                       rows))
    print()
    print(f"PNG write, the bunny at 1920x1080, 8 bit (median CPU ms of {args.repeat})")
    print(format_table(["image", "zlib", "sRGB codes", "deflate + file", "total", "bytes"],
                       png))


if __name__ == "__main__":
    main()
