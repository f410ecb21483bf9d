"""`cg4render diff`: two images under idiff's three-threshold rule (cg4render.tools.imgdiff)."""

from __future__ import annotations

import click

from cg4render.cli.command import command
from cg4render.tools.imgdiff import (
    DEFAULT_FAIL,
    DEFAULT_FAILPERCENT,
    DEFAULT_HARDFAIL,
    Thresholds,
    run_diff,
)


@command("diff")
@click.argument("expected", type=click.Path(dir_okay=False))
@click.argument("actual", type=click.Path(dir_okay=False))
@click.option("--fail", type=float, default=DEFAULT_FAIL, show_default=True,
              help="A pixel fails when any channel differs by more than this.")
@click.option("--failpercent", type=float, default=DEFAULT_FAILPERCENT, show_default=True,
              help="Percentage (not fraction) of pixels allowed to fail.")
@click.option("--hardfail", type=float, default=DEFAULT_HARDFAIL, show_default=True,
              help="Fail if any value differs by more than this ('inf' to disable).")
@click.option("-o", "--output", default=None, metavar="DIFF.png",
              help="Write |actual - expected| here, amplified (see --scale).")
@click.option("--scale", type=float, default=None,
              help="Multiply the difference image by this [default: 1 / max error, "
                   "so the worst pixel is white].")
@click.option("--channels", default=None, metavar="R,G,B",
              help="Compare only these channels, by name [default: all; Z and ids by value].")
@click.option("--quiet", is_flag=True, help="Print only PASS or FAIL.")
@click.option("--debug", is_flag=True, help="Show tracebacks.")
def diff_cmd(expected, actual, fail, failpercent, hardfail, output, scale, channels, quiet,
             debug):
    """Compare EXPECTED and ACTUAL under idiff's three-threshold rule.

    A pixel fails when any channel differs by more than --fail; the comparison fails
    when more than --failpercent percent of pixels fail, or any value differs by more
    than --hardfail. Values are compared as stored (8-bit PNG: code / 255). In an EXR,
    depth (Z) and id channels (primid, objectid) are compared by value instead: equal
    values (and equal infinities) match, Z within a relative 1e-5, and the channel fails
    when more than --failpercent percent of its pixels differ.

    Exit status: 0 pass, 1 fail, 2 bad input (unreadable file, sizes differ).
    """
    wanted = [c.strip() for c in channels.split(",") if c.strip()] if channels else None
    result = run_diff(expected, actual, Thresholds(fail, failpercent, hardfail), output, scale,
                      wanted)
    if quiet:
        click.echo("PASS" if result.passed else "FAIL")
    else:
        click.echo(f"{expected} vs {actual}")
        click.echo(result.format_report())
        if output:
            click.echo(f"wrote {output}")
    raise SystemExit(0 if result.passed else 1)
