"""A halftoned render streamed into its files band by band: memory of a band, not of the image.

The render's bands arrive in order (`commit` runs on the main thread, top to bottom),
so the halftone is computed band after band by a BandHalftone, whose output is the
whole-image result exactly (Floyd-Steinberg carries one row of error between bands).
Peak memory is a few bands of the shaded image plus the scanline encoders, whatever
the image size.
"""

from __future__ import annotations

import contextlib

import numpy as np

from cg4render import stages
from cg4render.io.bands import (
    BandPixels,
    RowWriter,
    dense_buffers,
    dense_channel_alpha,
    dense_layers,
    dense_over,
    mesh_local_rows,
    output_spec,
)
from cg4render.io.image import atomic_group, exr_pixels, format_of, pixel_spec, png_pixels
from cg4render.post.halftone import BandHalftone
from cg4render.post.halftone.cmyk import plate_channel, plate_pixels, separation_paths


class HalftoneWriter:
    """A render sink: halftones each band and writes it, with the four CMYK plates if asked.

    Parameters
    ----------
    path : str
        The output PNG or EXR; a grown halftone (2x2, 3x3) is scale x larger.
    width, height : int
        The render's size.
    background : (3,) float
    method, keep_size : the halftone (cg4render.post.halftone.apply_halftone)
    linear, bit_depth : PNG encoding
    depth_dtype, object_face_start : EXR buffers (as cg4render.io.bands.ScanlineWriter)
    separations : str, optional
        With method "cmyk": also write STEM_c.png ... STEM_k.png.
    domain : the intensity halftoned (apply_halftone)
    layers : an EXR of the render's size also gets the `layers` channel (transmitting
        surfaces; a grown halftone's pixels are no longer the render's)
    coloured : such an EXR also gets AR, AG, AB, the alpha of each channel (coloured glass)
    """

    STAGE = stages.HALFTONE  # the Stats stage `commit` times: halftone, encode, write

    def __init__(self, path, width, height, background, method, keep_size, linear,
                 bit_depth, depth_dtype, object_face_start, separations=None,
                 domain="linear", layers=False, coloured=False):
        self.halftone = BandHalftone(method, keep_size, domain)
        self.STAGE = stages.detailed(stages.HALFTONE, method)
        self.scale = self.halftone.scale
        self.format = format_of(path)
        self.background = np.asarray(background, np.float32)
        self.linear, self.bit_depth = linear, bit_depth
        self.depth_dtype, self.object_face_start = depth_dtype, object_face_start
        self.size = (width * self.scale, height * self.scale)
        self.layers = layers and self.format.aovs and self.scale == 1
        self.coloured = coloured and self.format.aovs and self.scale == 1
        self.writers = [RowWriter(path, output_spec(*self.size, self.format, bit_depth,
                                                    self.layers, self.coloured))]
        if separations:
            self.writers += [RowWriter(p, pixel_spec(width, height, 1, np.uint8,
                                                     (plate_channel(ink),)))
                             for ink, p in enumerate(separation_paths(separations))]
        self._stack = None

    def __enter__(self):
        with contextlib.ExitStack() as stack:
            stack.enter_context(atomic_group())    # the image and its plates: all or none
            for writer in self.writers:
                stack.enter_context(writer)
            self._stack = stack.pop_all()
        return self

    def __exit__(self, kind, exc, tb):
        return self._stack.__exit__(kind, exc, tb)

    def put(self, bp: BandPixels):
        """On a worker thread: the band's dense linear RGB over the background (and EXR
        buffers, and its extra planes: layers and per-channel alphas, each or None)."""
        rgb = dense_over(bp, self.background)
        buffers = dense_buffers(bp, self.depth_dtype, self.object_face_start) \
            if self.format.aovs and self.scale == 1 else None
        return rgb, buffers, (dense_layers(bp) if self.layers else None,
                              dense_channel_alpha(bp) if self.coloured else None)

    def commit(self, band, payload) -> None:
        """On the main thread, bands in order: halftone, encode, write."""
        rgb, buffers, extra = payload
        layers, channel_alpha = extra or (None, None)
        toned = self.halftone(rgb.astype(np.float64))     # (scale h, scale w, 3)
        y0 = band.y0 * self.scale
        if not self.format.linear:
            rows = png_pixels(toned, self.linear, self.bit_depth)
        elif not self.format.aovs:
            rows = toned.astype(np.float32)
        elif buffers is None:  # grown cells: every output pixel is covered, no depth
            shape = toned.shape[:2]
            rows = exr_pixels(toned, np.ones(shape, np.float32), np.full(shape, np.inf),
                              np.full(shape, -1), np.full(shape, -1))
        else:
            alpha, depth, face, obj = buffers
            rows = exr_pixels(toned, alpha, depth,
                              mesh_local_rows(face, obj, self.object_face_start), obj, layers,
                              channel_alpha)
        self.writers[0].write(y0, rows)
        for ink, plate in enumerate(self.writers[1:]):
            plate.write(band.y0, plate_pixels(self.halftone.separations, ink))
