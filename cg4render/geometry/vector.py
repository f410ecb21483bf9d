"""Vector helpers shared by geometry and shading (a leaf: it imports numpy only)."""

from __future__ import annotations

import numpy as np


def unit(v: np.ndarray, eps: float = 0.0) -> np.ndarray:
    """Normalise vectors along the last axis; zero-length vectors stay zero (no NaN).

    v : (..., k) float. Returns (..., k) in v's dtype; |v| <= eps counts as zero length.
    """
    length = np.sqrt(np.einsum("...i,...i->...", v, v))
    safe = np.where(length > eps, length, 1.0)
    return np.where((length > eps)[..., None], v / safe[..., None], 0.0)


def cross_rows(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(f, 3) u x v of (f, 3) rows, component by component: the arithmetic of np.cross
    without its axis juggling (the same bits)."""
    out = np.empty(u.shape, u.dtype)
    np.subtract(u[:, 1] * v[:, 2], u[:, 2] * v[:, 1], out=out[:, 0])
    np.subtract(u[:, 2] * v[:, 0], u[:, 0] * v[:, 2], out=out[:, 1])
    np.subtract(u[:, 0] * v[:, 1], u[:, 1] * v[:, 0], out=out[:, 2])
    return out


def dot_rows3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(f,) a . b of (f, 3) rows, summed in np.einsum's order for length-3 rows
    ((x0 y0 + x2 y2) + x1 y1 in float64, left to right in float32): the same bits."""
    if a.dtype == np.float64:
        return (a[:, 0] * b[:, 0] + a[:, 2] * b[:, 2]) + a[:, 1] * b[:, 1]
    return (a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]) + a[:, 2] * b[:, 2]
