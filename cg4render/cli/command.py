"""The one place user errors become a line on stderr and an exit code.

Every cg4render command is a `Command` (made with the `command` decorator): a
UserError raised anywhere below it prints "cg4render: FILE:LINE: message" and exits
with code 2; Ctrl-C exits 130 (SIGTERM and SIGHUP: 128 + the signal's number); a
reader of stdout that goes away (`cg4render color red | head -1`) ends the command
quietly with 141 (128 + SIGPIPE), as Unix tools end; any
other exception is a bug (unless an ending signal came first, which a library may have
swallowed and then failed on: that is still an interruption), printed as one line that points at `--debug`, which shows
the traceback instead.
"""

from __future__ import annotations

import os
import signal
import sys

import click

from cg4render.errors import UserError, one_line
from cg4render.io.signals import Terminated, ending_signal

CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"]}
INTERRUPTED_EXIT_CODE = 130
INTERNAL_ERROR_EXIT_CODE = 1
# True when the command runs as the process (cli.DefaultRenderGroup.main, standalone):
# the process then ends with the command's last line (see `last_line`)
ENDS_PROCESS = False


class Command(click.Command):
    """A click command whose body's errors are reported as one line (see the module)."""

    def invoke(self, ctx: click.Context):
        debug = bool(ctx.params.get("debug"))
        try:
            try:
                return super().invoke(ctx)
            finally:
                sys.stdout.flush()       # a reader gone shows here, not at exit
        except BrokenPipeError:
            reader_gone(ctx)
        except (click.exceptions.Exit, click.ClickException, click.Abort):
            raise                        # click's own: usage errors, ctx.exit, --help
        except UserError as exc:
            if debug:
                raise
            last_line(f"cg4render: {exc}")
            ctx.exit(exc.exit_code)
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM/SIGHUP (io/signals.py)
            interrupted(ctx, exc)
        except Exception as exc:
            signum = ending_signal()
            if signum is not None and not debug:  # a library swallowed the signal, then broke
                interrupted(ctx, Terminated(signum))
            if debug:
                raise
            last_line(f"cg4render: internal error: {type(exc).__name__}: {one_line(exc)} "
                      "(run with --debug for the traceback)")
            ctx.exit(INTERNAL_ERROR_EXIT_CODE)


def last_line(text: str) -> None:
    """Print the failing command's one line on stderr. When the process ends with the
    command (ENDS_PROCESS), file descriptor 2 then points at /dev/null: the objects the
    error left behind are freed after this line, and a native library's teardown
    (libpng closing a PNG opened just before a signal: "No IDATs written into file")
    must not add a second one."""
    click.echo(text, err=True)
    if not ENDS_PROCESS:
        return
    sys.stderr.flush()
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
    except OSError:
        pass


def reader_gone(ctx: click.Context | None):
    """stdout's reader has gone: nothing more to say. stdout is pointed at /dev/null
    (what is still buffered must not fail again at exit), then exit 128 + SIGPIPE."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):   # not a file descriptor (a test runner's stream)
        pass
    code = 128 + signal.SIGPIPE
    if ctx is None:
        sys.exit(code)
    ctx.exit(code)


def interrupted(ctx: click.Context, exc: KeyboardInterrupt):
    """One line, "interrupted" (by SIGTERM / SIGHUP), and exit 130 or 128 + the signal."""
    last_line(f"cg4render: interrupted{f' by {exc}' if str(exc) else ''}")
    ctx.exit(getattr(exc, "exit_code", INTERRUPTED_EXIT_CODE))


def command(name: str):
    """`@click.command(name)` making a `Command` with -h/--help."""
    return click.command(name, cls=Command, context_settings=CONTEXT_SETTINGS)
