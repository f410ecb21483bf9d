"""Golden images of the glass scene (scenes/glass.yaml: a translucent sphere and cube in
front of an opaque torus) for every HSR algorithm x shading. Regenerate with `make golden`."""

import os

import pytest

from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

SCENE = os.path.join(os.path.dirname(__file__), os.pardir, "scenes", "glass.yaml")


@pytest.mark.parametrize("shade", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("hsr", ["zbuffer", "abuffer", "painter", "warnock"])
def test_glass_matches_golden(golden, hsr, shade):
    result = render_scene(load_scene(SCENE), RenderOptions(hsr=hsr, shade=shade))
    golden.check(result.rgb, f"glass/{hsr}_{shade}")
