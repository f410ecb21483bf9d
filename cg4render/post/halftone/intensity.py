"""What a black-and-white halftone reproduces: linear luminance (light emitted), or its sRGB code value."""

from __future__ import annotations

import numpy as np

from cg4render.color.models import srgb_encode
from cg4render.errors import UserError

DOMAINS = ("linear", "srgb")

# Rec. 709 / sRGB primaries, D65: relative luminance Y = 0.2126 R + 0.7152 G + 0.0722 B
REC709_LUMA = np.array([0.2126, 0.7152, 0.0722])


def clamp_rgb(rgb) -> np.ndarray:
    """Linear RGB clamped to [0, 1], NaN -> 0, +Inf -> 1.

    Parameters
    ----------
    rgb : (h, w, 3) float

    Returns
    -------
    (h, w, 3) float64
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"expected an (h, w, 3) RGB image, got shape {rgb.shape}")
    # fmax/fmin ignore NaN: NaN -> 0, -Inf -> 0, +Inf -> 1, in two passes
    return np.fmin(np.fmax(rgb, 0.0), 1.0)


def intensity_of(rgb, domain: str = "linear") -> np.ndarray:
    """The intensity a black-and-white method halftones.

    Parameters
    ----------
    rgb : (h, w, 3) float
        Linear RGB (clamped here).
    domain : {"linear", "srgb"}
        "linear": relative luminance Y (light emitted). "srgb": Y sRGB-encoded.

    Returns
    -------
    (h, w) float64 in [0, 1]
    """
    if domain not in DOMAINS:
        raise UserError(f"unknown halftone domain {domain!r}; valid: {', '.join(DOMAINS)}")
    rgb = clamp_rgb(rgb)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    # Y = 0.2126 R + 0.7152 G + 0.0722 B, written around G so that a grey (R = G = B)
    # has Y equal to its value exactly (the three float weights do not sum to 1.0)
    y = g + REC709_LUMA[0] * (r - g) + REC709_LUMA[2] * (b - g)   # (h, w)
    y = np.clip(y, 0.0, 1.0)
    return srgb_encode(y, clamp=True) if domain == "srgb" else y
