"""Batches: 100 scenes of 320x240 in one command against one command per scene.

    python benchmarks/bench_batch.py            # 100 scenes; 20 separate commands, scaled
    python benchmarks/bench_batch.py --quick    # 30 scenes

The scenes are generated: primitives and the Utah teapot, each with its own rotation,
material and lights. "Beyond the scenes" is a command's wall time less the scenes' own
render_to_file seconds (load, render, write, as `--stats` reports them), per scene:
start-up included. The per-scene overhead of the batch itself (planning, the back end,
the results) is measured in this process: `run_batch` less its scenes' own seconds.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import MESHES, format_table  # noqa: E402

CLI = os.path.join(os.path.dirname(sys.executable), "cg4render")
OBJECTS = ["primitive: icosphere\n    subdivisions: 3", "primitive: torus", "primitive: cube",
           f"mesh: {os.path.join(MESHES, 'teapot.obj')}", "primitive: cylinder"]


def write_scenes(folder: str, n: int) -> list:
    """n small scene files in `folder`, each a little different."""
    paths = []
    for i in range(n):
        text = (f"image: {{width: 320, height: 240}}\n"
                f"lights:\n"
                f"  - {{type: ambient, color: [0.1, 0.1, 0.1]}}\n"
                f"  - {{type: directional, direction: [-0.4, -0.6, -1], color: [0.8, 0.8, 0.8]}}\n"
                f"  - {{type: point, position: [2, 3, {2 + i % 5}], color: [0.5, 0.5, 0.4]}}\n"
                f"objects:\n"
                f"  - {OBJECTS[i % len(OBJECTS)]}\n"
                f"    material: {{color: [0.8, {0.2 + 0.6 * (i % 7) / 6:.3f}, 0.3], ks: 0.3}}\n"
                f"    transform: {{rotate: [{(i * 37) % 360}, {(i * 53) % 360}, 0]}}\n")
        path = os.path.join(folder, f"s{i:03d}.yaml")
        with open(path, "w") as fh:
            fh.write(text)
        paths.append(path)
    return paths


def wall(cmd) -> tuple:
    """(wall seconds, stdout) of a command that must succeed."""
    t0 = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return time.perf_counter() - t0, out


def scene_seconds(stats_output: str) -> float:
    """The sum of the per-scene seconds in `--stats` output ("wrote ... (WxH, S s)")."""
    return sum(float(s) for s in re.findall(r"\(\d+x\d+, ([0-9.]+) s\)", stats_output))


def in_process_overhead(scenes, out_dir) -> float:
    """Seconds per scene that run_batch spends beyond its scenes' render_to_file calls."""
    from cg4render.render import RenderOptions
    from cg4render.tools.batch import plan, run_batch

    jobs = plan(scenes, out_dir + "/", RenderOptions())
    run_batch(jobs[:2])                       # imports, trimesh among them
    t0 = time.perf_counter()
    results = run_batch(jobs)
    total = time.perf_counter() - t0
    return (total - sum(r["seconds"] for r in results)) / len(jobs)


def dask_batch(scenes, out_dir) -> float | None:
    """Wall seconds of the batch on a 2-worker Dask LocalCluster (started beforehand)."""
    try:
        import distributed
    except ImportError:
        return None
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  worker_dashboard_address=None) as cluster:
        cmd = [CLI, *scenes, "-o", out_dir + "/", "-q", "--scheduler", cluster.scheduler_address]
        wall(cmd)   # the workers import cg4render on their first scenes
        return wall(cmd)[0]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    n = 30 if args.quick else 100
    separate_n = 10 if args.quick else 20
    with tempfile.TemporaryDirectory() as tmp:
        scenes = write_scenes(tmp, n)
        out = os.path.join(tmp, "out")
        one, stats_out = wall([CLI, *scenes, "-o", out + "/", "--stats"])
        own = scene_seconds(stats_out)
        alone, alone_out = wall([CLI, scenes[0], "-o", out + "/", "--stats"])
        start_up = alone - scene_seconds(alone_out)
        per_scene = in_process_overhead(scenes, out)
        t0 = time.perf_counter()
        for s in scenes[:separate_n]:
            subprocess.run([CLI, s, "-o", os.path.join(tmp, "single.png"), "-q"], check=True)
        separate = (time.perf_counter() - t0) * n / separate_n
        two, _ = wall([CLI, *scenes, "-o", out + "/", "-q", "-j", "2"])
        on_dask = dask_batch(scenes, out)
    rows = [["one command", f"{one:.2f}", f"{one / n * 1e3:.1f}", f"{(one - own) / n * 1e3:.1f}"],
            [f"{n} separate commands ({separate_n} run, scaled)", f"{separate:.2f}",
             f"{separate / n * 1e3:.1f}", f"{(separate - own) / n * 1e3:.1f}"],
            ["one command, -j 2", f"{two:.2f}", f"{two / n * 1e3:.1f}", ""],
            ["one command, Dask LocalCluster of 2 workers",
             f"{on_dask:.2f}" if on_dask else "skipped: no distributed",
             f"{on_dask / n * 1e3:.1f}" if on_dask else "", ""]]
    print(f"{n} scenes of 320x240 (primitives and the teapot, 3 lights, Phong) to PNG; the "
          f"scenes' own load + render + write: {own / n * 1e3:.1f} ms each (one command)")
    print(format_table(["case", "wall s", "ms per scene", "beyond the scenes, ms per scene"],
                       rows))
    print(f"start-up of one command (a batch of one scene, beyond the scene): "
          f"{start_up * 1e3:.0f} ms; the batch's own overhead per scene (in process, beyond "
          f"render_to_file): {per_scene * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
