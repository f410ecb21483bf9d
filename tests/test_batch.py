"""Batches: several scenes in one command give each scene's own bytes; failures stay local."""

import os

import pytest
from click.testing import CliRunner
from conftest import write_scene

from cg4render.cli import main
from cg4render.errors import UserError
from cg4render.tools.batch import output_paths

# three small scenes of different kinds: a primitive with the default lights, two
# objects lit by a point light, a generated mesh seen through an explicit camera
SCENES = {
    "sphere": """
        image: {width: 40, height: 30}
        objects:
          - primitive: icosphere
            subdivisions: 2
        """,
    "pair": """
        image: {width: 36, height: 28}
        lights:
          - {type: ambient, color: [0.2, 0.2, 0.2]}
          - {type: point, position: [2, 3, 4], color: [1, 0.9, 0.8]}
        objects:
          - primitive: cube
            material: {color: [0.9, 0.3, 0.2], ks: 0.5, shininess: 20}
          - primitive: torus
            transform: {translate: [1.5, 0, 0]}
        """,
    "cone": """
        image: {width: 32, height: 32}
        camera: {eye: [0, 1, 4], look_at: [0, 0, 0]}
        objects:
          - primitive: cylinder
        """,
}
BAD = """
    image: {width: 32, height: 24}
    objects:
      - mesh: gone.obj
    """


def scenes_in(folder, bad_at=None):
    paths = [write_scene(folder, text, f"{name}.yaml") for name, text in SCENES.items()]
    if bad_at is not None:
        paths.insert(bad_at, write_scene(folder, BAD, "bad.yaml"))
    return paths


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def single_render_bytes(scene, folder, ext=".png", *options):
    out = os.path.join(folder, os.path.splitext(os.path.basename(scene))[0] + ext)
    r = invoke(scene, "-o", out, "-q", *options)
    assert r.exit_code == 0, r.output
    with open(out, "rb") as fh:
        return fh.read()


def read(path):
    with open(path, "rb") as fh:
        return fh.read()


@pytest.mark.parametrize("ext, options", [(".png", ()), (".exr", ("--shade", "gouraud"))])
def test_batch_writes_the_bytes_of_single_renders(tmp_path, ext, options):
    scenes = scenes_in(tmp_path)
    os.makedirs(tmp_path / "alone")
    alone = {s: single_render_bytes(s, tmp_path / "alone", ext, *options) for s in scenes}
    r = invoke(*scenes, "-o", tmp_path / "batch" / ("{stem}-{hsr}-{shade}" + ext), *options)
    # a template's folder must exist, as a single render's must: every scene fails
    assert r.exit_code == 2 and r.output.count("output folder does not exist") == 3
    os.makedirs(tmp_path / "batch")
    r = invoke(*scenes, "-o", tmp_path / "batch" / ("{stem}-{hsr}-{shade}" + ext), *options)
    assert r.exit_code == 0, r.output
    shade = "gouraud" if options else "phong"
    for s in scenes:
        stem = os.path.splitext(os.path.basename(s))[0]
        assert read(tmp_path / "batch" / f"{stem}-zbuffer-{shade}{ext}") == alone[s]
    assert r.output.strip().splitlines()[-1].startswith("rendered 3 of 3 scenes in ")


def test_a_bad_scene_in_the_middle_is_one_line_and_the_rest_go_on(tmp_path):
    scenes = scenes_in(tmp_path, bad_at=1)
    r = invoke(*scenes, "-o", f"{tmp_path}/out/")          # a folder: made, {stem}.png inside
    assert r.exit_code == 1, r.output
    errors = [line for line in r.output.splitlines() if line.startswith("cg4render:")]
    assert errors == [f"cg4render: {scenes[1]}:4: mesh gone.obj: file not found"]
    assert sorted(os.listdir(tmp_path / "out")) == ["cone.png", "pair.png", "sphere.png"]
    assert r.output.strip().splitlines()[-1].startswith("rendered 3 of 4 scenes in ")
    assert r.output.strip().endswith("(1 failed)")
    os.makedirs(tmp_path / "alone")
    for s in scenes[:1] + scenes[2:]:
        stem = os.path.splitext(os.path.basename(s))[0]
        assert read(tmp_path / "out" / f"{stem}.png") == single_render_bytes(s, tmp_path / "alone")


def test_exit_2_when_no_scene_could_be_rendered(tmp_path):
    bad = write_scene(tmp_path, BAD, "bad.yaml")
    other = write_scene(tmp_path, BAD.replace("gone", "missing"), "other.yaml")
    r = invoke(bad, other, "-o", tmp_path / "{stem}.png")
    assert r.exit_code == 2, r.output
    assert "rendered 0 of 2 scenes" in r.output
    assert not list(tmp_path.glob("*.png"))


def test_output_templates_by_hand(tmp_path):
    scenes = ["a/x.yaml", "b/y.yml"]
    assert output_paths(scenes, "out/{stem}-{hsr}.exr", "painter", "flat") == \
        ["out/x-painter.exr", "out/y-painter.exr"]
    assert output_paths(scenes, "o/", "zbuffer", "phong") == [os.path.join("o", "x.png"),
                                                              os.path.join("o", "y.png")]
    with pytest.raises(UserError, match=r"unknown field \{name\}"):
        output_paths(scenes, "{name}.png", "zbuffer", "phong")
    with pytest.raises(UserError, match="a/x.yaml and c/x.yaml would both be written"):
        output_paths(["a/x.yaml", "c/x.yaml"], "out/{stem}.png", "zbuffer", "phong")
    scene = write_scene(tmp_path, SCENES["sphere"])
    r = invoke(scene, scene, "-o", tmp_path / "same.png")    # no {stem}: refused, nothing run
    assert r.exit_code == 2 and "would both be written" in r.output
    assert not (tmp_path / "same.png").exists()


def test_local_processes_write_the_same_bytes(tmp_path):
    scenes = scenes_in(tmp_path, bad_at=2)
    r = invoke(*scenes, "-o", f"{tmp_path}/serial/")
    assert r.exit_code == 1, r.output
    r = invoke(*scenes, "-j", 2, "-o", f"{tmp_path}/parallel/")
    assert r.exit_code == 1, r.output
    assert f"{scenes[2]}:4: mesh gone.obj: file not found" in r.output
    for name in ("sphere", "pair", "cone"):
        assert read(tmp_path / "parallel" / f"{name}.png") == \
            read(tmp_path / "serial" / f"{name}.png")


@pytest.mark.slow
def test_dask_local_cluster_writes_the_same_bytes(tmp_path):
    distributed = pytest.importorskip("distributed")
    scenes = scenes_in(tmp_path, bad_at=1)
    r = invoke(*scenes, "-o", f"{tmp_path}/serial/")
    assert r.exit_code == 1, r.output
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  worker_dashboard_address=None) as cluster:
        r = invoke(*scenes, "--scheduler", cluster.scheduler_address,
                   "-o", f"{tmp_path}/dask/")
    assert r.exit_code == 1, r.output
    assert f"{scenes[1]}:4: mesh gone.obj: file not found" in r.output
    assert "rendered 3 of 4 scenes" in r.output
    for name in ("sphere", "pair", "cone"):
        assert read(tmp_path / "dask" / f"{name}.png") == read(tmp_path / "serial" / f"{name}.png")


def test_unreachable_scheduler_is_one_line_exit_2(tmp_path):
    scene = write_scene(tmp_path, SCENES["sphere"])
    r = invoke(scene, "--scheduler", "tcp://127.0.0.1:9", "-o", tmp_path / "{stem}.png")
    assert r.exit_code == 2, r.output
    assert "cannot connect to the Dask scheduler" in r.output
