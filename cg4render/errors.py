"""User-caused errors: one line naming the file (and YAML line), exit code 2."""

from __future__ import annotations

import os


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
        self.message = " ".join(str(message).split())  # always one line
        self.path = None if path is None else os.fspath(path)
        self.line = line or None

    def __str__(self) -> str:
        where = ""
        if self.path is not None:
            where = self.path if self.line is None else f"{self.path}:{self.line}"
            where += ": "
        return f"{where}{self.message}"
