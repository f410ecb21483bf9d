"""docs/architecture.md's toy HSR algorithm, run from the page: it registers and renders."""

import re
from pathlib import Path

import numpy as np
import pytest
from hsr_scenes import lift, piercing_pair, render_soup

from cg4render import hsr

DOC = Path(__file__).resolve().parent.parent / "docs" / "architecture.md"


@pytest.fixture
def centroid():
    """Run the page's python block; yield; unregister what it registered."""
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)
    assert len(blocks) == 1
    before = dict(hsr.REGISTRY)
    exec(compile(blocks[0], str(DOC), "exec"), {})
    assert "centroid" in hsr.names() and "centroid" in hsr.available()
    assert isinstance(hsr.algorithm("centroid"), hsr.HsrAlgorithm)
    yield
    hsr.REGISTRY.clear()
    hsr.REGISTRY.update(before)


def stacked_triangles() -> np.ndarray:
    """Three overlapping triangles facing the camera at depths 3, 4 and 5, none crossing."""
    tris = []
    for k, depth in enumerate((5.0, 3.0, 4.0)):
        dx = 0.3 * (k - 1)
        tris.append([lift((-0.8 + dx, -0.7), depth), lift((0.7 + dx, -0.6), depth),
                     lift((dx, 0.8), depth)])
    return np.array(tris)


def test_toy_algorithm_agrees_with_the_zbuffer_on_separate_depths(centroid):
    toy, stats = render_soup(stacked_triangles(), "centroid", threads=2)
    ref, _ = render_soup(stacked_triangles(), "zbuffer")
    assert len(np.unique(ref.face)) == 4             # all three seen, and the background
    np.testing.assert_array_equal(toy.face, ref.face)
    np.testing.assert_array_equal(toy.rgb, ref.rgb)
    assert stats.counts["fragments"] > 0


def test_toy_algorithm_is_wrong_where_triangles_interpenetrate(centroid):
    toy, _ = render_soup(piercing_pair(), "centroid")
    ref, _ = render_soup(piercing_pair(), "zbuffer")
    differ = toy.face != ref.face
    # B is nearer than A left of x = 0 only; one depth per triangle gets one side wrong
    assert 0 < differ.mean() < 0.5
