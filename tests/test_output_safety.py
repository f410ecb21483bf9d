"""Nothing lost: every writer verifies its file before the rename, signals clean up,
modes are kept, collisions are refused.

Each attack checks the whole contract: exit 2 (or the signal's code), one line on stderr,
no traceback, the earlier file byte for byte, no temporary file left beside it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import stat
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from cg4render.cli import main
from cg4render.errors import UserError
from cg4render.io.image import png_problem, verify_written, write_png

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = """\
image: {width: 64, height: 48}
lights:
  - {type: ambient, color: [1, 1, 1]}
  - {type: directional, direction: [-1, -1, -1], color: [0.8, 0.8, 0.8]}
objects:
  - primitive: icosphere
"""


def one_line_failure(result, expect: str, code: int = 2) -> str:
    """The CliRunner result failed with `code` and one stderr line holding `expect`."""
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.exit_code == code, (result.exit_code, result.stderr, result.exception)
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("cg4render: ") and expect in lines[0], lines[0]
    assert "Traceback" not in result.stderr
    return lines[0]


def snapshot(folder) -> dict:
    """name -> bytes of every file in `folder` (temporary files included)."""
    out = {}
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        if os.path.isfile(path):
            with open(path, "rb") as fh:
                out[name] = fh.read()
    return out


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE)
    return str(path)


# ---------------------------------------------------------------------------------------
# The read-back check itself (no disk needed)

@pytest.fixture(scope="module")
def png_bytes(tmp_path_factory):
    import numpy as np

    path = str(tmp_path_factory.mktemp("png") / "ramp.png")
    ramp = np.linspace(0, 1, 200 * 150 * 3).reshape(150, 200, 3)
    write_png(path, ramp)
    with open(path, "rb") as fh:
        return fh.read()


def png_verdict(tmp_path, data: bytes):
    path = tmp_path / "probe.png"
    path.write_bytes(data)
    with open(path, "rb") as fh:
        return png_problem(fh, len(data))


def test_whole_png_passes(tmp_path, png_bytes):
    assert png_verdict(tmp_path, png_bytes) is None


@pytest.mark.parametrize("keep", [0.0, 0.01, 0.3, 0.5, 0.9, 0.999])
def test_cut_png_fails(tmp_path, png_bytes, keep):
    """A PNG cut anywhere (what a full disk leaves) is refused, whatever the length."""
    cut = png_bytes[:max(1, int(len(png_bytes) * keep))]
    assert png_verdict(tmp_path, cut) is not None


def test_png_with_a_hole_fails(tmp_path, png_bytes):
    """A run of zeros in the middle (a lost buffer) fails the chunk's CRC-32."""
    mid = len(png_bytes) // 2
    holed = png_bytes[:mid] + bytes(64) + png_bytes[mid + 64:]
    assert "CRC" in png_verdict(tmp_path, holed)


def test_empty_image_fails_with_the_final_name(tmp_path):
    tmp = tmp_path / ".out.png.abcdefgh.png"
    tmp.write_bytes(b"")
    with pytest.raises(UserError, match="empty") as info:
        verify_written(str(tmp), "out.png")
    assert str(info.value).startswith("out.png: ")


# ---------------------------------------------------------------------------------------
# A real full disk: a 1 MiB tmpfs (needs root and mount; CI runs as root)

@pytest.fixture
def small_disk(tmp_path):
    """A mounted 1 MiB tmpfs, unmounted afterwards; skips where mounting is not allowed."""
    mount_point = tmp_path / "small"
    mount_point.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount_point)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {proc.stderr.strip() or 'not root'}")
    try:
        yield mount_point
    finally:
        subprocess.run(["umount", "-l", str(mount_point)], capture_output=True)


def fill(folder, leave: int = 0) -> None:
    """Fill the file system of `folder` until at most `leave` bytes are free."""
    with open(os.path.join(folder, "fill"), "wb") as fh:
        with contextlib.suppress(OSError):
            while True:
                free = os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize
                if free <= leave:
                    break
                fh.write(bytes(min(65536, max(1, free - leave))))
                fh.flush()


# (arguments after the scene or command, the output inside the small disk)
FULL_DISK_COMMANDS = {
    "png8": ["{scene}", "-o", "{disk}/good.png"],
    "png16": ["{scene}", "-o", "{disk}/good.png", "--bit-depth", "16"],
    "exr": ["{scene}", "-o", "{disk}/good.exr"],
    "shade-halftone": ["{scene}", "-o", "{disk}/good.png", "--shade", "halftone"],
    "floyd-steinberg": ["{scene}", "-o", "{disk}/good.png", "--halftone", "floyd-steinberg"],
    "separations": ["{scene}", "-o", "{disk}/good.png", "--halftone", "cmyk",
                    "--separations", "{disk}/plate"],
    "halftone-command": ["halftone", "{exr}", "-o", "{disk}/good.png", "-m", "bayer4"],
    "chromaticity": ["chromaticity", "-o", "{disk}/good.png"],
}


@pytest.mark.parametrize("name", list(FULL_DISK_COMMANDS))
def test_full_disk_keeps_the_old_file(small_disk, scene, tmp_path, name):
    """On a full disk every writer fails with exit 2, the old image stays byte for byte
    and no temporary file is left."""
    check_full_disk(small_disk, scene, tmp_path, FULL_DISK_COMMANDS[name], leave=0)


def test_nearly_full_disk_cuts_the_file_and_is_caught(small_disk, scene, tmp_path):
    """Two free pages: libpng writes the first 8 KiB of a 16-bit PNG and drops the rest
    without a word; the read-back finds the cut."""
    check_full_disk(small_disk, scene, tmp_path,
                    ["{scene}", "-o", "{disk}/good.png", "--bit-depth", "16",
                     "--width", "320", "--height", "240"], leave=8192)


def check_full_disk(small_disk, scene, tmp_path, command, leave):
    exr = str(tmp_path / "shaded.exr")
    assert CliRunner().invoke(main, [scene, "-o", exr, "-q"]).exit_code == 0
    args = [a.format(scene=scene, disk=small_disk, exr=exr) for a in command]
    first = CliRunner().invoke(main, args)       # the good files of an earlier run
    assert first.exit_code == 0, first.stderr
    before = snapshot(small_disk)
    fill(small_disk, leave)
    before["fill"] = snapshot(small_disk)["fill"]
    result = CliRunner().invoke(main, args)
    one_line_failure(result, "write failed")
    assert snapshot(small_disk) == before


# ---------------------------------------------------------------------------------------
# Signals: SIGTERM and SIGHUP clean up as SIGINT does

def start_render(tmp_path, size: int):
    """A child rendering a size x size image over an earlier image.png: (target, process)."""
    target = tmp_path / "image.png"
    target.write_bytes(b"an earlier image")
    scene = os.path.join(REPO, "scenes", "stress", "huge_image.yaml")
    proc = subprocess.Popen([sys.executable, "-m", "cg4render", scene, "-o", str(target),
                             "--width", str(size), "--height", str(size)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return target, proc


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_signal_removes_the_temporary_file(tmp_path, signum):
    """The signal arrives while the temporary file exists: it is removed, the old image
    stays, one line, exit 128 + the signal (SIGINT: tests/test_bad_input.py)."""
    target, proc = start_render(tmp_path, 4096)
    deadline = time.monotonic() + 60
    while not any(n.startswith(".image.png.") for n in os.listdir(tmp_path)):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum, (proc.returncode, err)
    assert len(err.strip().splitlines()) == 1 and err.startswith("cg4render: interrupted")
    assert os.listdir(tmp_path) == ["image.png"]
    assert target.read_bytes() == b"an earlier image"


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.5, 1.0, 1.5])
def test_early_sigterm_never_replaces_the_output(tmp_path, delay):
    """SIGTERM early, while the command starts or in the render's first second (an
    import that swallows the exception may let the render go on): the file is never
    renamed into place."""
    # 8192 x 8192: about 5 s, still running when the signal comes (4096: 1.3 s)
    target, proc = start_render(tmp_path, 8192)
    time.sleep(delay)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode in (128 + signal.SIGTERM, -signal.SIGTERM), (proc.returncode, err)
    assert os.listdir(tmp_path) == ["image.png"]
    assert target.read_bytes() == b"an earlier image"


# ---------------------------------------------------------------------------------------
# Modes and names

def test_existing_mode_is_kept(scene, tmp_path):
    target = tmp_path / "private.png"
    target.write_bytes(b"old")
    target.chmod(0o600)
    assert CliRunner().invoke(main, [scene, "-o", str(target), "-q"]).exit_code == 0
    assert stat.S_IMODE(target.stat().st_mode) == 0o600
    assert target.read_bytes().startswith(b"\x89PNG")


@pytest.mark.parametrize("umask, mode", [(0o077, 0o600), (0o002, 0o664), (0o022, 0o644)])
def test_new_file_honours_umask(scene, tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        result = CliRunner().invoke(main, [scene, "-o", str(tmp_path / "new.png"), "-q"])
    finally:
        os.umask(old)
    assert result.exit_code == 0, result.stderr
    assert stat.S_IMODE((tmp_path / "new.png").stat().st_mode) == mode


def test_longest_file_name_is_written(scene, tmp_path):
    """A 255-byte name (NAME_MAX) works although ".NAME.xxxxxxxx.png" would not fit."""
    name = "a" * 251 + ".png"
    result = CliRunner().invoke(main, [scene, "-o", str(tmp_path / name), "-q"])
    assert result.exit_code == 0, result.stderr
    assert sorted(os.listdir(tmp_path)) == sorted([name, "scene.yaml"])


def test_too_long_file_name_is_one_line(scene, tmp_path):
    result = CliRunner().invoke(main, [scene, "-o", str(tmp_path / ("a" * 300 + ".png"))])
    one_line_failure(result, "too long")
    assert sorted(os.listdir(tmp_path)) == ["scene.yaml"]


# ---------------------------------------------------------------------------------------
# Collisions: an output that would overwrite an input or another output

COLLISIONS = {
    "output is the scene": (["{d}/scene.png", "-o", "{d}/scene.png"],
                            "the output is the scene file"),   # a scene named *.png
    "output is a plate": (["{scene}", "-o", "{d}/p_k.png", "--halftone", "cmyk",
                           "--separations", "{d}/p"], "two outputs are one file"),
    "diff -o expected": (["diff", "{d}/a.png", "{d}/b.png", "-o", "{d}/a.png"],
                         "the output is the expected image"),
    "diff -o actual": (["diff", "{d}/a.png", "{d}/b.png", "-o", "{d}/./b.png"],
                       "the output is the actual image"),
    "halftone -o input": (["halftone", "{d}/a.png", "-o", "{d}/a.png"],
                          "the output is the input image"),
    "halftone plate input": (["halftone", "{d}/a_k.png", "-m", "cmyk", "--separations",
                              "{d}/a", "-o", "{d}/x.png"], "the output is the input image"),
}


@pytest.mark.parametrize("name", list(COLLISIONS))
def test_collision_is_refused(scene, tmp_path, name):
    d = str(tmp_path)
    for png in ("a.png", "b.png", "a_k.png"):
        CliRunner().invoke(main, [scene, "-o", os.path.join(d, png), "-q"])
    with open(os.path.join(d, "scene.png"), "w") as fh:
        fh.write(SCENE)
    args, expect = COLLISIONS[name]
    before = snapshot(d)
    result = CliRunner().invoke(main, [a.format(scene=scene, d=d) for a in args])
    one_line_failure(result, expect)
    assert snapshot(d) == before
