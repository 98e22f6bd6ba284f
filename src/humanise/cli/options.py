"""Argument types shared by the subcommands: numbers with ranges, ports, scene specs and
output paths.

Each type raises ``argparse.ArgumentTypeError``, which argparse reports as a usage line and
one error line naming the option, with exit status 2, before any work starts. The output
checks are also plain functions (``check_output_file``, ``check_output_dir``) raising
``UserError``, for handlers whose output kind depends on other options.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

from humanise.errors import UserError
from humanise.io_utils import check_writable_folder, check_writable_under
from humanise.scene.specs import PROCEDURAL_PREFIX

MAX_SEED = 2**63 - 1


def finite_float(low: float = -math.inf, high: float = math.inf, *,
                 low_open: bool = False) -> Callable[[str], float]:
    """A float in ``[low, high]`` (``(low, high]`` with ``low_open``); never NaN or inf."""
    opening = "(" if low_open else "["

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        too_low = value <= low if low_open else value < low
        if not math.isfinite(value) or too_low or value > high:
            raise argparse.ArgumentTypeError(
                f"expected a number in {opening}{low:g}, {high:g}], got {text!r}")
        return value

    parse.__name__ = "number"
    return parse


def int_range(low: int, high: int = MAX_SEED) -> Callable[[str], int]:
    """An integer from ``low`` to ``high``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not low <= value <= high:
            span = f"of {low} or more" if high == MAX_SEED else f"from {low} to {high}"
            raise argparse.ArgumentTypeError(f"expected an integer {span}, got {text!r}")
        return value

    parse.__name__ = "integer"
    return parse


positive_float = finite_float(0.0, low_open=True)
nonneg_int = int_range(0)
positive_int = int_range(1)
seed = int_range(0)  # numpy's generators take any non-negative integer
port = int_range(1, 65535)


def _as_argument_type(check: Callable[[Path], None]) -> Callable[[str], Path]:
    """An argparse type from a check that raises ``UserError``."""

    def parse(text: str) -> Path:
        if not text:
            raise argparse.ArgumentTypeError("expected a path, got an empty string")
        path = Path(text)
        try:
            check(path)
        except UserError as error:
            raise argparse.ArgumentTypeError(str(error)) from None
        return path

    parse.__name__ = "path"
    return parse


def nonempty_path(text: str) -> Path:
    """Any path but the empty one (which ``Path`` would read as the current folder)."""
    return _as_argument_type(lambda _: None)(text)


def output_file(*suffixes: str) -> Callable[[str], Path]:
    """A file name to write, with one of ``suffixes``, in a folder that can be made."""
    return _as_argument_type(lambda path: check_output_file(path, suffixes))


def output_dir(text: str) -> Path:
    """A folder to write into (made if missing)."""
    return _as_argument_type(check_output_dir)(text)


def existing_dir(text: str) -> Path:
    """A folder that exists."""

    def check(path: Path) -> None:
        if not path.is_dir():
            raise UserError("folder not found" if not path.exists() else "not a folder", path)

    return _as_argument_type(check)(text)


def check_output_file(path: Path, suffixes: tuple[str, ...]) -> None:
    """``UserError`` unless ``path`` can become a file with one of ``suffixes``."""
    if not str(path) or path.name in ("", ".", "..") or path.is_dir():
        raise UserError("is a folder, expected a file name to write", path)
    if path.suffix.lower() not in suffixes:
        names = ", ".join(suffixes[:-1]) + " or " * (len(suffixes) > 1) + suffixes[-1]
        raise UserError(f"unknown output format (expected a {names} file name)", path)
    _check_writable_parent(path)


def check_output_dir(path: Path) -> None:
    """``UserError`` unless ``path`` is, or can become, a folder we may write into."""
    check_writable_folder(path)


def _check_writable_parent(path: Path) -> None:
    """The nearest existing folder above ``path`` must be a writable folder (the writers
    make the missing ones)."""
    check_writable_under(path.parent, path)


def scene_spec(text: str) -> str:
    """A scene argument: ``procedural:SEED`` with a valid seed, or a path (read later)."""
    if text.startswith(PROCEDURAL_PREFIX):
        try:
            seed(text[len(PROCEDURAL_PREFIX):])
        except argparse.ArgumentTypeError as error:
            raise argparse.ArgumentTypeError(f"{text!r}: procedural:SEED needs a seed: {error}"
                                             ) from None
    elif not text:
        raise argparse.ArgumentTypeError("expected a scene path or procedural:SEED")
    return text
