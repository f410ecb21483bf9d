"""Halftone benchmark: run time of every method at 1920x1080 and mean FLIP against the continuous image.

Viewing model (stated once, used for every row):
- A viewing distance is given as pixels per degree (ppd) of the *source* image's pixel
  pitch. A grown 2x2/3x3 image shows the same picture on the same area, so its pixels
  are n times finer: ppd x n, and the reference is the continuous image with each
  pixel repeated n x n.
- Both images are blurred by a Gaussian of sigma = 0.5 arcmin (FWHM 1.18 arcmin, about
  the optical line spread of the eye with a 3 mm pupil), i.e. sigma_px = 0.5/60 x ppd,
  in linear light; then LDR-FLIP (OpenImageIO ImageBufAlgo.FLIP_diff, hdr=0, the same
  ppd) gives a per-pixel error in [0, 1], whose mean is reported.
- Two distances: 60 ppd (one source pixel subtends 1 arcmin, the acuity limit; e.g. a
  24-inch 1920-wide monitor at about 0.95 m) and 120 ppd (twice as far).

The source is the Phong-shaded bunny of scenes/halftone_bunny.yaml rendered at
1920x1080 (or `--image` a linear EXR / sRGB PNG, or `--synthetic` a closed-form sphere).
The black-and-white methods are scored against the continuous *luminance* image (they
cannot show colour), cmyk against the colour image. Run time is the best of
`--repeat` calls of apply_halftone on the same image (the run least disturbed by other
work on the machine).

    .venv/bin/python benchmarks/bench_halftone.py
    .venv/bin/python benchmarks/bench_halftone.py --image shaded.exr
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from cg4render.post import halftone as H  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENE = ROOT / "scenes" / "halftone_bunny.yaml"
BLUR_SIGMA_ARCMIN = 0.5
VIEWING_PPD = (60.0, 120.0)


def synthetic_scene(h: int, w: int) -> np.ndarray:
    """A Phong-lit sphere over a vertical gradient floor, linear RGB (h, w, 3).

    Stands in for a render when none is given: smooth shading from 0 to highlights
    above 1, soft edges, a dark background, all in closed form.
    """
    y, x = np.mgrid[0:h, 0:w] + 0.5
    r = 0.4 * h
    nx, ny = (x - 0.5 * w) / r, -(y - 0.5 * h) / r            # (h, w) sphere frame
    inside = nx * nx + ny * ny < 1.0
    nz = np.sqrt(np.clip(1.0 - nx * nx - ny * ny, 0.0, 1.0))
    light = np.array([-0.4, 0.5, 0.77])
    light /= np.linalg.norm(light)
    ndotl = np.clip(nx * light[0] + ny * light[1] + nz * light[2], 0.0, None)
    rz = 2.0 * ndotl * nz - light[2]                          # R . V with V = +z
    spec = np.where(ndotl > 0, np.clip(rz, 0, None) ** 40, 0.0)
    colour = np.array([0.8, 0.45, 0.25])
    sphere = 0.05 * colour + ndotl[..., None] * colour + 0.6 * spec[..., None]
    floor = (0.02 + 0.3 * (y / h) ** 2)[..., None] * np.array([0.6, 0.7, 0.9])
    return np.where(inside[..., None], sphere, floor)


def render_linear(scene: str, width: int, height: int) -> np.ndarray:
    """The Phong-shaded scene at width x height, linear RGB (h, w, 3) float64."""
    from cg4render.render import RenderOptions, render_scene
    from cg4render.scene import load_scene

    options = RenderOptions(shade="phong", width=width, height=height)
    return render_scene(load_scene(scene), options).rgb.astype(np.float64)


def read_linear(path: str) -> np.ndarray:
    """Read an image as linear RGB float64 (PNG/JPEG: sRGB-decoded; EXR: as stored)."""
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(path)
    if buf.has_error:
        raise SystemExit(f"cannot read {path}: {buf.geterror()}")
    rgb = buf.get_pixels(oiio.FLOAT)[..., :3].astype(np.float64)
    if buf.spec().format.basetype not in (oiio.FLOAT, oiio.HALF, oiio.DOUBLE):
        rgb = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    return rgb


def gaussian_blur(img: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur, edges clamped; img (h, w, c) float, sigma in pixels."""
    if sigma <= 0:
        return img
    radius = int(np.ceil(3.0 * sigma))
    taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    taps /= taps.sum()
    img = img.astype(np.float32)
    for axis in (0, 1):
        pad = [(0, 0)] * img.ndim
        pad[axis] = (radius, radius)
        padded = np.pad(img, pad, mode="edge")
        n = img.shape[axis]
        out = np.zeros_like(img)
        for k, weight in enumerate(taps):  # one whole-image step per tap, on views
            window = [slice(None)] * img.ndim
            window[axis] = slice(k, k + n)
            out += np.float32(weight) * padded[tuple(window)]
        img = out
    return img


def mean_flip(reference: np.ndarray, test: np.ndarray, ppd: float) -> float:
    """Mean LDR-FLIP of test against reference (both linear RGB), after the eye blur."""
    import OpenImageIO as oiio
    from OpenImageIO import ImageBufAlgo

    sigma = BLUR_SIGMA_ARCMIN / 60.0 * ppd
    ref = np.clip(gaussian_blur(reference, sigma), 0.0, 1.0).astype(np.float32)
    tst = np.clip(gaussian_blur(test, sigma), 0.0, 1.0).astype(np.float32)
    # untagged float buffers are taken as linear Rec.709, which they are
    result = ImageBufAlgo.FLIP_diff(oiio.ImageBuf(ref), oiio.ImageBuf(tst), hdr=0, ppd=ppd)
    if result.has_error:
        raise RuntimeError(result.geterror())
    return float(result.spec().get_float_attribute("FLIP:meanerror"))


def upsample(img: np.ndarray, n: int) -> np.ndarray:
    """Each pixel repeated n x n: the continuous image at a grown halftone's size."""
    return np.repeat(np.repeat(img, n, axis=0), n, axis=1) if n > 1 else img


def timed(fn, repeat: int):
    """(result of the last call, fastest of `repeat` calls in seconds)."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, min(times)


def cases(keep_size_rows: bool):
    """(label, halftone function of rgb, scored against colour?) for every row."""
    out = []
    for method in H.METHODS:
        out.append((method, lambda rgb, m=method: H.apply_halftone(rgb, m), method == "cmyk"))
        if keep_size_rows and method in ("2x2", "3x3"):
            out.append((f"{method} --keep-size",
                        lambda rgb, m=method: H.apply_halftone(rgb, m, keep_size=True), False))
    for method in ("bayer8", "floyd-steinberg"):
        out.append((f"{method}, srgb domain",
                    lambda rgb, m=method: H.apply_halftone(rgb, m, domain="srgb"), False))
    # a finer screen: dots half the size, 16-pixel cells instead of 64
    out.append(("cmyk, screen period 4 px",
                lambda rgb: H.cmyk_composite(H.cmyk_separations(rgb, period=4.0)), True))
    return out


def rows(rgb: np.ndarray, repeat: int, ppds, keep_size_rows: bool):
    """Yield (label, (H', W'), seconds, [mean FLIP per ppd])."""
    reference = H.clamp_rgb(rgb)
    # the black-and-white methods reproduce luminance: their reference is grey
    y = H.intensity_of(rgb)
    grey_reference = np.repeat(y[..., None], 3, axis=2)
    # baseline: a plain 0.5 threshold of the luminance, no halftone at all
    baseline = H.bilevel_rgb(y >= 0.5)
    yield ("threshold 0.5 (no halftone)", baseline.shape[:2], float("nan"),
           [mean_flip(grey_reference, baseline, p) for p in ppds])
    for label, halftone, colour in cases(keep_size_rows):
        out, seconds = timed(lambda: halftone(rgb), repeat)  # noqa: B023 (called here)
        n = out.shape[0] // rgb.shape[0]                     # cell size of a grown image
        ref = upsample(reference if colour else grey_reference, n) if ppds else None
        flips = [mean_flip(ref, out, p * n) for p in ppds]
        yield label, out.shape[:2], seconds, flips


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default=str(DEFAULT_SCENE),
                        help="scene to render with Phong shading as the source")
    parser.add_argument("--image", help="continuous source image (EXR linear, or sRGB PNG)")
    parser.add_argument("--synthetic", action="store_true",
                        help="a closed-form Phong sphere as the source (no renderer)")
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-flip", action="store_true", help="run times only")
    parser.add_argument("--no-keep-size-rows", action="store_true")
    args = parser.parse_args(argv)

    if args.image:
        rgb = read_linear(args.image)
        source = args.image
    elif args.synthetic:
        rgb = synthetic_scene(args.height, args.width)
        source = "synthetic Phong sphere (benchmarks/bench_halftone.py)"
    else:
        rgb = render_linear(args.scene, args.width, args.height)
        source = f"{Path(args.scene).name}, Phong"
    h, w = rgb.shape[:2]
    print(f"source: {source}, {w}x{h}; eye blur sigma {BLUR_SIGMA_ARCMIN} arcmin; "
          f"LDR-FLIP (OpenImageIO FLIP_diff, hdr=0); time: best of {args.repeat} runs")
    ppds = () if args.no_flip else VIEWING_PPD
    heads = [f"mean FLIP @ {p:g} ppd" for p in ppds]
    print("| method | output | time (s) |" + "".join(f" {h} |" for h in heads))
    print("|---|---|---:|" + "---:|" * len(heads))
    for label, shape, seconds, flips in rows(rgb, args.repeat, ppds,
                                             not args.no_keep_size_rows):
        t = "-" if seconds != seconds else f"{seconds:.3f}"
        cells = "".join(f" {f:.4f} |" for f in flips)
        print(f"| {label} | {shape[1]}x{shape[0]} | {t} |{cells}", flush=True)


if __name__ == "__main__":
    main()
