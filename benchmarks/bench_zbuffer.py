"""The z-buffer's two stages alone, compiled kernel against the numpy reference path.

    python benchmarks/bench_zbuffer.py [--mesh bunny|icosphere] [--repeat 5]

The view of bench_llvmpipe.py (1920x1080, back faces culled, float64, one thread):
`prepare` (edge table, bins, triangle setup) and `resolve` (every band's resolve_band:
spans, depth test, the VisibilityBuffer of the winners; depth and barycentrics are
computed later, by the shading), and the whole render after load (one thread, Phong),
median CPU ms of this process. CG4RENDER_KERNELS=numpy is the reference path (see
cg4render.kernels); other stages' kernels switch with it. A table, never an assertion.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_llvmpipe import HEIGHT, WIDTH, icosphere_mesh, lit_scene  # noqa: E402
from common import BUNNY, format_table, median_time  # noqa: E402


def screen_of(path, mesh, dtype=np.float64):
    """The ScreenTriangles of the benchmark view of one mesh."""
    from cg4render.pipeline.screen import scene_to_screen

    return scene_to_screen(lit_scene(path, mesh), [mesh], WIDTH, HEIGHT, dtype).screen


def stage_times(screen, mode: str, repeat: int):
    """(prepare s, resolve s, fragments) in kernel mode `mode`, CPU medians."""
    from cg4render.hsr import zbuffer
    from cg4render.hsr.contract import HsrContext
    from cg4render.pipeline.raster import image_bands
    from cg4render.render import Stats

    os.environ["CG4RENDER_KERNELS"] = mode
    bands = image_bands(WIDTH, HEIGHT)

    def prepare():
        fresh = type(screen)(screen.xy, screen.q, screen.z, screen.face, screen.bary,
                             screen.bary_kind)          # its setup not yet computed
        return zbuffer.prepare(fresh, bands, HsrContext())

    prepare_s, state = median_time(prepare, repeat, clock=time.process_time)
    stats = Stats()
    context = HsrContext(stats=stats)
    resolve_s, _ = median_time(lambda: [zbuffer.resolve_band(state, b, context)
                                        for b in bands], repeat, clock=time.process_time)
    return prepare_s, resolve_s, stats.counts["fragments"] // (repeat + 1)


def render_time(path, mesh, mode: str, repeat: int) -> float:
    """The CPU seconds of render_scene after load, one thread, in kernel mode `mode`."""
    from cg4render.render import RenderOptions, render_scene

    os.environ["CG4RENDER_KERNELS"] = mode
    scene, options = lit_scene(path, mesh), RenderOptions(threads=1, keep_buffers=False)
    return median_time(lambda: render_scene(scene, options, meshes=[mesh]), repeat,
                       clock=time.process_time)[0]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", choices=("bunny", "icosphere"), action="append")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    from cg4render.geometry.mesh import load_mesh_file

    rows = []
    for name in args.mesh or ("bunny", "icosphere"):
        mesh = load_mesh_file(BUNNY, BUNNY, None) if name == "bunny" else icosphere_mesh(8)
        path = BUNNY if name == "bunny" else None
        screen = screen_of(path, mesh)
        for mode in ("numpy", "compiled"):
            prepare_s, resolve_s, fragments = stage_times(screen, mode, args.repeat)
            render_s = render_time(path, mesh, mode, args.repeat)
            rows.append([name, len(screen), mode, fragments, f"{prepare_s * 1e3:.0f}",
                         f"{resolve_s * 1e3:.0f}", f"{(prepare_s + resolve_s) * 1e3:.0f}",
                         f"{render_s * 1e3:.0f}"])
    os.environ.pop("CG4RENDER_KERNELS")
    print(f"z-buffer stages, {WIDTH}x{HEIGHT}, float64, one thread; median CPU ms of "
          f"{args.repeat} runs")
    print(format_table(["mesh", "front triangles", "path", "fragments", "prepare",
                        "resolve", "prepare + resolve", "render"], rows))


if __name__ == "__main__":
    main()
