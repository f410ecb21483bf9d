"""`cg4render halftone IMAGE`: halftone an already-rendered image without rendering again."""

from __future__ import annotations

import contextlib

import click
import numpy as np

from cg4render.cli.command import command
from cg4render.post import HALFTONE_METHODS as METHODS

# the render command's --max-pixels default (16384 x 16384)
DEFAULT_MAX_PIXELS = 16384 * 16384

FLOAT_FORMATS = ("float", "half", "double")


# rows of the input read, halftoned and written at once: the command's memory is a few
# such bands (about 100 bytes per pixel of a band), whatever the image size
HALFTONE_BAND_PIXELS = 1 << 20


@contextlib.contextmanager
def linear_rgb_bands(path: str, linear_input: bool, band_pixels: int = HALFTONE_BAND_PIXELS):
    """Open an image file; yield (width, height, bands), bands an iterator of
    (Band, (rows, width, 3) float64 linear RGB), top to bottom.

    Float files (EXR) are linear as stored; 8/16-bit files are sRGB-decoded unless
    `linear_input` (a PNG written with `--linear`). A grey file gives R = G = B.
    NaN or infinite values are refused (they have no intensity to reproduce);
    values below 0 or above 1 are clamped by the halftone.
    """
    from cg4render.color.models import srgb_decode
    from cg4render.errors import UserError
    from cg4render.io.image import scanline_reader
    from cg4render.pipeline.raster import image_bands

    with scanline_reader(path) as (spec, read_rows):
        is_float = str(spec.format) in FLOAT_FORMATS

        def bands():
            for band in image_bands(spec.width, spec.height, band_pixels):
                pixels = read_rows(band.y0, band.y1)
                rgb = np.repeat(pixels[..., :1], 3, axis=2) if pixels.shape[2] < 3 \
                    else pixels[..., :3]
                bad = ~np.isfinite(rgb)
                if bad.any():
                    y, x = (int(i[0]) for i in np.nonzero(bad.any(axis=2)))
                    raise UserError(f"the image holds NaN or infinite values (first at pixel "
                                    f"x={x}, y={band.y0 + y}); a halftone needs finite values",
                                    path)
                if not is_float and not linear_input:
                    rgb = srgb_decode(rgb)
                yield band, rgb

        yield spec.width, spec.height, bands()


def halftone_file(image, output, method, keep_size, separations, linear_input, domain,
                  max_pixels=DEFAULT_MAX_PIXELS):
    """Read, halftone and write the bilevel PNG (and the plates) band by band.

    Returns (w, h, plates) of the output.
    """
    from cg4render.errors import UserError
    from cg4render.io import image as image_io
    from cg4render.post.halftone import output_shape, separation_paths
    from cg4render.post.halftone.stream import HalftoneWriter

    if separations and method != "cmyk":
        raise UserError(f"--separations needs --method cmyk (not {method})")
    if image_io.output_format(output) != ".png":
        raise UserError("a halftone is written as an 8-bit PNG (use a .png output)", output)
    plates = separation_paths(separations) if separations else []
    for path in (output, *plates):
        image_io.check_writable(path)
    image_io.check_distinct([output, *plates], {"input image": image})
    with linear_rgb_bands(image, linear_input) as (width, height, bands):
        out_h, out_w = output_shape(height, width, method, keep_size)
        if out_w * out_h > max_pixels:
            raise UserError(f"the halftone would be {out_w}x{out_h} = {out_w * out_h} "
                            f"pixels, over --max-pixels {max_pixels}", image)
        writer = HalftoneWriter(output, width, height, (0.0, 0.0, 0.0), method, keep_size,
                                False, 8, None, None, separations, domain)
        with writer:  # sRGB encoding maps 0 and 1 to codes 0 and 255
            for band, rgb in bands:
                writer.commit(band, (rgb, None, None))
    return out_w, out_h, plates


@command("halftone")
@click.argument("image", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", default="halftone.png", show_default=True,
              help="Bilevel 8-bit PNG (values 0 and 255 only).")
@click.option("-m", "--method", type=click.Choice(METHODS), default="3x3", show_default=True,
              help="Pattern cells (2x2: 5 levels, 3x3: 10), Bayer ordered dither, "
                   "Floyd-Steinberg error diffusion, or a CMYK print simulation.")
@click.option("--keep-size", is_flag=True,
              help="2x2/3x3: tile the cells over the image; by default each pixel grows "
                   "into a cell (the output is 2x or 3x larger).")
@click.option("--separations", metavar="STEM", default=None,
              help="With --method cmyk: also write the plates STEM_c.png, STEM_m.png, "
                   "STEM_y.png, STEM_k.png (ink black on white).")
@click.option("--linear-input", is_flag=True,
              help="The 8/16-bit input holds linear values (written with --linear), "
                   "not sRGB.")
@click.option("--domain", type=click.Choice(("linear", "srgb")), default="linear",
              show_default=True,
              help="Halftone linear luminance (keeps the light emitted), or its sRGB "
                   "code value (looks brighter; for comparison).")
@click.option("--max-pixels", type=click.IntRange(min=1), default=DEFAULT_MAX_PIXELS,
              show_default=True, help="Refuse halftones larger than this many pixels.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def halftone_cmd(image, output, method, keep_size, separations, linear_input, domain,
                 max_pixels, quiet, debug):
    """Halftone IMAGE (EXR linear, or an sRGB PNG) to a bilevel PNG.

    \b
    Render once, then compare methods without re-rendering:
        cg4render scene.yaml -o shaded.exr
        cg4render halftone shaded.exr -m floyd-steinberg -o fs.png
        cg4render halftone shaded.exr -m cmyk --separations plates/shaded -o cmyk.png
    """
    w, h, plates = halftone_file(image, output, method, keep_size, separations, linear_input,
                                 domain, max_pixels)
    if not quiet:
        extra = f" and {len(plates)} plates ({', '.join(plates)})" if plates else ""
        click.echo(f"wrote {output} ({w}x{h}, {method}){extra}")
