"""The scene as data: frozen dataclasses with every default filled.

A dataclass field is a YAML key of its section (its default is the key's default)
unless its metadata says NOT_A_KEY; `yaml_keys` lists a section's keys for validation.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

NOT_A_KEY = {"yaml": False}


def yaml_keys(cls) -> set:
    """The YAML keys of the section that the dataclass `cls` holds."""
    return {f.name for f in fields(cls) if f.metadata.get("yaml", True)}


# samples per pixel an image may take: k * k with k a power of two (the sample grid of
# cg4render.pipeline.samples scales pixel coordinates by k exactly)
SAMPLE_COUNTS = (1, 4, 16, 64)


@dataclass(frozen=True)
class ImageSpec:
    width: int = 640
    height: int = 480
    background: tuple = (0.0, 0.0, 0.0)
    samples: int = 1                     # samples per pixel, k x k (1, 4, 16, 64)
    line: int | None = field(default=None, compare=False,      # YAML line of the size,
                             metadata=NOT_A_KEY)               # for errors


@dataclass(frozen=True)
class Camera:
    """A perspective camera; `fov` is the vertical field of view in degrees."""

    eye: tuple = (0.0, 0.0, 3.0)
    look_at: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 1.0, 0.0)
    fov: float = 45.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class Light:
    """One light. `direction` is the way the light travels (directional) or points (spot).

    flaps : dict axis -> (lo, hi), Warn's flaps in the light's frame (z along the spot
    direction, y along `up` made perpendicular to it, x = y cross z); no light outside them.
    up : a spot's up vector, which fixes its frame (as a camera's up does).
    """

    type: str
    color: tuple = (1.0, 1.0, 1.0)
    position: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (0.0, 0.0, -1.0)
    attenuation: tuple = (1.0, 0.0, 0.0)
    cutoff: float = 180.0
    exponent: float = 0.0
    flaps: dict = field(default_factory=dict)
    up: tuple = (0.0, 1.0, 0.0)


@dataclass(frozen=True)
class Material:
    color: tuple = (0.8, 0.8, 0.8)
    ka: float = 0.1
    kd: float = 0.7
    ks: float = 0.2
    shininess: float = 32.0
    # 1 - kt, the transmission coefficient kt (1: opaque); three numbers (r, g, b) for
    # coloured glass, kt per channel
    opacity: float | tuple = 1.0


@dataclass(frozen=True)
class Transform:
    scale: tuple = (1.0, 1.0, 1.0)
    rotate: tuple = (0.0, 0.0, 0.0)     # degrees about x, then y, then z
    translate: tuple = (0.0, 0.0, 0.0)


# faces meeting at 60 degrees or more stay sharp: a cube (90), a CAD part's machined edges
# (mostly 90) and a hexagonal prism (60) are sharp; a scanned mesh's faces meet at a few
# degrees (the bunny changes on 0.04% of its pixels against plain averaging)
DEFAULT_CREASE_ANGLE = 60.0


@dataclass(frozen=True)
class SceneObject:
    """A mesh file or a built-in primitive, its material and transform.

    mesh : absolute path of an OBJ/PLY file, or None for a primitive.
    primitive : one of PRIMITIVES, or None for a mesh file.
    params : the primitive's parameters (subdivisions, size, ...).
    line : the YAML line of the object's entry, for errors found while loading it.
    """

    mesh: str | None
    primitive: str | None
    params: dict = field(metadata=NOT_A_KEY)   # the primitive's keys, read apart
    material: Material
    transform: Transform
    line: int = field(metadata=NOT_A_KEY)
    flip_winding: bool = False
    crease_angle: float = DEFAULT_CREASE_ANGLE   # degrees, see geometry.normals


@dataclass(frozen=True)
class Scene:
    path: str
    image: ImageSpec
    camera: Camera | None      # None: frame the objects' bounding sphere
    lights: tuple              # of Light; empty tuple in the file means "defaults"
    objects: tuple             # of SceneObject
    default_lights: bool = False


PRIMITIVES = {
    "plane": {"size": 2.0, "subdivisions": 0},
    "cube": {"size": 1.0},
    "icosphere": {"subdivisions": 2, "radius": 1.0},
    "cylinder": {"radius": 1.0, "height": 2.0, "sections": 32},
    "torus": {"major_radius": 1.0, "minor_radius": 0.35, "major_sections": 48,
              "minor_sections": 24},
}


def primitive_faces(name: str, params: dict) -> int:
    """How many triangles a built-in primitive will have (before it is built)."""
    if name == "torus":
        return 2 * int(params["major_sections"]) * int(params["minor_sections"])
    if name == "cylinder":
        return 4 * int(params["sections"])
    if name == "icosphere":
        return 20 * 4 ** int(params["subdivisions"])
    if name == "plane":
        return 2 * 4 ** int(params["subdivisions"])
    return 12
