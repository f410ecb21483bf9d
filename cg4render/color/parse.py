"""Scene colours in any model -> linear RGB; strict, one-line errors; CIE data only for wavelength/kelvin.

Accepted forms (the value of a scene's `color:` key, or a `cg4render color` argument):

    [0.8, 0.5, 0.3]          linear RGB (what the renderer computes with); >= 0, may exceed 1
    "#cc8040" / "#c84"       sRGB-encoded hex, as on the web and in colour pickers
    "red" / "rebeccapurple"  a CSS named colour (CSS Color 4, 148 names; sRGB-encoded hex)
    {hsv: [25, 0.6, 0.8]}    H degrees, S, V in [0, 1]   -- of sRGB-encoded RGB
    {hls: [25, 0.55, 0.6]}   H degrees, L, S in [0, 1]   -- of sRGB-encoded RGB
    {cmy: [c, m, y]}         in [0, 1], C = 1 - R'       -- of sRGB-encoded RGB
    {cmyk: [c, m, y, k]}     in [0, 1], full undercolour removal  -- sRGB-encoded
    {yiq: [y, i, q]}         NTSC 1953 YIQ of sRGB-encoded (gamma-corrected) RGB
    {tekhvc: [h, v, c]}      TekHVC, D65 white, V in [0, 100] (CIE-based: linear)
    {xyY: [x, y, Y]}         CIE 1931 xyY, Y of the sRGB white = 1 (CIE-based: linear)
    {wavelength: 550}        a monochromatic light, nm in 360-830 (see below)
    {kelvin: 6500}           a black body, 500-1e6 K (see below)

The device models (hex, HSV, HLS, CMY, CMYK, YIQ) describe sRGB-encoded values, as the
models were defined on gamma-corrected signals and as colour pickers show them; they are
decoded to linear light here. The CIE forms (xyY, TekHVC) are linear colorimetry already.
A wavelength or a black body is mapped into the sRGB gamut by adding the least white that
makes it displayable (its dominant wavelength is kept) and scaled so its brightest
channel is 1 (`cg4render.color.cie.desaturate_into_gamut`).
"""

from __future__ import annotations

import csv
import difflib
import functools
import math
import os
import re

import numpy as np

from cg4render.color import models

_HEX = re.compile(r"^#([0-9a-fA-F]{6}|[0-9a-fA-F]{3})$")

#: slack for device-model ranges (values that round-trip through text a hair outside [0, 1])
_RANGE_SLACK = 1e-9

KELVIN_RANGE = (500.0, 1e6)

MODEL_NAMES = ("hsv", "hls", "cmy", "cmyk", "yiq", "tekhvc", "xyY", "wavelength", "kelvin")


def _numbers(value, count: int, what: str) -> np.ndarray:
    """A list of `count` finite real numbers (not bools, not strings) as float64."""
    if not isinstance(value, (list, tuple)) or len(value) != count:
        raise ValueError(f"{what} needs a list of {count} numbers, got {value!r}")
    out = []
    for item in value:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise ValueError(f"{what} needs numbers, got {item!r}")
        if not math.isfinite(item):
            raise ValueError(f"{what} needs finite numbers, got {item!r}")
        out.append(float(item))
    return np.array(out, dtype=np.float64)


def _scalar(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} needs a finite number, got {value!r}")
    return float(value)


def _in_unit(values: np.ndarray, names: str, model: str) -> None:
    """Check that components (named by letters of `names`) lie in [0, 1]."""
    for name, v in zip(names, values):
        if not (-_RANGE_SLACK <= v <= 1.0 + _RANGE_SLACK):
            raise ValueError(f"{model}: {name} = {v:g} is outside [0, 1]")


def _encoded_to_linear(encoded: np.ndarray, model: str) -> np.ndarray:
    """sRGB-encoded RGB from a device model -> linear RGB, refusing out-of-gamut results."""
    if np.any(encoded < -_RANGE_SLACK) or np.any(encoded > 1.0 + _RANGE_SLACK):
        shown = ", ".join(f"{v:.4g}" for v in encoded)
        raise ValueError(f"{model} gives RGB ({shown}), outside the sRGB gamut [0, 1]")
    return models.srgb_decode(np.clip(encoded, 0.0, 1.0))


def _parse_hex(text: str) -> np.ndarray:
    match = _HEX.match(text.strip())
    if not match:
        raise ValueError(f"colour {text!r} is not #rrggbb or #rgb hex")
    digits = match.group(1)
    if len(digits) == 3:
        digits = "".join(c * 2 for c in digits)
    encoded = np.array([int(digits[k:k + 2], 16) for k in (0, 2, 4)], dtype=np.float64) / 255.0
    return models.srgb_decode(encoded)


_CSS_FILE = os.path.join(os.path.dirname(__file__), "data", "css_colors.csv")


@functools.lru_cache(maxsize=1)
def css_colors() -> dict:
    """The CSS Color 4 named colours shipped with the package: name -> "#rrggbb" (sRGB)."""
    with open(_CSS_FILE, newline="") as fh:
        rows = csv.reader(line for line in fh if not line.startswith("#"))
        next(rows)  # header
        return {name: hexcode for name, hexcode in rows}


def _parse_name(text: str) -> np.ndarray:
    """A CSS colour name (any case, spaces ignored) -> linear RGB."""
    key = text.strip().lower().replace(" ", "")
    names = css_colors()
    if key not in names:
        hint = difflib.get_close_matches(key, list(names), n=1)
        extra = f" (did you mean '{hint[0]}'?)" if hint else ""
        raise ValueError(f"colour {text!r} is not #rrggbb hex or a CSS colour name{extra}")
    return _parse_hex(names[key])


def _parse_model(name: str, value) -> np.ndarray:
    if name == "hsv":
        h, s, v = _numbers(value, 3, "hsv")
        _in_unit(np.array([s, v]), "SV", "hsv")
        return _encoded_to_linear(models.hsv_to_rgb([h, s, v]), "hsv")
    if name == "hls":
        h, light, s = _numbers(value, 3, "hls")
        _in_unit(np.array([light, s]), "LS", "hls")
        return _encoded_to_linear(models.hls_to_rgb([h, light, s]), "hls")
    if name == "cmy":
        cmy = _numbers(value, 3, "cmy")
        _in_unit(cmy, "CMY", "cmy")
        return _encoded_to_linear(models.cmy_to_rgb(cmy), "cmy")
    if name == "cmyk":
        cmyk = _numbers(value, 4, "cmyk")
        _in_unit(cmyk, "CMYK", "cmyk")
        return _encoded_to_linear(models.cmyk_to_rgb(cmyk), "cmyk")
    if name == "yiq":
        return _encoded_to_linear(models.yiq_to_rgb(_numbers(value, 3, "yiq")), "yiq")
    if name == "tekhvc":
        hvc = _numbers(value, 3, "tekhvc")
        if not 0.0 <= hvc[1] <= 100.0 or hvc[2] < 0:
            raise ValueError("tekhvc needs V in [0, 100] and C >= 0")
        return _linear_in_gamut(models.tekhvc_to_linear_rgb(hvc), "tekhvc")
    if name == "xyY":
        x, y, Y = _numbers(value, 3, "xyY")
        if Y == 0 and x >= 0 and y >= 0:
            return np.zeros(3)  # black, whatever its (undefined) chromaticity
        if y <= 0 or x < 0 or Y < 0 or x + y > 1:
            raise ValueError("xyY needs x >= 0, y > 0, x + y <= 1 and Y >= 0")
        return _linear_in_gamut(models.xyy_to_linear_rgb([x, y, Y]), "xyY")
    if name == "wavelength":
        from cg4render.color import cie  # loads the CIE table

        nm = _scalar(value, "wavelength")
        low, high = cie.load_cmfs()[0][[0, -1]]
        if not low <= nm <= high:
            raise ValueError(f"wavelength {nm:g} nm is outside {low:g}-{high:g} nm")
        return cie.wavelength_to_linear_rgb(nm)
    if name == "kelvin":
        from cg4render.color import cie  # loads the CIE table

        kelvin = _scalar(value, "kelvin")
        if not KELVIN_RANGE[0] <= kelvin <= KELVIN_RANGE[1]:
            raise ValueError(f"kelvin {kelvin:g} is outside {KELVIN_RANGE[0]:g}-{KELVIN_RANGE[1]:g} K")
        return cie.kelvin_to_linear_rgb(kelvin)
    raise ValueError(f"unknown colour model {name!r}; use one of {', '.join(MODEL_NAMES)}")


def _linear_in_gamut(rgb: np.ndarray, model: str) -> np.ndarray:
    """Linear RGB from a CIE model must be displayable (>= 0); tiny rounding is clipped."""
    if np.any(rgb < -1e-9):
        shown = ", ".join(f"{v:.4g}" for v in rgb)
        raise ValueError(f"{model} colour lies outside the sRGB gamut (linear RGB {shown})")
    return np.maximum(rgb, 0.0)


def parse_color(value) -> np.ndarray:
    """Any scene colour form -> linear RGB.

    Parameters
    ----------
    value : list of 3 numbers, str, or dict with one key
        See the module docstring for every form.

    Returns
    -------
    (3,) float64
        Linear RGB, every channel >= 0.

    Raises
    ------
    ValueError
        With a short one-line message, for anything malformed or out of range.
    """
    if isinstance(value, (list, tuple)):
        rgb = _numbers(value, 3, "an RGB colour")
        if np.any(rgb < 0):
            raise ValueError(f"RGB {list(value)!r} has a negative component")
        return rgb
    if isinstance(value, str):
        return _parse_hex(value) if value.strip().startswith("#") else _parse_name(value)
    if isinstance(value, dict):
        if len(value) != 1:
            raise ValueError(f"a colour mapping needs exactly one model key, got {sorted(map(str, value))}")
        (name, inner), = value.items()
        key = str(name)
        key = "xyY" if key.lower() == "xyy" else key.lower()
        return np.asarray(_parse_model(key, inner), dtype=np.float64)
    raise ValueError(f"cannot read {value!r} as a colour (use [r, g, b], \"#rrggbb\", a CSS "
                     "name or {model: values})")


def spectral_chromaticity(value) -> np.ndarray | None:
    """The xy of a `{wavelength: nm}` or `{kelvin: K}` colour as it is, before the gamut
    mapping of `parse_color` moves it into sRGB; None for every other form (its xy is its
    linear RGB's). Call it on a value `parse_color` accepts."""
    if not isinstance(value, dict) or len(value) != 1:
        return None
    (name, inner), = value.items()
    if str(name).lower() not in ("wavelength", "kelvin"):
        return None
    from cg4render.color import cie  # loads the CIE table

    if str(name).lower() == "wavelength":
        return np.asarray(cie.wavelength_to_xy(float(inner)), dtype=np.float64)
    return np.asarray(cie.blackbody_xy(float(inner)), dtype=np.float64)
