"""Fuzzing the scene loader (hypothesis): whatever the bytes, a Scene or a UserError, never a crash.

Six streams of inputs, 5400 examples in all (about 50 s on 2 cores):
random YAML documents over the scene vocabulary; byte-level mutations of the real
scenes (scenes/*.yaml, scenes/stress/*.yaml); structural mutations of the same scenes
(one value in the tree replaced by a random one); and schema-valid scenes with extreme
numbers, rendered at 8 x 6 pixels, which must give finite images; anchors and aliases
in every shape (fans, chains, self-reference); integers of up to 4400 digits anywhere.
"""

from __future__ import annotations

import glob
import os

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cg4render import scene as scene_mod
from cg4render.errors import MAX_MESSAGE_CHARS, MAX_PATH_CHARS, UserError
from cg4render.scene import Scene, scene_from_bytes

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REAL_SCENES = sorted(glob.glob(os.path.join(REPO, "scenes", "*.yaml")) +
                     glob.glob(os.path.join(REPO, "scenes", "stress", "*.yaml")))
SOURCES = {p: open(p, "rb").read() for p in REAL_SCENES}


def fuzz(n: int):
    """hypothesis settings: n examples, no per-example deadline (first calls import numpy
    machinery), no health check on slow generation."""
    return settings(max_examples=n, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

VOCABULARY = sorted(scene_mod.TOP_KEYS | scene_mod.IMAGE_KEYS | scene_mod.CAMERA_KEYS |
                    scene_mod.MATERIAL_KEYS | scene_mod.TRANSFORM_KEYS |
                    scene_mod.OBJECT_KEYS | set().union(*scene_mod.LIGHT_KEYS.values()) |
                    {k for p in scene_mod.PRIMITIVES.values() for k in p} |
                    {"x", "y", "z", "<<"})
WORDS = sorted(set(VOCABULARY) | set(scene_mod.PRIMITIVES) | set(scene_mod.LIGHT_KEYS) |
               {"meshes/bunny.obj", "../meshes/armadillo.obj", "clay", "missing.ply"})


def load(raw: bytes, path: str):
    """The property: a Scene, or a UserError with a one-line message naming the file."""
    try:
        result = scene_from_bytes(raw, path)
    except UserError as exc:
        text = str(exc)
        assert "\n" not in text and text.startswith(path)
        assert len(text) < MAX_PATH_CHARS + MAX_MESSAGE_CHARS + 20   # bounded, any input
        return None
    assert isinstance(result, Scene)
    assert result.objects
    return result


scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10 ** 20, 10 ** 20),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(WORDS),
    st.text(max_size=8))
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.one_of(st.sampled_from(VOCABULARY), st.text(
                                max_size=5)), inner, max_size=4)),
    max_leaves=20)
documents = st.one_of(
    values,
    st.dictionaries(st.sampled_from(sorted(scene_mod.TOP_KEYS) + ["objets"]), values,
                    max_size=5))


@fuzz(1500)
@given(documents)
def test_random_documents(doc):
    text = yaml.safe_dump(doc, allow_unicode=True)
    load(text.encode("utf-8"), os.path.join(REPO, "scenes", "fuzz.yaml"))


YAML_BYTES = b" \n\t:-[]{},#&*!|>'\"%@`?.0123456789eE+-_abcnxyz\\\x00\xff\xc3"


@st.composite
def byte_mutations(draw):
    path = draw(st.sampled_from(REAL_SCENES))
    data = bytearray(SOURCES[path])
    for _ in range(draw(st.integers(1, 6))):
        at = draw(st.integers(0, len(data)))
        kind = draw(st.sampled_from(["delete", "insert", "replace", "truncate", "duplicate"]))
        n = draw(st.integers(1, 12))
        chunk = bytes(draw(st.lists(st.sampled_from(YAML_BYTES), min_size=1, max_size=n)))
        if kind == "delete":
            del data[at:at + n]
        elif kind == "insert":
            data[at:at] = chunk
        elif kind == "replace":
            data[at:at + len(chunk)] = chunk
        elif kind == "truncate":
            del data[at:]
        else:
            data[at:at] = data[max(0, at - n):at]
    return path, bytes(data)


@fuzz(2000)
@given(byte_mutations())
def test_byte_mutations_of_real_scenes(case):
    path, data = case
    load(data, path)


def _paths(node, prefix=()):
    """Every path (tuple of keys / indices) into a parsed YAML tree."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


@st.composite
def structural_mutations(draw):
    path = draw(st.sampled_from(REAL_SCENES))
    tree = yaml.safe_load(SOURCES[path])
    paths = [p for p in _paths(tree) if p]
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from(paths))
        parent = tree
        try:
            for key in where[:-1]:
                parent = parent[key]
            parent[where[-1]] = draw(values)
        except (KeyError, IndexError, TypeError):
            continue      # an earlier mutation removed that branch
    return path, yaml.safe_dump(tree, allow_unicode=True).encode("utf-8")


@fuzz(1200)
@given(structural_mutations())
def test_structural_mutations_of_real_scenes(case):
    path, data = case
    load(data, path)


# ---------------------------------------------------------------------------------------
# Valid scenes with extreme numbers, rendered: finite images or a UserError

extreme = st.one_of(st.floats(-1e12, 1e12, allow_nan=False),
                    st.sampled_from([0.0, 1e-300, -1e-300, 1e-12, 1e12, 1e300, -1e300,
                                     5e-324, 1.0, -1.0]))
positive = st.one_of(st.floats(1e-9, 1e9), st.sampled_from([1e-300, 1e-12, 1e12, 1e300]))
vec = st.lists(extreme, min_size=3, max_size=3)
# reflectances and colours: up to the loader's limit 1e6, and past it (a UserError)
component = st.one_of(st.floats(0, 1e6), st.sampled_from([0.0, 1e6, 1e7, 1e39, 1e300]))


@st.composite
def extreme_scenes(draw):
    light_kind = draw(st.sampled_from(["ambient", "directional", "point", "spot"]))
    light = {"type": light_kind, "color": draw(st.lists(st.floats(0, 1e6), min_size=3,
                                                         max_size=3))}
    if light_kind in ("point", "spot"):
        light["position"] = draw(vec)
        light["attenuation"] = draw(st.lists(st.one_of(st.floats(0, 1e6), st.sampled_from(
            [0.0, 1e-300, 1e300])), min_size=3, max_size=3))
    if light_kind in ("directional", "spot"):
        light["direction"] = draw(vec)
    if light_kind == "spot":
        light["cutoff"] = draw(st.floats(0, 180))
        light["exponent"] = draw(st.one_of(st.floats(0, 1e6), st.sampled_from([1e12, 1e300])))
    doc = {
        "image": {"width": 8, "height": 6},
        "lights": [light, {"type": "ambient"}],
        "objects": [{
            "primitive": draw(st.sampled_from(["cube", "icosphere", "plane", "torus"])),
            "material": {"ks": draw(st.floats(0, 1e3)), "kd": draw(component),
                         "ka": draw(component),
                         "color": draw(st.lists(component, min_size=3, max_size=3)),
                         "shininess": draw(st.one_of(st.floats(0, 1e6),
                                                     st.sampled_from([0.0, 1e300])))},
            "transform": {"scale": draw(st.one_of(positive, st.lists(positive, min_size=3,
                                                                    max_size=3))),
                          "rotate": draw(vec), "translate": draw(vec)},
        }],
    }
    if draw(st.booleans()):
        doc["camera"] = {"eye": draw(vec), "look_at": draw(vec), "up": draw(vec),
                         "fov": draw(st.floats(1e-6, 179.9)), "near": draw(positive),
                         "far": draw(positive)}
    return doc


@fuzz(400)
@given(extreme_scenes(), st.sampled_from(["flat", "gouraud", "phong"]),
       st.sampled_from(["float64", "float32"]))
def test_extreme_valid_scenes_render_finite(doc, shade, precision):
    from cg4render.render import RenderOptions, Stats, render_scene

    path = os.path.join(REPO, "scenes", "fuzz.yaml")
    scene = load(yaml.safe_dump(doc).encode(), path)
    if scene is None:
        return
    try:
        result = render_scene(scene, RenderOptions(shade=shade, precision=precision), Stats())
    except UserError as exc:
        assert "\n" not in str(exc)
        return
    assert result.stats.counts.get("non-finite pixels repaired", 0) == 0
    assert np.all(np.isfinite(result.rgb))
    covered = result.face >= 0
    assert np.all(np.isfinite(result.depth[covered])) and np.all(result.depth[covered] > 0)


def test_fuzz_sources_exist():
    """The mutation streams start from the real scenes (none silently missing)."""
    assert len(REAL_SCENES) >= 15
    assert all(len(v) > 0 for v in SOURCES.values())


@st.composite
def alias_structures(draw):
    """YAML text with anchors and aliases: fans, chains, nests and self-reference, laid
    over a valid scene (its objects come last, so an alias may stand in any section)."""
    levels = draw(st.integers(1, 8))
    width = draw(st.integers(1, 12))
    lines = ["a0: &a0 [" + ", ".join(draw(st.lists(st.sampled_from(
        ["0.5", "1", "lol", "{x: 1}", "[1, 2]"]), min_size=1, max_size=width))) + "]"]
    for level in range(1, levels):
        refs = [f"*a{draw(st.integers(0, level - 1))}" for _ in range(width)]
        if draw(st.booleans()):
            refs.append(f"*a{level}")             # an alias inside its own anchor
        lines.append(f"a{level}: &a{level} [" + ", ".join(refs) + "]")
    section = draw(st.sampled_from(["image", "camera", "lights", "materials"]))
    lines.append(f"{section}: *a{draw(st.integers(0, levels - 1))}")
    lines.append("objects: [{primitive: cube}]")
    return "\n".join(lines) + "\n"


@fuzz(150)
@given(alias_structures())
def test_alias_structures(text):
    """Any shape of aliases (up to 12^8 nodes expanded): a Scene or one bounded line."""
    load(text.encode("utf-8"), os.path.join(REPO, "scenes", "fuzz.yaml"))


# integers as text (Python's str() refuses ints of over 4300 digits): up to 4400 digits
huge_integers = st.builds(lambda sign, lead, digits: sign + lead + digits,
                          st.sampled_from(["", "-", "+"]), st.sampled_from("123456789"),
                          st.text("0123456789", min_size=280, max_size=4400))


@fuzz(150)
@given(st.sampled_from(sorted(SOURCES)), huge_integers, st.data())
def test_huge_integers_anywhere(path, number, data):
    """An integer of 281 to 4401 digits in place of any value of a real scene."""
    tree = yaml.safe_load(SOURCES[path])
    spots = [p for p in _paths(tree) if p]
    where = data.draw(st.sampled_from(spots))
    node = tree
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = "HUGE_NUMBER_HERE"
    text = yaml.safe_dump(tree, width=10 ** 6).replace("HUGE_NUMBER_HERE", number)
    load(text.encode("utf-8"), path)
