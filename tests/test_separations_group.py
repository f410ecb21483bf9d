"""CMYK plates are written as a group: the image and its four plates replace the old
ones together, or, if any fails (here one plate's verification, as on a full disk),
none does and no temporary file is left. The failing plate is chosen to be written
(or closed) after others, which would otherwise already be in place."""

import os

import numpy as np
import pytest

from cg4render.errors import UserError
from cg4render.io import image as image_io
from cg4render.post.halftone import separation_paths, write_separations


def gradient(path, flip: bool) -> None:
    x = np.linspace(0, 1, 40)
    rgb = np.stack(np.broadcast_arrays(x[None, :], x[:, None] * 0 + 0.3, x[:, None]), -1)
    image_io.write_png(str(path), (rgb[:, ::-1] if flip else rgb).astype(np.float32))


def fail_on_plate(monkeypatch, ink: str):
    real = image_io.verify_written

    def verify(tmp, path, image=True):
        if path.endswith(f"_{ink}.png"):
            raise UserError("write failed: injected (is the disk full?)", path)
        return real(tmp, path, image)

    monkeypatch.setattr(image_io, "verify_written", verify)


def snapshot(folder) -> dict:
    return {name: (folder / name).read_bytes() for name in sorted(os.listdir(folder))}


def test_halftone_command_plates_are_all_or_nothing(tmp_path, monkeypatch):
    from cg4render.cli.halftone import halftone_file
    first, second = tmp_path / "in" / "a.png", tmp_path / "in" / "b.png"
    first.parent.mkdir()
    gradient(first, False)
    gradient(second, True)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    output, stem = str(out_dir / "cmyk.png"), str(out_dir / "plate")
    halftone_file(str(first), output, "cmyk", False, stem, False, "linear")
    before = snapshot(out_dir)
    assert len(before) == 5
    fail_on_plate(monkeypatch, "c")          # the plates are closed k, y, m, c
    with pytest.raises(UserError, match="injected"):
        halftone_file(str(second), output, "cmyk", False, stem, False, "linear")
    assert snapshot(out_dir) == before          # no file replaced, no temporary left
    monkeypatch.undo()
    halftone_file(str(second), output, "cmyk", False, stem, False, "linear")
    after = snapshot(out_dir)
    assert after.keys() == before.keys()
    assert all(after[name] != before[name] for name in ("cmyk.png", "plate_c.png"))


def test_write_separations_is_all_or_nothing(tmp_path, monkeypatch):
    rng = np.random.default_rng(0)
    stem = tmp_path / "sep"
    write_separations(stem, rng.random((16, 16, 4)) > 0.5)
    before = snapshot(tmp_path)
    assert sorted(before) == sorted(os.path.basename(p) for p in separation_paths(stem))
    fail_on_plate(monkeypatch, "k")          # written c, m, y, k
    with pytest.raises(UserError, match="injected"):
        write_separations(stem, rng.random((16, 16, 4)) > 0.5)
    assert snapshot(tmp_path) == before
