"""`cg4render compare`: the batch comparison of algorithms (cg4render.tools.compare)."""

from __future__ import annotations

import os
import sys

import click

from cg4render.cli.command import command
from cg4render.tools.compare import SORT_KEYS, format_table, run_compare


@command("compare")
@click.argument("scenes", nargs=-1, type=click.Path(dir_okay=False))
@click.option("--hsr", default="all", show_default=True,
              help="Comma list of HSR algorithms, or all (those this build has).")
@click.option("--shade", default="all", show_default=True,
              help="Comma list of flat, gouraud, phong, or all.")
@click.option("--precision", default="float64", show_default=True,
              help="Comma list of float64, float32, or all.")
@click.option("--halftone", default="none", show_default=True,
              help="Comma list of halftone methods (none = no halftone), or all; "
                   "cell patterns keep the image size.")
@click.option("--repeat", type=click.IntRange(min=1), default=3, show_default=True,
              help="Render each case this many times (median, min, max times).")
@click.option("--reference", default="ssaa:8", show_default=True,
              help="ssaa:N (z-buffer, Phong, float64, N x N samples per pixel each shaded, "
                   "N = 1, 2, 4, 8); analytic (ssaa:8 with the exact surface and normal of "
                   "icosphere, torus, cylinder side); or an image file (EXR linear; PNG "
                   "decoded from sRGB).")
@click.option("--samples", default="1", show_default=True,
              help="Comma list of samples per pixel (1, 4, 16, 64): an axis of the matrix.")
@click.option("--aa", default="msaa", show_default=True,
              help="Comma list of msaa, ssaa (with samples > 1): an axis of the matrix.")
@click.option("--sweep", default=None, metavar="subdivide=LO..HI",
              help="Convergence sweep: re-tessellate every mesh (Loop subdivision; a "
                   "primitive's own subdivisions) at each level; the reference is the finest.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Render cases in this many local processes.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Send cases to a Dask distributed scheduler (tcp://host:8786).")
@click.option("-o", "--output", default="report", show_default=True,
              help="Report folder: results.csv, results.json, error_vs_time.png, index.html.")
@click.option("--width", type=click.IntRange(min=1), default=None,
              help="Image width (overrides the scenes).")
@click.option("--height", type=click.IntRange(min=1), default=None,
              help="Image height (overrides the scenes).")
@click.option("--threads", type=click.IntRange(min=1), default=1, show_default=True,
              help="Renderer threads per case (1: stage times add up to the total).")
@click.option("--sort", type=click.Choice(SORT_KEYS), default="rmse", show_default=True,
              help="Order of the table within each scene.")
@click.option("--quiet", is_flag=True, help="Print only the report folder.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def compare_cmd(scenes, hsr, shade, precision, halftone, repeat, reference, samples, aa,
                sweep, jobs, scheduler, output, width, height, threads, sort, quiet, debug):
    """Render every SCENES x --hsr x --shade case, time it, and score it against a reference.

    \b
    cg4render compare scenes/*.yaml --hsr all --shade all -o report/
    cg4render compare scene.yaml --hsr zbuffer --shade gouraud,phong --repeat 7 -j 2
    cg4render compare scene.yaml --shade gouraud,phong --sweep subdivide=0..4

    Per case: median / min / max seconds per stage and in all, triangle and fragment
    counts, and against the reference RMSE, PSNR, max error (linear RGB in [0, 1]),
    mean FLIP, and the share of pixels whose visible primitive differs from the
    z-buffer's. A failing case is reported as failed; the others go on.
    """
    report = run_compare(
        list(scenes), hsr=hsr, shade=shade, precision=precision,
        halftone=halftone, repeat=repeat, reference=reference, sweep=sweep, jobs=jobs,
        scheduler=scheduler, output=output, width=width, height=height, threads=threads,
        sort=sort, progress=(not quiet) and sys.stderr.isatty(), samples=samples, aa=aa)
    failed = [r for r in report.rows if r["status"] != "ok"]
    failed_refs = [r for r in report.references if r["status"] != "ok"]
    if not quiet:
        click.echo(report.meta["reference_description"])
        click.echo(format_table(report.rows))
        for label, rate in report.meta.get("sampling_rates", {}).items():
            if rate is not None:
                click.echo(f"edge error against samples per pixel, {label}: ~ N^{rate:.2f}")
        for ref in report.references:
            if ref["status"] != "ok":
                click.echo(f"reference {ref['key']} FAILED: {ref['error']}")
        click.echo(f"{len(report.rows) - len(failed)} of {len(report.rows)} cases ok in "
                   f"{report.meta['wall_seconds']:.1f} s; report in {output}/ "
                   f"({', '.join(os.path.basename(f) for f in report.files)})")
        if "error_vs_time.png" not in report.meta.get("plots", []):
            click.echo("(no error_vs_time.png: it needs matplotlib: "
                       "pip install 'cg4render[plot]')")
    else:
        click.echo(output)
    raise SystemExit(1 if failed or failed_refs else 0)
