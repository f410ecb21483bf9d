"""Halftone methods: mean intensity, nesting, known patterns, Floyd-Steinberg against a plain loop."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cg4render.errors import UserError
from cg4render.post import halftone as H

ORDERED = ("2x2", "3x3", "bayer2", "bayer4", "bayer8")
CELLS = {"2x2": 4, "3x3": 9, "bayer2": 4, "bayer4": 16, "bayer8": 64}


def grey(h, w, value):
    """(h, w, 3) linear grey of luminance `value` (R = G = B, so Y = value)."""
    return np.full((h, w, 3), float(value))


def on_fraction(img):
    """Fraction of pixels on in a bilevel (H, W, 3) image whose channels agree."""
    assert np.array_equal(img[..., 0], img[..., 1]) and np.array_equal(img[..., 0], img[..., 2])
    return img[..., 0].mean()


# ---------------------------------------------------------------- interface

@pytest.mark.parametrize("method", H.METHODS)
def test_output_is_exactly_bilevel_float64(method):
    rng = np.random.default_rng(5)
    rgb = rng.random((13, 17, 3)) * 1.4 - 0.2  # beyond [0, 1] on both sides
    rgb[0, 0] = [np.nan, np.inf, -np.inf]
    out = H.apply_halftone(rgb, method)
    assert out.dtype == np.float64
    assert out.shape == H.output_shape(13, 17, method) + (3,)
    assert set(np.unique(out)) <= {0.0, 1.0}


def test_output_shape_grow_and_keep():
    rgb = grey(5, 7, 0.5)
    assert H.apply_halftone(rgb, "3x3").shape == (15, 21, 3)
    assert H.apply_halftone(rgb, "2x2").shape == (10, 14, 3)
    assert H.apply_halftone(rgb, "3x3", keep_size=True).shape == (5, 7, 3)
    assert H.apply_halftone(rgb, "bayer8", keep_size=False).shape == (5, 7, 3)


def test_unknown_method_names_the_valid_ones():
    with pytest.raises(UserError) as info:
        H.apply_halftone(grey(2, 2, 0.5), "bayer3")
    for name in H.METHODS:
        assert name in str(info.value)


@pytest.mark.parametrize("method", H.METHODS)
def test_same_input_same_bytes(method):
    rgb = np.random.default_rng(9).random((31, 29, 3))
    assert H.apply_halftone(rgb, method).tobytes() == H.apply_halftone(rgb.copy(), method).tobytes()


# ---------------------------------------------------------------- the classical patterns

def test_2x2_patterns_by_hand():
    # level k lights the pixels whose order entry is < k: [[0, 2], [3, 1]]
    expect = {
        0: [[0, 0], [0, 0]],
        1: [[1, 0], [0, 0]],
        2: [[1, 0], [0, 1]],   # a diagonal, not a line
        3: [[1, 1], [0, 1]],
        4: [[1, 1], [1, 1]],
    }
    for level, cell in expect.items():
        out = H.apply_halftone(grey(1, 1, level / 4), "2x2")
        assert np.array_equal(out[..., 0], np.array(cell, float)), level


def test_3x3_patterns_by_hand():
    # Foley et al. Fig. 13.9 order: centre first, then middle-left, bottom-middle, ...
    order = [(1, 1), (1, 0), (2, 1), (1, 2), (0, 2), (2, 0), (0, 0), (2, 2), (0, 1)]
    for level in range(10):
        cell = np.zeros((3, 3))
        for y, x in order[:level]:
            cell[y, x] = 1
        out = H.apply_halftone(grey(1, 1, level / 9), "3x3")
        assert np.array_equal(out[..., 0], cell), level


@pytest.mark.parametrize("method", ("2x2", "3x3"))
def test_patterns_nest(method):
    """A pixel on at level k is on at level k + 1, and each level adds exactly one pixel."""
    n2 = CELLS[method]
    cells = [H.apply_halftone(grey(1, 1, k / n2), method)[..., 0] for k in range(n2 + 1)]
    for k in range(n2):
        assert np.all(cells[k] <= cells[k + 1]), k
        assert cells[k + 1].sum() == cells[k].sum() + 1, k
    assert cells[0].sum() == 0 and cells[n2].sum() == n2


def test_bayer_matrices_are_permutations_and_recursive():
    assert np.array_equal(H.bayer_matrix(2), [[0, 2], [3, 1]])
    assert np.array_equal(H.bayer_matrix(4), [[0, 8, 2, 10], [12, 4, 14, 6],
                                              [3, 11, 1, 9], [15, 7, 13, 5]])
    for n in (2, 4, 8):
        b = H.bayer_matrix(n)
        assert sorted(b.ravel()) == list(range(n * n))


# ---------------------------------------------------------------- mean intensity

@pytest.mark.parametrize("method", ORDERED)
@pytest.mark.parametrize("keep_size", (False, True))
def test_constant_gets_nearest_level_exactly(method, keep_size):
    """Over whole cells the fraction on is the level nearest to I, exactly: round(I N) / N."""
    n2 = CELLS[method]
    for value in np.linspace(0.0, 1.0, 41):
        out = H.apply_halftone(grey(24, 24, value), method, keep_size=keep_size)
        level = np.floor(value * n2 + 0.5)
        assert on_fraction(out) == pytest.approx(level / n2, abs=1e-12), value
        assert abs(on_fraction(out) - value) <= 0.5 / n2 + 1e-12


def test_half_rounds_up_to_the_upper_level():
    # 3x3 at I = 0.5: I * 9 = 4.5, nearest level rounds half up to 5 -> 5 of 9 pixels on
    assert on_fraction(H.apply_halftone(grey(1, 1, 0.5), "3x3")) == pytest.approx(5 / 9)


@pytest.mark.parametrize("method", ("2x2", "3x3"))
def test_ramp_grown_each_cell_shows_its_pixels_level(method):
    """A 0..1 ramp: each pixel's n x n cell has round(I N) pixels on (grown patterns)."""
    n2 = CELLS[method]
    n = int(round(np.sqrt(n2)))
    ramp = np.linspace(0.0, 1.0, 101)[None, :]
    out = H.apply_halftone(np.repeat(np.repeat(ramp, 3, 0)[..., None], 3, 2), method)
    counts = out[..., 0].reshape(3, n, 101, n).sum(axis=(1, 3))  # (3, 101) per cell
    assert np.array_equal(counts, np.broadcast_to(np.floor(ramp * n2 + 0.5), counts.shape))


@pytest.mark.parametrize("method", ORDERED)
def test_ramp_kept_size_stairs_are_exact(method):
    """A staircase ramp, constant over cell-wide column bands: each band's whole cells
    have exactly the nearest level on (ordered dither / tiled cells)."""
    n = int(round(np.sqrt(CELLS[method])))
    steps = np.linspace(0.0, 1.0, 33)
    band = np.repeat(steps, n)[None, :]                              # (1, 33 n)
    rgb = np.repeat(np.repeat(band, 4 * n, 0)[..., None], 3, 2)     # (4 n, 33 n, 3)
    out = H.apply_halftone(rgb, method, keep_size=True)[..., 0]
    frac = out.reshape(4 * n, 33, n).mean(axis=(0, 2))              # (33,)
    assert np.allclose(frac, np.floor(steps * n * n + 0.5) / (n * n), atol=1e-12)


@pytest.mark.parametrize("method", ("bayer2", "bayer4", "bayer8", "3x3"))
def test_smooth_ramp_band_means(method):
    """A smooth horizontal ramp, dithered at its own size: the mean of each 64-column
    band is within 1/(2N) (nearest-level rounding per pixel) + 0.01 (partial tiles at
    band edges) of the band's mean intensity. Measured: bayer2 0.094, 3x3 0.028, bayer4/8 0."""
    w = 1024
    ramp = (np.arange(w) + 0.5) / w
    rgb = np.repeat(np.repeat(ramp[None, :], 64, 0)[..., None], 3, 2)
    out = H.apply_halftone(rgb, method, keep_size=True)[..., 0]
    n2 = CELLS[method]
    band_on = out.reshape(64, w // 64, 64).mean(axis=(0, 2))
    band_in = ramp.reshape(w // 64, 64).mean(axis=1)
    assert np.max(np.abs(band_on - band_in)) <= 0.5 / n2 + 0.01


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1),
       method=st.sampled_from(("2x2", "3x3", "bayer2", "bayer4", "bayer8", "cmyk")))
def test_threshold_methods_are_monotone(seed, method):
    """Nesting for whole images: raising the intensity never turns a pixel off
    (for cmyk: raising grey darkness never removes K ink)."""
    rng = np.random.default_rng(seed)
    a = rng.random((12, 14, 1)) * np.ones(3)
    b = np.minimum(a + rng.random((12, 14, 1)) * 0.3, 1.0) * np.ones(3)  # b >= a
    if method == "cmyk":
        assert np.all(H.cmyk_separations(b)[..., 3] <= H.cmyk_separations(a)[..., 3])
    else:
        assert np.all(H.apply_halftone(a, method) <= H.apply_halftone(b, method))


def test_luminance_weights_and_domain():
    # pure green of linear value 1 has Y = 0.7152: 0.7152 * 64 = 45.8 -> level 46 of 64
    green = np.zeros((16, 16, 3))
    green[..., 1] = 1.0
    assert on_fraction(H.apply_halftone(green, "bayer8")) == pytest.approx(46 / 64)
    # srgb domain halftones the encoded value: Y = 0.2 encodes to 0.4845 -> 31 of 64
    assert on_fraction(H.apply_halftone(grey(16, 16, 0.2), "bayer8", domain="srgb")) == \
        pytest.approx(31 / 64)
    assert on_fraction(H.apply_halftone(grey(16, 16, 0.2), "bayer8")) == pytest.approx(13 / 64)


# ---------------------------------------------------------------- Floyd-Steinberg

def fs_sequential(intensity):
    """Textbook Floyd-Steinberg, one pixel at a time in raster order (the oracle)."""
    h, w = intensity.shape
    err = np.zeros((h + 1, w + 2))
    out = np.zeros((h, w), dtype=bool)
    for y in range(h):
        for x in range(w):
            v = intensity[y, x] + err[y, x + 1]
            out[y, x] = v >= 0.5
            e = v - out[y, x]
            err[y, x + 2] += 7 / 16 * e
            err[y + 1, x] += 3 / 16 * e
            err[y + 1, x + 1] += 5 / 16 * e
            err[y + 1, x + 2] += 1 / 16 * e
    return out


@pytest.mark.parametrize("shape", [(1, 1), (1, 9), (9, 1), (2, 2), (3, 8), (8, 3), (23, 37), (50, 41)])
def test_floyd_steinberg_wavefront_equals_sequential_loop(shape):
    rng = np.random.default_rng(sum(shape))
    intensity = rng.random(shape)
    assert np.array_equal(H.floyd_steinberg(intensity), fs_sequential(intensity))


def test_floyd_steinberg_on_a_ramp_equals_sequential_loop():
    ramp = np.repeat(np.linspace(0, 1, 70)[None, :], 20, 0)
    assert np.array_equal(H.floyd_steinberg(ramp), fs_sequential(ramp))


def border_pixels(h, w):
    """Pixels in the first column, last column or last row: the only ones whose
    diffused error can leave the image."""
    return 2 * h + w - 2 if h > 1 and w > 1 else h * w


@pytest.mark.parametrize("value", np.linspace(0, 1, 21))
def test_floyd_steinberg_constant_mean_bound(value):
    """|sum(on) - sum(I)| <= 0.5 x (border pixels): the residual at every pixel is in
    [-1/2, 1/2] and error is only lost across the left, right and bottom borders.
    For 128 x 128 that bounds |fraction - I| by 0.0117 (measured max 0.0037)."""
    h = w = 128
    out = H.apply_halftone(grey(h, w, value), "floyd-steinberg")
    assert abs(out[..., 0].sum() - value * h * w) <= 0.5 * border_pixels(h, w)
    assert abs(on_fraction(out) - value) <= 0.0117


def test_floyd_steinberg_ramp_mean_bound_and_bands():
    h, w = 64, 512
    ramp = np.repeat(((np.arange(w) + 0.5) / w)[None, :], h, 0)
    on = H.floyd_steinberg(ramp)
    assert abs(on.sum() - ramp.sum()) <= 0.5 * border_pixels(h, w)
    # local mean over 32-column bands follows the intensity to 0.01 (stated tolerance;
    # measured max 0.0034 at this size)
    band_on = on.reshape(h, w // 32, 32).mean(axis=(0, 2))
    band_in = ramp.reshape(h, w // 32, 32).mean(axis=(0, 2))
    assert np.max(np.abs(band_on - band_in)) <= 0.01


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), h=st.integers(1, 40), w=st.integers(1, 40))
def test_floyd_steinberg_mean_bound_on_any_image(seed, h, w):
    """The border bound holds for every image, not only flat ones."""
    intensity = np.random.default_rng(seed).random((h, w)) ** 2
    on = H.floyd_steinberg(intensity)
    assert abs(on.sum() - intensity.sum()) <= 0.5 * border_pixels(h, w) + 1e-9


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), h=st.integers(1, 12), w=st.integers(1, 12))
def test_floyd_steinberg_random_shapes_match_loop(seed, h, w):
    intensity = np.random.default_rng(seed).random((h, w))
    assert np.array_equal(H.floyd_steinberg(intensity), fs_sequential(intensity))


# ---------------------------------------------------------------- CMYK

@pytest.mark.parametrize("rgb, cmyk", [
    ((1, 1, 1), (0, 0, 0, 0)),
    ((0, 0, 0), (0, 0, 0, 1)),
    ((1, 0, 0), (0, 1, 1, 0)),
    ((0, 1, 1), (1, 0, 0, 0)),
    ((0.5, 0.5, 0.5), (0, 0, 0, 0.5)),
    ((0.2, 0.4, 0.8), (0.75, 0.5, 0, 0.2)),  # K = 1 - 0.8; C = (0.8 - 0.2) / 0.8
])
def test_rgb_to_cmyk_by_hand(rgb, cmyk):
    got = H.rgb_to_cmyk(np.array(rgb, float).reshape(1, 1, 3))[0, 0]
    assert np.allclose(got, cmyk, atol=1e-12)


def test_cmyk_coverage_agrees_with_the_colour_models():
    """Two implementations of full undercolour removal: the colour package's
    K = min(C, M, Y), C' = (C - K) / (1 - K) and ours agree on in-gamut colours."""
    from cg4render.color import rgb_to_cmyk as colour_rgb_to_cmyk

    rgb = np.random.default_rng(4).random((50, 50, 3))
    rgb[0, :3] = [[0, 0, 0], [1, 1, 1], [0.5, 0.5, 0.5]]
    assert np.allclose(H.rgb_to_cmyk(rgb), colour_rgb_to_cmyk(rgb), atol=1e-12)


def test_cmyk_coverage_reproduces_rgb_under_independent_dots():
    rgb = np.random.default_rng(3).random((20, 20, 3))
    c = H.rgb_to_cmyk(rgb)
    # Murray-Davies per ink with independent dots: R = (1 - C)(1 - K), and so on
    assert np.allclose((1 - c[..., :3]) * (1 - c[..., 3:]), rgb, atol=1e-12)


@pytest.mark.parametrize("angle", H.CMYK_ANGLES)
def test_screen_coverage_matches_within_tolerance(angle):
    """Flat 256 x 256 region: fraction inked within 0.01 of the coverage (stated
    tolerance; measured max 0.0075 at 0 degrees (lattice: 1/128), 0.003 at 45, 0.0005 at 15/75)."""
    th = H.screen_thresholds(256, 256, angle)
    for cov in np.linspace(0.0, 1.0, 51):
        assert abs((cov > th).mean() - cov) <= 0.01, cov
    assert (0.0 > th).sum() == 0 and (1.0 > th).all()  # paper stays paper, solid is solid


@pytest.mark.parametrize("angle", H.CMYK_ANGLES)
def test_screen_runs_at_its_angle_and_period(angle):
    """The strongest non-DC frequency of a 50 % screen lies along the screen angle
    (mod 90 degrees) at 1 / period cycles per pixel."""
    n = 256
    tile = (0.5 > H.screen_thresholds(n, n, angle)).astype(float)
    spec = np.abs(np.fft.fft2(tile - tile.mean()))
    fy, fx = np.unravel_index(np.argmax(spec), spec.shape)
    fy, fx = (fy + n // 2) % n - n // 2, (fx + n // 2) % n - n // 2   # signed frequencies
    found = np.degrees(np.arctan2(fy, fx)) % 90.0
    diff = min(abs(found - angle % 90.0), 90.0 - abs(found - angle % 90.0))
    assert diff <= 2.0, (found, angle)
    assert np.hypot(fx, fy) / n == pytest.approx(1 / H.CMYK_PERIOD, rel=0.05)


def test_cmyk_separations_and_composite():
    rgb = np.zeros((64, 64, 3))
    rgb[:32, :32] = 1.0                # white: no ink
    rgb[:32, 32:] = 0.0                # black: solid K only
    rgb[32:, :32] = [1.0, 0.0, 0.0]    # red: solid M and Y
    rgb[32:, 32:] = [0.0, 1.0, 1.0]    # cyan: solid C
    seps = H.cmyk_separations(rgb)
    assert seps.shape == (64, 64, 4) and set(np.unique(seps)) <= {0.0, 1.0}
    assert np.array_equal(seps[:32, :32], np.zeros((32, 32, 4)))
    assert np.array_equal(seps[:32, 32:], np.broadcast_to([0, 0, 0, 1.0], (32, 32, 4)))
    assert np.array_equal(seps[32:, :32], np.broadcast_to([0, 1.0, 1.0, 0], (32, 32, 4)))
    assert np.array_equal(seps[32:, 32:], np.broadcast_to([1.0, 0, 0, 0], (32, 32, 4)))
    assert np.array_equal(H.apply_halftone(rgb, "cmyk"), rgb)  # solids print exactly


def test_cmyk_composite_mean_on_flat_colours():
    """A flat colour prints with the right mean per channel: within 0.01 (the four
    screens are nearly but not exactly independent; measured max 0.0029)."""
    for colour in ([0.8, 0.5, 0.3], [0.25, 0.6, 0.9], [0.5, 0.5, 0.5], [0.9, 0.9, 0.2]):
        out = H.apply_halftone(np.broadcast_to(np.array(colour), (256, 256, 3)), "cmyk")
        assert np.allclose(out.mean(axis=(0, 1)), colour, atol=0.01), colour


def test_write_separations_round_trip(tmp_path):
    import OpenImageIO as oiio

    seps = H.cmyk_separations(np.random.default_rng(2).random((9, 11, 3)))
    paths = H.write_separations(tmp_path / "plate", seps)
    assert [p.rsplit("_", 1)[1] for p in paths] == ["c.png", "m.png", "y.png", "k.png"]
    for ink, path in enumerate(paths):
        buf = oiio.ImageBuf(path)
        assert buf.spec().nchannels == 1 and buf.spec().format == oiio.UINT8
        plate = buf.get_pixels(oiio.UINT8)[..., 0]
        assert np.array_equal(plate, np.where(seps[..., ink] > 0.5, 0, 255))  # ink is black
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plate_c.png", "plate_k.png",
                                                          "plate_m.png", "plate_y.png"]


def test_separations_create_the_plates_folder_or_say_why_not(tmp_path):
    seps = H.cmyk_separations(np.full((4, 6, 3), 0.3))
    paths = H.write_separations(tmp_path / "fresh" / "plates" / "bunny", seps)
    assert [p.rsplit("_", 1)[1] for p in paths] == ["c.png", "m.png", "y.png", "k.png"]
    assert all((tmp_path / "fresh" / "plates" / f"bunny_{ink}.png").is_file() for ink in "cmyk")
    (tmp_path / "afile").write_text("in the way")
    with pytest.raises(UserError, match="cannot create the plates' folder"):
        H.write_separations(tmp_path / "afile" / "bunny", seps)
