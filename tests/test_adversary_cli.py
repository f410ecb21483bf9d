"""Attacks on the command line found by an adversarial run, each with the contract:
exit code 2, one line starting "cg4render: " naming the bad argument, no traceback,
nothing written (no file, no folder) and an earlier file kept.
"""

from __future__ import annotations

import os

import pytest
from click.testing import CliRunner

from cg4render.cli import main

SCENE = "image: {width: 8, height: 6}\nobjects: [{primitive: cube}]\n"
GOOD = b"a good image from an earlier run"


def run_in(tmp_path, args):
    """CliRunner result of `args` run in tmp_path, which holds a.yaml, b.yaml, old.png."""
    for name in ("a.yaml", "b.yaml"):
        (tmp_path / name).write_text(SCENE)
    (tmp_path / "old.png").write_bytes(GOOD)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        return CliRunner().invoke(main, args)
    finally:
        os.chdir(cwd)


def assert_refused(tmp_path, result, expect):
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.exit_code == 2, (result.exit_code, result.stderr)
    assert len(lines) == 1 and lines[0].startswith("cg4render: "), result.stderr
    assert expect in lines[0], lines[0]
    assert "Traceback" not in result.stderr and "internal error" not in lines[0]
    assert sorted(os.listdir(tmp_path)) == ["a.yaml", "b.yaml", "old.png"]
    assert (tmp_path / "old.png").read_bytes() == GOOD


@pytest.mark.parametrize("template, expect", [
    ("{stem}{.png", "bad output template"),                 # unclosed brace (ValueError)
    ("{stem}}.png", "bad output template"),                 # a lone closing brace
    ("{stem!z}.png", "unknown field {stem!z}"),             # a conversion str.format refuses
    ("{stem:d}.png", "unknown field {stem:d}"),             # a spec str.format refuses
    ("{stem:>9999999999}.png", "unknown field {stem:>9999999999}"),  # a 10 GB file name
    ("{stem:{hsr}}.png", "unknown field"),                  # a nested field in the spec
])
@pytest.mark.parametrize("scenes", [["a.yaml"], ["a.yaml", "b.yaml"]])
def test_bad_output_template_is_one_line(tmp_path, template, expect, scenes):
    """Before: internal errors (exit 1) for the first four; the fifth ran out of memory."""
    assert_refused(tmp_path, run_in(tmp_path, [*scenes, "-o", template]), expect)


def test_folder_target_is_made_only_for_a_good_batch(tmp_path):
    """-o DIR/ that would collide (two scenes with one stem) leaves no DIR behind."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "a.yaml").write_text(SCENE)
    result = run_in(tmp_path, ["a.yaml", "sub/a.yaml", "-o", "new/"])
    (tmp_path / "sub" / "a.yaml").unlink()
    (tmp_path / "sub").rmdir()
    assert_refused(tmp_path, result, "would both be written to")


def test_folder_target_under_a_file_is_one_line(tmp_path):
    """-o FILE/x/: the folder cannot be made (before: NotADirectoryError, exit 1)."""
    assert_refused(tmp_path, run_in(tmp_path, ["a.yaml", "b.yaml", "-o", "old.png/x/"]),
                   "cannot create the output folder")


@pytest.mark.parametrize("command", [["halftone", "{fifo}", "-o", "old.png"],
                                     ["diff", "{fifo}", "{fifo}"],
                                     ["halftone", "/dev/zero", "-o", "old.png"]])
def test_image_input_that_is_not_a_regular_file_is_one_line(tmp_path, command):
    """A FIFO as the image to halftone blocked forever (OpenImageIO opens and waits)."""
    import subprocess
    import sys

    fifo = tmp_path / "pipe.png"
    os.mkfifo(fifo)
    (tmp_path / "old.png").write_bytes(GOOD)
    args = [a.format(fifo=fifo) for a in command]
    proc = subprocess.run([sys.executable, "-m", "cg4render", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "not a regular file" in lines[0] and "Traceback" not in proc.stderr
    assert sorted(os.listdir(tmp_path)) == ["old.png", "pipe.png"]
    assert (tmp_path / "old.png").read_bytes() == GOOD


@pytest.mark.parametrize("scale", ["inf", "nan", "0", "-1"])
def test_diff_scale_must_be_finite_and_positive(tmp_path, scale):
    """--scale inf made inf x 0 = NaN (RuntimeWarning lines, then a refusal of the NaN)."""
    from cg4render.render import RenderOptions, render_to_file

    (tmp_path / "a.yaml").write_text(SCENE)
    render_to_file(str(tmp_path / "a.yaml"), str(tmp_path / "x.png"), RenderOptions())
    (tmp_path / "x.png").rename(tmp_path / "b.yaml")     # any file name: only read
    result = run_in(tmp_path, ["diff", "b.yaml", "b.yaml", "-o", "old.png", "--scale", scale])
    assert_refused(tmp_path, result, "--scale must be a finite number > 0")


def test_diff_image_of_two_renderer_exrs(tmp_path):
    """The renderer's EXR holds Z = inf where nothing was drawn: the difference picture is
    of the colour channels (before: "the image holds NaN or Inf values in channel c4")."""
    import OpenImageIO as oiio

    from cg4render.render import RenderOptions, render_to_file

    (tmp_path / "a.yaml").write_text(SCENE)
    for name, width in (("a.exr", None), ("b.exr", None)):
        render_to_file(str(tmp_path / "a.yaml"), str(tmp_path / name),
                       RenderOptions(width=width))
    result = run_in(tmp_path, ["diff", "a.exr", "b.exr", "-o", "d.exr"])
    assert result.exit_code == 0, result.output
    buf = oiio.ImageBuf(str(tmp_path / "d.exr"))
    assert buf.spec().channelnames == ("R", "G", "B", "A")
    pixels = buf.get_pixels(oiio.FLOAT)
    assert (pixels[..., :3] == 0).all() and (pixels[..., 3] == 1).all()  # identical renders


@pytest.mark.parametrize("args", [["color", "1e308,1e308,1e308"],
                                  ["color", "{xyY: [0.3, 0.3, 1e308]}"],
                                  ["chromaticity", "--mark", "1e300,0,0", "-o", "old.png"]])
def test_colour_beyond_the_scene_limit_is_one_line(tmp_path, args):
    """Before: exit 0 with fourteen RuntimeWarning lines (overflow in the models'
    matrices) and inf/NaN printed as the colour's coordinates."""
    assert_refused(tmp_path, run_in(tmp_path, args), "must be within +-1e+06")
