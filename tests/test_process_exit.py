"""The `cg4render` process ends without Python's teardown (cli.end_process), and loses
nothing by it: its lines, its exit code, the atexit handlers and other threads' work."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cg4render.io.image import read_image

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "default.yaml"


def run_cli(code: str, cwd, *args):
    """subprocess result of `code` with sys.argv = ['cg4render', *args]."""
    prelude = f"import sys\nsys.argv = ['cg4render', *{list(map(str, args))!r}]\n"
    return subprocess.run([sys.executable, "-c", prelude + code], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_the_module_renders_and_reports_through_a_pipe(tmp_path):
    out = tmp_path / "out.png"
    done = subprocess.run([sys.executable, "-m", "cg4render", str(SCENE), "-o", str(out),
                           "--width", "64", "--height", "48"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("wrote ") and done.stderr == ""   # the buffered line
    image = read_image(str(out))
    assert image.shape == (48, 64, 3) and np.ptp(image) > 0


def test_bad_input_keeps_its_line_and_code(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("image: {width: -3}\n")
    done = subprocess.run([sys.executable, "-m", "cg4render", str(bad), "-o",
                           str(tmp_path / "x.png")], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 2
    assert len(done.stderr.splitlines()) == 1 and str(bad) in done.stderr
    assert not (tmp_path / "x.png").exists()


# What must still happen after the command: an atexit handler runs; another Python
# thread still running gets the normal exit (sys.exit waits for it), as without
# end_process. Each prints the line it adds last.
AFTER_THE_COMMAND = {
    "an atexit handler": "import atexit\n"
                         "atexit.register(lambda: print('last line', flush=True))\n",
    "a live thread": "import threading, time\n"
                     "def late():\n    time.sleep(0.5)\n    print('last line', flush=True)\n"
                     "threading.Thread(target=late).start()\n",
}


@pytest.mark.parametrize("case", AFTER_THE_COMMAND)
def test_what_runs_after_the_command_still_runs(tmp_path, case):
    done = run_cli(AFTER_THE_COMMAND[case] + "from cg4render.cli import run\nrun()\n",
                   tmp_path, "--version")
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "last line"


def test_exit_codes_as_sys_exit_gives_them(tmp_path):
    from_code = {"None": 0, "3": 3, "'text'": 1}
    for value, status in from_code.items():
        done = run_cli(f"from cg4render.cli import end_process\nend_process({value})\n",
                       tmp_path)
        assert done.returncode == status, value
        assert done.stderr == ("text\n" if value == "'text'" else "")
