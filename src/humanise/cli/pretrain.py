"""``humanise pretrain-scene``: pre-train the scene encoder on point segmentation."""

from __future__ import annotations

import argparse
import json
import shlex
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    from humanise.cli.options import existing_dir, int_range, output_dir, positive_float, seed
    from humanise.train import presets

    parser = subparsers.add_parser(
        "pretrain-scene",
        help="pre-train the scene encoder on per-point NYU40 segmentation of a dataset",
        description="Train the scene encoder of a preset (Point Transformer or PointNet++) "
                    "with a segmentation head on the per-point NYU40 classes of a dataset's "
                    "train scenes (random yaw augmentation), reporting val accuracy and mIoU "
                    "after every epoch. Writes ENC/encoder.safetensors (the encoder's "
                    "weights), ENC/encoder.json (its config and metrics) and "
                    "ENC/metrics.jsonl; train with it by --set model.scene.pretrained=ENC. "
                    "The preset must be the one used for training (same encoder sizes).",
        epilog="example: humanise pretrain-scene --data data/demo --out runs/scene-enc "
               "--preset cpu --epochs 20")
    parser.add_argument("--data", type=existing_dir, required=True, metavar="DIR",
                        help="dataset folder (written by humanise synth)")
    parser.add_argument("--out", type=output_dir, required=True, metavar="ENC",
                        help="folder to write the encoder into (made if missing)")
    parser.add_argument("--preset", choices=presets.names(), default="cpu", metavar="PRESET",
                        help="training preset whose scene encoder to pre-train: "
                             f"{', '.join(presets.names())} (default cpu)")
    parser.add_argument("--epochs", type=int_range(1, 100000), default=20,
                        help="passes over the train scenes (default 20)")
    parser.add_argument("--max-steps", type=int_range(1), default=None,
                        help="stop after this many optimiser steps (default: no limit)")
    parser.add_argument("--lr", type=positive_float, default=1e-3,
                        help="AdamW learning rate, decayed to 0 by a cosine (default 0.001)")
    parser.add_argument("--batch-size", type=int_range(1, 4096), default=8,
                        help="scenes per step (default 8)")
    parser.add_argument("--seed", type=seed, default=0,
                        help="seed of initialisation, order, sampling and yaws (default 0)")
    parser.add_argument("--device", choices=("auto", "cpu", "cuda"), default="auto",
                        help="where to train: auto (CUDA when available; the default), cpu "
                             "or cuda")
    parser.set_defaults(handler=run_pretrain_scene)


def command_line(args: argparse.Namespace) -> str:
    """The command that repeats this run, with every option spelled out."""
    words = ["humanise", "pretrain-scene", "--data", str(args.data), "--out", str(args.out),
             "--preset", args.preset, "--epochs", str(args.epochs), "--lr", repr(args.lr),
             "--batch-size", str(args.batch_size), "--seed", str(args.seed),
             "--device", args.device]
    if args.max_steps is not None:
        words += ["--max-steps", str(args.max_steps)]
    return shlex.join(words)


def run_pretrain_scene(args: argparse.Namespace) -> int:
    from humanise.train import presets
    from humanise.train.pretrain_scene import pretrain_scene

    scene_cfg = presets.get(args.preset).model.scene
    summary = pretrain_scene(args.data, args.out, scene_cfg, epochs=args.epochs,
                             max_steps=args.max_steps, lr=args.lr, batch_size=args.batch_size,
                             seed=args.seed, device=args.device,
                             progress=sys.stderr.isatty(), command=command_line(args))
    print(json.dumps(summary))
    return 0
