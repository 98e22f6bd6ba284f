"""Errors a user can cause.

A ``UserError`` carries one line that names the file (or option) and the problem; the CLI
prints it and exits with status 2, without a traceback. Library code raises it for bad
input; programming errors stay ordinary exceptions.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path


class UserError(Exception):
    """Bad input from the user: a missing or malformed file, an unknown option value."""

    exit_code = 2

    def __init__(self, message: str, path: str | Path | None = None) -> None:
        self.message = message
        self.path = None if path is None else Path(path)
        super().__init__(f"{path}: {message}" if path is not None else message)


@contextlib.contextmanager
def about(path: str | Path) -> Iterator[None]:
    """Name ``path`` in the ``UserError``s raised inside that name no file (checks on a
    scene or motion already read, e.g. "no floor", report the file it came from)."""
    try:
        yield
    except UserError as error:
        if error.path is not None:
            raise
        raise UserError(error.message, path) from None
