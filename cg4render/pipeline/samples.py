"""The sample grid: k x k stratified samples per pixel, and the box filter that resolves them.

Sample (i, j) of pixel (x, y) sits at the centre of its stratum, the pixel square cut
into k x k equal squares: (x + (i + 0.5) / k, y + (j + 0.5) / k). There is no jitter:
with k a power of two (N = 1, 4, 16, 64) that position, times k, is exactly the pixel
centre (k x + i + 0.5, k y + j + 0.5) of the k-times finer "sample image", so the
scanline core's exact rules (top-left, canonical edge order) hold at every sample with
no new arithmetic, the same input gives the same bytes, and a straight edge's coverage
is a known count of grid points. (A jittered grid trades that exactness for noise in
place of aliasing; a regular grid's error on a straight edge is already at most 1/k.)

Sample images are laid out row-major, (k h, k w); a pixel's samples are a k x k block.
The sample counts allowed (SAMPLE_COUNTS) are the scene model's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cg4render.scene.model import SAMPLE_COUNTS

# a pixel's samples on one object whose eye depths spread by more than this share of
# the nearest are taken as two surfaces (one occluding the other): an edge pixel. Along
# a continuous surface the spread is the depth slope across a pixel, far less except
# at grazing angles, which lie at silhouettes anyway
EDGE_DEPTH_RTOL = 0.01


def grid_side(samples: int) -> int:
    """k, the side of the k x k grid of `samples` = k * k samples per pixel."""
    if samples not in SAMPLE_COUNTS:
        raise ValueError(f"samples per pixel must be one of {SAMPLE_COUNTS}, not {samples}")
    return int(round(samples ** 0.5))


def sample_offsets(samples: int) -> np.ndarray:
    """(N, 2) float64 (dx, dy) offsets inside the pixel square [0, 1)^2, row-major (j, i).

    Offset of sample s = j k + i: ((i + 0.5) / k, (j + 0.5) / k).
    """
    k = grid_side(samples)
    centres = (np.arange(k) + 0.5) / k
    dy, dx = np.meshgrid(centres, centres, indexing="ij")
    return np.stack([dx.reshape(-1), dy.reshape(-1)], axis=1)


def central_sample(samples: int) -> int:
    """Index s of the sample whose id and depth stand for the whole pixel.

    The sample nearest the pixel centre; for even k four tie, and the one below and
    to the right of the centre, at offset (0.5 + 0.5 / k, 0.5 + 0.5 / k), is taken.
    For k = 1 it is the pixel centre itself.
    """
    k = grid_side(samples)
    return (k // 2) * k + k // 2


def pixel_of_sample(index: np.ndarray, width: int, k: int):
    """(pixel, slot) of samples at row-major `index` in a (k h, k w) sample image.

    pixel : (m,) int64 row-major in the (h, w) pixel image; slot : (m,) int64 j k + i.
    """
    row, col = np.divmod(index, k * width)
    pixel = (row // k) * width + col // k
    slot = (row % k) * k + col % k
    return pixel, slot


def block_reduce(blocks: np.ndarray, op) -> np.ndarray:
    """(h, w, ...) `op` over each k x k block of (h, k, w, k, ...) blocks, as a pairwise
    tree of elementwise `op` on half-blocks (k a power of two; faster than a strided
    reduction over the two block axes)."""
    for axis in (3, 1):
        while blocks.shape[axis] > 1:
            index = [slice(None)] * blocks.ndim
            even, odd = list(index), list(index)
            even[axis], odd[axis] = slice(0, None, 2), slice(1, None, 2)
            blocks = op(blocks[tuple(even)], blocks[tuple(odd)])
    return blocks[:, 0, :, 0]


def box_resolve(values: np.ndarray, k: int) -> np.ndarray:
    """(h, w, c) mean over each pixel's k x k block of a (k h, k w, c) sample image.

    The box filter over the pixel square. Summed as a pairwise tree along each block
    axis (k is a power of two), so a block of N equal values resolves to that value
    exactly: c + c = 2c, 2c + 2c = 4c, ..., and the division by N = k * k is exact.
    """
    kh, kw, c = values.shape
    blocks = values.reshape(kh // k, k, kw // k, k, c)          # (h, j, w, i, c)
    return block_reduce(blocks, np.add) / (k * k)


def resolve_samples(width: int, rows: int, k: int, index: np.ndarray, rgb: np.ndarray,
                    face: np.ndarray, depth: np.ndarray, obj: np.ndarray):
    """Box-resolve the covered samples of a band of `rows` x `width` pixels.

    index : (m,) int64 ascending covered samples, row-major in the (k rows, k width)
        sample image; rgb : (m, 3) their colours; face : (m,) int64; depth : (m,) float
        eye depth; obj : (m,) int64 object id.
    Returns a ResolvedPixels over the p pixels with at least one covered sample.
    """
    n_samples = rows * k * width * k
    dense = np.zeros((n_samples, 3), np.float64)
    dense[index] = rgb
    resolved = box_resolve(dense.reshape(rows * k, width * k, 3), k).reshape(-1, 3)
    face_s = np.full(n_samples, -1, np.int64)
    face_s[index] = face
    blocks = face_s.reshape(rows, k, width, k)                  # (h, j, w, i)
    count = block_reduce((blocks >= 0).astype(np.int16), np.add).reshape(-1)
    pixels = np.flatnonzero(count)
    # the central sample (see central_sample): row j = k // 2, column i = k // 2
    centre_face = blocks[:, k // 2, :, k // 2].reshape(-1)
    depth_s = np.full(n_samples, np.inf, depth.dtype)
    depth_s[index] = depth
    depth_blocks = depth_s.reshape(rows, k, width, k)
    centre_depth = depth_blocks[:, k // 2, :, k // 2].reshape(-1).copy()
    # an edge pixel: a sample sees nothing, or two objects, or one object at two depths
    # (one part of it in front of another)
    obj_s = np.full(n_samples, -1, np.int64)
    obj_s[index] = obj
    obj_blocks = obj_s.reshape(rows, k, width, k)
    near = block_reduce(depth_blocks, np.minimum)
    depth_s[depth_s == np.inf] = -np.inf                        # empty samples: -inf
    far = block_reduce(depth_blocks, np.maximum)
    mixed = ((count < k * k).reshape(rows, width)
             | (block_reduce(obj_blocks, np.minimum) != block_reduce(obj_blocks, np.maximum))
             | (far - near > EDGE_DEPTH_RTOL * near)).reshape(-1)
    return ResolvedPixels(pixels, resolved[pixels].astype(np.float32),
                          (count[pixels] / (k * k)).astype(np.float32),
                          centre_face[pixels], centre_depth[pixels], mixed[pixels])


@dataclass
class ResolvedPixels:
    """A band's pixels after the box filter, over the p pixels with a covered sample.

    pixels : (p,) int64 ascending row-major in the band
    rgb : (p, 3) float32 premultiplied: the sum of the covered samples' colours / N
    coverage : (p,) float32 covered samples / N
    face, depth : (p,) the central sample's id and depth (-1 / +inf: not covered)
    mixed : (p,) bool, an edge pixel: its samples see a surface and the background, two
        objects, or one object at depths more than EDGE_DEPTH_RTOL apart
    """

    pixels: np.ndarray
    rgb: np.ndarray
    coverage: np.ndarray
    face: np.ndarray
    depth: np.ndarray
    mixed: np.ndarray
