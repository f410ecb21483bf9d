"""Golden images of every halftone method on the bunny (scenes/halftone_bunny.yaml, 160x120).

The images are bilevel, so a pixel either matches (error 0) or flips (error 1). The
thresholds say so: a pixel fails when it differs by more than 0.5; at most 0.1 % of the
pixels may flip (threshold ties under last-ulp changes of the shading), and hardfail
is 1.0 so that a flip alone is not a hard failure. Floyd-Steinberg is chaotic: a
relative change of 1e-3 in the shading flips about 22 % of its pixels (1e-5 flips none),
so any real change to the shading needs `make golden` for it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cg4render.post import halftone as H

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "halftone_bunny.yaml"
BILEVEL = dict(fail=0.5, failpercent=0.1, hardfail=1.0)

CASES = [(m, False) for m in H.METHODS] + [("2x2", True), ("3x3", True)]


@pytest.fixture(scope="module")
def shaded_bunny():
    """The Phong-shaded bunny, (120, 160, 3) float32 linear, as the renderer hands it on."""
    from cg4render.render import RenderOptions, render_scene
    from cg4render.scene import load_scene

    return render_scene(load_scene(str(SCENE)), RenderOptions(shade="phong")).rgb


def golden_name(method, keep_size):
    return f"halftone/bunny_{method}{'_keep' if keep_size else ''}"


@pytest.mark.parametrize("method, keep_size", CASES,
                         ids=[golden_name(m, k).split("/")[1] for m, k in CASES])
def test_bunny_golden(golden, shaded_bunny, method, keep_size):
    out = H.apply_halftone(shaded_bunny.astype(np.float64), method, keep_size=keep_size)
    assert set(np.unique(out)) <= {0.0, 1.0}
    golden.check(out, golden_name(method, keep_size), **BILEVEL)


def test_bunny_cmyk_plates_golden(golden, shaded_bunny):
    """The four plates side by side, C M Y K, ink black on white paper."""
    seps = H.cmyk_separations(shaded_bunny.astype(np.float64))    # (h, w, 4)
    plates = np.concatenate([1.0 - seps[..., k] for k in range(4)], axis=1)[..., None]
    golden.check(plates, "halftone/bunny_cmyk_plates", **BILEVEL)


@pytest.mark.parametrize("method, keep_size", [("3x3", False), ("3x3", True),
                                               ("floyd-steinberg", False)])
def test_renderer_halftone_is_apply_halftone_of_phong(shaded_bunny, method, keep_size):
    """`--shade halftone` / `--halftone METHOD` in the renderer equal halftoning the
    Phong image: the pipeline hands the shaded image on unchanged."""
    from cg4render.render import RenderOptions, post_process, render_scene
    from cg4render.scene import load_scene

    options = RenderOptions(shade="halftone", halftone=None if method == "3x3" else method,
                            keep_size=keep_size)
    result = render_scene(load_scene(str(SCENE)), options)
    post_process(result, options)
    rendered = result.rgb
    expect = H.apply_halftone(shaded_bunny.astype(np.float64), method, keep_size=keep_size)
    assert np.array_equal(rendered, expect)


def test_bunny_mean_brightness_is_kept(shaded_bunny):
    """Whole-image check on a real render: the fraction on equals the mean luminance
    within 0.5/N + 0.01 for ordered methods, 0.01 for Floyd-Steinberg, and CMYK keeps
    each channel's mean within 0.02."""
    y = H.intensity_of(shaded_bunny)
    tol = {"2x2": 0.125, "3x3": 0.5 / 9, "bayer2": 0.125, "bayer4": 0.5 / 16,
           "bayer8": 0.5 / 64, "floyd-steinberg": 0.0}
    for method, t in tol.items():
        out = H.apply_halftone(shaded_bunny, method)
        assert abs(out[..., 0].mean() - y.mean()) <= t + 0.01, method
    cmyk = H.apply_halftone(shaded_bunny, "cmyk")
    assert np.allclose(cmyk.mean(axis=(0, 1)), H.clamp_rgb(shaded_bunny).mean(axis=(0, 1)),
                       atol=0.02)
