"""Errors a user can cause.

A ``UserError`` carries one line that names the file (or option) and the problem; the CLI
prints it and exits with status 2, without a traceback. Library code raises it for bad
input; programming errors stay ordinary exceptions.
"""

from __future__ import annotations

from pathlib import Path


class UserError(Exception):
    """Bad input from the user: a missing or malformed file, an unknown option value."""

    exit_code = 2

    def __init__(self, message: str, path: str | Path | None = None) -> None:
        self.path = None if path is None else Path(path)
        super().__init__(f"{path}: {message}" if path is not None else message)
