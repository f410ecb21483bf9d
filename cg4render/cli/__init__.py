"""Command line: `cg4render SCENE [options]` renders; subcommands sit beside it.

Subcommands are imported only when called, so rendering a PNG never loads the
comparison, colour-science or EXR machinery.
"""

from __future__ import annotations

import atexit
import importlib
import os
import sys
import threading

import click

import cg4render.cli.command as cli_command
from cg4render import __version__
from cg4render.cli.command import CONTEXT_SETTINGS, reader_gone
from cg4render.errors import one_line

# OpenBLAS, numpy's BLAS, starts a thread per core when numpy is imported and joins them
# at exit: 60 ms of CPU and 60-130 ms of wall time per command on the 2-core machine, for
# BLAS products that are at most (n, 3) x (3, 3); the render's own threads are --threads.
# A value in the environment is kept.
BLAS_THREADS_ENV = "OPENBLAS_NUM_THREADS"


def one_blas_thread() -> None:
    """Ask OpenBLAS for one thread (unless the environment names a number), before a
    command imports numpy; processes the command starts (-j N workers) inherit it."""
    os.environ.setdefault(BLAS_THREADS_ENV, "1")


# name -> "module:attribute" of a click command, imported on first use
SUBCOMMANDS = {
    "render": "cg4render.cli.render:render_cmd",
    "compare": "cg4render.cli.compare:compare_cmd",
    "diff": "cg4render.cli.diff:diff_cmd",
    "chromaticity": "cg4render.cli.color:chromaticity_cmd",
    "color": "cg4render.cli.color:color_cmd",
    "check": "cg4render.cli.check:check_cmd",
    "halftone": "cg4render.cli.halftone:halftone_cmd",
}


class DefaultRenderGroup(click.Group):
    """A group whose default command is `render`: `cg4render scene.yaml ...` works."""

    def list_commands(self, ctx):
        return list(SUBCOMMANDS)

    def get_command(self, ctx, name):
        target = SUBCOMMANDS.get(name)
        if target is None:
            return None
        module_name, attr = target.split(":")
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("cg4render"):
                return None  # a subcommand not built yet
            raise
        return getattr(module, attr)

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True,
             **extra):
        """click's main, with its usage errors as one line: "cg4render: MESSAGE (see
        'COMMAND --help')", exit code 2 (click prints a usage block of three lines)."""
        one_blas_thread()
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, **extra)
        cli_command.ENDS_PROCESS = True
        try:
            code = super().main(args, prog_name, complete_var, False, **extra)
            sys.stdout.flush()           # --help, --version: a reader gone shows here
        except BrokenPipeError:
            reader_gone(None)
        except click.UsageError as exc:
            where = exc.ctx.command_path if exc.ctx is not None else "cg4render"
            click.echo(f"cg4render: {one_line(exc.format_message())} "
                       f"(see '{where} --help')", err=True)
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            click.echo(f"cg4render: {one_line(exc.format_message())}", err=True)
            sys.exit(exc.exit_code)
        except click.Abort:
            click.echo("cg4render: aborted", err=True)
            sys.exit(1)
        sys.exit(code if isinstance(code, int) and not isinstance(code, bool) else 0)

    def parse_args(self, ctx, args):
        # anything that is not a subcommand nor a group option is a scene to render
        if args and args[0] not in SUBCOMMANDS and args[0] not in ("--help", "-h", "--version"):
            args = ["render", *args]
        return super().parse_args(ctx, args)


@click.group(cls=DefaultRenderGroup, context_settings=CONTEXT_SETTINGS,
             invoke_without_command=False)
@click.version_option(__version__, "--version")
def main():
    """cg4render: a batch renderer of the classical pipeline.

    \b
    Render a scene (the default command):
        cg4render scene.yaml --hsr zbuffer --shade phong -o out.png
    \b
    `cg4render render --help` lists every render option (--hsr, --shade, --width,
    --height, --halftone, --stats, ...); they go after the scene as above.
    Other commands sit beside it; `cg4render COMMAND --help` tells more.
    """
    from cg4render.io.signals import end_cleanly_on_signals

    end_cleanly_on_signals()


def run() -> None:
    """The `cg4render` process (the console script, `python -m cg4render`): `main`, then
    `end_process` with its exit code. Python callers of `main` get its SystemExit."""
    try:
        main()
    except SystemExit as exc:
        end_process(exc.code)
    end_process(0)


def end_process(code) -> None:
    """Exit with `code` (as sys.exit takes it) once stdout and stderr are flushed and the
    atexit handlers have run, without the interpreter's teardown.

    The teardown frees every module and object one by one: 40-90 ms after a 1080p render
    on the 2-core machine (numpy's and OpenImageIO's modules, the arrays still referenced),
    a fifth of the whole command, and it has nothing left to do for us: every output file
    is closed and renamed, every pool joined. So the process ends with os._exit, after
    what a normal exit would still run that matters (the atexit handlers: coverage's,
    multiprocessing's, a Dask client's). Where another Python thread is still alive, or a
    flush fails, the normal exit (sys.exit) waits and reports as usual.
    """
    if code is None:
        code = 0
    elif not isinstance(code, int):     # sys.exit("text"): the text on stderr, status 1
        print(code, file=sys.stderr)
        code = 1
    run_handlers = getattr(atexit, "_run_exitfuncs", None)
    if threading.active_count() > 1 or run_handlers is None:
        sys.exit(code)
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        run_handlers()
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        sys.exit(code)
    os._exit(code)
