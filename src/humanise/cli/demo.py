"""``humanise demo``: the toolkit end to end on the embedded default (``humanise.demo``)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    from humanise.cli.options import nonempty_path

    parser = subparsers.add_parser(
        "demo", help="run the demo: generate, render and evaluate with the shipped model",
        description="Quick demo (default, a few minutes on 2 CPU cores): the shipped model "
                    "generates k motions for a few sentences in a procedural bedroom and in "
                    "the real living room of ../shared/realdata (when present), each saved "
                    "as a K-sample .npz with an .mp4 and a .png strip over the scene "
                    "coloured by the model's attention; then a small test set is "
                    "synthesised and the shipped model evaluated on it (paper Table 2's "
                    "columns, printed). --full runs the whole pipeline instead (synthesis, "
                    "QA report, scene pre-training, training with the cpu preset, the "
                    "recogniser, evaluation, generation and renders) at a reduced size, "
                    "about 25 minutes on 2 cores; a re-run resumes. DIR/summary.json lists "
                    "every file and stage time.",
        epilog="example: humanise demo --out out/demo  (or --full; then humanise view "
               "--scene ... --motion ... as printed at the end)")
    # checked (made and written into) by humanise.demo.check_out before any work
    parser.add_argument("--out", type=nonempty_path, required=True, metavar="DIR",
                        help="folder to write into (made if missing)")
    parser.add_argument("--full", action="store_true",
                        help="the whole pipeline: synthesis to evaluation (about 25 min on "
                             "2 cores) instead of the quick demo on the shipped model")
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="where synthesis runs: local processes (default) or Ray")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bars inside the long steps (the line per stage "
                             "stays)")
    # every step shrunk to seconds: for the tests of the demo's wiring, not a demo
    parser.add_argument("--scale", choices=("default", "tiny"), default="default",
                        help=argparse.SUPPRESS)
    parser.set_defaults(handler=run_demo)


def run_demo(args: argparse.Namespace) -> int:
    from humanise.demo import run
    from humanise.extras import require

    require("render", "humanise demo (its MP4 renders)")
    if args.full:
        require("report", "humanise demo --full (its dataset report)")

    run(args.out, full=args.full, backend=args.backend, progress=not args.no_progress,
        scale=args.scale)
    return 0
