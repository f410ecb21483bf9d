"""Anti-aliasing cost: the bunny (scenes/default.yaml) at 1920x1080, Phong, to a PNG.

Each case runs in a child process (median wall seconds of `--repeat` children, and
the child's peak resident memory), N = 1 beside MSAA and SSAA at 4 and 16 samples;
then 16 samples at 3840x2160 for the memory bound. Targets (issue 12): MSAA 4 within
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
CASES = [(1, "msaa"), (4, "msaa"), (16, "msaa"), (4, "ssaa"), (16, "ssaa")]
TARGET = {(4, "msaa"): 2.0, (16, "msaa"): 4.0}


def child(samples: int, aa: str, width: int, height: int) -> dict:
    """One render to a PNG in this process: wall seconds and peak resident bytes."""
    from bench_core import peak_resident_bytes

    from cg4render.render import RenderOptions, render_to_file

    with tempfile.TemporaryDirectory() as tmp:
        options = RenderOptions(width=width, height=height, samples=samples, aa=aa,
                                shade="phong")
        t0 = time.perf_counter()
        render_to_file(SCENE, os.path.join(tmp, "out.png"), options)
        seconds = time.perf_counter() - t0
    return {"seconds": seconds, "peak_bytes": peak_resident_bytes()}


def run_child(samples, aa, width, height) -> dict:
    out = subprocess.run([PYTHON, __file__, "--child", str(samples), aa, str(width),
                          str(height)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--child", nargs=4, metavar=("N", "AA", "W", "H"))
    args = parser.parse_args(argv)
    if args.child:
        n, aa, w, h = args.child
        print(json.dumps(child(int(n), aa, int(w), int(h))))
        return
    rows, base = [], None
    for samples, aa in CASES:
        runs = [run_child(samples, aa, 1920, 1080) for _ in range(args.repeat)]
        seconds = statistics.median(r["seconds"] for r in runs)
        base = base or seconds
        target = TARGET.get((samples, aa))
        rows.append([f"{aa if samples > 1 else '-'} {samples}", f"{seconds:.2f}",
                     f"{seconds / base:.2f}x", f"{target:.0f}x" if target else "",
                     f"{max(r['peak_bytes'] for r in runs) / 2**20:.0f}"])
    print("bunny 1920x1080 Phong to PNG, child processes "
          f"(median of {args.repeat}; the machine may be shared)")
    print(format_table(["samples", "seconds", "vs N=1", "target", "peak MiB"], rows))
    big = run_child(16, "msaa", 3840, 2160)
    print()
    print(format_table(["case", "seconds", "peak MiB", "target MiB"],
                       [["msaa 16, 3840x2160", f"{big['seconds']:.2f}",
                         f"{big['peak_bytes'] / 2**20:.0f}", "1536"]]))


if __name__ == "__main__":
    main()
