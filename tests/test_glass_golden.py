"""Golden images of the glass scene (scenes/glass.yaml: a translucent sphere and cube in
front of an opaque torus) for every HSR algorithm x shading, and for every algorithm
with 16 samples per pixel (Phong, MSAA). Regenerate with `make golden`."""

import os

import numpy as np
import pytest

from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

SCENE = os.path.join(os.path.dirname(__file__), os.pardir, "scenes", "glass.yaml")


@pytest.mark.parametrize("shade", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("hsr", ["zbuffer", "abuffer", "painter", "warnock"])
def test_glass_matches_golden(golden, hsr, shade):
    result = render_scene(load_scene(SCENE), RenderOptions(hsr=hsr, shade=shade))
    golden.check(result.rgb, f"glass/{hsr}_{shade}")


@pytest.mark.parametrize("hsr", ["zbuffer", "abuffer", "painter", "warnock"])
def test_glass_with_samples_matches_golden(golden, hsr):
    """16 samples, MSAA: each algorithm's own method on the sample grid (the A-buffer's
    coverage masks, the others' lists on the 4-times finer grid)."""
    result = render_scene(load_scene(SCENE), RenderOptions(hsr=hsr, shade="phong",
                                                           samples=16, aa="msaa"))
    golden.check(result.rgb, f"glass/{hsr}_phong_16")


@pytest.mark.parametrize("hsr", ["zbuffer", "abuffer", "painter", "warnock"])
def test_glass_same_bytes_on_one_and_two_threads_and_small_slices(monkeypatch, hsr):
    """Bands on two threads, and row slices of at most 4096 fragments, give the bytes of
    one thread with the default slices: the lists do not depend on how they are cut."""
    import cg4render.hsr.layers as layers

    scene = load_scene(SCENE)
    one = render_scene(scene, RenderOptions(hsr=hsr, threads=1))
    monkeypatch.setattr(layers, "LAYER_FRAGMENTS", 4096)
    two = render_scene(scene, RenderOptions(hsr=hsr, threads=2))
    assert one.rgb.tobytes() == two.rgb.tobytes()
    assert one.alpha.tobytes() == two.alpha.tobytes()
    assert np.array_equal(one.face, two.face)
