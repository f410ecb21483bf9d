"""Where finished bands go: into whole-image buffers, or straight into the output file.

Streaming bands to the file with OpenImageIO scanline writes bounds memory by the band
size instead of the image size (a 16384 x 16384 PNG never exists as one float array);
the assembled buffers are for callers that want the whole image (tests, compare,
halftoning). Both fill a band's empty pixels with the same background, so a streamed
file holds the same bytes as one written whole.
"""

from __future__ import annotations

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
    rgb : (m, 3) float32 linear colour; face : (m,) int64; depth : (m,) float (w), None:
        not computed (with coverage, for a sink whose `wants_depth` is false)
    coverage : (m,) float32 covered fraction of each pixel's samples, None: all covered
        (one sample per pixel). With coverage, rgb is premultiplied (colour times
        coverage, the box filter's sum over covered samples) and face/depth are the
        central sample's (-1 / +inf where it is not covered).
    mixed : (m,) bool, with coverage: an edge pixel (see samples.edge_pixels), None: not
        computed (a sink whose `wants_edges` is false)
    alpha : (m,) float32 coverage (1 - prod kt with transmitting surfaces), None: all 1
    layers : (m,) int64 surfaces composited at each pixel, None: one each

    Through coloured glass (kt per channel) alpha, or coverage with samples, is (m, 3),
    one per channel; the single alpha of a file is then their mean.
    """

    band: Band
    pixels: np.ndarray
    rgb: np.ndarray
    face: np.ndarray
    depth: np.ndarray
    coverage: np.ndarray | None = None
    mixed: np.ndarray | None = None
    alpha: np.ndarray | None = None
    layers: np.ndarray | None = None

    def over(self, background: np.ndarray) -> np.ndarray:
        """(m, 3) float32 colour over the background: rgb + (1 - coverage) background
        (a composite through glass already holds its background)."""
        if self.coverage is None:
            return self.rgb
        c = self.coverage
        return self.rgb + (1.0 - (c if c.ndim == 2 else c[:, None])) * background

    def covered_alpha(self):
        """(m,) or scalar alpha of the covered pixels: the sample coverage, or
        1 - prod kt through glass (the mean of the channels' through coloured glass),
        else 1."""
        alpha = self.coverage if self.coverage is not None else self.alpha
        if alpha is None:
            return np.float32(1.0)
        return alpha.mean(axis=1, dtype=np.float32) if alpha.ndim == 2 else alpha

    def channel_alpha(self):
        """(m, 3) float32 alpha per channel (1 - prod kt_c through coloured glass; the
        one alpha in each channel otherwise)."""
        alpha = self.coverage if self.coverage is not None else self.alpha
        if alpha is None:
            return np.ones((len(self.pixels), 3), np.float32)
        return alpha if alpha.ndim == 2 else np.repeat(alpha[:, None], 3, axis=1)


def dense_rgb(bp: BandPixels, background: np.ndarray) -> np.ndarray:
    """(h, w, 3) float32 band for EXR: the background, and the shaded colour where covered.

    With coverage (samples > 1) the band is premultiplied: empty pixels 0, partly
    covered ones the covered samples' share (OpenEXR's convention, A = coverage).
    """
    return covered_over_fill(bp, bp.rgb, background if bp.coverage is None else 0.0,
                             np.float32)


def dense_over(bp: BandPixels, background: np.ndarray) -> np.ndarray:
    """(h, w, 3) float32 band over the background, as a PNG holds it (with samples the
    premultiplied colour plus (1 - coverage) background; `dense_rgb` is the EXR's)."""
    return covered_over_fill(bp, bp.over(background), background, np.float32)


def dense_channel_alpha(bp: BandPixels) -> np.ndarray:
    """(h, w, 3) float32 alpha per channel (EXR AR, AG, AB): 0 where empty."""
    return covered_over_fill(bp, bp.channel_alpha(), 0.0, np.float32)


def dense_layers(bp: BandPixels) -> np.ndarray:
    """(h, w) float32 surfaces composited per pixel: 0 where empty, 1 where opaque."""
    h, w = bp.band.shape
    layers = np.zeros(h * w, np.float32)
    layers[bp.pixels] = 1 if bp.layers is None else bp.layers
    return layers.reshape(h, w)


def mesh_local_rows(face: np.ndarray, obj: np.ndarray, object_face_start: np.ndarray):
    """The face's row in its own mesh (EXR primid): scene-wide face index minus the first
    face of its object. face, obj : (...) int64, -1 where empty -> (...) int64, -1 empty."""
    start = np.asarray(object_face_start, np.int64)
    return np.where(face >= 0, face - start[np.maximum(obj, 0)], -1)


def dense_buffers(bp: BandPixels, depth_dtype, object_face_start: np.ndarray):
    """(h, w) alpha (float32), depth (+inf empty), face and object id (-1 empty)."""
    h, w = bp.band.shape
    alpha = np.zeros(h * w, np.float32)
    alpha[bp.pixels] = bp.covered_alpha()
    depth = np.full(h * w, np.inf, depth_dtype)
    depth[bp.pixels] = bp.depth
    face = np.full(h * w, -1, np.int64)
    face[bp.pixels] = bp.face
    obj = np.full(h * w, -1, np.int64)
    obj[bp.pixels] = np.searchsorted(object_face_start, bp.face, side="right") - 1
    return tuple(a.reshape(h, w) for a in (alpha, depth, face, obj))


def covered_over_fill(bp: BandPixels, covered: np.ndarray, fill, dtype) -> np.ndarray:
    """(h, w, 3) band of `dtype`: `fill` ((3,) or a scalar) everywhere, then `covered`
    (m, 3) at the band's covered pixels."""
    h, w = bp.band.shape
    band = np.empty((h, w, 3), dtype)
    fill_rows(band, fill)
    band.reshape(-1, 3)[bp.pixels] = covered
    return band


def fill_rows(rows: np.ndarray, value: np.ndarray) -> None:
    """rows (h, w, c) set to value ((c,) or a scalar): the first row by broadcast, the others copied
    from it (a contiguous copy, several times faster than broadcasting (c,) to every pixel)."""
    if len(rows):
        rows[0] = value
        rows[1:] = rows[0]


class ImageAssembler:
    """Collects bands into whole-image arrays (rgb, alpha and, if kept, depth/face/obj;
    the EXR's `layers` and AR, AG, AB if `layers` / `coloured`, as ScanlineWriter's).

    `put` runs on the worker threads: bands own disjoint rows, so no lock is needed.
    """

    STAGE = None  # nothing to time in `commit`

    def __init__(self, width: int, height: int, background, keep_buffers: bool,
                 depth_dtype, object_face_start, layers: bool = False,
                 coloured: bool = False):
        self.background = np.asarray(background, np.float32)
        self.keep = keep_buffers
        # BandPixels.depth and .mixed are kept, so they are computed (samples > 1)
        self.wants_depth = self.wants_edges = keep_buffers
        self.depth_dtype, self.object_face_start = depth_dtype, object_face_start
        self.rgb = np.empty((height, width, 3), np.float32)
        self.alpha = np.empty((height, width), np.float32)
        self.depth = np.empty((height, width), depth_dtype) if keep_buffers else None
        self.face = np.empty((height, width), np.int64) if keep_buffers else None
        self.obj = np.empty((height, width), np.int64) if keep_buffers else None
        self.mixed = np.empty((height, width), bool) if keep_buffers else None
        self.layers = np.empty((height, width), np.float32) if layers else None
        self.channel_alpha = np.empty((height, width, 3), np.float32) if coloured else None

    def put(self, bp: BandPixels):
        rows = slice(bp.band.y0, bp.band.y1)
        fill_rows(self.rgb[rows], self.background)
        rgb = self.rgb[rows].reshape(-1, 3)        # views of the band's rows
        rgb[bp.pixels] = bp.over(self.background)
        alpha = self.alpha[rows].reshape(-1)
        alpha[:] = 0.0
        alpha[bp.pixels] = bp.covered_alpha()
        if self.keep:
            _, self.depth[rows], self.face[rows], self.obj[rows] = dense_buffers(
                bp, self.depth_dtype, self.object_face_start)
            mixed = self.mixed[rows].reshape(-1)
            mixed[:] = False
            if bp.mixed is not None:
                mixed[bp.pixels] = bp.mixed
        if self.layers is not None:
            self.layers[rows] = dense_layers(bp)
        if self.channel_alpha is not None:
            self.channel_alpha[rows] = dense_channel_alpha(bp)
        return None

    def commit(self, band: Band, payload) -> None:
        """Called in band order on the main thread (nothing left to do)."""


class RowWriter:
    """Rows, top to bottom, into one image file through OpenImageIO scanlines, atomically.

    The file is written to a temporary name (cg4render.io.image.atomic_path), verified
    and renamed into place only when every row has been written; otherwise, and on
    any error, the temporary file is removed and the old file stays.
    """

    def __init__(self, path: str, spec):
        self.path, self.spec = path, spec
        self.next_row = 0
        self._atomic = self._out = None

    def __enter__(self):
        from cg4render.io import image

        self._atomic = image.atomic_path(self.path)
        tmp = self._atomic.__enter__()
        try:
            self._out = image.open_output(tmp, self.spec, self.path)
        except BaseException as exc:
            self._atomic.__exit__(type(exc), exc, exc.__traceback__)
            raise
        return self

    def write(self, y0: int, rows: np.ndarray) -> None:
        """rows : (n, width, channels) of the file's pixel type, for rows y0 .. y0 + n - 1."""
        from cg4render.errors import UserError

        if y0 != self.next_row:  # scanline files are written top to bottom
            raise RuntimeError(f"rows from {y0} arrived before row {self.next_row}")
        if not self._out.write_scanlines(y0, y0 + len(rows), 0, np.ascontiguousarray(rows)):
            raise UserError(f"write failed: {self._out.geterror()}", self.path)
        self.next_row = y0 + len(rows)

    def __exit__(self, kind, exc, tb):
        from cg4render.errors import UserError
        from cg4render.io.image import native_stderr_silenced

        out, self._out = self._out, None
        complete = self.next_row == self.spec.height
        closed = True
        if out is not None and kind is None and complete:
            closed = out.close()
        elif out is not None:  # an unfinished file: libpng complains as it closes it
            with native_stderr_silenced():
                out.close()
        error = None
        if kind is None and not complete:
            error = RuntimeError(f"only {self.next_row} of {self.spec.height} rows were written")
        elif kind is None and closed is False:
            error = UserError(f"write failed: {out.geterror()}", self.path)
        if kind is None and error is None:
            self._atomic.__exit__(None, None, None)          # verify, rename into place
            return False
        failure = exc if kind is not None else error
        self._atomic.__exit__(type(failure), failure, failure.__traceback__)  # remove tmp
        if error is not None:
            raise error
        return False


def output_spec(width: int, height: int, fmt, bit_depth: int = 8, layers: bool = False,
                coloured: bool = False):
    """The ImageSpec of a render's file in OutputFormat `fmt`: the EXR channels float with
    the AOVs (and `layers`, and the per-channel alphas of coloured glass, if asked),
    float RGB for other linear formats, else 8/16-bit RGB codes."""
    from cg4render.io import image

    if fmt.aovs:
        channels = image.exr_channels(layers, coloured)
        return image.pixel_spec(width, height, len(channels), np.float32, channels,
                                image.EXR_EXTRA)
    if fmt.linear:
        return image.pixel_spec(width, height, 3, np.float32)
    return image.pixel_spec(width, height, 3, np.uint8 if bit_depth == 8 else np.uint16,
                            extra=image.PNG_EXTRA)


class ScanlineWriter:
    """Streams bands, in order, into an image file (any OUTPUT_FORMATS) through a RowWriter.

    `put` encodes a band on its worker thread; `commit` writes it on the main thread.
    layers : an EXR also gets the `layers` channel (scenes with transmitting surfaces).
    coloured : an EXR also gets AR, AG, AB, the alpha of each channel (coloured glass).
    """

    STAGE = stages.WRITE  # the Stats stage that `commit` times

    def __init__(self, path: str, width: int, height: int, background, linear: bool,
                 bit_depth: int, depth_dtype, object_face_start, layers: bool = False,
                 coloured: bool = False):
        self.path, self.width, self.height = path, width, height
        self.background = np.asarray(background, np.float32)
        self.linear, self.bit_depth = linear, bit_depth
        self.depth_dtype, self.object_face_start = depth_dtype, object_face_start
        from cg4render.io.image import format_of

        self.format = format_of(path)
        self.layers = layers and self.format.aovs
        self.coloured = coloured and self.format.aovs
        # an EXR holds the depth (BandPixels.depth, computed only if wanted); no file
        # holds the edge pixels
        self.wants_depth, self.wants_edges = self.format.aovs, False
        self._rows = RowWriter(path, output_spec(width, height, self.format, bit_depth,
                                                 self.layers, self.coloured))
        self._background_code = None

    def __enter__(self):
        self._rows.__enter__()
        return self

    def put(self, bp: BandPixels) -> np.ndarray:
        from cg4render.io import image

        if not self.format.linear:  # encode the covered pixels; the background is one colour
            if self._background_code is None:
                tile = np.broadcast_to(self.background, (1, 64, 3))
                self._background_code = image.png_pixels(tile, self.linear,
                                                         self.bit_depth)[0, 0]
            covered = image.png_pixels(bp.over(self.background)[None], self.linear,
                                       self.bit_depth)[0]
            return covered_over_fill(bp, covered, self._background_code,
                                     self._background_code.dtype)
        rgb = dense_rgb(bp, self.background)
        if not self.format.aovs:
            return np.ascontiguousarray(rgb, np.float32)
        alpha, depth, face, obj = dense_buffers(bp, self.depth_dtype, self.object_face_start)
        return image.exr_pixels(rgb, alpha, depth,
                                mesh_local_rows(face, obj, self.object_face_start), obj,
                                dense_layers(bp) if self.layers else None,
                                dense_channel_alpha(bp) if self.coloured else None)

    def commit(self, band: Band, payload: np.ndarray) -> None:
        self._rows.write(band.y0, payload)

    def __exit__(self, kind, exc, tb):
        return self._rows.__exit__(kind, exc, tb)
