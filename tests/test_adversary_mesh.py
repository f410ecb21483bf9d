"""Mesh files found refused by an adversarial run though valid, or accepted though bad."""

from __future__ import annotations

import numpy as np
import pytest

from cg4render.geometry.mesh import face_areas_nonzero
from cg4render.geometry.objfast import read_obj_file

SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"


@pytest.mark.parametrize("text", [
    "v 0 0 0 # origin\nv 1 0 0#x\nv 1 1 0\nv 0 1 0\nf 1 2 3 4 # the square\n",
    "# header\r\nv 0 0 0\t# a tab, then a comment\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\n"
    "f 1 2 3 4 ## two hashes # and a third\r\n",
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n# a last line without newline",
])
def test_comments_at_a_line_end_are_skipped(tmp_path, text):
    """`#` to the end of the line is a comment anywhere (was: "line 1: not a number")."""
    plain, commented = tmp_path / "plain.obj", tmp_path / "commented.obj"
    plain.write_text(SQUARE)
    commented.write_bytes(text.encode())
    for a, b in zip(read_obj_file(str(plain)), read_obj_file(str(commented))):
        np.testing.assert_array_equal(a, b)


def test_zero_area_faces_found_at_any_scale():
    """Collinear and repeated corners are zero area, at 1e-100 and 1e300 alike (one
    power-of-two scale: no overflow, no underflow), and a sliver 1e-200 high is not."""
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1e-200, 0]], np.float64)
    faces = np.array([[0, 1, 2], [0, 0, 1], [0, 1, 3]])
    for scale in (1e-100, 1.0, 1e300):
        scaled = v * scale
        with np.errstate(all="raise"):
            got = face_areas_nonzero(scaled, faces)
        np.testing.assert_array_equal(got, [False, False, True])
