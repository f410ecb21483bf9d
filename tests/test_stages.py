"""Stage names: every stage a render times falls into one of compare's report columns."""

import pytest
from hsr_scenes import ALGORITHMS, mesh_scene

from cg4render import stages
from cg4render.render import RenderOptions, Stats, render_scene
from cg4render.scene import load_scene


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("shade, threads", [("flat", 1), ("phong", 2), ("halftone", 2)])
def test_every_timed_stage_has_a_report_group(tmp_path, hsr, shade, threads):
    path = mesh_scene(tmp_path, "teapot", 48, 32)
    stats = Stats()
    render_scene(load_scene(path), RenderOptions(hsr=hsr, shade=shade, threads=threads), stats)
    assert stats.seconds
    ungrouped = [name for name in stats.seconds if stages.group_of(name) == stages.OTHER]
    assert ungrouped == []


def test_detailed_names_map_to_their_base():
    assert stages.group_of(stages.detailed(stages.VISIBILITY, "warnock")) == "visibility"
    assert stages.group_of(stages.NORMALS_WAIT) == "geometry"   # a name with brackets
    assert stages.group_of("no such stage") == stages.OTHER
