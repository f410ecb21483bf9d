"""Image comparison by idiff's three-threshold rule via OpenImageIO: exact figures, not perceptual.

The rule (OpenImageIO's ``idiff``): a pixel *fails* when any of its channels differs
by more than ``fail``; the comparison fails when more than ``failpercent`` percent of
the pixels fail, or when any single channel value differs by more than ``hardfail``.
Errors are absolute differences of the stored values (for an 8-bit PNG, code / 255,
i.e. display-encoded values), exactly as ``idiff`` reads the two files.

Files with named channels (the renderer's EXR: R G B A Z primid objectid) are compared
channel by channel: colour channels (R, G, B, A, Y and any unnamed) under the rule above;
data channels by their own rule, a pixel differing when the values are not equal (equal
infinities are equal: Z is +inf on the background), for depth also not within
``DEPTH_RTOL``; a data channel fails when more than ``failpercent`` percent of its pixels
differ. NaN never matches.

``cg4render diff expected.png actual.png`` is the command-line face of this module.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, replace

import numpy as np

from cg4render.errors import UserError
from cg4render.io.image import check_distinct, quantize, read_pixels, write_pixels

# The OpenImageIO test suite's thresholds (testsuite/runtest.py), our defaults: one
# 8-bit code (1/255 = 0.0039) is tolerated everywhere, up to 0.02 % of the pixels may
# differ by up to three codes, and no value may differ by more than 0.012 (3 codes).
DEFAULT_FAIL = 0.004
DEFAULT_FAILPERCENT = 0.02
DEFAULT_HARDFAIL = 0.012

#: Channels compared by their values' own rule, not as colour: depth, then identifiers.
DEPTH_CHANNELS = ("Z", "depth", "Z.Z")
ID_CHANNELS = ("primid", "objectid", "id")

#: Two depths match within this relative difference (float32 depth keeps 6e-8; a float32
#: and a float64 core differ by up to ~1e-6 in depth).
DEPTH_RTOL = 1e-5


@dataclass(frozen=True)
class Thresholds:
    """idiff's three thresholds.

    Parameters
    ----------
    fail : float
        Per-value absolute difference above which a pixel fails.
    failpercent : float
        Percentage (0..100, not a fraction) of pixels allowed to fail.
    hardfail : float
        No value may differ by more than this (``inf`` disables it).
    """

    fail: float = DEFAULT_FAIL
    failpercent: float = DEFAULT_FAILPERCENT
    hardfail: float = DEFAULT_HARDFAIL

    def __post_init__(self):
        for name in ("fail", "failpercent", "hardfail"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value >= 0 and not math.isnan(value)):
                raise UserError(f"--{name} must be a number >= 0, not {value!r}")
        if self.failpercent > 100:
            raise UserError(f"--failpercent is a percentage (0..100), not {self.failpercent!r}")

    def allowed_failures(self, npixels: int) -> float:
        """Pixels allowed over `fail`: idiff's ``failpercent / 100 * npels`` (not rounded)."""
        return self.failpercent / 100.0 * max(npixels, 1)


@dataclass(frozen=True)
class DiffResult:
    """Every figure of one comparison (errors are absolute, over all channel values).

    ``mean_error`` and ``rms_error`` average over width * height * channels values;
    ``psnr`` is 20 log10(1 / rms) in dB (``inf`` for identical images); ``max_x``,
    ``max_y`` (row 0 at the top) and ``max_channel`` locate the first largest error;
    ``nfail`` and ``nhardfail`` count *pixels* with any channel over the threshold.
    """

    width: int
    height: int
    channels: int
    channel_names: tuple
    mean_error: float
    rms_error: float
    psnr: float
    max_error: float
    max_x: int
    max_y: int
    max_channel: int
    expected_at_max: tuple
    actual_at_max: tuple
    nfail: int
    nhardfail: int
    fail: float
    failpercent: float
    hardfail: float
    passed: bool
    #: one line per data channel (Z, ids) that differs: "Z: 12 pixels (0.5%) differ ..."
    channel_failures: tuple = ()

    @property
    def npixels(self) -> int:
        return self.width * self.height

    @property
    def allowed_failures(self) -> float:
        thresholds = Thresholds(self.fail, self.failpercent, self.hardfail)
        return thresholds.allowed_failures(self.npixels)

    def reason(self) -> str:
        """Why the rule failed ('' when it passed)."""
        reasons = []
        if self.nfail > self.allowed_failures:
            reasons.append(f"{self.nfail} pixels over fail {self.fail:g} is more than "
                           f"{self.failpercent:g}% of {self.npixels} pixels "
                           f"({self.allowed_failures:g} allowed)")
        if self.max_error > self.hardfail:
            reasons.append(f"max error {self.max_error:.6g} is over hardfail {self.hardfail:g} "
                           f"(channel {self.channel_names[self.max_channel]})")
        reasons.extend(self.channel_failures)
        return "; ".join(reasons)

    def format_report(self) -> str:
        """A few lines, like idiff's verbose report, ending in PASS or FAIL."""
        def pct(n):
            return 100.0 * n / max(self.npixels, 1)

        lines = [
            f"  {self.width} x {self.height}, {self.channels} channels",
            f"  mean error = {self.mean_error:.6g}",
            f"  RMS error  = {self.rms_error:.6g}",
            f"  PSNR       = {self.psnr:.6g} dB",
        ]
        if self.max_error > 0:
            where = (f" @ (x={self.max_x}, y={self.max_y}, "
                     f"{self.channel_names[self.max_channel]})"
                     f"  values {_fmt_values(self.expected_at_max)} vs "
                     f"{_fmt_values(self.actual_at_max)}")
        else:
            where = ""
        lines.append(f"  max error  = {self.max_error:.6g}{where}")
        lines.append(f"  {self.nfail} pixels ({pct(self.nfail):.3g}%) over fail {self.fail:g} "
                     f"(allowed: {self.failpercent:g}% = {self.allowed_failures:g} pixels)")
        lines.append(f"  {self.nhardfail} pixels ({pct(self.nhardfail):.3g}%) over hardfail "
                     f"{self.hardfail:g}")
        lines.append("PASS" if self.passed else f"FAIL: {self.reason()}")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        """Plain JSON-ready values (``inf`` PSNR becomes None)."""
        out = asdict(self)
        out["channel_names"] = list(self.channel_names)
        out["expected_at_max"] = list(self.expected_at_max)
        out["actual_at_max"] = list(self.actual_at_max)
        out["channel_failures"] = list(self.channel_failures)
        for key, value in out.items():
            if isinstance(value, float) and not math.isfinite(value):
                out[key] = None
        out["npixels"] = self.npixels
        return out


def _fmt_values(values) -> str:
    return ", ".join(f"{v:.7g}" for v in values)


def _as_image(array, what: str) -> np.ndarray:
    """(h, w) or (h, w, c) numbers -> (h, w, c) float32, refusing NaN / Inf."""
    image = np.asarray(array)
    if image.ndim == 2:
        image = image[:, :, None]
    if image.ndim != 3 or image.shape[2] < 1:
        raise UserError(f"{what}: expected an (h, w) or (h, w, c) image, got shape {image.shape}")
    if image.dtype.kind not in "fiub":
        raise UserError(f"{what}: expected numbers, got dtype {image.dtype}")
    image = image.astype(np.float32)
    if not np.isfinite(image).all():
        raise UserError(f"{what}: the image holds NaN or Inf values"
                        + (f" in channel {_first_bad_channel(image)}" if image.shape[2] > 1 else ""))
    return image


def _first_bad_channel(image: np.ndarray) -> str:
    bad = int(np.flatnonzero(~np.isfinite(image).all(axis=(0, 1)))[0])
    return ("R", "G", "B", "A")[bad] if image.shape[2] <= 4 else f"c{bad}"


def _image_buf(image: np.ndarray):
    import OpenImageIO as oiio

    h, w, c = image.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, c, oiio.FLOAT))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, c), np.ascontiguousarray(image))
    return buf


def compare_arrays(expected, actual, thresholds: Thresholds | None = None,
                   channel_names=None) -> DiffResult:
    """Compare two images with ``ImageBufAlgo.compare`` under the three-threshold rule.

    Parameters
    ----------
    expected, actual : (h, w) or (h, w, c) float
        Same shape. Values are compared as given (no colour conversion).
    thresholds : Thresholds, optional
        Defaults to ``Thresholds()`` (0.004, 0.02 %, 0.012).
    channel_names : sequence of str, optional
        For the report ("R", "G", "B", "A" by default).

    Returns
    -------
    DiffResult
    """
    from OpenImageIO import ImageBufAlgo

    thresholds = thresholds or Thresholds()
    a = _as_image(expected, "expected")
    b = _as_image(actual, "actual")
    if a.shape[:2] != b.shape[:2]:
        raise UserError(f"image sizes differ: {a.shape[1]}x{a.shape[0]} (expected) vs "
                        f"{b.shape[1]}x{b.shape[0]} (actual)")
    if a.shape[2] != b.shape[2]:
        raise UserError(f"channel counts differ: {a.shape[2]} (expected) vs {b.shape[2]} (actual)")
    h, w, c = a.shape
    if channel_names is None or len(channel_names) != c:
        channel_names = ("R", "G", "B", "A")[:c] if c <= 4 else tuple(f"c{i}" for i in range(c))
    # failthresh = fail counts nfail; warnthresh = hardfail counts pixels over hardfail
    hard = thresholds.hardfail if math.isfinite(thresholds.hardfail) else np.finfo(np.float32).max
    cr = ImageBufAlgo.compare(_image_buf(a), _image_buf(b), thresholds.fail, float(hard))
    npixels = w * h
    # idiff's rule: nfail > failpercent / 100 * npels, or maxerror > hardfail
    passed = not (cr.nfail > thresholds.allowed_failures(npixels)
                  or cr.maxerror > thresholds.hardfail)
    mx, my, mc = int(cr.maxx), int(cr.maxy), int(cr.maxc)
    return DiffResult(
        width=w, height=h, channels=c, channel_names=tuple(channel_names),
        mean_error=float(cr.meanerror), rms_error=float(cr.rms_error), psnr=float(cr.PSNR),
        max_error=float(cr.maxerror), max_x=mx, max_y=my, max_channel=mc,
        expected_at_max=tuple(float(v) for v in a[my, mx]),
        actual_at_max=tuple(float(v) for v in b[my, mx]),
        nfail=int(cr.nfail), nhardfail=int(cr.nwarn) if math.isfinite(thresholds.hardfail) else 0,
        fail=float(thresholds.fail), failpercent=float(thresholds.failpercent),
        hardfail=float(thresholds.hardfail), passed=bool(passed))


def is_data_channel(name: str) -> bool:
    """Whether a channel holds depth or identifiers (compared by value, not as colour)."""
    return name in DEPTH_CHANNELS or name in ID_CHANNELS or name.lower().endswith("id")


def channel_differences(expected: np.ndarray, actual: np.ndarray, name: str) -> int:
    """Pixels where a data channel differs. expected, actual : (h, w) float -> count.

    Equal values match, equal infinities included; depth also within DEPTH_RTOL of the
    larger magnitude; ids only when equal. NaN never matches.
    """
    same = expected == actual
    if name in DEPTH_CHANNELS:
        with np.errstate(invalid="ignore"):
            near = np.abs(expected - actual) <= DEPTH_RTOL * np.maximum(np.abs(expected),
                                                                         np.abs(actual))
        same |= np.isfinite(expected) & np.isfinite(actual) & near
    return int(np.count_nonzero(~same))


def select_channels(pixels: np.ndarray, names, wanted, path) -> tuple[np.ndarray, tuple]:
    """Pick channels by name. pixels : (h, w, c); wanted : names or None (all)."""
    names = tuple(names)
    if not wanted:
        return pixels, names
    missing = [n for n in wanted if n not in names]
    if missing:
        raise UserError(f"no channel {missing[0]!r} (channels: {', '.join(names)})", path=path)
    return pixels[..., [names.index(n) for n in wanted]], tuple(wanted)


def compare_files(expected_path, actual_path, thresholds: Thresholds | None = None,
                  channels=None) -> DiffResult:
    """Compare two image files channel by channel, read as ``idiff`` reads them.

    Colour channels go through `compare_arrays`; depth and id channels through
    `channel_differences`, failing when more than ``failpercent`` percent of pixels differ.

    channels : sequence of str, optional
        Only these channels, by name (``["R", "G", "B"]``); default all.
    """
    thresholds = thresholds or Thresholds()
    expected, spec = read_pixels(expected_path)
    actual, actual_spec = read_pixels(actual_path)
    expected, names = select_channels(expected, spec.channelnames, channels, expected_path)
    actual, actual_names = select_channels(actual, actual_spec.channelnames, channels,
                                           actual_path)
    if names != actual_names and len(names) == len(actual_names):
        raise UserError(f"channels differ: {', '.join(names)} (expected) vs "
                        f"{', '.join(actual_names)} (actual)")
    data = [k for k, n in enumerate(names) if is_data_channel(n)] if len(names) == len(
        actual_names) else []
    colour = [k for k in range(len(names)) if k not in data]
    if not colour:
        raise UserError("no colour channel to compare (choose some with --channels)")
    result = compare_arrays(expected[..., colour], actual[..., colour], thresholds,
                            channel_names=tuple(names[k] for k in colour))
    failures = []
    for k in data:
        if expected.shape[:2] != actual.shape[:2]:
            break  # compare_arrays has refused the sizes already
        count = channel_differences(expected[..., k], actual[..., k], names[k])
        if count > thresholds.allowed_failures(result.npixels):
            failures.append(f"channel {names[k]}: {count} pixels "
                            f"({100.0 * count / result.npixels:.3g}%) differ (allowed: "
                            f"{thresholds.failpercent:g}%)")
    if not failures:
        return result
    return replace(result, channel_failures=tuple(failures), passed=False)


def difference_image(expected, actual, gain: float | None = None) -> tuple[np.ndarray, float]:
    """Amplified absolute difference, for people to look at.

    Parameters
    ----------
    expected, actual : (h, w, c) float
    gain : float, optional
        Multiplier of |actual - expected|; by default 1 / max error, so the worst value
        is exactly 1 (white). Identical images give all zeros.

    Returns
    -------
    diff : (h, w, c) float32 in [0, 1] (not clamped when `gain` is given for EXR use)
    gain : float, the multiplier used
    """
    a = _as_image(expected, "expected")
    b = _as_image(actual, "actual")
    if a.shape != b.shape:
        raise UserError(f"images differ in shape: {a.shape} vs {b.shape}")
    absdiff = np.abs(b - a)  # (h, w, c)
    if gain is None:
        peak = float(absdiff.max()) if absdiff.size else 0.0
        gain = 1.0 / peak if peak > 0 else 1.0
    diff = absdiff * np.float32(gain)
    if a.shape[2] == 4:  # an alpha channel's difference stays visible: keep it opaque
        diff[:, :, 3] = 1.0
    return diff.astype(np.float32), float(gain)


def codes_to_float(codes: np.ndarray) -> np.ndarray:
    """8-bit codes -> the float32 values OpenImageIO (and so idiff) reads from a PNG of them.

    Converted by OpenImageIO itself (code * (1/255) in float32, which is not always
    the float32 nearest code / 255), so a reference read back compares with error 0.

    Parameters
    ----------
    codes : (h, w, c) uint8

    Returns
    -------
    (h, w, c) float32
    """
    import OpenImageIO as oiio

    codes = np.ascontiguousarray(codes, dtype=np.uint8)
    h, w, c = codes.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, c, oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, c), codes)
    return np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float32).reshape(h, w, c)


def write_image_atomic(path, pixels: np.ndarray, dtype: str = "uint8") -> None:
    """Write `pixels` ((h, w, c) float in [0, 1] for integer files) via a temp file + rename.

    For "uint8"/"uint16" the values are clamped to [0, 1] and rounded to the nearest
    code (rint(v * max), ties to even, as cg4render.io.image.quantize); no colour
    encoding happens here: pass encoded values.
    """
    path = os.fspath(path)
    image = _as_image(pixels, os.path.basename(path))
    if not os.path.splitext(path)[1]:
        raise UserError("the image file needs an extension (.png, .exr, ...)", path=path)
    if dtype in ("uint8", "uint16"):
        data = quantize(image, 8 if dtype == "uint8" else 16)
    else:
        data = image.astype(np.float32)
    try:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        write_pixels(path, data)
    except OSError as exc:
        raise UserError(f"cannot write image: {exc.strerror or exc}", path=path) from None


def write_difference(path, expected, actual, gain: float | None = None) -> float:
    """Write the amplified difference to `path` (8-bit PNG, or EXR float); return the gain."""
    diff, used = difference_image(expected, actual, gain)
    is_float = os.path.splitext(os.fspath(path))[1].lower() in (".exr", ".hdr", ".tif", ".tiff")
    write_image_atomic(path, diff, dtype="float" if is_float else "uint8")
    return used


def run_diff(expected_path, actual_path, thresholds: Thresholds, output=None,
             scale: float | None = None, channels=None) -> DiffResult:
    """Compare two files, optionally writing the difference image; the `diff` command's body."""
    if output:
        check_distinct([output], {"expected image": expected_path,
                                  "actual image": actual_path})
    if scale is not None and not 0 < scale < math.inf:
        raise UserError(f"--scale must be a finite number > 0, not {scale}")
    result = compare_files(expected_path, actual_path, thresholds, channels)
    if output:
        expected, spec = read_pixels(expected_path)
        actual, actual_spec = read_pixels(actual_path)
        expected, names = select_channels(expected, spec.channelnames, channels, expected_path)
        actual, _ = select_channels(actual, actual_spec.channelnames, channels, actual_path)
        # the picture is of the colour channels: depth is infinite where nothing was
        # drawn (inf - inf is NaN), and ids are labels, not amounts
        colour = [k for k, n in enumerate(names) if not is_data_channel(n)] or \
            list(range(len(names)))
        write_difference(output, expected[..., colour], actual[..., colour], scale)
    return result
