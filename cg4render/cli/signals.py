"""SIGTERM and SIGHUP end a command as SIGINT does, so temporary outputs are removed.

`timeout`, a cancelled CI job and a dropped ssh session send SIGTERM or SIGHUP; by
default Python dies at once and leaves the partial temporary file beside the target.
The handlers raise `Terminated` (a KeyboardInterrupt) instead, so every `atomic_path`
on the stack removes its temporary file and the old output stays.
"""

from __future__ import annotations

import signal

# the signals that end a command cleanly; SIGINT already raises KeyboardInterrupt
ENDING_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM or SIGHUP; exit code 128 + the signal number."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.exit_code = 128 + signum


def _raise_terminated(signum, frame):
    raise Terminated(signum)


def end_cleanly_on_signals() -> None:
    """Install the handlers (main thread only; elsewhere, as when embedded, do nothing)."""
    for signum in ENDING_SIGNALS:
        try:
            signal.signal(signum, _raise_terminated)
        except ValueError:  # not the main thread of the main interpreter
            return
