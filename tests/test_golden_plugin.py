"""The golden pytest plugin, run on throw-away projects with pytester (as another project would use it)."""

from __future__ import annotations

import os

import numpy as np
import OpenImageIO  # noqa: F401  imported before pytester's in-process runs: its
import pytest  # sys.modules snapshot would drop it and a re-import aborts

from cg4render.tools.golden import encode_golden
from cg4render.tools.imgdiff import read_image, write_image_atomic

pytest_plugins = ["pytester"]

PROJECT_TEST = '''
import numpy as np

def ramp(offset):
    """(8, 16, 3) linear: R ramps up, G down, B is 0.5 everywhere."""
    x = np.linspace(0.0, 1.0, 16)
    image = np.stack([np.tile(x, (8, 1)), np.tile(x[::-1], (8, 1)), np.full((8, 16), 0.5)],
                     axis=-1)
    return np.clip(image + offset, 0.0, 1.0)

def test_ramp(golden):
    golden.check(ramp({offset}), "ramp"{kwargs})

def test_plain():
    pass
'''


def codes_of(path):
    pixels, _ = read_image(path)
    return np.rint(pixels * 255).astype(np.uint8)


def ramp(offset):
    x = np.linspace(0.0, 1.0, 16)
    image = np.stack([np.tile(x, (8, 1)), np.tile(x[::-1], (8, 1)), np.full((8, 16), 0.5)],
                     axis=-1)
    return np.clip(image + offset, 0.0, 1.0)


# unrelated plugins cost ~1 s per in-process run (pytester re-imports them every time)
QUIET = ("-p", "no:hypothesispytest", "-p", "no:cacheprovider")


@pytest.fixture(autouse=True)
def _lean_runs(pytester, monkeypatch):
    run = pytester.runpytest
    monkeypatch.setattr(pytester, "runpytest", lambda *args, **kw: run(*QUIET, *args, **kw))


@pytest.fixture
def project(pytester):
    pytester.makeini("[pytest]\n")

    def write(offset=0.0, kwargs=""):
        pytester.makepyfile(test_proj=PROJECT_TEST.format(offset=offset, kwargs=kwargs))
        return pytester

    return write


def test_missing_reference_fails_with_update_command(project):
    p = project()
    result = p.runpytest()
    result.assert_outcomes(passed=1, failed=1)
    out = result.stdout.str()
    assert "golden reference golden/ramp.png is missing" in out
    assert "python -m pytest --update-golden test_proj.py::test_ramp" in out
    assert "pytest -m golden --update-golden" in out
    assert (p.path / "golden-results" / "ramp.actual.png").is_file()
    assert not (p.path / "golden" / "ramp.png").exists()


def test_update_writes_reference_exactly_as_documented(project):
    p = project()
    result = p.runpytest("--update-golden")
    result.assert_outcomes(passed=2)
    reference = p.path / "golden" / "ramp.png"
    assert "golden: wrote 1 reference(s)" in result.stdout.str()
    codes = codes_of(reference)
    assert codes.shape == (8, 16, 3)
    # B is linear 0.5: sRGB 1.055 * 0.5^(1/2.4) - 0.055 = 0.735357, x 255 = 187.52 -> 188
    assert (codes[:, :, 2] == 188).all()
    # R runs 0 .. 1 (codes 0 and 255 at the ends); x = 1/15 = 0.0667 -> sRGB 0.2857 -> 73
    assert codes[0, 0, 0] == 0 and codes[0, 15, 0] == 255 and codes[0, 1, 0] == 73
    assert np.array_equal(codes, encode_golden(ramp(0.0)))
    first = reference.read_bytes()
    mtime = reference.stat().st_mtime_ns

    result = p.runpytest()                       # plain run: passes bit for bit
    result.assert_outcomes(passed=2)
    result = p.runpytest("--update-golden")      # nothing changed: nothing rewritten
    result.assert_outcomes(passed=2)
    assert "wrote" not in result.stdout.str()
    assert reference.read_bytes() == first and reference.stat().st_mtime_ns == mtime


def test_changed_image_fails_and_writes_actual_expected_diff(project):
    p = project()
    p.runpytest("--update-golden").assert_outcomes(passed=2)
    reference = p.path / "golden" / "ramp.png"
    old = codes_of(reference)

    project(offset=0.05)
    result = p.runpytest()
    result.assert_outcomes(passed=1, failed=1)
    out = result.stdout.str()
    assert "golden 'ramp' differs from golden/ramp.png" in out
    assert "python -m pytest --update-golden test_proj.py::test_ramp" in out
    assert "FAIL:" in out and "hardfail" in out
    results = p.path / "golden-results"
    actual = codes_of(results / "ramp.actual.png")
    expected = codes_of(results / "ramp.expected.png")
    diff = codes_of(results / "ramp.diff.png")
    assert np.array_equal(expected, old)
    assert np.array_equal(actual, encode_golden(ramp(0.05)))
    absdiff = np.abs(actual.astype(int) - expected.astype(int))
    assert diff.max() == 255                      # worst difference is white
    assert np.array_equal(diff == 0, absdiff == 0)  # and only changed values are lit
    assert "golden: 1 check(s) failed" in out

    result = p.runpytest("--update-golden")       # accept it
    result.assert_outcomes(passed=2)
    assert np.array_equal(codes_of(reference), actual)
    result = p.runpytest()
    result.assert_outcomes(passed=2)
    # a passing check clears stale failure images of that name
    assert not (results / "ramp.diff.png").exists()


def test_thresholds_one_code_passes_two_codes_fail(pytester):
    pytester.makeini("[pytest]\n")
    base = np.tile(np.arange(100, 116, dtype=np.uint8), (8, 1))[:, :, None].repeat(3, axis=2)
    write_image_atomic(pytester.path / "golden" / "flat.png", base / 255.0, dtype="uint8")
    pytester.makepyfile(test_t='''
import numpy as np
BASE = np.tile(np.arange(100, 116), (8, 1))[:, :, None].repeat(3, axis=2)

def test_one_code_everywhere(golden):
    golden.check((BASE + 1) / 255.0, "flat", linear=False)   # 1/255 = 0.0039 < 0.004

def test_two_codes_one_pixel_default_fails(golden):
    img = BASE.copy(); img[3, 4, 1] += 2                     # 0.0078 > fail, 1 > 0.02 % of 128
    golden.check(img / 255.0, "flat", linear=False)

def test_two_codes_one_pixel_allowed(golden):
    img = BASE.copy(); img[3, 4, 1] += 2                     # 1 <= 1 % of 128 = 1.28
    golden.check(img / 255.0, "flat", linear=False, failpercent=1.0)

def test_four_codes_over_hardfail(golden):
    img = BASE.copy(); img[3, 4, 1] += 4                     # 0.0157 > hardfail 0.012
    golden.check(img / 255.0, "flat", linear=False, failpercent=1.0)
''')
    result = pytester.runpytest("-rA")
    result.assert_outcomes(passed=2, failed=2)
    out = result.stdout.str()
    assert "FAILED test_t.py::test_two_codes_one_pixel_default_fails" in out
    assert "FAILED test_t.py::test_four_codes_over_hardfail" in out
    assert "max error 0.0156863 is over hardfail 0.012" in out


def test_marker_applied_and_registered(project):
    p = project()
    p.runpytest("--update-golden").assert_outcomes(passed=2)
    result = p.runpytest("-m", "golden", "-v")
    result.assert_outcomes(passed=1, deselected=1)
    result.stdout.fnmatch_lines(["*test_proj.py::test_ramp PASSED*"])
    result = p.runpytest("-m", "not golden", "-v")
    result.assert_outcomes(passed=1, deselected=1)
    result.stdout.fnmatch_lines(["*test_proj.py::test_plain PASSED*"])
    result = p.runpytest("--markers")
    result.stdout.fnmatch_lines(["@pytest.mark.golden:*"])
    p.runpytest("--strict-markers", "-m", "golden").assert_outcomes(passed=1, deselected=1)
    # `make golden` is exactly this command: only golden tests, references rewritten
    (p.path / "golden" / "ramp.png").unlink()
    p.runpytest("-m", "golden", "--update-golden").assert_outcomes(passed=1, deselected=1)
    assert (p.path / "golden" / "ramp.png").is_file()


def test_folder_options_and_ini(project, tmp_path):
    p = project()
    refs, res = tmp_path / "refs", tmp_path / "res"
    p.runpytest("--update-golden", f"--golden-dir={refs}").assert_outcomes(passed=2)
    assert (refs / "ramp.png").is_file() and not (p.path / "golden").exists()
    project(offset=0.1)
    p.runpytest(f"--golden-dir={refs}", f"--golden-results={res}").assert_outcomes(
        passed=1, failed=1)
    assert (res / "ramp.diff.png").is_file()
    # ini options, relative to rootdir, and a project's own update command
    p.makeini("[pytest]\ngolden_dir = data/golden\ngolden_results = out/gr\n"
              "golden_update_command = make golden\n")
    result = p.runpytest()
    result.assert_outcomes(passed=1, failed=1)
    assert "or every golden test: make golden" in result.stdout.str()
    assert (p.path / "out" / "gr" / "ramp.actual.png").is_file()
    p.runpytest("--update-golden").assert_outcomes(passed=2)
    assert (p.path / "data" / "golden" / "ramp.png").is_file()


def test_paths_names_and_bad_images(pytester):
    pytester.makeini("[pytest]\n")
    codes = np.arange(48, dtype=np.uint8).reshape(4, 4, 3) * 5
    write_image_atomic(pytester.path / "img.png", codes / 255.0, dtype="uint8")
    linear = np.full((4, 4, 3), 0.5, dtype=np.float32)
    write_image_atomic(pytester.path / "img.exr", linear, dtype="float")
    pytester.makepyfile(test_p='''
import numpy as np
import pytest

def test_png_path(golden):
    result = golden.check("img.png", "sub/png")
    # None when just written; read back, a reference compares with error exactly 0
    assert result is None or (result.max_error == 0.0 and result.rms_error == 0.0)

def test_exr_path_is_linear(golden):
    golden.check("img.exr", "exr")

def test_wrong_size(golden):
    golden.check(np.zeros((5, 4, 3)), "sub/png")

def test_nan(golden):
    golden.check(np.full((4, 4, 3), np.nan), "nan")

def test_bad_name(golden):
    with pytest.raises(ValueError, match="golden name"):
        golden.check(np.zeros((4, 4, 3)), "../escape")
''')
    pytester.runpytest("--update-golden", "-k", "path").assert_outcomes(passed=2, deselected=3)
    assert np.array_equal(codes_of(pytester.path / "golden" / "sub" / "png.png"), codes)
    assert (codes_of(pytester.path / "golden" / "exr.png") == 188).all()  # sRGB(0.5) = 188
    result = pytester.runpytest("-rA")
    result.assert_outcomes(passed=3, failed=2)  # test_png_path asserts error 0 here
    out = result.stdout.str()
    assert "cannot be compared" in out and "image sizes differ" in out
    assert "NaN or Inf" in out
    assert not any(name.startswith(".tmp-")
                   for _, _, files in os.walk(pytester.path) for name in files)


def test_encode_golden_rules():
    # clamp, sRGB for colour, alpha untouched, nearest code (0.5 * 255 = 127.5 -> 128, even)
    rgba = np.array([[[-1.0, 0.5, 2.0, 0.5]]])
    assert encode_golden(rgba).tolist() == [[[0, 188, 255, 128]]]
    assert encode_golden(rgba, linear=False).tolist() == [[[0, 128, 255, 128]]]
    assert encode_golden(np.array([[0.5]])).shape == (1, 1, 1)
    with pytest.raises(ValueError, match="NaN"):
        encode_golden(np.array([[[np.inf, 0, 0]]]))
    with pytest.raises(ValueError, match="c in 1..4"):
        encode_golden(np.zeros((2, 2, 5)))


def test_the_renderers_exr_is_checked_on_its_colour_channels(pytester, tmp_path):
    """Z is +inf on the background and ids are -1: the PNG reference holds R G B A only,
    and a changed colour still fails."""
    from cg4render.render import RenderOptions, render_to_file

    scene = os.path.join(os.path.dirname(__file__), os.pardir, "scenes", "lights.yaml")
    exr = tmp_path / "lights.exr"
    render_to_file(scene, str(exr), RenderOptions(width=80, height=60))
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_exr=f"""
        def test_exr(golden):
            golden.check({str(exr)!r}, "lights_exr")
    """)
    pytester.runpytest("--update-golden").assert_outcomes(passed=1)
    codes = codes_of(pytester.path / "golden" / "lights_exr.png")
    assert codes.shape == (60, 80, 4)
    pytester.runpytest().assert_outcomes(passed=1)
    render_to_file(scene, str(exr), RenderOptions(width=80, height=60, shade="flat"))
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    assert "differs from" in result.stdout.str()


def test_update_golden_clears_the_failed_runs_images(project):
    p = project()
    p.runpytest("--update-golden").assert_outcomes(passed=2)
    project(offset=0.2)
    p.runpytest().assert_outcomes(passed=1, failed=1)
    results = p.path / "golden-results"
    assert sorted(f.name for f in results.iterdir()) == \
        ["ramp.actual.png", "ramp.diff.png", "ramp.expected.png"]
    p.runpytest("--update-golden").assert_outcomes(passed=2)
    assert list(results.iterdir()) == []
    p.runpytest().assert_outcomes(passed=2)
