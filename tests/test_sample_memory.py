"""Anti-aliasing in memory bounded by the band: 16 samples per pixel at 3840x2160.

A band holds BAND_PIXELS / N pixels, so its samples, fragments and buffers stay the size
of one band of a one-sample render whatever N is; the 133 million samples of the image
never exist at once. The child runs under RLIMIT_AS (address space, which bounds its
resident memory too) of MEMORY_LIMIT, and reports its own peak resident memory.
"""

import os
import subprocess
import sys

import numpy as np
import pytest

MEMORY_LIMIT = 1536 << 20    # bytes: the bound for 16 samples at 3840x2160
REPO = os.path.join(os.path.dirname(__file__), os.pardir)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS is Linux's")
def test_sixteen_samples_at_3840x2160_fit_in_the_bound(tmp_path):
    out = tmp_path / "bunny.png"
    wrapper = ("import resource, sys\n"
               f"resource.setrlimit(resource.RLIMIT_AS, ({MEMORY_LIMIT}, {MEMORY_LIMIT}))\n"
               "from cg4render.cli import main\n"
               "from cg4render.tools.stress import peak_rss_mb\n"
               "try:\n    main(sys.argv[1:])\nexcept SystemExit as exc:\n    status = exc.code\n"
               "print('peak-mib', peak_rss_mb(), file=sys.stderr)\nsys.exit(status)\n")
    proc = subprocess.run([sys.executable, "-c", wrapper, "scenes/default.yaml", "-o", str(out),
                           "--width", "3840", "--height", "2160", "--samples", "16", "-q"],
                          capture_output=True, text=True, cwd=REPO, timeout=600)
    assert proc.returncode == 0, proc.stderr
    peak_mib = float(proc.stderr.split("peak-mib")[1].split()[0])
    print(f"16 samples at 3840x2160: peak RSS {peak_mib:.0f} MiB")
    assert peak_mib < MEMORY_LIMIT / 2**20
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(out))
    spec = inp.spec()
    row = inp.read_scanlines(1080, 1081, 0, 0, 3, oiio.UINT8).reshape(3840, 3)
    inp.close()
    assert (spec.width, spec.height) == (3840, 2160)
    assert np.count_nonzero(np.any(row != row[0], axis=1)) > 500   # the bunny is there
