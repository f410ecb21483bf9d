"""coincident_groups against np.unique(axis=0): the same groups, numbered the same way (by
the lexicographic order of the coordinates' bits where some position is shared, by the
vertex index where none is), on meshes with and without shared positions."""

import os

import numpy as np
import pytest
import trimesh
from conftest import REPO

from cg4render.geometry import mesh as mesh_module
from cg4render.geometry.mesh import coincident_groups, load_mesh_file


def bits_of(vertices: np.ndarray) -> np.ndarray:
    """(v, 3) int bit patterns of the coordinates, -0.0 as +0.0 (float equality)."""
    return np.ascontiguousarray(vertices + 0.0).view(
        np.int64 if vertices.itemsize == 8 else np.int32).reshape(-1, 3)


def by_unique(vertices: np.ndarray) -> np.ndarray:
    """The oracle: the rank of each vertex's row among the distinct rows (np.unique), or
    the vertex index where every row is distinct."""
    rows, inverse = np.unique(bits_of(vertices), axis=0, return_inverse=True)
    return inverse.reshape(-1) if len(rows) < len(vertices) else np.arange(len(vertices))


def unwelded(vertices, faces):
    """Every face with its own three vertices: each position repeated by its faces."""
    return vertices[faces].reshape(-1, 3)


def shuffled_with_repeats(seed: int, dtype):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(300, 3)).astype(dtype)
    points[rng.integers(300, size=20)] = 0.0            # zeros, some of them
    points[rng.integers(300, size=10), 1] = -0.0        # -0.0 equal to +0.0
    repeated = points[rng.integers(300, size=2000)]
    return repeated


def bunny():
    m = load_mesh_file(os.path.join(REPO, "scenes", "meshes", "bunny.obj"), "x", None)
    return m.vertices, m.faces


def sphere():
    m = trimesh.creation.icosphere(subdivisions=3)
    return np.asarray(m.vertices), np.asarray(m.faces)


CASES = {
    "bunny": lambda: bunny()[0],
    "bunny unwelded": lambda: unwelded(*bunny()),
    "sphere unwelded": lambda: unwelded(*sphere()),
    "sphere unwelded float32": lambda: unwelded(*sphere()).astype(np.float32),
    "random repeats float64": lambda: shuffled_with_repeats(0, np.float64),
    "random repeats float32": lambda: shuffled_with_repeats(1, np.float32),
    "one point": lambda: np.zeros((5, 3)),
}


@pytest.mark.parametrize("case", CASES)
def test_groups_as_np_unique_numbers_them(case, both_paths):
    vertices = CASES[case]()
    assert np.array_equal(coincident_groups(vertices), by_unique(vertices))


def test_colliding_hashes_still_give_the_groups(monkeypatch):
    """A hash that maps many positions to one value (a collision on every run) must not
    merge distinct positions."""
    monkeypatch.setenv("CG4RENDER_KERNELS", "numpy")
    monkeypatch.setattr(mesh_module, "position_hash",
                        lambda u: (u[:, 0] & np.uint64(3)).astype(np.uint64))
    vertices = unwelded(*sphere())
    assert np.array_equal(coincident_groups(vertices), by_unique(vertices))


def test_hash_runs_rank_as_the_lexsort_and_refuse_a_collision():
    from cg4render.geometry.mesh import coordinate_bits, groups_by_hash, groups_by_lexsort

    vertices = unwelded(*sphere())
    bits = coordinate_bits(vertices)
    hashes = mesh_module.position_hash(bits.astype(np.uint64))
    assert np.array_equal(groups_by_hash(bits, hashes), groups_by_lexsort(bits))
    group = groups_by_lexsort(bits)
    other = int(np.flatnonzero(group != group[0])[0])      # at another position than 0
    colliding = hashes.copy()
    colliding[colliding == colliding[other]] = colliding[0]   # two positions, one hash
    assert groups_by_hash(bits, colliding) is None


@pytest.mark.parametrize("case", ["bunny unwelded", "random repeats float32", "one point"])
def test_the_kernel_s_table_groups_as_np_unique_whatever_the_hashes(case):
    """The compiled table (hash_groups) compares the coordinates themselves: with the
    true hashes, with a hash of four values (long probe runs, positions sharing a hash)
    and with one hash for every vertex, the groups are np.unique's."""
    from cg4render.kernels import kernel

    compiled = kernel("normals")
    if compiled is None:
        pytest.skip("the compiled kernels are not built")
    vertices = np.ascontiguousarray(CASES[case]())
    hashes = np.empty(len(vertices), np.uint64)
    compiled.position_hashes(vertices, hashes)
    expected = np.unique(bits_of(vertices), axis=0, return_inverse=True)[1].reshape(-1)
    for h in (hashes, hashes & np.uint64(3), np.zeros_like(hashes)):
        group = mesh_module.compiled_position_groups(compiled, vertices, h)
        assert np.array_equal(group, expected)


def test_lexicographic_ranks_are_lexsort_s():
    """The ranks from one argsort of the columns' dense ranks are np.lexsort's order,
    on rows that differ in one column only, in the sign bit, and at the int64 ends."""
    rng = np.random.default_rng(5)
    rows = np.unique(rng.integers(-3, 3, size=(500, 3)), axis=0)
    rows = np.vstack([rows, [[np.iinfo(np.int64).min, 0, 0], [np.iinfo(np.int64).max, 0, 0],
                             [0, 0, np.iinfo(np.int64).min]]])
    rng.shuffle(rows)
    order = np.lexsort((rows[:, 2], rows[:, 1], rows[:, 0]))
    rank = mesh_module.lexicographic_ranks(rows)
    assert np.array_equal(np.argsort(rank), order)
    assert sorted(rank.tolist()) == list(range(len(rows)))
