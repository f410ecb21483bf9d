"""The one sRGB transfer pair (cg4render.color.models) against the curve written out by hand.

Every image path (the PNG writer, imgdiff, the golden plugin, halftone intensity, the
halftone reader) calls `srgb_encode` / `srgb_decode`; the bytes of their files depend
on the arithmetic being the same operations in the same precision as the reference
curves below, so the comparisons are bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from cg4render.color.models import srgb_decode, srgb_encode
from cg4render.io.image import png_pixels


def reference_encode(linear):
    """IEC 61966-2-1 encode of values clamped to [0, 1], in the input's own precision."""
    c = np.clip(linear, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def reference_decode(encoded):
    """IEC 61966-2-1 decode with the standard's knee 0.04045, for values in [0, 1]."""
    c = np.asarray(encoded, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def samples(dtype):
    """2^16 random values over [-0.25, 1.25] (both clamps taken), the knees, all 8-bit codes."""
    rng = np.random.default_rng(20261215)
    values = np.concatenate([
        rng.uniform(-0.25, 1.25, 1 << 16),
        [0.0, -0.0, 0.0031308, 0.04045, 1.0],
        np.arange(256) / 255.0,
    ])
    return values.astype(dtype)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_clamped_encode_is_the_reference_bit_for_bit(dtype):
    values = samples(dtype)
    ours = srgb_encode(values, clamp=True)
    expected = reference_encode(values)
    assert ours.dtype == expected.dtype == dtype
    assert ours.tobytes() == expected.tobytes()


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_encode_is_the_curve_over_every_value_bit_for_bit(dtype):
    """The power taken only above the knee gives the bits of the curve taken at every
    value and chosen by np.where: zeros (most of an image), signed zeros, the knee and
    its neighbours, subnormals, values beyond 1, infinities and NaN."""
    tiny = np.finfo(dtype).smallest_subnormal
    knee = dtype(0.0031308)
    special = np.array([0.0, -0.0, knee, np.nextafter(knee, dtype(0)),
                        np.nextafter(knee, dtype(1)), -knee, tiny, -tiny, 1.0, 7.5, -7.5,
                        np.inf, -np.inf, np.nan, -np.nan], dtype)
    values = np.concatenate([special, samples(dtype), np.zeros(1000, dtype)])
    values = np.random.default_rng(5).permutation(values)
    mag = np.abs(values)
    expected = np.copysign(np.where(mag <= 0.0031308, 12.92 * mag,
                                    1.055 * mag ** (1.0 / 2.4) - 0.055), values)
    ours = srgb_encode(values)
    assert ours.dtype == expected.dtype == dtype
    assert ours.tobytes() == expected.tobytes()


def test_png_codes_are_the_reference_codes():
    # the writer's float32 and float64 paths both give rint(encode(v) * 255) of the reference
    for dtype in (np.float32, np.float64):
        values = samples(dtype).reshape(1, -1, 1)
        expected = np.round(np.clip(reference_encode(values), 0.0, 1.0) * 255).astype(np.uint8)
        assert np.array_equal(png_pixels(values), expected)


def test_unclamped_encode_agrees_with_clamped_inside_the_unit_interval():
    values = samples(np.float64)
    inside = (values >= 0.0) & (values <= 1.0)
    assert np.array_equal(srgb_encode(values)[inside], srgb_encode(values, clamp=True)[inside])
    # outside, the curve continues as an odd function and is not clipped
    assert srgb_encode(-0.5) == -srgb_encode(0.5)
    assert srgb_encode(1.5) > 1.0


def test_decode_matches_the_reference_on_every_8_and_16_bit_code():
    for top in (255, 65535):
        codes = np.arange(top + 1) / top
        assert srgb_decode(codes).tobytes() == reference_decode(codes).tobytes()


def test_decode_matches_the_reference_off_the_knee_window():
    # the two knees (12.92 * 0.0031308 = 0.040449936 and 0.04045) differ by 6.4e-8;
    # between them the two branches differ by ~2e-9, under 1/500 of a 16-bit step there
    # (1 / 65535 / 12.92 = 1.2e-6 in linear)
    values = np.abs(samples(np.float64)) % 1.0
    window = (values > 12.92 * 0.0031308) & (values <= 0.04045)
    assert np.array_equal(srgb_decode(values)[~window], reference_decode(values)[~window])
    knee = np.array([12.92 * 0.0031308 + 1e-9])
    assert abs(srgb_decode(knee) - reference_decode(knee))[0] < 1e-8


def test_known_values():
    # 0.5 -> 1.055 * 0.5^(1/2.4) - 0.055 = 0.735357; 0.002 -> 12.92 * 0.002; 2 clamps to 1
    assert srgb_encode(np.array([0.0, 0.002, 0.5, 1.0, 2.0]), clamp=True) == pytest.approx(
        [0.0, 0.02584, 0.7353570, 1.0, 1.0], abs=1e-6)
    # code 128 -> ((128/255 + 0.055) / 1.055)^2.4 = 0.2158605
    assert srgb_decode(128 / 255) == pytest.approx(0.2158605, abs=1e-7)


def test_float32_is_computed_in_float32_and_float64_in_float64():
    assert srgb_encode(np.float32([0.5])).dtype == np.float32
    assert srgb_decode(np.float32([0.5])).dtype == np.float32
    assert srgb_encode([0.5]).dtype == np.float64
    assert srgb_encode(np.arange(3)).dtype == np.float64
