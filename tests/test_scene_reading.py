"""Bounded time and memory for any scene path: FIFOs, devices, long lists, alias bombs.

Each attack runs the real command in a child process under an address-space limit
(resource.setrlimit) and a timeout: exit 2, one line, no traceback, nothing written.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from cg4render.errors import MAX_MESSAGE_CHARS, UserError

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LIMITED = """\
import resource, sys
limit = int(sys.argv[1]) << 20
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
from cg4render.cli import main
sys.argv = ["cg4render", *sys.argv[2:]]
main()
"""


def run_limited(args, cwd, megabytes=1024, timeout=60):
    """The command line under an address-space limit; returns the CompletedProcess."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-c", LIMITED, str(megabytes), *args],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=timeout)


def assert_one_line_exit_2(proc, expect, folder):
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert len(lines) == 1 and lines[0].startswith("cg4render: ") and expect in lines[0], \
        proc.stderr
    assert "Traceback" not in proc.stderr
    assert not os.path.exists(os.path.join(folder, "out.png"))


def test_fifo_is_refused_at_once(tmp_path):
    """A FIFO with no writer: refused without waiting (the timeout would fire)."""
    fifo = tmp_path / "scene.yaml"
    os.mkfifo(fifo)
    proc = run_limited([str(fifo), "-o", str(tmp_path / "out.png")], tmp_path, timeout=30)
    assert_one_line_exit_2(proc, "not a regular file", tmp_path)


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_device_is_refused_without_reading_it(tmp_path, device):
    if not os.path.exists(device):
        pytest.skip(f"no {device} here")
    proc = run_limited([device, "-o", str(tmp_path / "out.png")], tmp_path, megabytes=700)
    assert_one_line_exit_2(proc, "not a regular file", tmp_path)


def test_alias_bomb_is_refused_in_bounded_memory(tmp_path):
    """Nine levels of nine aliases: refused from the composed nodes, before anything
    walks the 10^9-node tree (the loader used to take 5.7-7.5 GB here)."""
    scene = os.path.join(REPO, "tests", "bad", "yaml_alias_bomb.yaml")
    proc = run_limited([scene, "-o", str(tmp_path / "out.png")], tmp_path, megabytes=700)
    assert_one_line_exit_2(proc, "aliases expand to more than", tmp_path)


@pytest.mark.parametrize("head, expect", [
    # one anchor named 40000 times (120000 nodes expanded): each alias counts its tree
    ("a: &a [1, 2]\nb: [" + ", ".join(["*a"] * 40000) + "]\n", "aliases expand to more than"),
    # a 600 KB background of 300000 numbers: refused at the node cap while composed
    ("image: {background: [" + ", ".join(["0.5"] * 300000) + "]}\n",
     "more than 100000 YAML nodes"),
], ids=["alias-fan", "long-list"])
def test_too_many_nodes_is_one_short_line(tmp_path, head, expect):
    scene = tmp_path / "many.yaml"
    scene.write_text(head + "objects: [{primitive: cube}]\n")
    proc = run_limited([str(scene), "-o", str(tmp_path / "out.png")], tmp_path)
    assert_one_line_exit_2(proc, expect, tmp_path)
    assert len(proc.stderr) < 2 * MAX_MESSAGE_CHARS


def test_messages_are_escaped_and_bounded():
    """Control characters become \\xNN; a message longer than the cap keeps both ends."""
    text = str(UserError("mesh \x1b]0;pwned\x07 " + "x" * 5000 + " end", "a\x1bb.yaml", 3))
    assert "\x1b" not in text and "\x07" not in text
    assert text.startswith("a\\x1bb.yaml:3: mesh \\x1b]0;pwned\\x07")
    assert text.endswith(" end") and len(text) < MAX_MESSAGE_CHARS + 40
