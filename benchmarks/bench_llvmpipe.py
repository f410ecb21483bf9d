"""Side by side with Mesa's llvmpipe: render after load against clear + draw + finish + readback.

    python benchmarks/bench_llvmpipe.py            # bunny, nefertiti (100k), icosphere (1.3M)
    python benchmarks/bench_llvmpipe.py --quick    # fewer repeats

The same view (cg4render's camera, framed on the mesh), the same formula (Phong, an
ambient, a directional and a point light, back faces culled), 1920x1080, one thread each
(LP_NUM_THREADS=1 for llvmpipe). The GL side is `gl_reference.py`; its image is compared
with cg4render's on the pixels both cover. Without moderngl or Mesa's EGL the table
prints a "skipped" row.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("LP_NUM_THREADS", "1")   # before Mesa loads: llvmpipe on one thread

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import BUNNY, MESHES, ROOT, format_table, median_time  # noqa: E402
from gl_reference import GLReference, create_context, gl_inputs  # noqa: E402

WIDTH, HEIGHT = 1920, 1080
MATERIAL = {"color": [0.8, 0.5, 0.3], "ka": 0.1, "kd": 0.7, "ks": 0.25, "shininess": 32}


def icosphere_mesh(subdivisions: int = 8):
    """The icosphere of `subdivisions` (20 4^s triangles; the YAML primitive stops at 7)."""
    from cg4render.geometry.mesh import Mesh
    from cg4render.geometry.solids import icosphere

    return Mesh(*icosphere(subdivisions))


def lit_document(mesh_path: str | None, mesh, rotate=(20.0, 30.0, 0.0)) -> dict:
    """The scene document of one object lit by ambient, directional and point lights.

    The point light sits above the front-right of the object's bounding sphere, so every
    mesh, whatever its units, gets the same lighting.
    """
    def document(point_light):
        return {"image": {"width": WIDTH, "height": HEIGHT},
                "lights": [{"type": "ambient", "color": [0.1, 0.1, 0.1]},
                           {"type": "directional", "direction": [-0.4, -0.6, -1.0],
                            "color": [0.7, 0.7, 0.7]},
                           {"type": "point", "position": point_light,
                            "color": [0.6, 0.55, 0.5]}],
                "objects": [{**({"mesh": mesh_path} if mesh_path else {"primitive": "cube"}),
                             "material": MATERIAL, "transform": {"rotate": list(rotate)}}]}

    centre, radius = world_sphere(scene_of(document([0.0, 0.0, 0.0])), mesh)
    return document((centre + radius * np.array([1.2, 1.5, 2.0])).tolist())


def world_sphere(scene, mesh) -> tuple:
    """(centre (3,), radius) of the sphere about the bounding box's centre through the
    farthest vertex of `mesh`, placed by the scene's one object's transform."""
    from cg4render.geometry.mesh import apply_affine, world_from_object

    world = apply_affine(world_from_object(scene.objects[0].transform), mesh.vertices)[:, :3]
    centre = (world.min(axis=0) + world.max(axis=0)) / 2
    return centre, float(np.max(np.linalg.norm(world - centre, axis=1)))


def scene_of(document: dict, path: str = os.path.join(ROOT, "scenes", "bench.yaml")):
    """The Scene of a document, as if read from `path`."""
    import yaml

    from cg4render.scene import parse_yaml, scene_from_document

    return scene_from_document(parse_yaml(yaml.safe_dump(document), path), path)


def lit_scene(mesh_path: str | None, mesh, rotate=(20.0, 30.0, 0.0)):
    """The Scene of lit_document."""
    return scene_of(lit_document(mesh_path, mesh, rotate))


def image_difference(ours, ours_covered, theirs, theirs_covered) -> dict:
    """Absolute RGB differences on the pixels both cover; pixels only one covers."""
    both = ours_covered & theirs_covered
    diff = np.abs(ours[both].astype(np.float64) - theirs[both])
    return {"max": float(diff.max()) if diff.size else 0.0,
            "p999": float(np.quantile(diff, 0.999)) if diff.size else 0.0,
            "mean": float(diff.mean()) if diff.size else 0.0,
            "one side": int(np.count_nonzero(ours_covered ^ theirs_covered)),
            "both": int(np.count_nonzero(both))}


def compare_case(label, mesh_path, mesh, ctx, repeat):
    """One row of the table: our medians on 1 and 2 threads, llvmpipe's, the difference."""
    from cg4render.render import RenderOptions, render_scene

    scene = lit_scene(mesh_path, mesh)
    meshes = [mesh]
    times = {}
    options = {n: RenderOptions(threads=n, keep_buffers=False) for n in (1, 2)}
    times[1, time.process_time], result = median_time(
        lambda: render_scene(scene, options[1], meshes=meshes), repeat, clock=time.process_time)
    # one and two threads in turn, so both see the same moments of a machine whose speed
    # drifts (other virtual machines on the host): their ratio is what the column shows
    walls, cpus = interleaved_times([lambda n=n: render_scene(scene, options[n],
                                                              meshes=meshes)
                                     for n in (1, 2)], 2 * repeat + 1)
    times[1, time.perf_counter], times[2, time.perf_counter] = walls
    # the CPU two threads spend for one thread's work: above 1, contention (the memory
    # both cores share), which bounds two threads at 2 / that
    cpu_growth = f"{cpus[1] / cpus[0]:.2f}"
    ours_cpu, ours_wall = times[1, time.process_time], times[1, time.perf_counter]
    row = [label, len(mesh.faces), result.stats.counts.get("visible pixels", 0),
           f"{ours_cpu * 1e3:.0f}"]
    if ctx is None:
        return row + ["", "", f"{ours_wall * 1e3:.0f}", "",
                      f"{times[2, time.perf_counter] * 1e3:.0f}",
                      f"{ours_wall / times[2, time.perf_counter]:.2f}", cpu_growth, "", ""]
    gl = GLReference(ctx, *gl_inputs(scene, meshes, WIDTH, HEIGHT), WIDTH, HEIGHT)
    gl_cpu, _ = median_time(gl.draw, repeat, clock=time.process_time)
    gl_wall, (_, gl_rgb, gl_covered) = median_time(gl.draw, repeat)
    gl.release()
    full = render_scene(scene, RenderOptions(threads=2), meshes=meshes)
    d = image_difference(full.rgb, full.face >= 0, gl_rgb, gl_covered)
    return row + [f"{gl_cpu * 1e3:.0f}", f"{ours_cpu / gl_cpu:.2f}",
                  f"{ours_wall * 1e3:.0f}", f"{gl_wall * 1e3:.0f}",
                  f"{times[2, time.perf_counter] * 1e3:.0f}",
                  f"{ours_wall / times[2, time.perf_counter]:.2f}", cpu_growth,
                  f"{d['max']:.1e} / {d['p999']:.1e} / {d['mean']:.1e}",
                  f"{d['one side']} of {d['both']}"]


def framed_camera(scene, mesh, distance: float, fov: float) -> dict:
    """A camera `distance` bounding radii in front of the object's centre (+z), looking
    at it with a vertical field of view `fov` degrees."""
    centre, radius = world_sphere(scene, mesh)
    return {"eye": (centre + [0.0, 0.0, distance * radius]).tolist(),
            "look_at": centre.tolist(), "fov": fov, "near": 0.01 * radius,
            "far": (distance + 2.0) * radius}


# views the main table does not take: other rotations, and cameras of their own
OTHER_VIEWS = {
    "rotated (90, 0, 0)": ((90.0, 0.0, 0.0), None),
    "rotated (-60, 45, 0)": ((-60.0, 45.0, 0.0), None),
    "close-up (fov 15)": ((20.0, 30.0, 0.0), (2.5, 15.0)),
    "camera inside the bounding sphere": ((20.0, 30.0, 0.0), (0.6, 60.0)),
    "far away (a small image of it)": ((20.0, 30.0, 0.0), (12.0, 30.0)),
}


def unwelded(mesh):
    """The mesh with every face on its own three vertices (as an OBJ with a normal or a
    texture coordinate per face corner is read): the positions must be welded."""
    from cg4render.geometry.mesh import Mesh

    return Mesh(mesh.vertices[mesh.faces].reshape(-1, 3),
                np.arange(3 * len(mesh.faces), dtype=np.int64).reshape(-1, 3))


def subdivided(mesh, times: int):
    """The mesh split 4 to 1 `times` times (trimesh.remesh.subdivide): 4^times the faces."""
    import trimesh

    from cg4render.geometry.mesh import Mesh

    v, f = mesh.vertices, mesh.faces
    for _ in range(times):
        v, f = trimesh.remesh.subdivide(v, f)
    return Mesh(np.asarray(v, np.float64), np.asarray(f, np.int64))


def other_view_rows(ctx, repeat: int) -> list:
    """Rows of one thread's CPU ms against llvmpipe's on the views of OTHER_VIEWS (bunny,
    Nefertiti) and on meshes of other make (the bunny unwelded; Nefertiti subdivided to
    1.6M triangles)."""
    from cg4render.geometry.mesh import load_mesh_file
    from cg4render.render import RenderOptions, render_scene

    bunny = load_mesh_file(BUNNY, BUNNY, None)
    nefertiti_path = os.path.join(MESHES, "nefertiti.obj")
    nefertiti = load_mesh_file(nefertiti_path, nefertiti_path, None)
    cases = [(f"{name}, {view}", mesh, rotate, camera)
             for name, mesh in (("bunny", bunny), ("Nefertiti", nefertiti))
             for view, (rotate, camera) in OTHER_VIEWS.items()]
    cases += [("bunny unwelded", unwelded(bunny), (20.0, 30.0, 0.0), None),
              ("Nefertiti subdivided twice", subdivided(nefertiti, 2), (20.0, 30.0, 0.0), None)]
    options = RenderOptions(threads=1, keep_buffers=False)
    rows = []
    for label, mesh, rotate, camera in cases:
        document = lit_document(None, mesh, rotate)   # the mesh itself is given below
        if camera is not None:
            document["camera"] = framed_camera(scene_of(document), mesh, *camera)
        scene = scene_of(document)
        ours, result = median_time(lambda s=scene, m=mesh: render_scene(s, options,
                                                                         meshes=[m]),
                                   repeat, clock=time.process_time)
        gl = GLReference(ctx, *gl_inputs(scene, [mesh], WIDTH, HEIGHT), WIDTH, HEIGHT)
        theirs, _ = median_time(gl.draw, repeat, clock=time.process_time)
        gl.release()
        rows.append([label, len(mesh.faces), result.stats.counts.get("visible pixels", 0),
                     f"{ours * 1e3:.0f}", f"{theirs * 1e3:.0f}", f"{ours / theirs:.2f}"])
    return rows


def interleaved_times(calls, repeat: int) -> tuple:
    """([median wall s], [median CPU s of the process]) of each of `calls`, run in turn
    `repeat` times after one warm-up round (round by round: a, b, a, b, ...)."""
    for call in calls:
        call()
    walls, cpus = [[] for _ in calls], [[] for _ in calls]
    for _ in range(repeat):
        for call, wall, cpu in zip(calls, walls, cpus):
            t0, c0 = time.perf_counter(), time.process_time()
            call()
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
    return [float(np.median(w)) for w in walls], [float(np.median(c)) for c in cpus]


def child_seconds(argvs, repeat):
    """[(median wall s, median CPU s)] of each child process in `argvs` (its user + system
    time), the commands run in turn, round by round, after one round that warms the file
    cache."""
    import resource
    import subprocess

    walls, cpus = [[] for _ in argvs], [[] for _ in argvs]
    for _ in range(repeat + 1):
        for argv, wall, cpu in zip(argvs, walls, cpus):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True)
            wall.append(time.perf_counter() - t0)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return [(float(np.median(w[1:])), float(np.median(c[1:]))) for w, c in zip(walls, cpus)]


def whole_process_rows(mesh_path, mesh, repeat):
    """Rows of the whole command against the GL reference's whole process, bunny 1080p.

    Both start Python, read the scene and the OBJ, render one thread and write the PNG:
    `cg4render scene.yaml -o out.png --threads 1` against `gl_reference.py scene.yaml
    out.png` (cg4render's loader, normals and PNG writer around the GL draw).
    """
    import tempfile

    import yaml

    here = os.path.dirname(os.path.abspath(__file__))
    command = os.path.join(os.path.dirname(sys.executable), "cg4render")
    with tempfile.TemporaryDirectory() as tmp:
        scene_path = os.path.join(tmp, "scene.yaml")
        with open(scene_path, "w") as fh:
            yaml.safe_dump(lit_document(mesh_path, mesh), fh)
        ours, ours2, gl = child_seconds(
            [[command, scene_path, "-o", os.path.join(tmp, "ours.png"), "--threads", "1"],
             [command, scene_path, "-o", os.path.join(tmp, "ours.png"), "--threads", "2"],
             [sys.executable, os.path.join(here, "gl_reference.py"), scene_path,
              os.path.join(tmp, "gl.png")]], repeat)
    return [["cg4render, 1 thread", f"{ours[0] * 1e3:.0f}", f"{ours[1] * 1e3:.0f}",
             f"{ours[0] / gl[0]:.2f}", f"{ours[1] / gl[1]:.2f}"],
            ["cg4render, 2 threads", f"{ours2[0] * 1e3:.0f}", f"{ours2[1] * 1e3:.0f}",
             f"{ours2[0] / gl[0]:.2f}", f"{ours2[1] / gl[1]:.2f}"],
            ["llvmpipe (gl_reference.py)", f"{gl[0] * 1e3:.0f}", f"{gl[1] * 1e3:.0f}",
             "1.00", "1.00"]]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--mesh", choices=("bunny", "nefertiti", "icosphere"), action="append",
                        help="only these meshes (repeatable; default all three)")
    parser.add_argument("--no-whole", action="store_true",
                        help="skip the whole-process table")
    args = parser.parse_args(argv)
    repeat = 3 if args.quick else 5
    from cg4render.geometry.mesh import load_mesh_file
    from cg4render.memory import retain_freed_memory

    # the allocator's policy before Mesa starts its threads, as a command has it before
    # any thread exists: threads made earlier keep arenas of their own (memory.py)
    retain_freed_memory()
    ctx, why = create_context()
    cases = [("Stanford bunny", BUNNY), ("Nefertiti", os.path.join(MESHES, "nefertiti.obj")),
             ("icosphere, 8 subdivisions", None)]
    if args.mesh:
        cases = [c for c, name in zip(cases, ("bunny", "nefertiti", "icosphere"))
                 if name in args.mesh]
    rows = []
    for label, path in cases:
        mesh = load_mesh_file(path, path, None) if path else icosphere_mesh(8)
        rows.append(compare_case(label, path, mesh, ctx, repeat if path else 3))
    renderer = ctx.info["GL_RENDERER"] if ctx is not None else "skipped: " + why
    from bench_core import probe_text

    print(f"render after load, 1920x1080, Phong, ambient + directional + point light, back "
          f"faces culled; median ms (CPU of the process, and wall; the walls of one and two "
          f"threads taken in turn); GL: {renderer}, LP_NUM_THREADS="
          f"{os.environ['LP_NUM_THREADS']} (clear + draw + finish + readback of RGBA32F); RGB "
          f"difference on the pixels both cover; {probe_text()}")
    print(format_table(["mesh", "triangles", "visible px", "cg4render CPU", "llvmpipe CPU",
                        "ratio", "cg4render wall", "llvmpipe wall", "cg4render 2 threads wall",
                        "1 / 2 threads", "CPU 2 / 1 threads", "|RGB diff| max / 99.9% / mean",
                        "px covered by one only"], rows))
    print()
    if ctx is None:
        print(f"llvmpipe: skipped: {why}")
        return
    print("other views and meshes, one thread, render after load, 1920x1080, median CPU ms "
          "(targets: <= 1.5x to 100k triangles, <= 2.0x at 1.3M and more)")
    print(format_table(["case", "triangles", "visible px", "cg4render CPU", "llvmpipe CPU",
                        "ratio"], other_view_rows(ctx, repeat)))
    print()
    if args.no_whole:
        return
    print(f"whole process, bunny 1920x1080 to PNG (start-up, scene and OBJ read, normals, "
          f"render, PNG write); median of {repeat} child processes, ms; {probe_text()}")
    print(format_table(["process", "wall", "CPU", "wall ratio", "CPU ratio"],
                       whole_process_rows(BUNNY, load_mesh_file(BUNNY, BUNNY, None), repeat)))


if __name__ == "__main__":
    main()
