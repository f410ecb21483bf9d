"""`cg4render compare`: known error figures, agreement with idiff, back ends, report files,
the contact sheet in Chromium."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cg4render.cli.compare import compare_cmd
from cg4render.errors import UserError
from cg4render.io.image import read_pixels
from cg4render.tools.compare import (
    Job,
    execute,
    pareto_front,
    parse_sweep,
    primitive_difference,
    run_compare,
    split_errors,
    subdivided,
)
from cg4render.tools.imgdiff import write_image_atomic

W, H = 32, 24
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SCENE = f"""
image: {{width: {W}, height: {H}}}
materials:
  shiny: {{color: [0.8, 0.5, 0.3], ka: 0.1, kd: 0.6, ks: 0.5, shininess: 20}}
objects:
  - primitive: icosphere
    subdivisions: 1
    material: shiny
"""


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "ico.yaml"
    path.write_text(SCENE)
    return str(path)


def figures(report):
    """key -> the error figures of each case (what must not change between runs)."""
    keys = ("mean_error", "rmse", "psnr", "max_error", "max_x", "max_y", "flip_mean",
            "prim_diff_share", "status")
    return {r["key"]: tuple(r.get(k) for k in keys) for r in report.rows}


def load_json(out):
    return json.loads((Path(out) / "results.json").read_text())


# -- known answers -----------------------------------------------------------------------

def test_reference_itself_gives_zero_errors(scene, tmp_path):
    # ssaa:1 makes the reference exactly the z-buffer / Phong / float64 render
    report = run_compare([scene], hsr="zbuffer", shade="all", repeat=1, reference="ssaa:1",
                         output=str(tmp_path / "r"))
    rows = {r["shade"]: r for r in report.rows}
    phong = rows["phong"]
    assert phong["status"] == "ok"
    assert (phong["mean_error"], phong["rmse"], phong["max_error"], phong["flip_mean"]) == \
        (0.0, 0.0, 0.0, 0.0)
    assert math.isinf(phong["psnr"])
    assert phong["prim_diff_share"] == 0.0
    for shade in ("flat", "gouraud"):  # the other shadings do differ from Phong
        assert rows[shade]["rmse"] > 1e-3 and rows[shade]["prim_diff_share"] == 0.0
    data = load_json(tmp_path / "r")
    assert [c["psnr"] for c in data["cases"] if c["shade"] == "phong"] == [None]


def test_primitive_difference_with_samples_is_against_the_z_buffer_at_the_same_samples(
        scene, tmp_path):
    """prim_diff_share at N > 1 compares each pixel's central sample with the z-buffer's
    central sample at the same N (a visibility pass at N when the matrix has no z-buffer
    case there): the painter's agrees at 1 and at 16 samples, though the central sample
    of 16 sees another face than the pixel centre at some pixels."""
    from cg4render.render import RenderOptions, render_scene
    from cg4render.scene import load_scene

    report = run_compare([scene], hsr="painter", shade="flat", repeat=1, samples="1,16",
                         output=str(tmp_path / "r"))
    assert sorted((r["samples"], r["prim_diff_share"]) for r in report.rows) == [(1, 0.0),
                                                                              (16, 0.0)]
    faces = [render_scene(load_scene(scene), RenderOptions(shade="flat", samples=n)).face
             for n in (1, 16)]
    assert (faces[0] != faces[1]).any()


def test_offset_block_reference_gives_hand_computed_figures(scene, tmp_path):
    first = run_compare([scene], hsr="zbuffer", shade="phong", repeat=1, reference="ssaa:1",
                        output=str(tmp_path / "a"))
    image, _ = read_pixels(tmp_path / "a" / first.rows[0]["exr"])
    assert not image[:4, :4].any()              # the corner is background (black)
    reference = image.copy()
    reference[:4, :4, :] = 0.25                  # 16 pixels x 3 channels off by 0.25
    ref_path = tmp_path / "ref.exr"
    write_image_atomic(ref_path, reference, dtype="float")
    report = run_compare([scene], hsr="zbuffer", shade="phong", repeat=1,
                         reference=str(ref_path), output=str(tmp_path / "b"))
    row = report.rows[0]
    n = W * H
    rmse = 0.25 * math.sqrt(16 / n)              # sqrt(16 * 3 * 0.25^2 / (3 n))
    assert row["rmse"] == pytest.approx(rmse, rel=1e-6)
    assert row["mean_error"] == pytest.approx(0.25 * 16 / n, rel=1e-6)
    assert row["psnr"] == pytest.approx(20 * math.log10(1 / rmse), rel=1e-6)
    assert row["max_error"] == pytest.approx(0.25)
    assert (row["max_x"], row["max_y"]) == (0, 0)


def test_shifted_reference_and_idiff_agree(scene, tmp_path):
    first = run_compare([scene], hsr="zbuffer", shade="gouraud", repeat=1,
                        reference="ssaa:1", output=str(tmp_path / "a"))
    image, _ = read_pixels(tmp_path / "a" / first.rows[0]["exr"])
    shifted = np.roll(image, 1, axis=1)          # one pixel to the right
    write_image_atomic(tmp_path / "shifted.exr", shifted, dtype="float")
    report = run_compare([scene], hsr="zbuffer", shade="gouraud", repeat=1,
                         reference=str(tmp_path / "shifted.exr"), output=str(tmp_path / "b"))
    row = report.rows[0]
    diff = image.astype(np.float64) - shifted.astype(np.float64)
    assert row["rmse"] == pytest.approx(math.sqrt(np.mean(diff ** 2)), rel=1e-6)
    assert row["mean_error"] == pytest.approx(np.mean(np.abs(diff)), rel=1e-6)
    assert row["max_error"] == pytest.approx(np.abs(diff).max(), rel=1e-6)
    assert row["rmse"] > 0.01


def idiff_exe():
    here = Path(sys.executable).parent / "idiff"
    return str(here) if here.exists() else shutil.which("idiff")


def idiff_figures(a, b):
    out = subprocess.run([idiff_exe(), "-v", "-fail", "1", "-warn", "1", str(a), str(b)],
                         capture_output=True, text=True, timeout=60).stdout
    number = r"([-+0-9.eE]+|inf)"
    got = {}
    for label, key in (("Mean error", "mean_error"), ("RMS error", "rmse"),
                       ("Peak SNR", "psnr"), ("Max error", "max_error")):
        m = re.search(label + r"\s*=\s*" + number, out)
        assert m, out
        got[key] = float(m.group(1))
    return got


@pytest.mark.skipif(idiff_exe() is None, reason="idiff (OpenImageIO) not installed")
def test_report_numbers_agree_with_idiff_on_the_written_files(scene, tmp_path):
    out = tmp_path / "r"
    run_compare([scene], hsr="zbuffer", shade="all", repeat=1, reference="ssaa:4",
                output=str(out))
    data = load_json(out)
    ref = out / "images" / "ico-reference.exr"
    assert ref.is_file()
    assert len(data["cases"]) == 3
    for case in data["cases"]:
        theirs = idiff_figures(ref, out / case["exr"])
        for key in ("mean_error", "rmse", "psnr", "max_error"):
            assert case[key] == pytest.approx(theirs[key], rel=2e-5), (case["key"], key)


def test_helpers_by_hand():
    assert pareto_front([(1, 5), (2, 3), (3, 4), (4, 1), (0.5, 9)]) == [4, 0, 1, 3]
    image = np.zeros((2, 2, 3), np.float32)
    image[0, 0] = 0.3
    image[1, 1, 0] = 0.6                 # one channel of three: RMSE 0.6 / sqrt(3) per pixel
    split = split_errors(np.zeros_like(image), image, np.array([[True, False], [False, False]]))
    assert split["rmse_edge"] == pytest.approx(0.3)
    assert split["rmse_interior"] == pytest.approx(np.sqrt(0.36 / 9))
    assert split["edge_share"] == 0.25
    a = np.array([[1, 2], [3, -1]])
    assert primitive_difference(a, np.array([[1, 5], [3, 2]])) == 0.5
    assert primitive_difference(a, None) is None
    assert parse_sweep("subdivide=0..4") == [0, 1, 2, 3, 4]
    assert parse_sweep("subdivide=3,1") == [1, 3]
    for bad in ("subdivide=3..1", "tessellate=0..2", "subdivide=0..9"):
        with pytest.raises(UserError):
            parse_sweep(bad)


# -- the report --------------------------------------------------------------------------

def test_report_files_table_and_determinism(scene, tmp_path):
    runner = CliRunner()
    args = [scene, "--hsr", "zbuffer", "--shade", "all", "--precision", "all", "--repeat", "2"]
    first = runner.invoke(compare_cmd, args + ["-o", str(tmp_path / "a")])
    second = runner.invoke(compare_cmd, args + ["-o", str(tmp_path / "b")])
    assert first.exit_code == 0, first.output
    assert second.exit_code == 0, second.output
    a, b = load_json(tmp_path / "a"), load_json(tmp_path / "b")
    assert len(a["cases"]) == 6  # 3 shadings x 2 precisions
    keys = ("mean_error", "rmse", "psnr", "max_error", "flip_mean", "prim_diff_share")
    for ca, cb in zip(a["cases"], b["cases"]):
        assert ca["key"] == cb["key"]
        assert [ca[k] for k in keys] == [cb[k] for k in keys]   # same errors, run after run
        t = ca["times"]["total"]
        assert 0 < t["min"] <= t["median"] <= t["max"]
        assert len(ca["repeats"]) == 2
        assert ca["counts"]["triangles"] == 80                  # icosphere(1): 20 * 4
        for stage in ("load", "geometry", "transform and clip", "visibility", "shading",
                      "write"):
            assert ca["times"][stage]["median"] > 0, stage
    assert a["environment"]["versions"]["numpy"] == np.__version__
    assert a["environment"]["machine"]["cpus"] == os.cpu_count()

    rows = list(csv.DictReader((tmp_path / "a" / "results.csv").open()))
    assert [r["key"] for r in rows] == [c["key"] for c in a["cases"]]
    assert rows[0]["numpy"] == np.__version__ and rows[0]["machine"]
    assert float(rows[0]["rmse"]) == pytest.approx(a["cases"][0]["rmse"], rel=1e-12)

    # the terminal table is sorted by RMSE and marks nothing failed
    table = [line for line in first.output.splitlines() if line.startswith("ico-")]
    assert len(table) == 6
    printed = [float(line.split()[8]) for line in table]  # the RMSE column
    assert printed == sorted(printed)
    assert "FAILED" not in first.output
    assert "\r[" not in first.output  # no progress bar: stderr is not a terminal here

    plot, spec = read_pixels(tmp_path / "a" / "error_vs_time.png")
    assert plot.shape[0] > 100 and plot.shape[1] > 100 and plot.std() > 0


def test_progress_bar_only_on_a_terminal(scene, tmp_path, capsys):
    run_compare([scene], hsr="zbuffer", shade="flat", repeat=1, output=str(tmp_path / "a"),
                progress=True)
    err = capsys.readouterr().err
    assert "\r[" in err and "2/2" in err  # reference + 1 case
    run_compare([scene], hsr="zbuffer", shade="flat", repeat=1, output=str(tmp_path / "b"),
                progress=False)
    assert capsys.readouterr().err == ""


def compare_small(scenes, shade, out):
    """`compare SCENES --hsr zbuffer --shade SHADE` at W x H, one repeat, into `out`."""
    return CliRunner().invoke(compare_cmd, [*map(str, scenes), "--hsr", "zbuffer", "--shade",
                                            shade, "--repeat", "1", "--width", str(W),
                                            "--height", str(H), "-o", str(out)])


def test_failing_cases_are_reported_and_the_rest_go_on(scene, tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("objects:\n  - mesh: missing.obj\n")
    r = compare_small([scene, broken], "flat,phong", tmp_path / "r")
    assert r.exit_code == 1, r.output
    data = load_json(tmp_path / "r")
    status = {c["key"]: c["status"] for c in data["cases"]}
    assert status == {"ico-zbuffer-flat": "ok", "ico-zbuffer-phong": "ok",
                      "broken-zbuffer-flat": "failed", "broken-zbuffer-phong": "failed"}
    failed = [c for c in data["cases"] if c["status"] == "failed"]
    assert all("missing.obj" in c["error"] and "file not found" in c["error"] for c in failed)
    assert "2 of 4 cases ok" in r.output and "FAILED" in r.output

    # a scene that does not even load (an unknown key) is failed rows too
    bad_yaml = tmp_path / "typo.yaml"
    bad_yaml.write_text("objets: []\n")
    r = compare_small([scene, bad_yaml], "flat", tmp_path / "t")
    assert r.exit_code == 1, r.output
    status = {c["key"]: (c["status"], c["error"]) for c in load_json(tmp_path / "t")["cases"]}
    assert status["ico-zbuffer-flat"][0] == "ok"
    assert status["typo-zbuffer-flat"][0] == "failed"
    assert "did you mean 'objects'" in status["typo-zbuffer-flat"][1]
    only_bad = CliRunner().invoke(compare_cmd, [str(bad_yaml), "-o", str(tmp_path / "u")])
    assert only_bad.exit_code == 2 and "typo.yaml" in only_bad.stderr

    # one bad job among good ones, straight through the runner
    jobs = [Job("case", scene, "ico", "zbuffer", "flat", width=W, height=H),
            Job("case", scene, "ico", "no-such-hsr", "flat", width=W, height=H),
            Job("case", scene, "ico", "zbuffer", "phong", width=W, height=H)]
    results = execute(jobs)
    assert [results[j.key]["status"] for j in jobs] == ["ok", "failed", "ok"]
    assert "no-such-hsr" in results[jobs[1].key]["error"]


class Key(str):
    """A job for big_result: a string with a `key`."""

    @property
    def key(self) -> str:
        return str(self)


def big_result(job):
    """A run function for the local pool: a result of 2 MB, as a 480x360 case's."""
    return {"key": job.key, "rgb": np.arange(480 * 360 * 3, dtype=np.float32)}


def test_a_local_worker_sends_a_result_as_a_short_file_name(tmp_path):
    """A pool worker's message is the name of the file holding its result: under
    PIPE_BUF bytes, so written to the shared result pipe whole or not at all, whatever
    kills the worker (a half-written message would stall the pool's reader)."""
    import pickle
    import select

    from cg4render.tools.compare.backends import read_result_file, result_by_file

    expected = big_result(Key("x"))["rgb"]
    message = result_by_file(big_result, Key("job-1"), str(tmp_path))
    assert len(pickle.dumps(message)) < select.PIPE_BUF
    res = read_result_file(message)
    assert res["key"] == "job-1" and np.array_equal(res["rgb"], expected)
    assert os.listdir(tmp_path) == []                # read once, then removed
    # through a pool of two spawned processes, as `-j 2` runs
    results = execute([Key(f"k{i}") for i in range(3)], n_procs=2, run=big_result)
    assert sorted(results) == ["k0", "k1", "k2"]
    assert all(np.array_equal(r["rgb"], expected) for r in results.values())


def test_bad_options_exit_2(scene, tmp_path):
    runner = CliRunner()
    for args, message in (([scene, "--hsr", "zbuffer,nope"], "unknown 'nope'"),
                          ([scene, "--shade", "toon"], "unknown 'toon'"),
                          ([scene, "--sweep", "subdivide=4..1"], "empty"),
                          ([scene, "--reference", str(tmp_path / "none.exr")], "no such image"),
                          ([str(tmp_path / "none.yaml")], "none.yaml"),
                          ([], "at least one scene")):
        r = runner.invoke(compare_cmd, args + ["-o", str(tmp_path / "r")])
        assert r.exit_code == 2, (args, r.output)
        assert message in r.output, (args, r.output)


# -- the convergence sweep ---------------------------------------------------------------

def test_sweep_counts_triangles_and_phong_beats_gouraud(scene, tmp_path):
    report = run_compare([scene], hsr="zbuffer", shade="gouraud,phong", repeat=1,
                         sweep="subdivide=0..2", output=str(tmp_path / "s"))
    rows = {(r["shade"], r["subdivide"]): r for r in report.rows}
    assert all(r["status"] == "ok" for r in report.rows)
    for level in (0, 1, 2):   # an icosphere of subdivision k has 20 * 4^k faces
        assert rows[("phong", level)]["counts"]["triangles"] == 20 * 4 ** level
        # the classical reason for Phong shading: at equal tessellation it is closer
        assert rows[("phong", level)]["rmse"] < rows[("gouraud", level)]["rmse"]
    assert rows[("gouraud", 2)]["rmse"] < rows[("gouraud", 0)]["rmse"]
    assert report.references[0]["subdivide"] == 2
    assert (tmp_path / "s" / "convergence.png").is_file()


def test_subdivided_meshes(tmp_path):
    from cg4render.geometry.mesh import load_object_mesh
    from cg4render.scene import load_scene

    obj = tmp_path / "octa.obj"
    verts = ["v 1 0 0", "v -1 0 0", "v 0 1 0", "v 0 -1 0", "v 0 0 1", "v 0 0 -1"]
    faces = ["f 1 3 5", "f 3 2 5", "f 2 4 5", "f 4 1 5", "f 3 1 6", "f 2 3 6", "f 4 2 6",
             "f 1 4 6"]
    obj.write_text("\n".join(verts + faces) + "\n")
    (tmp_path / "s.yaml").write_text(
        "objects:\n  - mesh: octa.obj\n  - primitive: cube\n  - primitive: torus\n")
    scene = load_scene(str(tmp_path / "s.yaml"))
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    new_scene, new = subdivided(scene, meshes, 2)
    assert len(new[0].faces) == 8 * 16                 # Loop: x4 per level
    radius = np.linalg.norm(new[0].vertices, axis=1)
    assert radius.max() <= 1 + 1e-12 and radius.min() < 0.9   # smoothed inside the hull
    assert len(new[1].faces) == 12 * 16                # midpoint: x4, still a cube
    assert np.allclose(np.abs(new[1].vertices).max(axis=1), 0.5)
    t = new_scene.objects[2].params
    assert (t["major_sections"], t["minor_sections"]) == (48 * 4, 24 * 4)
    same_scene, same = subdivided(scene, meshes, 0)
    assert np.array_equal(same[0].faces, meshes[0].faces)


def test_loop_subdivision_is_trimesh_s_on_a_closed_mesh():
    """On a closed manifold mesh (no boundary rule involved) one step of loop_subdivide
    gives trimesh's Loop subdivision: the same vertices, even ones first."""
    import trimesh

    from cg4render.geometry.subdivision import loop_subdivide

    sphere = trimesh.creation.icosphere(2)
    v, f = np.asarray(sphere.vertices), np.asarray(sphere.faces, np.int64)
    mine, mine_faces = loop_subdivide(v, f)
    theirs, _ = trimesh.remesh.subdivide_loop(v, f)
    assert mine.shape == theirs.shape and len(mine_faces) == 4 * len(f)
    assert np.abs(mine[:len(v)] - theirs[:len(v)]).max() < 1e-14
    assert np.abs(np.sort(mine, axis=0) - np.sort(theirs, axis=0)).max() < 1e-14


def test_loop_subdivision_keeps_seams_shut_and_boundaries_in_place():
    """The teapot's patch seams (repeated vertices) are welded: every subdivided vertex
    is an affine mix with non-negative weights of the file's, so it stays inside the
    file's bounding box (seams treated as boundaries, with each boundary vertex mixed
    with all its boundary-vertex neighbours, throw spikes far outside it). The boundary
    rules by hand: on two boundary edges 3/4 v + 1/8 (b0 + b1), on four the vertex stays,
    and a boundary edge's new vertex is its midpoint."""
    from cg4render.geometry.mesh import load_object_mesh
    from cg4render.geometry.subdivision import loop_subdivide
    from cg4render.scene import load_scene

    scene = load_scene(os.path.join(REPO, "scenes", "teapot.yaml"))
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    _, (teapot,) = subdivided(scene, meshes, 2)
    lo, hi = meshes[0].vertices.min(axis=0), meshes[0].vertices.max(axis=0)
    assert len(teapot.faces) == 16 * len(meshes[0].faces)
    assert (teapot.vertices >= lo - 1e-12).all() and (teapot.vertices <= hi + 1e-12).all()

    # two triangles meeting at one vertex (a bowtie): each edge is a boundary edge
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], np.float64)
    new, faces = loop_subdivide(v, np.array([[0, 1, 2], [0, 3, 4]]))
    assert np.array_equal(new[0], v[0])                # four boundary edges: it stays
    assert np.allclose(new[1], 0.75 * v[1] + 0.125 * (v[0] + v[2]))     # 3/4 v + 1/8 ...
    assert np.allclose(new[2], 0.75 * v[2] + 0.125 * (v[0] + v[1]))
    odd = {tuple(p) for p in new[5:].round(12)}       # odd vertices: the edge midpoints
    assert odd == {tuple(p) for p in (0.5 * (v[[0, 1, 2, 0, 3, 4]] + v[[1, 2, 0, 3, 4, 0]]))}
    assert len(faces) == 8


# -- scale out ---------------------------------------------------------------------------

def test_local_processes_give_the_same_figures(scene, tmp_path):
    serial = run_compare([scene], hsr="zbuffer", shade="all", repeat=1,
                         output=str(tmp_path / "a"))
    parallel = run_compare([scene], hsr="zbuffer", shade="all", repeat=1, jobs=2,
                           output=str(tmp_path / "b"))
    assert figures(serial) == figures(parallel)
    workers = {r["worker"] for r in parallel.rows}
    assert all(w.split(":")[1] != str(os.getpid()) for w in workers)


def test_dask_local_cluster_gives_the_same_figures(scene, tmp_path):
    distributed = pytest.importorskip("distributed")
    serial = run_compare([scene], hsr="zbuffer", shade="all", repeat=1,
                         output=str(tmp_path / "a"))
    broken = tmp_path / "broken.yaml"
    broken.write_text(f"image: {{width: {W}, height: {H}}}\nobjects:\n  - mesh: gone.obj\n")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  worker_dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        r = CliRunner().invoke(compare_cmd, [scene, str(broken), "--hsr", "zbuffer",
                                             "--repeat", "1",
                                             "--scheduler", cluster.scheduler_address,
                                             "-o", str(tmp_path / "d")])
    assert r.exit_code == 1, r.output               # the broken scene's cases failed ...
    data = load_json(tmp_path / "d")
    failed = [c for c in data["cases"] if c["status"] == "failed"]
    assert [c["key"] for c in failed] == [f"broken-zbuffer-{s}" for s in
                                          ("flat", "gouraud", "phong")]
    assert all("gone.obj" in c["error"] for c in failed)
    data["cases"] = [c for c in data["cases"] if c["status"] == "ok"]   # ... the rest went on
    got = {c["key"]: (c["rmse"], c["max_error"], c["flip_mean"]) for c in data["cases"]}
    want = {c["key"]: (c["rmse"], c["max_error"], c["flip_mean"]) for c in serial.rows}
    assert got == want
    assert all(c["worker"].split(":")[1] != str(os.getpid()) for c in data["cases"])


# -- the contact sheet in a browser -------------------------------------------------------

def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


class ImgSources(HTMLParser):
    def __init__(self):
        super().__init__()
        self.sources = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.sources.append(dict(attrs)["src"])


def load_in_chromium(page: Path, profile: Path) -> dict:
    cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu",
           "--disable-background-networking", "--disable-extensions", "--disable-sync",
           "--no-first-run", "--no-default-browser-check", "--mute-audio",
           f"--user-data-dir={profile}", "--virtual-time-budget=10000", "--dump-dom",
           page.as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    body = re.search(r"<body([^>]*)>", proc.stdout)
    assert body, proc.stdout[-2000:] + proc.stderr[-2000:]
    attrs = dict(re.findall(r'(data-images-\w+)="(\d+)"', body.group(1)))
    assert attrs, f"the page's image check did not run: {body.group(0)}"
    return {k: int(v) for k, v in attrs.items()}


@pytest.mark.skipif(chromium() is None, reason="chromium not installed (apt-get install chromium)")
def test_index_html_loads_every_image_in_headless_chromium(scene, tmp_path):
    out = tmp_path / "r"
    run_compare([scene], hsr="zbuffer", shade="all", repeat=1, output=str(out))
    page = out / "index.html"
    parser = ImgSources()
    parser.feed(page.read_text())
    # error_vs_time, the reference, 3 images and 3 difference images
    assert len(parser.sources) == 8
    assert all(not os.path.isabs(s) and (out / s).is_file() for s in parser.sources)
    seen = load_in_chromium(page, tmp_path / "profile")
    assert seen == {"data-images-loaded": 8, "data-images-broken": 0}
    # and the check can fail: a missing image is counted as broken
    (out / "images" / "ico-zbuffer-flat.diff.png").unlink()
    seen = load_in_chromium(page, tmp_path / "profile")
    assert seen == {"data-images-loaded": 7, "data-images-broken": 1}


def test_png_reference_is_decoded_from_srgb(scene, tmp_path):
    # the case's own 8-bit sRGB PNG as the reference: after decoding, only quantisation
    # remains (half a code in sRGB is at most 0.5/255 * dL/dV <= 0.5/255 * 2.4 in linear)
    first = run_compare([scene], hsr="zbuffer", shade="phong", repeat=1, reference="ssaa:1",
                        output=str(tmp_path / "a"))
    png = tmp_path / "a" / first.rows[0]["image"]
    report = run_compare([scene], hsr="zbuffer", shade="phong", repeat=1,
                         reference=str(png), output=str(tmp_path / "b"))
    row = report.rows[0]
    assert 0 < row["max_error"] <= 0.5 / 255 * 2.4 + 1e-6
    assert row["rmse"] < 1e-3


SWEEP_ICOSPHERE = """
image: {width: 120, height: 90}
lights:
  - {type: ambient, color: [1, 1, 1]}
  - {type: directional, direction: [-0.4, -1, -0.6], color: [0.8, 0.8, 0.8]}
objects:
  - primitive: icosphere
    material: {color: [0.8, 0.5, 0.3], ka: 0.1, kd: 0.7, ks: 0.4, shininess: 40}
"""


@pytest.mark.slow
@pytest.mark.parametrize("name, levels, reference", [
    ("teapot", "0..2", "ssaa:8"), ("icosphere", "0..4", "ssaa:8"),
    ("icosphere", "0..4", "analytic")])
def test_sweep_splits_shading_error_from_sampling_error(tmp_path, name, levels, reference):
    """Against the ssaa:8 reference (64 samples, Phong, the finest level) and the analytic
    one (the same on the ideal sphere; for the teapot, a mesh file, it would be the
    same image): with 16 samples, Phong's interior error is below Gouraud's at every
    level (interior error is shading error), and at every level and shading the edge
    error falls from 1 to 16 samples per pixel (edge error is sampling error)."""
    if name == "teapot":
        scene = os.path.join(REPO, "scenes", "teapot.yaml")
    else:
        scene = str(tmp_path / "icosphere.yaml")
        with open(scene, "w") as f:
            f.write(SWEEP_ICOSPHERE)
    report = run_compare([scene], hsr="zbuffer", shade="gouraud,phong", repeat=1,
                         sweep=f"subdivide={levels}", samples="1,16", width=120, height=90,
                         reference=reference, output=str(tmp_path / "r"))
    rows = {(r["shade"], r["subdivide"], r["samples"]): r for r in report.rows}
    assert all(r["status"] == "ok" for r in report.rows)
    lo, hi = (int(v) for v in levels.split(".."))
    for level in range(lo, hi + 1):
        phong, gouraud = rows["phong", level, 16], rows["gouraud", level, 16]
        assert phong["rmse_interior"] < gouraud["rmse_interior"], level
        for shade in ("gouraud", "phong"):
            assert rows[shade, level, 16]["rmse_edge"] < rows[shade, level, 1]["rmse_edge"]
    assert report.meta["plots"] == ["error_vs_time.png", "convergence.png"]
    assert all(rate is not None and rate < 0
               for rate in report.meta["sampling_rates"].values())


def worker_pids(parent: int) -> list[int]:
    """Pids of the processes whose parent is `parent` (Linux /proc)."""
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == parent:
                pids.append(int(entry))
    return pids


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc"), reason="finds the workers through /proc")
def test_a_killed_worker_is_replaced_and_its_case_retried(tmp_path):
    """`compare -j 2`, one worker SIGKILLed mid-run: a fresh pool finishes every case."""
    import signal
    import subprocess
    import sys
    import time

    # the fixture's scene with 7 subdivisions (327k triangles): cases long enough to kill
    # a worker while it renders, with results as small as the fixture's (32x24 images)
    scene = tmp_path / "ico.yaml"
    scene.write_text(SCENE.replace("subdivisions: 1", "subdivisions: 7"))
    out = tmp_path / "r"
    proc = subprocess.Popen([sys.executable, "-m", "cg4render", "compare", str(scene), "--hsr",
                             "zbuffer,painter", "--shade", "flat,phong", "--repeat", "3",
                             "-j", "2", "-o", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120

    def cg4render_workers():
        # the spawn context starts a resource tracker too: workers run cg4render jobs
        found = []
        for pid in worker_pids(proc.pid):
            try:
                if "resource_tracker" not in open(f"/proc/{pid}/cmdline").read():
                    found.append(pid)
            except OSError:                 # ended since it was listed
                continue
        return found

    workers = []
    while len(workers) < 2 and proc.poll() is None and time.monotonic() < deadline:
        workers = cg4render_workers()
        time.sleep(0.05)
    assert len(workers) >= 2, proc.communicate()
    time.sleep(0.5)                         # let the workers take their first cases
    killed = None
    while killed is None and proc.poll() is None and time.monotonic() < deadline:
        for pid in cg4render_workers():     # a live worker: one may have ended meanwhile
            try:
                os.kill(pid, signal.SIGKILL)
                killed = pid
                break
            except ProcessLookupError:
                continue
    assert killed is not None, ("the run ended before a worker could be killed",
                                proc.communicate())
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, (stdout, stderr)
    status = {c["key"]: c["status"] for c in load_json(out)["cases"]}
    assert len(status) == 4 and set(status.values()) == {"ok"}, status


def test_a_rerun_into_the_same_folder_leaves_no_image_of_the_earlier_run(scene, tmp_path):
    runner = CliRunner()
    out = str(tmp_path / "r")
    args = [scene, "--hsr", "zbuffer", "--repeat", "1", "-o", out]
    assert runner.invoke(compare_cmd, args + ["--shade", "all"]).exit_code == 0
    before = set(os.listdir(Path(out) / "images"))
    (Path(out) / "notes.txt").write_text("mine")
    assert runner.invoke(compare_cmd, args + ["--shade", "flat"]).exit_code == 0
    after = set(os.listdir(Path(out) / "images"))
    assert after < before and not any("gouraud" in n or "phong" in n for n in after)
    assert {r["image"].split("/")[1] for r in load_json(out)["cases"]} <= after
    assert (Path(out) / "notes.txt").read_text() == "mine"     # not ours: left alone


def test_error_vs_time_has_plain_log_ticks_and_min_max_bars(monkeypatch, tmp_path):
    import matplotlib.collections

    from cg4render.tools.compare import plots

    figures_saved = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: figures_saved.append(fig))
    rows = [{"status": "ok", "rmse": 0.01 * k, "hsr": "zbuffer", "shade": shade,
             "precision": "float64", "times": {"total": {"median": t, "min": lo, "max": hi}}}
            for k, (shade, t, lo, hi) in enumerate([("flat", 0.3, 0.25, 0.42),
                                                   ("phong", 0.5, 0.5, 0.5),
                                                   ("gouraud", 0.8, 0.6, 0.9)], start=1)]
    assert plots.plot_error_vs_time(rows, str(tmp_path / "p.png"), "t")
    ax = figures_saved[0].axes[0]
    figures_saved[0].canvas.draw()
    labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    # plain decimals of one or two significant digits (0.2, 0.5, 1, 20), never 3.2x10^-1
    assert labels and all(re.fullmatch(r"0\.0*[1-9][0-9]?|[1-9][0-9]?0*", s) for s in labels), \
        labels
    bars = [seg for c in ax.collections if isinstance(c, matplotlib.collections.LineCollection)
            for seg in c.get_segments()]
    spans = sorted((round(seg[0][0], 6), round(seg[-1][0], 6)) for seg in bars)
    assert spans == [(0.25, 0.42), (0.6, 0.9)]     # no bar where every repeat took 0.5 s
