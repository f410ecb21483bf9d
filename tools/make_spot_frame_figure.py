"""Draw docs/images/spot_frame.png: a spot light's frame and a floor lit through its flaps.

    .venv/bin/python tools/make_spot_frame_figure.py

Left: the frame of a spot (z along its direction, y = its up with the z component removed,
x = y cross z). Right: a floor seen from above (image up = world -z), lit by a spot at
(0, 2, 1) through flaps x: [-0.3, 0.3] as its direction (0, -1, -t) tilts; the bar keeps
its orientation and shortens smoothly.
"""

from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from cg4render.render import RenderOptions, render_scene  # noqa: E402
from cg4render.scene import Light, scene_from_bytes  # noqa: E402
from cg4render.shading.light import light_frame  # noqa: E402

FLOOR = """
image: {{width: 160, height: 160}}
camera: {{eye: [0, 6, 0.01], look_at: [0, 0, 0], up: [0, 0, -1], fov: 60}}
lights:
  - {{type: ambient, color: [0.15, 0.15, 0.15]}}
  - {{type: spot, position: [0, 2, 1], direction: [0, -1, -{tilt}], cutoff: 60,
     color: [1, 1, 1], flaps: {{x: [-0.3, 0.3]}}}}
objects:
  - primitive: plane
    size: 8
"""

TILTS = (0.2, 0.45, 0.5, 0.9)


def main() -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 2.9), dpi=100)
    ax = fig.add_subplot(1, len(TILTS) + 1, 1, projection="3d")
    direction, up = np.array([-0.2, -1.0, -0.3]), np.array([0.0, 1.0, 0.0])
    frame = light_frame(Light(type="spot", direction=tuple(direction), up=tuple(up)))
    for axis, colour, name in zip(frame, ("tab:red", "tab:green", "tab:blue"), "xyz"):
        ax.quiver(0, 0, 0, *axis, color=colour, linewidth=2)
        ax.text(*(1.15 * axis), name, color=colour)
    ax.quiver(0, 0, 0, *up, color="0.5", linestyle="dashed")
    ax.text(*(1.1 * up), "up", color="0.4")
    ax.set(xlim=(-1, 1), ylim=(-1, 1), zlim=(-1, 1), xticks=[], yticks=[], zticks=[])
    ax.view_init(elev=15, azim=-60, vertical_axis="y")
    ax.set_title("spot [-0.2, -1, -0.3], up [0, 1, 0]", fontsize=8)
    for k, tilt in enumerate(TILTS):
        scene = scene_from_bytes(FLOOR.format(tilt=tilt).encode(), "floor.yaml")
        rgb = render_scene(scene, RenderOptions()).rgb
        ax = fig.add_subplot(1, len(TILTS) + 1, k + 2)
        ax.imshow(np.clip(rgb, 0, 1) ** (1 / 2.2))
        y = 1 / np.sqrt(1 + tilt * tilt)
        ax.set_title(f"direction [0, -1, -{tilt}]\n|z_y| = {y:.3f}", fontsize=8)
        ax.set_xticks([]), ax.set_yticks([])
    fig.tight_layout()
    out = os.path.join(ROOT, "docs", "images", "spot_frame.png")
    fig.savefig(out, metadata={"Software": None})
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
