"""`cg4render check`: the stability table (cg4render.tools.stress)."""

from __future__ import annotations

import sys

import click

from cg4render.cli.command import command
from cg4render.cli.render import sampling_options
from cg4render.tools.stress import PRECISIONS, SHADINGS, run_check


@command("check")
@click.argument("scenes", nargs=-1, required=True, type=click.Path())
@click.option("--hsr", "hsrs", multiple=True,
              help="HSR algorithm(s) to run (repeatable; default: every one available).")
@click.option("--shade", "shadings", multiple=True, type=click.Choice(SHADINGS),
              help="Shading model(s) (repeatable; default: flat, gouraud and phong).")
@click.option("--precision", "precisions", multiple=True, type=click.Choice(PRECISIONS),
              help="Precision(s) (repeatable; default: float64 and float32).")
@sampling_options
@click.option("--max-pixels", type=click.IntRange(min=1), default=16384 * 16384,
              show_default=True, help="Refuse images larger than this many pixels.")
@click.option("-q", "--quiet", is_flag=True, help="Print only the per-scene table.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def check_cmd(scenes, hsrs, shadings, precisions, samples, aa, max_pixels, quiet, debug):
    """Render SCENE... (files or folders of *.yaml) with every HSR, shading and precision.

    \b
    Prints, per render: NaN/Inf values (float64, float32), agreement of the visible face
    with the first HSR algorithm, float32 error against float64 (max channel error
    relative to max(1, |value|), share of pixels seeing another face) and seconds;
    per scene: cracks/double hits of the closed meshes (culling off; with --samples, per
    sample), signed volume and peak RSS. With --samples the face ids compared are each
    pixel's central sample's. Exit code 1 if any NaN/Inf, crack or double hit is found.
    """
    status = run_check(scenes, list(hsrs), list(shadings or SHADINGS),
                       list(precisions or PRECISIONS), max_pixels, quiet, echo=click.echo,
                       samples=None if samples is None else int(samples), aa=aa)
    sys.exit(status)
