"""Golden images of every HSR algorithm (Phong shading, culling on) on three scenes, and
of every HSR x shading with 4 and 16 samples per pixel (MSAA) on the teapot.

The teapot (an open mesh that pierces itself where spout and handle meet the body), and
the two hand-made cases, cyclic overlap and piercing triangles (scenes/cyclic.yaml,
scenes/pierce.yaml, written by tests/hsr_scenes.py). Regenerate with `make golden`.
"""

import os

import numpy as np
import pytest
from hsr_scenes import ALGORITHMS, CASE_SCENES, case_obj_text, case_scene_text, facing_camera

from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

SCENES = os.path.join(os.path.dirname(__file__), os.pardir, "scenes")
GOLDEN_SCENES = ["teapot", "cyclic", "pierce"]


@pytest.mark.parametrize("scene", GOLDEN_SCENES)
@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_hsr_matches_golden(golden, hsr, scene):
    result = render_scene(load_scene(os.path.join(SCENES, f"{scene}.yaml")),
                          RenderOptions(hsr=hsr, shade="phong"))
    golden.check(result.rgb, f"hsr/{hsr}_{scene}")


@pytest.mark.parametrize("samples", [4, 16])
@pytest.mark.parametrize("shade", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_antialiased_matches_golden(golden, hsr, shade, samples):
    result = render_scene(load_scene(os.path.join(SCENES, "teapot.yaml")),
                          RenderOptions(hsr=hsr, shade=shade, samples=samples, width=160,
                                        height=120))
    golden.check(result.rgb, f"aa/{hsr}_{shade}_{samples}")


@pytest.mark.parametrize("name", sorted(CASE_SCENES))
def test_case_scene_files_are_the_tested_geometry(name):
    """The bundled case scenes are exactly what tests/hsr_scenes.py builds (no drift)."""
    with open(os.path.join(SCENES, f"{name}.yaml")) as f:
        assert f.read() == case_scene_text(name)
    for k, tri in enumerate(facing_camera(CASE_SCENES[name]())):
        with open(os.path.join(SCENES, "meshes", "hsr", f"{name}_{k}.obj")) as f:
            assert f.read() == case_obj_text(tri)
        assert np.isfinite(tri).all()
