"""``humanise synth``: build a dataset by aligning motions with scenes."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "synth", help="synthesise a dataset: motions aligned with scenes, with sentences",
        description="Align motion clips with scene objects under 3D collision and contact "
                    "rules and annotate every accepted sample with a referring sentence "
                    "(HUMANISE's dataset pipeline). Work is split into (scene, motion) "
                    "pairs, each written atomically: a re-run with the same options resumes. "
                    "The output is identical for any --workers and either --backend.",
        epilog="example: humanise synth --scenes procedural:20 --motions procedural:4 "
               "--out data/demo")
    parser.add_argument("--scenes", required=True,
                        help="folder of scenes (.npz, .glb/.gltf, .ply, ScanNet folders) or "
                             "procedural:N (N rooms cycling through bedroom, living room, "
                             "office, dining room, bathroom)")
    parser.add_argument("--motions", required=True,
                        help="folder of motions (.npz, .bvh; labelled with an action) or "
                             "procedural:N: clips fitted to each scene's targets, N per "
                             "action and scene (2N lie down; every usable target gets one)")
    parser.add_argument("--out", type=Path, required=True, help="dataset folder")
    parser.add_argument("--seed", type=int, default=0, help="global seed (default 0)")
    parser.add_argument("--per-pair", type=int, default=1,
                        help="samples kept per (scene, motion) pair (default 1)")
    parser.add_argument("--workers", type=int, default=1, help="parallel workers (default 1)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="local processes (default) or a Ray cluster")
    parser.add_argument("--ray-address",
                        help="address of a running Ray cluster (default: start a local one "
                             "on 127.0.0.1 with --workers CPUs)")
    parser.add_argument("--points-per-m2", type=float, default=1000.0,
                        help="surface density of procedural scenes (default 1000)")
    parser.add_argument("--collision-depth", type=float, default=0.05,
                        help="deepest allowed penetration of a scene point, m (default 0.05)")
    parser.add_argument("--seat-contact", type=float, default=0.05,
                        help="buttocks-to-seat tolerance, m (default 0.05)")
    parser.add_argument("--facing-deg", type=float, default=30.0,
                        help="facing tolerance, degrees (default 30)")
    parser.add_argument("--support", type=float, default=0.05,
                        help="planted-foot-to-floor tolerance, m (default 0.05)")
    parser.add_argument("--body-backend", default="anny", help="body backend (default anny)")
    parser.set_defaults(handler=run_synth)


def run_synth(args: argparse.Namespace) -> int:
    from humanise.synth.align import AlignConfig
    from humanise.synth.pipeline import SynthConfig, synthesize

    align = AlignConfig(collision_depth=args.collision_depth, seat_contact=args.seat_contact,
                        facing_deg=args.facing_deg, support=args.support)
    config = SynthConfig(scenes=args.scenes, motions=args.motions, seed=args.seed,
                         per_pair=args.per_pair, body_backend=args.body_backend,
                         points_per_m2=args.points_per_m2, align=align)
    summary = synthesize(config, args.out, workers=args.workers, backend=args.backend,
                         ray_address=args.ray_address)
    print(json.dumps(summary))
    return 0
