"""Compiled inner loops (Cython), each the twin of a numpy stage that stays its reference.

A kernel module `cg4render/kernels/<name>.pyx` is built at install time (setup.py). The
stage that owns it asks `kernel("<name>")` and gets the compiled module, or None, in which
case it runs its numpy code: when the module was not built (no C compiler at install) or
when the environment says so:

    CG4RENDER_KERNELS=numpy cg4render scene.yaml -o out.png   # the numpy reference path

Every kernel gives the bytes of its numpy stage (tests/test_kernel_*.py render both ways
and compare), so the choice changes speed only.
"""

from __future__ import annotations

import functools
import importlib
import os

import numpy as np

# CG4RENDER_KERNELS: "compiled" (the default: a built kernel where there is one) or "numpy"
KERNELS_ENV = "CG4RENDER_KERNELS"
MODES = ("compiled", "numpy")


def kernels_mode() -> str:
    """The mode the environment asks for (read at each call, so a test can switch it)."""
    mode = os.environ.get(KERNELS_ENV, "compiled") or "compiled"
    return mode if mode in MODES else "compiled"


# the float dtypes a kernel is compiled for (Cython's `floating`)
KERNEL_FLOATS = (np.float32, np.float64)


def same_float_dtype(*arrays) -> bool:
    """Whether the arrays share one dtype, float32 or float64: what a kernel takes (the
    numpy path takes any mix, with numpy's promotions)."""
    return len({a.dtype for a in arrays}) == 1 and arrays[0].dtype in KERNEL_FLOATS


def kernel(name: str, *arrays):
    """The compiled module cg4render.kernels.<name>, or None for the numpy path: not
    built, CG4RENDER_KERNELS=numpy, or `arrays` (the float inputs, if given) not all of
    one kernel dtype."""
    if kernels_mode() == "numpy" or (arrays and not same_float_dtype(*arrays)):
        return None
    try:
        return importlib.import_module(f"cg4render.kernels.{name}")
    except ImportError:
        return None


def preload() -> None:
    """Import every built kernel now, on the calling thread (none under
    CG4RENDER_KERNELS=numpy).

    A render imports the kernels on the main thread before it starts its workers, so no
    worker imports a module: were an ending signal to interrupt the main thread inside
    an import's bookkeeping (its exception is then swallowed), a worker importing at the
    same moment could wait for that module's lock forever. All of them, so that a new
    kernel needs no list kept beside it.
    """
    for name in built_kernels():
        kernel(name)


@functools.cache
def built_kernels() -> tuple[str, ...]:
    """The names of the kernels built into this install (for --stats and the docs),
    looked up once per process: the folder's 20 files are not listed again each render."""
    import pkgutil

    here = os.path.dirname(__file__)
    return tuple(sorted(m.name for m in pkgutil.iter_modules([here]) if not m.ispkg))
