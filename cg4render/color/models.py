"""Colour models as closed-form numpy maps over (..., 3) arrays: exact round trips, no gamut policing.

Every function takes and returns float64 arrays whose last axis holds the components
(3, or 4 for CMYK) and broadcasts over any leading shape; the sRGB transfer pair works
elementwise and keeps float32 as float32. Nothing is clipped: values a
little outside [0, 1] go through and come back (where the model can represent them), so
callers decide what to do with out-of-gamut colours.

Conventions
-----------
- RGB, CMY, CMYK, HSV, HLS, YIQ are device models: they relabel the numbers they are
  given and do not care whether those numbers are linear or sRGB-encoded. (The scene
  parser feeds them sRGB-encoded values; see `cg4render.color.parse`.)
- H is in degrees [0, 360); S, V, L in [0, 1] for colours inside the RGB cube.
- XYZ here is relative colorimetry: the sRGB white (1, 1, 1) has Y = 1.
"""

from __future__ import annotations

import numpy as np

# --------------------------------------------------------------------------------------
# tolerances and constants, in one place
# --------------------------------------------------------------------------------------

#: CIE 1931 chromaticities of the sRGB / ITU-R BT.709 primaries and of D65 (IEC 61966-2-1).
SRGB_PRIMARIES_XY = np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]])
D65_XY = np.array([0.3127, 0.3290])

#: sRGB transfer function constants (IEC 61966-2-1:1999): linear segment below
#: 0.0031308 with slope 12.92, then 1.055 L^(1/2.4) - 0.055.
_SRGB_LINEAR_LIMIT = 0.0031308
_SRGB_ENCODED_LIMIT = 12.92 * _SRGB_LINEAR_LIMIT  # decode on the same branch encode used

#: TekHVC constants of the X Window System colour management (Xcms, file HVC.c):
#: the "best red" u'v' that TekHVC measures hue from, the chroma scale, and the CIE
#: lightness constants as Xcms writes them.
TEKHVC_BEST_RED_UV = (0.7127, 0.4931)
TEKHVC_CHROMA_SCALE = 7.50725
_TEK_Y_LIMIT = 0.008856
_TEK_LINEAR_SLOPE = 903.29
_TEK_V_LIMIT = _TEK_Y_LIMIT * _TEK_LINEAR_SLOPE  # 7.99953624
#: u'v' distance from the white below which a colour counts as achromatic (H := 0);
#: rounding leaves about 1e-17 on an exact grey.
_ACHROMATIC_UV = 1e-12


def _as_components(values, n: int = 3) -> np.ndarray:
    """Return `values` as a float64 array whose last axis has length `n`."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ValueError(f"expected an array of shape (..., {n}), got {arr.shape}")
    return arr


def _split(arr: np.ndarray):
    return arr[..., 0], arr[..., 1], arr[..., 2]


def _safe_divide(num: np.ndarray, den: np.ndarray, fill: float = 0.0) -> np.ndarray:
    """num / den where den != 0, else `fill` (no warnings, no inf, no NaN)."""
    num, den = np.broadcast_arrays(np.asarray(num, np.float64), np.asarray(den, np.float64))
    out = np.full(num.shape, fill, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):  # e.g. S of max 1e-310, min -0.1
        np.divide(num, den, out=out, where=den != 0)
    return out


# --------------------------------------------------------------------------------------
# sRGB transfer function
# --------------------------------------------------------------------------------------

def _transfer_input(values, clamp: bool) -> np.ndarray:
    """`values` as float32 if they are float32, else float64; clipped to [0, 1] if `clamp`."""
    arr = np.asarray(values)
    arr = arr if arr.dtype == np.float32 else arr.astype(np.float64, copy=False)
    return np.clip(arr, 0.0, 1.0) if clamp else arr


def srgb_encode(linear, clamp: bool = False) -> np.ndarray:
    """Linear light -> sRGB-encoded values (IEC 61966-2-1 transfer function).

    Below 0 the curve is continued as an odd function, so values just outside [0, 1]
    round-trip (as extended-range sRGB does). With `clamp` the input is clipped to
    [0, 1] first: the curve an 8/16-bit image file stores.

    The arithmetic keeps the input's precision: float32 in, float32 computed and out
    (the image writer's bytes depend on it); anything else in float64.

    Parameters
    ----------
    linear : (...) float
    clamp : bool

    Returns
    -------
    (...) float32 or float64
    """
    lin = _transfer_input(linear, clamp)
    mag = np.abs(lin)
    # E = 12.92 L for L <= 0.0031308, else 1.055 L^(1/2.4) - 0.055; the power is taken
    # only where it is used (numpy's float32 power is 6x slower at 0, the background of
    # an image), elementwise, so the bits are those of the power over every value
    curve = ~(mag <= _SRGB_LINEAR_LIMIT)                    # NaN too, as np.where has it
    power = np.power(mag, 1.0 / 2.4, out=np.zeros_like(mag), where=curve)
    enc = np.where(curve, 1.055 * power - 0.055, 12.92 * mag)
    return np.copysign(enc, lin)


def srgb_decode(encoded, clamp: bool = False) -> np.ndarray:
    """sRGB-encoded values -> linear light (inverse of `srgb_encode`).

    The knee is 12.92 x 0.0031308 = 0.0404499 (the encoder's, so a value decodes on the
    branch that encoded it); the standard's rounded 0.04045 lies less than 1e-7 above,
    with no 8- or 16-bit code between the two. Precision and `clamp` as `srgb_encode`.

    Parameters
    ----------
    encoded : (...) float
    clamp : bool

    Returns
    -------
    (...) float32 or float64
    """
    enc = _transfer_input(encoded, clamp)
    mag = np.abs(enc)
    # L = E / 12.92 for E <= 12.92 * 0.0031308, else ((E + 0.055) / 1.055)^2.4
    lin = np.where(mag <= _SRGB_ENCODED_LIMIT, mag / 12.92, ((mag + 0.055) / 1.055) ** 2.4)
    return np.copysign(lin, enc)


# --------------------------------------------------------------------------------------
# linear sRGB <-> CIE XYZ <-> xyY
# --------------------------------------------------------------------------------------

def xy_to_xyz_unit(xy) -> np.ndarray:
    """Chromaticity -> XYZ with Y = 1 (X = x / y, Z = (1 - x - y) / y).

    Parameters
    ----------
    xy : (..., 2) float, y != 0
    """
    xy = np.asarray(xy, dtype=np.float64)
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([x / y, np.ones_like(x), (1.0 - x - y) / y], axis=-1)


def normalised_primary_matrix(primaries_xy, white_xy) -> np.ndarray:
    """The 3x3 matrix taking linear RGB to XYZ for given primaries and white (SMPTE RP 177).

    Columns are the primaries' XYZ scaled so that RGB = (1, 1, 1) gives the white with Y = 1.

    Parameters
    ----------
    primaries_xy : (3, 2) float
        Chromaticities of R, G, B.
    white_xy : (2,) float

    Returns
    -------
    (3, 3) float
        `xyz = M @ rgb`.
    """
    columns = xy_to_xyz_unit(primaries_xy).T  # (3, 3): one primary per column
    scale = np.linalg.solve(columns, xy_to_xyz_unit(white_xy))
    return columns * scale


#: linear sRGB -> XYZ (D65, white Y = 1): the matrix IEC 61966-2-1:1999 publishes, to
#: 4 decimals (as colour-science uses; `normalised_primary_matrix` of the primaries agrees
#: to 5e-5). The inverse is the exact matrix inverse, not the standard's separately rounded
#: one, so RGB -> XYZ -> RGB round-trips to 1e-15.
XYZ_FROM_SRGB = np.array([
    [0.4124, 0.3576, 0.1805],
    [0.2126, 0.7152, 0.0722],
    [0.0193, 0.1192, 0.9505],
])
SRGB_FROM_XYZ = np.linalg.inv(XYZ_FROM_SRGB)

#: The chromaticity the matrix gives RGB = (1, 1, 1): D65 as the 4-decimal matrix realises
#: it, (0.312716, 0.329002). RGB-derived colours are measured from this white, so a grey
#: is exactly achromatic.
SRGB_WHITE_XY = (XYZ_FROM_SRGB.sum(axis=1) / XYZ_FROM_SRGB.sum())[:2]


def linear_rgb_to_xyz(rgb) -> np.ndarray:
    """Linear sRGB -> CIE XYZ (D65 white, Y of white = 1).

    Parameters
    ----------
    rgb : (..., 3) float

    Returns
    -------
    (..., 3) float
    """
    return _as_components(rgb) @ XYZ_FROM_SRGB.T


def xyz_to_linear_rgb(xyz) -> np.ndarray:
    """CIE XYZ -> linear sRGB (inverse of `linear_rgb_to_xyz`).

    Parameters
    ----------
    xyz : (..., 3) float

    Returns
    -------
    (..., 3) float
    """
    return _as_components(xyz) @ SRGB_FROM_XYZ.T


def xyz_to_xyy(xyz, black_xy=(0.0, 0.0)) -> np.ndarray:
    """XYZ -> xyY: x = X / (X + Y + Z), y = Y / (X + Y + Z).

    Where X + Y + Z = 0 (black) the chromaticity is undefined; `black_xy` ((0, 0) by
    default, as colour-science 0.4 returns) is given with Y = 0.

    Parameters
    ----------
    xyz : (..., 3) float
    black_xy : (2,) float

    Returns
    -------
    (..., 3) float
    """
    xyz = _as_components(xyz)
    X, Y, Z = _split(xyz)
    total = X + Y + Z
    x = _safe_divide(X, total, fill=float(black_xy[0]))
    y = _safe_divide(Y, total, fill=float(black_xy[1]))
    return np.stack([x, y, Y], axis=-1)


def xyy_to_xyz(xyy) -> np.ndarray:
    """xyY -> XYZ: X = x Y / y, Z = (1 - x - y) Y / y; y = 0 gives black.

    Parameters
    ----------
    xyy : (..., 3) float

    Returns
    -------
    (..., 3) float
    """
    x, y, Y = _split(_as_components(xyy))
    X = _safe_divide(x * Y, y)
    Z = _safe_divide((1.0 - x - y) * Y, y)
    return np.stack([X, np.where(y == 0, 0.0, Y), Z], axis=-1)


def linear_rgb_to_xyy(rgb) -> np.ndarray:
    """Linear sRGB -> xyY. `rgb : (..., 3) float` -> `(..., 3) float`."""
    return xyz_to_xyy(linear_rgb_to_xyz(rgb))


def xyy_to_linear_rgb(xyy) -> np.ndarray:
    """xyY -> linear sRGB. `xyy : (..., 3) float` -> `(..., 3) float`."""
    return xyz_to_linear_rgb(xyy_to_xyz(xyy))


# --------------------------------------------------------------------------------------
# CMY and CMYK
# --------------------------------------------------------------------------------------

def rgb_to_cmy(rgb) -> np.ndarray:
    """RGB -> CMY, the subtractive complement: C = 1 - R, M = 1 - G, Y = 1 - B.

    Parameters
    ----------
    rgb : (..., 3) float

    Returns
    -------
    (..., 3) float
    """
    return 1.0 - _as_components(rgb)


def cmy_to_rgb(cmy) -> np.ndarray:
    """CMY -> RGB: R = 1 - C, G = 1 - M, B = 1 - Y. `(..., 3) float` -> `(..., 3) float`."""
    return 1.0 - _as_components(cmy)


def cmy_to_cmyk(cmy) -> np.ndarray:
    """CMY -> CMYK with full (100 %) undercolour removal.

    Black takes the grey component all three inks share, K = min(C, M, Y); the
    remaining inks are rescaled to the range left above the black:
    C' = (C - K) / (1 - K) (and M', Y' alike). At K = 1 (black) C' = M' = Y' = 0.
    This is the normalised form colour-science uses.

    Parameters
    ----------
    cmy : (..., 3) float

    Returns
    -------
    (..., 4) float
        C', M', Y', K.
    """
    cmy = _as_components(cmy)
    k = cmy.min(axis=-1)
    rest = _safe_divide(cmy - k[..., None], (1.0 - k)[..., None])
    return np.concatenate([rest, k[..., None]], axis=-1)


def cmyk_to_cmy(cmyk) -> np.ndarray:
    """CMYK -> CMY, undoing the undercolour removal: C = C' (1 - K) + K.

    Parameters
    ----------
    cmyk : (..., 4) float

    Returns
    -------
    (..., 3) float
    """
    cmyk = _as_components(cmyk, 4)
    k = cmyk[..., 3:4]
    return cmyk[..., :3] * (1.0 - k) + k


def rgb_to_cmyk(rgb) -> np.ndarray:
    """RGB -> CMYK (via CMY, full undercolour removal). `(..., 3)` -> `(..., 4)`."""
    return cmy_to_cmyk(rgb_to_cmy(rgb))


def cmyk_to_rgb(cmyk) -> np.ndarray:
    """CMYK -> RGB (via CMY). `(..., 4)` -> `(..., 3)`."""
    return cmy_to_rgb(cmyk_to_cmy(cmyk))


# --------------------------------------------------------------------------------------
# HSV and HLS (hexcone and double hexcone, Smith 1978; the formulas of Python's colorsys)
# --------------------------------------------------------------------------------------

def _hue_degrees(rgb: np.ndarray, maxc: np.ndarray, rangec: np.ndarray) -> np.ndarray:
    """Hexcone hue in degrees [0, 360), 0 where the colour is grey (colorsys order of ops)."""
    r, g, b = _split(rgb)
    rc = _safe_divide(maxc - r, rangec)
    gc = _safe_divide(maxc - g, rangec)
    bc = _safe_divide(maxc - b, rangec)
    # which sextant: red is largest, else green, else blue (colorsys's tie order)
    h6 = np.where(r == maxc, bc - gc, np.where(g == maxc, 2.0 + rc - bc, 4.0 + gc - rc))
    h = (h6 / 6.0) % 1.0
    return np.where(rangec == 0, 0.0, h * 360.0)


def rgb_to_hsv(rgb) -> np.ndarray:
    """RGB -> HSV (Smith's hexcone): V = max, S = (max - min) / max, H in degrees.

    Grey (max = min) has H = S = 0; max = 0 gives S = 0.

    Parameters
    ----------
    rgb : (..., 3) float

    Returns
    -------
    (..., 3) float
        H in [0, 360), S, V.
    """
    rgb = _as_components(rgb)
    maxc = rgb.max(axis=-1)
    rangec = maxc - rgb.min(axis=-1)
    s = _safe_divide(rangec, maxc)
    s = np.where(np.isfinite(s), s, 0.0)  # max ~ 1e-310 with min < 0: not representable
    return np.stack([_hue_degrees(rgb, maxc, rangec), s, maxc], axis=-1)


def hsv_to_rgb(hsv) -> np.ndarray:
    """HSV -> RGB (inverse hexcone). H in degrees, taken modulo 360 (so H = 360 is red).

    Parameters
    ----------
    hsv : (..., 3) float

    Returns
    -------
    (..., 3) float
    """
    h_deg, s, v = _split(_as_components(hsv))
    h6 = ((h_deg / 360.0) % 1.0) * 6.0
    sector = np.floor(h6)
    f = h6 - sector
    sector = sector.astype(np.int64) % 6
    p = v * (1.0 - s)
    q = v * (1.0 - s * f)
    t = v * (1.0 - s * (1.0 - f))
    # (r, g, b) per sextant 0..5: (v,t,p) (q,v,p) (p,v,t) (p,q,v) (t,p,v) (v,p,q)
    table = np.stack([
        np.stack([v, t, p], -1), np.stack([q, v, p], -1), np.stack([p, v, t], -1),
        np.stack([p, q, v], -1), np.stack([t, p, v], -1), np.stack([v, p, q], -1),
    ], axis=0)  # (6, ..., 3)
    return np.take_along_axis(table, sector[None, ..., None], axis=0)[0]


def rgb_to_hls(rgb) -> np.ndarray:
    """RGB -> HLS (Smith's double hexcone): L = (max + min) / 2, H in degrees.

    S = (max - min) / (max + min) for L <= 0.5, else (max - min) / (2 - max - min);
    grey has H = S = 0.

    Parameters
    ----------
    rgb : (..., 3) float

    Returns
    -------
    (..., 3) float
        H in [0, 360), L, S.
    """
    rgb = _as_components(rgb)
    maxc = rgb.max(axis=-1)
    minc = rgb.min(axis=-1)
    sumc = maxc + minc
    rangec = maxc - minc
    light = sumc / 2.0
    s = np.where(light <= 0.5, _safe_divide(rangec, sumc), _safe_divide(rangec, 2.0 - maxc - minc))
    s = np.where((rangec == 0) | ~np.isfinite(s), 0.0, s)
    return np.stack([_hue_degrees(rgb, maxc, rangec), light, s], axis=-1)


def _hls_channel(m1, m2, hue):
    """One channel of the double hexcone; hue as a fraction of a turn (colorsys `_v`)."""
    hue = hue % 1.0
    rising = m1 + (m2 - m1) * hue * 6.0
    falling = m1 + (m2 - m1) * (2.0 / 3.0 - hue) * 6.0
    return np.where(hue < 1.0 / 6.0, rising,
                    np.where(hue < 0.5, m2, np.where(hue < 2.0 / 3.0, falling, m1)))


def hls_to_rgb(hls) -> np.ndarray:
    """HLS -> RGB (inverse double hexcone). H in degrees, modulo 360.

    Parameters
    ----------
    hls : (..., 3) float

    Returns
    -------
    (..., 3) float
    """
    h_deg, light, s = _split(_as_components(hls))
    h = h_deg / 360.0
    # m2 = L (1 + S) for L <= 0.5, else L + S - L S; m1 = 2 L - m2
    m2 = np.where(light <= 0.5, light * (1.0 + s), light + s - light * s)
    m1 = 2.0 * light - m2
    rgb = np.stack([_hls_channel(m1, m2, h + 1.0 / 3.0), _hls_channel(m1, m2, h),
                    _hls_channel(m1, m2, h - 1.0 / 3.0)], axis=-1)
    return np.where((s == 0)[..., None], light[..., None], rgb)


# --------------------------------------------------------------------------------------
# YIQ (NTSC)
# --------------------------------------------------------------------------------------
# The FCC's 1953 NTSC colour standard (47 CFR 73.682(a)(20)) defines, on gamma-corrected
# signals: Y = 0.30 R + 0.59 G + 0.11 B, I = 0.74 (R - Y) - 0.27 (B - Y),
# Q = 0.48 (R - Y) + 0.41 (B - Y). These are the coefficients of Python's colorsys.

_LUMA = np.array([0.30, 0.59, 0.11])
_R_MINUS_Y = np.array([1.0, 0.0, 0.0]) - _LUMA
_B_MINUS_Y = np.array([0.0, 0.0, 1.0]) - _LUMA
YIQ_FROM_RGB = np.stack([_LUMA, 0.74 * _R_MINUS_Y - 0.27 * _B_MINUS_Y,
                         0.48 * _R_MINUS_Y + 0.41 * _B_MINUS_Y])
RGB_FROM_YIQ = np.linalg.inv(YIQ_FROM_RGB)


def rgb_to_yiq(rgb) -> np.ndarray:
    """RGB -> YIQ (NTSC 1953, the FCC matrix above, as colorsys).

    Parameters
    ----------
    rgb : (..., 3) float

    Returns
    -------
    (..., 3) float
        Y in [0, 1], I in about [-0.60, 0.60], Q in about [-0.52, 0.52] for RGB in [0, 1].
    """
    r, g, b = _split(_as_components(rgb))
    y = 0.30 * r + 0.59 * g + 0.11 * b
    i = 0.74 * (r - y) - 0.27 * (b - y)
    q = 0.48 * (r - y) + 0.41 * (b - y)
    return np.stack([y, i, q], axis=-1)


def yiq_to_rgb(yiq) -> np.ndarray:
    """YIQ -> RGB, the exact inverse matrix. Unlike colorsys this does not clip to [0, 1].

    Parameters
    ----------
    yiq : (..., 3) float

    Returns
    -------
    (..., 3) float
    """
    return _as_components(yiq) @ RGB_FROM_YIQ.T


# --------------------------------------------------------------------------------------
# TekHVC (Tektronix HVC)
# --------------------------------------------------------------------------------------
# Taylor, Murch & McManus, "TekHVC: a uniform perceptual color system for display users",
# Proc. SID 30(1), 1989; as implemented in the X Window System's Xcms (Xlib, chapter
# "Color Management Functions", TekHVC colour space; source file HVC.c). From CIE u'v'Y
# relative to a white point (u'n, v'n):
#   V = 116 Y^(1/3) - 16            (Y >= 0.008856),  V = 903.29 Y  (below)
#   C = 7.50725 V sqrt((u' - u'n)^2 + (v' - v'n)^2)
#   H = atan2(v' - v'n, u' - u'n) - atan2(v_BR - v'n, u_BR - u'n)   (degrees, mod 360)
# with "best red" (u_BR, v_BR) = (0.7127, 0.4931), so H = 0 is that red for every white.


def xyz_to_uv(xyz) -> np.ndarray:
    """XYZ -> CIE 1976 UCS u'v': u' = 4X / (X + 15Y + 3Z), v' = 9Y / (X + 15Y + 3Z).

    Parameters
    ----------
    xyz : (..., 3) float

    Returns
    -------
    (..., 2) float
        0 where X + 15Y + 3Z = 0.
    """
    X, Y, Z = _split(_as_components(xyz))
    den = X + 15.0 * Y + 3.0 * Z
    return np.stack([_safe_divide(4.0 * X, den), _safe_divide(9.0 * Y, den)], axis=-1)


def _tek_white(white_xy):
    white_uv = xyz_to_uv(xy_to_xyz_unit(white_xy))
    theta = np.degrees(np.arctan2(TEKHVC_BEST_RED_UV[1] - white_uv[1],
                                  TEKHVC_BEST_RED_UV[0] - white_uv[0]))
    return white_uv, theta


def xyz_to_tekhvc(xyz, white_xy=D65_XY) -> np.ndarray:
    """XYZ (white Y = 1) -> TekHVC (H degrees [0, 360), V 0..100, C).

    Achromatic colours (u'v' at the white) get H = 0 and C = 0. XYZ = 0 is black (V = 0).

    Parameters
    ----------
    xyz : (..., 3) float
    white_xy : (2,) float
        The white point; D65 for sRGB.

    Returns
    -------
    (..., 3) float
    """
    xyz = _as_components(xyz)
    white_uv, theta = _tek_white(white_xy)
    Y = xyz[..., 1]
    den = xyz[..., 0] + 15.0 * Y + 3.0 * xyz[..., 2]
    uv = np.where((den == 0)[..., None], white_uv, xyz_to_uv(xyz))
    du = uv[..., 0] - white_uv[0]
    dv = uv[..., 1] - white_uv[1]
    value = np.where(Y < _TEK_Y_LIMIT, _TEK_LINEAR_SLOPE * Y, 116.0 * np.cbrt(Y) - 16.0)
    chroma = TEKHVC_CHROMA_SCALE * value * np.hypot(du, dv)
    grey = np.hypot(du, dv) < _ACHROMATIC_UV
    hue = np.where(grey, 0.0, (np.degrees(np.arctan2(dv, du)) - theta) % 360.0)
    return np.stack([hue, value, chroma], axis=-1)


def tekhvc_to_xyz(hvc, white_xy=D65_XY) -> np.ndarray:
    """TekHVC -> XYZ (inverse of `xyz_to_tekhvc`); V = 0 is black.

    Parameters
    ----------
    hvc : (..., 3) float
    white_xy : (2,) float

    Returns
    -------
    (..., 3) float
    """
    hue, value, chroma = _split(_as_components(hvc))
    white_uv, theta = _tek_white(white_xy)
    Y = np.where(value < _TEK_V_LIMIT, value / _TEK_LINEAR_SLOPE, ((value + 16.0) / 116.0) ** 3)
    radius = _safe_divide(chroma, TEKHVC_CHROMA_SCALE * value)
    angle = np.radians(hue + theta)
    u = white_uv[0] + radius * np.cos(angle)
    v = white_uv[1] + radius * np.sin(angle)
    # u'v'Y -> XYZ: X = 9 u' Y / (4 v'), Z = (12 - 3 u' - 20 v') Y / (4 v')
    X = _safe_divide(9.0 * u * Y, 4.0 * v)
    Z = _safe_divide((12.0 - 3.0 * u - 20.0 * v) * Y, 4.0 * v)
    return np.stack([X, Y, Z], axis=-1)


def linear_rgb_to_tekhvc(rgb) -> np.ndarray:
    """Linear sRGB -> TekHVC, white = the sRGB white `SRGB_WHITE_XY`. `(..., 3)` -> `(..., 3)`."""
    return xyz_to_tekhvc(linear_rgb_to_xyz(rgb), SRGB_WHITE_XY)


def tekhvc_to_linear_rgb(hvc) -> np.ndarray:
    """TekHVC (white `SRGB_WHITE_XY`) -> linear sRGB. `(..., 3)` -> `(..., 3)`."""
    return xyz_to_linear_rgb(tekhvc_to_xyz(hvc, SRGB_WHITE_XY))
