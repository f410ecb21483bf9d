"""The Python API: `cg4render.render(scene, **options) -> Image`, the CLI's render as a call.

    import cg4render
    image = cg4render.render("scenes/bunny.yaml", shade="gouraud", width=320, height=240)
    image.rgb           # (240, 320, 3) float32, linear light
    image.save("bunny.exr")

Options are the render command's, by their Python names (`--no-cull` is `cull=False`,
`--bit-depth` is `bit_depth`); errors are `cg4render.UserError`, whose text is the one
line the CLI prints. Nothing here imports click.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import tempfile
from dataclasses import dataclass

import numpy as np

from cg4render.errors import UserError

#: Values an option may take, where they are a fixed list (the CLI's click.Choice).
OPTION_CHOICES = {
    "hsr": ("zbuffer", "painter", "warnock"),
    "shade": ("flat", "gouraud", "phong", "halftone"),
    "interp": ("perspective", "screen"),
    "precision": ("float64", "float32"),
    "halftone": (None, "2x2", "3x3", "bayer2", "bayer4", "bayer8", "floyd-steinberg", "cmyk"),
    "bit_depth": (8, 16),
}
#: Options that are whole numbers >= 1 (None keeps the scene's value for the size).
OPTION_COUNTS = ("width", "height", "max_pixels", "threads")
#: Options that are True or False.
OPTION_FLAGS = ("cull", "keep_size", "linear")


@dataclass
class Image:
    """A rendered image and its buffers, as the renderer's EXR holds them.

    rgb : (h, w, 3) float32
        Linear light, not clamped (values above 1 kept).
    alpha : (h, w) float32
        1 where a surface is seen, 0 on the background.
    depth : (h, w) float64 (float32 with precision="float32")
        Eye-space depth along the view axis; +inf on the background.
    primid : (h, w) int64
        The face's row in its mesh as loaded; -1 on the background.
    objectid : (h, w) int64
        The object's index in the scene's `objects:` list; -1 on the background.
    stats : cg4render.render.Stats
        Seconds per stage, counts and notes (`stats.format_table()` is `--stats`).

    depth, primid and objectid are None after a 2x2 / 3x3 halftone that grows the image
    (its pixels are no longer the render's).
    """

    rgb: np.ndarray
    alpha: np.ndarray
    depth: np.ndarray | None
    primid: np.ndarray | None
    objectid: np.ndarray | None
    stats: object
    _result: object = dataclasses.field(repr=False)
    _options: object = dataclasses.field(repr=False)

    @property
    def width(self) -> int:
        return self.rgb.shape[1]

    @property
    def height(self) -> int:
        return self.rgb.shape[0]

    def save(self, path: str | os.PathLike) -> str:
        """Write the image as the CLI would (the format follows the extension; through a
        temporary file and a rename). Returns the path."""
        from cg4render.render import check_output, write_result

        path = os.fspath(path)
        check_output(path, self._options)
        write_result(path, self._result, self._options)
        return path

    def _repr_png_(self) -> bytes:
        """The image as an 8-bit sRGB PNG, for notebooks (IPython calls this)."""
        from cg4render.io.image import write_png

        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "image.png")
            write_png(path, self.rgb)
            with open(path, "rb") as fh:
                return fh.read()


def render_options(**options):
    """The CLI's options by name -> a checked RenderOptions; UserError for a bad one."""
    from cg4render.render import RenderOptions

    known = [f.name for f in dataclasses.fields(RenderOptions) if f.name != "keep_buffers"]
    for name, value in options.items():
        if name not in known:
            hint = difflib.get_close_matches(name, known, n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else f" (options: {', '.join(known)})"
            raise UserError(f"unknown render option '{name}'{extra}")
        if name in OPTION_CHOICES and value not in OPTION_CHOICES[name]:
            shown = ", ".join(repr(c) for c in OPTION_CHOICES[name])
            raise UserError(f"{name}={value!r} is not one of {shown}")
        if name in OPTION_COUNTS and value is not None and (
                isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1):
            raise UserError(f"{name}={value!r} must be a whole number >= 1")
        if name in OPTION_FLAGS and not isinstance(value, bool):
            raise UserError(f"{name}={value!r} must be True or False")
    return RenderOptions(**options, keep_buffers=True)


def load(scene):
    """A scene from a path, a dict shaped like the YAML, or a loaded Scene."""
    from cg4render.scene import Scene, document_from_data, load_scene, scene_from_document

    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, os.PathLike)):
        return load_scene(scene)
    if isinstance(scene, dict):
        # named "<dict>" in errors; relative mesh paths start from the working folder
        return scene_from_document(document_from_data(scene), "<dict>")
    raise UserError(f"a scene is a path, a dict or a Scene, not {type(scene).__name__}")


def render(scene, **options) -> Image:
    """Render a scene; the Python face of `cg4render SCENE [options]`.

    Parameters
    ----------
    scene : str, os.PathLike, dict or cg4render.scene.Scene
        A scene file, a dict shaped like the YAML (relative mesh paths from the working
        folder), or a loaded Scene.
    **options
        The render command's options: hsr, shade, width, height, cull, interp,
        precision, halftone, keep_size, linear, bit_depth, max_pixels, threads.

    Returns
    -------
    Image

    Raises
    ------
    cg4render.UserError
        Bad scene or option; str() is the CLI's one-line message.
    """
    from cg4render.render import Stats, render_scene

    opts = render_options(**options)
    stats = Stats()
    with stats.stage("load scene"):
        loaded = load(scene)
    result = render_scene(loaded, opts, stats)
    return Image(rgb=result.rgb, alpha=result.alpha, depth=result.depth,
                 primid=result.primid, objectid=result.obj, stats=result.stats,
                 _result=result, _options=opts)
