"""Bands resolved ahead: while the normals are computed on a second thread, the render
thread resolves the visibility of the first bands, and the image is the same bytes."""

import os
import time

import numpy as np
import pytest
from conftest import SCENES

from cg4render import render as render_module
from cg4render.geometry import world
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene


def slowed(function, seconds):
    """`function`, after a sleep: normals that take long enough for bands to go ahead."""
    def late(*args, **kwargs):
        time.sleep(seconds)
        return function(*args, **kwargs)
    return late


def buffers(result):
    return result.rgb, result.alpha, result.depth, result.face


@pytest.mark.parametrize("samples, shade", [(1, "phong"), (1, "gouraud"), (4, "phong")])
def test_bands_resolved_ahead_give_the_same_bytes(monkeypatch, samples, shade):
    scene = load_scene(os.path.join(SCENES, "bunny.yaml"))
    options = dict(width=320, height=240, band_pixels=4096, samples=samples, shade=shade)
    alone = render_scene(scene, RenderOptions(threads=1, **options))
    monkeypatch.setattr(world, "mesh_face_normals", slowed(world.mesh_face_normals, 0.5))
    ahead = render_scene(scene, RenderOptions(threads=2, **options))
    assert ahead.stats.counts.get("bands resolved ahead", 0) >= 2
    for a, b in zip(buffers(alone), buffers(ahead)):
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


def test_no_band_goes_ahead_of_ready_normals_or_past_the_window(monkeypatch):
    """One thread computes the normals itself (nothing ahead); the window bounds the
    bands held while the normals are late."""
    scene = load_scene(os.path.join(SCENES, "bunny.yaml"))
    options = dict(width=320, height=240, band_pixels=1024)
    one = render_scene(scene, RenderOptions(threads=1, **options))
    assert "bands resolved ahead" not in one.stats.counts
    monkeypatch.setattr(world, "mesh_face_normals", slowed(world.mesh_face_normals, 1.0))
    monkeypatch.setattr(render_module, "RESOLVED_AHEAD", 3)
    late = render_scene(scene, RenderOptions(threads=2, **options))
    assert late.stats.counts["bands resolved ahead"] == 3
    assert np.array_equal(one.rgb, late.rgb)
