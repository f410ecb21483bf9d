"""PNG encoding in cache-sized pieces: the codes of encoding the whole image at once, for
any piece size (whole rows, pieces of one long row, a last short piece), either float
precision, 8 and 16 bits, sRGB and linear, strided input; a written PNG decodes to them."""

from __future__ import annotations

import numpy as np
import pytest

from cg4render.io import image


def whole_image_codes(rgb, linear, bit_depth):
    """The codes in one pass over the whole image (the reference)."""
    encoded = np.clip(rgb, 0.0, 1.0) if linear else image.srgb_encode(rgb)
    return image.quantize(encoded, bit_depth)


def test_values_outside_zero_to_one_are_clamped():
    rgb = np.array([[[-1.0, 0.0, 0.5], [1.0, 2.0, 1e30]]])
    assert image.png_pixels(rgb).tolist() == [[[0, 0, 188], [255, 255, 255]]]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("linear, bit_depth", [(False, 8), (False, 16), (True, 8), (True, 16)])
@pytest.mark.parametrize("piece", [1, 7, 96, 1 << 10, 1 << 17])
def test_pieces_give_the_whole_image_codes(monkeypatch, dtype, linear, bit_depth, piece):
    monkeypatch.setattr(image, "PNG_ENCODE_VALUES", piece)
    rng = np.random.default_rng(piece + bit_depth)
    for shape in [(1, 997, 3), (31, 17, 3), (64, 1, 3), (5, 300, 3)]:
        rgb = rng.uniform(-0.2, 1.2, shape).astype(dtype)
        rgb[rng.random(shape) < 0.1] = 0.0031308                    # the curve's knee
        codes = image.png_pixels(rgb, linear, bit_depth)
        expected = whole_image_codes(rgb, linear, bit_depth)
        assert codes.dtype == expected.dtype and np.array_equal(codes, expected)


def test_strided_input_gives_the_codes_of_its_copy(monkeypatch):
    monkeypatch.setattr(image, "PNG_ENCODE_VALUES", 50)
    rgb = np.random.default_rng(3).random((40, 60, 6), np.float32)[::2, ::3, 1:4]
    assert np.array_equal(image.png_pixels(rgb), image.png_pixels(rgb.copy()))
    assert np.array_equal(image.png_pixels(rgb), whole_image_codes(rgb, False, 8))


@pytest.mark.parametrize("bit_depth", [8, 16])
def test_a_written_png_decodes_to_its_codes(tmp_path, bit_depth):
    """Deflate at the writer's level and filter is lossless: the file holds the codes."""
    rgb = np.random.default_rng(bit_depth).random((67, 131, 3))
    path = str(tmp_path / "out.png")
    image.write_png(path, rgb, bit_depth=bit_depth)
    pixels, spec = image.read_pixels(path)
    top = (1 << bit_depth) - 1
    assert spec.width == 131 and spec.height == 67
    assert np.array_equal(np.round(pixels.astype(np.float64) * top).astype(np.int64),
                          image.png_pixels(rgb, bit_depth=bit_depth).astype(np.int64))
