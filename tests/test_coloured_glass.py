"""Coloured glass: `opacity: [r, g, b]`, a transmission coefficient kt per channel.

Known answers use flat ambient-only materials (ka = 1, kd = ks = 0, white ambient), so a
surface's intensity is its colour and the over operator is worked out by hand per channel.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import render_text, write_scene
from test_transparency import ALGORITHMS, BG, centre, quads_scene, translucent_copy
from test_transparency_samples import assert_agrees_with_oracle, exr_planes

from cg4render import hsr as hsr_registry
from cg4render.render import RenderOptions, render_scene
from cg4render.scene import load_scene

ORANGE, WHITE = np.array([1, 0.5, 0]), np.ones(3)
KT = np.array([0.1, 0.5, 0.9])                    # opacity [0.9, 0.5, 0.1]
# orange glass (size 2, nearer) over an opaque white quad (size 1)
GLASS = [(0.5, 2, ORANGE, [0.9, 0.5, 0.1]), (0.0, 1, WHITE, 1)]


@pytest.fixture
def with_oracle(monkeypatch):
    monkeypatch.setitem(hsr_registry.REGISTRY, "oracle", "transparency_oracle")


@pytest.mark.parametrize("hsr", ALGORITHMS)
@pytest.mark.parametrize("samples", [1, 16])
def test_orange_glass_over_white_and_over_the_background(tmp_path, hsr, samples):
    """Per channel I = (1 - kt) C + kt I_behind: over the white quad (1, 0.75, 0.9), A = 1
    (the white quad is opaque); over the background (0.2, 0.4, 0.6) alone
    (0.92, 0.45, 0.54), A = the mean of 1 - kt = 0.5."""
    r = render_text(tmp_path, quads_scene(GLASS), hsr=hsr, shade="flat", samples=samples)
    rgb, alpha = centre(r)
    np.testing.assert_allclose(rgb, (1 - KT) * ORANGE + KT * WHITE, atol=1e-6)
    np.testing.assert_allclose(rgb, [1.0, 0.75, 0.9], atol=1e-6)
    assert abs(alpha - 1) < 1e-6
    np.testing.assert_allclose(r.rgb[24, 21], [0.92, 0.45, 0.54], atol=1e-6)
    assert abs(r.alpha[24, 21] - 0.5) < 1e-6


@pytest.mark.parametrize("samples", [1, 4])
def test_grey_glass_in_three_numbers_is_grey_glass(tmp_path, samples):
    """opacity: [0.5, 0.5, 0.5] renders as opacity: 0.5 (to float rounding)."""
    one = load_scene(translucent_copy(tmp_path, "cyclic", 0.5))
    three = load_scene(write_scene(tmp_path, open(one.path).read().replace(
        "opacity: 0.5", "opacity: [0.5, 0.5, 0.5]"), "three.yaml"))
    for hsr in ("abuffer", "painter"):
        options = RenderOptions(hsr=hsr, samples=samples, width=48, height=48)
        a, b = render_scene(one, options), render_scene(three, options)
        np.testing.assert_allclose(b.rgb, a.rgb, atol=1e-7, rtol=0)
        np.testing.assert_allclose(b.alpha, a.alpha, atol=1e-7, rtol=0)


@pytest.mark.parametrize("hsr", ALGORITHMS)
def test_coloured_glass_agrees_with_the_oracle(tmp_path, with_oracle, hsr):
    """Piercing triangles of coloured glass, at one sample and at 4 (msaa)."""
    path = translucent_copy(tmp_path, "pierce", 0.5)
    with open(path) as fh:
        text = fh.read().replace("opacity: 0.5", "opacity: [0.7, 0.4, 0.2]", 1)
    path = write_scene(tmp_path, text, "coloured.yaml")
    assert_agrees_with_oracle(path, hsr, "phong", 4, "msaa", 48, 48)
    assert_agrees_with_oracle(path, hsr, "phong", 1, "msaa", 48, 48)


def test_exr_holds_the_alpha_of_each_channel(tmp_path):
    """An EXR of coloured glass adds AR, AG, AB (OpenEXR's per-channel alphas): over the
    background alone 1 - kt = (0.9, 0.5, 0.1), A their mean; with 16 samples the RGB is
    premultiplied per channel, RGB + (1 - A_c) background = the PNG's composite."""
    import OpenImageIO as oiio

    from cg4render.render import render_to_file

    path = write_scene(tmp_path, quads_scene(GLASS), "glass.yaml")
    options = dict(hsr="zbuffer", shade="flat", samples=16)
    render_to_file(path, str(tmp_path / "glass.exr"), RenderOptions(**options))
    channel = exr_planes(tmp_path / "glass.exr")
    a_rgb = np.stack([channel[n] for n in ("AR", "AG", "AB")], axis=-1)
    rgb = np.stack([channel[n] for n in "RGB"], axis=-1)
    np.testing.assert_allclose(a_rgb[24, 21], 1 - KT, atol=1e-6)
    np.testing.assert_allclose(channel["A"], a_rgb.mean(axis=-1), atol=1e-6)
    composite = render_scene(load_scene(path), RenderOptions(**options))
    np.testing.assert_allclose(rgb + (1 - a_rgb) * BG, composite.rgb, atol=1e-6)
    grey = write_scene(tmp_path, quads_scene([(0.5, 2, ORANGE, 0.5)]), "grey.yaml")
    render_to_file(grey, str(tmp_path / "grey.exr"), RenderOptions(**options))
    assert "AR" not in oiio.ImageBuf(str(tmp_path / "grey.exr")).spec().channelnames


@pytest.mark.parametrize("samples", [1, 16])
def test_every_exr_writer_writes_the_same_channels(tmp_path, samples):
    """Coloured glass through each EXR writer: streamed bands (render_to_file), the
    whole image (render_scene + write_result, and the API's Image.save), the streamed
    halftone and the whole-image halftone (post_process + write_result). Each pair gives
    the same channel list (AR AG AB and `layers` included) and the same values
    (RGB premultiplied with samples: to float32 rounding; the rest exactly)."""
    import OpenImageIO as oiio

    import cg4render
    from cg4render.render import post_process, render_to_file, write_result

    path = write_scene(tmp_path, quads_scene(GLASS), "glass.yaml")

    def planes(out):
        names = oiio.ImageBuf(str(out)).spec().channelnames
        return names, exr_planes(out)

    for halftone in (None, "bayer4"):
        kw = dict(hsr="zbuffer", shade="flat", samples=samples, halftone=halftone)
        streamed, whole, saved = (tmp_path / f"{n}.exr" for n in ("streamed", "whole", "api"))
        render_to_file(path, str(streamed), RenderOptions(**kw))
        options = RenderOptions(**kw)
        result = render_scene(load_scene(path), options)
        post_process(result, options)
        write_result(str(whole), result, options)
        cg4render.render(path, **kw).save(saved)
        names, expected = planes(streamed)
        assert {"AR", "AG", "AB", "layers"} <= set(names)
        assert (expected["AR"] - expected["AB"]).max() > 0.7     # 0.9 - 0.1 over the bg
        for out in (whole, saved):
            got_names, got = planes(out)
            assert got_names == names, (halftone, out.name)
            for name in names:
                tol = 1e-6 if name in "RGB" and samples > 1 and not halftone else 0
                np.testing.assert_allclose(got[name], expected[name], atol=tol, rtol=0,
                                           err_msg=f"{halftone} {out.name} {name}")
