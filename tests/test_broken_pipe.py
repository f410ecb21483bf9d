"""A reader of stdout that goes away (`cg4render color red | head -1`): the command ends
quietly, exit 128 + SIGPIPE, nothing on stderr, as Unix tools end (click's --help: its
own quiet exit 1)."""

import os
import subprocess
import sys

import pytest

SCENE = os.path.join(os.path.dirname(__file__), os.pardir, "scenes", "cyclic.yaml")


def run_with_reader_gone(*args: str) -> subprocess.CompletedProcess:
    """Run cg4render with stdout a pipe whose read end is closed before it writes."""
    read, write = os.pipe()
    os.close(read)
    try:
        return subprocess.run([sys.executable, "-m", "cg4render", *args], stdout=write,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)


@pytest.mark.parametrize("args", [("color", "red"), ("color", "kelvin:6500", "--to", "xyY")])
def test_printing_commands_end_quietly(args):
    r = run_with_reader_gone(*args)
    assert r.returncode == 128 + 13, r.stderr
    assert r.stderr == ""


def test_render_stats_end_quietly_and_the_image_is_written(tmp_path):
    out = tmp_path / "x.png"
    r = run_with_reader_gone(SCENE, "--stats", "-o", str(out))
    assert r.returncode == 128 + 13, r.stderr
    assert r.stderr == ""
    assert out.stat().st_size > 0


def test_help_ends_quietly():
    r = run_with_reader_gone("--help")
    assert r.returncode == 1 and r.stderr == ""
