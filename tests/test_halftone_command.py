"""`cg4render halftone IMAGE`: known answers through real files, plates, and user errors."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from cg4render.cli import main
from cg4render.io.image import read_image, write_pixels


def run(*args):
    return CliRunner().invoke(main, ["halftone", *map(str, args)])


def test_srgb_png_is_decoded_before_halftoning(tmp_path):
    # code 128 decodes to ((128/255 + 0.055) / 1.055)^2.4 = 0.2158 linear; 0.2158 * 64
    # = 13.8, so 14 of every 64 pixels are on with bayer8 (not 32: no halftoning of codes)
    src = tmp_path / "grey.png"
    write_pixels(str(src), np.full((16, 16, 3), 128, np.uint8))
    out = tmp_path / "out.png"
    result = run(src, "-m", "bayer8", "-o", out)
    assert result.exit_code == 0, result.output
    codes = np.rint(read_image(str(out)) * 255)
    assert set(np.unique(codes)) <= {0.0, 255.0}
    assert (codes[..., 0] == 255).mean() == pytest.approx(14 / 64)


def test_exr_is_linear_and_grows_by_default(tmp_path):
    src = tmp_path / "quarter.exr"
    write_pixels(str(src), np.full((4, 6, 3), 0.25, np.float32), ("R", "G", "B"))
    out = tmp_path / "out.png"
    assert run(src, "-o", out).exit_code == 0          # default 3x3, grown
    img = read_image(str(out))
    assert img.shape[:2] == (12, 18)
    # 0.25 * 9 = 2.25 -> level 2: 2 of 9 pixels on
    assert (img[..., 0] > 0.5).mean() == pytest.approx(2 / 9)
    assert run(src, "--keep-size", "-o", out).exit_code == 0
    assert read_image(str(out)).shape[:2] == (4, 6)


def test_cmyk_plates_are_written(tmp_path):
    src = tmp_path / "red.exr"
    write_pixels(str(src), np.broadcast_to(np.array([1, 0, 0], np.float32), (8, 8, 3)).copy(),
                 ("R", "G", "B"))
    result = run(src, "-m", "cmyk", "--separations", tmp_path / "plate", "-o", tmp_path / "c.png")
    assert result.exit_code == 0, result.output
    plates = [read_image(str(tmp_path / f"plate_{s}.png"))[..., 0] for s in "cmyk"]
    # red = magenta + yellow, solid: those plates are all ink (black), C and K all paper
    assert [float(p.mean()) for p in plates] == [1.0, 0.0, 0.0, 1.0]


@pytest.mark.parametrize("args, message", [
    (["-m", "bayer8", "--separations", "x"], "--separations needs --method cmyk"),
    (["-o", "out.exr"], "8-bit PNG"),
])
def test_user_errors_exit_2_in_one_line(tmp_path, args, message):
    src = tmp_path / "grey.png"
    write_pixels(str(src), np.full((2, 2, 3), 100, np.uint8))
    result = run(src, *args)
    assert result.exit_code == 2
    assert message in result.output and len(result.output.strip().splitlines()) == 1


def test_render_shade_halftone_writes_a_bilevel_png_grown_by_3(tmp_path):
    """The renderer's path: `--shade halftone` is 3x3 grown; the 8-bit file holds only 0 and 255."""
    from pathlib import Path

    scene = Path(__file__).resolve().parents[1] / "scenes" / "halftone_bunny.yaml"
    out = tmp_path / "bunny.png"
    result = CliRunner().invoke(main, [str(scene), "--shade", "halftone", "--width", "40",
                                       "--height", "30", "-o", str(out)])
    assert result.exit_code == 0, result.output
    codes = np.rint(read_image(str(out)) * 255)
    assert codes.shape[:2] == (90, 120)
    assert set(np.unique(codes)) == {0.0, 255.0}


def test_render_with_separations_matches_plain_cmyk_render(tmp_path):
    """`--halftone cmyk --separations STEM` writes the same print as `--halftone cmyk`,
    and plates that are exactly the separations of the Phong image."""
    from pathlib import Path

    from cg4render.post import halftone as H
    from cg4render.render import RenderOptions, render_scene
    from cg4render.scene import load_scene

    scene = Path(__file__).resolve().parents[1] / "scenes" / "halftone_bunny.yaml"
    size = ["--width", "48", "--height", "36"]
    plain, with_plates = tmp_path / "plain.png", tmp_path / "print.png"
    runner = CliRunner()
    assert runner.invoke(main, [str(scene), "--halftone", "cmyk", *size, "-o", str(plain)]).exit_code == 0
    result = runner.invoke(main, [str(scene), "--halftone", "cmyk", *size, "-o", str(with_plates),
                                  "--separations", str(tmp_path / "bunny")])
    assert result.exit_code == 0, result.output
    assert plain.read_bytes() == with_plates.read_bytes()
    shaded = render_scene(load_scene(str(scene)), RenderOptions(width=48, height=36)).rgb
    seps = H.cmyk_separations(shaded.astype(np.float64))
    for ink, s in enumerate("cmyk"):
        plate = np.rint(read_image(str(tmp_path / f"bunny_{s}.png"))[..., 0] * 255)
        assert np.array_equal(plate, np.where(seps[..., ink] > 0.5, 0, 255)), s


def test_render_separations_need_cmyk(tmp_path):
    from pathlib import Path

    scene = Path(__file__).resolve().parents[1] / "scenes" / "halftone_bunny.yaml"
    result = CliRunner().invoke(main, [str(scene), "--halftone", "bayer8", "-o",
                                       str(tmp_path / "x.png"), "--separations", str(tmp_path / "p")])
    assert result.exit_code == 2
    assert "--separations needs --halftone cmyk" in result.output
    assert list(tmp_path.iterdir()) == []   # nothing rendered, nothing written
