"""Pattern cells and ordered dither: one order matrix per method, a flat region gets its nearest level exactly."""

from __future__ import annotations

import numpy as np

# Pattern cells of the classical notes, as order matrices: at level k (0..n*n) the pixels
# whose entry is < k are on. Each level adds exactly one pixel, so the patterns nest.
# 2x2: level 2 is a diagonal pair (no line artefact); it equals the Bayer 2 matrix.
PATTERN_2X2 = np.array([[0, 2],
                        [3, 1]])
# 3x3: the dither matrix of Foley et al. 2nd ed., section 13.1.2 (Fig. 13.9): the dot
# grows from the centre outwards, a clustered pattern for 10 levels.
PATTERN_3X3 = np.array([[6, 8, 4],
                        [1, 0, 3],
                        [5, 2, 7]])


def bayer_matrix(n: int) -> np.ndarray:
    """Bayer's ordered-dither matrix, n a power of two.

    B(1) = [0]; B(2m) = [[4 B, 4 B + 2], [4 B + 3, 4 B + 1]] (Bayer 1973).

    Returns
    -------
    (n, n) int, a permutation of 0 .. n*n - 1
    """
    if n < 1 or n & (n - 1):
        raise ValueError(f"Bayer matrix size must be a power of two, got {n}")
    b = np.zeros((1, 1), dtype=np.int64)
    while b.shape[0] < n:
        b = np.block([[4 * b, 4 * b + 2], [4 * b + 3, 4 * b + 1]])
    return b


def order_matrix(method: str) -> np.ndarray:
    """The order matrix of a pattern or ordered-dither method, (n, n) int."""
    if method == "2x2":
        return PATTERN_2X2
    if method == "3x3":
        return PATTERN_3X3
    if method.startswith("bayer"):
        return bayer_matrix(int(method[len("bayer"):]))
    raise ValueError(f"{method!r} has no order matrix")


def nearest_level(intensity: np.ndarray, cells: int) -> np.ndarray:
    """Pattern level nearest to the intensity: floor(I * cells + 1/2), ties round up.

    Parameters
    ----------
    intensity : (h, w) float in [0, 1]
    cells : int
        Pixels in a pattern cell (n * n); levels run 0 .. cells.

    Returns
    -------
    (h, w) int64
    """
    return np.floor(intensity * cells + 0.5).astype(np.int64)


def pattern_cell(matrix: np.ndarray, level: int) -> np.ndarray:
    """The pattern of one level: (n, n) bool, True where on."""
    return matrix < level


def grow_patterns(intensity: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """Each pixel becomes an n x n cell showing the pattern of its nearest level.

    Parameters
    ----------
    intensity : (h, w) float in [0, 1]
    matrix : (n, n) int order matrix

    Returns
    -------
    (n h, n w) bool
    """
    h, w = intensity.shape
    n = matrix.shape[0]
    level = nearest_level(intensity, n * n)                  # (h, w)
    cells = matrix[None, :, None, :] < level[:, None, :, None]  # (h, n, w, n)
    return cells.reshape(h * n, w * n)


def tile_patterns(intensity: np.ndarray, matrix: np.ndarray, y0: int = 0) -> np.ndarray:
    """Ordered dither: cells tile the image; pixel (y, x) shows its own level's pattern
    at cell position (y mod n, x mod n). Flat regions get exactly the cell patterns.

    Parameters
    ----------
    intensity : (h, w) float in [0, 1]
        Rows y0 .. y0 + h - 1 of the image (a band; the whole image when y0 = 0).
    matrix : (n, n) int order matrix
    y0 : int
        The image row of the first row.

    Returns
    -------
    (h, w) bool
    """
    h, w = intensity.shape
    n = matrix.shape[0]
    rows = matrix[(y0 + np.arange(h)) % n]                  # (h, n) cell rows of each row
    tiled = np.tile(rows, (1, -(-w // n)))[:, :w]            # (h, w) order of each pixel
    return tiled < nearest_level(intensity, n * n)
