"""Benchmark: the three HSR algorithms on the Stanford bunny at 640x480 and 1920x1080.

Prints a table: render time after the mesh is loaded (median of --repeat runs, wall and
CPU of the process: the CPU time is steadier on a shared machine), the HSR part of it
(prepare + visibility, summed over bands), its factor against the z-buffer, and the
agreement of primitive ids with the z-buffer. A table, never an assertion.

    python benchmarks/bench_hsr.py [--repeat 3] [--sizes 640x480,1920x1080] [--shade phong]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from cg4render.geometry.mesh import load_object_mesh  # noqa: E402
from cg4render.render import RenderOptions, Stats, render_scene  # noqa: E402
from cg4render.scene import parse_yaml, scene_from_document  # noqa: E402

ALGORITHMS = ("zbuffer", "painter", "warnock")


def bunny_scene(width: int, height: int):
    mesh = os.path.join(os.path.dirname(HERE), "scenes", "meshes", "bunny.obj")
    text = (f"image: {{width: {width}, height: {height}}}\n"
            f"objects:\n  - mesh: {mesh}\n    transform: {{rotate: [0, 30, 0]}}\n")
    return scene_from_document(parse_yaml(text, "bench.yaml"), os.path.join(HERE, "bench.yaml"))


def run(scene, meshes, hsr: str, shade: str, cull: bool):
    stats = Stats()
    c0, t0 = time.process_time(), time.perf_counter()
    result = render_scene(scene, RenderOptions(hsr=hsr, shade=shade, cull=cull), stats,
                          meshes=meshes)
    total = time.perf_counter() - t0
    stats.cpu = time.process_time() - c0
    hsr_time = sum(v for k, v in stats.seconds.items()
                   if k.startswith(("hsr prepare", "visibility")))
    return total, hsr_time, result, stats


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sizes", default="640x480,1920x1080")
    ap.add_argument("--shade", default="phong")
    ap.add_argument("--no-cull", action="store_true")
    args = ap.parse_args(argv)
    print(f"{'size':<11}{'hsr':<9}{'render s':>10}{'cpu s':>8}{'hsr s':>9}{'x zbuf':>8}"
          f"{'same id %':>11}  counts")
    for size in args.sizes.split(","):
        width, height = (int(v) for v in size.split("x"))
        scene = bunny_scene(width, height)
        meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
        reference = None
        base = None
        for hsr in ALGORITHMS:
            runs = [run(scene, meshes, hsr, args.shade, not args.no_cull)
                    for _ in range(args.repeat)]
            total = statistics.median(r[0] for r in runs)
            hsr_time = statistics.median(r[1] for r in runs)
            cpu = statistics.median(r[3].cpu for r in runs)
            result, stats = runs[-1][2], runs[-1][3]
            if reference is None:
                reference, base = result, hsr_time
            same = 100.0 * float(np.mean(result.face == reference.face))
            c = stats.counts
            if hsr == "zbuffer":
                info = f"fragments {c.get('fragments', 0)}"
            elif hsr == "painter":
                info = (f"pairs {c['painter pairs']}, splits {c['painter splits']}, "
                        f"pieces {c['painter pieces']}, fragments {c.get('fragments', 0)}")
            else:
                info = (f"areas {c['warnock areas']}, levels {c['warnock levels']}, "
                        f"pixel-decided {c['warnock pixel']}")
            print(f"{size:<11}{hsr:<9}{total:>10.3f}{cpu:>8.3f}{hsr_time:>9.3f}"
                  f"{hsr_time / base:>8.2f}{same:>11.4f}  {info}", flush=True)


if __name__ == "__main__":
    main()
