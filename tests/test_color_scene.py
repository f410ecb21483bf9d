"""Scenes take a colour in any model: the loader hands it to parse_color, errors name the line."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import write_scene

from cg4render import color as C
from cg4render.errors import UserError
from cg4render.scene import load_scene

SCENE = """\
image: {width: 32, height: 24, background: "#102030"}
lights:
  - {type: ambient, color: {kelvin: 6500}}
  - {type: directional, direction: [0, 0, -1], color: {wavelength: 550}}
  - {type: point, position: [0, 0, 3], color: {xyY: [0.3127, 0.329, 0.5]}}
materials:
  a: {color: {hsv: [25, 0.6, 0.8]}}
  b: {color: {cmyk: [0, 0.375, 0.6875, 0.2]}}
  c: {color: {yiq: [0.5, 0.2, 0.0]}}
  d: {color: {hls: [200, 0.5, 0.5]}}
  e: {color: {tekhvc: [30, 50, 20]}}
objects:
  - {primitive: icosphere, material: a}
  - {primitive: cube, material: b}
  - {primitive: cube, material: c}
  - {primitive: cube, material: d}
  - {primitive: cube, material: e}
"""


def test_scene_colours_in_every_model(tmp_path):
    scene = load_scene(write_scene(tmp_path, SCENE))
    assert np.allclose(scene.image.background, C.parse_color("#102030"), atol=1e-15)
    assert np.allclose(scene.lights[0].color, C.parse_color({"kelvin": 6500}), atol=1e-15)
    assert np.allclose(scene.lights[1].color, C.parse_color({"wavelength": 550}), atol=1e-15)
    assert np.allclose(scene.lights[2].color, C.parse_color({"xyY": [0.3127, 0.329, 0.5]}))
    want = [{"hsv": [25, 0.6, 0.8]}, {"cmyk": [0, 0.375, 0.6875, 0.2]}, {"yiq": [0.5, 0.2, 0.0]},
            {"hls": [200, 0.5, 0.5]}, {"tekhvc": [30, 50, 20]}]
    for obj, form in zip(scene.objects, want):
        assert np.allclose(obj.material.color, C.parse_color(form), atol=1e-15)


@pytest.mark.parametrize("bad,line", [
    ("  a: {color: {hsv: [25, 1.6, 0.8]}}", 7),
    ("  a: {color: {wavelength: 1000}}", 7),
    ("  a: {color: \"#12\"}", 7),
])
def test_bad_scene_colour_names_file_and_line(tmp_path, bad, line):
    text = SCENE.replace("  a: {color: {hsv: [25, 0.6, 0.8]}}", bad)
    path = write_scene(tmp_path, text)
    with pytest.raises(UserError) as info:
        load_scene(path)
    assert info.value.line == line and str(info.value).startswith(f"{path}:{line}: ")
    assert "\n" not in str(info.value)
