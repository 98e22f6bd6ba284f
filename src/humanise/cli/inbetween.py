"""``humanise inbetween``, ``train-inbetween`` and ``eval-inbetween``: the motion between a
given start body and end body in a scene (paper section 5.4; ``humanise.inbetween``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    from humanise.cli.options import (
        finite_float,
        int_range,
        nonempty_path,
        output_file,
        scene_spec,
    )
    from humanise.inbetween.inbetweener import MAX_FRAMES, MIN_FRAMES
    from humanise.inbetween.train import PRESETS, InbetweenTrainConfig

    defaults = InbetweenTrainConfig()
    parser = subparsers.add_parser(
        "inbetween", help="generate the motion between a start body and an end body",
        description="Generate k motions of T frames in a scene from a start body to an end "
                    "body (position, heading and pose; each a frame of a motion file): "
                    "RouteNet decodes the route, moved clear of the furniture, PoseNet the "
                    "poses on it. The first frame "
                    "is the start and the last the end. A start or end that does not "
                    "stand in the scene (off its floor or inside its furniture) is "
                    "refused unless --anyway. OUT.npz is a K-sample motion file "
                    "(humanise render / view show it). The same seed gives the same output.",
        epilog="example: humanise inbetween --scene living_room.npz --start walk.npz:0 "
               "--end sit.npz:-1 --frames 60 -k 5 --seed 0 --out between.npz")
    parser.add_argument("--checkpoint", type=nonempty_path, metavar="RUN",
                        help="run folder of humanise train-inbetween (default: the nets "
                             "shipped with humanise)")
    parser.add_argument("--scene", type=scene_spec, required=True, metavar="S",
                        help="scene file or folder (.npz, .glb/.gltf, .ply, ScanNet) or "
                             "procedural:SEED")
    for end in ("start", "end"):
        parser.add_argument(f"--{end}", required=True, metavar="FILE[:FRAME]",
                            help=f"the {end} body: a frame of a motion file (default its "
                                 "last; negative counts from the end); a file of k motions "
                                 "gives each sample its own")
    parser.add_argument("--frames", type=int_range(MIN_FRAMES, MAX_FRAMES), default=60,
                        metavar="T", help="frames, the start and the end included, at 30 "
                                          "fps (default 60; trained on 30 to 90)")
    parser.add_argument("-k", type=int_range(1, 100), default=1, help="samples (default 1)")
    parser.add_argument("--seed", type=int_range(0), default=0, help="seed (default 0)")
    parser.add_argument("--mean", action="store_true",
                        help="the most likely motion (the mean latent codes) for every "
                             "sample instead of drawn ones")
    parser.add_argument("--no-avoid", action="store_true",
                        help="keep RouteNet's route as it is (by default each route is moved "
                             "clear of the furniture before PoseNet decodes its poses)")
    parser.add_argument("--anyway", action="store_true",
                        help="generate even when the start or the end does not seem to stand "
                             "in the scene (refused otherwise)")
    parser.add_argument("--out", type=output_file(".npz"), required=True, metavar="OUT.npz")
    parser.set_defaults(handler=run_inbetween)

    train = subparsers.add_parser(
        "train-inbetween", help="train the in-betweening nets on a dataset's clips",
        description="Train RouteNet and PoseNet (conditional VAEs; humanise.inbetween) on "
                    "random windows (30 to 90 frames) of a synthesised dataset's clips, "
                    "the best weights by the val split's loss kept as RUN/model. A killed "
                    "run continues with --resume. --init starts from another run's "
                    "weights (fine-tuning).")
    train.add_argument("--data", type=nonempty_path, required=True, help="dataset folder")
    train.add_argument("--out", type=nonempty_path, required=True, help="run folder")
    train.add_argument("--preset", choices=sorted(PRESETS), default="cpu",
                       help="sizes and budget: tiny (tests), cpu (the shipped nets; default), "
                            "paper (wider and deeper, for a GPU)")
    train.add_argument("--steps", type=int_range(1),
                       help=f"optimiser steps (default: the preset's; cpu {defaults.steps})")
    train.add_argument("--batch", type=int_range(1, 4096),
                       help=f"windows per step (default: the preset's; cpu {defaults.batch})")
    train.add_argument("--lr", type=finite_float(1e-7, 1.0),
                       help=f"learning rate (default: the preset's; cpu {defaults.lr})")
    train.add_argument("--seed", type=int_range(0), default=defaults.seed)
    train.add_argument("--init", type=nonempty_path, metavar="RUN",
                       help="start from this run's weights")
    train.add_argument("--train-splits", nargs="+", default=list(defaults.train_splits),
                       metavar="SPLIT", help="splits to train on (default: train)")
    train.add_argument("--val-splits", nargs="+", default=list(defaults.val_splits),
                       metavar="SPLIT", help="splits that choose the best weights "
                                             "(default: val)")
    train.add_argument("--resume", action="store_true", help="continue the run in --out")
    train.set_defaults(handler=run_train)

    judge = subparsers.add_parser(
        "eval-inbetween", help="Table 3 of the paper: in-betweening errors on a dataset",
        description="Judge in-betweening nets on one seeded window per clip of a dataset "
                    "(its first and last frames given; the mean codes): translation (cm), "
                    "orientation and pose (degrees), MPJPE and MPVPE (mm), with non-target "
                    "penetration, frames outside the room and foot skating. --checkpoint "
                    "interpolation judges the straight-line, slerped motion instead.")
    judge.add_argument("--checkpoint", required=True, metavar="RUN",
                       help="run folder of humanise train-inbetween, 'shipped', or "
                            "'interpolation'")
    judge.add_argument("--data", type=nonempty_path, required=True, help="dataset folder")
    judge.add_argument("--splits", nargs="+", metavar="SPLIT",
                       help="splits to judge on (default: all)")
    judge.add_argument("--frames", type=int_range(3, 600), default=60,
                       help="window length (default 60)")
    judge.add_argument("--limit", type=int_range(1), help="judge the first N windows")
    judge.add_argument("--seed", type=int_range(0), default=0,
                       help="seed of the windows (default 0)")
    judge.add_argument("--out", type=output_file(".json"), required=True, metavar="OUT.json")
    judge.set_defaults(handler=run_eval)


def run_inbetween(args: argparse.Namespace) -> int:
    from humanise.cli.generate import load_start
    from humanise.inbetween.inbetweener import Inbetweener
    from humanise.model.continuation import parse_start_spec
    from humanise.scene.specs import load_scene_spec

    start, end = load_start(args.start), load_start(args.end)
    inbetweener = Inbetweener.from_checkpoint(args.checkpoint)
    scene = load_scene_spec(args.scene)
    result = inbetweener.inbetween(scene, start, end, frames=args.frames, k=args.k,
                                   seed=args.seed, mean=args.mean, check=not args.anyway,
                                   avoid=not args.no_avoid,
                                   start_where=parse_start_spec(args.start)[0],
                                   end_where=parse_start_spec(args.end)[0])
    result.save(args.out)
    print(json.dumps({"out": str(args.out), "k": args.k, "frames": args.frames,
                      "seed": args.seed, "mean": args.mean}))
    return 0


def run_train(args: argparse.Namespace) -> int:
    import dataclasses

    from humanise.inbetween.train import PRESETS, train

    preset = PRESETS[args.preset]
    given = {name: getattr(args, name) for name in ("steps", "batch", "lr")
             if getattr(args, name) is not None}
    config = dataclasses.replace(
        preset, **given, seed=args.seed, init=None if args.init is None else str(args.init),
        train_splits=tuple(args.train_splits), val_splits=tuple(args.val_splits))
    summary = train(args.data, args.out, config, resume=args.resume)
    print(json.dumps(vars(summary)))
    return 0


def run_eval(args: argparse.Namespace) -> int:
    from humanise.inbetween.crops import ClipBank
    from humanise.inbetween.evaluate import evaluate
    from humanise.inbetween.inbetweener import Inbetweener
    from humanise.inbetween.network import InbetweenConfig, InbetweenNet
    from humanise.io_utils import write_text_atomic

    if args.checkpoint == "interpolation":
        net = InbetweenNet(InbetweenConfig())  # untrained: its residuals are zero
    else:
        net = Inbetweener.from_checkpoint(None if args.checkpoint == "shipped"
                                          else Path(args.checkpoint)).net
    bank = ClipBank.open(args.data, None if args.splits is None else tuple(args.splits))
    report = {"checkpoint": args.checkpoint, "data": str(args.data), "splits": args.splits,
              **evaluate(net, bank, frames=args.frames, seed=args.seed, limit=args.limit)}
    write_text_atomic(args.out, json.dumps(report, indent=1))
    print(json.dumps(report["means"]))
    return 0
