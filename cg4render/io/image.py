"""Image files through OpenImageIO: display files (PNG, TIFF, JPEG, ...: sRGB, 8 or 16
bit), EXR (linear float + AOVs) and Radiance HDR (linear float RGB).

Every file is written to a temporary name beside the target and renamed into place, so
a failed or interrupted render never leaves a half-written image nor replaces a good one.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import stat
import sys
import tempfile
import zlib
from dataclasses import dataclass

import numpy as np

from cg4render.color import models
from cg4render.errors import UserError
from cg4render.io.signals import raise_if_ended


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


def same_file(a: str, b: str) -> bool:
    """True if paths `a` and `b` name one file (equal once resolved, or the same inode)."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_distinct(outputs, inputs=None) -> None:
    """Refuse a command whose outputs would overwrite each other or one of its inputs.

    outputs : sequence of str, the files the command writes, in the order it names them
    inputs : dict of str -> str, what each input is ("scene file") -> its path
    """
    outputs = list(outputs)
    for i, out in enumerate(outputs):
        for earlier in outputs[:i]:
            if same_file(out, earlier):
                raise UserError(f"two outputs are one file ({earlier} and {out}): "
                                "choose different names", out)
        for what, path in (inputs or {}).items():
            if same_file(out, path):
                raise UserError(f"the output is the {what}: refusing to overwrite it", out)


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """The curve an 8/16-bit file stores: `cg4render.color.srgb_encode` clamped to [0, 1].

    float32 in, float32 arithmetic and out; anything else in float64.
    """
    return models.srgb_encode(linear, clamp=True)


def quantize(values: np.ndarray, bit_depth: int) -> np.ndarray:
    """[0, 1] floats -> uint8 / uint16, rounding to nearest."""
    top = (1 << bit_depth) - 1
    dtype = np.uint8 if bit_depth == 8 else np.uint16
    return np.round(np.clip(values, 0.0, 1.0) * top).astype(dtype)


@contextlib.contextmanager
def atomic_path(path: str, image: bool = True):
    """Yield a temporary path beside `path` (same extension); rename it into place on success.

    Before the rename the temporary file is verified (`verify_written`; `image` False
    for files Python writes itself: reports, JSON), so a full disk or a writer that
    failed without saying so keeps the old file; on any failure, and after SIGINT,
    SIGTERM or SIGHUP (cg4render.io.signals), the temporary file is removed. The file
    gets the permission bits of the file it replaces, else 0666 less the umask. Inside
    an `atomic_group`, the verified file waits for the group's rename.
    """
    folder = os.path.dirname(os.path.abspath(path))
    ext = os.path.splitext(path)[1]
    mode = output_mode(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path, ext), suffix=ext, dir=folder)
    except OSError as exc:
        raise UserError(f"cannot create a file beside it: {exc.strerror or exc}",
                        path) from None
    os.close(fd)
    try:
        yield tmp
        verify_written(tmp, path, image)
        raise_if_ended()
        group = _GROUP.get()
        if group is not None:
            group.append((tmp, path, mode))
            return
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise UserError(f"cannot write: {exc.strerror or exc}", path) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


# the pending (tmp, path, mode) renames of the atomic_group being written, if any
_GROUP: contextvars.ContextVar = contextvars.ContextVar("atomic_group", default=None)


@contextlib.contextmanager
def atomic_group():
    """Files written in the block (`atomic_path`) replace their targets together at its
    end, and only if every one was written and verified: if one fails, or a signal
    ends the block, every temporary file is removed and no old file is replaced (an
    image and its four CMYK plates). The renames follow one another, each atomic; only
    a failed rename itself (the files sit beside their targets) could leave a mix."""
    pending: list = []
    token = _GROUP.set(pending)
    try:
        yield
        raise_if_ended()
    except BaseException:
        for tmp, _, _ in pending:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise
    finally:
        _GROUP.reset(token)
    for k, (tmp, path, mode) in enumerate(pending):
        try:
            os.chmod(tmp, mode)
            os.replace(tmp, path)
        except OSError as exc:
            for left, _, _ in pending[k:]:
                with contextlib.suppress(OSError):
                    os.unlink(left)
            raise UserError(f"cannot write: {exc.strerror or exc}", path) from None


# mkstemp's random part: 8 characters
TEMP_RANDOM = 8


def temp_prefix(path: str, ext: str) -> str:
    """".NAME." for the temporary file, shortened so the name fits the folder's NAME_MAX."""
    name = os.path.basename(path)
    name_max = name_limit(path)
    prefix = f".{name}."
    if len(os.fsencode(prefix)) + TEMP_RANDOM + len(os.fsencode(ext)) > name_max:
        prefix = ".cg4render."
    return prefix


def name_limit(path: str) -> int:
    """The longest file name (bytes) the output's folder takes (NAME_MAX, 255 on Linux)."""
    try:
        return os.pathconf(os.path.dirname(os.path.abspath(path)), "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def output_mode(path: str) -> int:
    """Permission bits for `path`: those of the file it replaces, else 0666 less the umask."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        return 0o666 & ~current_umask()


def current_umask() -> int:
    """The process umask, read without changing it where /proc says it (Linux)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_END = b"IEND"
# bytes read at once while checking a chunk's CRC: bounds verify_written's memory
VERIFY_BLOCK = 1 << 20


def verify_written(tmp: str, path: str, image: bool = True) -> None:
    """Flush `tmp` to the disk and check that it is whole; UserError naming `path` if not.

    Some writers (OpenImageIO's PNG writer, through libpng) do not report a failed
    write: a full disk leaves a short or empty file. So every file is fsync'ed (late
    errors of the disk itself); an image must not be empty; a PNG is read back whole,
    chunk by chunk, checking each chunk's length and CRC-32 up to an IEND chunk that
    ends the file; an EXR has its header read back by OpenImageIO (whose EXR writer
    reports failed writes itself), as has any other image. The cost, one sequential
    read of the compressed file from the page cache, is measured in docs/stability.md.
    Files that are not images are written by Python, whose writes report a full disk.
    """
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
        size = os.fstat(fh.fileno()).st_size
        if not image:
            return
        if size == 0:
            raise UserError("write failed: the file is empty (is the disk full?)", path)
        is_png = tmp.lower().endswith(".png")
        problem = png_problem(fh, size) if is_png else header_problem(tmp)
    if problem:
        raise UserError(f"write failed: {problem} (is the disk full?)", path)


def png_problem(fh, size: int) -> str | None:
    """What is wrong with the PNG stream in `fh` (None if every chunk is whole).

    A chunk is a 4-byte big-endian length, a 4-byte type, the data and the CRC-32 of
    type and data (ISO/IEC 15948, section 5.3).
    """
    if fh.read(8) != PNG_SIGNATURE:
        return "not a PNG signature"
    at = 8
    while at + 12 <= size:
        head = fh.read(8)
        length = int.from_bytes(head[:4], "big")
        kind = head[4:]
        if at + 12 + length > size:
            return f"chunk at byte {at} runs past the end of the file"
        crc = zlib.crc32(kind)
        left = length
        while left:
            block = fh.read(min(left, VERIFY_BLOCK))
            if not block:
                return f"chunk at byte {at} is cut short"
            crc = zlib.crc32(block, crc)
            left -= len(block)
        if int.from_bytes(fh.read(4), "big") != crc:
            return f"chunk at byte {at} has a bad CRC"
        at += 12 + length
        if kind == PNG_END:
            return None if at == size else "bytes after the IEND chunk"
    return "the file ends before its IEND chunk"


def header_problem(tmp: str) -> str | None:
    """None if OpenImageIO reads the file's header back, else what it said."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(tmp)
    if inp is None:
        return f"cannot read it back ({oiio.geterror() or 'unreadable header'})"
    inp.close()
    return None


@contextlib.contextmanager
def native_stderr_silenced():
    """Point file descriptor 2 at /dev/null for the block: libpng prints its own lines
    ("No IDATs written into file") when an unfinished PNG is closed, or a cut one is
    read, and the one-line contract lets no such line through. Used around the native
    calls that may print."""
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def write_bytes(path: str, data: bytes) -> None:
    """Write `data` to `path` through a temporary file beside it (reports, plots, JSON)."""
    try:
        with atomic_path(path, image=False) as tmp, open(tmp, "wb") as fh:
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


# float values encoded at once: 2^17 (512 KiB of float32) keeps each of the sRGB curve's
# and the quantisation's passes in the CPU's cache, 2.5x faster than 2^22 values (whose
# temporaries are fresh memory each time), and bounds write_png's memory to the output
# image plus a few MB (a whole 16384^2 image at once peaked at 16 GB)
PNG_ENCODE_VALUES = 1 << 17


# PNG: zlib level 3 with the "up" row filter (png:filter 32): a 1920x1080 render deflates
# in about 30 ms and 14 % more bytes than libpng's default (level 6, adaptive filters,
# 115 ms); other formats ignore the png: attributes
PNG_EXTRA = {"png:compressionLevel": 3, "png:filter": 32}


def write_png(path: str, rgb: np.ndarray, linear: bool = False, bit_depth: int = 8) -> None:
    """rgb : (h, w, 3) linear float -> PNG (or any display format by the extension: TIFF,
    JPEG, ...), sRGB-encoded unless `linear`, values clamped."""
    write_pixels(path, png_pixels(rgb, linear, bit_depth), extra=PNG_EXTRA)


def png_pixels(rgb: np.ndarray, linear: bool = False, bit_depth: int = 8) -> np.ndarray:
    """rgb : (h, w, 3) linear float -> (h, w, 3) uint8/uint16, sRGB-encoded unless `linear`.

    Encoded PNG_ENCODE_VALUES values at a time (whole rows, or pieces of one long row),
    elementwise, so the bytes are those of encoding the whole image at once.
    """
    h, w, c = rgb.shape
    out = np.empty((h, w, c), np.uint8 if bit_depth == 8 else np.uint16)
    rows = max(1, PNG_ENCODE_VALUES // max(1, w * c))
    for y in range(0, h, rows):
        values = rgb[y:y + rows].reshape(-1)            # (k,) a view, or one band's copy
        codes = out[y:y + rows].reshape(-1)             # (k,) a view of the output
        for a in range(0, len(values), PNG_ENCODE_VALUES):
            piece = values[a:a + PNG_ENCODE_VALUES]
            encoded = np.clip(piece, 0.0, 1.0) if linear else srgb_encode(piece)
            codes[a:a + PNG_ENCODE_VALUES] = quantize(encoded, bit_depth)
    return out


def write_exr(path: str, rgb: np.ndarray, alpha: np.ndarray, depth: np.ndarray,
              face: np.ndarray, obj: np.ndarray, layers: np.ndarray | None = None,
              channel_alpha: np.ndarray | None = None) -> None:
    """Linear float R, G, B, A plus Z (eye-space depth), primid and objectid, then
    `layers` and AR, AG, AB if given (see exr_pixels).

    rgb : (h, w, 3); alpha, depth, face, obj : (h, w). Ids are stored as float
    (exact below 2^24) and are -1 where no surface is seen, where Z is +inf.
    """
    write_pixels(path, exr_pixels(rgb, alpha, depth, face, obj, layers, channel_alpha),
                 exr_channels(layers is not None, channel_alpha is not None), EXR_EXTRA)


EXR_CHANNELS = ("R", "G", "B", "A", "Z", "primid", "objectid")
# scenes with transmitting surfaces add a channel: how many surfaces each pixel composited
EXR_LAYERS = "layers"
# coloured glass adds OpenEXR's per-channel alphas
EXR_CHANNEL_ALPHAS = ("AR", "AG", "AB")
EXR_EXTRA = {"compression": "zip"}


def exr_channels(layers: bool, coloured: bool = False) -> tuple:
    """The EXR channel names, with the `layers` channel or without it, then AR, AG, AB
    if `coloured`."""
    return EXR_CHANNELS + ((EXR_LAYERS,) if layers else ()) + \
        (EXR_CHANNEL_ALPHAS if coloured else ())


def exr_pixels(rgb, alpha, depth, face, obj, layers=None, channel_alpha=None) -> np.ndarray:
    """(h, w, 7) float32 R, G, B, A, Z, primid, objectid (ids exact below 2^24), then
    layers (h, w) as an eighth channel if given, then channel_alpha (h, w, 3) as AR,
    AG, AB if given."""
    planes = [rgb, alpha[..., None], depth[..., None], face[..., None], obj[..., None]]
    if layers is not None:
        planes.append(layers[..., None])
    if channel_alpha is not None:
        planes.append(channel_alpha)
    return np.concatenate(planes, axis=2).astype(np.float32)


#: The largest image read whole: the render command's --max-pixels default.
MAX_IMAGE_PIXELS = 16384 * 16384


def read_pixels(path) -> tuple[np.ndarray, object]:
    """Read an image file as stored values, no colour conversion.

    Returns
    -------
    pixels : (h, w, c) float32
        An 8-bit file gives code / 255, a 16-bit one code / 65535, float files as stored;
        colour is not multiplied by alpha.
    spec : OpenImageIO.ImageSpec
    """
    import OpenImageIO as oiio

    path = os.fspath(path)
    check_image_file(path)
    # the stored values: a PNG's colour where alpha is 0 too (OpenImageIO would
    # premultiply by alpha on reading, and lose it, unless asked not to)
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)
    # libpng prints its own lines on a cut or damaged file; the error says it in one
    with native_stderr_silenced():
        buf = oiio.ImageBuf(path, 0, 0, config)
        spec = buf.spec()                  # the header only: pixels are read below
    if not buf.has_error and spec.width * spec.height * max(1, spec.depth) > MAX_IMAGE_PIXELS:
        raise UserError(f"image too large to read ({spec.width}x{spec.height}; at most "
                        f"{MAX_IMAGE_PIXELS} pixels)", path=path)
    with native_stderr_silenced():
        pixels = buf.get_pixels(oiio.FLOAT) if not buf.has_error else None
    if buf.has_error or pixels is None:
        message = buf.geterror().strip().splitlines()
        raise UserError(f"cannot read image: {message[-1] if message else 'unknown format'}",
                        path=path)
    pixels = np.asarray(pixels, dtype=np.float32)
    if pixels.ndim == 4:  # (d, h, w, c) volumes: only flat images are read
        if pixels.shape[0] != 1:
            raise UserError("volume images are not supported", path=path)
        pixels = pixels[0]
    return pixels, buf.spec()


def check_image_file(path: str) -> None:
    """UserError unless `path` is a regular file (or a link to one): a FIFO would block
    the reader forever, a device never ends."""
    if not os.path.exists(path):
        raise UserError("no such image file", path=path)
    if os.path.isdir(path):
        raise UserError("is a folder, not an image file", path=path)
    if not os.path.isfile(path):
        raise UserError("not a regular file (a FIFO, socket or device)", path=path)


def read_image(path) -> np.ndarray:
    """(h, w, c) float32 stored values of any image OpenImageIO reads (`read_pixels`)."""
    return read_pixels(path)[0]


@contextlib.contextmanager
def scanline_reader(path: str):
    """Open an image file to read rows by band; yield (spec, read_rows).

    read_rows(y0, y1) -> (y1 - y0, width, channels) float64 stored values (8/16-bit
    files scaled to [0, 1]). The file is closed when the block ends.
    """
    import OpenImageIO as oiio

    check_image_file(path)
    with native_stderr_silenced():
        inp = oiio.ImageInput.open(path)
    if inp is None:
        raise UserError(f"cannot read image: {oiio.geterror()}", path)
    spec = inp.spec()

    def read_rows(y0: int, y1: int) -> np.ndarray:
        with native_stderr_silenced():
            pixels = inp.read_scanlines(y0, y1, 0, 0, spec.nchannels, oiio.FLOAT)
        if pixels is None or not isinstance(pixels, np.ndarray):
            raise UserError(f"cannot read image pixels: {inp.geterror()}", path)
        return np.asarray(pixels, np.float64).reshape(y1 - y0, spec.width, -1)

    try:
        yield spec, read_rows
    finally:
        inp.close()
