"""Shared helpers: scenes written as YAML into tmp folders, rendered in-process."""

from __future__ import annotations

import os
import textwrap

import numpy as np
import pytest
from hypothesis import settings

from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

# The same examples on every run and every machine: a CI failure reproduces locally, and
# `HYPOTHESIS_PROFILE=explore` searches afresh (random seeds, more examples).
settings.register_profile("repeatable", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("explore", deadline=None, max_examples=2000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.join(REPO, "scenes")
MESHES = os.path.join(SCENES, "meshes")


def write_scene(folder, text: str, name: str = "scene.yaml") -> str:
    """Write dedented YAML `text` into `folder`; `{meshes}` expands to scenes/meshes."""
    path = os.path.join(str(folder), name)
    with open(path, "w") as fh:
        fh.write(textwrap.dedent(text).replace("{meshes}", MESHES))
    return path


def render_text(folder, text: str, **options):
    """Render YAML scene text in-process; returns the RenderResult."""
    return render_scene(load_scene(write_scene(folder, text)), RenderOptions(**options))


@pytest.fixture(params=["compiled", "numpy"])
def both_paths(request, monkeypatch):
    """The test runs on the compiled kernels and on their numpy reference
    (CG4RENDER_KERNELS); the value is the path's name."""
    monkeypatch.setenv("CG4RENDER_KERNELS", request.param)
    return request.param


@pytest.fixture
def scene_dir(tmp_path):
    return tmp_path


def pixel_ray_depth(x, y, width, height, fov):
    """Camera-space direction (dx, dy, -1) of the ray through pixel (x, y)'s centre."""
    t = np.tan(np.radians(fov) / 2.0)
    aspect = width / height
    ndc_x = 2.0 * (x + 0.5) / width - 1.0
    ndc_y = 1.0 - 2.0 * (y + 0.5) / height
    return np.array([ndc_x * t * aspect, ndc_y * t, -1.0])
