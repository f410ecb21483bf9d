"""CIE 1931 colorimetry on the shipped 1 nm table: exact ray/boundary geometry, O(points x 421) per call.

The colour-matching functions are read from package data on first use (one small CSV,
kept for the life of the process). Between table rows everything is linear: the XYZ of a
wavelength is the linear interpolation of the two neighbouring rows, and the spectral
locus is the polygon through the tabulated chromaticities from 360 to 780 nm (the
visible range colour-science also uses; 780-830 nm adds nothing visible, the chromaticity
there moves by 2e-8), closed by the purple line from 780 nm back to 360 nm. Dominant
wavelength, complementary wavelength and excitation purity are found by intersecting the
ray from the white point with that closed polygon, so they are continuous in the colour
(colour-science rounds to the nearest tabulated wavelength).
"""

from __future__ import annotations

import functools
import os
from typing import NamedTuple

import numpy as np

from cg4render.color.models import (
    D65_XY,
    _as_components,
    xyz_to_linear_rgb,
    xyz_to_xyy,
)

#: White points (CIE 1931 2 degree chromaticities, CIE 015:2018 table T.3).
WHITE_POINTS = {
    "D65": np.array([0.3127, 0.3290]),
    "C": np.array([0.31006, 0.31616]),
    "E": np.array([1.0 / 3.0, 1.0 / 3.0]),
}

#: Second radiation constant used by the CIE for Planckian radiators (c2 = 1.4388e-2 m K,
#: the ITS-90 value of CIE 015:2018; colour-science uses the same).
PLANCK_C2 = 1.4388e-2

#: A colour closer than this (in xy) to the white point has no dominant wavelength.
ACHROMATIC_XY = 1e-9

#: Wavelength range of the spectral locus and the ends of the purple line (nm).
LOCUS_RANGE = (360.0, 780.0)

#: In the 1 nm table every row from 699 nm to 780 nm has one chromaticity (to 1e-7): the
#: locus ends in a point. A ray that meets the purple line within this xy distance of that
#: end (the length of the 698-699 nm segment, 2.3e-5) meets the locus's red end, rounding
#: aside; its wavelength continues the locus's (698 nm at the far edge, 699 nm at the end).
RED_END_XY = 2.5e-5

#: Excitation purity below which `cg4render color` calls a colour achromatic: xy within
#: about 2e-4 of the white, well inside a just-noticeable difference (MacAdam ellipses are
#: 1e-3 across near the white), and above the 6e-5 by which the sRGB white (1, 1, 1) and
#: the rounded D65 chromaticity (0.3127, 0.3290) differ.
ACHROMATIC_PURITY = 1e-3

#: Slack on the segment parameter, so a ray through a table vertex is never lost.
_VERTEX_SLACK = 1e-12

#: Rows per block when intersecting rays with the 421 boundary segments (bounds memory).
_RAY_BLOCK = 2048

_DATA_FILE = os.path.join(os.path.dirname(__file__), "data", "cie1931_2deg_cmf_1nm.csv")


@functools.lru_cache(maxsize=1)
def load_cmfs() -> tuple[np.ndarray, np.ndarray]:
    """The CIE 1931 2 degree colour-matching functions shipped with the package.

    Returns
    -------
    wavelengths : (471,) float
        360 ... 830 nm, 1 nm apart.
    cmfs : (471, 3) float
        x_bar, y_bar, z_bar per wavelength (read-only).
    """
    table = np.loadtxt(_DATA_FILE, delimiter=",", comments="#", skiprows=8)
    wavelengths, cmfs = table[:, 0].copy(), table[:, 1:].copy()
    if not np.all(np.diff(wavelengths) == 1.0):
        raise RuntimeError(f"{_DATA_FILE}: wavelengths must be 1 nm apart")
    wavelengths.flags.writeable = False
    cmfs.flags.writeable = False
    return wavelengths, cmfs


# --------------------------------------------------------------------------------------
# spectra and wavelengths -> XYZ, xy
# --------------------------------------------------------------------------------------

def wavelength_to_xyz(wavelength) -> np.ndarray:
    """Tristimulus values of a unit monochromatic light (CMFs interpolated linearly).

    Parameters
    ----------
    wavelength : (...) float
        nm, within 360 ... 830.

    Returns
    -------
    (..., 3) float
    """
    wl_table, cmfs = load_cmfs()
    wl = np.asarray(wavelength, dtype=np.float64)
    if np.any(~np.isfinite(wl)) or np.any(wl < wl_table[0]) or np.any(wl > wl_table[-1]):
        raise ValueError(f"wavelength must be within {wl_table[0]:g}-{wl_table[-1]:g} nm")
    return np.stack([np.interp(wl, wl_table, cmfs[:, k]) for k in range(3)], axis=-1)


def wavelength_to_xy(wavelength) -> np.ndarray:
    """Chromaticity (x, y) of a monochromatic light. `(...)` nm -> `(..., 2)`."""
    return xyz_to_xyy(wavelength_to_xyz(wavelength))[..., :2]


def spectrum_to_xyz(wavelengths, values) -> np.ndarray:
    """XYZ of a spectral power distribution: sum over 1 nm of S(lambda) * cmf(lambda).

    The spectrum is resampled linearly onto the table's 1 nm grid and taken as 0 outside
    the wavelengths it gives (rectangle rule, delta lambda = 1 nm, no normalising k).

    Parameters
    ----------
    wavelengths : (n,) float
        Increasing, nm.
    values : (..., n) float
        One or more spectra over those wavelengths.

    Returns
    -------
    (..., 3) float
    """
    wl_table, cmfs = load_cmfs()
    wl = np.asarray(wavelengths, dtype=np.float64)
    spd = np.asarray(values, dtype=np.float64)
    if wl.ndim != 1 or spd.shape[-1] != wl.shape[0] or wl.shape[0] < 2:
        raise ValueError("spectrum: values (..., n) must match n >= 2 wavelengths")
    if np.any(np.diff(wl) <= 0):
        raise ValueError("spectrum: wavelengths must increase")
    inside = (wl_table >= wl[0]) & (wl_table <= wl[-1])
    flat = spd.reshape(-1, wl.shape[0])
    # linear interpolation weights from the spectrum's samples to the table grid, shared
    # by every spectrum: right neighbour index (471,), weight of the right sample (471,)
    right = np.clip(np.searchsorted(wl, wl_table, side="right"), 1, wl.shape[0] - 1)
    frac = np.clip((wl_table - wl[right - 1]) / (wl[right] - wl[right - 1]), 0.0, 1.0)
    # (spectra, 471) samples on the table grid, 0 outside the given range
    resampled = (flat[:, right - 1] * (1.0 - frac) + flat[:, right] * frac) * inside
    return (resampled @ cmfs).reshape(spd.shape[:-1] + (3,))


def spectrum_to_xy(wavelengths, values) -> np.ndarray:
    """Chromaticity of a spectrum. See `spectrum_to_xyz`. Returns `(..., 2)`."""
    return xyz_to_xyy(spectrum_to_xyz(wavelengths, values))[..., :2]


def planck_spectrum(wavelength_nm, kelvin) -> np.ndarray:
    """Relative spectral radiance of a black body (Planck): lambda^-5 / (exp(c2 / lambda T) - 1).

    Parameters
    ----------
    wavelength_nm : (n,) float
    kelvin : float

    Returns
    -------
    (n,) float
        Scaled so its maximum over the given wavelengths is 1.
    """
    lam = np.asarray(wavelength_nm, dtype=np.float64) * 1e-9
    radiance = lam ** -5.0 / np.expm1(PLANCK_C2 / (lam * float(kelvin)))
    return radiance / radiance.max()


def blackbody_xyz(kelvin: float) -> np.ndarray:
    """XYZ of a black body at `kelvin`, scaled to Y = 1. Returns `(3,)`."""
    wl_table, _ = load_cmfs()
    xyz = spectrum_to_xyz(wl_table, planck_spectrum(wl_table, kelvin))
    return xyz / xyz[1]


def blackbody_xy(kelvin: float) -> np.ndarray:
    """Chromaticity of a black body (the Planckian locus). Returns `(2,)`."""
    return xyz_to_xyy(blackbody_xyz(kelvin))[:2]


# --------------------------------------------------------------------------------------
# the boundary of the chromaticity diagram
# --------------------------------------------------------------------------------------

def spectral_locus(start: float = LOCUS_RANGE[0], stop: float = LOCUS_RANGE[1]
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The spectral locus: chromaticities of the tabulated wavelengths in [start, stop].

    Returns
    -------
    wavelengths : (m,) float
    xy : (m, 2) float
    """
    wl_table, cmfs = load_cmfs()
    keep = (wl_table >= start) & (wl_table <= stop)
    return wl_table[keep], xyz_to_xyy(cmfs[keep])[:, :2]


def purple_line() -> np.ndarray:
    """The line of purples: the segment joining the two ends of the locus (360 and 780 nm).

    Returns
    -------
    (2, 2) float
        xy of the blue end, then the red end.
    """
    _, xy = spectral_locus()
    return np.stack([xy[0], xy[-1]])


def _boundary_segments():
    """Closed horseshoe as segments.

    Returns
    -------
    starts, ends : (m, 2) float
        xy of each segment's ends; the last segment is the purple line (780 -> 360 nm).
    seg_wl : (m,) float
        Wavelength at each segment's start; NaN for the purple line.
    sum_start, sum_end : (m,) float
        X + Y + Z of the table rows at the segment's ends (to undo the xy projection).
    """
    wl_table, cmfs = load_cmfs()
    keep = (wl_table >= LOCUS_RANGE[0]) & (wl_table <= LOCUS_RANGE[1])
    wl, xyz = wl_table[keep], cmfs[keep]
    xy = xyz_to_xyy(xyz)[:, :2]
    total = xyz.sum(axis=1)
    seg_wl = wl.copy()
    seg_wl[-1] = np.nan
    return xy, np.roll(xy, -1, axis=0), seg_wl, total, np.roll(total, -1)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the 2-D cross product u x v over the last axis."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _ray_hits_boundary(origin_xy: np.ndarray, direction: np.ndarray):
    """First crossing of rays origin + t d (t > 0) with the closed horseshoe.

    Parameters
    ----------
    origin_xy : (2,) float
    direction : (n, 2) float

    Returns
    -------
    t : (n,) float
        Ray parameter of the nearest crossing (inf where none).
    wavelength : (n,) float
        Fractional wavelength of the crossing; NaN on the purple line or where none.
    on_purple : (n,) bool
    """
    starts, ends, seg_wl, sum_start, sum_end = _boundary_segments()
    edges = ends - starts  # (m, 2)
    n = direction.shape[0]
    t_best = np.full(n, np.inf)
    wl_best = np.full(n, np.nan)
    purple_best = np.zeros(n, dtype=bool)
    rel = starts - origin_xy  # (m, 2) segment starts seen from the origin
    for lo in range(0, n, _RAY_BLOCK):
        d = direction[lo:lo + _RAY_BLOCK, None, :]  # (b, 1, 2)
        # solve origin + t d = start + s edge:  t = (rel x edge) / (d x edge), s = (rel x d) / (d x edge)
        denom = _cross(d, edges[None])  # (b, m)
        safe = np.where(denom == 0, 1.0, denom)
        t = _cross(rel[None], edges[None]) / safe
        s = _cross(rel[None], d) / safe
        # a ray through a table vertex meets two segments at s = 1 and s = 0; rounding can
        # push both just outside, so accept a hair beyond each end
        valid = (denom != 0) & (t > 0) & (s >= -_VERTEX_SLACK) & (s <= 1 + _VERTEX_SLACK)
        t = np.where(valid, t, np.inf)
        j = np.argmin(t, axis=1)  # (b,) nearest crossing
        rows = np.arange(j.shape[0])
        t_best[lo:lo + _RAY_BLOCK] = t[rows, j]
        s_j = np.clip(s[rows, j], 0.0, 1.0)
        hit = np.isfinite(t[rows, j])
        # the chord point at xy fraction s mixes the two rows' XYZ in the ratio a : 1 - a,
        # a = s S0 / (s S0 + (1 - s) S1) with S = X + Y + Z; the CMFs are interpolated
        # linearly, so the wavelength is the start + a (1 nm per segment)
        s0, s1 = sum_start[j], sum_end[j]
        den = s_j * s0 + (1.0 - s_j) * s1
        alpha = np.divide(s_j * s0, den, out=np.zeros_like(s_j), where=den > 0)
        wl_hit = seg_wl[j] + alpha
        # the purple line runs 780 -> 360 nm; at its very ends the crossing is on the locus
        purple = hit & np.isnan(seg_wl[j])
        wl_hit = np.where(purple & (s_j <= _VERTEX_SLACK), LOCUS_RANGE[1], wl_hit)
        wl_hit = np.where(purple & (s_j >= 1.0 - _VERTEX_SLACK), LOCUS_RANGE[0], wl_hit)
        purple &= (s_j > _VERTEX_SLACK) & (s_j < 1.0 - _VERTEX_SLACK)
        wl_best[lo:lo + _RAY_BLOCK] = np.where(hit, wl_hit, np.nan)
        purple_best[lo:lo + _RAY_BLOCK] = purple
    return t_best, wl_best, purple_best


class DominantWavelength(NamedTuple):
    """Where the line from the white point through a colour meets the diagram's boundary.

    wavelength : (...) float
        Dominant wavelength in nm; for a purple colour (the line meets the purple line)
        the complementary wavelength, written with a "c" ("495.2c nm", CIE convention)
        and returned negative here (colour-science's convention). NaN at the white point.
    purity : (...) float
        Excitation purity: |colour - white| / |boundary point - white| (0 at the white,
        1 on the locus or the purple line).
    xy_boundary : (..., 2) float
        The boundary point in the direction of the colour (locus or purple line).
    xy_wavelength : (..., 2) float
        The locus point of |wavelength| (on the opposite side for purple colours).
    """

    wavelength: np.ndarray
    purity: np.ndarray
    xy_boundary: np.ndarray
    xy_wavelength: np.ndarray


def _as_white(white_xy) -> np.ndarray:
    if isinstance(white_xy, str):
        try:
            return WHITE_POINTS[white_xy]
        except KeyError:
            raise ValueError(f"unknown white point {white_xy!r}; known: "
                             f"{', '.join(WHITE_POINTS)}") from None
    return np.asarray(white_xy, dtype=np.float64).reshape(2)


def dominant_wavelength(xy, white_xy=D65_XY) -> DominantWavelength:
    """Dominant (or, for purples, complementary) wavelength and excitation purity.

    Parameters
    ----------
    xy : (..., 2) float
        Chromaticities of the colours.
    white_xy : (2,) float or str
        The white point: xy, or "D65", "C", "E".

    Returns
    -------
    DominantWavelength
        Arrays of shape (...) and (..., 2).
    """
    white = _as_white(white_xy)
    xy = np.asarray(xy, dtype=np.float64)
    if xy.shape[-1:] != (2,):
        raise ValueError(f"expected xy of shape (..., 2), got {xy.shape}")
    flat = xy.reshape(-1, 2)
    d = flat - white  # (n, 2)
    dist = np.hypot(d[:, 0], d[:, 1])
    grey = dist < ACHROMATIC_XY
    d = np.where(grey[:, None], [1.0, 0.0], d)  # any direction; results masked below

    t_fwd, wl_fwd, purple = _ray_hits_boundary(white, d)
    t_back, wl_back, _ = _ray_hits_boundary(white, -d)
    xy_boundary = white + t_fwd[:, None] * d
    # purple colours: report the complementary wavelength, negated
    wavelength = np.where(purple, -wl_back, wl_fwd)
    xy_wavelength = np.where(purple[:, None], white - t_back[:, None] * d, xy_boundary)
    purity = 1.0 / t_fwd  # |xy - white| = 1 * |d|, boundary at t_fwd * |d|

    # a purple-line hit at the locus's red end is a locus hit (RED_END_XY)
    from_red_end = np.hypot(*np.moveaxis(xy_boundary - purple_line()[1], -1, 0))
    red_end = purple & (from_red_end <= RED_END_XY)
    wavelength = np.where(red_end, _red_end_wavelength(from_red_end), wavelength)
    xy_wavelength = np.where(red_end[:, None], xy_boundary, xy_wavelength)

    wavelength = np.where(grey, np.nan, wavelength)
    purity = np.where(grey, 0.0, purity)
    xy_boundary = np.where(grey[:, None], white, xy_boundary)
    xy_wavelength = np.where(grey[:, None], white, xy_wavelength)
    lead = xy.shape[:-1]
    return DominantWavelength(wavelength.reshape(lead), purity.reshape(lead),
                              xy_boundary.reshape(lead + (2,)),
                              xy_wavelength.reshape(lead + (2,)))


def _red_end_wavelength(distance: np.ndarray) -> np.ndarray:
    """Wavelength at which the locus comes within `distance` (xy) of its red end, 600-699 nm."""
    wl = np.arange(600.0, 700.0)
    from_end = np.hypot(*np.moveaxis(wavelength_to_xy(wl) - purple_line()[1], -1, 0))
    return np.interp(distance, from_end[::-1], wl[::-1])  # from_end falls with wl


def complementary_wavelength(xy, white_xy=D65_XY) -> DominantWavelength:
    """Complementary wavelength: where the line from the colour through the white meets the locus.

    Same conventions as `dominant_wavelength`, mirrored: where the opposite ray meets the
    purple line (green colours) there is no complementary wavelength, and the dominant
    wavelength is returned negative instead (as colour-science does). `purity` is the
    colour's own excitation purity.

    Parameters
    ----------
    xy : (..., 2) float
    white_xy : (2,) float or str

    Returns
    -------
    DominantWavelength
    """
    white = _as_white(white_xy)
    xy = np.asarray(xy, dtype=np.float64)
    mirrored = dominant_wavelength(2.0 * white - xy, white)
    own = dominant_wavelength(xy, white)
    return DominantWavelength(mirrored.wavelength, own.purity, mirrored.xy_boundary,
                              mirrored.xy_wavelength)


def excitation_purity(xy, white_xy=D65_XY) -> np.ndarray:
    """Excitation purity of colours. `xy : (..., 2)` -> `(...)`. See `dominant_wavelength`."""
    return dominant_wavelength(xy, white_xy).purity


def format_wavelength(wavelength: float, digits: int = 1) -> str:
    """Text for a signed wavelength: 575.3 -> "575.3 nm", -495.2 -> "495.2c nm"."""
    if not np.isfinite(wavelength):
        return "none (achromatic)"
    if wavelength < 0:
        return f"{-wavelength:.{digits}f}c nm"
    return f"{wavelength:.{digits}f} nm"


# --------------------------------------------------------------------------------------
# gamuts and complementary colours
# --------------------------------------------------------------------------------------

def inside_gamut(xy, polygon_xy, tolerance: float = 1e-12) -> np.ndarray:
    """Whether chromaticities lie inside (or on) the gamut polygon given by its corners.

    A triangle of primaries is the usual gamut; any simple polygon (a printer's hexagon)
    works: the crossing-number rule, with points within `tolerance` of an edge inside.

    Parameters
    ----------
    xy : (..., 2) float
    polygon_xy : (k, 2) float
        Corners in order (either orientation), k >= 3.

    Returns
    -------
    (...) bool
    """
    poly = np.asarray(polygon_xy, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
        raise ValueError("a gamut needs at least 3 corners (k, 2)")
    pts = np.asarray(xy, dtype=np.float64)
    flat = pts.reshape(-1, 1, 2)  # (n, 1, 2)
    a = poly[None]  # (1, k, 2)
    b = np.roll(poly, -1, axis=0)[None]
    # crossing number: edges that straddle the point's y and cross to its right
    straddle = (a[..., 1] > flat[..., 1]) != (b[..., 1] > flat[..., 1])
    dy = np.where(b[..., 1] == a[..., 1], 1.0, b[..., 1] - a[..., 1])
    x_cross = a[..., 0] + (flat[..., 1] - a[..., 1]) * (b[..., 0] - a[..., 0]) / dy
    crossings = np.count_nonzero(straddle & (x_cross > flat[..., 0]), axis=1)
    # distance to each edge, so points on the boundary count as inside
    edge = b - a
    length2 = np.maximum((edge ** 2).sum(-1), 1e-300)
    u = np.clip(((flat - a) * edge).sum(-1) / length2, 0.0, 1.0)
    near = np.hypot(*np.moveaxis(a + u[..., None] * edge - flat, -1, 0)).min(axis=1) <= tolerance
    return ((crossings % 2 == 1) | near).reshape(pts.shape[:-1])


def white_linear_rgb(white_xy) -> np.ndarray:
    """Linear sRGB of a white point at Y = 1 (D65 is (1, 1, 1) up to the matrix's rounding)."""
    white = _as_white(white_xy)
    return xyz_to_linear_rgb(np.array([white[0] / white[1], 1.0,
                                       (1.0 - white[0] - white[1]) / white[1]]))


def complementary_color(rgb, white_xy="D65") -> np.ndarray:
    """The complementary colour of linear RGB colours through a white point.

    Two lights are complementary when their additive mixture matches the white. The
    complement is c' = k W - c, with W the white's linear RGB and k = max(c / W) the
    smallest factor that leaves c' non-negative, so c' lies on the gamut surface,
    c + c' = k W is white, and c' sits on the far side of the white in the diagram.
    With D65 this is max(c) - c: red <-> cyan, green <-> magenta, blue <-> yellow.

    Parameters
    ----------
    rgb : (..., 3) float
        Linear RGB.
    white_xy : (2,) float or str
        "D65" (default), "C", "E" or an xy pair.

    Returns
    -------
    (..., 3) float
    """
    rgb = _as_components(rgb)
    white = white_linear_rgb(white_xy)
    if str(white_xy) == "D65":
        white = np.ones(3)  # D65 is the sRGB white by definition
    if np.any(white <= 0):
        raise ValueError("the white point lies outside the sRGB gamut")
    k = (rgb / white).max(axis=-1, keepdims=True)
    return k * white - rgb


def desaturate_into_gamut(rgb) -> np.ndarray:
    """Bring linear RGB into the sRGB gamut by adding white, then scale to full brightness.

    The rule: add the least amount of the sRGB white (1, 1, 1) that makes every channel
    non-negative (c - min(c, 0)); in the diagram that moves the colour straight toward the
    white, so its dominant wavelength is kept. Then divide by the largest channel, so the
    brightest channel is 1. Black stays black.

    Parameters
    ----------
    rgb : (..., 3) float

    Returns
    -------
    (..., 3) float
        In [0, 1].
    """
    rgb = _as_components(rgb)
    shifted = rgb - np.minimum(rgb.min(axis=-1, keepdims=True), 0.0)
    peak = shifted.max(axis=-1, keepdims=True)
    out = np.zeros_like(shifted)
    np.divide(shifted, peak, out=out, where=peak > 0)
    return out


def wavelength_to_linear_rgb(wavelength) -> np.ndarray:
    """Linear sRGB of a monochromatic light, desaturated into the gamut (`desaturate_into_gamut`).

    Parameters
    ----------
    wavelength : (...) float
        nm, within 360 ... 830.

    Returns
    -------
    (..., 3) float
        Brightest channel 1.
    """
    return desaturate_into_gamut(xyz_to_linear_rgb(wavelength_to_xyz(wavelength)))


def kelvin_to_linear_rgb(kelvin: float) -> np.ndarray:
    """Linear sRGB of a black body at `kelvin`, desaturated into the gamut, brightest channel 1."""
    return desaturate_into_gamut(xyz_to_linear_rgb(blackbody_xyz(kelvin)))
