"""The allocator's policy for a render: freed blocks are kept for reuse, not unmapped.

A render allocates and frees the same large temporaries again and again: the per-chunk
arrays of the front end, the per-band fragments, samples and shading rows, 0.1-60 MB
each for a million-triangle mesh at 1920x1080. glibc's malloc serves every block above
M_MMAP_THRESHOLD (128 KiB, rising with use to at most 32 MiB) with a fresh mmap, and
returns a free heap top above M_TRIM_THRESHOLD to the kernel, so each new block is fresh
pages that fault in one by one as numpy first writes them. Measured on the 2-core
machine (icosphere, 1.3M triangles, render after load): 11.5-12k page faults and 50-120
ms of system time per render on one thread, 10-18k faults and 230-520 ms on two, whose
faults contend for the process's one memory map.

`retain_freed_memory` raises both thresholds to RETAIN_BYTES, once per process, so the
heap keeps what a render frees and the next band or render reuses the pages already
mapped: no faults after the first render, the same results bit for bit. The cost is
resident memory that stays at the process's high-water mark (up to RETAIN_BYTES of free
heap) instead of going back to the system between renders.

It also sets M_ARENA_MAX to 1: the render's worker threads allocate from the one main
heap rather than each from an arena of its own. A thread's arena grows in heaps of at
most 64 MiB (glibc's HEAP_MAX_SIZE), and a block larger than that is mapped fresh and
unmapped on free whatever the thresholds say; a million-triangle mesh's front end and
normals allocate several. Measured (icosphere, two threads): 1-5k page faults and 60-330
ms of system time per render with per-thread arenas, 11-600 faults and 2-120 ms with
one. Arenas that exist before the first render are still used by the threads that
inherit them; a command line render creates none before.

Only glibc has these controls; elsewhere, or with CG4RENDER_MALLOC=system in the
environment, the allocator is left as it is.
"""

from __future__ import annotations

import functools
import os
import sys

RETAIN_BYTES = 1 << 30            # 1 GiB: both thresholds (blocks above it are mapped)
ENV = "CG4RENDER_MALLOC"          # "system": leave malloc's own policy
# mallopt parameters, <malloc.h>
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD, M_ARENA_MAX = -1, -3, -8


def is_glibc() -> bool:
    """True where the C library is GNU libc (whose mallopt takes the thresholds)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        return os.confstr("CS_GNU_LIBC_VERSION") is not None
    except (ValueError, OSError):
        return False


@functools.cache
def retain_freed_memory() -> bool:
    """Tell glibc's malloc to keep freed blocks of up to RETAIN_BYTES for reuse, in one
    heap for every thread (see the module docstring), once per process; True if the
    policy is now in force."""
    if os.environ.get(ENV, "").strip().lower() == "system" or not is_glibc():
        return False
    import ctypes

    mallopt = ctypes.CDLL(None).mallopt
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    # the mmap threshold first: setting either one fixes both (no dynamic threshold)
    return bool(mallopt(M_MMAP_THRESHOLD, RETAIN_BYTES)) and \
        bool(mallopt(M_TRIM_THRESHOLD, RETAIN_BYTES)) and bool(mallopt(M_ARENA_MAX, 1))
