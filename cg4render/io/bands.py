"""Where finished bands go: into whole-image buffers, or straight into the output file.

Streaming bands to the file with OpenImageIO scanline writes bounds memory by the band
size instead of the image size (a 16384 x 16384 PNG never exists as one float array);
the assembled buffers are for callers that want the whole image (tests, compare,
halftoning). Both fill a band's empty pixels with the same background, so a streamed
file holds the same bytes as one written whole.
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cg4render import stages

if TYPE_CHECKING:  # for annotations only: io sits below the pipeline
    from cg4render.pipeline.raster import Band


@dataclass
class BandPixels:
    """A finished band, compact over its m covered pixels.

    pixels : (m,) int64 ascending row-major index in the band
    rgb : (m, 3) float32 linear colour; face : (m,) int64; depth : (m,) float (w)
    coverage : (m,) float32 covered fraction of each pixel's samples, None: all covered
        (one sample per pixel). With coverage, rgb is premultiplied (colour times
        coverage, the box filter's sum over covered samples) and face/depth are the
        central sample's (-1 / +inf where it is not covered).
    mixed : (m,) bool, with coverage: an edge pixel (see samples.resolve_samples)
    """

    band: Band
    pixels: np.ndarray
    rgb: np.ndarray
    face: np.ndarray
    depth: np.ndarray
    coverage: np.ndarray | None = None
    mixed: np.ndarray | None = None

    def over(self, background: np.ndarray) -> np.ndarray:
        """(m, 3) float32 colour over the background: rgb + (1 - coverage) background."""
        if self.coverage is None:
            return self.rgb
        return self.rgb + (1.0 - self.coverage)[:, None] * background

    def alpha(self) -> np.ndarray:
        """(m,) float32 alpha of the covered pixels: 1, or the coverage."""
        return np.float32(1.0) if self.coverage is None else self.coverage


def dense_rgb(bp: BandPixels, background: np.ndarray) -> np.ndarray:
    """(h, w, 3) float32 band for EXR: the background, and the shaded colour where covered.

    With coverage (samples > 1) the band is premultiplied: empty pixels 0, partly
    covered ones the covered samples' share (OpenEXR's convention, A = coverage).
    """
    h, w = bp.band.shape
    rgb = np.empty((h * w, 3), np.float32)
    rgb[:] = background if bp.coverage is None else 0.0
    rgb[bp.pixels] = bp.rgb
    return rgb.reshape(h, w, 3)


def mesh_local_rows(face: np.ndarray, obj: np.ndarray, object_face_start: np.ndarray):
    """The face's row in its own mesh (EXR primid): scene-wide face index minus the first
    face of its object. face, obj : (...) int64, -1 where empty -> (...) int64, -1 empty."""
    start = np.asarray(object_face_start, np.int64)
    return np.where(face >= 0, face - start[np.maximum(obj, 0)], -1)


def dense_buffers(bp: BandPixels, depth_dtype, object_face_start: np.ndarray):
    """(h, w) alpha (float32), depth (+inf empty), face and object id (-1 empty)."""
    h, w = bp.band.shape
    alpha = np.zeros(h * w, np.float32)
    alpha[bp.pixels] = bp.alpha()
    depth = np.full(h * w, np.inf, depth_dtype)
    depth[bp.pixels] = bp.depth
    face = np.full(h * w, -1, np.int64)
    face[bp.pixels] = bp.face
    obj = np.full(h * w, -1, np.int64)
    obj[bp.pixels] = np.searchsorted(object_face_start, bp.face, side="right") - 1
    return tuple(a.reshape(h, w) for a in (alpha, depth, face, obj))


class ImageAssembler:
    """Collects bands into whole-image arrays (rgb, alpha and, if kept, depth/face/obj).

    `put` runs on the worker threads: bands own disjoint rows, so no lock is needed.
    """

    STAGE = None  # nothing to time in `commit`

    def __init__(self, width: int, height: int, background, keep_buffers: bool,
                 depth_dtype, object_face_start):
        self.background = np.asarray(background, np.float32)
        self.keep = keep_buffers
        self.depth_dtype, self.object_face_start = depth_dtype, object_face_start
        self.rgb = np.empty((height, width, 3), np.float32)
        self.alpha = np.empty((height, width), np.float32)
        self.depth = np.empty((height, width), depth_dtype) if keep_buffers else None
        self.face = np.empty((height, width), np.int64) if keep_buffers else None
        self.obj = np.empty((height, width), np.int64) if keep_buffers else None
        self.mixed = np.empty((height, width), bool) if keep_buffers else None

    def put(self, bp: BandPixels):
        rows = slice(bp.band.y0, bp.band.y1)
        rgb = self.rgb[rows].reshape(-1, 3)        # views of the band's rows
        rgb[:] = self.background
        rgb[bp.pixels] = bp.over(self.background)
        alpha = self.alpha[rows].reshape(-1)
        alpha[:] = 0.0
        alpha[bp.pixels] = bp.alpha()
        if self.keep:
            _, self.depth[rows], self.face[rows], self.obj[rows] = dense_buffers(
                bp, self.depth_dtype, self.object_face_start)
            mixed = self.mixed[rows].reshape(-1)
            mixed[:] = False
            if bp.mixed is not None:
                mixed[bp.pixels] = bp.mixed
        return None

    def commit(self, band: Band, payload) -> None:
        """Called in band order on the main thread (nothing left to do)."""


@contextmanager
def silenced_stderr():
    """Send file descriptor 2 to /dev/null for the block (C libraries print there)."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


class ScanlineWriter:
    """Streams bands, in order, into an image file (any OUTPUT_FORMATS) through scanlines.

    The file is written to a temporary name and renamed into place on success only.
    `put` encodes a band on its worker thread; `commit` writes it on the main thread.
    """

    STAGE = stages.WRITE  # the Stats stage that `commit` times

    def __init__(self, path: str, width: int, height: int, background, linear: bool,
                 bit_depth: int, depth_dtype, object_face_start):
        self.path, self.width, self.height = path, width, height
        self.background = np.asarray(background, np.float32)
        self.linear, self.bit_depth = linear, bit_depth
        self.depth_dtype, self.object_face_start = depth_dtype, object_face_start
        from cg4render.io.image import format_of

        self.format = format_of(path)
        self.next_row = 0
        self._atomic = self._out = None
        self._background_code = None

    def __enter__(self):
        from cg4render.io import image

        if self.format.aovs:
            spec = image.pixel_spec(self.width, self.height, len(image.EXR_CHANNELS),
                                    np.float32, image.EXR_CHANNELS, image.EXR_EXTRA)
        elif self.format.linear:
            spec = image.pixel_spec(self.width, self.height, 3, np.float32)
        else:
            spec = image.pixel_spec(self.width, self.height, 3,
                                    np.uint8 if self.bit_depth == 8 else np.uint16)
        self._atomic = image.atomic_path(self.path)
        tmp = self._atomic.__enter__()
        try:
            self._out = image.open_output(tmp, spec, self.path)
        except BaseException as exc:
            self._atomic.__exit__(type(exc), exc, exc.__traceback__)
            raise
        return self

    def put(self, bp: BandPixels) -> np.ndarray:
        from cg4render.io import image

        if not self.format.linear:  # encode the covered pixels; the background is one colour
            h, w = bp.band.shape
            if self._background_code is None:
                tile = np.broadcast_to(self.background, (1, 64, 3))
                self._background_code = image.png_pixels(tile, self.linear,
                                                         self.bit_depth)[0, 0]
            band = np.empty((h * w, 3), self._background_code.dtype)
            band[:] = self._background_code
            band[bp.pixels] = image.png_pixels(bp.over(self.background)[None], self.linear,
                                               self.bit_depth)[0]
            return band.reshape(h, w, 3)
        rgb = dense_rgb(bp, self.background)
        if not self.format.aovs:
            return np.ascontiguousarray(rgb, np.float32)
        alpha, depth, face, obj = dense_buffers(bp, self.depth_dtype, self.object_face_start)
        return image.exr_pixels(rgb, alpha, depth,
                                mesh_local_rows(face, obj, self.object_face_start), obj)

    def commit(self, band: Band, payload: np.ndarray) -> None:
        from cg4render.errors import UserError

        if band.y0 != self.next_row:  # scanline files are written top to bottom
            raise RuntimeError(f"band at row {band.y0} arrived before row {self.next_row}")
        if not self._out.write_scanlines(band.y0, band.y1, 0, payload):
            raise UserError(f"write failed: {self._out.geterror()}", self.path)
        self.next_row = band.y1

    def __exit__(self, kind, exc, tb):
        from cg4render.errors import UserError

        out, self._out = self._out, None
        if out is None:
            closed = True
        elif kind is None:
            closed = out.close()
        else:  # the file is discarded: libpng's complaint about missing rows is noise
            with silenced_stderr():
                closed = out.close()
        error = None
        if kind is None and self.next_row != self.height:
            error = RuntimeError(f"only {self.next_row} of {self.height} rows were written")
        elif kind is None and closed is False:
            error = UserError(f"write failed: {out.geterror()}", self.path)
        if kind is None and error is None:
            self._atomic.__exit__(None, None, None)          # rename into place
            return False
        failure = exc if kind is not None else error
        self._atomic.__exit__(type(failure), failure, failure.__traceback__)  # remove tmp
        if error is not None:
            raise error
        return False
