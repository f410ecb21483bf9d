"""Stage names: the keys of Stats.seconds, shared by `--stats`, `compare` and the docs.

A stage that runs per algorithm or model is timed as "NAME (DETAIL)", for example
"visibility (zbuffer)"; `detailed` builds that name and `group_of` maps any timed name
to the column it is summed into in compare's report.
"""

from __future__ import annotations

LOAD_SCENE = "load scene"
LOAD_MESHES = "load meshes"
GEOMETRY = "geometry"                   # world-space positions of every object
SUBDIVIDE = "subdivide"                 # compare's reference: Loop subdivision
NORMALS = "normals"                     # face and vertex normals, on the render thread
NORMALS_WAIT = "normals (wait)"         # waiting for the normals from the second thread
CULL = "cull"
TRANSFORM_AND_CLIP = "transform and clip"
PROJECT = "project"
BANDS = "bands"
HSR_PREPARE = "hsr prepare"             # "hsr prepare (ALGORITHM)"
VISIBILITY = "visibility"               # "visibility (ALGORITHM)", per band
SHADE_SETUP = "shade setup"             # "shade setup (MODEL)"
SHADING = "shading"                     # "shading (MODEL)", per band
HALFTONE = "halftone"                   # "halftone (METHOD)"
RESOLVE = "resolve"                     # "resolve (box)": samples to pixels, per band
BAND_OUTPUT = "band output"
WRITE = "write"

# compare's report columns: each stage is summed into one group; anything else is "other"
GROUPS = (
    ("load", (LOAD_SCENE, LOAD_MESHES)),
    ("geometry", (GEOMETRY, SUBDIVIDE, NORMALS, NORMALS_WAIT)),
    ("transform and clip", (CULL, TRANSFORM_AND_CLIP, PROJECT, BANDS)),
    ("visibility", (HSR_PREPARE, VISIBILITY)),
    ("shading", (SHADE_SETUP, SHADING, RESOLVE, HALFTONE)),
    ("write", (BAND_OUTPUT, WRITE)),
)
OTHER = "other"


def detailed(stage: str, detail: str) -> str:
    """'visibility', 'zbuffer' -> 'visibility (zbuffer)'."""
    return f"{stage} ({detail})"


def base_of(name: str) -> str:
    """'visibility (zbuffer)' -> 'visibility'; a plain stage name is its own base."""
    return name if name in _GROUP_OF else name.split(" (")[0]


def group_of(name: str) -> str:
    """The report column of a timed stage name; unknown names -> 'other'."""
    return _GROUP_OF.get(base_of(name), OTHER)


_GROUP_OF = {stage: group for group, names in GROUPS for stage in names}
