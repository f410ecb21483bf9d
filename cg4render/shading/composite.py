"""The over operator: per-pixel lists of shaded surfaces -> one colour and a coverage.

With transmission coefficients kt_i (kt = 1 - opacity) of the surfaces along a view ray,
nearest first, and I_i their shaded intensities,

    I = sum_i (prod_{j<i} kt_j) (1 - kt_i) I_i + (prod_j kt_j) I_background,
    A = 1 - prod_j kt_j.

Front to back this is evaluated left to right as written (a running transmittance T);
back to front, as a painter blends, it is C <- (1 - kt_i) I_i + kt_i C from the
background on: the same value up to float rounding. The loop runs over list positions
(depth layers), each step vectorised over every pixel whose list is that long; never
per pixel. Coloured glass has a kt per channel, and the formula holds per channel.

With k x k samples per pixel the formula holds per sample, and the pixel is the box
filter's mean of its samples: from per-sample lists (`composite_samples`) or from the
A-buffer's per-pixel lists with coverage masks (`composite_coverage`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.hsr.layers import (
    CoverageLists,
    Layers,
    by_position,
    mask_bits,
    rank_major,
    segment_starts,
)
from cg4render.hsr.visibility import visibility_at_pixels
from cg4render.pipeline.samples import pixel_of_sample, pixel_samples, resolve_samples


@dataclass
class Composite:
    """The composited covered pixels of a row slice.

    pixels : (m,) int64 row-major index in the slice; rgb : (m, 3) colour over the
    background; alpha : (m,) 1 - prod kt ((m, 3), one per channel, through coloured
    glass); face, depth : (m,) the nearest surface's id and eye depth; layers : (m,)
    int64 surfaces composited

    With k x k samples per pixel (`composite_samples`, `composite_coverage`): rgb is
    premultiplied, the mean over the pixel's samples of sum_i (prod_{j<i} kt_j)
    (1 - kt_i) I_i (the background is not in it: a sample seeing nothing adds 0);
    alpha is the mean of 1 - prod kt over the samples (so rgb + (1 - alpha) background
    is the composite over the background); face and depth are the nearest surface at
    the pixel's central sample (-1 / +inf where it sees none); layers is the most
    surfaces composited at one sample; mixed (m,) bool marks edge pixels
    (`samples.resolve_samples`).
    """

    pixels: np.ndarray
    rgb: np.ndarray
    alpha: np.ndarray
    face: np.ndarray
    depth: np.ndarray
    layers: np.ndarray
    mixed: np.ndarray | None = None


def shaded_fragments(layers: Layers, index: np.ndarray, shader, dtype):
    """(face (j,), linear RGB (j, 3)) of fragments `index` of the lists. Flat shading
    lights each seen face once (its colour is the face's) and needs no barycentrics."""
    if shader.model != "flat":
        vb = layers.surfaces(index)
        return vb.pixel_face, shader.shade_points(vb.pixel_face, vb.pixel_bary)
    face = layers.faces(index)
    if not len(face):
        return face, np.zeros((0, 3), dtype)
    seen = np.zeros(len(shader.g.faces), bool)
    seen[face] = True
    visible = np.flatnonzero(seen)                         # ascending, each face once
    lit = shader.shade_points(visible, np.zeros((len(visible), 3), dtype))
    return face, lit[(np.cumsum(seen) - 1)[face]]


def sample_shading(k: int, aa: str):
    """A `shade` for `composite` on lists of samples: ssaa shades each listed sample;
    msaa once per (pixel, face) at the centroid of that face's listed samples in the
    pixel (`shade_listed_samples`)."""

    def shade(layers: Layers, index: np.ndarray, shader, dtype):
        vb = layers.surfaces(index)
        return vb.pixel_face, shade_listed_samples(shader, vb, layers.screen, layers.rows,
                                                   k, aa, layers.perspective)

    return shade


def shade_listed_samples(shader, vb, screen, band, k: int, aa: str, perspective: bool):
    """(m, 3) linear RGB of the m listed fragments of `vb`, samples of a band's sample
    image, a sample listed once per surface on its ray (so not `Shader.shade_samples`,
    whose sample table holds one surface per sample).

    ssaa shades each fragment; msaa once per (pixel, face), at the centroid of that
    face's listed samples in the pixel (as `Shader.shade_samples` does for opaque
    surfaces: the centroid of points of a convex face lies in the face).
    """
    if aa == "ssaa" or len(vb.pixels) == 0:
        return shader.shade_points(vb.pixel_face, vb.pixel_bary)
    pixel, _ = pixel_of_sample(vb.pixels, band.width // k, k)
    key = pixel * len(shader.g.faces) + vb.pixel_face
    _, first, group = np.unique(key, return_index=True, return_inverse=True)
    group = group.reshape(-1)
    count = np.bincount(group)
    dtype = vb.dtype
    x = (vb.pixels % band.width).astype(dtype) + 0.5
    y = (vb.pixels // band.width + band.y0).astype(dtype) + 0.5
    # sums of sample positions (half-integers) are exact in float64: the centroid does
    # not depend on the order of the sum
    return shader.shade_centroids(screen, vb.pixel_tri[first], vb.pixel_face[first],
                                  np.bincount(group, x) / count,
                                  np.bincount(group, y) / count, perspective)[group]


def resolve_listed(width: int, rows: int, k: int, index: np.ndarray, rgb: np.ndarray,
                   face: np.ndarray, depth: np.ndarray, obj: np.ndarray):
    """`samples.resolve_samples` of samples given one value each: index (m,) int64
    ascending, row-major in the (k rows, k width) sample image of the band; rgb (m, 3),
    face (m,), depth (m,), obj (m,) per sample. Returns its ResolvedPixels."""
    blocks = pixel_samples(index, width, rows, k)
    return resolve_samples(blocks, k, rgb, blocks.sample.astype(np.int64), face,
                           lambda at: depth[at], obj)


def composite(layers: Layers, shader, kt: np.ndarray, background,
              shade=shaded_fragments) -> Composite:
    """Shade every listed surface and composite each pixel's list with the over operator.

    shader : a shading.shader.Shader (lights both sides of transmitting back faces);
    kt : (f,) transmission coefficient per face; background : (3,) linear RGB;
    shade : (layers, index (j,), shader, dtype) -> (face (j,), RGB (j, 3)) of fragments.
    """
    by_length, perm, live = rank_major(layers.start)
    nearest = layers.nearest()
    m = len(by_length)
    face, shaded = shade(layers, perm, shader, nearest.dtype)
    kt_frag = per_channel(np.take(kt, face, axis=0)).astype(shaded.dtype)  # (k, 1 or 3)
    bg = np.asarray(background, shaded.dtype)
    offset = np.r_[0, np.cumsum(live)]
    if layers.front_first:
        transmittance = np.ones((m, kt_frag.shape[1]), shaded.dtype)
        rgb = np.zeros((m, 3), shaded.dtype)
        for r, n in enumerate(live):                     # the over operator, front to back
            i = slice(offset[r], offset[r + 1])
            rgb[:n] += (transmittance[:n] * (1 - kt_frag[i])) * shaded[i]
            transmittance[:n] *= kt_frag[i]
        rgb += transmittance * bg
        alpha = 1 - transmittance
    else:
        rgb = np.broadcast_to(bg, (m, 3)).copy()
        alpha = np.zeros((m, kt_frag.shape[1]), shaded.dtype)
        for r, n in enumerate(live):                     # blended back to front
            i = slice(offset[r], offset[r + 1])
            k = kt_frag[i]
            rgb[:n] = (1 - k) * shaded[i] + k * rgb[:n]
            alpha[:n] = (1 - k) + k * alpha[:n]
    back = np.empty(m, np.int64)
    back[by_length] = np.arange(m)                       # by_length order -> pixel order
    return Composite(layers.pixels, rgb[back], one_or_three(alpha[back]),
                     nearest.pixel_face, nearest.pixel_depth, layers.counts)


def per_channel(kt: np.ndarray) -> np.ndarray:
    """(k, 1) from kt (k,) of grey glass, (k, 3) as it is for coloured glass."""
    return kt[:, None] if kt.ndim == 1 else kt


def one_or_three(alpha: np.ndarray) -> np.ndarray:
    """(m,) from (m, 1) (grey glass), (m, 3) kept (coloured glass: one per channel)."""
    return alpha[:, 0] if alpha.shape[1] == 1 else alpha


def composite_samples(layers: Layers, k: int, shader, kt: np.ndarray, aa: str) -> Composite:
    """Composite lists of samples (`layers` over the sample image of whole pixel rows,
    from any algorithm's layered method run on the k-times finer grid), then box-resolve
    each pixel's k x k samples (see Composite for the premultiplied convention)."""
    c = composite(layers, shader, kt, np.zeros(3), sample_shading(k, aa))   # per sample
    h, w = layers.rows.shape[0] // k, layers.rows.width // k
    r = resolve_listed(w, h, k, c.pixels, c.rgb, c.face, c.depth,
                       shader.g.face_object[c.face])
    pixel, _ = pixel_of_sample(c.pixels, w, k)
    alpha = np.stack([np.bincount(pixel, a, minlength=h * w)[r.pixels] for a in
                      per_channel(c.alpha).T], axis=1) / (k * k)
    most = np.zeros(h * w, np.int64)
    np.maximum.at(most, pixel, c.layers)
    return Composite(r.pixels, r.rgb, one_or_three(alpha), r.face, r.depth, most[r.pixels],
                     r.mixed)


def composite_coverage(lists: CoverageLists, shader, kt: np.ndarray, aa: str) -> Composite:
    """Shade and resolve the A-buffer's per-pixel lists of fragments with coverage masks.

    msaa shades a fragment once, at the centroid of its samples (the (pixel, face) group
    of `Shader.shade_samples`); ssaa shades each of its samples, each then a fragment of
    its own. The over operator runs front to back per sample: every sample keeps its
    transmittance T_s, and a fragment adds (1 - kt) I sum_{s in mask} T_s to its pixel,
    then T_s <- kt T_s on its samples. See Composite for the output convention.
    """
    k, n = lists.k, lists.k * lists.k
    h, w = lists.rows.shape[0] // k, lists.rows.width // k
    bits = mask_bits(lists.mask, n)                       # (u, n)
    unit, slot = np.nonzero(bits)                         # (v,) list order, then sample
    p = lists.pixel[unit]
    sample = ((p // w) * k + slot // k) * (k * w) + (p % w) * k + slot % k
    vb = visibility_at_pixels(lists.screen, sample, lists.tri[unit], lists.rows,
                              lists.perspective)
    colour = shade_listed_samples(shader, vb, lists.screen, lists.rows, k, aa,
                                  lists.perspective)
    if aa == "ssaa":                                     # one fragment per sample
        start = segment_starts(p)
        bits = np.zeros((len(slot), n), bool)
        bits[np.arange(len(slot)), slot] = True
        face = vb.pixel_face
    else:                                                # msaa: each fragment's colour once
        per_unit = np.bincount(unit, minlength=len(lists.tri))
        first = np.cumsum(per_unit) - per_unit
        start = lists.start
        colour, face = colour[first], vb.pixel_face[first]
    rgb, alpha, most = over_masks(start, bits, colour,
                                  per_channel(np.take(kt, face, axis=0)).astype(colour.dtype))
    # nearest surface per sample: the first of the sample's fragments in its pixel's list
    covered, nearest = np.unique(sample, return_index=True)
    r = resolve_listed(w, h, k, covered, np.zeros((len(covered), 3), colour.dtype),
                       vb.pixel_face[nearest], vb.pixel_depth[nearest],
                       shader.g.face_object[vb.pixel_face[nearest]])
    return Composite(r.pixels, rgb.astype(np.float32), one_or_three(alpha), r.face, r.depth,
                     most, r.mixed)


def over_masks(start: np.ndarray, bits: np.ndarray, colour: np.ndarray, kt: np.ndarray):
    """The over operator per sample on lists of fragments with coverage masks.

    start : (m + 1,) list offsets; bits : (u, n) bool samples of each fragment; colour :
    (u, 3); kt : (u, c), c = 1 (grey glass) or 3 (per channel). Returns (rgb (m, 3) mean
    over the n samples, premultiplied; alpha (m, c) mean of 1 - prod kt; layers (m,)
    most fragments at one sample). The loop runs over list positions, each step over
    every pixel with a list that long.
    """
    by_length, steps = by_position(start)
    m, n = len(by_length), bits.shape[1]
    transmittance = np.ones((m, n, kt.shape[1]), colour.dtype)         # T per sample
    rgb = np.zeros((m, 3), colour.dtype)
    count = np.zeros((m, n), np.int64)
    for size, i in steps:
        b, t = bits[i][:, :, None], transmittance[:size]
        seen = np.where(b, t, 0).sum(axis=1)                            # sum_{s in mask} T_s
        rgb[:size] += seen * (1 - kt[i]) * colour[i]
        transmittance[:size] = np.where(b, t * kt[i][:, None, :], t)
        count[:size] += bits[i]
    back = np.empty(m, np.int64)
    back[by_length] = np.arange(m)                       # by_length order -> pixel order
    alpha = 1 - transmittance.sum(axis=1) / n
    return rgb[back] / n, alpha[back], count.max(axis=1, initial=0)[back]
