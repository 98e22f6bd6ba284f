"""``humanise train``: train the scene- and language-conditioned cVAE on a dataset."""

from __future__ import annotations

import argparse
import json
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    from humanise.cli.options import existing_dir, int_range, output_dir
    from humanise.train import presets

    parser = subparsers.add_parser(
        "train", help="train the motion model (cVAE) on a synthesised dataset",
        description="Train the scene- and language-conditioned cVAE of the HUMANISE paper "
                    "(or its grounded variant, or an ablation) on DIR's train split; model "
                    "selection and early stopping use the val split only. RUN receives "
                    "config.json, metrics.jsonl, TensorBoard logs (tb/), the best weights "
                    "(model.safetensors + model.json) and a resumable checkpoint (last.*). "
                    "Several processes: torchrun --nproc_per_node N -m humanise train ...",
        epilog="presets: " + ", ".join(presets.names()) + ". example: humanise train "
               "--data out/data --preset cpu --out runs/cpu",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=existing_dir, required=True, help="dataset folder")
    parser.add_argument("--out", type=output_dir, required=True, help="run folder")
    parser.add_argument("--preset", choices=presets.names(), default="cpu", metavar="NAME",
                        help="configuration preset (default cpu; see the list below)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override a config field, e.g. --set model.width=128 --set "
                             "model.scene.pretrained=ENC (repeatable; see --show-config)")
    parser.add_argument("--max-steps", type=int_range(1), help="stop after N steps")
    parser.add_argument("--epochs", type=int_range(1), help="passes over the train split")
    parser.add_argument("--seed", type=int_range(0), help="seed of the run (default: "
                        "the preset's, 0)")
    parser.add_argument("--device", choices=("cpu", "cuda"), help="where to train "
                        "(default cpu)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in --out from its last checkpoint (its "
                             "saved config is used)")
    parser.add_argument("--show-config", action="store_true",
                        help="print the resolved config as JSON and exit")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run_train)


def resolved_config(args: argparse.Namespace):
    import dataclasses

    from humanise.errors import UserError
    from humanise.train import presets

    config = presets.get(args.preset)
    try:
        config = presets.override(config, args.overrides)
    except ValueError as err:
        raise UserError(str(err)) from None
    optim = config.optim
    if args.max_steps is not None:
        optim = dataclasses.replace(optim, max_steps=args.max_steps)
    if args.epochs is not None:
        optim = dataclasses.replace(optim, epochs=args.epochs)
    config = dataclasses.replace(config, optim=optim)
    if args.seed is not None:
        config = dataclasses.replace(config, seed=args.seed)
    if args.device is not None:
        config = dataclasses.replace(config, device=args.device)
    return config


def run_train(args: argparse.Namespace) -> int:
    from humanise.train.loop import train

    config = resolved_config(args)
    if args.show_config:
        print(json.dumps(config.to_json(), indent=1))
        return 0
    summary = train(args.data, args.out, config, resume=args.resume,
                    progress=not args.no_progress and sys.stderr.isatty())
    if summary.rank == 0:  # one summary per run: the other ranks' lines would interleave
        print(json.dumps(summary.as_dict()), flush=True)
    return 0
