"""Batch comparison: time each case, score it against one reference; exact figures first, then FLIP.

A case is one of scene x hsr x shade (x precision, halftone, subdivision level, samples
per pixel, anti-aliasing). Each case's error is split into edge error (over the pixels
whose reference footprint holds more than one primitive, or one and the background: the
sampling error) and interior error (the rest: the shading error).

A case renders in a worker (this process, `-j N` local processes, or a Dask cluster)
and returns its image, visibility buffer and per-stage times; the figures are computed
here, in one place, from those arrays, so every back end gives the same numbers.

Figures are computed on linear RGB clamped to [0, 1] (what a PNG can show, before its
sRGB encoding), exactly the values written to ``images/<case>.exr``: `idiff` on that
file and the reference's EXR prints the same mean, RMS, PSNR and maximum error.
"""

from __future__ import annotations

import csv
import dataclasses
import html
import io
import json
import math
import os
import platform
import re
import statistics
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass, field

import numpy as np

from cg4render import stages
from cg4render.errors import UserError
from cg4render.io.image import write_bytes

SHADES = ("flat", "gouraud", "phong")
PRECISIONS = ("float64", "float32")
STAGES = tuple(name for name, _ in stages.GROUPS) + (stages.OTHER,)
SORT_KEYS = ("rmse", "time", "psnr", "flip", "name")
SAMPLE_CHOICES = ("1", "4", "16", "64")
AA_CHOICES = ("msaa", "ssaa")
# --reference ssaa:N: N x N samples per pixel (k must be a power of two)
REFERENCE_GRIDS = (1, 2, 4, 8)


# ---------------------------------------------------------------------------------------
# The matrix

@dataclass(frozen=True)
class Job:
    """One render to run in a worker: a case of the matrix, a reference, or a visibility pass.

    kind : "case" (timed `repeat` times, PNG written), "reference" (`ssaa` x `ssaa`
    samples per pixel, every one shaded, box-filtered) or "visibility" (the z-buffer's
    primitive ids).
    subdivide : None, or the level of the convergence sweep (see `subdivided`).
    width, height : the image size (None: the scene's).
    samples, aa : a case's samples per pixel and anti-aliasing (msaa or ssaa).
    normals : "mesh", or "ideal" (the analytic reference: see RenderOptions.normals).
    """

    kind: str
    scene: str
    label: str
    hsr: str = "zbuffer"
    shade: str = "phong"
    precision: str = "float64"
    halftone: str | None = None
    subdivide: int | None = None
    width: int | None = None
    height: int | None = None
    ssaa: int = 1
    repeat: int = 1
    threads: int = 1
    samples: int = 1
    aa: str = "msaa"
    normals: str = "mesh"

    @property
    def key(self) -> str:
        level = "" if self.subdivide is None else f"-sub{self.subdivide}"
        if self.kind == "reference":
            return f"{self.label}{level}-reference"
        if self.kind == "visibility":
            return f"{self.label}{level}-zbuffer-ids"
        parts = [self.label, self.hsr, self.shade]
        if self.precision != "float64":
            parts.append(self.precision)
        if self.halftone:
            parts.append(self.halftone)
        if self.samples > 1:
            parts.append(f"{self.aa}{self.samples}")
        return "-".join(parts) + level


def scene_labels(paths) -> list:
    """Short unique names: the file stem, with its parent folder if two stems collide."""
    stems = [os.path.splitext(os.path.basename(p))[0] for p in paths]
    labels = []
    for path, stem in zip(paths, stems):
        label = stem
        if stems.count(stem) > 1:
            label = f"{os.path.basename(os.path.dirname(os.path.abspath(path)))}_{stem}"
        labels.append(re.sub(r"[^A-Za-z0-9_.+=]", "_", label))
    for i, label in enumerate(labels):  # still equal (same folder name): number them
        if labels.count(label) > 1:
            labels[i] = f"{label}_{i}"
    return labels


def parse_list(value: str, choices, what: str, all_means=None) -> list:
    """'a,b' or 'all' -> a list of names from `choices` (UserError on others)."""
    names = [v.strip() for v in str(value).split(",") if v.strip()]
    if names == ["all"]:
        return list(all_means if all_means is not None else choices)
    bad = [n for n in names if n not in choices]
    if bad or not names:
        raise UserError(f"--{what}: unknown {', '.join(repr(b) for b in bad) or 'empty list'} "
                        f"(choose from {', '.join(choices)}, or all)")
    return list(dict.fromkeys(names))


def parse_sweep(value: str | None):
    """'subdivide=0..4' or 'subdivide=0,2,3' -> [0, 1, 2, 3, 4] (None without a sweep)."""
    if not value:
        return None
    m = re.fullmatch(r"\s*subdivide\s*=\s*(\d+)\s*\.\.\s*(\d+)\s*", value)
    if m:
        lo, hi = int(m.group(1)), int(m.group(2))
        if lo > hi:
            raise UserError(f"--sweep {value}: the range is empty ({lo} > {hi})")
        levels = list(range(lo, hi + 1))
    else:
        m = re.fullmatch(r"\s*subdivide\s*=\s*(\d+(?:\s*,\s*\d+)*)\s*", value)
        if not m:
            raise UserError(f"--sweep {value!r}: expected subdivide=LO..HI or subdivide=A,B,C")
        levels = sorted({int(v) for v in m.group(1).split(",")})
    if levels[-1] > 6:
        raise UserError(f"--sweep {value}: level {levels[-1]} is over 6 "
                        "(each level multiplies the triangles by 4)")
    return levels


# the analytic reference's samples per pixel side (as the default ssaa:8)
ANALYTIC_GRID = 8


def parse_reference(value: str):
    """'ssaa:N' -> ('ssaa', N); 'analytic' -> ('analytic', ANALYTIC_GRID); anything else
    is an image path -> ('image', path)."""
    if value.strip() == "analytic":
        return "analytic", ANALYTIC_GRID
    m = re.fullmatch(r"ssaa:(\d+)", value.strip())
    if m:
        n = int(m.group(1))
        if n not in REFERENCE_GRIDS:
            raise UserError(f"--reference {value}: N must be one of "
                            f"{', '.join(map(str, REFERENCE_GRIDS))} (N x N samples per pixel)")
        return "ssaa", n
    if not os.path.isfile(value):
        raise UserError("--reference: no such image (or use ssaa:N)", path=value)
    return "image", os.path.abspath(value)


def build_cases(scenes, labels, hsrs, shades, precisions, halftones, levels, width, height,
                repeat, threads, samples=(1,), aas=("msaa",)) -> list:
    """The matrix in report order: scene, subdivision, hsr, shade, precision, halftone,
    samples, anti-aliasing (one sample per pixel is one case whatever `aas`)."""
    sampling = [(n, aa) for n in samples for aa in (aas if n > 1 else aas[:1])]
    cases = []
    for scene, label in zip(scenes, labels):
        for level in (levels or [None]):
            for hsr in hsrs:
                for shade in shades:
                    for precision in precisions:
                        for tone in halftones:
                            for n, aa in sampling:
                                cases.append(Job("case", scene, label, hsr, shade, precision,
                                                 tone, level, width, height, 1, repeat,
                                                 threads, n, aa))
    return cases


def support_jobs(cases, reference_kind, ssaa, levels, threads) -> list:
    """References (one per scene, at the finest level) and z-buffer id passes where no
    z-buffer float64 case of the matrix already gives them."""
    jobs, seen = [], set()
    finest = levels[-1] if levels else None
    for c in cases:
        if reference_kind in ("ssaa", "analytic") and (c.label, "ref") not in seen:
            seen.add((c.label, "ref"))
            jobs.append(Job("reference", c.scene, c.label, "zbuffer", "phong", "float64", None,
                            finest, c.width, c.height, ssaa, 1, threads,
                            normals="ideal" if reference_kind == "analytic" else "mesh"))
    have_ids = {(c.label, c.subdivide) for c in cases
                if c.hsr == "zbuffer" and c.precision == "float64" and c.samples == 1}
    for c in cases:
        if (c.label, c.subdivide) not in have_ids and (c.label, c.subdivide, "ids") not in seen:
            seen.add((c.label, c.subdivide, "ids"))
            jobs.append(Job("visibility", c.scene, c.label, "zbuffer", "flat", "float64", None,
                            c.subdivide, c.width, c.height, 1, 1, threads))
    return jobs


# ---------------------------------------------------------------------------------------
# In the worker: one job

def subdivided(scene, meshes, level: int):
    """The scene at sweep level `level` (absolute, not relative to the file).

    icosphere: subdivisions = level; cylinder and torus: sections x 2^level; plane and
    cube: `level` midpoint subdivisions (flat faces keep their shape); mesh files:
    `level` Loop subdivisions (level 0 is the file; the file's normals are dropped,
    since they no longer match the vertices).

    Returns
    -------
    scene, meshes : the new scene (primitive parameters changed) and its meshes.
    """
    import trimesh.remesh

    from cg4render.geometry.mesh import Mesh, flipped
    from cg4render.geometry.primitives import make_primitive

    objects, out = [], []
    for obj, mesh in zip(scene.objects, meshes):
        params = dict(obj.params or {})
        if obj.primitive == "icosphere":
            params["subdivisions"] = level
        elif obj.primitive == "cylinder":
            params["sections"] = int(params["sections"]) * 2 ** level
        elif obj.primitive == "torus":
            params["major_sections"] = int(params["major_sections"]) * 2 ** level
            params["minor_sections"] = int(params["minor_sections"]) * 2 ** level
        if obj.primitive in ("icosphere", "cylinder", "torus"):
            obj = dataclasses.replace(obj, params=params)
            mesh = make_primitive(obj.primitive, params)
            if obj.flip_winding:
                mesh = flipped(mesh)
        elif level > 0:
            v, f = mesh.vertices, mesh.faces
            if obj.primitive in ("plane", "cube"):
                for _ in range(level):
                    v, f = trimesh.remesh.subdivide(v, f)
            else:
                v, f = trimesh.remesh.subdivide_loop(v, f, iterations=level)
            mesh = Mesh(np.asarray(v, np.float64), np.asarray(f, np.int64), None)
        objects.append(obj)
        out.append(mesh)
    return dataclasses.replace(scene, objects=tuple(objects)), out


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

    for name in ("OpenImageIO", "trimesh", "trimesh.creation", "trimesh.remesh",
                 "cg4render.color", *(["cg4render.post.halftone"] if job.halftone else [])):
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
        # ids at pixel centres only (with samples, the central sample is another point)
        "face": None if job.ssaa > 1 or job.samples > 1 or result.face is None
        else result.face.astype(np.int64),
        "mixed": result.mixed if reference else None,
        "png": png, "repeats": repeats,
        "counts": dict(result.stats.counts), "notes": dict(result.stats.notes),
        "worker": f"{platform.node()}:{os.getpid()}",
    }


# ---------------------------------------------------------------------------------------
# Running jobs: here, in local processes, or on a Dask cluster

class Progress:
    """A one-line progress bar on stderr, drawn only when stderr is a terminal."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.enabled = total, 0, enabled and total > 0
        self.t0 = time.perf_counter()

    def step(self, label: str = ""):
        self.done += 1
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / self.total)
        bar = "#" * filled + "." * (width - filled)
        elapsed = time.perf_counter() - self.t0
        sys.stderr.write(f"\r[{bar}] {self.done}/{self.total} {elapsed:6.1f} s {label[:40]:<40}")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


def execute(jobs, n_procs: int = 1, scheduler: str | None = None, progress=None,
            on_result=None, run=None) -> dict:
    """Run every job. Each result goes to ``on_result(job, result)`` as it arrives (then
    nothing is kept here); without it, the results come back as a dict key -> result.
    A job whose worker dies is retried once in a fresh pool of workers, then comes back
    failed, like any other failure.

    run : the function a worker applies to a job (a module-level function, so that it
    pickles; it never raises), `run_job` unless given; jobs need a `key`.
    """
    progress = progress or Progress(len(jobs), False)
    run = run or run_job
    results = {}

    def done(job, res):
        if on_result is None:
            results[job.key] = res
        else:
            on_result(job, res)
        progress.step(job.key)

    try:
        if scheduler:
            _execute_dask(jobs, scheduler, done, run)
        elif n_procs > 1 and len(jobs) > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed
            from concurrent.futures.process import BrokenProcessPool

            # spawn, not fork: the parent may hold OpenImageIO and numpy threads
            context = multiprocessing.get_context("spawn")
            # a worker that dies (killed, out of memory) breaks the whole pool: every
            # unfinished job goes to a fresh pool, and a job in two broken pools fails
            pending, broken = list(jobs), {}
            while pending:
                with ProcessPoolExecutor(max_workers=n_procs, mp_context=context) as pool:
                    futures = {pool.submit(run, job): job for job in pending}
                    pending = []
                    for future in as_completed(futures):
                        job = futures[future]
                        try:
                            res = future.result()
                        except BrokenProcessPool as exc:
                            broken[job.key] = broken.get(job.key, 0) + 1
                            if broken[job.key] < 2:
                                pending.append(job)
                                continue
                            res = _failed(job, exc)
                        except Exception as exc:  # the job could not be sent or returned
                            res = _failed(job, exc)
                        done(job, res)
        else:
            for job in jobs:
                done(job, run(job))
    finally:
        progress.close()
    return results


def _failed(job, exc) -> dict:
    return {"key": job.key, "status": "failed",
            "error": " ".join(f"{type(exc).__name__}: {exc}".split())}


def _execute_dask(jobs, address: str, done, run=run_job) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise UserError("--scheduler needs Dask distributed: pip install 'cg4render[dask]'") \
            from None
    try:
        client = Client(address, timeout="10s")
    except Exception as exc:  # OSError, TimeoutError, ValueError for a bad address
        raise UserError(f"cannot connect to the Dask scheduler at {address}: "
                        f"{' '.join(str(exc).split())}") from None
    try:
        token = uuid.uuid4().hex[:8]
        futures = {client.submit(run, job, key=f"cg4render-{token}-{i}", pure=False): job
                   for i, job in enumerate(jobs)}
        for future in as_completed(list(futures)):
            job = futures[future]
            try:
                done(job, future.result())
            except Exception as exc:  # a worker lost, or the task erred outside run_job
                done(job, _failed(job, exc))
    finally:
        client.close()


#: What a run writes into its report folder; a new run removes the earlier run's first,
#: so no image of a case it no longer has stays behind (other files are left alone).
REPORT_PLOTS = ("error_vs_time.png", "convergence.png")
REPORT_IMAGE_SUFFIXES = (".png", ".exr")


def remove_earlier_run(out_dir: str) -> None:
    """Delete the images and plots an earlier run left in `out_dir` (images/*.png|exr)."""
    images = os.path.join(out_dir, "images")
    stale = [os.path.join(images, n) for n in sorted(os.listdir(images))
             if n.endswith(REPORT_IMAGE_SUFFIXES)]
    stale += [os.path.join(out_dir, n) for n in REPORT_PLOTS]
    for path in stale:
        if os.path.isfile(path):
            os.unlink(path)


# ---------------------------------------------------------------------------------------
# Figures

def time_summary(repeats) -> dict:
    """Median, min and max seconds of the total and of each stage group."""
    out = {}
    totals = [r["total"] for r in repeats]
    out["total"] = {"median": statistics.median(totals), "min": min(totals), "max": max(totals)}
    for stage in STAGES:
        values = [r["stages"].get(stage, 0.0) for r in repeats]
        out[stage] = {"median": statistics.median(values), "min": min(values),
                      "max": max(values)}
    return out


def displayable(rgb: np.ndarray) -> np.ndarray:
    """(h, w, 3) linear -> float32 clamped to [0, 1]: the values every figure is computed on."""
    return np.clip(np.asarray(rgb, dtype=np.float32), 0.0, 1.0)


def error_figures(reference: np.ndarray, image: np.ndarray) -> dict:
    """RMSE, PSNR, mean and maximum error (ImageBufAlgo.compare) and mean LDR-FLIP.

    reference, image : (h, w, 3) float32 in [0, 1], linear.
    """
    from OpenImageIO import ImageBufAlgo

    from cg4render.tools.imgdiff import Thresholds, _image_buf, compare_arrays

    r = compare_arrays(reference, image, Thresholds(fail=0.004, failpercent=100.0,
                                                    hardfail=float("inf")))
    ref_buf, img_buf = _image_buf(reference), _image_buf(image)
    for buf in (ref_buf, img_buf):  # linear Rec.709: FLIP converts from the tagged space
        buf.specmod().attribute("oiio:ColorSpace", "lin_rec709_scene")
    # LDR-FLIP (hdr=0): the inputs are already clamped to [0, 1]
    flip = ImageBufAlgo.FLIP_diff(ref_buf, img_buf, hdr=0)
    flip_mean = flip.spec().getattribute("FLIP:meanerror")
    if flip_mean is None:  # older builds: the mean of the error map
        flip_mean = float(np.mean(flip.get_pixels()))
    return {"mean_error": r.mean_error, "rmse": r.rms_error, "psnr": r.psnr,
            "max_error": r.max_error, "max_x": r.max_x, "max_y": r.max_y,
            "flip_mean": float(flip_mean)}


def split_errors(reference: np.ndarray, image: np.ndarray, edge: np.ndarray) -> dict:
    """RMSE over the edge pixels and over the interior ones, and the edge pixels' share.

    reference, image : (h, w, 3) float32 in [0, 1]; edge : (h, w) bool, the pixels whose
    reference samples see more than one primitive, or one and the background.
    RMSE = sqrt(mean of the squared channel differences), None over no pixel.
    """
    squared = np.square(reference.astype(np.float64) - image.astype(np.float64)).mean(axis=2)

    def rmse(mask):
        return float(np.sqrt(squared[mask].mean())) if mask.any() else None

    return {"rmse_edge": rmse(edge), "rmse_interior": rmse(~edge),
            "edge_share": float(edge.mean())}


def primitive_difference(face: np.ndarray | None, zbuffer_face: np.ndarray | None):
    """Share of pixels whose visible primitive id differs from the z-buffer's (None if unknown)."""
    if face is None or zbuffer_face is None or face.shape != zbuffer_face.shape:
        return None
    return float(np.count_nonzero(face != zbuffer_face)) / face.size


# ---------------------------------------------------------------------------------------
# The report

@dataclass
class Report:
    rows: list = field(default_factory=list)
    references: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    files: list = field(default_factory=list)


def environment() -> dict:
    """The machine and the versions that produced the numbers."""
    import OpenImageIO
    import trimesh

    from cg4render import __version__

    return {
        "machine": {"node": platform.node(), "system": platform.system(),
                    "release": platform.release(), "processor": platform.machine(),
                    "cpus": os.cpu_count(), "python": platform.python_version()},
        "versions": {"cg4render": __version__, "numpy": np.__version__,
                     "OpenImageIO": OpenImageIO.__version__, "trimesh": trimesh.__version__},
    }


class Assembler:
    """Turns results into report rows as they arrive, so only references and z-buffer ids
    stay in memory, never every case's image.

    A case is scored once its scene's reference and its (scene, level) z-buffer ids are
    in (or known to have failed); its images are written into ``out_dir/images`` then.
    """

    def __init__(self, cases, support, reference_kind, reference_image, out_dir):
        from cg4render.io.image import srgb_encode
        from cg4render.tools.imgdiff import write_image_atomic

        self.cases, self.support = cases, support
        self.order = {job.key: i for i, job in enumerate(cases)}
        self.reference_kind = reference_kind
        self.images = os.path.join(out_dir, "images")
        os.makedirs(self.images, exist_ok=True)
        remove_earlier_run(out_dir)
        self.refs, self.ids, self.pending, self.rows = {}, {}, {}, {}
        self.edges = {}         # scene -> (h, w) bool edge pixels of its reference
        self.references = []
        # which job gives the z-buffer's primitive ids of each (scene, level)
        self.id_source = {}
        for job in cases:
            if job.hsr == "zbuffer" and job.precision == "float64" and job.samples == 1:
                self.id_source.setdefault((job.label, job.subdivide), job.key)
        for job in support:
            if job.kind == "visibility":
                self.id_source.setdefault((job.label, job.subdivide), job.key)
        if reference_kind == "image":
            ref = displayable(reference_image)
            self.user_reference = ref
            write_image_atomic(os.path.join(self.images, "reference.exr"), ref, dtype="float")
            write_image_atomic(os.path.join(self.images, "reference.png"), srgb_encode(ref))
            self.references.append({"key": "reference", "scene": "*", "status": "ok",
                                    "error": "", "image": "images/reference.png"})

    def add(self, job, res) -> None:
        """One result (from `run_job`) of a case, reference or visibility job."""
        where = (job.label, job.subdivide)
        if job.kind == "reference":
            self._add_reference(job, res)
        elif job.kind == "visibility":
            self.ids[where] = res["face"] if res["status"] == "ok" else None
        else:
            if self.id_source.get(where) == job.key:
                self.ids[where] = res["face"] if res["status"] == "ok" else None
            self.pending[job.key] = (job, res)
        self._flush()

    def _add_reference(self, job, res):
        from cg4render.io.image import srgb_encode
        from cg4render.tools.imgdiff import write_image_atomic

        entry = {"key": job.key, "scene": job.label, "status": res["status"],
                 "error": res.get("error", ""), "ssaa": job.ssaa, "subdivide": job.subdivide}
        self.refs[job.label] = None
        if res["status"] == "ok":
            ref = displayable(res["rgb"])
            self.refs[job.label] = ref
            self.edges[job.label] = res.get("mixed")
            entry.update(image=f"images/{job.key}.png", exr=f"images/{job.key}.exr",
                         seconds=res["repeats"][0]["total"],
                         triangles=res["counts"].get("triangles"))
            write_image_atomic(os.path.join(self.images, f"{job.key}.exr"), ref, dtype="float")
            write_image_atomic(os.path.join(self.images, f"{job.key}.png"), srgb_encode(ref))
        self.references.append(entry)

    def _ready(self, job) -> bool:
        ref_ready = self.reference_kind == "image" or job.label in self.refs
        return ref_ready and (job.label, job.subdivide) in self.ids

    def _flush(self, force: bool = False):
        for key, (job, res) in list(self.pending.items()):
            if force or self._ready(job):
                self.rows[key] = self._row(job, res)
                del self.pending[key]

    def _row(self, job, res) -> dict:
        from cg4render.io.image import srgb_encode
        from cg4render.tools.imgdiff import write_difference, write_image_atomic

        row = {"index": self.order[job.key],  # position in the matrix
               "key": job.key, "scene": job.label, "scene_path": job.scene, "hsr": job.hsr,
               "shade": job.shade, "precision": job.precision,
               "halftone": job.halftone or "", "subdivide": job.subdivide,
               "samples": job.samples, "aa": job.aa if job.samples > 1 else "",
               "status": res["status"], "error": res.get("error", ""), "repeat": job.repeat}
        if res["status"] != "ok":
            return row
        row["times"] = time_summary(res["repeats"])
        row["repeats"] = [{"total": r["total"], "stages": r["stages"]} for r in res["repeats"]]
        row["stage_seconds"] = res["repeats"][-1]["raw"]
        row["counts"] = res["counts"]
        row["worker"] = res.get("worker", "")
        rgb = displayable(res["rgb"])
        write_bytes(os.path.join(self.images, f"{job.key}.png"), res["png"])
        write_image_atomic(os.path.join(self.images, f"{job.key}.exr"), rgb, dtype="float")
        row["image"] = f"images/{job.key}.png"
        row["exr"] = f"images/{job.key}.exr"
        ref = self.user_reference if self.reference_kind == "image" else self.refs.get(job.label)
        if ref is not None and ref.shape != rgb.shape:
            row["status"] = "failed"
            row["error"] = (f"the reference is {ref.shape[1]}x{ref.shape[0]}, "
                            f"the case {rgb.shape[1]}x{rgb.shape[0]}")
        elif ref is not None:
            row.update(error_figures(ref, rgb))
            edge = self.edges.get(job.label)
            if edge is not None and edge.shape == rgb.shape[:2]:
                row.update(split_errors(ref, rgb, edge))
            gain = write_difference(os.path.join(self.images, f"{job.key}.diff.png"),
                                    srgb_encode(ref), srgb_encode(rgb))
            row["diff_image"] = f"images/{job.key}.diff.png"
            row["diff_gain"] = gain
        row["prim_diff_share"] = primitive_difference(
            res["face"], self.ids.get((job.label, job.subdivide)))
        return row

    def finish(self) -> Report:
        """Rows in matrix order (cases never heard of are failed)."""
        self._flush(force=True)
        report = Report(references=self.references)
        for job in self.cases:
            report.rows.append(self.rows.get(job.key) or self._row(
                job, {"status": "failed", "error": "no result came back"}))
        return report


def sort_rows(rows, key: str) -> list:
    """Scene by scene; within a scene by `key` (failed cases last)."""
    def value(row):
        if row["status"] != "ok":
            return (1, 0.0)
        if key == "time":
            return (0, row["times"]["total"]["median"])
        if key == "name":
            return (0, 0.0)
        metric = {"rmse": "rmse", "psnr": "psnr", "flip": "flip_mean"}[key]
        v = row.get(metric)
        if v is None:
            return (0, math.inf)
        return (0, -v if key == "psnr" else v)

    order = {label: i for i, label in enumerate(dict.fromkeys(r["scene"] for r in rows))}
    return sorted(rows, key=lambda r: (order[r["scene"]], *value(r), r["key"]))


def _fmt(v, spec=".4g", none="-"):
    if v is None:
        return none
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return format(v, spec)


def format_table(rows) -> str:
    """The terminal table (rows already sorted)."""
    kw = max([34] + [len(r["key"]) for r in rows])
    head = (f"{'case':<{kw}} {'status':<6} {'total s':>9} {'min-max s':>15} {'vis s':>8} "
            f"{'shade s':>8} {'tris':>7} {'frags':>8} {'RMSE':>9} {'edge':>9} {'interior':>9} "
            f"{'PSNR':>7} {'max':>7} {'FLIP':>7} {'prim!=':>7}")
    lines = [head, "-" * len(head)]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"{r['key']:<{kw}} {'FAILED':<6} {r['error'][:100]}")
            continue
        t = r["times"]
        counts = r.get("counts", {})
        prim = r.get("prim_diff_share")
        prim_text = "-" if prim is None else f"{100 * prim:.2f}%"
        lines.append(
            f"{r['key']:<{kw}} {'ok':<6} {t['total']['median']:>9.4f} "
            f"{t['total']['min']:>7.4f}-{t['total']['max']:<7.4f} "
            f"{t['visibility']['median']:>8.4f} {t['shading']['median']:>8.4f} "
            f"{_fmt(counts.get('triangles'), 'd'):>7} {_fmt(counts.get('fragments'), 'd'):>8} "
            f"{_fmt(r.get('rmse'), '.3e'):>9} {_fmt(r.get('rmse_edge'), '.3e'):>9} "
            f"{_fmt(r.get('rmse_interior'), '.3e'):>9} {_fmt(r.get('psnr'), '.2f'):>7} "
            f"{_fmt(r.get('max_error'), '.4f'):>7} {_fmt(r.get('flip_mean'), '.4f'):>7} "
            f"{prim_text:>7}")
    return "\n".join(lines)


CSV_FIELDS = (
    ["index", "key", "scene", "scene_path", "hsr", "shade", "precision", "halftone", "subdivide",
     "samples", "aa", "status", "error", "repeat"]
    + [f"{stage}_{stat}_s" for stage in ("total",) + STAGES for stat in ("median", "min", "max")]
    + ["triangles", "front_facing", "after_clipping", "fragments", "visible_pixels",
       "mean_error", "rmse", "rmse_edge", "rmse_interior", "edge_share", "psnr", "max_error",
       "max_x", "max_y", "flip_mean",
       "prim_diff_share", "image", "diff_image", "worker",
       "machine", "python", "cg4render", "numpy", "OpenImageIO", "trimesh"]
)


def csv_text(rows, env) -> str:
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=CSV_FIELDS, extrasaction="ignore",
                            lineterminator="\n")
    writer.writeheader()
    m, v = env["machine"], env["versions"]
    for r in rows:
        flat = {k: r.get(k) for k in CSV_FIELDS if k in r}
        for stage, figures in r.get("times", {}).items():
            for stat, value in figures.items():
                flat[f"{stage}_{stat}_s"] = f"{value:.6f}"
        counts = r.get("counts", {})
        for name in ("triangles", "front-facing", "after clipping", "fragments",
                     "visible pixels"):
            flat[name.replace(" ", "_").replace("-", "_")] = counts.get(name)
        for k in ("psnr",):
            if isinstance(flat.get(k), float) and math.isinf(flat[k]):
                flat[k] = "inf"
        flat.update({"machine": f"{m['node']} {m['system']} {m['processor']} {m['cpus']} cpus",
                     "python": m["python"], **v})
        writer.writerow(flat)
    return out.getvalue()


def _json_ready(value):
    """inf/nan -> None (JSON has neither), numpy scalars -> Python."""
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def pareto_front(points):
    """Indices of the points no other point beats on both time and error (lower is better).

    points : sequence of (time, error). Returns indices sorted by time.
    """
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def _matrix_order(rows):
    return sorted(rows, key=lambda r: r.get("index", 0))


def save_figure(fig, path: str) -> None:
    """A matplotlib figure to a PNG without a Software stamp (same bytes every run)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    write_bytes(path, buf.getvalue())


def log_seconds_axis(ax) -> None:
    """A log x axis whose ticks are 1, 2 and 5 times powers of ten, written as plain
    numbers (0.02, 0.5, 1, 20), with unlabelled minor ticks between: never 3.2x10^-1."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    ax.set_xscale("log")
    axis = ax.xaxis
    axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_locator(LogLocator(base=10.0, subs=tuple(range(1, 10))))
    axis.set_minor_formatter(NullFormatter())


def plot_error_vs_time(rows, path: str, title: str) -> bool:
    """error_vs_time.png: each case a point (median time on a log axis, RMSE) with a bar
    from its fastest to its slowest repeat, one marker per HSR, one colour per shading,
    float32 hollow, the Pareto front (of the medians) drawn. False if matplotlib is absent
    (a dependency, imported only here and by `cg4render chromaticity`)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    ok = [r for r in rows if r["status"] == "ok" and r.get("rmse") is not None]
    # stable styles: the matrix order (hsr as given, shadings flat, gouraud, phong)
    hsrs = list(dict.fromkeys(r["hsr"] for r in _matrix_order(rows)))
    shades = sorted(dict.fromkeys(r["shade"] for r in rows),
                    key=lambda s: SHADES.index(s) if s in SHADES else len(SHADES))
    markers = dict(zip(hsrs, "osD^vP*X"))
    colours = dict(zip(shades,
                       ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple",
                        "tab:brown"]))
    fig, ax = plt.subplots(figsize=(7.5, 5), dpi=100)
    points = [(r["times"]["total"]["median"], r["rmse"]) for r in ok]
    for r, (t, e) in zip(ok, points):
        if r["precision"] == "float64":   # filled; float32 hollow, in the shading's colour
            style = {"color": colours[r["shade"]], "edgecolors": "black", "linewidths": 0.4}
        else:
            style = {"facecolors": "none", "edgecolors": colours[r["shade"]], "linewidths": 1.2}
        ax.scatter(t, e, marker=markers[r["hsr"]], s=45, zorder=3, **style)
        spread = r["times"]["total"]
        if spread["max"] > spread["min"]:   # the fastest and slowest of the repeats
            ax.errorbar([t], [e], xerr=[[t - spread["min"]], [spread["max"] - t]], fmt="none",
                        ecolor=colours[r["shade"]], elinewidth=1.0, capsize=2.5, zorder=2.5)
    front = pareto_front(points)
    if len(front) > 1:
        ax.step([points[i][0] for i in front], [points[i][1] for i in front], where="post",
                color="gray", linestyle="--", linewidth=1, zorder=2, label="Pareto front")
    elif front:
        ax.scatter([points[front[0]][0]], [points[front[0]][1]], s=160, facecolors="none",
                   edgecolors="gray", zorder=2, label="Pareto front")
    for hsr, m in markers.items():
        ax.scatter([], [], marker=m, color="white", edgecolors="black", label=f"hsr {hsr}")
    for shade, c in colours.items():
        ax.scatter([], [], marker="s", color=c, label=f"shade {shade}")
    if any(r["precision"] != "float64" for r in ok):
        ax.scatter([], [], marker="s", facecolors="none", edgecolors="black",
                   label="hollow: float32")
    if points:
        log_seconds_axis(ax)
    ax.set_xlabel("median time per render, s (log); bars: fastest to slowest repeat")
    ax.set_ylabel("RMSE against the reference (linear RGB)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    save_figure(fig, path)
    return True


def sampling_curves(rows) -> dict:
    """Edge error against samples per pixel: {label: ([N, ...], [edge RMSE, ...], rate)}.

    One curve per (scene, level, hsr, shade, precision, halftone, aa) with two or more
    sample counts (the one-sample case belongs to every aa's curve). The rate is the
    least-squares slope of log(edge RMSE) on log(N): error ~ N^rate (about -0.5 for a
    straight edge under a stratified grid's box estimate, steeper where it is exact).
    """
    ok = [r for r in rows if r["status"] == "ok" and r.get("rmse_edge") is not None]
    groups = {}
    for r in ok:
        base = (r["scene"], r["subdivide"], r["hsr"], r["shade"], r["precision"],
                r["halftone"])
        for aa in ([r["aa"]] if r["aa"] else sorted({x["aa"] for x in ok if x["aa"]})):
            groups.setdefault(base + (aa,), {})[r["samples"]] = r["rmse_edge"]
    curves = {}
    for (scene, level, hsr, shade, precision, tone, aa), by_n in groups.items():
        n = sorted(by_n)
        if len(n) < 2:
            continue
        err = [by_n[k] for k in n]
        positive = [(k, e) for k, e in zip(n, err) if e > 0]
        rate = None
        if len(positive) >= 2:
            rate = float(np.polyfit(np.log([k for k, _ in positive]),
                                    np.log([e for _, e in positive]), 1)[0])
        label = " ".join(str(x) for x in (scene, "" if level is None else f"sub{level}", hsr,
                                          shade, precision if precision != "float64" else "",
                                          tone, aa) if x)
        curves[label] = (n, err, rate)
    return curves


def plot_convergence(rows, path: str, title: str, sweep: bool = True) -> bool:
    """convergence.png: with a sweep, RMSE against triangle count and against time, one
    line per (scene, hsr, shade, samples) through the levels (Gouraud against Phong);
    with two or more sample counts, edge RMSE against samples per pixel, the fitted
    rate in each label (see `sampling_curves`)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    curves = sampling_curves(rows)
    n_panels = (2 if sweep else 0) + (1 if curves else 0)
    if not n_panels:
        return False
    fig, axes = plt.subplots(1, n_panels, figsize=(5.5 * n_panels, 4.5), dpi=100,
                             squeeze=False)
    axes = list(axes[0])
    if sweep:
        ax1, ax2 = axes[0], axes[1]
        ok = [r for r in rows if r["status"] == "ok" and r.get("rmse") is not None
              and r.get("subdivide") is not None]
        groups = {}
        for r in ok:
            groups.setdefault((r["scene"], r["hsr"], r["shade"], r["precision"],
                               r["halftone"], r["samples"], r["aa"]), []).append(r)
        for (scene, hsr, shade, precision, tone, n, aa), rs in groups.items():
            rs.sort(key=lambda r: r["subdivide"])
            label = " ".join(str(x) for x in (scene, hsr, shade,
                                              precision if precision != "float64" else "",
                                              tone, f"{aa}{n}" if n > 1 else "") if x)
            tris = [r["counts"].get("triangles", 0) for r in rs]
            times = [r["times"]["total"]["median"] for r in rs]
            errs = [r["rmse"] for r in rs]
            ax1.plot(tris, errs, marker="o", label=label)
            ax2.plot(times, errs, marker="o", label=label)
        for ax, xlabel in ((ax1, "triangles (log)"), (ax2, "median time per render, s (log)")):
            if ok:
                log_seconds_axis(ax) if ax is ax2 else ax.set_xscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel("RMSE against the finest Phong reference")
            ax.grid(True, which="both", alpha=0.3)
        ax1.legend(fontsize=7)
    if curves:
        ax = axes[-1]
        for label, (n, err, rate) in curves.items():
            rate_text = "" if rate is None else f" (N^{rate:.2f})"
            ax.plot(n, err, marker="o", label=label + rate_text)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("samples per pixel N (log)")
        ax.set_ylabel("edge RMSE against the reference")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    return True


INDEX_SCRIPT = """
window.addEventListener("load", function () {
  var ok = 0, bad = [];
  for (var i = 0; i < document.images.length; i++) {
    var im = document.images[i];
    if (im.complete && im.naturalWidth > 0) { ok++; } else { bad.push(im.getAttribute("src")); }
  }
  document.body.setAttribute("data-images-loaded", ok);
  document.body.setAttribute("data-images-broken", bad.length);
  var s = document.getElementById("image-status");
  s.textContent = bad.length ? bad.length + " image(s) failed to load: " + bad.join(", ")
                             : "all " + ok + " images loaded";
  s.className = bad.length ? "broken" : "ok";
});
"""

INDEX_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
h2 { margin-top: 1.5em; border-bottom: 1px solid #ccc; }
.sheet { display: flex; flex-wrap: wrap; gap: 12px; }
figure { margin: 0; padding: 8px; border: 1px solid #ddd; border-radius: 4px; width: 330px; }
figure.failed { background: #fee; }
figure img { width: 160px; image-rendering: pixelated; background: #000; }
img.plot { max-width: 100%; }
figcaption { font-size: 12px; }
table.figs { font-size: 12px; border-collapse: collapse; }
table.figs td { padding: 0 6px 0 0; }
#image-status.broken { color: #b00; font-weight: bold; }
.meta { font-size: 12px; color: #555; }
"""


def index_html(report: Report, plots) -> str:
    """The contact sheet: every image, its difference against the reference, its figures."""
    e = html.escape
    env = report.meta.get("environment", {})
    m, v = env.get("machine", {}), env.get("versions", {})
    out = ["<!doctype html>", '<html lang="en"><head><meta charset="utf-8">',
           "<title>cg4render compare</title>", f"<style>{INDEX_STYLE}</style></head>",
           "<body>", "<h1>cg4render compare</h1>",
           f'<p class="meta">{e(report.meta.get("reference_description", ""))}<br>'
           f'{e(m.get("node", ""))}, {e(m.get("system", ""))} {e(m.get("processor", ""))}, '
           f'{e(str(m.get("cpus", "")))} cpus, Python {e(m.get("python", ""))}; '
           + ", ".join(f"{e(k)} {e(str(x))}" for k, x in v.items()) + "</p>",
           '<p id="image-status">checking images...</p>']
    for name in plots:
        out.append(f'<p><img src="{e(name)}" alt="{e(name)}" class="plot"></p>')
    scenes = list(dict.fromkeys(r["scene"] for r in report.rows))
    for scene in scenes:
        out.append(f"<h2>{e(scene)}</h2>")
        for ref in report.references:
            if ref["scene"] in (scene, "*") and ref.get("image"):
                out.append(f'<figure><img src="{e(ref["image"])}" alt="reference">'
                           f"<figcaption>reference {e(ref['key'])}</figcaption></figure>")
            elif ref["scene"] == scene:
                out.append(f'<p class="broken">reference failed: {e(ref.get("error", ""))}</p>')
        out.append('<div class="sheet">')
        for r in (r for r in report.rows if r["scene"] == scene):
            if r["status"] != "ok":
                out.append(f'<figure class="failed"><figcaption><b>{e(r["key"])}</b><br>'
                           f"FAILED: {e(r['error'])}</figcaption></figure>")
                continue
            imgs = f'<img src="{e(r["image"])}" alt="{e(r["key"])}">'
            if r.get("diff_image"):
                imgs += (f' <img src="{e(r["diff_image"])}" alt="difference" '
                         f'title="|image - reference| x {r["diff_gain"]:.3g} (sRGB)">')
            t = r["times"]["total"]
            prim = r.get("prim_diff_share")
            figs = [("time", f"{t['median']:.4f} s ({t['min']:.4f}-{t['max']:.4f}, "
                             f"{r['repeat']} runs)"),
                    ("visibility", f"{r['times']['visibility']['median']:.4f} s"),
                    ("shading", f"{r['times']['shading']['median']:.4f} s"),
                    ("triangles", str(r["counts"].get("triangles", ""))),
                    ("fragments", str(r["counts"].get("fragments", ""))),
                    ("samples", f"{r['samples']} {r['aa']}".strip()),
                    ("RMSE", _fmt(r.get("rmse"), ".3e")),
                    ("RMSE edge", _fmt(r.get("rmse_edge"), ".3e")),
                    ("RMSE interior", _fmt(r.get("rmse_interior"), ".3e")),
                    ("PSNR", _fmt(r.get("psnr"), ".2f")),
                    ("max error", _fmt(r.get("max_error"), ".4f")),
                    ("mean FLIP", _fmt(r.get("flip_mean"), ".4f")),
                    ("prim ≠ z-buffer", "-" if prim is None else f"{100 * prim:.2f} %")]
            rows = "".join(f"<tr><td>{e(a)}</td><td>{e(b)}</td></tr>" for a, b in figs)
            out.append(f"<figure>{imgs}<figcaption><b>{e(r['key'])}</b>"
                       f'<table class="figs">{rows}</table></figcaption></figure>')
        out.append("</div>")
    out.append(f"<script>{INDEX_SCRIPT}</script></body></html>")
    return "\n".join(out) + "\n"


def write_report(report: Report, out_dir: str, sweep: bool) -> list:
    """results.json, results.csv, error_vs_time.png (+ convergence.png), index.html."""
    env = report.meta["environment"]
    written = []
    doc = {**report.meta, "references": report.references, "cases": report.rows}
    path = os.path.join(out_dir, "results.json")
    write_bytes(path, (json.dumps(_json_ready(doc), indent=1, sort_keys=False)
                               + "\n").encode())
    written.append(path)
    path = os.path.join(out_dir, "results.csv")
    write_bytes(path, csv_text(report.rows, env).encode())
    written.append(path)
    plots = []
    title = report.meta.get("plot_title", "")
    if plot_error_vs_time(report.rows, os.path.join(out_dir, "error_vs_time.png"), title):
        plots.append("error_vs_time.png")
    if plot_convergence(report.rows, os.path.join(out_dir, "convergence.png"), title, sweep):
        plots.append("convergence.png")
    written += [os.path.join(out_dir, p) for p in plots]
    path = os.path.join(out_dir, "index.html")
    write_bytes(path, index_html(report, plots).encode())
    written.append(path)
    report.meta["plots"] = plots
    return written


# ---------------------------------------------------------------------------------------
# The command

def run_compare(scenes, hsr="all", shade="all", precision="float64", halftone="none",
                repeat=3, reference="ssaa:8", sweep=None, jobs=1, scheduler=None,
                output="report", width=None, height=None, threads=None, sort="rmse",
                progress=False, samples="1", aa="msaa") -> Report:
    """Everything `cg4render compare` does, as a function (see its --help)."""
    from cg4render import hsr as hsr_registry
    from cg4render.scene import load_scene

    if not scenes:
        raise UserError("give at least one scene file")
    scenes = [os.path.abspath(s) for s in scenes]
    problems = []
    for path in scenes:  # a bad scene's cases fail as rows; with no good scene, one line
        try:
            load_scene(path)
        except UserError as exc:
            problems.append(exc)
    if len(problems) == len(scenes):
        raise problems[0]
    available = hsr_registry.available()
    hsrs = parse_list(hsr, available, "hsr")
    shades = parse_list(shade, SHADES, "shade")
    precisions = parse_list(precision, PRECISIONS, "precision")
    halftones = [None]
    if halftone and halftone != "none":
        try:
            from cg4render.post.halftone import METHODS
        except ImportError:
            raise UserError("--halftone: halftoning is not available in this build") from None
        names = parse_list(halftone, ("none",) + tuple(METHODS), "halftone",
                           all_means=("none",) + tuple(METHODS))
        halftones = [None if n == "none" else n for n in names]
    if repeat < 1:
        raise UserError("--repeat must be at least 1")
    levels = parse_sweep(sweep)
    sample_counts = [int(n) for n in parse_list(samples, SAMPLE_CHOICES, "samples")]
    aas = parse_list(aa, AA_CHOICES, "aa")
    reference_kind, ref_value = parse_reference(reference)
    reference_image = None
    if reference_kind == "image":
        reference_image = _read_reference(ref_value)
    if threads is None:
        threads = 1
    labels = scene_labels(scenes)
    cases = build_cases(scenes, labels, hsrs, shades, precisions, halftones, levels, width,
                        height, repeat, threads, sample_counts, aas)
    support = support_jobs(cases, reference_kind,
                           ref_value if reference_kind in ("ssaa", "analytic") else 1,
                           levels, threads)
    try:
        os.makedirs(output, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create the report folder: {exc.strerror}", path=output) from None
    if not os.access(output, os.W_OK):
        raise UserError("report folder is not writable", path=output)

    all_jobs = support + cases
    bar = Progress(len(all_jobs), progress)
    assembler = Assembler(cases, support, reference_kind, reference_image, output)
    t0 = time.perf_counter()
    execute(all_jobs, n_procs=jobs, scheduler=scheduler, progress=bar, on_result=assembler.add)
    wall = time.perf_counter() - t0
    report = assembler.finish()
    report.rows = sort_rows(report.rows, sort) if sort != "name" else report.rows
    if reference_kind == "analytic":
        where = f", at subdivide={levels[-1]}" if levels else ""
        description = (f"reference: analytic: z-buffer, Phong, float64, {ref_value}x{ref_value} "
                       "samples per pixel each shaded at the view ray's point on the ideal "
                       "surface of icosphere, torus and cylinder side, with its exact normal"
                       f"{where}; figures on linear RGB in [0, 1]; edge = pixels whose "
                       "reference samples see a surface and the background, two objects, or "
                       "one at two depths")
        plot_title = f"{', '.join(labels)}: error against the analytic reference{where}"
    elif reference_kind == "ssaa":
        where = f", at subdivide={levels[-1]}" if levels else ""
        description = (f"reference: z-buffer, Phong, float64, {ref_value}x{ref_value} "
                       f"samples per pixel, each shaded (box filter){where}; figures on "
                       "linear RGB in [0, 1]; edge = pixels whose reference samples see a "
                       "surface and the background, two objects, or one at two depths")
        plot_title = (f"{', '.join(labels)}: error against the z-buffer / Phong / "
                      f"{ref_value}x{ref_value} SSAA reference{where}")
    else:
        description = f"reference: {ref_value}; figures on linear RGB in [0, 1]"
        plot_title = f"{', '.join(labels)}: error against {os.path.basename(ref_value)}"
    report.meta = {
        "command": "cg4render compare",
        "options": {"scenes": scenes, "hsr": hsrs, "shade": shades, "precision": precisions,
                    "halftone": [h or "none" for h in halftones], "repeat": repeat,
                    "reference": reference, "sweep": sweep, "jobs": jobs,
                    "samples": sample_counts, "aa": aas,
                    "scheduler": scheduler, "width": width, "height": height,
                    "threads": threads},
        "reference_description": description,
        "plot_title": plot_title if len(plot_title) < 90 else plot_title[:87] + "...",
        "wall_seconds": wall,
        "environment": environment(),
        "sampling_rates": {label: rate for label, (_, _, rate) in
                           sampling_curves(report.rows).items()},
    }
    report.files = write_report(report, output, sweep=bool(levels))
    return report


def _read_reference(path: str) -> np.ndarray:
    """A user's reference image as linear RGB (h, w, 3) float32.

    Float files (EXR) are taken as stored; 8/16-bit files are decoded from sRGB.
    """
    from cg4render.color.models import srgb_decode
    from cg4render.io.image import read_pixels

    pixels, spec = read_pixels(path)
    if pixels.shape[2] < 3:
        raise UserError("the reference needs R, G and B channels", path=path)
    rgb = pixels[:, :, :3].astype(np.float64)
    if spec.format.basetype.name not in ("FLOAT", "HALF", "DOUBLE"):
        rgb = srgb_decode(rgb)  # the inverse of the PNG encoding
    return rgb.astype(np.float32)
