"""`cg4render chromaticity` (a golden image, same bytes each run) and `cg4render color`."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from click.testing import CliRunner

from cg4render import color as C
from cg4render.cli import main

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import colour  # test-only oracle

GOLDEN_ARGS = ["--mark", "#cc8040", "--mark", "hsv:300,0.8,0.8", "--mark", "wavelength:500",
               "--gamut", "0.68,0.32;0.265,0.69;0.15,0.06"]


def run(*args):
    result = CliRunner().invoke(main, list(args))
    return result


@pytest.fixture(scope="module")
def diagram_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("cie") / "cie.png"
    result = run("chromaticity", "-o", str(path), *GOLDEN_ARGS)
    assert result.exit_code == 0, result.output
    return path


def test_chromaticity_diagram_golden(golden, diagram_path):
    # reference drawn by matplotlib 3.11 (Agg, bundled DejaVu Sans); idiff thresholds:
    # at most 0.02 % of values more than 1/255 off, none more than 3/255
    golden.check(diagram_path, "chromaticity", linear=False)


def test_chromaticity_is_the_same_bytes_each_run(tmp_path, diagram_path):
    again = tmp_path / "again.png"
    assert run("chromaticity", "-o", str(again), *GOLDEN_ARGS).exit_code == 0
    assert again.read_bytes() == diagram_path.read_bytes()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".cg4render-")]  # no temp left


def test_chromaticity_fill_is_the_colour_of_each_chromaticity():
    """Inside the sRGB gamut the fill at a chromaticity is that colour at full brightness."""
    from cg4render.color.diagram import draw_chromaticity_diagram_mapped

    pixels, xy_to_pixel = draw_chromaticity_diagram_mapped()
    assert pixels.shape == (1050, 1000, 3) and pixels.dtype == np.uint8
    linear = np.array([[0.1, 1.0, 0.3], [1.0, 0.05, 0.6], [0.2, 0.3, 1.0], [0.6, 1.0, 0.1],
                       [0.05, 0.6, 1.0]])
    expected = np.rint(C.srgb_encode(linear / linear.max(axis=1, keepdims=True)) * 255)
    cols_rows = xy_to_pixel(C.linear_rgb_to_xyy(linear)[:, :2])
    for (col, row), want in zip(cols_rows, expected):
        window = pixels[int(row) - 1:int(row) + 2, int(col) - 1:int(col) + 2].reshape(-1, 3)
        assert np.all(np.abs(np.median(window, axis=0) - want) <= 3), (col, row, want)
    # outside the horseshoe (below the line of purples) the figure is white paper
    col, row = xy_to_pixel([[0.66, 0.05]])[0]
    assert np.all(pixels[int(row), int(col)] == 255)


def test_bad_arguments_are_one_line_errors(tmp_path):
    for args in (["chromaticity", "-o", str(tmp_path / "x.png"), "--gamut", "0.1,0.2;0.3"],
                 ["chromaticity", "-o", str(tmp_path / "x.png"), "--mark", "hsv:1,2"],
                 ["chromaticity", "-o", str(tmp_path / "no" / "such" / "x.png")],
                 ["color", "nonsense"], ["color", "#ff0000", "--to", "lab"]):
        result = run(*args)
        assert result.exit_code == 2, (args, result.output)
        assert result.stderr.startswith("cg4render: ") and result.stderr.count("\n") == 1
    assert not (tmp_path / "x.png").exists()


def _rows(output: str) -> dict:
    rows = {}
    for line in output.splitlines():
        label, _, value = line.partition("  ")
        rows[label.strip()] = value.strip()
    return rows


def test_color_prints_every_model():
    result = run("color", "#ff0000")
    assert result.exit_code == 0, result.output
    rows = _rows(result.output)
    assert rows["hex"] == "#ff0000"
    assert [float(v) for v in rows["hsv"].split()] == [0.0, 1.0, 1.0]
    assert [float(v) for v in rows["hls"].split()] == [0.0, 0.5, 1.0]
    assert [float(v) for v in rows["cmyk"].split()] == [0.0, 1.0, 1.0, 0.0]
    assert np.allclose([float(v) for v in rows["yiq"].split()], [0.30, 0.599, 0.213], atol=1e-6)
    assert np.allclose([float(v) for v in rows["xyY"].split()], [0.64, 0.33, 0.2126], atol=1e-4)
    # dominant wavelength of the sRGB red: colour-science gives the nearest 1 nm row
    xy = C.linear_rgb_to_xyy([1.0, 0.0, 0.0])[:2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = float(colour.dominant_wavelength(xy, C.SRGB_WHITE_XY)[0])
        purity = float(colour.excitation_purity(xy, C.SRGB_WHITE_XY))
    nm = float(rows["dominant wavelength"].split()[0])
    assert abs(nm - ref) <= 0.55
    assert float(rows["excitation purity"]) == pytest.approx(purity, abs=1e-6)


@pytest.mark.parametrize("text", ["hsv:300,0.8,0.8", "{hsv: [300, 0.8, 0.8]}", "#cc29cc"])
def test_color_purple_is_marked_complementary(text):
    result = run("color", text, "--to", "hsv")
    assert result.exit_code == 0, result.output
    rows = _rows(result.output)
    assert "purple" in rows["dominant wavelength"] and "c nm" in rows["dominant wavelength"]


@pytest.mark.parametrize("text,expected", [
    ("0.8,0.5,0.3", [0.8, 0.5, 0.3]),
    ("[0.8, 0.5, 0.3]", [0.8, 0.5, 0.3]),
    ("hsv:120,1,1", [0.0, 1.0, 0.0]),
    ("{cmyk: [0, 1, 1, 0]}", [1.0, 0.0, 0.0]),
    ("#0000ff", [0.0, 0.0, 1.0]),
])
def test_color_text_forms(text, expected):
    from cg4render.cli.color import parse_color_text

    assert np.allclose(parse_color_text(text), expected, atol=1e-12)


def test_color_grey_has_no_dominant_wavelength():
    rows = _rows(run("color", "#808080", "--to", "rgb").output)
    assert "achromatic" in rows["dominant wavelength"]
    assert float(rows["excitation purity"]) == 0.0


def test_cmyk_print_gamut_lab_conversion_matches_colour_science():
    from cg4render.color.diagram import D50_XYZ, ISO_12647_2_PT1_LAB, lab_to_xyz

    lab = np.vstack([ISO_12647_2_PT1_LAB, [[5.0, 10.0, -10.0], [100.0, 0.0, 0.0]]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = colour.Lab_to_XYZ(lab, colour.XYZ_to_xy(D50_XYZ))
    assert np.allclose(lab_to_xyz(lab), ref, rtol=0, atol=1e-12)


def color_rows(*args):
    from click.testing import CliRunner

    from cg4render.cli import main

    result = CliRunner().invoke(main, ["color", *args])
    return result, dict(line.split("  ", 1) for line in result.output.splitlines() if "  " in line)


def test_a_700_nm_light_has_its_dominant_wavelength_at_the_red_end_of_the_locus():
    """Every 1 nm row from 699 to 780 nm has one chromaticity; a ray from the white that
    meets the purple line at that end meets the locus."""
    from cg4render.color import cie

    for nm in (700.0, 720.0, 780.0):
        dom = cie.dominant_wavelength(cie.wavelength_to_xy(nm))
        assert 698.9 <= float(dom.wavelength) <= 780.0, nm   # not purple: on the locus
    result, rows = color_rows("wavelength:700", "--to", "rgb")
    assert result.exit_code == 0
    assert rows["dominant wavelength"].strip().startswith("699.0 nm")
    # a real purple stays purple
    assert float(cie.dominant_wavelength([0.5, 0.2]).wavelength) < 0


def test_exact_d65_grey_is_achromatic_and_no_value_prints_as_minus_zero():
    result, rows = color_rows("{xyY: [0.3127, 0.329, 0.5]}", "--to", "yiq,hsv,xyY")
    assert result.exit_code == 0
    assert "achromatic" in rows["dominant wavelength"]
    assert "-0.000000" not in result.output
    # just above the stated purity a colour has its wavelength again
    result, rows = color_rows("{xyY: [0.3137, 0.329, 0.5]}", "--to", "rgb")
    assert rows["dominant wavelength"].strip().endswith("(white D65)")


@pytest.mark.parametrize("name, hexcode", [("red", "#ff0000"), ("green", "#008000"),
                                           ("Rebecca Purple", "#663399"), ("grey", "#808080")])
def test_css_colour_names_are_taken_wherever_a_colour_is(tmp_path, name, hexcode):
    from cg4render.color.parse import parse_color
    from cg4render.scene import load_scene

    np.testing.assert_array_equal(parse_color(name), parse_color(hexcode))
    result, rows = color_rows(name, "--to", "hex")
    assert rows["hex"].strip() == hexcode
    scene = tmp_path / "s.yaml"
    scene.write_text(f"image: {{background: {name}}}\nobjects:\n  - primitive: cube\n"
                     f"    material: {{color: '{name}'}}\n")
    loaded = load_scene(str(scene))
    assert loaded.image.background == tuple(parse_color(hexcode))
    assert loaded.objects[0].material.color == tuple(parse_color(hexcode))


def test_a_misspelt_colour_name_is_one_line_with_a_suggestion():
    result, _ = color_rows("redd")
    assert result.exit_code == 2
    assert "did you mean 'red'" in result.output and len(result.output.strip().splitlines()) == 1


def test_a_wavelength_mark_is_drawn_at_its_spectral_chromaticity_and_in_srgb():
    from cg4render.cli.color import mark_from_text
    from cg4render.color import cie, models

    mark = mark_from_text("wavelength:500")
    np.testing.assert_allclose(mark.xy, cie.wavelength_to_xy(500.0))
    mapped = models.linear_rgb_to_xyy(mark.linear_rgb)[:2]
    assert np.linalg.norm(mapped - mark.xy) > 0.1       # the sRGB point is far inside
    assert mark_from_text("#cc8040").xy is None          # an sRGB colour is its own point
