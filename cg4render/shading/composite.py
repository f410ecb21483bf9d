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


def composite(layers: Layers, shader, kt: np.ndarray, background) -> Composite:
    """Shade every listed surface and composite each pixel's list with the over operator.

    shader : a shading.shader.Shader (lights both sides of transmitting back faces);
    kt : (f,) transmission coefficient per face; background : (3,) linear RGB.
    """
    counts = layers.counts
    shaded = shader.shade_points(layers.face, layers.bary)                # (k, 3)
    kt_frag = np.take(kt, layers.face).astype(shaded.dtype)              # (k,)
    bg = np.asarray(background, shaded.dtype)
    m = len(counts)
    by_length = np.argsort(-counts, kind="stable")       # longest lists first
    # live[r]: how many lists are longer than r (they lead by_length)
    live = m - np.searchsorted(np.sort(counts), np.arange(int(counts.max(initial=0))),
                               side="right")
    first = layers.start[:-1]
    if layers.front_first:
        transmittance = np.ones(m, shaded.dtype)
        rgb = np.zeros((m, 3), shaded.dtype)
        for r, n_live in enumerate(live):                # the over operator, front to back
            p = by_length[:n_live]
            i = first[p] + r
            rgb[p] += (transmittance[p] * (1 - kt_frag[i]))[:, None] * shaded[i]
            transmittance[p] *= kt_frag[i]
        rgb += transmittance[:, None] * bg
        alpha = 1 - transmittance
        nearest = first
    else:
        rgb = np.broadcast_to(bg, (m, 3)).copy()
        alpha = np.zeros(m, shaded.dtype)
        for r, n_live in enumerate(live):                # blended back to front
            p = by_length[:n_live]
            i = first[p] + r
            k = kt_frag[i]
            rgb[p] = (1 - k)[:, None] * shaded[i] + k[:, None] * rgb[p]
            alpha[p] = (1 - k) + k * alpha[p]
        nearest = layers.start[1:] - 1
    return Composite(layers.pixels, rgb, alpha, layers.face[nearest], layers.depth[nearest],
                     counts)
