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
    k is a power of two, so the divisions by k are shifts and masks.
    """
    shift = k.bit_length() - 1
    row = index // (k * width)
    col = index - row * (k * width)
    pixel = (row >> shift) * width + (col >> shift)
    slot = ((row & (k - 1)) << shift) | (col & (k - 1))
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


@dataclass
class PixelSamples:
    """A band's covered samples gathered by pixel: each pixel's k x k block as one row.

    pixels : (p,) int64 ascending row-major pixels of the band with a covered sample
    sample : (p, N) int32 per slot s = j k + i, the sample's row in the band's compact
        per-sample arrays (the VisibilityBuffer's), -1 where the sample sees nothing
    """

    pixels: np.ndarray
    sample: np.ndarray

    def of(self, values: np.ndarray, empty) -> np.ndarray:
        """(p, N) per-sample `values` (m,) in the block layout, `empty` where not covered."""
        out = np.take(values, self.sample)
        out[self.sample < 0] = empty
        return out


def pixel_samples(index: np.ndarray, width: int, rows: int, k: int) -> PixelSamples:
    """The block layout of the covered samples `index` (m,) int64 ascending, row-major in
    the (k rows, k width) sample image of a band of `rows` x `width` pixels."""
    if len(index) == 0:
        return PixelSamples(np.zeros(0, np.int64), np.zeros((0, k * k), np.int32))
    pixel, slot = pixel_of_sample(index, width, k)
    first = int(pixel.min())              # the table spans the covered pixels' range only
    span = int(pixel.max()) + 1 - first
    pixel -= first
    table = np.full((span, k * k), -1, np.int32)
    table[pixel, slot] = np.arange(len(index), dtype=np.int32)
    covered = np.zeros(span, bool)
    covered[pixel] = True
    pixels = np.flatnonzero(covered)
    return PixelSamples(pixels + first, table[pixels])


def sample_positions(blocks: PixelSamples, band, k: int, dtype):
    """(p, N) x and (p, N) y of every slot of `blocks`, in coordinates of the sample
    image (pixel centres of the sample image: k x + i + 0.5, k y + j + 0.5) whose band
    (rows band.y0 .. band.y1 of the sample image, band.width columns) it covers."""
    width = band.width // k
    row, col = np.divmod(blocks.pixels, width)
    j, i = np.divmod(np.arange(k * k), k)
    x = (k * col[:, None] + i).astype(dtype) + 0.5
    y = (k * row[:, None] + j + band.y0).astype(dtype) + 0.5
    return x, y


def face_groups(face: np.ndarray):
    """The shading groups of MSAA: the samples of one pixel that see one face.

    face : (p, N) int64 face per sample, -1 where empty (PixelSamples.of).
    Returns group : (p, N) int64 each sample's group (-1: empty), numbered in the order
    (pixel, face ascending); first : (g,) int64 flat index into (p, N) of each group's
    lowest slot (its first sample in row-major order); count : (g,) int64 its samples.
    """
    p, n = face.shape
    shift = n.bit_length() - 1
    # per pixel, the slots ranked by (face, slot): one sort of face N + slot per row
    # (an empty slot's key is negative, so it ranks first)
    key = face * n + np.arange(n)
    key.sort(axis=1)
    ranked = key >> shift                                   # (p, N) face, -1: empty
    start = np.empty((p, n), bool)                          # a group's first sample
    start[:, 0] = True
    np.not_equal(ranked[:, 1:], ranked[:, :-1], out=start[:, 1:])
    start &= ranked >= 0
    start = start.reshape(-1)
    ranked_group = np.cumsum(start) - 1
    ranked_group[ranked.reshape(-1) < 0] = -1
    flat = ((key & (n - 1)) + (np.arange(p) * n)[:, None]).reshape(-1)   # ranked -> flat
    group = np.empty(p * n, np.int64)
    group[flat] = ranked_group
    first = flat[start]
    count = np.bincount(ranked_group[ranked_group >= 0], minlength=len(first))
    return group.reshape(p, n), first, count


def pairwise_block_sum(values: np.ndarray, k: int) -> np.ndarray:
    """(p, c) sum over each pixel's k x k samples of (p, N, c) values in slot order.

    The same pairwise tree as `box_resolve` (within each sample row first, then over the
    rows), so the sums carry the same bits as the sample-image reduction.
    """
    p, _, c = values.shape
    return block_reduce(values.reshape(p, k, 1, k, c), np.add)[:, 0]   # (p, j, 1, i, c)


def resolve_samples(blocks: PixelSamples, k: int, rgb: np.ndarray, which: np.ndarray,
                    face: np.ndarray, depth_at, obj: np.ndarray | None = None):
    """Box-resolve a band's covered pixels.

    blocks : the band's PixelSamples; rgb : (g, 3) float32 colours, `which` : (p, N)
        int64 the row of rgb each sample takes (-1: empty); face : (m,) int64 per
        covered sample; depth_at : rows (r,) -> (r,) eye depth of those covered samples,
        or None: the depth is not computed (nor `mixed`)
    obj : (m,) int64 object id per covered sample, to find the edge pixels (`mixed`);
        None: `mixed` is not computed.
    Returns a ResolvedPixels over the p pixels of `blocks`.
    """
    n = k * k
    # a pixel whose samples all take one colour c resolves to c: the pairwise sum of N
    # equal values is N c exactly (c + c = 2 c, ...), and N c / N = c
    whole = (which[:, 0] >= 0) & (which.min(axis=1) == which.max(axis=1))
    resolved = np.empty((len(which), 3), np.float32)
    resolved[whole] = np.take(rgb, which[whole, 0], axis=0)
    part = np.flatnonzero(~whole)
    colour = np.zeros((len(rgb) + 1, 3), np.float64)              # row 0: an empty sample
    colour[1:] = rgb
    resolved[part] = pairwise_block_sum(np.take(colour, which[part] + 1, axis=0), k) / n
    count = np.count_nonzero(blocks.sample >= 0, axis=1)           # covered samples
    # the central sample (see central_sample): row j = k // 2, column i = k // 2
    centre = blocks.sample[:, central_sample(n)]
    seen = np.flatnonzero(centre >= 0)
    centre_face = np.full(len(centre), -1, np.int64)
    centre_face[seen] = np.take(face, centre[seen])
    centre_depth = None
    if depth_at is not None:
        seen_depth = depth_at(centre[seen])
        centre_depth = np.full(len(centre), np.inf, seen_depth.dtype)
        centre_depth[seen] = seen_depth
    mixed = None
    if obj is not None and depth_at is not None:
        mixed = edge_pixels(blocks, count, obj, depth_at)
    return ResolvedPixels(blocks.pixels, resolved,
                          (count / n).astype(np.float32), centre_face, centre_depth, mixed)


def edge_pixels(blocks: PixelSamples, count: np.ndarray, obj: np.ndarray,
                depth_at) -> np.ndarray:
    """(p,) bool edge pixels: a sample sees nothing, or two objects, or one object at
    two depths (one part of it in front of another).

    count : (p,) covered samples; obj : (m,) per covered sample; depth_at : rows (r,) ->
    (r,) eye depth of those covered samples.
    """
    full = np.flatnonzero(count == blocks.sample.shape[1])
    rows = blocks.sample[full]                                    # (f, N) all covered
    obj_s = np.take(obj, rows)
    depth_s = depth_at(rows.reshape(-1)).reshape(rows.shape)
    near, far = depth_s.min(axis=1), depth_s.max(axis=1)
    mixed = np.ones(len(count), bool)
    mixed[full] = ((obj_s.min(axis=1) != obj_s.max(axis=1))
                   | (far - near > EDGE_DEPTH_RTOL * near))
    return mixed


@dataclass
class ResolvedPixels:
    """A band's pixels after the box filter, over the p pixels with a covered sample.

    pixels : (p,) int64 ascending row-major in the band
    rgb : (p, 3) float32 premultiplied: the sum of the covered samples' colours / N
    coverage : (p,) float32 covered samples / N
    face, depth : (p,) the central sample's id and depth (-1 / +inf: not covered);
        depth None: not computed
    mixed : (p,) bool, an edge pixel: its samples see a surface and the background, two
        objects, or one object at depths more than EDGE_DEPTH_RTOL apart; None: not
        computed
    """

    pixels: np.ndarray
    rgb: np.ndarray
    coverage: np.ndarray
    face: np.ndarray
    depth: np.ndarray
    mixed: np.ndarray | None
