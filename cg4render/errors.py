"""User-caused errors: one line naming the file (and YAML line), exit code 2."""

from __future__ import annotations

import os
import re

# the longest message and path printed (characters): an error line stays readable and
# bounded whatever the input (a 5M-item list in a scene, a 4000-byte path)
MAX_MESSAGE_CHARS = 500
MAX_PATH_CHARS = 300
# C0 and C1 control characters and DEL: an escape sequence from a scene must not reach
# the terminal (it could retitle or rewrite it)
CONTROL = re.compile("[\x00-\x1f\x7f-\x9f]")


def one_line(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """`text` as one printable line of at most `limit` characters.

    Whitespace runs become one space, control characters their \\xNN escape, and a
    longer line keeps its start and end around " ... ".
    """
    text = CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", " ".join(str(text).split()))
    if len(text) <= limit:
        return text
    half = (limit - 5) // 2
    return f"{text[:half]} ... {text[-half:]}"


class UserError(Exception):
    """An error the user can fix: bad scene, missing file, bad option, unwritable output.

    Parameters
    ----------
    message : str
        What is wrong, in one line.
    path : str or os.PathLike, optional
        The file the error is about.
    line : int, optional
        1-based line in that file (YAML scenes); None or 0 when unknown (a scene built
        in Python).
    """

    exit_code = 2

    def __init__(self, message: str, path: str | os.PathLike | None = None,
                 line: int | None = None):
        super().__init__(message)
        self.message = one_line(message)              # always one bounded line
        self.path = None if path is None else os.fspath(path)
        self.line = line or None

    def __str__(self) -> str:
        where = ""
        if self.path is not None:
            path = one_line(os.fsdecode(self.path), MAX_PATH_CHARS)
            where = path if self.line is None else f"{path}:{self.line}"
            where += ": "
        return f"{where}{self.message}"
