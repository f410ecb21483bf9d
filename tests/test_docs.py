"""Every python code block in README.md and docs/*.md runs, and its test_* functions pass.

Each block runs in a fresh namespace, in a scratch folder that has the repository's
scenes/ beside it (the examples use relative paths); a `test_*(golden)` function it
defines is called with a golden checker that writes its references into the scratch
folder, then called again to check against them.
"""

from __future__ import annotations

import inspect
import os
import re
from pathlib import Path

import pytest

from cg4render import hsr
from cg4render.tools.golden import GoldenChecker, GoldenSettings

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def python_blocks():
    for page in PAGES:
        for k, match in enumerate(BLOCK.finditer(page.read_text())):
            yield pytest.param(match.group(1), id=f"{page.relative_to(ROOT)}-{k}")


def checker(folder: Path, update: bool) -> GoldenChecker:
    settings = GoldenSettings(golden_dir=folder / "golden", results_dir=folder / "results",
                              update=update, invocation_dir=folder, rootdir=folder,
                              update_command="make golden", fail=0.004, failpercent=0.02,
                              hardfail=0.012)
    return GoldenChecker(settings, node=type("Node", (), {"nodeid": "docs_example"})())


def test_the_docs_have_python_examples():
    assert len(list(python_blocks())) >= 2


@pytest.mark.parametrize("code", list(python_blocks()))
def test_python_block_runs(code, tmp_path, monkeypatch):
    # a block may register an HSR algorithm (docs/architecture.md's toy): undo it after
    monkeypatch.setattr(hsr, "REGISTRY", dict(hsr.REGISTRY))
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "docs_example"}
    exec(compile(code, "<docs>", "exec"), namespace)
    tests = [f for name, f in namespace.items() if name.startswith("test_") and callable(f)]
    for update in (True, False):   # write the references, then pass against them
        for test in tests:
            assert list(inspect.signature(test).parameters) == ["golden"], test.__name__
            test(checker(tmp_path, update))
    assert os.path.isdir(tmp_path)
