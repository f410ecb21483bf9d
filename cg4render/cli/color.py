"""`cg4render chromaticity` and `cg4render color`: thin click shells over cg4render.color.

matplotlib and OpenImageIO are imported inside the commands that need them.
"""

from __future__ import annotations

import os

import click
import numpy as np

from cg4render.cli.command import command
from cg4render.errors import UserError

#: Models `cg4render color --to` can print, in print order.
TO_CHOICES = ("rgb", "hex", "hsv", "hls", "cmy", "cmyk", "yiq", "xyz", "xyY", "tekhvc")


def color_value_from_text(text: str):
    """A colour from the command line -> the value a scene would hold (list, str or dict).

    Accepts what a scene accepts, written as YAML ("[0.8, 0.5, 0.3]", "{hsv: [25, 0.6, 0.8]}")
    or in a shorter form: "#cc8040", "red" (a CSS name), "0.8,0.5,0.3" (linear RGB),
    "hsv:25,0.6,0.8", "wavelength:550", "kelvin:6500".

    Raises
    ------
    ValueError
        One line saying what is wrong.
    """
    raw = text.strip()
    if raw.startswith("#"):
        return raw
    if raw.startswith(("[", "{")):
        import yaml

        from cg4render.scene.loader import yaml_value

        try:   # the scene's rules: {kelvin: 1e6} is a number, as in a scene
            return yaml_value(raw)
        except yaml.YAMLError as exc:
            raise ValueError(f"not valid YAML ({getattr(exc, 'problem', None) or exc})") \
                from None
        except RecursionError:
            raise ValueError("nested too deeply") from None
    if ":" in raw:
        name, _, rest = raw.partition(":")
        numbers = [_number(part) for part in rest.split(",")]
        return {name.strip(): numbers[0] if len(numbers) == 1 else numbers}
    parts = raw.split(",")
    if len(parts) == 1:
        return raw  # a CSS colour name
    if len(parts) != 3:
        raise ValueError("use '#rrggbb', a CSS name, r,g,b (linear), model:values such as "
                         "hsv:25,0.6,0.8, or YAML such as '{hsv: [25, 0.6, 0.8]}'")
    return [_number(part) for part in parts]


def parse_color_text(text: str) -> np.ndarray:
    """A colour from the command line (`color_value_from_text`) -> linear RGB (3,).

    Raises
    ------
    UserError
        One line saying what is wrong.
    """
    from cg4render.color.parse import parse_color
    from cg4render.scene.validate import MAX_COMPONENT

    shown = text if len(text) <= 60 else f"{text[:28]}...{text[-28:]}"
    try:
        with np.errstate(over="ignore", invalid="ignore"):   # judged below, in one line
            rgb = parse_color(color_value_from_text(text))
    except (ValueError, OverflowError, RecursionError) as exc:
        raise UserError(f"colour {shown!r}: {exc}") from None
    # the scene's limit: the models' matrices and the diagram stay finite below it
    if not np.all(np.abs(rgb) <= MAX_COMPONENT):
        raise UserError(f"colour {shown!r}: linear RGB components must be within "
                        f"+-{MAX_COMPONENT:g}, as in a scene")
    return rgb


def mark_from_text(text: str):
    """A `--mark` colour -> diagram Mark, with its own chromaticity when that lies outside sRGB."""
    from cg4render.color import models
    from cg4render.color.diagram import Mark
    from cg4render.color.parse import spectral_chromaticity

    linear = parse_color_text(text)
    own = spectral_chromaticity(color_value_from_text(text))
    if own is not None and np.allclose(own, models.linear_rgb_to_xyy(linear)[:2], atol=1e-9):
        own = None  # inside the gamut: the mapping kept its chromaticity
    return Mark(text, linear, own)


def _number(part: str) -> float:
    try:
        return float(part)
    except ValueError:
        raise ValueError(f"{part.strip()!r} is not a number") from None


def parse_gamut_text(text: str) -> np.ndarray:
    """ "x,y;x,y;x,y" (3 or more corners) -> (k, 2) float."""
    try:
        corners = [[float(v) for v in pair.split(",")] for pair in text.split(";") if pair.strip()]
    except ValueError:
        corners = []
    if len(corners) < 3 or any(len(c) != 2 for c in corners):
        raise UserError(f"--gamut {text!r}: give 3 or more corners as x,y;x,y;x,y")
    xy = np.array(corners, dtype=np.float64)
    if np.any(~np.isfinite(xy)) or np.any(xy < 0) or np.any(xy > 1):
        raise UserError(f"--gamut {text!r}: chromaticities must lie in [0, 1]")
    return xy


def write_rgb8(pixels: np.ndarray, path: str) -> None:
    """Write (h, w, 3) uint8 pixels (OpenImageIO, through a temporary file beside `path`)."""
    from cg4render.io.image import write_pixels

    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UserError(f"cannot write {path}: folder {folder} does not exist")
    write_pixels(path, np.ascontiguousarray(pixels, dtype=np.uint8))


def render_chromaticity(output: str, gamut_texts=(), mark_texts=(), white: str = "D65") -> str:
    """Draw the diagram with the given extra gamuts and marks, write it to `output`."""
    from cg4render.color.diagram import Gamut, draw_chromaticity_diagram

    gamuts = [Gamut(f"--gamut {i + 1}", parse_gamut_text(t)) for i, t in enumerate(gamut_texts)]
    marks = [mark_from_text(t) for t in mark_texts]
    pixels = draw_chromaticity_diagram(gamuts=gamuts, marks=marks, white_name=white)
    write_rgb8(pixels, output)
    return output


@command("chromaticity")
@click.option("-o", "--output", default="cie.png", show_default=True,
              help="Image to write (PNG).")
@click.option("--gamut", "gamuts", multiple=True, metavar="x,y;x,y;x,y",
              help="Draw a gamut polygon through these chromaticities (repeatable).")
@click.option("--mark", "marks", multiple=True, metavar="COLOR",
              help="Mark a colour (any form `cg4render color` takes) with the line from the "
                   "white through it to its dominant and complementary wavelengths (repeatable). "
                   "A wavelength or black body is marked where it lies (on the locus or the "
                   "Planckian locus) and, labelled 'in sRGB', where it is mapped into the gamut.")
@click.option("--white", type=click.Choice(("D65", "C")), default="D65", show_default=True,
              help="White point the marks are measured from.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def chromaticity_cmd(output, gamuts, marks, white, debug):
    """Draw the CIE 1931 chromaticity diagram.

    \b
    The horseshoe filled with its colours, wavelength ticks, the line of purples, the
    Planckian locus, the D65 and C white points, and the gamuts of sRGB, NTSC 1953 and
    an ISO 12647-2 offset print (CMYK), plus any --gamut and --mark you give:
        cg4render chromaticity -o cie.png --mark '#cc8040' --mark wavelength:500
    """
    render_chromaticity(output, gamuts, marks, white)
    click.echo(f"wrote {output}")


def describe_color(text: str, to=TO_CHOICES, white: str = "D65") -> list[tuple[str, str]]:
    """Rows (label, value) describing a colour in each model, with its dominant wavelength."""
    from cg4render.color import cie, models

    linear = parse_color_text(text)
    encoded = models.srgb_encode(linear)
    displayable = bool(np.all(linear <= 1.0 + 1e-12))

    def nums(values, fmt="{:.6f}"):
        # + 0.0 turns -0.0 into 0.0, and a value that rounds to zero prints without a sign
        return " ".join(fmt.format(float(v) + 0.0).replace("-0.000000", "0.000000")
                        for v in np.atleast_1d(values))

    rows = [("colour", text)]
    for name in to:
        if name == "rgb":
            rows.append(("linear RGB", nums(linear)))
            rows.append(("sRGB (encoded)", nums(encoded)))
        elif name == "hex":
            hexcode = "#" + "".join(f"{int(round(v * 255)):02x}" for v in np.clip(encoded, 0, 1))
            rows.append(("hex", hexcode + ("" if displayable else "  (clipped)")))
        elif name == "hsv":
            rows.append(("hsv", nums(models.rgb_to_hsv(encoded))))
        elif name == "hls":
            rows.append(("hls", nums(models.rgb_to_hls(encoded))))
        elif name == "cmy":
            rows.append(("cmy", nums(models.rgb_to_cmy(encoded))))
        elif name == "cmyk":
            rows.append(("cmyk", nums(models.rgb_to_cmyk(encoded))))
        elif name == "yiq":
            rows.append(("yiq", nums(models.rgb_to_yiq(encoded))))
        elif name == "xyz":
            rows.append(("XYZ", nums(models.linear_rgb_to_xyz(linear))))
        elif name == "xyY":
            rows.append(("xyY", nums(models.linear_rgb_to_xyy(linear))))
        elif name == "tekhvc":
            rows.append(("TekHVC", nums(models.linear_rgb_to_tekhvc(linear))))

    xyz = models.linear_rgb_to_xyz(linear)
    white_xy = models.SRGB_WHITE_XY if white == "D65" else cie.WHITE_POINTS[white]
    if xyz.sum() <= 0:
        rows.append(("dominant wavelength", "none (black)"))
        return rows
    xy = models.xyz_to_xyy(xyz)[:2]
    dom = cie.dominant_wavelength(xy, white_xy)
    comp = cie.complementary_wavelength(xy, white_xy)
    wl = float(dom.wavelength)
    if np.isnan(wl) or dom.purity < cie.ACHROMATIC_PURITY:
        rows.append(("dominant wavelength", f"none (achromatic: purity below "
                                            f"{cie.ACHROMATIC_PURITY:g}, white {white})"))
    elif wl < 0:
        rows.append(("dominant wavelength", f"none: purple; complementary {cie.format_wavelength(wl)}"))
    else:
        red_end = "; 699-780 nm share this end of the locus" if wl >= 699.0 else ""
        rows.append(("dominant wavelength", f"{cie.format_wavelength(wl)} (white {white}{red_end})"))
        cw = float(comp.wavelength)
        rows.append(("complementary", cie.format_wavelength(cw) if cw > 0 else "none (purple)"))
    rows.append(("excitation purity", nums(dom.purity)))
    return rows


@command("color")
@click.argument("color")
@click.option("--to", "to", default=",".join(TO_CHOICES), show_default=True,
              help="Comma-separated models to print: " + ", ".join(TO_CHOICES) + ".")
@click.option("--white", type=click.Choice(("D65", "C")), default="D65", show_default=True,
              help="White point for the dominant wavelength and purity.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def color_cmd(color, to, white, debug):
    """Print COLOR in every colour model, with its dominant wavelength and purity.

    \b
    COLOR is any scene colour: '#cc8040' (sRGB hex), red (a CSS name), 0.8,0.5,0.3 (linear RGB),
    hsv:25,0.6,0.8, 'cmyk:0,0.4,0.7,0.2', wavelength:550, kelvin:6500, or YAML such as
    '{xyY: [0.3127, 0.329, 0.5]}'. HSV, HLS, CMY, CMYK, YIQ and hex are of the
    sRGB-encoded colour; XYZ, xyY and TekHVC are linear colorimetry (D65, Y of white = 1).
        cg4render color '#cc8040' --to hsv,hls,cmyk,yiq,xyY
    """
    models_wanted = [m.strip() for m in to.split(",") if m.strip()]
    lowered = {m.lower(): m for m in TO_CHOICES}
    unknown = [m for m in models_wanted if m.lower() not in lowered]
    if unknown:
        raise UserError(f"--to: unknown model {unknown[0]!r}; choose from {', '.join(TO_CHOICES)}")
    rows = describe_color(color, [lowered[m.lower()] for m in models_wanted], white)
    width = max(len(label) for label, _ in rows)
    for label, value in rows:
        click.echo(f"{label:<{width}}  {value}")
