"""mesh_topology's closed test against an edge count in plain Python, on closed, open,
flipped and doubled meshes (the inside-out warning rests on it), by the compiled kernel
`topology` and by numpy."""

from collections import Counter

import numpy as np
import pytest
import trimesh

from cg4render.geometry.mesh import mesh_topology


def closed_by_counting(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Closed: after welding equal positions and dropping zero-area faces, each directed
    edge occurs once and its reverse once; counted with a Counter of (a, b) pairs."""
    weld = {}
    ids = [weld.setdefault(tuple(p), len(weld)) for p in vertices.tolist()]
    edges = Counter()
    for face in faces.tolist():
        a, b, c = (ids[k] for k in face)
        p = vertices[face]
        if len({a, b, c}) < 3 or not np.cross(p[1] - p[0], p[2] - p[0]).any():
            continue
        edges.update([(a, b), (b, c), (c, a)])
    return bool(edges) and all(n == 1 and edges[(b, a)] == 1 for (a, b), n in edges.items())


def sphere():
    m = trimesh.creation.icosphere(subdivisions=2)
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)


def unwelded(vertices, faces):
    """Every face with its own three vertices (positions repeated: welding joins them)."""
    return vertices[faces].reshape(-1, 3), np.arange(3 * len(faces)).reshape(-1, 3)


def edited(seed: int):
    """The sphere with random faces removed, flipped, doubled or collapsed."""
    rng = np.random.default_rng(seed)
    v, f = sphere()
    f = f.copy()
    edit = rng.integers(5)
    k = rng.integers(1, 4)
    pick = rng.choice(len(f), k, replace=False)
    if edit == 0:
        f = np.delete(f, pick, axis=0)            # a hole
    elif edit == 1:
        f[pick] = f[pick][:, ::-1]                # wound the other way
    elif edit == 2:
        f = np.concatenate([f, f[pick]])          # an edge three times
    elif edit == 3:
        f[pick, 2] = f[pick, 1]                   # collapsed to a segment: dropped, a hole
    return (v, f) if rng.integers(2) else unwelded(v, f)


CASES = {
    "sphere": sphere(),
    "sphere unwelded": unwelded(*sphere()),
    "box": (np.asarray(trimesh.creation.box().vertices), np.asarray(trimesh.creation.box().faces)),
    "two spheres": (np.concatenate([sphere()[0], sphere()[0] + 3.0]),
                    np.concatenate([sphere()[1], sphere()[1] + len(sphere()[0])])),
    **{f"edited {seed}": edited(seed) for seed in range(40)},
}


@pytest.mark.parametrize("case", CASES)
def test_closed_as_the_edges_count_it(case, both_paths):
    vertices, faces = CASES[case]
    assert mesh_topology(vertices, faces)[0] == closed_by_counting(vertices, faces)


def test_the_topology_kernel_is_built():
    from cg4render.kernels import kernel, kernels_mode

    assert kernels_mode() == "numpy" or kernel("topology") is not None


def test_the_cases_hold_both_answers():
    answers = {closed_by_counting(*CASES[case]) for case in CASES}
    assert answers == {True, False}


@pytest.mark.parametrize("case", ["sphere", "edited 1", "edited 2", "edited 3", "edited 5"])
def test_the_wide_ids_path_agrees(case):
    """Ids of 2^31 or more (where the one-key sort would overflow) take two sorts: the
    same answer."""
    from cg4render.geometry.mesh import coincident_groups, edges_paired

    vertices, faces = CASES[case]
    welded = coincident_groups(vertices)[faces]
    welded = welded[(welded[:, 0] != welded[:, 1]) & (welded[:, 1] != welded[:, 2]) &
                    (welded[:, 2] != welded[:, 0])]
    assert edges_paired(welded, 1 << 31) == edges_paired(welded, int(welded.max()) + 1)
