"""``humanise synth``: build a dataset by aligning motions with scenes."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from typing import Any

from humanise.synth.align import AlignConfig


def register(subparsers: argparse._SubParsersAction) -> None:
    from humanise.cli.options import finite_float, int_range, output_dir

    parser = subparsers.add_parser(
        "synth", help="synthesise a dataset: motions aligned with scenes, with sentences",
        description="Align motion clips with scene objects under 3D collision and contact "
                    "rules and annotate every accepted sample with a referring sentence "
                    "(HUMANISE's dataset pipeline). Work is split into (scene, motion) "
                    "pairs, each written atomically: a re-run with the same options resumes. "
                    "The output is identical for any --workers and either --backend.",
        epilog="example: humanise synth --scenes procedural:20 --motions procedural:6 "
               "--out data/demo")
    parser.add_argument("--scenes", required=True,
                        help="folder of scenes (.npz, .glb/.gltf, .ply, ScanNet folders) or "
                             "procedural:N (N rooms, seeds 0 to N-1, cycling through bedroom, "
                             "living room, office, dining room, bathroom) or procedural:A-B "
                             "(seeds A to B: rooms a model trained on procedural:N never saw)")
    parser.add_argument("--motions", required=True,
                        help="folder of motions (.npz, .bvh; labelled with an action) or "
                             "procedural:N: clips fitted to each scene's targets, N per "
                             "action and scene (2N lie down; every usable target gets one)")
    parser.add_argument("--out", type=output_dir, required=True, help="dataset folder")
    parser.add_argument("--seed", type=int_range(0), default=0, help="global seed (default 0)")
    parser.add_argument("--per-pair", type=int_range(1, 1000), default=1,
                        help="samples kept per (scene, motion) pair, or per target of a "
                             "fitted clip (default 1)")
    parser.add_argument("--workers", type=int_range(1, 4096), default=1,
                        help="parallel workers (default 1)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="local processes (default) or a Ray cluster")
    parser.add_argument("--ray-address",
                        help="address of a running Ray cluster (default: start a local one "
                             "on 127.0.0.1 with --workers CPUs)")
    parser.add_argument("--points-per-m2", type=finite_float(10.0, 100000.0), default=1000.0,
                        help="surface density of procedural scenes (default 1000)")
    add_config_options(parser, AlignConfig)
    parser.add_argument("--body-backend", default="anny", help="body backend (default anny)")
    from humanise.synth.actions import names

    parser.add_argument("--actions", nargs="+", choices=names(), metavar="ACTION",
                        help=f"synthesise these actions only ({', '.join(names())}; "
                             "default: every one)")
    parser.set_defaults(handler=run_synth)


def add_config_options(parser: argparse.ArgumentParser, config: type) -> None:
    """``--name-with-dashes`` for every field of the config dataclass that declares help
    and a range (``synth.align.option``): its default and help live with the field."""
    from humanise.cli.options import finite_float

    for field in dataclasses.fields(config):
        if "help" not in field.metadata:
            continue
        low, high = field.metadata["range"]
        parser.add_argument(f"--{field.name.replace('_', '-')}", type=finite_float(low, high),
                            default=field.default, dest=field.name,
                            help=f"{field.metadata['help']} (default {field.default:g})")


def config_from(args: argparse.Namespace, config: type) -> Any:
    """The config dataclass with the options ``add_config_options`` added."""
    return config(**{f.name: getattr(args, f.name) for f in dataclasses.fields(config)
                     if "help" in f.metadata})


def run_synth(args: argparse.Namespace) -> int:
    from humanise.synth.config import SynthConfig
    from humanise.synth.pipeline import synthesize

    align = config_from(args, AlignConfig)
    config = SynthConfig(scenes=args.scenes, motions=args.motions, seed=args.seed,
                         per_pair=args.per_pair, body_backend=args.body_backend,
                         points_per_m2=args.points_per_m2, align=align,
                         actions=None if args.actions is None else tuple(args.actions))
    # progress bars for a person at a terminal; logs and pipes get the summary alone
    summary = synthesize(config, args.out, workers=args.workers, backend=args.backend,
                         ray_address=args.ray_address, progress=sys.stderr.isatty())
    print(json.dumps(summary))
    return 0
