"""The VisibilityBuffer: every HSR algorithm's answer, per pixel, to "which surface is seen".

It is held compact (only the covered pixels, in row-major order) because shading and
output only need those.
"""

from __future__ import annotations

import numpy as np

from cg4render.kernels import kernel
from cg4render.pipeline.raster import GENERAL, SWAP12, Band, ScreenTriangles, barycentrics_at


class VisibilityBuffer:
    """What each covered pixel of an (h, w) band sees; pixels not listed see no surface.

    shape : (h, w)
    pixels : (m,) int64, ascending row-major indices in the band
    pixel_face : (m,) int64, global primitive id
    pixel_depth : (m,) float, eye-space depth along the view axis (w)
    pixel_bary : (m, 3) float, barycentric coordinates in that face (for shading)
    pixel_tri : (m,) int64 index into the band's ScreenTriangles, or None (not known)

    A buffer built from its winning triangles (`visibility_at_pixels`) computes depth and
    barycentrics on first use, all at once (`pixel_depth`, `pixel_bary`) or for some
    points only (`interpolated_at`): MSAA needs them at a few samples per pixel.

    With N samples per pixel the "pixels" are the samples of the band's sample image
    (see cg4render.pipeline.samples): every HSR algorithm answers per sample.
    """

    pixel_tri = None
    _depth = _bary = None
    # (screen, band, perspective) the depth and barycentrics are interpolated from
    _source = None

    @classmethod
    def from_pixels(cls, shape, pixels: np.ndarray, face: np.ndarray, depth: np.ndarray,
                    bary: np.ndarray, tri: np.ndarray | None = None) -> VisibilityBuffer:
        """A buffer from its covered pixels only (pixels ascending)."""
        vb = cls()
        vb.pixel_tri = tri
        vb.shape = tuple(shape)
        vb.pixels, vb.pixel_face, vb._depth, vb._bary = pixels, face, depth, bary
        return vb

    @property
    def pixel_depth(self) -> np.ndarray:
        if self._depth is None:
            self._bary, self._depth = self.interpolated_at(slice(None))
        return self._depth

    @property
    def pixel_bary(self) -> np.ndarray:
        if self._bary is None:
            self._bary, self._depth = self.interpolated_at(slice(None))
        return self._bary

    def interpolated_at(self, rows):
        """((r, 3) barycentrics in the face, (r,) eye depth) of the covered pixels `rows`
        (an index array or a slice into the m covered pixels): the same values as rows
        of `pixel_bary` and `pixel_depth`."""
        if self._bary is not None:
            return self._bary[rows], self._depth[rows]
        screen, band, perspective = self._source
        pixels, tri = self.pixels[rows], self.pixel_tri[rows]
        shade = compiled_barycentrics(screen)
        if shade is not None:
            b_face, q = compiled_face_barycentrics(
                screen, tri, perspective, shade.pixel_barycentrics,
                np.ascontiguousarray(pixels, np.int64), band.width, band.y0)
            return b_face, 1.0 / q
        dtype = screen.xy.dtype
        x = (pixels % band.width).astype(dtype) + 0.5
        y = (pixels // band.width + band.y0).astype(dtype) + 0.5
        b_face, q = face_barycentrics(screen, tri, x, y, perspective)
        return b_face, 1.0 / q

    @property
    def dtype(self):
        return self._source[0].xy.dtype if self._bary is None else self._bary.dtype


def visibility_from_winners(screen: ScreenTriangles, winner: np.ndarray, band: Band,
                            perspective: bool = True) -> VisibilityBuffer:
    """Build the buffer from the winning triangle of each pixel.

    winner : (h * w,) int64 index into `screen`, -1 where nothing covers the pixel.
    Barycentrics and depth are computed only for covered pixels.
    """
    pixels = np.flatnonzero(winner >= 0)
    return visibility_at_pixels(screen, pixels, winner[pixels], band, perspective)


def visibility_at_pixels(screen: ScreenTriangles, pixels: np.ndarray, tri: np.ndarray,
                         band: Band, perspective: bool = True) -> VisibilityBuffer:
    """Build the buffer from the covered pixels (ascending) and their winning triangles.

    pixels, tri : (m,) int64, row-major index in the band and index into `screen`.
    Depth and barycentrics are computed on first use (see VisibilityBuffer).
    """
    vb = VisibilityBuffer.from_pixels(band.shape, pixels, screen.face[tri], None, None, tri)
    vb._source = (screen, band, perspective)
    return vb


def face_barycentrics(screen: ScreenTriangles, tri: np.ndarray, x: np.ndarray,
                      y: np.ndarray, perspective: bool = True):
    """Barycentrics in the original face of points (x, y) of triangles `tri`, and 1/w.

    tri : (m,) int64 index into `screen`; x, y : (m,) screen positions.
    Returns ((m, 3) barycentrics in the face, (m,) q).
    """
    shade = compiled_barycentrics(screen)
    if shade is not None and x.dtype == y.dtype == screen.xy.dtype:
        return compiled_face_barycentrics(screen, tri, perspective, shade.point_barycentrics,
                                          np.ascontiguousarray(x), np.ascontiguousarray(y))
    b_tri, q = barycentrics_at(screen, tri, x, y, perspective)
    # barycentrics in the clipped triangle -> in the original face: b_face = b_tri @ B.
    # B is the identity for unclipped triangles (the product is b_tri exactly) or the
    # identity with two rows swapped for rewound ones (the product swaps two columns)
    kind = screen.setup().bary_kind[tri]
    swapped = kind == SWAP12
    if swapped.all():                 # culled scenes: every triangle was rewound
        b_tri = b_tri[:, [0, 2, 1]]
    elif swapped.any():
        b1, b2 = b_tri[:, 1].copy(), b_tri[:, 2].copy()
        b_tri[:, 1] = np.where(swapped, b2, b1)
        b_tri[:, 2] = np.where(swapped, b1, b2)
    general = np.flatnonzero(kind == GENERAL)
    if len(general):
        b_tri[general] = np.einsum("mk,mkj->mj", b_tri[general], screen.bary[tri[general]])
    return b_tri, q


def compiled_barycentrics(screen: ScreenTriangles):
    """The compiled kernel of face_barycentrics (kernels/shade.pyx), or None: the numpy
    path (not built, CG4RENDER_KERNELS=numpy, or a setup not all in the screen's dtype)."""
    s = screen.setup()
    shade = kernel("shade", screen.xy, s.grad, s.x0, s.y0, screen.q)
    return shade if shade is not None and s.bary_kind.dtype == np.int8 else None


def compiled_face_barycentrics(screen: ScreenTriangles, tri: np.ndarray, perspective: bool,
                               barycentrics, *where):
    """face_barycentrics by a kernel `barycentrics` (shade.pixel_barycentrics at pixel
    centres, where = (pixels, band width, band y0); shade.point_barycentrics at points,
    where = (x, y)): ((m, 3) barycentrics in the face, (m,) q)."""
    s = screen.setup()
    tri = np.ascontiguousarray(tri, np.int64)
    dtype = screen.xy.dtype
    b_face = np.empty((len(tri), 3), dtype)
    q = np.empty(len(tri), dtype)
    general = barycentrics(*where, tri, *(np.ascontiguousarray(a) for a in (
        s.grad, s.x0, s.y0, screen.q, s.bary_kind)), perspective, b_face, q)
    if general:   # pieces of clipped triangles: b_face = b_tri @ B
        rows = np.flatnonzero(s.bary_kind[tri] == GENERAL)
        b_face[rows] = np.einsum("mk,mkj->mj", b_face[rows], screen.bary[tri[rows]])
    return b_face, q
