"""The one place user errors become a line on stderr and an exit code.

Every cg4render command is a `Command` (made with the `command` decorator): a
UserError raised anywhere below it prints "cg4render: FILE:LINE: message" and exits
with code 2; Ctrl-C exits 130 (SIGTERM and SIGHUP: 128 + the signal's number); any
other exception is a bug (unless an ending signal came first, which a library may have
swallowed and then failed on: that is still an interruption), printed as one line that points at `--debug`, which shows
the traceback instead.
"""

from __future__ import annotations

import click

from cg4render.errors import UserError, one_line
from cg4render.io.signals import Terminated, ending_signal

CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"]}
INTERRUPTED_EXIT_CODE = 130
INTERNAL_ERROR_EXIT_CODE = 1


class Command(click.Command):
    """A click command whose body's errors are reported as one line (see the module)."""

    def invoke(self, ctx: click.Context):
        debug = bool(ctx.params.get("debug"))
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.ClickException, click.Abort):
            raise                        # click's own: usage errors, ctx.exit, --help
        except UserError as exc:
            if debug:
                raise
            click.echo(f"cg4render: {exc}", err=True)
            ctx.exit(exc.exit_code)
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM/SIGHUP (io/signals.py)
            interrupted(ctx, exc)
        except Exception as exc:
            signum = ending_signal()
            if signum is not None and not debug:  # a library swallowed the signal, then broke
                interrupted(ctx, Terminated(signum))
            if debug:
                raise
            click.echo(f"cg4render: internal error: {type(exc).__name__}: {one_line(exc)} "
                       "(run with --debug for the traceback)", err=True)
            ctx.exit(INTERNAL_ERROR_EXIT_CODE)


def interrupted(ctx: click.Context, exc: KeyboardInterrupt):
    """One line, "interrupted" (by SIGTERM / SIGHUP), and exit 130 or 128 + the signal."""
    click.echo(f"cg4render: interrupted{f' by {exc}' if str(exc) else ''}", err=True)
    ctx.exit(getattr(exc, "exit_code", INTERRUPTED_EXIT_CODE))


def command(name: str):
    """`@click.command(name)` making a `Command` with -h/--help."""
    return click.command(name, cls=Command, context_settings=CONTEXT_SETTINGS)
