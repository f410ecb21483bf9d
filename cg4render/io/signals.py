"""SIGINT, SIGTERM and SIGHUP end a command cleanly: temporary outputs removed, old files kept.

`timeout`, a cancelled CI job and a dropped ssh session send SIGTERM or SIGHUP; by
default Python dies at once and leaves the partial temporary file beside the target.
The handlers raise `Terminated` (a KeyboardInterrupt) instead, so every `atomic_path`
on the stack removes its temporary file and the old output stays. A library may
swallow the exception (trimesh's optional imports catch BaseException), so the signal
is also remembered: `atomic_path` calls `raise_if_ended` before it renames a file into
place, and an ended command never replaces an output.
"""

from __future__ import annotations

import signal

# the signals that end a command cleanly
ENDING_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_received: list[int] = []


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by an ending signal; exit code 128 + its number.

    str() names the signal ("SIGTERM"), except for SIGINT: a plain Ctrl-C.
    """

    def __init__(self, signum: int):
        super().__init__(*(() if signum == signal.SIGINT else (signal.Signals(signum).name,)))
        self.exit_code = 128 + signum


def _raise_terminated(signum, frame):
    _received.append(signum)
    raise Terminated(signum)


def end_cleanly_on_signals() -> None:
    """Install the handlers (main thread only; elsewhere, as when embedded, do nothing)."""
    for signum in ENDING_SIGNALS:
        try:
            if signal.getsignal(signum) is signal.SIG_IGN:
                continue          # ignored on purpose (nohup, a background job): keep it so
            signal.signal(signum, _raise_terminated)
        except ValueError:  # not the main thread of the main interpreter
            return


def ending_signal() -> int | None:
    """The first ending signal received, or None."""
    return _received[0] if _received else None


def raise_if_ended() -> None:
    """Raise Terminated again if an ending signal arrived, even if it was swallowed."""
    if _received:
        raise Terminated(_received[0])
