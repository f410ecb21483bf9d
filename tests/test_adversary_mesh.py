"""Mesh files found refused by an adversarial run though valid, or accepted though bad."""

from __future__ import annotations

import numpy as np
import pytest

from cg4render.geometry.mesh import FIRST_FACES, face_areas_nonzero, some_face_has_area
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


@pytest.mark.parametrize("where", [None, 0, FIRST_FACES - 1, FIRST_FACES, 3 * FIRST_FACES])
def test_some_face_has_area_wherever_the_one_face_with_area_is(where):
    """The first faces settle it when one has an area; otherwise the rest are looked at."""
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], np.float64)
    faces = np.tile([0, 1, 2], (4 * FIRST_FACES, 1))                   # collinear
    if where is not None:
        faces[where] = [0, 1, 3]
    assert some_face_has_area(v, faces) == bool(np.any(face_areas_nonzero(v, faces))) \
        == (where is not None)
    assert some_face_has_area(v, faces[:3]) == (where == 0)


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
