"""Scene files: YAML -> validated Scene dataclasses with every default filled.

Every error names the scene file and the YAML line it comes from; a scene lists only
what it needs (`objects: [{mesh: bunny.obj}]` is a whole scene). The rooms:
model.py (the dataclasses), loader.py (files and line-keeping YAML), validate.py
(checks and defaults).
"""

from __future__ import annotations

import os

from cg4render.scene.loader import (
    MAX_SCENE_BYTES,
    LineDict,
    LineList,
    document_from_bytes,
    parse_yaml,
    read_scene_file,
)
from cg4render.scene.model import (
    PRIMITIVES,
    Camera,
    ImageSpec,
    Light,
    Material,
    Scene,
    SceneObject,
    Transform,
    primitive_faces,
)
from cg4render.scene.validate import (
    CAMERA_KEYS,
    IMAGE_KEYS,
    LIGHT_KEYS,
    MATERIAL_KEYS,
    MAX_COMPONENT,
    MAX_EXPONENT,
    MAX_PRIMITIVE_FACES,
    OBJECT_KEYS,
    TOP_KEYS,
    TRANSFORM_KEYS,
    did_you_mean,
    document_from_data,
    parse_scene_color,
    scene_from_document,
)

__all__ = [
    "CAMERA_KEYS", "IMAGE_KEYS", "LIGHT_KEYS", "MATERIAL_KEYS", "MAX_COMPONENT",
    "MAX_EXPONENT", "MAX_PRIMITIVE_FACES", "MAX_SCENE_BYTES", "OBJECT_KEYS", "PRIMITIVES",
    "TOP_KEYS", "TRANSFORM_KEYS", "Camera", "ImageSpec", "Light", "LineDict", "LineList",
    "Material", "Scene", "SceneObject", "Transform", "did_you_mean", "document_from_data",
    "load_scene",
    "parse_scene_color", "parse_yaml", "primitive_faces", "scene_from_bytes",
    "scene_from_document",
]


def load_scene(path: str | os.PathLike) -> Scene:
    """Read and validate a scene file.

    Raises
    ------
    UserError
        For anything wrong in the file, naming the file and the YAML line.
    """
    path = os.fspath(path)
    return scene_from_bytes(read_scene_file(path), path)


def scene_from_bytes(raw: bytes, path: str) -> Scene:
    """Decode, parse and validate a scene file's bytes; `path` names it in errors and is
    where relative mesh paths start."""
    return scene_from_document(document_from_bytes(raw, path), path)
