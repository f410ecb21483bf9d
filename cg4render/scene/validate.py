"""Validation: a parsed YAML document (LineDict tree) -> Scene, or one UserError at its line.

Each `_read_<section>` reads the keys its dataclass in scene/model.py declares, with
the range and type checks of each; unknown keys get a "did you mean" hint.
"""

from __future__ import annotations

import difflib
import math
import os

import numpy as np

from cg4render.errors import UserError
from cg4render.scene.loader import LineDict, LineList
from cg4render.scene.model import (
    DEFAULT_CREASE_ANGLE,
    PRIMITIVES,
    SAMPLE_COUNTS,
    Camera,
    ImageSpec,
    Light,
    Material,
    Scene,
    SceneObject,
    Transform,
    primitive_faces,
    yaml_keys,
)

LIGHT_KEYS = {
    "ambient": {"type", "color"},
    "directional": {"type", "color", "direction"},
    "point": {"type", "color", "position", "attenuation", "flaps"},
    "spot": {"type", "color", "position", "direction", "attenuation", "cutoff", "exponent",
             "flaps", "up"},
}
TOP_KEYS = {"image", "camera", "lights", "materials", "objects", "crease_angle"}
IMAGE_KEYS = yaml_keys(ImageSpec)
CAMERA_KEYS = yaml_keys(Camera)
MATERIAL_KEYS = yaml_keys(Material)
TRANSFORM_KEYS = yaml_keys(Transform)
OBJECT_KEYS = yaml_keys(SceneObject)

# colours and reflectances far above 1 are fine (EXR keeps them), but a product of a
# light colour, a reflectance, a material colour and an attenuation gain (<= 1e12) must
# stay below float32's 3.4e38, or inf * 0 makes a NaN where a light does not reach
MAX_COMPONENT = 1e6
MAX_EXPONENT = 1e12       # shininess and spot exponents: x^1e12 is 0 below x = 1 anyway
MAX_PRIMITIVE_FACES = 1 << 22   # a torus of 4096 x 4096 sections would be 33 M faces
# a primitive's lengths are squared when it is built (trimesh normalises its sphere's
# vertices): the square of a length outside [1e-150, 1e150] underflows or overflows a double
PRIMITIVE_LENGTHS = (1e-150, 1e150)


def did_you_mean(value, choices, otherwise: str) -> str:
    """" (did you mean 'X'?)" for the choice closest to `value`, else `otherwise`."""
    hint = difflib.get_close_matches(str(value), list(choices), n=1)
    return f" (did you mean '{hint[0]}'?)" if hint else otherwise


# ---------------------------------------------------------------------------------------
# Validation helpers: each reads one value and names file:line when it is wrong

class _Reader:
    """Reads values out of LineDicts, raising UserError at the offending line."""

    def __init__(self, path: str):
        self.path = path

    def fail(self, message: str, line: int | None):
        raise UserError(message, self.path, line)

    def line_of(self, mapping, key=None):
        if key is not None and isinstance(mapping, LineDict) and key in mapping.key_lines:
            return mapping.key_lines[key]
        return getattr(mapping, "line", None) or None

    def mapping(self, value, what: str, line: int | None) -> LineDict:
        if value is None:
            empty = LineDict()
            empty.line, empty.key_lines = line or 0, {}
            return empty
        if not isinstance(value, dict):
            self.fail(f"{what} must be a mapping, not {_type_name(value)}", line)
        return value

    def check_keys(self, mapping: LineDict, allowed: set, what: str):
        for key in mapping:
            if key not in allowed:
                extra = did_you_mean(key, sorted(allowed),
                                     f" (expected one of: {', '.join(sorted(allowed))})")
                self.fail(f"unknown key '{key}' in {what}{extra}", self.line_of(mapping, key))

    def number(self, mapping, key, default, what, lo=None, hi=None, lo_open=False,
               integer=False):
        if key not in mapping:
            return default
        value = mapping[key]
        line = self.line_of(mapping, key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"{what}.{key} must be a number, not {_type_name(value)}", line)
        if not math.isfinite(value):
            self.fail(f"{what}.{key} must be finite, not {value}", line)
        if integer and value != int(value):
            self.fail(f"{what}.{key} must be a whole number, not {value}", line)
        if lo is not None and (value < lo or (lo_open and value == lo)):
            bound = ">" if lo_open else ">="
            self.fail(f"{what}.{key} must be {bound} {lo}, not {value}", line)
        if hi is not None and value > hi:
            self.fail(f"{what}.{key} must be <= {hi}, not {value}", line)
        return int(value) if integer else float(value)

    def vector(self, mapping, key, default, what, n=3, nonzero=False):
        if key not in mapping:
            return default
        value = mapping[key]
        line = self.line_of(mapping, key)
        if not isinstance(value, list) or len(value) != n or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            self.fail(f"{what}.{key} must be a list of {n} numbers, not {_short(value)}", line)
        if not all(math.isfinite(v) for v in value):
            self.fail(f"{what}.{key} must be finite, not {_short(value)}", line)
        if nonzero and not any(value):
            self.fail(f"{what}.{key} must not be the zero vector", line)
        return tuple(float(v) for v in value)

    def color(self, mapping, key, default, what):
        if key not in mapping:
            return default
        value = mapping[key]
        line = self.line_of(mapping, key)
        rgb = parse_scene_color(value)
        if isinstance(rgb, str):
            self.fail(f"{what}.{key}: {rgb}", line)
        if max(rgb) > MAX_COMPONENT:
            self.fail(f"{what}.{key} components must be <= {MAX_COMPONENT:g} (linear RGB, "
                      f"not {max(rgb):g})", line)
        return rgb


def _type_name(value) -> str:
    return {dict: "a mapping", LineDict: "a mapping", list: "a list", LineList: "a list",
            str: "a string", bool: "a boolean", int: "an integer", float: "a number",
            type(None): "empty"}.get(type(value), type(value).__name__)


def _short(value) -> str:
    text = repr(value if not isinstance(value, (LineDict, LineList)) else
                (dict(value) if isinstance(value, dict) else list(value)))
    return text if len(text) <= 40 else text[:37] + "..."


def parse_scene_color(value):
    """A scene colour -> tuple of 3 linear RGB floats, or an error message (str).

    A plain list of three numbers is linear RGB and needs no colour machinery; every
    other form (hex, {hsv: ...}, {wavelength: ...}, ...) goes to cg4render.color.
    """
    if isinstance(value, list) and len(value) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        if not all(math.isfinite(v) for v in value):
            return f"colour components must be finite, not {_short(value)}"
        if any(v < 0 for v in value):
            return f"colour components must be >= 0, not {_short(value)}"
        return tuple(float(v) for v in value)
    try:
        from cg4render.color import parse_color
    except ImportError:  # pragma: no cover - the colour package is part of the install
        return f"expected a list of 3 numbers, not {_short(value)}"
    try:
        rgb = np.asarray(parse_color(value), dtype=np.float64)
    except (ValueError, TypeError, KeyError) as exc:
        return str(exc).splitlines()[0] if str(exc) else f"not a colour: {_short(value)}"
    if rgb.shape != (3,) or not np.all(np.isfinite(rgb)):
        return f"not a colour: {_short(value)}"
    return tuple(float(v) for v in np.maximum(rgb, 0.0))


def document_from_data(value):
    """Plain dicts and lists (a scene built in Python) -> the LineDict / LineList tree the
    reader takes, every line None (unknown): errors then name the source without a line."""
    if isinstance(value, dict):
        out = LineDict((k, document_from_data(v)) for k, v in value.items())
        out.line, out.key_lines = None, {}
        return out
    if isinstance(value, (list, tuple)):
        out = LineList(document_from_data(v) for v in value)
        out.line, out.item_lines = None, [None] * len(out)
        return out
    return value


def scene_from_document(doc, path: str) -> Scene:
    """Validate a parsed YAML document (LineDict tree) into a Scene."""
    r = _Reader(path)
    if doc is None:
        r.fail("the scene is empty: it needs at least `objects:`", None)
    if not isinstance(doc, dict):
        r.fail(f"a scene must be a mapping of sections, not {_type_name(doc)}",
               getattr(doc, "line", None))
    r.check_keys(doc, TOP_KEYS, "the scene")
    base = os.path.dirname(os.path.abspath(path))

    image = _read_image(r, doc)
    camera = _read_camera(r, doc)
    lights = _read_lights(r, doc)
    materials = _read_materials(r, doc)
    # the scene-wide default of the objects' crease_angle
    crease = r.number(doc, "crease_angle", DEFAULT_CREASE_ANGLE, "the scene", lo=0, hi=180)
    objects = _read_objects(r, doc, materials, base, crease)
    return Scene(path=path, image=image, camera=camera, lights=tuple(lights),
                 objects=tuple(objects), default_lights="lights" not in doc)


def _read_image(r: _Reader, doc) -> ImageSpec:
    m = r.mapping(doc.get("image"), "image", r.line_of(doc, "image"))
    r.check_keys(m, IMAGE_KEYS, "image")
    d = ImageSpec()
    size_keys = [k for k in ("width", "height") if k in m]
    return ImageSpec(
        width=r.number(m, "width", d.width, "image", lo=1, integer=True),
        height=r.number(m, "height", d.height, "image", lo=1, integer=True),
        background=r.color(m, "background", d.background, "image"),
        samples=_read_samples(r, m, d.samples),
        line=r.line_of(m, size_keys[0]) if size_keys else None)


def _read_samples(r: _Reader, m, default: int) -> int:
    samples = r.number(m, "samples", default, "image", lo=1, integer=True)
    if samples not in SAMPLE_COUNTS:
        r.fail(f"image.samples must be one of {', '.join(map(str, SAMPLE_COUNTS))} "
               f"(k x k, k a power of two), not {samples}", r.line_of(m, "samples"))
    return samples


def _read_camera(r: _Reader, doc) -> Camera | None:
    if "camera" not in doc:
        return None
    m = r.mapping(doc["camera"], "camera", r.line_of(doc, "camera"))
    r.check_keys(m, CAMERA_KEYS, "camera")
    d = Camera()
    cam = Camera(
        eye=r.vector(m, "eye", d.eye, "camera"),
        look_at=r.vector(m, "look_at", d.look_at, "camera"),
        up=r.vector(m, "up", d.up, "camera", nonzero=True),
        fov=r.number(m, "fov", d.fov, "camera", lo=0, hi=179.9, lo_open=True),
        near=r.number(m, "near", d.near, "camera", lo=0, lo_open=True),
        far=r.number(m, "far", d.far, "camera", lo=0, lo_open=True))
    line = m.line or r.line_of(doc, "camera")
    if cam.far <= cam.near:
        r.fail(f"camera.far ({cam.far}) must be greater than camera.near ({cam.near})", line)
    with np.errstate(over="ignore", invalid="ignore"):
        view = np.subtract(cam.look_at, cam.eye)
    if not np.all(np.isfinite(view)):
        r.fail("camera.look_at is too far from camera.eye (the distance overflows)", line)
    if not np.any(view):
        r.fail("camera.look_at must differ from camera.eye", line)
    if _parallel(view, cam.up):
        r.fail("camera.up must not be parallel to the view direction", line)
    return cam


def _parallel(a, b) -> bool:
    """Whether two nonzero vectors are parallel: |a x b| <= 1e-12 |a| |b|."""
    # both scaled to a largest component of 1 first, so the products cannot overflow
    a = np.divide(a, np.max(np.abs(a)))
    b = np.divide(b, np.max(np.abs(b)))
    return bool(np.linalg.norm(np.cross(a, b)) <= 1e-12 * np.linalg.norm(a) * np.linalg.norm(b))


def _read_lights(r: _Reader, doc) -> list:
    if "lights" not in doc:
        return []
    seq = doc["lights"]
    line = r.line_of(doc, "lights")
    if seq is None:
        return []
    if not isinstance(seq, list):
        r.fail(f"lights must be a list, not {_type_name(seq)}", line)
    lights = []
    for i, entry in enumerate(seq):
        what = f"lights[{i}]"
        item_line = seq.item_lines[i] if isinstance(seq, LineList) else line
        m = r.mapping(entry, what, item_line)
        if "type" not in m:
            r.fail(f"{what} needs a type ({', '.join(LIGHT_KEYS)})", m.line or item_line)
        kind = m["type"]
        if not isinstance(kind, str) or kind not in LIGHT_KEYS:
            extra = did_you_mean(kind, LIGHT_KEYS, f" (expected one of: {', '.join(LIGHT_KEYS)})")
            r.fail(f"{what}.type '{kind}' is not a light type{extra}", r.line_of(m, "type"))
        r.check_keys(m, LIGHT_KEYS[kind], f"{what} ({kind} light)")
        d = Light(type=kind)
        lights.append(Light(
            type=kind,
            color=r.color(m, "color", d.color, what),
            position=r.vector(m, "position", d.position, what),
            direction=r.vector(m, "direction", (0.0, -1.0, 0.0) if kind == "spot" else
                               (-1.0, -1.0, -1.0), what, nonzero=True),
            attenuation=_read_attenuation(r, m, what),
            cutoff=r.number(m, "cutoff", 30.0 if kind == "spot" else 180.0, what,
                            lo=0, hi=180),
            exponent=r.number(m, "exponent", 0.0, what, lo=0, hi=MAX_EXPONENT),
            flaps=_read_flaps(r, m, what),
            up=r.vector(m, "up", d.up, what, nonzero=True)))
        if kind == "spot" and ("up" in m or lights[-1].flaps):
            _check_spot_up(r, m, lights[-1], what, item_line)
    return lights


def _check_spot_up(r: _Reader, m, light, what: str, item_line) -> None:
    """A spot's frame needs an `up` that is not parallel to its direction (its flaps use it)."""
    if _parallel(light.direction, light.up):
        given = "its up" if "up" in m else "the default up [0, 1, 0]"
        r.fail(f"{what}.direction is parallel to {given}: give an up key not parallel to it "
               "(the flaps' y axis), e.g. up: [0, 0, -1]",
               r.line_of(m, "up") if "up" in m else (m.line or item_line))


def _read_attenuation(r: _Reader, m, what) -> tuple:
    a = r.vector(m, "attenuation", (1.0, 0.0, 0.0), what)
    if min(a) < 0 or not any(a):
        r.fail(f"{what}.attenuation [a0, a1, a2] must be >= 0 and not all zero",
               r.line_of(m, "attenuation"))
    return a


def _read_flaps(r: _Reader, m, what) -> dict:
    if "flaps" not in m:
        return {}
    f = r.mapping(m["flaps"], f"{what}.flaps", r.line_of(m, "flaps"))
    r.check_keys(f, {"x", "y", "z"}, f"{what}.flaps")
    flaps = {}
    for axis in sorted(f):
        lo, hi = r.vector(f, axis, None, f"{what}.flaps", n=2)
        if lo > hi:
            r.fail(f"{what}.flaps.{axis} must be [lo, hi] with lo <= hi", r.line_of(f, axis))
        flaps[axis] = (lo, hi)
    return flaps


def _read_material(r: _Reader, m, what) -> Material:
    r.check_keys(m, MATERIAL_KEYS, what)
    d = Material()
    return Material(
        color=r.color(m, "color", d.color, what),
        ka=r.number(m, "ka", d.ka, what, lo=0, hi=MAX_COMPONENT),
        kd=r.number(m, "kd", d.kd, what, lo=0, hi=MAX_COMPONENT),
        ks=r.number(m, "ks", d.ks, what, lo=0, hi=MAX_COMPONENT),
        shininess=r.number(m, "shininess", d.shininess, what, lo=0, hi=MAX_EXPONENT),
        opacity=_read_opacity(r, m, what))


def _read_opacity(r: _Reader, m, what):
    """A number in [0, 1], or three (r, g, b) for coloured glass (kt per channel)."""
    if not isinstance(m.get("opacity"), list):
        return r.number(m, "opacity", Material().opacity, what, lo=0, hi=1)
    rgb = r.vector(m, "opacity", None, what)
    if not all(0 <= v <= 1 for v in rgb):
        r.fail(f"{what}.opacity must lie in [0, 1] in every channel, not {list(rgb)}",
               r.line_of(m, "opacity"))
    return rgb


def _read_materials(r: _Reader, doc) -> dict:
    if "materials" not in doc:
        return {}
    m = r.mapping(doc["materials"], "materials", r.line_of(doc, "materials"))
    out = {}
    for name, value in m.items():
        what = f"materials.{name}"
        out[str(name)] = _read_material(r, r.mapping(value, what, r.line_of(m, name)), what)
    return out


def _read_objects(r: _Reader, doc, materials: dict, base: str,
                  crease_angle: float = DEFAULT_CREASE_ANGLE) -> list:
    if "objects" not in doc or not doc["objects"]:
        r.fail("the scene has no objects: add `objects: [{mesh: file.obj}]`",
               r.line_of(doc, "objects") if "objects" in doc else None)
    seq = doc["objects"]
    if not isinstance(seq, list):
        r.fail(f"objects must be a list, not {_type_name(seq)}", r.line_of(doc, "objects"))
    objects = []
    for i, entry in enumerate(seq):
        what = f"objects[{i}]"
        item_line = seq.item_lines[i] if isinstance(seq, LineList) else None
        m = r.mapping(entry, what, item_line)
        line = m.line or item_line
        has_mesh, has_prim = "mesh" in m, "primitive" in m
        if has_mesh == has_prim:
            r.fail(f"{what} needs exactly one of `mesh: FILE` or `primitive: NAME`", line)
        mesh_path, prim, params = None, None, {}
        if has_mesh:
            r.check_keys(m, OBJECT_KEYS, what)
            value = m["mesh"]
            if not isinstance(value, str) or not value.strip():
                r.fail(f"{what}.mesh must be a file name, not {_short(value)}",
                       r.line_of(m, "mesh"))
            mesh_path = os.path.normpath(os.path.join(base, os.path.expanduser(value)))
        else:
            prim = m["primitive"]
            if not isinstance(prim, str) or prim not in PRIMITIVES:  # [] is not hashable
                extra = did_you_mean(prim, PRIMITIVES,
                                     f" (expected one of: {', '.join(PRIMITIVES)})")
                r.fail(f"{what}.primitive '{prim}' is not a primitive{extra}",
                       r.line_of(m, "primitive"))
            r.check_keys(m, OBJECT_KEYS | set(PRIMITIVES[prim]), f"{what} ({prim})")
            for key, default in PRIMITIVES[prim].items():
                integer = isinstance(default, int)
                hi = 7 if key == "subdivisions" else (4096 if integer else PRIMITIVE_LENGTHS[1])
                lo = 0 if key == "subdivisions" else (3 if integer else PRIMITIVE_LENGTHS[0])
                params[key] = r.number(m, key, default, what, lo=lo, hi=hi, integer=integer)
        if prim is not None and primitive_faces(prim, params) > MAX_PRIMITIVE_FACES:
            r.fail(f"{what} ({prim}) would have {primitive_faces(prim, params)} faces, over "
                   f"the limit of {MAX_PRIMITIVE_FACES} for a built-in primitive", line)
        material = _object_material(r, m, materials, what)
        transform = _read_transform(r, m, what)
        flip = m.get("flip_winding", False)
        if not isinstance(flip, bool):
            r.fail(f"{what}.flip_winding must be true or false", r.line_of(m, "flip_winding"))
        crease = r.number(m, "crease_angle", crease_angle, what, lo=0, hi=180)
        objects.append(SceneObject(mesh=mesh_path, primitive=prim, params=params,
                                   material=material, transform=transform,
                                   line=line or 0, flip_winding=flip, crease_angle=crease))
    return objects


def _object_material(r: _Reader, m, materials: dict, what: str) -> Material:
    if "material" not in m:
        return Material()
    value = m["material"]
    line = r.line_of(m, "material")
    if isinstance(value, str):
        if value not in materials:
            extra = did_you_mean(value, materials, f" (defined: {', '.join(materials)})"
                                 if materials else " (the scene has no `materials:` section)")
            r.fail(f"{what}.material '{value}' is not defined{extra}", line)
        return materials[value]
    return _read_material(r, r.mapping(value, f"{what}.material", line), f"{what}.material")


def _read_transform(r: _Reader, m, what: str) -> Transform:
    if "transform" not in m:
        return Transform()
    w = f"{what}.transform"
    t = r.mapping(m["transform"], w, r.line_of(m, "transform"))
    r.check_keys(t, TRANSFORM_KEYS, w)
    return Transform(scale=_read_scale(r, t, w),
                     rotate=r.vector(t, "rotate", (0.0, 0.0, 0.0), w),
                     translate=r.vector(t, "translate", (0.0, 0.0, 0.0), w))


def _read_scale(r: _Reader, t, w: str) -> tuple:
    """`scale: 2` (uniform) or `scale: [sx, sy, sz]`; never zero (it would flatten the mesh)."""
    value = t.get("scale")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        factor = r.number(t, "scale", 1.0, w)
        scale = (factor, factor, factor)
    else:
        scale = r.vector(t, "scale", (1.0, 1.0, 1.0), w)
    if any(v == 0 for v in scale):
        r.fail(f"{w}.scale must not be zero (it would flatten the mesh)", r.line_of(t, "scale"))
    return scale
