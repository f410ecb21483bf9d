"""The allocator policy of cg4render.memory: after a render, a freed large block is reused
without page faults, on the main thread and on a new thread alike; CG4RENDER_MALLOC=system
leaves glibc's own policy (a fresh mapping per block, a fault per page); the image is the
same bytes either way.

Each case runs in a child process, whose malloc policy starts from glibc's defaults.
"""

import os
import subprocess
import sys

import pytest

from cg4render.memory import ENV, is_glibc

REPO = os.path.join(os.path.dirname(__file__), os.pardir)
BLOCK_MB = 48             # above glibc's largest dynamic mmap threshold (32 MiB)
THREAD_BLOCK_MB = 96      # above a thread arena's largest heap (HEAP_MAX_SIZE, 64 MiB)

pytestmark = pytest.mark.skipif(not is_glibc(), reason="the policy is glibc's mallopt")

# Render a small scene through the Python API, then count the faults of writing a second
# block of `mb` MiB after freeing a first one, on the main thread or on a thread started
# after the render. numpy's hugepage advice is off, so that every fresh page is one fault.
CHILD = """
import resource, sys, threading
import numpy as np
np._core.multiarray._set_madvise_hugepage(False)
from cg4render import render
render("scenes/default.yaml", width=64, height=48)
from cg4render.memory import retain_freed_memory
faults = []
def second_block():
    block = np.ones({mb} << 17)            # float64: {mb} MiB
    del block
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    block = np.ones({mb} << 17)
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
if {on_thread}:
    thread = threading.Thread(target=second_block)
    thread.start()
    thread.join()
else:
    second_block()
print(faults[0], retain_freed_memory())
"""


def child_env(value=None) -> dict:
    """This process's environment with CG4RENDER_MALLOC set to `value` (None: unset)."""
    env = {k: v for k, v in os.environ.items() if k != ENV}
    return env if value is None else {**env, ENV: value}


def child_faults(env_value=None, mb=BLOCK_MB, on_thread=False) -> tuple:
    """(page faults of writing the second block, whether the policy is in force)."""
    code = CHILD.format(mb=mb, on_thread=on_thread)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=REPO, env=child_env(env_value), timeout=120,
                         check=True).stdout.split()
    return int(out[0]), out[1] == "True"


def pages(mb: int) -> int:
    """4 KiB pages in a block of `mb` MiB."""
    return mb * 256


def test_a_render_makes_freed_blocks_reusable_without_page_faults():
    faults, retained = child_faults()
    assert retained
    assert faults < pages(BLOCK_MB) // 100, faults       # the freed block's pages, reused


def test_a_thread_reuses_a_freed_block_larger_than_a_thread_arena_can_hold():
    # with an arena per thread, a block above 64 MiB is a fresh mapping every time
    faults, retained = child_faults(mb=THREAD_BLOCK_MB, on_thread=True)
    assert retained
    assert faults < pages(THREAD_BLOCK_MB) // 100, faults


def transparent_hugepages_always() -> bool:
    """True where the kernel backs every mapping with 2 MiB pages (a fault per 2 MiB)."""
    try:
        with open("/sys/kernel/mm/transparent_hugepage/enabled") as fh:
            return "[always]" in fh.read()
    except OSError:
        return False


@pytest.mark.skipif(transparent_hugepages_always(), reason="a fault per 2 MiB page there")
@pytest.mark.parametrize("mb, on_thread", [(BLOCK_MB, False), (THREAD_BLOCK_MB, True)])
def test_the_system_policy_faults_every_page_of_a_new_block(mb, on_thread):
    faults, retained = child_faults("system", mb, on_thread)
    assert not retained
    assert faults > pages(mb) * 9 // 10, faults    # a fresh mapping: one fault per page


@pytest.mark.parametrize("threads", [1, 2])
def test_the_policy_leaves_the_image_bytes_unchanged(tmp_path, threads):
    outputs = []
    for value in (None, "system"):
        out = tmp_path / f"{value}.exr"
        subprocess.run([sys.executable, "-m", "cg4render", "scenes/default.yaml", "-o",
                        str(out), "--width", "320", "--height", "240", "--threads",
                        str(threads), "-q"], cwd=REPO, env=child_env(value), check=True,
                       timeout=120)
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]
