"""`cg4render render A.yaml B.yaml ... -o 'out/{stem}.png'`: a batch in one command."""

from __future__ import annotations

import sys
import time

import click


def render_batch(scenes, output: str, options, jobs: int, scheduler: str | None,
                 stats: bool, quiet: bool) -> int:
    """Render every scene; one line per failure, a summary, a progress line on a terminal.

    Returns the exit code: 0 all rendered, 1 some failed, 2 none could be rendered.
    """
    from cg4render.tools.batch import exit_code, plan, run_batch, summary
    from cg4render.tools.compare import Progress

    batch = plan(scenes, output, options)
    on_terminal = sys.stderr.isatty() and not quiet
    progress = Progress(len(batch), on_terminal)

    def arrived(job, res):
        if res["status"] != "ok":
            # on a terminal, the failure replaces the progress line (redrawn after it)
            click.echo(("\r\033[K" if on_terminal else "") + f"cg4render: {res['error']}",
                       err=True)
        elif stats and not quiet:
            click.echo(f"wrote {res['output']} ({res['width']}x{res['height']}, "
                       f"{res['seconds']:.3f} s)")

    t0 = time.perf_counter()
    results = run_batch(batch, jobs, scheduler, progress, arrived)
    if not quiet:
        click.echo(summary(results, time.perf_counter() - t0))
    return exit_code(results)
