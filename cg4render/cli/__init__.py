"""Command line: `cg4render SCENE [options]` renders; subcommands sit beside it.

Subcommands are imported only when called, so rendering a PNG never loads the
comparison, colour-science or EXR machinery.
"""

from __future__ import annotations

import importlib
import sys

import click

from cg4render import __version__
from cg4render.errors import UserError

# name -> "module:attribute" of a click command, imported on first use
SUBCOMMANDS = {
    "render": "cg4render.cli:render_cmd",
    "compare": "cg4render.tools.compare:compare_cmd",
    "diff": "cg4render.tools.imgdiff:diff_cmd",
    "chromaticity": "cg4render.cli.color:chromaticity_cmd",
    "color": "cg4render.cli.color:color_cmd",
    "check": "cg4render.tools.stress:check_cmd",
    "halftone": "cg4render.cli.halftone:halftone_cmd",
}

HSR_CHOICES = ("zbuffer", "painter", "warnock")
SHADE_CHOICES = ("flat", "gouraud", "phong", "halftone")


class DefaultRenderGroup(click.Group):
    """A group whose default command is `render`: `cg4render scene.yaml ...` works."""

    def list_commands(self, ctx):
        return list(SUBCOMMANDS)

    def get_command(self, ctx, name):
        target = SUBCOMMANDS.get(name)
        if target is None:
            return None
        module_name, attr = target.split(":")
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("cg4render"):
                return None  # a subcommand not built yet
            raise
        return getattr(module, attr)

    def parse_args(self, ctx, args):
        # anything that is not a subcommand nor a group option is a scene to render
        if args and args[0] not in SUBCOMMANDS and args[0] not in ("--help", "-h", "--version"):
            args = ["render", *args]
        return super().parse_args(ctx, args)


def run_guarded(debug: bool, fn, *args, **kwargs):
    """Run `fn`; a UserError becomes one line on stderr and exit code 2."""
    try:
        return fn(*args, **kwargs)
    except UserError as exc:
        if debug:
            raise
        click.echo(f"cg4render: {exc}", err=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        click.echo("cg4render: interrupted", err=True)
        sys.exit(130)
    except Exception as exc:  # a bug: say so in one line, traceback with --debug
        if debug:
            raise
        click.echo(f"cg4render: internal error: {type(exc).__name__}: {exc} "
                   "(run with --debug for the traceback)", err=True)
        sys.exit(1)


@click.group(cls=DefaultRenderGroup, context_settings={"help_option_names": ["-h", "--help"]},
             invoke_without_command=False)
@click.version_option(__version__, "--version")
def main():
    """cg4render: a batch renderer of the classical pipeline.

    \b
    Render a scene (the default command):
        cg4render scene.yaml --hsr zbuffer --shade phong -o out.png
    \b
    Other commands sit beside it; `cg4render COMMAND --help` tells more.
    """


@click.command("render", context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("scene", type=click.Path())   # the loader names folders in one line
@click.option("-o", "--output", default="out.png", show_default=True,
              help="Output image; the format follows the extension (.png, .exr).")
@click.option("--hsr", type=click.Choice(HSR_CHOICES), default="zbuffer", show_default=True,
              help="Hidden-surface removal algorithm.")
@click.option("--shade", type=click.Choice(SHADE_CHOICES), default="phong", show_default=True,
              help="Shading model (halftone = Phong, then a bilevel halftone).")
@click.option("--width", type=click.IntRange(min=1), default=None,
              help="Image width in pixels (overrides the scene).")
@click.option("--height", type=click.IntRange(min=1), default=None,
              help="Image height in pixels (overrides the scene).")
@click.option("--no-cull", is_flag=True, help="Keep back faces (no back-face culling).")
@click.option("--interp", type=click.Choice(("perspective", "screen")), default="perspective",
              show_default=True,
              help="Attribute interpolation: perspective-correct, or the textbook screen-space one.")
@click.option("--precision", type=click.Choice(("float64", "float32")), default="float64",
              show_default=True, help="Floating-point precision of the core.")
@click.option("--samples", type=click.Choice(("1", "4", "16", "64")), default=None,
              help="Samples per pixel on a stratified k x k grid, box-filtered "
                   "[default: the scene's image.samples, else 1].")
@click.option("--aa", type=click.Choice(("msaa", "ssaa")), default="msaa", show_default=True,
              help="With samples > 1: shade once per pixel and primitive (msaa) or at "
                   "every sample (ssaa).")
@click.option("--halftone", "halftone_method", default=None, metavar="METHOD",
              help="Halftone the shaded image: 2x2, 3x3, bayer2, bayer4, bayer8, "
                   "floyd-steinberg, cmyk. (--shade halftone defaults to 3x3.)")
@click.option("--keep-size", is_flag=True,
              help="With a 2x2/3x3 halftone: tile cells over the image instead of growing "
                   "each pixel into a cell (the default grows the image).")
@click.option("--separations", metavar="STEM", default=None,
              help="With --halftone cmyk: also write the four screened plates "
                   "STEM_c.png, STEM_m.png, STEM_y.png, STEM_k.png (ink black on white).")
@click.option("--linear", is_flag=True, help="Write PNG values linear (no sRGB encoding).")
@click.option("--bit-depth", type=click.Choice(("8", "16")), default="8", show_default=True,
              help="Bits per channel in PNG files.")
@click.option("--max-pixels", type=click.IntRange(min=1), default=16384 * 16384,
              show_default=True, help="Refuse images larger than this many pixels.")
@click.option("--stats", is_flag=True,
              help="Print timings per stage, triangle and fragment counts.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def render_cmd(scene, output, hsr, shade, width, height, no_cull, interp, precision,
               samples, aa, halftone_method, keep_size, linear, bit_depth, max_pixels, stats, quiet, debug,
               separations):
    """Render SCENE (a YAML file) to an image."""
    from cg4render.render import RenderOptions, render_to_file

    options = RenderOptions(
        hsr=hsr, shade=shade, width=width, height=height, cull=not no_cull, interp=interp,
        precision=precision, halftone=halftone_method, keep_size=keep_size, linear=linear,
        bit_depth=int(bit_depth), max_pixels=max_pixels,
        samples=None if samples is None else int(samples), aa=aa)
    if separations:  # the cmyk plates as well: cg4render/cli/halftone.py
        from cg4render.cli.halftone import render_to_file_with_separations
        result = run_guarded(debug, render_to_file_with_separations, scene, output, options,
                             separations)
    else:
        result = run_guarded(debug, render_to_file, scene, output, options)
    if stats and not quiet:
        click.echo(result.stats.format_table(), err=False)
    elif not quiet:
        click.echo(f"wrote {output} ({result.width}x{result.height}, "
                   f"{result.stats.total_seconds():.3f} s)")
