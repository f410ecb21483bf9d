"""Every bad input in tests/bad/: one line on stderr naming file (and line), exit 2, nothing written.

The corpus and what each case must say are listed in tests/bad/cases.yaml. Each case runs
the real command line in-process (click's CliRunner, fast); a few also run in a child
process, to see the real stderr and exit code with no traceback.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
import warnings

import pytest
import yaml
from click.testing import CliRunner

from cg4render.cli import main

BAD = os.path.join(os.path.dirname(os.path.abspath(__file__)), "bad")
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
with open(os.path.join(BAD, "cases.yaml")) as fh:
    CASES = yaml.safe_load(fh)
GOOD_BYTES = b"a good image from an earlier run"
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def test_corpus_is_large_and_listed():
    """At least 40 cases, and every file in tests/bad is a listed case (none forgotten)."""
    assert len(CASES) >= 40
    listed = {c["file"] for c in CASES}
    on_disk = {f for f in os.listdir(BAD) if f.endswith(".yaml") and f != "cases.yaml"}
    assert on_disk <= listed
    assert len({c["file"] for c in CASES}) == len(CASES)


def prepare(case, tmp_path):
    """(scene path, output path, folder that must stay clean, files the test made)."""
    scene = os.path.join(BAD, case["file"])
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    output = str(out_dir / "image.png")
    setup = case.get("setup")
    preexisting = {"image.png"}
    if setup == "output_missing_folder":
        output = str(out_dir / "no" / "such" / "folder" / "image.png")
    elif setup == "output_is_folder":
        os.mkdir(output)
    elif setup == "output_gif":
        output = str(out_dir / "image.gif")
    elif setup == "output_read_only":
        if IS_ROOT:  # root writes anywhere permissions allow; use a folder the kernel refuses
            if os.access("/proc/1", os.W_OK):
                pytest.skip("no read-only folder available to root here")
            output = "/proc/1/image.png"
        else:
            ro = out_dir / "read-only"
            ro.mkdir()
            ro.chmod(0o555)
            output = str(ro / "image.png")
            preexisting.add("read-only")
    elif setup in ("unreadable_scene", "unreadable_mesh"):
        if IS_ROOT:
            pytest.skip("root reads files without read permission")
        copy = tmp_path / "scene"
        shutil.copytree(BAD, copy, ignore=shutil.ignore_patterns("folder.obj"))
        scene = str(copy / case["file"])
        target = scene if setup == "unreadable_scene" else str(copy / "meshes" / "unreadable.obj")
        os.chmod(target, 0)
    if setup not in ("output_is_folder", "output_missing_folder", "output_gif"):
        with open(os.path.join(out_dir, "image.png"), "wb") as fh:
            fh.write(GOOD_BYTES)     # a good file from an earlier run must survive
    return scene, output, out_dir, preexisting


def check_outcome(case, scene, output, out_dir, preexisting, exit_code, stderr, stdout):
    lines = [l for l in stderr.splitlines() if l.strip()]
    assert exit_code == 2, (exit_code, stderr)
    assert len(lines) == 1, stderr
    line = lines[0]
    assert line.startswith("cg4render: "), line
    assert "Traceback" not in stderr and "Error:" not in stdout
    named = output if case.get("setup", "").startswith("output_") else scene  # the file at fault
    where = named if case["line"] is None else f"{named}:{case['line']}:"
    assert where in line, (where, line)
    assert case["expect"] in line, (case["expect"], line)
    # nothing written: no new file, no temporary file, the earlier good file untouched
    left = set(os.listdir(out_dir))
    assert left <= preexisting, left
    good = os.path.join(out_dir, "image.png")
    if os.path.isfile(good):
        with open(good, "rb") as fh:
            assert fh.read() == GOOD_BYTES
    if case.get("setup") == "output_is_folder":
        assert os.listdir(good) == []


@pytest.mark.parametrize("case", CASES, ids=[c["file"] for c in CASES])
def test_bad_input(case, tmp_path):
    scene, output, out_dir, preexisting = prepare(case, tmp_path)
    with warnings.catch_warnings(record=True) as printed:    # a warning is a line on stderr
        warnings.simplefilter("always")
        result = CliRunner().invoke(main, [scene, "-o", output, *case.get("args", [])])
    assert [str(w.message) for w in printed] == []
    assert not isinstance(result.exception, Exception) or isinstance(
        result.exception, SystemExit), result.exception
    check_outcome(case, scene, output, out_dir, preexisting, result.exit_code, result.stderr,
                  result.stdout)


@pytest.mark.parametrize("name", ["yaml_bad_indent.yaml", "mesh_garbage_obj.yaml",
                                  "mesh_ply_1e12_faces.yaml", "image_too_large.yaml",
                                  "mesh_reach_1e308_obj.yaml"])
def test_bad_input_in_a_child_process(name, tmp_path):
    """The real process: exit status 2, one stderr line, no traceback."""
    case = next(c for c in CASES if c["file"] == name)
    scene, output, out_dir, preexisting = prepare(case, tmp_path)
    proc = subprocess.run([sys.executable, "-m", "cg4render", scene, "-o", output,
                           *case.get("args", [])], capture_output=True, text=True, cwd=REPO,
                          timeout=120)
    check_outcome(case, scene, output, out_dir, preexisting, proc.returncode, proc.stderr,
                  proc.stdout)


def test_scene_file_too_large(tmp_path):
    """A scene over the size limit is refused before it is read (a sparse 17 MB file)."""
    from cg4render.scene import MAX_SCENE_BYTES

    scene = tmp_path / "huge.yaml"
    with open(scene, "wb") as fh:
        fh.truncate(MAX_SCENE_BYTES + 1)
    result = CliRunner().invoke(main, [str(scene), "-o", str(tmp_path / "x.png")])
    assert result.exit_code == 2
    assert "too large" in result.stderr and str(scene) in result.stderr
    assert not (tmp_path / "x.png").exists()


def test_failed_write_leaves_nothing(tmp_path):
    """atomic_path: an exception while the file is written removes the temporary file and
    leaves the earlier file as it was."""
    from cg4render.io.image import atomic_path

    target = tmp_path / "image.png"
    target.write_bytes(GOOD_BYTES)
    with pytest.raises(RuntimeError):
        with atomic_path(str(target)) as tmp:
            with open(tmp, "wb") as fh:
                fh.write(b"half an image")
            raise RuntimeError("the disk is full")
    assert os.listdir(tmp_path) == ["image.png"]
    assert target.read_bytes() == GOOD_BYTES


def test_interrupted_render_leaves_nothing(tmp_path):
    """Ctrl-C while the image is being written: exit 130, one line, the earlier image intact."""
    target = tmp_path / "image.png"
    target.write_bytes(GOOD_BYTES)
    scene = os.path.join(REPO, "scenes", "stress", "huge_image.yaml")
    # a shell's background job inherits SIGINT ignored; the child gets the default back
    proc = subprocess.Popen([sys.executable, "-m", "cg4render", scene, "-o", str(target),
                             "--width", "4096", "--height", "4096"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60   # interrupt once the temporary file exists
    while len(os.listdir(tmp_path)) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (proc.returncode, err)
    assert err.strip() == "cg4render: interrupted"
    assert os.listdir(tmp_path) == ["image.png"]
    assert target.read_bytes() == GOOD_BYTES
