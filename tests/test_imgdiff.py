"""cg4render.tools.imgdiff and `cg4render diff`: hand-computed figures, idiff's rule, agreement with idiff."""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cg4render.cli.diff import diff_cmd
from cg4render.errors import UserError
from cg4render.tools.imgdiff import (
    Thresholds,
    compare_arrays,
    compare_files,
    read_image,
    srgb_encode,
    write_image_atomic,
)


def write_png(path, codes):
    """(h, w, c) uint8 codes -> an 8-bit PNG."""
    write_image_atomic(path, np.asarray(codes, dtype=np.float64) / 255.0, dtype="uint8")
    return path


# -- known answers -----------------------------------------------------------------------

def test_identical_images_give_zeros():
    rng = np.random.default_rng(1)
    image = rng.random((7, 9, 3))
    r = compare_arrays(image, image.copy())
    assert (r.mean_error, r.rms_error, r.max_error, r.nfail, r.nhardfail) == (0, 0, 0, 0, 0)
    assert math.isinf(r.psnr) and r.psnr > 0
    assert r.passed
    assert r.as_dict()["psnr"] is None  # JSON has no inf


def test_offset_region_matches_hand_computed_figures():
    # a 10 x 8 RGB image; 6 pixels get +0.125 in G only, one of them +0.5 instead
    expected = np.full((8, 10, 3), 0.25)
    actual = expected.copy()
    rows, cols = np.array([1, 1, 2, 5, 6, 7]), np.array([0, 3, 3, 9, 2, 4])
    actual[rows, cols, 1] += 0.125
    actual[5, 9, 1] = 0.25 + 0.5
    n_values = 8 * 10 * 3
    abs_sum = 5 * 0.125 + 0.5
    sq_sum = 5 * 0.125 ** 2 + 0.5 ** 2
    r = compare_arrays(expected, actual, Thresholds(fail=0.2, failpercent=0, hardfail=1.0))
    assert r.mean_error == pytest.approx(abs_sum / n_values, rel=1e-6)
    assert r.rms_error == pytest.approx(math.sqrt(sq_sum / n_values), rel=1e-6)
    assert r.psnr == pytest.approx(20 * math.log10(1 / math.sqrt(sq_sum / n_values)), rel=1e-6)
    assert r.max_error == pytest.approx(0.5)
    assert (r.max_x, r.max_y, r.channel_names[r.max_channel]) == (9, 5, "G")
    assert r.expected_at_max == pytest.approx((0.25, 0.25, 0.25))
    assert r.actual_at_max == pytest.approx((0.25, 0.75, 0.25))
    assert r.nfail == 1                       # only the +0.5 pixel is over 0.2
    assert not r.passed                       # 1 > 0 % of 80 pixels


def test_shifted_step_edge_counts_one_column():
    # a vertical step (0.2 | 0.9) at x = 5, shifted right by one pixel: exactly one
    # column of h pixels differs, each by 0.7 in all 3 channels
    h, w = 6, 12
    expected = np.where(np.arange(w) < 5, 0.2, 0.9)[None, :, None] * np.ones((h, w, 3))
    actual = np.where(np.arange(w) < 6, 0.2, 0.9)[None, :, None] * np.ones((h, w, 3))
    r = compare_arrays(expected, actual, Thresholds(fail=0.1, failpercent=100 * h / (h * w),
                                                    hardfail=1.0))
    assert r.nfail == h
    assert r.mean_error == pytest.approx(0.7 * h * 3 / (h * w * 3), rel=1e-6)
    assert r.rms_error == pytest.approx(math.sqrt(0.7 ** 2 / w), rel=1e-6)
    assert r.max_error == pytest.approx(0.7, rel=1e-6)
    assert r.max_x == 5
    assert r.passed  # exactly the allowed share: idiff fails only on nfail > allowed


def test_three_threshold_rule_edges():
    base = np.zeros((10, 10, 3))
    t = Thresholds(fail=0.01, failpercent=3.0, hardfail=0.2)   # 3 of 100 pixels allowed
    three = base.copy()
    three[0, :3, 0] = 0.05
    assert compare_arrays(base, three, t).passed
    four = base.copy()
    four[0, :4, 0] = 0.05
    r = compare_arrays(base, four, t)
    assert not r.passed and r.nfail == 4 and "more than 3%" in r.reason()
    # one pixel over hardfail fails although the percentage allows it
    hard = base.copy()
    hard[9, 9, 2] = 0.25
    r = compare_arrays(base, hard, t)
    assert not r.passed and r.nfail == 1 and r.nhardfail == 1 and "hardfail" in r.reason()
    # a value exactly at a threshold is not over it
    at = base.copy()
    at[0, 0, 0] = 0.25
    assert compare_arrays(base, at, Thresholds(0.01, 3.0, 0.25)).passed


def test_bad_inputs_are_user_errors():
    with pytest.raises(UserError, match="sizes differ"):
        compare_arrays(np.zeros((4, 4, 3)), np.zeros((4, 5, 3)))
    with pytest.raises(UserError, match="channel counts"):
        compare_arrays(np.zeros((4, 4, 3)), np.zeros((4, 4, 4)))
    with pytest.raises(UserError, match="NaN"):
        compare_arrays(np.zeros((4, 4, 3)), np.full((4, 4, 3), np.nan))
    with pytest.raises(UserError, match="failpercent"):
        Thresholds(failpercent=150)
    with pytest.raises(UserError, match="fail"):
        Thresholds(fail=-1)


def test_srgb_encode_known_values():
    # IEC 61966-2-1: 0.5 -> 1.055 * 0.5^(1/2.4) - 0.055 = 0.735357; 0.002 -> 12.92 * 0.002
    assert srgb_encode(np.array([0.0, 0.002, 0.5, 1.0, 2.0])) == pytest.approx(
        [0.0, 0.02584, 0.7353570, 1.0, 1.0], abs=1e-6)


def test_png_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(3)
    codes = rng.integers(0, 256, size=(5, 7, 3), dtype=np.uint8)
    write_png(tmp_path / "a.png", codes)
    pixels, spec = read_image(tmp_path / "a.png")
    assert spec.format.basetype.name == "UCHAR"
    assert np.array_equal(np.rint(pixels * 255).astype(np.uint8), codes)
    write_png(tmp_path / "b.png", codes)  # same input, same bytes
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


# -- agreement with idiff ---------------------------------------------------------------

def idiff_path():
    here = Path(sys.executable).parent / "idiff"
    return str(here) if here.exists() else shutil.which("idiff")


IDIFF_NUMBER = r"([-+0-9.eE]+|inf|nan)"


def run_idiff(a, b, t: Thresholds):
    """Run idiff -v with hardfail doubling as the warn threshold; parse its report."""
    exe = idiff_path()
    cmd = [exe, "-v", "-fail", repr(t.fail), "-failpercent", repr(t.failpercent),
           "-hardfail", repr(t.hardfail), "-warn", repr(t.hardfail), "-warnpercent", "100",
           str(a), str(b)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    out = proc.stdout

    def number(label):
        m = re.search(label + r"\s*=\s*" + IDIFF_NUMBER, out)
        assert m, f"no {label!r} in idiff output:\n{out}"
        return float(m.group(1))

    figures = {
        "mean_error": number("Mean error"),
        "rms_error": number("RMS error"),
        "psnr": number("Peak SNR"),
        "max_error": number("Max error"),
        "returncode": proc.returncode,
        "verdict": out.strip().splitlines()[-1],
    }
    m = re.search(r"Max error\s*=\s*\S+ @ \((\d+), (\d+), (\w+)\)", out)
    if m:
        figures["max_at"] = (int(m.group(1)), int(m.group(2)), m.group(3))
    counts = dict((float(thr), int(n)) for n, thr in
                  re.findall(r"(\d+) pixels \([^)]*\) over " + IDIFF_NUMBER, out))
    figures["nfail"] = counts.get(float(f"{t.fail:g}"), counts.get(t.fail))
    figures["nhard"] = counts.get(float(f"{t.hardfail:g}"), counts.get(t.hardfail))
    return figures


def noisy_pair(tmp_path, seed, shape=(24, 32, 3), spread=4, outliers=0):
    rng = np.random.default_rng(seed)
    a = rng.integers(10, 240, size=shape)
    b = a + rng.integers(-spread, spread + 1, size=shape)
    for _ in range(outliers):
        y, x, c = (rng.integers(0, n) for n in shape)
        b[y, x, c] = a[y, x, c] + 12 + rng.integers(0, 5)
    pa = write_png(tmp_path / f"e{seed}.png", np.clip(a, 0, 255).astype(np.uint8))
    pb = write_png(tmp_path / f"a{seed}.png", np.clip(b, 0, 255).astype(np.uint8))
    return pa, pb


@pytest.mark.skipif(idiff_path() is None, reason="idiff (OpenImageIO) not installed")
@pytest.mark.parametrize("seed, spread, outliers, thresholds", [
    (1, 1, 0, Thresholds(0.004, 0.02, 0.012)),      # 1-code noise: passes the defaults
    (2, 2, 0, Thresholds(0.004, 0.02, 0.012)),      # 2-code noise: many fail
    (3, 2, 0, Thresholds(0.004, 90.0, 0.012)),      # ... but a generous failpercent passes
    (4, 1, 3, Thresholds(0.004, 5.0, 0.07)),        # 3 outliers allowed, under hardfail
    (5, 1, 3, Thresholds(0.004, 5.0, 0.03)),        # outliers over hardfail
    (6, 0, 0, Thresholds(1e-6, 0.0, float("inf"))),  # identical, idiff's own defaults
])
def test_figures_agree_with_idiff(tmp_path, seed, spread, outliers, thresholds):
    pa, pb = noisy_pair(tmp_path, seed, spread=spread, outliers=outliers)
    ours = compare_files(pa, pb, thresholds)
    theirs = run_idiff(pa, pb, thresholds)
    # idiff prints 6 significant digits
    assert ours.mean_error == pytest.approx(theirs["mean_error"], rel=1e-5, abs=1e-9)
    assert ours.rms_error == pytest.approx(theirs["rms_error"], rel=1e-5, abs=1e-9)
    assert ours.max_error == pytest.approx(theirs["max_error"], rel=1e-5, abs=1e-9)
    if math.isinf(theirs["psnr"]):
        assert math.isinf(ours.psnr)
    else:
        assert ours.psnr == pytest.approx(theirs["psnr"], rel=1e-5)
    if "max_at" in theirs:
        assert (ours.max_x, ours.max_y, ours.channel_names[ours.max_channel]) == theirs["max_at"]
    assert ours.nfail == theirs["nfail"]
    if math.isfinite(thresholds.hardfail):
        assert ours.nhardfail == theirs["nhard"]
    # idiff exits 0 on PASS, 2 on FAILURE
    assert ours.passed == (theirs["returncode"] == 0), theirs["verdict"]
    assert theirs["verdict"] == ("PASS" if ours.passed else "FAILURE")


def test_agreement_cases_cover_both_verdicts(tmp_path):
    # the parametrised cases above are only meaningful if some pass and some fail
    verdicts = set()
    for seed, spread, outliers, t in [(1, 1, 0, Thresholds()), (2, 2, 0, Thresholds()),
                                      (5, 1, 3, Thresholds(0.004, 5.0, 0.03))]:
        pa, pb = noisy_pair(tmp_path, seed, spread=spread, outliers=outliers)
        verdicts.add(compare_files(pa, pb, t).passed)
    assert verdicts == {True, False}


# -- the command ------------------------------------------------------------------------

def invoke(*args):
    return CliRunner().invoke(diff_cmd, [str(a) for a in args], catch_exceptions=False)


def test_diff_command_exit_codes(tmp_path):
    codes = np.full((4, 6, 3), 100, dtype=np.uint8)
    same = write_png(tmp_path / "same.png", codes)
    changed = codes.copy()
    changed[2, 3, 1] = 140                       # 40 codes = 0.157 at (x=3, y=2, G)
    other = write_png(tmp_path / "other.png", changed)
    small = write_png(tmp_path / "small.png", codes[:2])

    r = invoke(same, same)
    assert r.exit_code == 0 and "PASS" in r.output
    r = invoke(same, other)
    assert r.exit_code == 1 and "FAIL" in r.output
    assert "(x=3, y=2, G)" in r.output
    assert "1 pixels" in r.output
    r = invoke(same, other, "--fail", 0.2, "--hardfail", 0.2)
    assert r.exit_code == 0
    r = invoke(same, other, "--fail", 0.1, "--failpercent", 100 / 24, "--hardfail", "inf")
    assert r.exit_code == 0                      # 1 of 24 pixels allowed
    r = invoke(same, small)
    assert r.exit_code == 2 and "sizes differ" in r.output
    r = invoke(same, tmp_path / "missing.png")
    assert r.exit_code == 2 and "missing.png" in r.output
    (tmp_path / "junk.png").write_bytes(b"not an image")
    r = invoke(same, tmp_path / "junk.png")
    assert r.exit_code == 2 and "junk.png" in r.output
    r = invoke(same, other, "--failpercent", 500)
    assert r.exit_code == 2


def test_diff_command_writes_amplified_difference(tmp_path):
    codes = np.full((4, 6, 3), 100, dtype=np.uint8)
    changed = codes.copy()
    changed[2, 3, 1] = 140
    changed[0, 0, 0] = 120                        # half the largest error
    a = write_png(tmp_path / "a.png", codes)
    b = write_png(tmp_path / "b.png", changed)
    out = tmp_path / "d.png"
    r = invoke(a, b, "-o", out)
    assert r.exit_code == 1 and out.exists()
    diff, _ = read_image(out)
    expect = np.zeros((4, 6, 3))
    expect[2, 3, 1] = 1.0                         # the worst value is white
    expect[0, 0, 0] = 0.5                         # 20 / 40, stored as code 128
    assert np.abs(diff - expect).max() <= 0.5 / 255 + 1e-7
    assert not list(tmp_path.glob(".tmp-*"))      # no temp file left behind


def test_cli_group_dispatches_diff(tmp_path):
    codes = np.zeros((2, 2, 3), dtype=np.uint8)
    a = write_png(tmp_path / "a.png", codes)
    proc = subprocess.run([sys.executable, "-m", "cg4render", "diff", str(a), str(a)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "PASS" in proc.stdout


@pytest.fixture(scope="module")
def rendered_exr(tmp_path_factory):
    """The renderer's own EXR (R G B A Z objectid primid; Z = +inf on the background)."""
    from cg4render.render import RenderOptions, render_to_file

    folder = tmp_path_factory.mktemp("exr")
    out = folder / "lights.exr"
    render_to_file(str(Path(__file__).parent.parent / "scenes" / "lights.yaml"), str(out),
                   RenderOptions(width=80, height=60))
    return out


def edited_exr(source, target, edit):
    """Copy an EXR with its channel names, after `edit(pixels, names)` changes the pixels."""
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(source))
    pixels = np.array(buf.get_pixels(oiio.FLOAT))
    names = list(buf.spec().channelnames)
    edit(pixels, names)
    spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], pixels.shape[2], oiio.FLOAT)
    spec.channelnames = tuple(names)
    out = oiio.ImageOutput.create(str(target))
    assert out.open(str(target), spec) and out.write_image(pixels)
    out.close()
    return target


def test_the_renderers_exr_passes_against_itself_with_infinite_depth(rendered_exr):
    import OpenImageIO as oiio

    z = np.array(oiio.ImageBuf(str(rendered_exr)).get_pixels(oiio.FLOAT))[..., 4]
    assert np.isinf(z).any()                       # the background is there
    r = invoke(rendered_exr, rendered_exr)
    assert r.exit_code == 0 and "PASS" in r.output


def test_an_exr_id_channel_that_differs_is_named(tmp_path, rendered_exr):
    def shift_ids(pixels, names):
        ids = pixels[..., names.index("primid")]
        ids[ids >= 0] += 1                          # every seen pixel names another face

    other = edited_exr(rendered_exr, tmp_path / "ids.exr", shift_ids)
    r = invoke(rendered_exr, other)
    assert r.exit_code == 1 and "channel primid:" in r.output
    assert "channel objectid" not in r.output and "channel Z" not in r.output
    assert invoke(rendered_exr, other, "--channels", "R,G,B").exit_code == 0


def test_exr_ids_may_differ_on_a_stated_share_of_pixels(tmp_path, rendered_exr):
    def one_id(pixels, names):
        pixels[30, 40, names.index("objectid")] += 1    # 1 of 4800 pixels = 0.021 %

    other = edited_exr(rendered_exr, tmp_path / "one.exr", one_id)
    assert invoke(rendered_exr, other, "--failpercent", 0.02).exit_code == 1
    assert invoke(rendered_exr, other, "--failpercent", 0.025).exit_code == 0


def test_exr_depth_infinity_against_a_finite_depth_fails_naming_z(tmp_path, rendered_exr):
    def fill_background(pixels, names):
        z = pixels[..., names.index("Z")]
        z[np.isinf(z)] = 50.0

    def nudge(pixels, names):
        pixels[..., names.index("Z")] *= 1 + 1e-6     # within the relative 1e-5

    r = invoke(rendered_exr, edited_exr(rendered_exr, tmp_path / "z.exr", fill_background))
    assert r.exit_code == 1 and "channel Z:" in r.output
    assert invoke(rendered_exr, edited_exr(rendered_exr, tmp_path / "n.exr", nudge)).exit_code == 0


def test_an_exr_colour_channel_that_differs_is_named(tmp_path, rendered_exr):
    def brighter_blue(pixels, names):
        pixels[20:30, 20:30, names.index("B")] += 0.5

    r = invoke(rendered_exr, edited_exr(rendered_exr, tmp_path / "b.exr", brighter_blue))
    assert r.exit_code == 1 and "(channel B)" in r.output
    r = invoke(rendered_exr, tmp_path / "b.exr", "--channels", "R,G")
    assert r.exit_code == 0
    r = invoke(rendered_exr, tmp_path / "b.exr", "--channels", "R,X")
    assert r.exit_code == 2 and "no channel 'X'" in r.output

