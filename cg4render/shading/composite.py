"""The over operator: per-pixel lists of shaded surfaces -> one colour and a coverage.

With transmission coefficients kt_i (kt = 1 - opacity) of the surfaces along a view ray,
nearest first, and I_i their shaded intensities,

    I = sum_i (prod_{j<i} kt_j) (1 - kt_i) I_i + (prod_j kt_j) I_background,
    A = 1 - prod_j kt_j.

Front to back this is evaluated left to right as written (a running transmittance T);
back to front, as a painter blends, it is C <- (1 - kt_i) I_i + kt_i C from the
background on: the same value up to float rounding. The loop runs over list positions
(depth layers), each step vectorised over every pixel whose list is that long; never
per pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.hsr.layers import Layers
from cg4render.pipeline.raster import expand_runs


@dataclass
class Composite:
    """The composited covered pixels of a row slice.

    pixels : (m,) int64 row-major index in the slice; rgb : (m, 3) colour over the
    background; alpha : (m,) 1 - prod kt; face, depth : (m,) the nearest surface's id
    and eye depth; layers : (m,) int64 surfaces composited
    """

    pixels: np.ndarray
    rgb: np.ndarray
    alpha: np.ndarray
    face: np.ndarray
    depth: np.ndarray
    layers: np.ndarray


def rank_major(layers: Layers):
    """Fragments grouped by list position: (by_length (m,), perm (k,), live (R,)).

    Pixels are ranked by list length, longest first (by_length (m,)); then
    perm = [the r-th fragment of pixels by_length[:live[r]] for r = 0, 1, ...], where
    live[r] counts the lists longer than r. So position r of every list is one slice
    perm[offset[r]:offset[r + 1]], in by_length order, and the blending loop runs over
    slices only.
    """
    counts = layers.counts
    by_length = np.argsort(-counts, kind="stable")                      # (m,)
    depth = int(counts.max(initial=0))
    live = len(counts) - np.searchsorted(np.sort(counts), np.arange(depth), side="right")
    first = layers.start[:-1][by_length]
    rank = np.repeat(np.arange(depth), live)                             # (k,)
    position = expand_runs(np.zeros(depth, np.int64), live)   # the pixel's place in by_length
    return by_length, first[position] + rank, live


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


def composite(layers: Layers, shader, kt: np.ndarray, background) -> Composite:
    """Shade every listed surface and composite each pixel's list with the over operator.

    shader : a shading.shader.Shader (lights both sides of transmitting back faces);
    kt : (f,) transmission coefficient per face; background : (3,) linear RGB.
    """
    by_length, perm, live = rank_major(layers)
    nearest = layers.nearest()
    m = len(by_length)
    face, shaded = shaded_fragments(layers, perm, shader, nearest.dtype)
    kt_frag = np.take(kt, face).astype(shaded.dtype)                    # (k,)
    bg = np.asarray(background, shaded.dtype)
    offset = np.r_[0, np.cumsum(live)]
    if layers.front_first:
        transmittance = np.ones(m, shaded.dtype)
        rgb = np.zeros((m, 3), shaded.dtype)
        for r, n in enumerate(live):                     # the over operator, front to back
            i = slice(offset[r], offset[r + 1])
            rgb[:n] += (transmittance[:n] * (1 - kt_frag[i]))[:, None] * shaded[i]
            transmittance[:n] *= kt_frag[i]
        rgb += transmittance[:, None] * bg
        alpha = 1 - transmittance
    else:
        rgb = np.broadcast_to(bg, (m, 3)).copy()
        alpha = np.zeros(m, shaded.dtype)
        for r, n in enumerate(live):                     # blended back to front
            i = slice(offset[r], offset[r + 1])
            k = kt_frag[i]
            rgb[:n] = (1 - k)[:, None] * shaded[i] + k[:, None] * rgb[:n]
            alpha[:n] = (1 - k) + k * alpha[:n]
    back = np.empty(m, np.int64)
    back[by_length] = np.arange(m)                       # by_length order -> pixel order
    return Composite(layers.pixels, rgb[back], alpha[back], nearest.pixel_face,
                     nearest.pixel_depth, layers.counts)
