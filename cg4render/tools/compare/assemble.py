"""The assembler: takes each job's result as it arrives, scores cases against their
references, writes the images, and builds the Report.
"""

from __future__ import annotations

import os
import platform
from dataclasses import dataclass, field

import numpy as np

from cg4render.io.image import write_bytes
from cg4render.tools.compare.jobs import id_key
from cg4render.tools.compare.metrics import (
    displayable,
    error_figures,
    primitive_difference,
    split_errors,
    time_summary,
)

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


@dataclass
class Report:
    rows: list = field(default_factory=list)
    references: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    files: list = field(default_factory=list)


def environment() -> dict:
    """The machine and the versions that produced the numbers."""
    from importlib.metadata import version

    import OpenImageIO

    from cg4render import __version__

    return {
        "machine": {"node": platform.node(), "system": platform.system(),
                    "release": platform.release(), "processor": platform.machine(),
                    "cpus": os.cpu_count(), "python": platform.python_version()},
        "versions": {"cg4render": __version__, "numpy": np.__version__,
                     "OpenImageIO": OpenImageIO.__version__, "trimesh": version("trimesh")},
    }


class Assembler:
    """Turns results into report rows as they arrive, so only references and z-buffer ids
    stay in memory, never every case's image.

    A case is scored once its scene's reference and its (scene, level, samples) z-buffer
    ids are in (or known to have failed); its images are written into ``out_dir/images`` then.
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
        # which job gives the z-buffer's primitive ids of each (scene, level, samples)
        self.id_source = {}
        for job in cases:
            if job.hsr == "zbuffer" and job.precision == "float64":
                self.id_source.setdefault(id_key(job), job.key)
        for job in support:
            if job.kind == "visibility":
                self.id_source.setdefault(id_key(job), job.key)
        if reference_kind == "image":
            ref = displayable(reference_image)
            self.user_reference = ref
            write_image_atomic(os.path.join(self.images, "reference.exr"), ref, dtype="float")
            write_image_atomic(os.path.join(self.images, "reference.png"), srgb_encode(ref))
            self.references.append({"key": "reference", "scene": "*", "status": "ok",
                                    "error": "", "image": "images/reference.png"})

    def add(self, job, res) -> None:
        """One result (from `run_job`) of a case, reference or visibility job."""
        where = id_key(job)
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
        return ref_ready and id_key(job) in self.ids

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
        row["prim_diff_share"] = primitive_difference(res["face"], self.ids.get(id_key(job)))
        return row

    def finish(self) -> Report:
        """Rows in matrix order (cases never heard of are failed)."""
        self._flush(force=True)
        report = Report(references=self.references)
        for job in self.cases:
            report.rows.append(self.rows.get(job.key) or self._row(
                job, {"status": "failed", "error": "no result came back"}))
        return report
