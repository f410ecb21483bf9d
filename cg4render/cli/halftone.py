"""`cg4render halftone IMAGE`: halftone an already-rendered image without rendering again."""

from __future__ import annotations

import click

from cg4render.cli.command import command
from cg4render.post.halftone import METHODS

FLOAT_FORMATS = ("float", "half", "double")


def read_linear_rgb(path: str, linear_input: bool):
    """(h, w, 3) float64 linear RGB of an image file.

    Float files (EXR) are linear as stored; 8/16-bit files are sRGB-decoded unless
    `linear_input` (a PNG written with `--linear`). A grey file gives R = G = B.
    """
    import numpy as np
    import OpenImageIO as oiio

    from cg4render.errors import UserError

    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise UserError(f"cannot read image: {oiio.geterror()}", path)
    try:
        spec = inp.spec()
        pixels = inp.read_image(format=oiio.FLOAT)
    finally:
        inp.close()
    if pixels is None:
        raise UserError("cannot read image pixels", path)
    pixels = np.asarray(pixels, dtype=np.float64).reshape(spec.height, spec.width, -1)
    channels = pixels.shape[2]
    rgb = np.repeat(pixels[..., :1], 3, axis=2) if channels < 3 else pixels[..., :3]
    if str(spec.format) not in FLOAT_FORMATS and not linear_input:
        # IEC 61966-2-1 decoding: c / 12.92 up to 0.04045, else ((c + 0.055) / 1.055)^2.4
        rgb = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    return rgb


def halftone_file(image, output, method, keep_size, separations, linear_input, domain):
    """Read, halftone, write the bilevel PNG (and the plates); returns (w, h, plates)."""
    from cg4render.errors import UserError
    from cg4render.io import image as image_io
    from cg4render.post.halftone import apply_halftone, cmyk_separations, write_separations

    if separations and method != "cmyk":
        raise UserError(f"--separations needs --method cmyk (not {method})")
    if image_io.output_format(output) != ".png":
        raise UserError("a halftone is written as an 8-bit PNG (use a .png output)", output)
    image_io.check_writable(output)
    rgb = read_linear_rgb(image, linear_input)
    out = apply_halftone(rgb, method, keep_size=keep_size, domain=domain)
    plates = write_separations(separations, cmyk_separations(rgb)) if separations else []
    image_io.write_png(output, out)  # sRGB encoding maps 0 and 1 to codes 0 and 255
    return out.shape[1], out.shape[0], plates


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
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def halftone_cmd(image, output, method, keep_size, separations, linear_input, domain,
                 quiet, debug):
    """Halftone IMAGE (EXR linear, or an sRGB PNG) to a bilevel PNG.

    \b
    Render once, then compare methods without re-rendering:
        cg4render scene.yaml -o shaded.exr
        cg4render halftone shaded.exr -m floyd-steinberg -o fs.png
        cg4render halftone shaded.exr -m cmyk --separations plates/shaded -o cmyk.png
    """
    w, h, plates = halftone_file(image, output, method, keep_size, separations, linear_input,
                                 domain)
    if not quiet:
        extra = f" and {len(plates)} plates ({', '.join(plates)})" if plates else ""
        click.echo(f"wrote {output} ({w}x{h}, {method}){extra}")
