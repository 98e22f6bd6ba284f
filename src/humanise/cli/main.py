"""``humanise``: one command, one subcommand per part of the toolkit.

Each subcommand module exposes ``register(subparsers)``; its handler receives the parsed
arguments and returns an exit status. Errors a user can cause (``UserError``) print one
line on stderr and exit with status 2, without a traceback; bad option values are caught
by the argument types of ``humanise.cli.options`` before any work starts.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from humanise.cache import set_offline_environment
from humanise.errors import UserError
from humanise.version import __version__

DESCRIPTION = """\
humanise: language-conditioned human motion generation in 3D scenes.

Runs out of the box on open data: the anny body model, procedural scenes and motions.
Caches (anny's model data, warp's kernels) live in $HUMANISE_CACHE (default ~/.cache/humanise).
"""


class _OneLineErrorParser(argparse.ArgumentParser):
    """Reports a bad command line in one line, as every other error of the tool (the
    usage is one ``--help`` away). Subcommand parsers inherit the class."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from humanise.cli import (
        body,
        data,
        demo,
        evaluate,
        export,
        generate,
        inbetween,
        motion,
        pretrain,
        recognizer,
        render,
        scene,
        synth,
        train,
        view,
    )

    parser = _OneLineErrorParser(
        prog="humanise", description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"humanise {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debugging details")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in (body, scene, motion, synth, data, pretrain, train, recognizer, generate,
                   inbetween, evaluate, view, render, export, demo):
        module.register(subparsers)
    return parser


def _configure_logging(verbose: bool) -> None:
    """Our own messages at INFO on stderr; other libraries' only at WARNING and above."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("humanise: %(message)s"))
    logger = logging.getLogger("humanise")
    logger.handlers[:] = [handler]
    logger.setLevel(logging.DEBUG if verbose else logging.INFO)
    logger.propagate = False


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command. A ``UserError`` prints one line and exits 2; a closed stdout (``|
    head``) ends quietly; any other exception is a bug and keeps its traceback."""
    set_offline_environment()
    try:
        status = _run(argv)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except UserError as error:
        print(f"humanise: error: {' '.join(str(error).splitlines())}", file=sys.stderr)
        return error.exit_code
    except BrokenPipeError:
        _discard_stdout()
        return 1
    except KeyboardInterrupt:
        print("humanise: interrupted", file=sys.stderr)
        return 130


def _run(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _configure_logging(verbose=args.verbose)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 0
    return int(args.handler(args) or 0)


def _discard_stdout() -> None:
    """Point stdout at /dev/null so that Python's final flush does not fail again (the
    recipe of the ``signal`` module's documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # a stdout without a file descriptor (captured in tests)
        pass


if __name__ == "__main__":
    sys.exit(main())
