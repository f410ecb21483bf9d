"""Golden images: scenes x shading models, z-buffer, compared under idiff's thresholds.

Regenerate with `make golden` after a deliberate change (and say why in the commit).
"""

import os

import pytest
from conftest import SCENES

from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

SCENE_NAMES = ["bunny", "teapot", "spot", "lights"]
SHADINGS = ["flat", "gouraud", "phong"]


@pytest.mark.parametrize("shade", SHADINGS)
@pytest.mark.parametrize("name", SCENE_NAMES)
def test_scene_shading_matches_golden(golden, name, shade):
    scene = load_scene(os.path.join(SCENES, f"{name}.yaml"))
    result = render_scene(scene, RenderOptions(shade=shade))
    golden.check(result.rgb, f"render/{name}_{shade}")
