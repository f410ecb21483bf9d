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

import json
import os
import time

import numpy as np

from cg4render.errors import UserError
from cg4render.geometry.subdivision import subdivided
from cg4render.io.image import write_bytes
from cg4render.tools.compare.assemble import Assembler, Report, environment
from cg4render.tools.compare.backends import Progress, execute
from cg4render.tools.compare.index import index_html
from cg4render.tools.compare.jobs import (
    AA_CHOICES,
    PRECISIONS,
    SAMPLE_CHOICES,
    SHADES,
    SORT_KEYS,
    Job,
    build_cases,
    parse_list,
    parse_reference,
    parse_sweep,
    scene_labels,
    support_jobs,
)
from cg4render.tools.compare.metrics import primitive_difference, split_errors
from cg4render.tools.compare.plots import (
    pareto_front,
    plot_convergence,
    plot_error_vs_time,
    sampling_curves,
)
from cg4render.tools.compare.report import _json_ready, csv_text, format_table, sort_rows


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


__all__ = ["Job", "Progress", "SORT_KEYS", "execute", "format_table", "pareto_front",
           "parse_sweep", "primitive_difference", "run_compare", "split_errors", "subdivided",
           "write_report"]
