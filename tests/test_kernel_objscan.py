"""The compiled OBJ scan (cg4render.kernels.objscan) against the numpy reader, its
reference: the same tables (np.array_equal, dtypes included) on every OBJ of the repo and
on random OBJ texts, numbers in every notation (Clinger's fast path, its edges, and
the decimals it hands to Python's parser); files it declines are read by numpy, with
the same messages; random byte damage gives the same mesh or the same error either way.
"""

from __future__ import annotations

import glob
import os
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cg4render.geometry import objfast
from cg4render.geometry.mesh import load_mesh_file
from cg4render.kernels import KERNELS_ENV, kernel, kernels_mode

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPO_OBJS = sorted(p for p in glob.glob(os.path.join(ROOT, "scenes", "**", "*.obj"),
                                        recursive=True) +
                   glob.glob(os.path.join(ROOT, "tests", "**", "*.obj"), recursive=True)
                   if os.path.isfile(p) and os.access(p, os.R_OK))
FUZZ = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])


def terminated(data: bytes) -> np.ndarray:
    """The bytes as read_terminated gives them: with a newline after the last one."""
    return np.frombuffer(data + b"\n", np.uint8).copy()


def both_tables(data: bytes):
    """(compiled scan's tables or None, numpy's tables or the ObjError it raised)."""
    text = terminated(data)
    if text[:3].tobytes() == b"\xef\xbb\xbf":
        text = text[3:]
    scanned = objfast.scanned_tables(text.copy())
    try:
        parsed = objfast.parsed_tables(text.copy())
    except objfast.ObjError as exc:
        parsed = exc
    return scanned, parsed


def assert_same_tables(scanned, parsed):
    assert not isinstance(parsed, Exception), f"numpy refused what the scan read: {parsed}"
    for a, b in zip(scanned, parsed, strict=True):
        if a is None or b is None:
            assert a is None and b is None
        else:
            assert a.dtype == b.dtype and np.array_equal(a, b)


def read_both_ways(path, monkeypatch):
    """(result or message) of load_mesh_file compiled, then numpy."""
    out = []
    for mode in ("compiled", "numpy"):
        monkeypatch.setenv(KERNELS_ENV, mode)
        try:
            mesh = load_mesh_file(str(path), "scene.yaml", 1)
            out.append(("mesh", mesh.vertices, mesh.faces, mesh.vertex_normals))
        except Exception as exc:           # noqa: BLE001  (the message is compared)
            out.append(("error", type(exc).__name__, str(exc)))
    return out


def assert_same_result(a, b):
    assert a[0] == b[0], (a, b)
    if a[0] == "error":
        assert a == b
        return
    for x, y in zip(a[1:], b[1:]):
        if x is None or y is None:
            assert x is None and y is None
        else:
            assert x.dtype == y.dtype and np.array_equal(x, y)


def test_the_kernel_is_built():
    """CI tests the compiled path, not the numpy one twice."""
    assert kernel("objscan") is not None or kernels_mode() == "numpy"


@pytest.mark.parametrize("path", REPO_OBJS, ids=lambda p: os.path.relpath(p, ROOT))
def test_every_repo_obj_gives_the_numpy_tables(path):
    with open(path, "rb") as fh:
        scanned, parsed = both_tables(fh.read())
    if scanned is None:                    # declined: numpy reads it (or says why not)
        return
    assert_same_tables(scanned, parsed)


def test_the_plain_meshes_are_not_declined():
    """The meshes the scenes use are read by the scan, not handed back."""
    for name in ("bunny", "teapot", "spot", "suzanne", "nefertiti"):
        with open(os.path.join(ROOT, "scenes", "meshes", f"{name}.obj"), "rb") as fh:
            assert both_tables(fh.read())[0] is not None, name


# ---------------------------------------------------------------------------------------
# Numbers

def decimal_texts():
    """Decimal notations of doubles: repr, %g and %e at every precision, fixed point."""
    finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
    digits = st.integers(1, 17)
    return st.one_of(
        finite.map(repr),
        st.tuples(finite, digits).map(lambda t: f"{t[0]:.{t[1]}g}"),
        st.tuples(finite, digits).map(lambda t: f"{t[0]:.{t[1]}e}"),
        st.tuples(st.floats(-1e6, 1e6), st.integers(0, 12)).map(lambda t: f"{t[0]:.{t[1]}f}"),
        # digit strings around the fast path's edges: 15-17 digits, exponents near +-22
        st.tuples(st.sampled_from(["", "-"]), st.text("0123456789", min_size=1, max_size=20),
                  st.text("0123456789", max_size=8), st.integers(-40, 40)).map(
            lambda t: f"{t[0]}{t[1]}.{t[2]}e{t[3]}"),
        st.sampled_from(["0", "-0", "0.0", "-0.0", ".5", "-.5", "5.", "1e22", "1e23",
                         "9007199254740993", "9007199254740992", "4503599627370497.5",
                         "1e-22", "1e-23", "2.2250738585072014e-308", "4.9e-324",
                         "1.7976931348623157e308", "1e308", "0.000000000000000000001",
                         "1E5", "1e+05", "1e-05", "123456789012345678901234567890"]))


@FUZZ
@given(st.lists(decimal_texts(), min_size=3, max_size=30))
def test_numbers_are_numpys_doubles(numbers):
    while len(numbers) % 3:
        numbers.append("0")
    lines = [f"v {' '.join(numbers[i:i + 3])}" for i in range(0, len(numbers), 3)]
    data = ("\n".join(lines) + "\nvn 1 0 0\nf 1 2 3\n").encode()
    scanned, parsed = both_tables(data)
    assert scanned is not None
    assert_same_tables(scanned, parsed)
    # and bit for bit the double Python parses from the same text
    assert [struct.pack("<d", v) for v in scanned[2][:len(numbers)]] == \
        [struct.pack("<d", float(s)) for s in numbers]


# ---------------------------------------------------------------------------------------
# Whole files

SKIPPED = ["vt 0.5 0.5", "o thing", "g group", "s off", "usemtl clay", "mtllib a.mtl",
           "l 1 2", "p 1", "# a comment", "", "   ", "vp 0.1", "v1 not a keyword"]


@st.composite
def obj_texts(draw):
    """A valid OBJ of random layout: vertices (3, 4 or 6 numbers), normals, faces of 3-6
    corners in any corner notation, relative indices, comments, skipped lines,
    leading and trailing whitespace of every kind, CRLF line ends, a byte-order mark."""
    n_v = draw(st.integers(3, 12))
    n_n = draw(st.integers(0, 4))
    number = decimal_texts()
    space = st.sampled_from([" ", "  ", "\t", " \t", "\x0b", "\x0c"])
    lines, seen_v = [], 0
    items = ["v"] * n_v + ["vn"] * n_n + ["f"] * draw(st.integers(1, 8)) + \
        ["skip"] * draw(st.integers(0, 5))
    # the vertices first, so that every face (absolute or relative) names read ones
    order = ["v"] * n_v + draw(st.permutations(items[n_v:]))
    notation = draw(st.sampled_from(["i", "i/t", "i/t/n", "i//n", "mixed"]))
    for item in order:
        lead = draw(st.sampled_from(["", " ", "\t"]))
        sep = draw(space)
        if item == "v":
            k = draw(st.sampled_from([3, 4, 6]))
            text = "v" + sep + sep.join(draw(number) for _ in range(k))
            seen_v += 1
        elif item == "vn":
            text = "vn" + sep + sep.join(draw(number) for _ in range(3))
        elif item == "skip":
            text = draw(st.sampled_from(SKIPPED))
        else:
            corners = []
            for _ in range(draw(st.integers(3, 6))):
                i = draw(st.integers(1, seen_v))
                i = str(i - seen_v - 1) if draw(st.booleans()) else str(i)   # relative
                n = str(draw(st.integers(1, max(n_n, 1))))
                style = notation if notation != "mixed" else draw(
                    st.sampled_from(["i", "i/t", "i/t/n", "i//n"]))
                corners.append({"i": i, "i/t": f"{i}/1", "i/t/n": f"{i}/1/{n}",
                                "i//n": f"{i}//{n}"}[style])
            text = "f" + sep + sep.join(corners)
        trail = draw(st.sampled_from(["", " ", "\t", "  # note", "#x", "\r"]))
        lines.append(lead + text + trail)
    end = draw(st.sampled_from(["\n", "\r\n"]))
    body = end.join(lines) + draw(st.sampled_from(["", end]))
    return (b"\xef\xbb\xbf" if draw(st.booleans()) else b"") + body.encode()


@FUZZ
@given(obj_texts())
def test_random_obj_files_give_the_numpy_tables(data):
    scanned, parsed = both_tables(data)
    if isinstance(parsed, Exception):      # what numpy refuses, the scan declines
        assert scanned is None
        return
    assert scanned is not None
    assert_same_tables(scanned, parsed)


DECLINED = ["v nan 0 0", "v inf 0 0", "v +1 0 0", "v 0x1p3 0 0", "v 1,5 0 0", "v 1/2 0 0",
            "v 1e 0 0", "v 1.0.0 0 0", "v - 0 0", "v . 0 0", "v 1_0 0 0", "v 1\x01 0 0",
            "v 1é 0 0", "v 1\x00 0 0", "f 1.5 2 3", "f /1 2 3", "f 1/2/3/4 2 3", "f +1 2 3",
            "f 1234567890123456 2 3", "f 1//x 2 3", "f 1a 2 3"]


@pytest.mark.parametrize("line", DECLINED)
def test_what_the_scan_declines_numpy_reads_with_its_messages(tmp_path, monkeypatch, line):
    data = f"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n{line}\nf 1 2 3\n".encode()
    assert both_tables(data)[0] is None
    path = tmp_path / "m.obj"
    path.write_bytes(data)
    compiled, numpy_path = read_both_ways(path, monkeypatch)
    assert_same_result(compiled, numpy_path)


@FUZZ
@given(obj_texts(), st.lists(st.tuples(st.integers(0, 10 ** 6), st.binary(max_size=3)),
                             min_size=1, max_size=4))
def test_damaged_files_read_the_same_either_way(tmp_path, monkeypatch, data, edits):
    """Bytes replaced, cut or inserted anywhere: the same mesh, or the same message."""
    for at, new in edits:
        at %= len(data) + 1
        data = data[:at] + new + data[at + len(new) // 2:]
    path = tmp_path / "m.obj"
    path.write_bytes(data or b"\n")
    compiled, numpy_path = read_both_ways(path, monkeypatch)
    assert_same_result(compiled, numpy_path)


def test_normals_with_plain_corners_read_without_them(tmp_path, monkeypatch):
    """`vn` lines and faces that name no normal (no slash anywhere): the mesh, without
    normals, both ways (no corner normal: none kept)."""
    path = tmp_path / "m.obj"
    path.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1 2 3\n")
    compiled, numpy_path = read_both_ways(path, monkeypatch)
    assert compiled[0] == "mesh" and compiled[3] is None
    assert np.array_equal(compiled[2], [[0, 1, 2]])
    assert_same_result(compiled, numpy_path)
