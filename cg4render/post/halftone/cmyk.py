"""CMYK print: grey-component replacement, clustered round-dot screens at four angles, and the simulated composite."""

from __future__ import annotations

import os

import numpy as np

from cg4render.post.halftone.intensity import clamp_rgb

# Conventional screen angles in degrees (C 15, M 75, Y 0, K 45): K, the most visible,
# sits at 45 degrees; the three strong inks are 30 degrees apart to keep moire fine.
CMYK_ANGLES = (15.0, 75.0, 0.0, 45.0)
CMYK_PERIOD = 8.0  # screen cell size in pixels (a 1200 dpi device then prints 150 lpi)
CMYK_SUFFIXES = ("c", "m", "y", "k")


def rgb_to_cmyk(rgb) -> np.ndarray:
    """Ink coverages for a print with 100 % grey-component replacement.

    K = 1 - max(R, G, B); C = (1 - R - K) / (1 - K), likewise M from G and Y from B,
    and C = M = Y = 0 where K = 1. With independent dots, paper reflectance is
    (1 - C)(1 - K) = R (Murray-Davies per ink), so the composite reproduces RGB.

    Parameters
    ----------
    rgb : (h, w, 3) float, linear

    Returns
    -------
    (h, w, 4) float64 in [0, 1]: C, M, Y, K
    """
    rgb = clamp_rgb(rgb)
    paper = np.maximum(np.maximum(rgb[..., 0], rgb[..., 1]), rgb[..., 2])  # (h, w) = 1 - K
    cmyk = np.zeros(rgb.shape[:2] + (4,))
    cmyk[..., 3] = 1.0 - paper
    # C = (1 - R - K) / (1 - K) = (paper - R) / paper; 0 where paper = 0 (pure black)
    np.divide(paper[..., None] - rgb, paper[..., None], out=cmyk[..., :3],
              where=paper[..., None] > 0.0)
    return np.clip(cmyk, 0.0, 1.0, out=cmyk)


SPOT_LUT_SIZE = 2048  # intervals of the tabulated spot-function CDF over [-1, 1]


def round_dot_spot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Round-dot spot function (cos 2 pi u + cos 2 pi v) / 2 in [-1, 1], largest at dot centres."""
    return (np.cos(2.0 * np.pi * u) + np.cos(2.0 * np.pi * v)) / 2.0


def round_dot_cdf(samples: int = 512, lut_size: int = SPOT_LUT_SIZE) -> np.ndarray:
    """CDF of the round-dot spot function over one cell, tabulated on [-1, 1].

    F(s) = fraction of the cell area where spot(u, v) <= s, estimated on a uniform
    samples x samples grid of the cell. 1 - F(spot) is then a threshold uniform in
    [0, 1], so the dot area grows linearly with ink coverage.

    Returns
    -------
    (lut_size + 1,) float64, non-decreasing from 0 to 1, at s = -1 + 2 k / lut_size
    """
    u = (np.arange(samples) + 0.5) / samples
    spot = np.sort(round_dot_spot(u[:, None], u[None, :]).ravel())  # (samples^2,)
    grid = np.linspace(-1.0, 1.0, lut_size + 1)
    cdf = np.searchsorted(spot, grid, side="right") / spot.size
    cdf[0], cdf[-1] = 0.0, 1.0
    return cdf


def lookup_cdf(cdf: np.ndarray, spot: np.ndarray) -> np.ndarray:
    """Linear interpolation of the tabulated CDF at spot values in [-1, 1] (uniform grid)."""
    k = cdf.size - 1
    pos = np.clip((spot + 1.0) * (k / 2.0), 0.0, k)
    i = np.minimum(pos.astype(np.int64), k - 1)
    f = pos - i
    return cdf[i] * (1.0 - f) + cdf[i + 1] * f


# Offset of the dot centre (pixels) in a screen aligned with the pixel grid: breaks the
# ties of the symmetric spot function so each of the p * p pixels gets its own rank.
LATTICE_DOT_OFFSET = (0.3, 0.1)


def lattice_cell(angle_deg: float, period: float) -> np.ndarray | None:
    """Threshold matrix of a screen aligned with the pixel grid, or None if it is not.

    At 0 (or 90, 180, 270) degrees with an integer period the screen repeats every
    p x p pixels and samples the cell at only p * p points, so the area CDF does not
    apply; the thresholds are then the ranks of the spot values within one cell,
    (rank + 1/2) / p^2, highest spot first: a clustered-dot ordered dither, exact to
    1 / (2 p^2) over whole cells.

    Returns
    -------
    (p, p) float64 in (0, 1), or None
    """
    p = int(round(period))
    if abs(period - p) > 1e-12 or p < 1 or abs(angle_deg / 90.0 - round(angle_deg / 90.0)) > 1e-12:
        return None
    y = (np.arange(p) + 0.5 + LATTICE_DOT_OFFSET[1])[:, None] / p
    x = (np.arange(p) + 0.5 + LATTICE_DOT_OFFSET[0])[None, :] / p
    spot = round_dot_spot(x, y).ravel()                      # (p*p,) symmetric under 90 deg
    rank = np.empty(p * p)
    rank[np.argsort(-spot, kind="stable")] = np.arange(p * p)
    return ((rank + 0.5) / (p * p)).reshape(p, p)


def screen_thresholds(h: int, w: int, angle_deg: float, period: float = CMYK_PERIOD,
                      cdf: np.ndarray | None = None, y0: int = 0) -> np.ndarray:
    """Threshold of a clustered round-dot screen rotated by `angle_deg`, at pixel centres.

    Screen coordinates u = (x cos a + y sin a) / p, v = (-x sin a + y cos a) / p.
    Ink goes on where coverage > threshold = 1 - F(spot(u, v)); the pixels nearest a
    dot centre have the lowest thresholds, so dots grow from their centres and nest.

    Rows y0 .. y0 + h - 1 of the screen (a band; the whole image when y0 = 0).

    Returns
    -------
    (h, w) float64 in (0, 1)
    """
    cell = lattice_cell(angle_deg, period)
    if cell is not None:
        rows = cell[(y0 + np.arange(h)) % cell.shape[0]]     # (h, p) cell rows of each row
        return np.tile(rows, (1, -(-w // cell.shape[1])))[:, :w]
    if cdf is None:
        cdf = round_dot_cdf()
    theta = np.deg2rad(angle_deg)
    y = (np.arange(y0, y0 + h) + 0.5)[:, None]               # (h, 1) pixel centres
    x = (np.arange(w) + 0.5)[None, :]                        # (1, w)
    # cos(2 pi u) with u linear in x and y: cos(a + b) = cos a cos b - sin a sin b, so
    # the (h, w) fields are outer products of 1-D cosines (no per-pixel trigonometry)
    ax, ay = 2.0 * np.pi * np.cos(theta) / period, 2.0 * np.pi * np.sin(theta) / period
    cos_u = np.cos(ax * x) * np.cos(ay * y) - np.sin(ax * x) * np.sin(ay * y)
    cos_v = np.cos(ax * y) * np.cos(ay * x) + np.sin(ax * y) * np.sin(ay * x)
    spot = (cos_u + cos_v) / 2.0                             # (h, w) in [-1, 1]
    eps = 0.5 / (cdf.size - 1)                               # keep 0 and 1 coverage exact
    return eps + (1.0 - 2.0 * eps) * (1.0 - lookup_cdf(cdf, spot))


def cmyk_separations(rgb, angles=CMYK_ANGLES, period: float = CMYK_PERIOD,
                     y0: int = 0) -> np.ndarray:
    """Screened CMYK separations.

    Parameters
    ----------
    rgb : (h, w, 3) float, linear
        Rows y0 .. y0 + h - 1 of the image (a band; the whole image when y0 = 0).
    angles : 4 floats
        Screen angle of C, M, Y, K in degrees.
    period : float
        Screen cell size in pixels.
    y0 : int
        The image row of the first row.

    Returns
    -------
    (h, w, 4) float64 in {0, 1}: 1 where the ink is printed
    """
    coverage = rgb_to_cmyk(rgb)                               # (h, w, 4)
    h, w = coverage.shape[:2]
    cdf = round_dot_cdf()
    seps = np.empty((h, w, 4))
    for ink in range(4):  # four inks, each a whole-image numpy step
        seps[..., ink] = coverage[..., ink] > screen_thresholds(h, w, angles[ink], period, cdf, y0)
    return seps


def cmyk_composite(seps: np.ndarray) -> np.ndarray:
    """Simulated print of bilevel separations: R = (1 - c)(1 - k), G = (1 - m)(1 - k), B = (1 - y)(1 - k).

    Parameters
    ----------
    seps : (h, w, 4) {0, 1}

    Returns
    -------
    (h, w, 3) float64 in {0, 1}
    """
    paper = 1.0 - seps[..., 3:4]
    return (1.0 - seps[..., :3]) * paper


def separation_paths(path_stem) -> list[str]:
    """The four files write_separations writes: STEM_c.png, STEM_m.png, STEM_y.png, STEM_k.png."""
    stem = os.fspath(path_stem)
    return [f"{stem}_{s}.png" for s in CMYK_SUFFIXES]


def make_plate_folder(path_stem) -> None:
    """Create the folder the plates of `path_stem` go into ("plates/bunny": plates/), as
    `mkdir -p` would; a path in the way is a one-line UserError."""
    from cg4render.errors import UserError

    folder = os.path.dirname(os.path.abspath(os.fspath(path_stem)))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create the plates' folder {folder}: {exc.strerror}",
                        os.fspath(path_stem)) from None


def write_separations(path_stem, seps: np.ndarray) -> list[str]:
    """Write four 8-bit greyscale PNG plates: ink is black (0), paper is white (255).

    The stem's folder is created if missing (`make_plate_folder`). Each file goes to a
    temporary file beside it (cg4render.io.image.write_pixels), and the four are renamed
    into place together once all are written (`atomic_group`): no plate is ever
    half-written, and if one fails none replaces an old plate. Every target is checked
    for writability before the first is written.

    Parameters
    ----------
    path_stem : str or os.PathLike
        "out/bunny" writes out/bunny_c.png, out/bunny_m.png, out/bunny_y.png, out/bunny_k.png.
    seps : (h, w, 4) {0, 1}
        1 where the ink is printed (cmyk_separations).

    Returns
    -------
    list of str, the paths written
    """
    from cg4render.io.image import atomic_group, check_writable, write_pixels

    seps = np.asarray(seps)
    if seps.ndim != 3 or seps.shape[2] != 4:
        raise ValueError(f"expected (h, w, 4) separations, got shape {seps.shape}")
    paths = separation_paths(path_stem)
    make_plate_folder(path_stem)
    for path in paths:
        check_writable(path)
    with atomic_group():
        for ink, path in enumerate(paths):
            write_pixels(path, plate_pixels(seps, ink), (plate_channel(ink),))
    return paths


def plate_pixels(seps: np.ndarray, ink: int) -> np.ndarray:
    """(h, w, 4) separations -> (h, w, 1) uint8 plate of one ink: 0 where printed, else 255."""
    return np.where(seps[..., ink:ink + 1] > 0.5, 0, 255).astype(np.uint8)


def plate_channel(ink: int) -> str:
    """The channel name of an ink's plate file: C, M, Y or K."""
    return CMYK_SUFFIXES[ink].upper()
