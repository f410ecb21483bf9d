"""Colour models, CIE 1931 colorimetry and scene colour parsing; the CIE table loads on first use.

Importing this package costs numpy only: the CIE module is imported the first time one
of its names is used, and its colour-matching functions are read from the package data
the first time a CIE function needs them, never for a plain [r, g, b].
"""

from cg4render.color.models import (  # noqa: F401
    D65_XY,
    RGB_FROM_YIQ,
    SRGB_FROM_XYZ,
    SRGB_PRIMARIES_XY,
    SRGB_WHITE_XY,
    XYZ_FROM_SRGB,
    YIQ_FROM_RGB,
    cmy_to_cmyk,
    cmy_to_rgb,
    cmyk_to_cmy,
    cmyk_to_rgb,
    hls_to_rgb,
    hsv_to_rgb,
    linear_rgb_to_tekhvc,
    linear_rgb_to_xyy,
    linear_rgb_to_xyz,
    normalised_primary_matrix,
    rgb_to_cmy,
    rgb_to_cmyk,
    rgb_to_hls,
    rgb_to_hsv,
    rgb_to_yiq,
    srgb_decode,
    srgb_encode,
    tekhvc_to_linear_rgb,
    tekhvc_to_xyz,
    xy_to_xyz_unit,
    xyy_to_linear_rgb,
    xyy_to_xyz,
    xyz_to_linear_rgb,
    xyz_to_tekhvc,
    xyz_to_uv,
    xyz_to_xyy,
    yiq_to_rgb,
)
from cg4render.color.parse import parse_color  # noqa: F401

# CIE colorimetry is imported on first use of one of its names (PEP 562): a render
# needs the colour models and the parser only
CIE_NAMES = (
    "LOCUS_RANGE",
    "WHITE_POINTS",
    "DominantWavelength",
    "blackbody_xy",
    "blackbody_xyz",
    "complementary_color",
    "complementary_wavelength",
    "desaturate_into_gamut",
    "dominant_wavelength",
    "excitation_purity",
    "format_wavelength",
    "inside_gamut",
    "kelvin_to_linear_rgb",
    "load_cmfs",
    "planck_spectrum",
    "purple_line",
    "spectral_locus",
    "spectrum_to_xy",
    "spectrum_to_xyz",
    "wavelength_to_linear_rgb",
    "wavelength_to_xy",
    "wavelength_to_xyz",
)


def __getattr__(name):
    if name in CIE_NAMES:
        from cg4render.color import cie

        return getattr(cie, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
