"""``humanise``: one command, one subcommand per part of the toolkit.

Each subcommand module exposes ``register(subparsers)``; its handler receives the parsed
arguments and returns an exit status. Errors a user can cause (``UserError``) print one
line on stderr and exit with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from humanise import __version__
from humanise.cache import set_offline_environment
from humanise.errors import UserError

DESCRIPTION = """\
humanise: language-conditioned human motion generation in 3D scenes.

Runs out of the box on open data: the anny body model, procedural scenes and motions.
Caches (anny's model data, warp's kernels) live in $HUMANISE_CACHE (default ~/.cache/humanise).
"""


def build_parser() -> argparse.ArgumentParser:
    from humanise.cli import body, data, motion, render, scene, synth, view

    parser = argparse.ArgumentParser(
        prog="humanise", description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"humanise {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debugging details")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in (body, scene, motion, synth, data, view, render):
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
    set_offline_environment()
    parser = build_parser()
    args = parser.parse_args(argv)
    _configure_logging(verbose=args.verbose)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 0
    try:
        return int(args.handler(args) or 0)
    except UserError as error:
        print(f"humanise: error: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:
        print("humanise: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
