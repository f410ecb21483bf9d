"""Image files through OpenImageIO: display files (PNG, TIFF, JPEG, ...: sRGB, 8 or 16
bit), EXR (linear float + AOVs) and Radiance HDR (linear float RGB).

Every file is written to a temporary name beside the target and renamed into place, so
a failed or interrupted render never leaves a half-written image nor replaces a good one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from dataclasses import dataclass

import numpy as np

from cg4render.errors import UserError


@dataclass(frozen=True)
class OutputFormat:
    """How one file type is written.

    linear : float values as rendered (EXR, HDR); otherwise display codes, sRGB-encoded
    unless --linear, clamped to [0, 1]. bit_depths : the integer depths it holds.
    aovs : it also carries Z, primid and objectid (EXR).
    """

    linear: bool = False
    bit_depths: tuple = (8,)
    aovs: bool = False


#: The extensions we write (OpenImageIO picks the writer from the extension).
OUTPUT_FORMATS = {
    ".png": OutputFormat(bit_depths=(8, 16)),
    ".tif": OutputFormat(bit_depths=(8, 16)),
    ".tiff": OutputFormat(bit_depths=(8, 16)),
    ".ppm": OutputFormat(bit_depths=(8, 16)),
    ".jpg": OutputFormat(),
    ".jpeg": OutputFormat(),
    ".bmp": OutputFormat(),
    ".tga": OutputFormat(),
    ".exr": OutputFormat(linear=True, aovs=True),
    ".hdr": OutputFormat(linear=True),
}


def format_of(path: str) -> OutputFormat:
    """The OutputFormat of a path we can write (UserError otherwise)."""
    return OUTPUT_FORMATS[output_format(path)]


def output_format(path: str) -> str:
    """The file's format from its extension; UserError if it is not one we write."""
    ext = os.path.splitext(path)[1].lower()
    if ext not in OUTPUT_FORMATS:
        raise UserError(f"unsupported output format '{ext or '(no extension)'}' "
                        f"(use {', '.join(OUTPUT_FORMATS)})", path)
    return ext


def check_writable(path: str) -> None:
    """Fail before rendering if `path` cannot be written (missing folder, permissions)."""
    output_format(path)
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise UserError("output path is a folder", path)
    if not os.path.isdir(folder):
        raise UserError(f"output folder does not exist: {folder}", path)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserError(f"output folder is not writable: {folder}", path)
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise UserError("output file exists and is not writable", path)


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 sRGB transfer function of values clamped to [0, 1]."""
    c = np.clip(linear, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def quantize(values: np.ndarray, bit_depth: int) -> np.ndarray:
    """[0, 1] floats -> uint8 / uint16, rounding to nearest."""
    top = (1 << bit_depth) - 1
    dtype = np.uint8 if bit_depth == 8 else np.uint16
    return np.round(np.clip(values, 0.0, 1.0) * top).astype(dtype)


@contextlib.contextmanager
def atomic_path(path: str):
    """Yield a temporary path beside `path` (same extension); rename it into place on success."""
    folder = os.path.dirname(os.path.abspath(path))
    ext = os.path.splitext(path)[1]
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=ext,
                               dir=folder)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_bytes(path: str, data: bytes) -> None:
    """Write `data` to `path` through a temporary file beside it (reports, plots, JSON)."""
    try:
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            fh.write(data)
    except OSError as exc:
        raise UserError(f"cannot write: {exc.strerror or exc}", path) from None


def pixel_spec(width: int, height: int, channels: int, dtype, channel_names=None,
               extra=None):
    """The OpenImageIO ImageSpec of a (height, width, channels) array of `dtype`."""
    import OpenImageIO as oiio

    fmt = {np.dtype(np.uint8): oiio.UINT8, np.dtype(np.uint16): oiio.UINT16,
           np.dtype(np.float32): oiio.FLOAT}[np.dtype(dtype)]
    spec = oiio.ImageSpec(width, height, channels, fmt)
    if channel_names:
        spec.channelnames = tuple(channel_names)
    # OpenImageIO stamps EXR files with the time of writing; an empty DateTime is left
    # out, so the same render gives the same bytes
    spec.attribute("DateTime", "")
    for key, value in (extra or {}).items():
        spec.attribute(key, value)
    return spec


def open_output(tmp: str, spec, path: str):
    """An open OpenImageIO ImageOutput on `tmp`; UserErrors name the final `path`."""
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(tmp)
    if out is None:
        raise UserError(f"cannot write this format: {oiio.geterror()}", path)
    if not out.open(tmp, spec):
        raise UserError(f"cannot open for writing: {out.geterror()}", path)
    return out


def write_pixels(path: str, pixels: np.ndarray, channel_names=None, extra=None) -> None:
    """Write an (h, w, c) array with OpenImageIO (the format follows the extension)."""
    h, w, c = pixels.shape
    spec = pixel_spec(w, h, c, pixels.dtype, channel_names, extra)
    with atomic_path(path) as tmp:
        out = open_output(tmp, spec, path)
        ok = out.write_image(np.ascontiguousarray(pixels))
        out.close()
        if not ok:
            raise UserError(f"write failed: {out.geterror()}", path)


# rows of float temporaries encoded at once: bounds write_png's memory to the output
# image plus a few MB (a whole 16384^2 image at once peaked at 16 GB)
PNG_ENCODE_VALUES = 1 << 22


def write_png(path: str, rgb: np.ndarray, linear: bool = False, bit_depth: int = 8) -> None:
    """rgb : (h, w, 3) linear float -> PNG (or any display format by the extension: TIFF,
    JPEG, ...), sRGB-encoded unless `linear`, values clamped."""
    write_pixels(path, png_pixels(rgb, linear, bit_depth))


def png_pixels(rgb: np.ndarray, linear: bool = False, bit_depth: int = 8) -> np.ndarray:
    """rgb : (h, w, 3) linear float -> (h, w, 3) uint8/uint16, sRGB-encoded unless `linear`.

    Encoded band of rows by band of rows into the integer image (elementwise, so the
    bytes are the same as encoding the whole image at once).
    """
    h, w, c = rgb.shape
    out = np.empty((h, w, c), np.uint8 if bit_depth == 8 else np.uint16)
    rows = max(1, PNG_ENCODE_VALUES // max(1, w * c))
    for y in range(0, h, rows):
        band = rgb[y:y + rows]
        encoded = np.clip(band, 0.0, 1.0) if linear else srgb_encode(band)
        out[y:y + rows] = quantize(encoded, bit_depth)
    return out


def write_exr(path: str, rgb: np.ndarray, alpha: np.ndarray, depth: np.ndarray,
              face: np.ndarray, obj: np.ndarray) -> None:
    """Linear float R, G, B, A plus Z (eye-space depth), primid and objectid.

    rgb : (h, w, 3); alpha, depth, face, obj : (h, w). Ids are stored as float
    (exact below 2^24) and are -1 where no surface is seen, where Z is +inf.
    """
    write_pixels(path, exr_pixels(rgb, alpha, depth, face, obj), EXR_CHANNELS, EXR_EXTRA)


EXR_CHANNELS = ("R", "G", "B", "A", "Z", "primid", "objectid")
EXR_EXTRA = {"compression": "zip"}


def exr_pixels(rgb, alpha, depth, face, obj) -> np.ndarray:
    """(h, w, 7) float32 R, G, B, A, Z, primid, objectid (ids exact below 2^24)."""
    return np.concatenate([rgb, alpha[..., None], depth[..., None], face[..., None],
                           obj[..., None]], axis=2).astype(np.float32)


def read_image(path: str) -> np.ndarray:
    """(h, w, c) float32 pixels of any image OpenImageIO reads (8/16-bit scaled to [0, 1])."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise UserError(f"cannot read image: {oiio.geterror()}", path)
    try:
        pixels = inp.read_image(format=oiio.FLOAT)
    finally:
        inp.close()
    if pixels is None:
        raise UserError("cannot read image pixels", path)
    return np.asarray(pixels, dtype=np.float32)
