"""Errors a user can cause.

A ``UserError`` carries one line that names the file (or option) and the problem; the CLI
prints it and exits with status 2, without a traceback. Library code raises it for bad
input; programming errors stay ordinary exceptions.
"""

from __future__ import annotations

import contextlib
import errno
from collections.abc import Iterator
from pathlib import Path


class UserError(Exception):
    """Bad input from the user: a missing or malformed file, an unknown option value."""

    exit_code = 2

    def __init__(self, message: str, path: str | Path | None = None) -> None:
        self.message = message
        self.path = None if path is None else Path(path)
        super().__init__(f"{path}: {message}" if path is not None else message)


class WriteError(UserError):
    """An output that could not be written (a full disk, a quota, a read-only or failing
    filesystem, no permission): a fault of the run's surroundings, never of an input, so a
    synthesis does not list it among the bad inputs and stops instead."""

    ADVICE = {
        errno.ENOSPC: ("no space left on device", "free some space, then run the same "
                                                  "command again (it resumes)"),
        errno.EDQUOT: ("disk quota exceeded", "free some space, then run the same command "
                                              "again (it resumes)"),
        errno.EROFS: ("read-only file system", "write somewhere else"),
        errno.EACCES: ("permission denied", "write somewhere else or change the folder's "
                                            "permissions"),
        errno.EPERM: ("operation not permitted", "write somewhere else"),
        errno.EIO: ("input/output error", "check the disk, then run the same command again"),
    }

    @classmethod
    def of(cls, error: OSError, path: str | Path) -> WriteError:
        cause, advice = cls.ADVICE.get(error.errno or 0, (
            (error.strerror or str(error)).lower(), "fix that, then run the command again"))
        return cls(f"cannot write: {cause}; {advice}", path)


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
