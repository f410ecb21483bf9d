"""Core speed and memory: the issue's target cases, timed as medians (tables, never asserts).

    python benchmarks/bench_core.py            # every case
    python benchmarks/bench_core.py --quick    # fewer repeats, no 16k image

Peak memory and whole-command cases run in a child process, so each measures only itself.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import BUNNY, ROOT, format_table, median_time, scene_for, torus_mesh  # noqa: E402

PYTHON = sys.executable
CLI = os.path.join(os.path.dirname(PYTHON), "cg4render")


def render_after_load(mesh, width, height, threads, repeat):
    """Median seconds of render_scene with the mesh already loaded, and its stats."""
    from cg4render.geometry.mesh import load_object_mesh
    from cg4render.render import RenderOptions, render_scene

    scene = scene_for(mesh if isinstance(mesh, str) else None, width, height)
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects] \
        if isinstance(mesh, str) else [mesh]
    options = RenderOptions(threads=threads, keep_buffers=False)
    seconds, result = median_time(lambda: render_scene(scene, options, meshes=meshes), repeat)
    return seconds, result.stats


def whole_command(repeat):
    """Median wall seconds of `cg4render scenes/default.yaml -o x.png` (bunny, 640x480)."""
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bunny.png")
        cmd = [CLI, os.path.join(ROOT, "scenes", "default.yaml"), "-o", out, "-q"]
        subprocess.run(cmd, check=True)
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True)
            times.append(time.perf_counter() - t0)
    times.sort()
    return times[len(times) // 2]


IMPORT_CHECK = """
import sys, time, tempfile, os
t0 = time.perf_counter()
from cg4render.cli import main
t1 = time.perf_counter()
from cg4render.render import RenderOptions, render_to_file
with tempfile.TemporaryDirectory() as tmp:
    render_to_file(sys.argv[1], os.path.join(tmp, "x.png"), RenderOptions())
t2 = time.perf_counter()
heavy = [m for m in ("trimesh", "cg4render.color", "cg4render.tools.compare", "cg4render.post.halftone",
                     "scipy", "matplotlib") if m in sys.modules]
print(f"{t1 - t0:.3f} {t2 - t1:.3f} {','.join(heavy) or '-'}")
"""


def start_up(repeat):
    """Median seconds of an empty interpreter, of importing the CLI; modules loaded."""
    def wall(cmd):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            times.append(time.perf_counter() - t0)
        return sorted(times)[len(times) // 2], out
    bare, _ = wall([PYTHON, "-c", "pass"])
    _, out = wall([PYTHON, "-c", IMPORT_CHECK, os.path.join(ROOT, "scenes", "default.yaml")])
    cli_import, render_and_imports, heavy = out.split()
    return bare, float(cli_import), float(render_and_imports), heavy


def child(case: str, width: int, height: int, n_triangles: int) -> dict:
    """Run one render to a PNG in this process; report seconds and peak RSS."""
    from cg4render.render import RenderOptions, render_to_file

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out.png")
        options = RenderOptions(width=width, height=height, max_pixels=1 << 40)
        if case == "torus":
            scene_path = os.path.join(tmp, "scene.yaml")
            with open(scene_path, "w") as fh:
                fh.write("objects:\n  - primitive: cube\n")
            mesh = torus_mesh(n_triangles)
            t0 = time.perf_counter()
            render_to_file(scene_path, out, options, meshes=[mesh])
        else:
            t0 = time.perf_counter()
            render_to_file(os.path.join(ROOT, "scenes", "default.yaml"), out, options)
        seconds = time.perf_counter() - t0
        size = os.path.getsize(out)
    return {"seconds": seconds, "peak_bytes": peak_resident_bytes(), "png_bytes": size}


def peak_resident_bytes() -> int:
    """This process's peak resident memory (VmHWM; ru_maxrss would include the parent's
    peak, which Linux carries across fork and exec)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def run_child(case, width, height, n_triangles=0) -> dict:
    out = subprocess.run([PYTHON, __file__, "--child", case, str(width), str(height),
                          str(n_triangles)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def two_thread_speedup(make_work) -> float:
    """Wall time of one work() run twice on one thread over two run at once on two
    threads; `make_work()` gives a work() with memory of its own (its output arrays).

    Each work() is called once before it is timed, and the two threads start their
    timed call together (a barrier): what is timed is the work, not a thread's start,
    nor the first touch of fresh memory, whose page faults two threads on this virtual
    machine take up to 5x slower than one (an allocating np.sin read 0.15-0.44x).
    """
    import threading

    work = make_work()
    work()
    t0 = time.perf_counter()
    work()
    work()
    serial = time.perf_counter() - t0
    ready = threading.Barrier(3)

    def run():
        own = make_work()
        own()                       # its memory touched
        ready.wait()
        own()

    threads = [threading.Thread(target=run) for _ in range(2)]
    for t in threads:
        t.start()
    ready.wait()
    t0 = time.perf_counter()
    for t in threads:
        t.join()
    return serial / (time.perf_counter() - t0)


def parallel_probe() -> float:
    """Speed-up of two threads of np.sin over one: how much of a second core is free."""
    import numpy as np

    a = np.random.default_rng(0).random(2_000_000)

    def make_work():
        out = np.empty_like(a)
        return lambda: [np.sin(a, out=out) for _ in range(10)]

    return two_thread_speedup(make_work)


def streaming_probe() -> float:
    """Speed-up of two threads of np.add over one on arrays of 64 MB, every add streaming
    from memory: bound by what the two cores share (the memory bus, the last-level
    cache), not by the cores. Where it reads well below parallel_probe, a render's
    large arrays cannot run twice as fast on two threads either."""
    import numpy as np

    def make_work():
        a, b = np.ones(8_388_608), np.ones(8_388_608)
        out = np.empty_like(a)
        return lambda: [np.add(a, b, out=out) for _ in range(24)]

    return two_thread_speedup(make_work)


def probe_text() -> str:
    """The probes, as the tables' headers print them."""
    return (f"two threads against one right now: np.sin {parallel_probe():.2f}x, np.add "
            f"streaming 64 MB arrays {streaming_probe():.2f}x (2.0 = a free second core, "
            f"and memory that keeps up with both)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--child", nargs=4, metavar=("CASE", "W", "H", "N"))
    args = parser.parse_args(argv)
    if args.child:
        case, w, h, n = args.child
        print(json.dumps(child(case, int(w), int(h), int(n))))
        return
    repeat = 3 if args.quick else 5

    rows = []
    for label, mesh, target in [("bunny 69k tris", BUNNY, 0.15),
                                ("torus 1M tris", torus_mesh(1_000_000), 0.6)]:
        for threads in (1, 2):
            seconds, stats = render_after_load(mesh, 1920, 1080, threads,
                                               repeat if isinstance(mesh, str) else 3)
            rows.append([label, "1920x1080", threads, f"{seconds:.3f}", f"{target:.2f}",
                         stats.counts.get("fragments", 0),
                         stats.counts.get("visible pixels", 0)])
    print(f"render after load (z-buffer, Phong), median seconds; {probe_text()}")
    print(format_table(["case", "size", "threads", "seconds", "target", "fragments",
                        "visible px"], rows))
    print()

    seconds = whole_command(repeat)
    bare, cli_import, rest, heavy = start_up(repeat)
    print("whole command: cg4render scenes/default.yaml -o out.png (bunny 640x480)")
    print(format_table(["case", "seconds", "target"],
                       [["bunny 640x480 PNG, whole command", f"{seconds:.3f}", "1.00"],
                        ["  python -c pass", f"{bare:.3f}", ""],
                        ["  import cg4render.cli", f"{cli_import:.3f}", ""],
                        ["  imports + load + render + write", f"{rest:.3f}", ""]]))
    print(f"heavy modules imported for this PNG: {heavy}")
    print()

    mem_cases = [("torus", 3840, 2160, 1_000_000, "1.5 GB")]
    if not args.quick:
        mem_cases.append(("bunny", 16384, 16384, 0, "bounded"))
    rows = []
    for case, w, h, n, target in mem_cases:
        r = run_child(case, w, h, n)
        rows.append([f"{case} {n or ''}".strip(), f"{w}x{h}", f"{r['seconds']:.2f}",
                     f"{r['peak_bytes'] / 2**20:.0f}", target])
    print("render to PNG in a child process: peak resident memory")
    print(format_table(["case", "size", "seconds", "peak MiB", "target"], rows))


if __name__ == "__main__":
    main()
