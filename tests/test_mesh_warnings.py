"""Meshes that render but not as the user meant: one warning line on stderr, unless --quiet."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from conftest import write_scene

from cg4render.cli import main


def run(tmp_path, objects: str, *args):
    scene = write_scene(tmp_path, "image: {width: 32, height: 24}\nobjects:\n" + objects)
    result = CliRunner().invoke(main, [scene, "-o", str(tmp_path / "o.png"),
                                                       *args])
    assert result.exit_code == 0, result.stderr
    return [line for line in result.stderr.splitlines() if line.strip()]


@pytest.mark.parametrize("objects, warned", [
    ("  - {primitive: cube, flip_winding: true}", True),
    ("  - {primitive: cube}", False),
    ("  - {primitive: plane, flip_winding: true}", False),      # open: no inside to show
    ("  - {primitive: icosphere}\n  - {primitive: torus, flip_winding: true}\n", True),
])
@pytest.mark.parametrize("threads", ["1", "2"])   # checked on this thread, or a worker
def test_an_inside_out_closed_mesh_is_named_in_one_warning(tmp_path, objects, warned,
                                                           threads):
    lines = run(tmp_path, objects, "--threads", threads)
    if warned:
        assert len(lines) == 1 and "is inside out" in lines[0]
        assert "flip_winding: false" in lines[0]
        assert ("object 2 (torus)" if "torus" in objects else "object 1 (cube)") in lines[0]
    else:
        assert lines == []
    assert run(tmp_path, objects, "--quiet", "--threads", threads) == []
