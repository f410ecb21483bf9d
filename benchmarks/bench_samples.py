"""Anti-aliasing cost: the bunny (scenes/default.yaml) at 1920x1080, Phong, to a PNG.

Each case runs in a child process (median wall and CPU seconds of `--repeat` children,
the whole command's work: loading the mesh included; and the child's peak resident
memory), N = 1 beside MSAA at 4, 16 and 64 samples and SSAA at 4 and 16; then 16
samples at 3840x2160 for the memory bound. Targets (issue 12): MSAA 4 within
2x and MSAA 16 within 4x the time of N = 1; 16 samples at 3840x2160 under 1.5 GB.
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

from common import ROOT, format_table

PYTHON = sys.executable
SCENE = os.path.join(ROOT, "scenes", "default.yaml")
CASES = [(1, "msaa"), (4, "msaa"), (16, "msaa"), (64, "msaa"), (4, "ssaa"), (16, "ssaa")]
TARGET = {(4, "msaa"): 2.0, (16, "msaa"): 4.0}


def child(samples: int, aa: str, width: int, height: int) -> dict:
    """One render to a PNG in this process: wall and CPU seconds, peak resident bytes."""
    from bench_core import peak_resident_bytes

    from cg4render.render import RenderOptions, render_to_file

    with tempfile.TemporaryDirectory() as tmp:
        options = RenderOptions(width=width, height=height, samples=samples, aa=aa,
                                shade="phong")
        t0, c0 = time.perf_counter(), time.process_time()
        render_to_file(SCENE, os.path.join(tmp, "out.png"), options)
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"seconds": seconds, "cpu": cpu, "peak_bytes": peak_resident_bytes()}


def render_child(samples: int, aa: str, repeat: int) -> dict:
    """Render after load on one thread, to a PNG, `repeat` times after a first run:
    median CPU seconds (the figure that holds still on a shared machine)."""
    from cg4render.geometry.mesh import load_object_mesh
    from cg4render.render import RenderOptions, render_to_file
    from cg4render.scene import load_scene

    meshes = [load_object_mesh(o, SCENE) for o in load_scene(SCENE).objects]
    options = RenderOptions(width=1920, height=1080, samples=samples, aa=aa, shade="phong",
                            threads=1)
    cpu = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeat + 1):
            c0 = time.process_time()
            render_to_file(SCENE, os.path.join(tmp, "out.png"), options, meshes=meshes)
            cpu.append(time.process_time() - c0)
    return {"cpu": statistics.median(cpu[1:])}


def run_child(*args) -> dict:
    out = subprocess.run([PYTHON, __file__, *map(str, args)], check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--child", nargs=4, metavar=("N", "AA", "W", "H"))
    parser.add_argument("--render-child", nargs=2, metavar=("N", "AA"))
    args = parser.parse_args(argv)
    if args.child:
        n, aa, w, h = args.child
        print(json.dumps(child(int(n), aa, int(w), int(h))))
        return
    if args.render_child:
        n, aa = args.render_child
        print(json.dumps(render_child(int(n), aa, args.repeat)))
        return
    rows, base = [], None
    for samples, aa in CASES:
        runs = [run_child("--child", samples, aa, 1920, 1080) for _ in range(args.repeat)]
        seconds = statistics.median(r["seconds"] for r in runs)
        cpu = statistics.median(r["cpu"] for r in runs)
        base = base or (seconds, cpu)
        target = TARGET.get((samples, aa))
        rows.append([f"{aa if samples > 1 else '-'} {samples}", f"{seconds:.2f}",
                     f"{seconds / base[0]:.2f}x", f"{cpu:.2f}", f"{cpu / base[1]:.2f}x",
                     f"{target:.0f}x" if target else "",
                     f"{max(r['peak_bytes'] for r in runs) / 2**20:.0f}"])
    print("bunny 1920x1080 Phong to PNG, child processes "
          f"(median of {args.repeat}; the machine may be shared)")
    print(format_table(["samples", "wall s", "vs N=1", "CPU s", "vs N=1", "target",
                        "peak MiB"], rows))
    rows, base = [], None
    for samples, aa in CASES:
        cpu = run_child("--render-child", samples, aa, "--repeat", args.repeat)["cpu"]
        base = base or cpu
        target = TARGET.get((samples, aa))
        rows.append([f"{aa if samples > 1 else '-'} {samples}", f"{cpu:.2f}",
                     f"{cpu / base:.2f}x", f"{target:.0f}x" if target else ""])
    print()
    print(f"render after load, one thread, to PNG (median CPU s of {args.repeat})")
    print(format_table(["samples", "CPU s", "vs N=1", "target"], rows))
    big = run_child("--child", 16, "msaa", 3840, 2160)
    print()
    print(format_table(["case", "wall s", "CPU s", "peak MiB", "target MiB"],
                       [["msaa 16, 3840x2160", f"{big['seconds']:.2f}", f"{big['cpu']:.2f}",
                         f"{big['peak_bytes'] / 2**20:.0f}", "1536"]]))


if __name__ == "__main__":
    main()
