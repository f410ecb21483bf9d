"""Scaling: render time against triangle count and against pixel count (tables and plots).

    python benchmarks/bench_scaling.py           # full sweeps, plots into docs/
    python benchmarks/bench_scaling.py --quick   # fewer points, one repeat

Triangles: a generated torus of 10k to 4M triangles at 1920x1080. Pixels: the bunny
(69k triangles) at 0.3 to 33 megapixels. Both render after load (z-buffer, Phong):
wall seconds on two threads, or with --cpu the CPU seconds of one thread (the measure
that holds still on a machine shared with other jobs; the docs' plots use it). The
plots need matplotlib (`pip install -e '.[bench]'`); without it only tables print.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import BUNNY, ROOT, format_table, median_time, scene_for, torus_mesh  # noqa: E402

TRIANGLES = [10_000, 30_000, 100_000, 300_000, 1_000_000, 2_000_000, 4_000_000]
SIZES = [(640, 480), (1280, 720), (1920, 1080), (2560, 1440), (3840, 2160), (5120, 2880),
         (7680, 4320)]


def sweep_triangles(counts, threads, repeat, clock):
    from cg4render.render import RenderOptions, render_scene

    scene = scene_for(None, 1920, 1080)
    options = RenderOptions(threads=threads, keep_buffers=False)
    rows = []
    for n in counts:
        mesh = torus_mesh(n)
        seconds, result = median_time(lambda: render_scene(scene, options, meshes=[mesh]),  # noqa: B023
                                      repeat if n < 2_000_000 else 1, clock=clock)
        c = result.stats.counts
        rows.append({"triangles": len(mesh.faces), "seconds": seconds,
                     "fragments": c.get("fragments", 0),
                     "visible": c.get("visible pixels", 0)})
    return rows


def sweep_pixels(sizes, threads, repeat, clock):
    from cg4render.geometry.mesh import load_object_mesh
    from cg4render.render import RenderOptions, render_scene

    rows = []
    for w, h in sizes:
        scene = scene_for(BUNNY, w, h)
        meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
        options = RenderOptions(threads=threads, keep_buffers=False)
        seconds, result = median_time(lambda: render_scene(scene, options, meshes=meshes),  # noqa: B023
                                      repeat, clock=clock)
        c = result.stats.counts
        rows.append({"size": f"{w}x{h}", "megapixels": w * h / 1e6, "seconds": seconds,
                     "fragments": c.get("fragments", 0),
                     "visible": c.get("visible pixels", 0)})
    return rows


def plot(rows, x, xlabel, title, path, before=None, what="now (z-buffer, Phong, 2 threads)",
         ylabel="render after load (s)"):
    """A log-log plot of seconds against `x`, with a line of slope 1 for reference.

    before : rows of an earlier run (e.g. the code before the speed work) to draw too.
    """
    try:
        import matplotlib
    except ImportError:
        print(f"(matplotlib not installed: no plot {path})")
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs = [r[x] for r in rows]
    ys = [r["seconds"] for r in rows]
    fig, ax = plt.subplots(figsize=(5.5, 3.8), dpi=120)
    ax.loglog(xs, ys, "o-", label=what)
    if before:
        ax.loglog([float(r[x]) for r in before], [float(r["seconds"]) for r in before],
                  "s--", color="tab:red", label="before the speed work")
    ax.loglog(xs, [ys[-1] * v / xs[-1] for v in xs], ":", color="grey", label="linear")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    print(f"wrote {os.path.relpath(path, ROOT)}")


def read_csv(path):
    if not os.path.exists(path):
        return None
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def save_csv(rows, path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--cpu", action="store_true",
                        help="CPU seconds of one thread instead of wall seconds")
    parser.add_argument("--plots", default=os.path.join(ROOT, "docs", "images"),
                        help="folder for the PNG plots")
    parser.add_argument("--results", default=os.path.join(ROOT, "bench-results"),
                        help="folder for the CSV tables")
    parser.add_argument("--before", default=os.path.join(ROOT, "benchmarks", "baseline"),
                        metavar="FOLDER",
                        help="CSV tables of an earlier run, drawn into the plots (default: "
                             "benchmarks/baseline, the code before the speed work, 516be0c)")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--before-subset", action="store_true",
                        help="the points that run in reasonable time on the old code")
    args = parser.parse_args(argv)
    repeat = 1 if args.quick else 3
    import time
    clock = time.process_time if args.cpu else time.perf_counter
    threads = 1 if args.cpu else args.threads
    unit = "CPU seconds, one thread" if args.cpu else f"wall seconds, {threads} threads"
    counts = TRIANGLES[::2] if args.quick else TRIANGLES
    sizes = SIZES[::2] if args.quick else SIZES
    if args.before_subset:
        counts, sizes = TRIANGLES[:-1], SIZES[:-2]

    tri_rows = sweep_triangles(counts, threads, repeat, clock)
    print(f"time against triangles (torus, 1920x1080), median {unit}")
    print(format_table(["triangles", "seconds", "us / triangle", "fragments", "visible px"],
                       [[r["triangles"], f"{r['seconds']:.3f}",
                         f"{r['seconds'] / r['triangles'] * 1e6:.2f}", r["fragments"],
                         r["visible"]] for r in tri_rows]))
    print()
    px_rows = sweep_pixels(sizes, threads, repeat, clock)
    print(f"time against pixels (bunny, 69k triangles), median {unit}")
    print(format_table(["size", "megapixels", "seconds", "ns / pixel", "fragments",
                        "visible px"],
                       [[r["size"], f"{r['megapixels']:.1f}", f"{r['seconds']:.3f}",
                         f"{r['seconds'] / r['megapixels'] * 1e3:.1f}", r["fragments"],
                         r["visible"]] for r in px_rows]))
    print()
    tag = "_cpu" if args.cpu else ""
    save_csv(tri_rows, os.path.join(args.results, f"scaling_triangles{tag}.csv"))
    save_csv(px_rows, os.path.join(args.results, f"scaling_pixels{tag}.csv"))
    if not args.quick and not args.no_plots:
        os.makedirs(args.plots, exist_ok=True)
        before = {name: read_csv(os.path.join(args.before, f"scaling_{name}{tag}.csv"))
                  for name in ("triangles", "pixels")} if args.before else {}
        before = {k: v for k, v in before.items() if v}
        what = f"now (z-buffer, Phong, {'1 thread' if args.cpu else f'{threads} threads'})"
        ylabel = "CPU seconds, render after load" if args.cpu else "render after load (s)"
        plot(tri_rows, "triangles", "triangles",
             "Time against triangles (torus at 1920x1080,\n423k visible pixels at every size)",
             os.path.join(args.plots, f"scaling_triangles{tag}.png"), before.get("triangles"),
             what, ylabel)
        plot(px_rows, "megapixels", "megapixels", "Time against pixels (bunny, 69k triangles)",
             os.path.join(args.plots, f"scaling_pixels{tag}.png"), before.get("pixels"),
             what, ylabel)


if __name__ == "__main__":
    main()
