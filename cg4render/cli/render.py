"""`cg4render SCENE` (or `cg4render render SCENE`): render a scene file to an image."""

from __future__ import annotations

import click

from cg4render import hsr as hsr_registry
from cg4render.cli.command import command
from cg4render.render import SHADE_MODELS as SHADE_CHOICES


def sampling_options(f):
    """--samples and --aa, as every command that renders one way takes them."""
    f = click.option("--aa", type=click.Choice(("msaa", "ssaa")), default="msaa",
                     show_default=True,
                     help="With samples > 1: shade once per pixel and primitive (msaa) or "
                          "at every sample (ssaa).")(f)
    return click.option("--samples", type=click.Choice(("1", "4", "16", "64")), default=None,
                        help="Samples per pixel on a stratified k x k grid, box-filtered "
                             "[default: the scene's image.samples, else 1].")(f)


@command("render")
@click.argument("scenes", nargs=-1, required=True, type=click.Path(),  # the loader names
                metavar="SCENE...")                                    # folders in one line
@click.option("-o", "--output", default="out.png", show_default=True,
              help="Output image; the format follows the extension: .png .tif .ppm .jpg .bmp "
                   ".tga (sRGB), .exr (linear float, Z, ids), .hdr (linear float RGB). With "
                   "several scenes a template with {stem} (the scene's file name), {hsr} "
                   "and {shade}, such as 'out/{stem}.png', or a folder: DIR/.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Render several scenes in this many local processes.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Send the scenes to a Dask distributed scheduler (tcp://host:8786).")
@click.option("--hsr", type=click.Choice(hsr_registry.names()), default="zbuffer", show_default=True,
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
@sampling_options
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
@click.option("--threads", type=click.IntRange(min=1), default=2, show_default=True,
              help="Renderer threads per scene (the same image on any number).")
@click.option("--stats", is_flag=True,
              help="Print timings per stage, triangle and fragment counts.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def render_cmd(scenes, output, jobs, scheduler, hsr, shade, width, height, no_cull, interp,
               precision, samples, aa, halftone_method, keep_size, linear, bit_depth,
               max_pixels, threads, stats, quiet, debug, separations):
    """Render SCENE (a YAML file) to an image; several scenes make a batch.

    A batch pays start-up once, renders each scene exactly as alone, reports a failed
    scene in one line and goes on; it exits 1 if any scene failed, 2 if none rendered.
    """
    from cg4render.cli.progress import BandProgress, progress_wanted
    from cg4render.errors import UserError
    from cg4render.render import RenderOptions, render_to_file
    from cg4render.tools.batch import is_folder_target

    options = RenderOptions(
        hsr=hsr, shade=shade, width=width, height=height, cull=not no_cull, interp=interp,
        precision=precision, halftone=halftone_method, keep_size=keep_size, linear=linear,
        bit_depth=int(bit_depth), max_pixels=max_pixels, threads=threads,
        samples=None if samples is None else int(samples), aa=aa)
    for line in [] if quiet else options.ineffective(output):
        click.echo(f"cg4render: warning: {line}", err=True)
    if len(scenes) > 1 or jobs > 1 or scheduler or "{" in output or is_folder_target(output):
        if separations:
            raise UserError("--separations takes one scene")
        from cg4render.cli.batch import render_batch
        click.get_current_context().exit(
            render_batch(scenes, output, options, jobs, scheduler, stats, quiet))
    scene = scenes[0]
    progress = BandProgress() if progress_wanted(quiet=quiet) else None
    try:
        result = render_to_file(scene, output, options, separations=separations,
                                progress=progress)
    finally:
        if progress is not None:
            progress.close()
    if not quiet:
        for warning in result.stats.warnings:
            click.echo(f"cg4render: warning: {warning}", err=True)
    if stats and not quiet:
        click.echo(result.stats.format_table(), err=False)
    elif not quiet:
        click.echo(f"wrote {output} ({result.width}x{result.height}, "
                   f"{result.stats.total_seconds():.3f} s)")
