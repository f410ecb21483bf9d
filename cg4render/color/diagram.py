"""The CIE 1931 chromaticity diagram as a book figure, drawn with matplotlib's Agg into an array (same bytes each run).

matplotlib is imported here only, and this module only by `cg4render chromaticity`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cg4render.color import cie, models
from cg4render.errors import UserError

#: Gamut of NTSC 1953 (FCC): primaries and white C.
NTSC_1953_XY = np.array([[0.67, 0.33], [0.21, 0.71], [0.14, 0.08]])

#: A CMYK printing gamut: the six solid and overprint aims of ISO 12647-2:2004/Amd 1:2007
#: for offset on paper types 1 and 2 (gloss/matt coated), the conditions the FOGRA39
#: characterisation data realise; CIELAB, D50, 2 degree, in hue order C, G, Y, R, M, B.
ISO_12647_2_PT1_LAB = np.array([
    [55.0, -37.0, -50.0],  # cyan
    [50.0, -65.0, 27.0],  # green (cyan + yellow)
    [89.0, -5.0, 93.0],  # yellow
    [47.0, 68.0, 48.0],  # red (magenta + yellow)
    [48.0, 74.0, -3.0],  # magenta
    [24.0, 22.0, -46.0],  # blue (cyan + magenta)
])
D50_XYZ = np.array([0.9642, 1.0, 0.8251])  # ICC / ISO 13655 D50 white


def lab_to_xyz(lab, white_xyz=D50_XYZ) -> np.ndarray:
    """CIE 1976 L*a*b* -> XYZ (CIE 015:2018, eq. 8.9-8.11). `(..., 3)` -> `(..., 3)`."""
    lab = np.asarray(lab, dtype=np.float64)
    fy = (lab[..., 0] + 16.0) / 116.0
    f = np.stack([fy + lab[..., 1] / 500.0, fy, fy - lab[..., 2] / 200.0], axis=-1)
    delta = 6.0 / 29.0
    # f^3 above delta, else the linear segment 3 delta^2 (f - 4/29)
    ratio = np.where(f > delta, f ** 3, 3.0 * delta ** 2 * (f - 4.0 / 29.0))
    return ratio * white_xyz


def cmyk_print_gamut_xy() -> np.ndarray:
    """Chromaticities of the ISO 12647-2 (paper types 1/2) solids and overprints, (6, 2)."""
    return models.xyz_to_xyy(lab_to_xyz(ISO_12647_2_PT1_LAB))[:, :2]


#: Wavelengths labelled along the locus, as in the classic figures.
LABELLED_NM = (460, 470, 480, 490, 500, 510, 520, 530, 540, 550, 560, 570, 580, 590,
               600, 620, 700)

#: Planckian locus: temperatures drawn and those labelled.
PLANCK_KELVIN = np.geomspace(1000.0, 25000.0, 60)
PLANCK_LABELS = (2000, 3000, 4000, 6500, 10000)


@dataclass
class Gamut:
    """A polygon in the diagram. `xy : (k, 2) float`."""

    name: str
    xy: np.ndarray
    style: dict = field(default_factory=dict)


@dataclass
class Mark:
    """A colour to mark with its dominant and complementary wavelength.

    xy : (2,) float, the colour's own chromaticity where it differs from that of
    `linear_rgb` (a spectral colour mapped into the sRGB gamut); None otherwise.
    """

    label: str
    linear_rgb: np.ndarray
    xy: np.ndarray | None = None


def horseshoe_fill(extent=(0.0, 0.8, 0.0, 0.9), step: float = 0.001) -> np.ndarray:
    """sRGB-encoded colours of chromaticities over the plot area (clipped to the horseshoe later).

    Each xy gets XYZ with Y = 1, is desaturated toward the white into the sRGB gamut and
    brought to full brightness (`cie.desaturate_into_gamut`), then sRGB-encoded.

    Returns
    -------
    (h, w, 3) float
        Row 0 is the top (largest y).
    """
    x0, x1, y0, y1 = extent
    xs = np.arange(x0 + step / 2, x1, step)
    ys = np.arange(y1 - step / 2, y0, -step)
    gx, gy = np.meshgrid(xs, np.maximum(ys, 1e-6))  # (h, w) each
    xyz = models.xy_to_xyz_unit(np.stack([gx, gy], axis=-1))
    rgb = cie.desaturate_into_gamut(models.xyz_to_linear_rgb(xyz))
    return np.clip(models.srgb_encode(rgb), 0.0, 1.0)


def _outward_normals(nm: np.ndarray, white: np.ndarray) -> np.ndarray:
    """Unit normals of the locus at wavelengths `nm`, pointing away from the white. `(n, 2)`."""
    tangent = cie.wavelength_to_xy(np.minimum(nm + 1.0, 830.0)) - cie.wavelength_to_xy(np.maximum(nm - 1.0, 360.0))
    normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)
    normal /= np.maximum(np.hypot(normal[:, 0], normal[:, 1]), 1e-300)[:, None]
    away = cie.wavelength_to_xy(nm) - white
    flip = np.sign((normal * away).sum(axis=1))
    return normal * np.where(flip == 0, 1.0, flip)[:, None]


RC = {
    "font.family": "DejaVu Sans",
    "font.size": 11,
    "axes.linewidth": 0.8,
    "axes.edgecolor": "black",
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "path.simplify": False,
    "text.hinting": "auto",
    "svg.hashsalt": "cg4render",
}


def draw_chromaticity_diagram(gamuts=(), marks=(), white_name: str = "D65",
                              size_px=(1000, 1050), dpi: int = 125) -> np.ndarray:
    """Draw the diagram and return it as sRGB-encoded 8-bit pixels, `(h, w, 3) uint8`.

    See `draw_chromaticity_diagram_mapped` for the parameters.
    """
    return draw_chromaticity_diagram_mapped(gamuts, marks, white_name, size_px, dpi)[0]


def draw_chromaticity_diagram_mapped(gamuts=(), marks=(), white_name: str = "D65",
                                     size_px=(1000, 1050), dpi: int = 125):
    """Draw the diagram; return its pixels and the map from chromaticity to pixel.

    Parameters
    ----------
    gamuts : sequence of Gamut
        Extra polygons (from --gamut), drawn after sRGB, NTSC 1953 and the CMYK print gamut.
    marks : sequence of Mark
        Colours to mark: a line from the white through each to its dominant wavelength
        (or to the purple line), and a dashed line to the complementary side.
    white_name : {"D65", "C"}
        The white point the marks are measured from.
    size_px : (int, int)
        Width and height in pixels.

    Returns
    -------
    pixels : (h, w, 3) uint8
    xy_to_pixel : callable
        `(n, 2)` chromaticities -> `(n, 2)` float (column, row), row 0 at the top.
    """
    try:
        import matplotlib
    except ImportError:
        raise UserError("the chromaticity diagram needs matplotlib: "
                        "pip install 'cg4render[plot]'") from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    white_xy = models.SRGB_WHITE_XY if white_name == "D65" else cie.WHITE_POINTS[white_name]
    extent = (0.0, 0.8, 0.0, 0.9)
    locus_nm, locus_xy = cie.spectral_locus()

    with matplotlib.rc_context(RC):
        fig = plt.figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
        ax = fig.add_axes((0.08, 0.09, 0.90, 0.84))
        ax.set_xlim(extent[0] - 0.06, extent[1])  # room for the 490-510 labels
        ax.set_ylim(extent[2], extent[3])
        ax.set_aspect("equal")
        ax.set_xticks(np.arange(0.0, 0.81, 0.1))
        ax.set_yticks(np.arange(0.0, 0.91, 0.1))
        ax.grid(True, color="0.85", linewidth=0.5, zorder=0)
        ax.set_xlabel("x", fontsize=13, fontstyle="italic")
        ax.set_ylabel("y", fontsize=13, fontstyle="italic", rotation=0, labelpad=12)
        ax.set_title("CIE 1931 chromaticity diagram (2° standard observer)", fontsize=13, pad=10)

        # the horseshoe, filled with its colours and clipped to locus + purple line
        horseshoe = Polygon(locus_xy, closed=True, facecolor="none", edgecolor="none")
        ax.add_patch(horseshoe)
        image = ax.imshow(horseshoe_fill(extent), extent=extent, origin="upper",
                          interpolation="nearest", zorder=1)
        image.set_clip_path(horseshoe)

        ax.plot(locus_xy[:, 0], locus_xy[:, 1], color="black", linewidth=1.2, zorder=3)
        ends = cie.purple_line()
        ax.plot(ends[:, 0], ends[:, 1], color="black", linewidth=1.0, linestyle=(0, (5, 3)), zorder=3)
        along = (ends[1] - ends[0]) / np.hypot(*(ends[1] - ends[0]))
        below = np.array([along[1], -along[0]])  # the side away from the white
        at = ends[0] + 0.55 * (ends[1] - ends[0]) + 0.018 * below
        ax.text(at[0], at[1], "line of purples", fontsize=9, ha="center", va="center",
                rotation=np.degrees(np.arctan2(along[1], along[0])), rotation_mode="anchor",
                transform_rotates_text=True, zorder=6)

        _draw_wavelength_ticks(ax, white_xy)
        _draw_planckian_locus(ax)
        _draw_gamuts(ax, gamuts)
        _draw_white_points(ax)
        _draw_marks(ax, marks, white_xy, white_name)

        ax.legend(loc="upper right", fontsize=8, frameon=True, framealpha=1.0,
                  edgecolor="0.6", fancybox=False)
        fig.text(0.08, 0.008, "Wavelengths in nm. Spectral locus 360-780 nm from the CIE 1931 2° "
                 "colour-matching functions (1 nm table).\nFill: each chromaticity in sRGB, "
                 "desaturated toward D65 where out of gamut. CMYK print: ISO 12647-2 solids and "
                 "overprints, D50.",
                 fontsize=7.5, color="0.3")
        fig.canvas.draw()
        pixels = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        to_display = ax.transData.frozen()
        plt.close(fig)
    height = pixels.shape[0]

    def xy_to_pixel(xy):
        display = to_display.transform(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        return np.stack([display[:, 0], height - display[:, 1]], axis=1)  # display y is up

    return pixels, xy_to_pixel


def _draw_wavelength_ticks(ax, white_xy) -> None:
    nm = np.array(LABELLED_NM, dtype=np.float64)
    xy = cie.wavelength_to_xy(nm)
    normal = _outward_normals(nm, white_xy)
    minor = np.arange(460.0, 621.0, 5.0)
    minor_xy = cie.wavelength_to_xy(minor)
    minor_normal = _outward_normals(minor, white_xy)
    for p, n in zip(minor_xy, minor_normal):
        ax.plot([p[0], p[0] + 0.008 * n[0]], [p[1], p[1] + 0.008 * n[1]], color="black",
                linewidth=0.6, zorder=3)
    for w, p, n in zip(nm, xy, normal):
        ax.plot([p[0], p[0] + 0.016 * n[0]], [p[1], p[1] + 0.016 * n[1]], color="black",
                linewidth=0.9, zorder=3)
        label = p + 0.035 * n
        ha = "left" if n[0] > 0.3 else ("right" if n[0] < -0.3 else "center")
        ax.text(label[0], label[1], f"{int(w)}", fontsize=8.5, ha=ha, va="center", zorder=6)


def _draw_planckian_locus(ax) -> None:
    xy = np.array([cie.blackbody_xy(k) for k in PLANCK_KELVIN])  # 60 temperatures, not pixels
    ax.plot(xy[:, 0], xy[:, 1], color="0.15", linewidth=0.8, zorder=4, label="Planckian locus")
    for kelvin in PLANCK_LABELS:
        p = cie.blackbody_xy(float(kelvin))
        ax.plot([p[0]], [p[1]], marker="|", markersize=5, color="0.15", zorder=4)
        ax.text(p[0] + 0.004, p[1] - 0.012, f"{kelvin} K", fontsize=6.5, ha="left", va="top",
                color="0.15", zorder=6)


def _draw_gamuts(ax, gamuts) -> None:
    standard = [
        Gamut("sRGB / BT.709", models.SRGB_PRIMARIES_XY,
              dict(color="black", linewidth=1.3, linestyle="-")),
        Gamut("NTSC 1953", NTSC_1953_XY, dict(color="#203080", linewidth=1.1, linestyle=(0, (6, 3)))),
        Gamut("CMYK print, ISO 12647-2 PT1/2", cmyk_print_gamut_xy(),
              dict(color="#7a1f00", linewidth=1.1, linestyle=(0, (6, 2, 1.5, 2)))),
    ]
    extra_colors = ("#006400", "#8b008b", "#b8860b", "#2f4f4f")
    for i, gamut in enumerate(list(standard) + list(gamuts)):
        style = gamut.style or dict(color=extra_colors[(i - len(standard)) % len(extra_colors)],
                                    linewidth=1.1, linestyle=(0, (1.5, 1.5)))
        closed = np.vstack([gamut.xy, gamut.xy[:1]])
        ax.plot(closed[:, 0], closed[:, 1], zorder=5, label=gamut.name, **style)
        ax.plot(gamut.xy[:, 0], gamut.xy[:, 1], linestyle="none", marker="o", markersize=2.5,
                color=style["color"], zorder=5)


def _draw_white_points(ax) -> None:
    for name, offset in (("D65", (0.010, 0.014)), ("C", (-0.012, -0.010))):
        p = cie.WHITE_POINTS[name]
        ax.plot([p[0]], [p[1]], marker="+", markersize=9, markeredgewidth=1.4, color="black", zorder=7)
        ax.text(p[0] + offset[0], p[1] + offset[1], name, fontsize=9,
                ha="left" if offset[0] > 0 else "right", va="center", zorder=7)


def _draw_marks(ax, marks, white_xy, white_name) -> None:
    for mark in marks:
        xyz = models.linear_rgb_to_xyz(mark.linear_rgb)
        if xyz.sum() <= 0:
            continue  # black has no chromaticity
        xy = models.xyz_to_xyy(xyz)[:2]
        label = mark.label
        if mark.xy is not None:
            # the displayable colour, then the colour itself (on the locus) with the lines
            ax.plot([xy[0]], [xy[1]], marker="s", markersize=6, markeredgecolor="black",
                    markerfacecolor=tuple(np.clip(models.srgb_encode(mark.linear_rgb), 0, 1)),
                    markeredgewidth=1.0, linestyle="none", zorder=10,
                    label=f"{mark.label} in sRGB (mapped toward the white)")
            xy, label = np.asarray(mark.xy, dtype=np.float64), f"{mark.label} (its chromaticity)"
        dom = cie.dominant_wavelength(xy, white_xy)
        comp = cie.complementary_wavelength(xy, white_xy)
        encoded = np.clip(models.srgb_encode(cie.desaturate_into_gamut(mark.linear_rgb)), 0, 1)
        if np.isfinite(dom.wavelength):
            b, c = dom.xy_boundary, comp.xy_boundary
            ax.plot([white_xy[0], b[0]], [white_xy[1], b[1]], color="black", linewidth=1.0, zorder=8)
            ax.plot([white_xy[0], c[0]], [white_xy[1], c[1]], color="black", linewidth=1.0,
                    linestyle=(0, (3, 2)), zorder=8)
            for prefix, wl, point in (("λd", float(dom.wavelength), b),
                                      ("λc", float(comp.wavelength), c)):
                if wl > 0:  # a point on the locus: label its wavelength
                    text = f"{prefix} {wl:.1f}"
                    ax.plot([point[0]], [point[1]], marker="o", markersize=3.5, color="black", zorder=8)
                    ax.annotate(text, xy=point, xytext=(6, -10), textcoords="offset points",
                                fontsize=8, zorder=9, bbox=dict(boxstyle="square,pad=0.15",
                                                                fc="white", ec="none", alpha=0.85))
        ax.plot([xy[0]], [xy[1]], marker="o", markersize=8, markerfacecolor=tuple(encoded),
                markeredgecolor="black", markeredgewidth=1.0, linestyle="none", zorder=10,
                label=f"{label}: {cie.format_wavelength(float(dom.wavelength))}, "
                      f"purity {float(dom.purity):.2f}")
