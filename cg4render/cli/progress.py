"""A render's progress line on a terminal: bands done / total, shown after the first second.

Only on an interactive terminal: never when stderr is a file or a pipe (logs), when the
CI environment variable is set (CI services set it, some with a terminal), with
TERM=dumb, or with --quiet. The line is overwritten in place and erased when the render
ends, so what is left on the screen is what a render without it prints.
"""

from __future__ import annotations

import os
import sys
import time

#: Seconds before the line appears: a render faster than this shows nothing.
PROGRESS_DELAY = 1.0


def progress_wanted(stream=None, quiet: bool = False) -> bool:
    """Whether to draw a progress line on `stream` (default stderr)."""
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return (not quiet and callable(isatty) and isatty() and not os.environ.get("CI")
            and os.environ.get("TERM") != "dumb")


class BandProgress:
    """Call with (bands done, bands total) after each band; `close()` erases the line."""

    def __init__(self, stream=None, delay: float = PROGRESS_DELAY):
        self.stream = sys.stderr if stream is None else stream
        self.delay, self.start, self.width = delay, time.perf_counter(), 0

    def __call__(self, done: int, total: int) -> None:
        elapsed = time.perf_counter() - self.start
        if elapsed < self.delay:
            return
        text = f"cg4render: band {done}/{total} ({100 * done // max(total, 1)}%, {elapsed:.1f} s)"
        self.stream.write("\r" + text.ljust(self.width))
        self.stream.flush()
        self.width = len(text)

    def close(self) -> None:
        if self.width:
            self.stream.write("\r" + " " * self.width + "\r")
            self.stream.flush()
            self.width = 0
