"""The job matrix of `cg4render compare`: cases (scene x hsr x shade x precision x halftone x
subdivision level) and the support jobs (references) they are scored against.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

from cg4render import stages
from cg4render.errors import UserError

SHADES = ("flat", "gouraud", "phong")


PRECISIONS = ("float64", "float32")


STAGES = tuple(name for name, _ in stages.GROUPS) + (stages.OTHER,)


SORT_KEYS = ("rmse", "time", "psnr", "flip", "name")


SAMPLE_CHOICES = ("1", "4", "16", "64")


AA_CHOICES = ("msaa", "ssaa")


# --reference ssaa:N: N x N samples per pixel (k must be a power of two)
REFERENCE_GRIDS = (1, 2, 4, 8)


@dataclass(frozen=True)
class Job:
    """One render to run in a worker: a case of the matrix, a reference, or a visibility pass.

    kind : "case" (timed `repeat` times, PNG written), "reference" (`ssaa` x `ssaa`
    samples per pixel, every one shaded, box-filtered) or "visibility" (the z-buffer's
    primitive ids at `samples` per pixel: each pixel's central sample's).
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
            grid = f"-samples{self.samples}" if self.samples > 1 else ""
            return f"{self.label}{level}-zbuffer-ids{grid}"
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
    """References (one per scene, at the finest level) and z-buffer id passes, per scene,
    level and samples per pixel, where no z-buffer float64 case of the matrix already
    gives them."""
    jobs, seen = [], set()
    finest = levels[-1] if levels else None
    for c in cases:
        if reference_kind in ("ssaa", "analytic") and (c.label, "ref") not in seen:
            seen.add((c.label, "ref"))
            jobs.append(Job("reference", c.scene, c.label, "zbuffer", "phong", "float64", None,
                            finest, c.width, c.height, ssaa, 1, threads,
                            normals="ideal" if reference_kind == "analytic" else "mesh"))
    have_ids = {id_key(c) for c in cases if c.hsr == "zbuffer" and c.precision == "float64"}
    for c in cases:
        if id_key(c) not in have_ids and (id_key(c), "ids") not in seen:
            seen.add((id_key(c), "ids"))
            jobs.append(Job("visibility", c.scene, c.label, "zbuffer", "flat", "float64", None,
                            c.subdivide, c.width, c.height, 1, 1, threads, c.samples))
    return jobs


def id_key(job: Job) -> tuple:
    """(scene, level, samples per pixel): the cases whose primitive ids are compared with
    the same z-buffer answer (visibility does not depend on shading, precision or aa)."""
    return job.label, job.subdivide, job.samples
