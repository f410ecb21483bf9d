"""Benchmark: every HSR algorithm on transmitting scenes, time and peak memory.

The Stanford bunny at opacity 0.3 (depth complexity up to ~10, no culling for glass)
and 50 overlapping translucent icospheres, at 1920x1080 with Phong shading. Each run is
a child process (so its peak resident memory is its own); the table gives the median
wall time of --repeat runs, the HSR part (prepare + visibility, summed over bands), the
peak RSS, the fragments composited, the longest list, and the largest difference from
the z-buffer's image. A table, never an assertion.

    python benchmarks/bench_glass.py [--repeat 3] [--size 1920x1080] [--shade phong]
                                     [--samples 1] [--aa msaa]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

ALGORITHMS = ("zbuffer", "abuffer", "painter", "warnock")


def bunny_text(width: int, height: int) -> str:
    mesh = os.path.join(ROOT, "scenes", "meshes", "bunny.obj")
    return (f"image: {{width: {width}, height: {height}}}\n"
            "materials:\n  glass: {color: [0.8, 0.5, 0.3], opacity: 0.3}\n"
            f"objects:\n  - mesh: {mesh}\n    material: glass\n"
            "    transform: {rotate: [0, 30, 0]}\n")


def spheres_text(width: int, height: int, n: int = 50, seed: int = 5) -> str:
    """n icospheres (320 faces each), radius 0.2..0.5, opacity 0.2..0.8, in [-1, 1]^3."""
    rng = np.random.default_rng(seed)
    objects = "".join(
        f"  - primitive: icosphere\n    subdivisions: 2\n    radius: {r:.3f}\n"
        f"    material: {{color: {np.round(c, 3).tolist()}, opacity: {o:.3f}}}\n"
        f"    transform: {{translate: {np.round(t, 3).tolist()}}}\n"
        for r, c, o, t in zip(rng.uniform(0.2, 0.5, n), rng.uniform(0, 1, (n, 3)),
                              rng.uniform(0.2, 0.8, n), rng.uniform(-1, 1, (n, 3))))
    return f"image: {{width: {width}, height: {height}}}\nobjects:\n{objects}"


SCENES = {"bunny 0.3": bunny_text, "50 spheres": spheres_text}


def child(path: str, hsr: str, shade: str, out: str, samples: str, aa: str) -> None:
    """One render in this process; prints its numbers as JSON."""
    from bench_core import peak_resident_bytes

    from cg4render.render import RenderOptions, render_scene
    from cg4render.scene import load_scene

    scene = load_scene(path)
    t0 = time.perf_counter()
    result = render_scene(scene, RenderOptions(hsr=hsr, shade=shade, samples=int(samples),
                                               aa=aa))
    seconds = time.perf_counter() - t0
    np.save(out, result.rgb)
    s = result.stats
    print(json.dumps({
        "seconds": seconds, "peak": peak_resident_bytes(),
        "hsr": sum(v for k, v in s.seconds.items() if k.startswith(("hsr prepare",
                                                                      "visibility"))),
        "fragments": s.counts.get("layer fragments", 0),
        "max_layers": s.counts.get("max layers", 0)}))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--shade", default="phong")
    ap.add_argument("--samples", type=int, default=1, help="samples per pixel (1, 4, 16, 64)")
    ap.add_argument("--aa", default="msaa", help="with samples: msaa or ssaa")
    ap.add_argument("--child", nargs=6, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return child(*args.child)
    width, height = (int(v) for v in args.size.split("x"))
    print(f"{'scene':<12}{'hsr':<9}{'render s':>10}{'hsr s':>8}{'peak MiB':>10}"
          f"{'fragments':>12}{'max list':>10}{'max |diff|':>12}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in SCENES.items():
            path = os.path.join(tmp, "scene.yaml")
            with open(path, "w") as fh:
                fh.write(text(width, height))
            reference = None
            for hsr in ALGORITHMS:
                out = os.path.join(tmp, f"{hsr}.npy")
                runs = [json.loads(subprocess.run(
                    [sys.executable, __file__, "--child", path, hsr, args.shade, out,
                     str(args.samples), args.aa],
                    check=True, capture_output=True, text=True, cwd=HERE
                ).stdout.strip().splitlines()[-1]) for _ in range(args.repeat)]
                rgb = np.load(out)
                reference = rgb if reference is None else reference
                med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
                print(f"{name:<12}{hsr:<9}{med['seconds']:>10.2f}{med['hsr']:>8.2f}"
                      f"{med['peak'] / 2 ** 20:>10.0f}{int(med['fragments']):>12}"
                      f"{int(med['max_layers']):>10}"
                      f"{float(np.abs(rgb - reference).max()):>12.2e}", flush=True)


if __name__ == "__main__":
    main()
