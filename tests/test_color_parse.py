"""Scene colour forms: every model gives the same linear RGB; bad input is one short ValueError."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from cg4render import color as C
from cg4render.color import parse_color

TIGHT = 1e-12


def test_plain_list_is_linear_rgb():
    out = parse_color([0.8, 0.5, 0.3])
    assert out.dtype == np.float64 and out.shape == (3,)
    assert np.array_equal(out, [0.8, 0.5, 0.3])
    assert np.array_equal(parse_color([2, 0, 1]), [2.0, 0.0, 1.0])  # light intensities may exceed 1


def test_hex_is_srgb_encoded():
    # #cc8040 = (204, 128, 64) / 255 encoded; decoded by the IEC 61966-2-1 curve
    expected = C.srgb_decode(np.array([204, 128, 64]) / 255.0)
    assert np.allclose(parse_color("#cc8040"), expected, atol=TIGHT)
    assert np.allclose(parse_color("#CC8040"), expected, atol=TIGHT)
    assert np.allclose(parse_color("#fff"), [1, 1, 1], atol=TIGHT)
    assert np.allclose(parse_color("#000000"), [0, 0, 0], atol=TIGHT)
    assert parse_color("#808080")[0] == pytest.approx(0.21586, abs=1e-5)  # mid grey, linear


@pytest.mark.parametrize("hexcode", ["#ff0000", "#00ff00", "#0000ff", "#00ffff", "#ff00ff",
                                     "#ffff00", "#cc8040", "#336699", "#ffffff", "#000000"])
def test_every_device_model_names_the_same_colour(hexcode):
    """One sRGB-encoded colour written in each model parses to the same linear RGB."""
    linear = parse_color(hexcode)
    encoded = C.srgb_encode(linear)
    forms = [
        {"hsv": C.rgb_to_hsv(encoded).tolist()},
        {"hls": C.rgb_to_hls(encoded).tolist()},
        {"cmy": C.rgb_to_cmy(encoded).tolist()},
        {"cmyk": C.rgb_to_cmyk(encoded).tolist()},
        {"yiq": C.rgb_to_yiq(encoded).tolist()},
        {"xyY": C.linear_rgb_to_xyy(linear).tolist()},
    ]
    if linear.max() > 0:
        forms.append({"tekhvc": C.linear_rgb_to_tekhvc(linear).tolist()})
    for form in forms:
        assert np.allclose(parse_color(form), linear, atol=1e-9), form


def test_issue_examples():
    assert np.allclose(C.srgb_encode(parse_color({"hsv": [25, 0.6, 0.8]})), [0.8, 0.52, 0.32],
                       atol=TIGHT)  # worked by hand: V=0.8, min = V(1-S) = 0.32, f = 25/60
    xyy = parse_color({"xyY": [0.3127, 0.3290, 0.5]})
    assert np.allclose(xyy, 0.5, atol=2e-4)  # D65 at half luminance is mid grey
    assert np.allclose(parse_color({"XYY": [0.3127, 0.3290, 0.5]}), xyy)


def test_wavelength_and_kelvin():
    green = parse_color({"wavelength": 550})
    assert green.max() == pytest.approx(1.0) and green.min() == pytest.approx(0.0)
    assert np.argmax(green) == 1
    found = C.dominant_wavelength(C.linear_rgb_to_xyy(green)[:2], C.SRGB_WHITE_XY)
    assert found.wavelength == pytest.approx(550.0, abs=1e-6)
    warm = parse_color({"kelvin": 2700})
    assert warm[0] == pytest.approx(1.0) and warm[2] < warm[1] < warm[0]


@pytest.mark.parametrize("bad", [
    [1, 2], [1, 2, "x"], [1, -0.5, 0], [float("nan"), 0, 0], [True, 0, 0],
    "notacolour", "#12345", "cc8040", {"hsv": [0, 1.5, 1]}, {"hsv": [0, 1]}, {"hls": [0, 2, 0]},
    {"cmyk": [0, 0, 0]}, {"cmy": [0, 0, 1.2]}, {"yiq": [0.5, 0.6, 0.6]},
    {"xyY": [0.7, 0.1, 0.5]}, {"xyY": [0.3, 0.0, 0.5]}, {"wavelength": 900}, {"wavelength": "a"},
    {"kelvin": 10}, {"lab": [50, 0, 0]}, {"hsv": [0, 1, 1], "hls": [0, 0.5, 1]}, 12, None,
])
def test_bad_colours_are_one_line_value_errors(bad):
    with pytest.raises(ValueError) as info:
        parse_color(bad)
    message = str(info.value)
    assert "\n" not in message and 0 < len(message) < 160


def test_import_is_light_and_plain_rgb_skips_the_cie_table():
    """`import cg4render.color` + a plain [r, g, b] loads neither colour-science nor the CSV."""
    code = (
        "import sys\n"
        "from cg4render.color import parse_color, load_cmfs\n"
        "parse_color([0.1, 0.2, 0.3]); parse_color('#102030'); parse_color({'hsv': [1, 0, 0]})\n"
        "assert load_cmfs.cache_info().currsize == 0, 'CIE table loaded'\n"
        "heavy = [m for m in ('colour', 'matplotlib', 'scipy', 'OpenImageIO') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "parse_color({'wavelength': 500})\n"
        "assert load_cmfs.cache_info().currsize == 1\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
