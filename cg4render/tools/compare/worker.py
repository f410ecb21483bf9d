"""One job, run in a worker (this process, a local process or a Dask worker): render,
time each stage, return the image, the primitive ids and the times.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import tempfile
import time

import numpy as np

from cg4render import stages
from cg4render.errors import UserError
from cg4render.geometry.subdivision import subdivided
from cg4render.tools.compare.jobs import STAGES, Job


def fixed_camera(scene, meshes, width, height):
    """The scene with an explicit camera: the automatic one framing the file's own meshes,
    so that every sweep level and the supersampled reference see the same view."""
    if scene.camera is not None:
        return scene
    from cg4render.geometry.world import geometry_without_normals
    from cg4render.pipeline.screen import camera_matrices

    g, _ = geometry_without_normals(scene, meshes, False, np.float64)
    camera, _, _ = camera_matrices(scene, g.positions, width, height)
    return dataclasses.replace(scene, camera=camera)


def run_job(job: Job) -> dict:
    """Run one job; never raises: a failure comes back as status 'failed' with its message."""
    try:
        return _run_job(job)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001  (one case must not stop the others)
        message = str(exc) if isinstance(exc, UserError) else f"{type(exc).__name__}: {exc}"
        return {"key": job.key, "status": "failed", "error": " ".join(message.split())}


def _warm_imports(job: Job) -> None:
    """Import what the stages import lazily, so a worker's first case is not charged for it."""
    import importlib

    for name in ("OpenImageIO", "cg4render.color",
                 *(["cg4render.post.halftone"] if job.halftone else [])):
        try:
            importlib.import_module(name)
        except ImportError:
            pass


def _run_job(job: Job) -> dict:
    _warm_imports(job)
    from cg4render.geometry.mesh import load_object_mesh
    from cg4render.io.image import write_png
    from cg4render.render import RenderOptions, Stats, image_size, post_process, render_scene
    from cg4render.scene import load_scene

    repeats, png, result, rgb = [], None, None, None
    for _ in range(job.repeat if job.kind == "case" else 1):
        stats = Stats()
        t0 = time.perf_counter()
        with stats.stage(stages.LOAD_SCENE):
            scene = load_scene(job.scene)
        with stats.stage(stages.LOAD_MESHES):
            meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
        base = RenderOptions(width=job.width, height=job.height)
        width, height = image_size(scene, base)
        if job.subdivide is not None:
            with stats.stage(stages.SUBDIVIDE):
                scene = fixed_camera(scene, meshes, width, height)
                scene, meshes = subdivided(scene, meshes, job.subdivide)
        reference = job.kind == "reference"
        options = RenderOptions(
            hsr=job.hsr, shade=job.shade, width=width, height=height,
            precision=job.precision, halftone=job.halftone, keep_size=True,
            threads=job.threads, samples=job.ssaa ** 2 if reference else job.samples,
            aa="ssaa" if reference else job.aa, normals=job.normals)
        result = render_scene(scene, options, stats, meshes=meshes)
        post_process(result, options)
        rgb = result.rgb
        if job.kind == "case":
            with stats.stage(stages.WRITE), tempfile.TemporaryDirectory() as tmp:
                path = os.path.join(tmp, "case.png")
                write_png(path, rgb)
                with open(path, "rb") as fh:
                    png = fh.read()
        total = time.perf_counter() - t0
        grouped = dict.fromkeys(STAGES, 0.0)
        for name, seconds in stats.seconds.items():
            grouped[stages.group_of(name)] += seconds
        repeats.append({"total": total, "stages": grouped, "raw": dict(stats.seconds)})
    return {
        "key": job.key, "status": "ok", "error": "",
        "rgb": np.ascontiguousarray(rgb, dtype=np.float32),
        # each pixel's central sample's ids (with one sample, the pixel centre's)
        "face": None if reference or result.face is None else result.face.astype(np.int64),
        "mixed": result.mixed if reference else None,
        "png": png, "repeats": repeats,
        "counts": dict(result.stats.counts), "notes": dict(result.stats.notes),
        "worker": f"{platform.node()}:{os.getpid()}",
    }
