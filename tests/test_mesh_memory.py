"""Mesh loading in bounded memory: a child process under RLIMIT_AS (address space)
loads a mesh within a budget of a few times its size, and refuses a 2 GiB binary file
without reading it."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

CHILD = r"""
import resource, sys
from cg4render.errors import UserError
from cg4render.geometry.mesh import load_mesh_file
import cg4render.geometry.objfast, cg4render.geometry.ply, cg4render.geometry.polygon

def vm_bytes():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024

path, budget = sys.argv[1], int(sys.argv[2])
limit = vm_bytes() + budget
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
try:
    mesh = load_mesh_file(path, "scene.yaml", 1)
    print("faces", len(mesh.faces))
except UserError as exc:
    print("refused", exc)
except MemoryError:
    print("MemoryError")
"""

pytestmark = pytest.mark.skipif(not os.path.exists("/proc/self/status"),
                                reason="needs /proc/self/status to measure the address space")


def run_child(path, budget):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-c", CHILD, str(path), str(budget)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.strip()


def test_an_obj_loads_within_eight_times_its_size(tmp_path):
    """A 12 MB OBJ (a 200 x 1000 grid) under a budget of 8 bytes per byte + 32 MiB."""
    n_u, n_v = 1000, 200
    u, v = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    vertices = np.stack([u.ravel() * 0.01, v.ravel() * 0.01, np.sin(u.ravel() * 0.1)], 1)
    a = (u[:-1, :-1] * n_v + v[:-1, :-1]).ravel() + 1
    faces = np.concatenate([np.stack([a, a + n_v, a + n_v + 1], 1),
                            np.stack([a, a + n_v + 1, a + 1], 1)])
    path = tmp_path / "grid.obj"
    with open(path, "w") as fh:
        np.savetxt(fh, vertices, fmt="v %.6f %.6f %.6f")
        np.savetxt(fh, faces, fmt="f %d %d %d")
    size = os.path.getsize(path)
    assert size > 10e6
    assert run_child(path, 8 * size + (32 << 20)) == f"faces {len(faces)}"


def test_a_2_gib_binary_file_is_refused_without_reading_it(tmp_path):
    """A sparse 2 GiB file of zero bytes named .obj, under a 64 MiB budget."""
    path = tmp_path / "zeros.obj"
    with open(path, "wb") as fh:
        fh.truncate(2 * 1024 ** 3)
    out = run_child(path, 64 << 20)
    assert out.startswith("refused") and "line 1: not a text OBJ file (binary data)" in out
