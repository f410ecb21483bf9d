"""The report as text: rows sorted, the table printed, CSV and JSON.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from cg4render.tools.compare.jobs import STAGES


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
