"""The one-line contract on the command line: usage errors and oversized images.

Every failure prints exactly one line, "cg4render: ...", exits 2 and writes nothing;
for `diff` exit 1 means "the images differ", so a bad input must never give 1.
"""

from __future__ import annotations

import os
import struct
import zlib

import pytest
from click.testing import CliRunner

from cg4render.cli import main

SCENE = "image: {width: 16, height: 12}\nobjects: [{primitive: cube}]\n"


def png_of_zeros(path, width: int, height: int) -> None:
    """A valid 8-bit grey PNG of zeros, compressed to a few hundred KB whatever its size."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    squeeze = zlib.compressobj(9)
    row = b"\x00" * (1 + width)
    body = b"".join(squeeze.compress(row) for _ in range(height)) + squeeze.flush()
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    with open(path, "wb") as fh:
        fh.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", body)
                 + chunk(b"IEND", b""))


def one_line(result, expect):
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.exit_code == 2, (result.exit_code, result.stderr)
    assert len(lines) == 1 and lines[0].startswith("cg4render: "), result.stderr
    assert expect in lines[0], lines[0]
    assert "Usage:" not in result.output and "Traceback" not in result.stderr


@pytest.mark.parametrize("args, expect", [
    (["{scene}", "--bogus"], "No such option '--bogus'"),
    (["{scene}", "--width", "x"], "Invalid value for '--width'"),
    (["{scene}", "--hsr", "nope"], "Invalid value for '--hsr'"),
    (["halftone", "{d}/missing.png"], "does not exist"),
    (["diff", "{d}/a.png"], "Missing argument 'ACTUAL'"),
    (["color"], "Missing argument"),
])
def test_usage_error_is_one_line(tmp_path, args, expect):
    scene = tmp_path / "scene.yaml"
    scene.write_text(SCENE)
    args = [a.format(scene=scene, d=tmp_path) for a in args]
    result = CliRunner().invoke(main, args)
    one_line(result, expect)
    assert "--help'" in result.stderr


@pytest.mark.parametrize("command", [["diff", "{big}", "{big}"], ["halftone", "{big}"]])
def test_image_over_the_pixel_limit_is_refused_from_its_header(tmp_path, command):
    """A valid 20000 x 20000 PNG (400 M pixels, 390 KB): refused before its pixels are
    read (a 1.6 GB float image), exit 2, nothing written."""
    big = tmp_path / "big.png"
    png_of_zeros(big, 20000, 20000)
    args = [a.format(big=big) for a in command] + ["-o", str(tmp_path / "out.png")]
    result = CliRunner().invoke(main, args)
    one_line(result, "pixels")
    assert sorted(os.listdir(tmp_path)) == ["big.png"]


@pytest.mark.parametrize("text, expect", [
    ("[" * 3000 + "]" * 3000, "nested too deeply"),
    ("[" + "9" * 400 + ", 0, 0]", "an integer of 400 digits"),
    ("9" * 400 + ",0,0", "finite numbers"),
    ("{hsv: [" + "1" * 5000 + ", 0, 0]}", "an integer of 5000 digits"),
])
def test_color_argument_errors_are_one_short_line(text, expect):
    result = CliRunner().invoke(main, ["color", text])
    one_line(result, expect)
    assert len(result.stderr) < 300


def test_color_reads_numbers_as_a_scene_does():
    """{kelvin: 1e6}, the documented maximum, is a number (YAML 1.1 read it as a string)."""
    result = CliRunner().invoke(main, ["color", "{kelvin: 1e6}"])
    assert result.exit_code == 0, result.stderr
    assert "linear RGB" in result.stdout


@pytest.mark.parametrize("command", ["diff", "halftone"])
def test_a_cut_png_is_one_line_with_no_libpng_lines(tmp_path, command):
    """libpng prints its own "libpng error: ..." lines on file descriptor 2 when a cut
    file is read (seen only from a real process): they are silenced around the read."""
    import subprocess
    import sys
    good, cut = tmp_path / "good.png", tmp_path / "cut.png"
    png_of_zeros(good, 64, 48)
    cut.write_bytes(good.read_bytes()[:-30])           # IEND and the end of IDAT gone
    args = ["diff", str(good), str(cut)] if command == "diff" else \
        ["halftone", str(cut), "-o", str(tmp_path / "out.png")]
    r = subprocess.run([sys.executable, "-m", "cg4render", *args], capture_output=True,
                       text=True, timeout=120)
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and lines[0].startswith("cg4render: ") and "cut.png" in lines[0]
    assert not (tmp_path / "out.png").exists()
