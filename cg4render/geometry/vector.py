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
