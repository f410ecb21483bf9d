"""Draw docs/images/crease_angle.png: flat / Gouraud / Phong (columns) of a cube, of a
CAD-like bracket with the default crease angle, and of the bracket with every face
averaged (crease_angle: 180, how meshes were shaded before crease angles).

    python tools/make_crease_figure.py
"""

import dataclasses
import os

import numpy as np

from cg4render.io.image import write_png
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import scene_from_bytes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = """
image: {width: 200, height: 160, background: [1, 1, 1]}
camera: {eye: [2.6, 2.0, 3.2], look_at: [0, 0, 0], fov: 38}
lights:
  - {type: ambient, color: [0.15, 0.15, 0.15]}
  - {type: directional, direction: [-0.5, -0.8, -0.4], color: [1, 1, 1]}
objects:
  - %s
    material: {color: [0.75, 0.55, 0.35], ka: 1.0, kd: 0.75, ks: 0.35, shininess: 30}
"""
OBJECTS = {"cube": "primitive: cube\n    size: 1.6",
           "bracket": "mesh: meshes/bracket.obj\n"
                      "    transform: {translate: [-0.9, -0.9, -0.5]}"}


def main():
    rows = []
    for body, crease in [(OBJECTS["cube"], None), (OBJECTS["bracket"], None),
                         (OBJECTS["bracket"], 180.0)]:
        path = os.path.join(ROOT, "scenes", "figure.yaml")
        scene = scene_from_bytes((SCENE % body).encode(), path)
        if crease is not None:
            scene = dataclasses.replace(scene, objects=tuple(
                dataclasses.replace(o, crease_angle=crease) for o in scene.objects))
        rows.append(np.concatenate([render_scene(scene, RenderOptions(shade=shade)).rgb
                                    for shade in ("flat", "gouraud", "phong")], axis=1))
    write_png(os.path.join(ROOT, "docs", "images", "crease_angle.png"),
              np.concatenate(rows, axis=0))


if __name__ == "__main__":
    main()
