"""`make bench`: every benchmark's tables, one after another (`--quick` for a short run)."""

import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

# (script, its arguments); the scaling sweep is in CPU seconds of one thread, the plots
# in docs/performance.md; the halftone FLIP table (4 minutes) is `bench_halftone.py` alone
BENCHMARKS = [
    ("bench_core.py", []),
    ("bench_load.py", []),
    ("bench_llvmpipe.py", []),
    ("bench_normals.py", []),
    ("bench_batch.py", []),
    ("bench_hsr.py", []),
    ("bench_zbuffer.py", ["--repeat", "3"]),
    ("bench_samples.py", ["--repeat", "1"]),
    ("bench_glass.py", ["--repeat", "1"]),
    ("bench_halftone.py", ["--no-flip"]),
    ("color_bench.py", []),
    ("bench_scaling.py", ["--cpu"]),
]
TAKES_QUICK = {"bench_core.py", "bench_llvmpipe.py", "bench_normals.py", "bench_batch.py",
               "bench_scaling.py"}

if __name__ == "__main__":
    quick = "--quick" in sys.argv[1:]
    for script, extra in BENCHMARKS:
        args = [*extra, *(["--quick"] if quick and script in TAKES_QUICK else [])]
        print(f"== {script} {' '.join(args)}", flush=True)
        subprocess.run([sys.executable, os.path.join(HERE, script), *args], check=True)
        print(flush=True)
