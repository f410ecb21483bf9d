"""pytest plugin for golden images under idiff's rule; 8-bit sRGB PNGs trade precision for review.

Use it from any project that has cg4render installed (the plugin is registered through
the ``pytest11`` entry point, so there is nothing to import)::

    def test_bunny(golden):
        image = render(...)                        # (h, w, 3) float, linear light
        golden.check(image, "bunny_phong")         # against golden/bunny_phong.png

Options: ``--update-golden`` (write missing or failing references, then pass),
``--golden-dir DIR`` (default ``<rootdir>/golden``, ini ``golden_dir``),
``--golden-results DIR`` (default ``<rootdir>/golden-results``, ini ``golden_results``).
Every test that uses the fixture gets the ``golden`` marker, so
``pytest -m golden --update-golden`` regenerates every reference.

How an image is stored (and compared), exactly:

1. NaN or Inf anywhere is an error (a renderer bug, never stored).
2. Values are clamped to [0, 1].
3. With ``linear=True`` (the default for arrays) colour channels are sRGB-encoded
   (IEC 61966-2-1); alpha (channel 2 of 2, or 4 of 4) is never encoded. With
   ``linear=False`` the values are taken as display-encoded already.
4. Codes are ``rint(v * 255)`` (nearest, ties to even: the renderer's own PNG
   quantisation) in 8 bits; the PNG holds 1-4 channels.

The actual image goes through the same steps before it is compared, so a reference
written and read back compares with error exactly 0, and an unchanged renderer passes
bit for bit. The comparison is ``ImageBufAlgo.compare`` on code / 255 values (what
``idiff`` sees on the two PNG files) under the rule of `cg4render.tools.imgdiff`.
"""

from __future__ import annotations

import os
import shlex
from dataclasses import dataclass, field
from pathlib import Path

import pytest

MARKER = "golden"
_SETTINGS = pytest.StashKey["GoldenSettings"]()


@dataclass
class GoldenSettings:
    """Session-wide settings and what happened (for the terminal summary)."""

    golden_dir: Path
    results_dir: Path
    update: bool
    invocation_dir: Path
    rootdir: Path
    update_command: str
    fail: float
    failpercent: float
    hardfail: float
    written: list = field(default_factory=list)
    failed: list = field(default_factory=list)


def pytest_addoption(parser):
    group = parser.getgroup("golden", "golden-image tests (cg4render.tools.golden)")
    group.addoption("--update-golden", action="store_true", default=False,
                    help="Write missing or failing golden references from this run's "
                         "images (and pass those checks).")
    group.addoption("--golden-dir", default=None, metavar="DIR",
                    help="Folder of golden reference PNGs [ini golden_dir; default "
                         "<rootdir>/golden].")
    group.addoption("--golden-results", default=None, metavar="DIR",
                    help="Where failing checks write actual / expected / diff images "
                         "[ini golden_results; default <rootdir>/golden-results].")
    parser.addini("golden_dir", "golden reference folder, relative to rootdir", default="golden")
    parser.addini("golden_results", "golden failure images folder, relative to rootdir",
                  default="golden-results")
    parser.addini("golden_update_command",
                  "command printed on failure that regenerates every reference "
                  "(default: pytest -m golden --update-golden)", default="")
    parser.addini("golden_fail", "default per-value fail threshold", default="0.004")
    parser.addini("golden_failpercent", "default percentage of pixels allowed over fail",
                  default="0.02")
    parser.addini("golden_hardfail", "default hard-fail maximum error", default="0.012")


def _resolve(option, ini_value, base: Path, invocation: Path) -> Path:
    """A command-line folder is relative to where pytest ran; an ini one to rootdir."""
    if option:
        return (invocation / option).resolve()
    return (base / ini_value).resolve()


def _ini_float(config, name) -> float:
    raw = config.getini(name)
    try:
        return float(raw)
    except (TypeError, ValueError):
        raise pytest.UsageError(f"ini option {name} must be a number, not {raw!r}") from None


def pytest_configure(config):
    config.addinivalue_line(
        "markers", f"{MARKER}: golden-image test (uses the `golden` fixture; added "
                   "automatically); `pytest -m golden --update-golden` regenerates them")
    rootdir = Path(str(config.rootpath))
    invocation = Path(str(config.invocation_params.dir))
    config.stash[_SETTINGS] = GoldenSettings(
        golden_dir=_resolve(config.getoption("golden_dir"), config.getini("golden_dir"),
                            rootdir, invocation),
        results_dir=_resolve(config.getoption("golden_results"),
                             config.getini("golden_results"), rootdir, invocation),
        update=bool(config.getoption("update_golden")),
        invocation_dir=invocation,
        rootdir=rootdir,
        update_command=config.getini("golden_update_command").strip(),
        fail=_ini_float(config, "golden_fail"),
        failpercent=_ini_float(config, "golden_failpercent"),
        hardfail=_ini_float(config, "golden_hardfail"),
    )


@pytest.hookimpl(tryfirst=True)  # before `-m` deselects, so `-m golden` sees the marker
def pytest_collection_modifyitems(config, items):
    for item in items:
        uses_fixture = "golden" in getattr(item, "fixturenames", ())
        if uses_fixture and item.get_closest_marker(MARKER) is None:
            item.add_marker(MARKER)


def pytest_report_header(config):
    settings = config.stash.get(_SETTINGS, None)
    if settings is None:
        return None
    mode = "update" if settings.update else "compare"
    return f"golden: {mode}, references in {settings.golden_dir}"


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    settings = config.stash.get(_SETTINGS, None)
    if settings is None:
        return
    if settings.written:
        terminalreporter.write_sep("-", f"golden: wrote {len(settings.written)} reference(s)")
        for path in settings.written:
            terminalreporter.write_line(f"  {_show(path, settings.invocation_dir)}")
    if settings.failed:
        where = _show(settings.results_dir, settings.invocation_dir)
        terminalreporter.write_sep(
            "-", f"golden: {len(settings.failed)} check(s) failed; images in {where}")
        terminalreporter.write_line(f"  accept them all: {_update_all(settings)}")


def _show(path: Path, base: Path) -> str:
    try:
        return os.path.relpath(path, base)
    except ValueError:  # another drive (Windows)
        return str(path)


def _update_all(settings: GoldenSettings) -> str:
    return settings.update_command or "python -m pytest -m golden --update-golden"


# -- storage: float image -> the 8-bit codes a golden PNG holds ------------------------

def encode_golden(image, linear: bool = True):
    """The exact stored form of an image.

    Parameters
    ----------
    image : (h, w) or (h, w, c) float, c in 1..4
    linear : bool
        True: colour channels are linear light and get sRGB-encoded; False: they are
        display values already. Alpha (the last of 2 or 4 channels) is never encoded.

    Returns
    -------
    codes : (h, w, c) uint8
        rint(clamp(v) * 255) of the (encoded) values.
    """
    import numpy as np

    from cg4render.tools.imgdiff import srgb_encode

    pixels = np.asarray(image)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if pixels.ndim != 3 or not 1 <= pixels.shape[2] <= 4:
        raise ValueError(f"golden images are (h, w) or (h, w, c) with c in 1..4, "
                         f"got shape {pixels.shape}")
    if pixels.dtype.kind not in "fiub":
        raise ValueError(f"golden images hold numbers, got dtype {pixels.dtype}")
    pixels = pixels.astype(np.float64)
    if not np.isfinite(pixels).all():
        raise ValueError("the image holds NaN or Inf values")
    values = np.clip(pixels, 0.0, 1.0)
    if linear:
        ncolour = values.shape[2] - (1 if values.shape[2] in (2, 4) else 0)
        values[:, :, :ncolour] = srgb_encode(values[:, :, :ncolour])
    return np.rint(values * 255.0).astype(np.uint8)


def _load_actual(image_or_path, linear):
    """Image or file -> (codes (h, w, c) uint8, description)."""
    import numpy as np

    from cg4render.tools.imgdiff import is_data_channel, read_image

    if isinstance(image_or_path, (str, os.PathLike)):
        pixels, spec = read_image(image_or_path)
        # a reference PNG holds colour: an EXR's Z and id channels are not part of it
        colour = [k for k, n in enumerate(spec.channelnames) if not is_data_channel(n)]
        pixels = pixels[..., colour[:4]]
        if linear is None:  # float files (EXR) hold linear light, integer files display codes
            linear = spec.format.basetype in _float_basetypes()
        return encode_golden(pixels, linear=linear), os.fspath(image_or_path)
    linear = True if linear is None else linear
    return encode_golden(np.asarray(image_or_path), linear=linear), None


def _float_basetypes():
    import OpenImageIO as oiio

    return (oiio.FLOAT, oiio.HALF, oiio.DOUBLE)


class GoldenChecker:
    """The `golden` fixture: ``check(image_or_path, name, ...)`` against a reference PNG."""

    def __init__(self, settings: GoldenSettings, node):
        self._settings = settings
        self._node = node

    @property
    def golden_dir(self) -> Path:
        return self._settings.golden_dir

    @property
    def results_dir(self) -> Path:
        return self._settings.results_dir

    def reference_path(self, name: str) -> Path:
        return self._settings.golden_dir / f"{_check_name(name)}.png"

    def check(self, image_or_path, name: str, *, fail: float | None = None,
              failpercent: float | None = None, hardfail: float | None = None,
              linear: bool | None = None):
        """Compare an image with the reference ``<golden-dir>/<name>.png``.

        Parameters
        ----------
        image_or_path : (h, w, c) float array, or str / os.PathLike
            An array in [0, 1] (values outside are clamped), linear light unless
            ``linear=False``; or an image file (8/16-bit files are display values,
            float files such as EXR linear, unless `linear` says otherwise).
        name : str
            Reference name: letters, digits, ``_-.`` and ``/`` for subfolders.
        fail, failpercent, hardfail : float, optional
            idiff's thresholds on 0..1 display values (failpercent in percent);
            defaults from ini ``golden_fail`` (0.004), ``golden_failpercent`` (0.02),
            ``golden_hardfail`` (0.012).
        linear : bool, optional
            Whether colour values are linear light (then sRGB-encoded before storing).

        Returns
        -------
        cg4render.tools.imgdiff.DiffResult or None
            The comparison when it passed; None when ``--update-golden`` (re)wrote the
            reference. A failing comparison fails the test (pytest.fail), writing
            actual / expected / diff PNGs into the results folder.
        """
        from cg4render.errors import UserError
        from cg4render.tools.imgdiff import Thresholds, codes_to_float, compare_arrays, read_image

        s = self._settings
        thresholds = Thresholds(s.fail if fail is None else fail,
                                s.failpercent if failpercent is None else failpercent,
                                s.hardfail if hardfail is None else hardfail)
        reference = self.reference_path(name)
        try:
            codes, _ = _load_actual(image_or_path, linear)
        except (ValueError, UserError) as exc:
            pytest.fail(f"golden {name!r}: bad actual image: {exc}", pytrace=False)
        actual = codes_to_float(codes)  # exactly what reading a PNG of `codes` gives

        if not reference.is_file():
            if s.update:
                self._write_reference(name, reference, codes)
                return None
            self._fail(name, reference, codes, None,
                       f"golden reference {_show(reference, s.invocation_dir)} is missing")

        try:
            expected, _ = read_image(reference)
            result = compare_arrays(expected, actual, thresholds)
        except UserError as exc:
            if s.update:
                self._write_reference(name, reference, codes)
                return None
            self._fail(name, reference, codes, None,
                       f"golden {name!r} cannot be compared with "
                       f"{_show(reference, s.invocation_dir)}: {exc}")
        if result.passed:
            self._remove_stale_results(name)
            return result
        if s.update:
            self._write_reference(name, reference, codes)
            return None
        self._fail(name, reference, codes, (expected, actual, result),
                   f"golden {name!r} differs from {_show(reference, s.invocation_dir)}")

    # -- helpers -----------------------------------------------------------------------

    def _result_paths(self, name: str) -> dict:
        stem = self._settings.results_dir / _check_name(name)
        return {kind: stem.with_name(f"{stem.name}.{kind}.png")
                for kind in ("actual", "expected", "diff")}

    def _remove_stale_results(self, name: str) -> None:
        for path in self._result_paths(name).values():
            if path.is_file():
                path.unlink()

    def _write_reference(self, name: str, reference: Path, codes) -> None:
        """Write the reference; an earlier failed run's images of `name` go with it."""
        from cg4render.tools.imgdiff import write_image_atomic

        self._remove_stale_results(name)
        write_image_atomic(reference, codes.astype("float32") / 255.0, dtype="uint8")
        self._settings.written.append(reference)

    def _update_command(self) -> str:
        s = self._settings
        nodeid = self._node.nodeid
        file_part, sep, rest = nodeid.partition("::")
        target = _show(s.rootdir / file_part, s.invocation_dir) + sep + rest
        return f"python -m pytest --update-golden {shlex.quote(target)}"

    def _fail(self, name, reference, codes, comparison, headline):
        from cg4render.tools.imgdiff import write_difference, write_image_atomic

        s = self._settings
        paths = self._result_paths(name)
        self._remove_stale_results(name)
        write_image_atomic(paths["actual"], codes.astype("float32") / 255.0, dtype="uint8")
        lines = [headline]
        if comparison is not None:
            expected, actual, result = comparison
            write_image_atomic(paths["expected"], expected, dtype="uint8")
            gain = write_difference(paths["diff"], expected, actual)
            lines.append(result.format_report())
            lines.append(f"  thresholds: fail {result.fail:g}, "
                         f"failpercent {result.failpercent:g}%, hardfail {result.hardfail:g}")
            lines.append(f"  actual:   {_show(paths['actual'], s.invocation_dir)}")
            lines.append(f"  expected: {_show(paths['expected'], s.invocation_dir)}")
            lines.append(f"  diff:     {_show(paths['diff'], s.invocation_dir)} "
                         f"(|actual - expected| x {gain:.4g}: the worst value is white)")
        else:
            lines.append(f"  actual:   {_show(paths['actual'], s.invocation_dir)}")
        lines.append("If the new image is right, accept it:")
        lines.append(f"  {self._update_command()}")
        lines.append(f"  or every golden test: {_update_all(s)}")
        s.failed.append(name)
        pytest.fail("\n".join(lines), pytrace=False)


def _check_name(name: str) -> str:
    """Validate a reference name: a relative path of safe characters, no '..'."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"golden name must be a non-empty string, not {name!r}")
    if name.endswith(".png"):
        name = name[:-4]
    parts = name.split("/")
    ok = all(part and part not in (".", "..")
             and all(ch.isalnum() or ch in "_-.+=" for ch in part) for part in parts)
    if not ok:
        raise ValueError(f"golden name {name!r}: use letters, digits, '_-.+=' and '/' "
                         "between non-empty parts")
    return name


@pytest.fixture
def golden(request) -> GoldenChecker:
    """Compare images with golden references: ``golden.check(image_or_path, "name")``."""
    return GoldenChecker(request.config.stash[_SETTINGS], request.node)
