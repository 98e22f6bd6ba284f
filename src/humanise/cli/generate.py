"""``humanise generate``: k motions for a sentence in a scene, from a trained run."""

from __future__ import annotations

import argparse
import json


def register(subparsers: argparse._SubParsersAction) -> None:
    from humanise.cli.options import int_range, nonempty_path, output_file, scene_spec
    from humanise.model.generator import MAX_FRAMES, MAX_SAMPLES, MIN_FRAMES

    parser = subparsers.add_parser(
        "generate", help="generate motions for a sentence in a scene",
        description="Sample k motions from a trained run for one sentence in one scene, in "
                    "one batch. OUT.npz is a K-sample motion file (humanise render / view "
                    "show it) with the predicted target centre, the predicted action, "
                    "the [CLS]-to-scene attention per scene point and, for an object-"
                    "grounded model, the chosen object and the probabilities over objects "
                    "beside the motions. A sentence that names no object of the scene is "
                    "refused unless --anyway. An instruction of several steps (\"walk to "
                    "the table, then sit on the sofa\": split at then, and then, after "
                    "that, a semicolon, or an and or comma before a new verb) generates "
                    "each step from the last frame of the one before, --frames frames "
                    "each, into one motion per sample; the file lists the steps. The same "
                    "seed gives the same output.",
        epilog='example: humanise generate --checkpoint runs/cpu --scene procedural:1007 '
               '--text "sit on the armchair near the desk" -k 10 --out sit.npz (without '
               '--checkpoint: the shipped model)')
    parser.add_argument("--checkpoint", type=nonempty_path, metavar="RUN",
                        help="run folder of humanise train (or its model.json); default: "
                             "the checkpoint shipped with humanise")
    parser.add_argument("--scene", type=scene_spec, required=True, metavar="S",
                        help="scene file or folder (.npz, .glb/.gltf, .ply, ScanNet) or "
                             "procedural:SEED")
    parser.add_argument("--text", required=True,
                        help="the sentence, or several steps (\"walk to the door, then "
                             "turn to the window\")")
    parser.add_argument("-k", type=int_range(1, MAX_SAMPLES), default=10,
                        help="samples (default 10)")
    parser.add_argument("--frames", type=int_range(MIN_FRAMES, MAX_FRAMES), default=60,
                        metavar="T", help="frames per motion (per step) at 30 fps "
                                          "(default 60)")
    parser.add_argument("--seed", type=int_range(0), default=0, help="seed (default 0)")
    parser.add_argument("--no-refine", action="store_true",
                        help="keep the decoded motions as they are: no refinement of contact "
                             "with the target and penetration of everything else")
    parser.add_argument("--start-from", metavar="FILE[:FRAME]",
                        help="begin every motion at this body: a frame of a motion file "
                             "(default its last; negative counts from the end); a file of "
                             "k motions gives each sample its own")
    parser.add_argument("--anyway", action="store_true",
                        help="generate even when the sentence names no object of the scene "
                             "(refused otherwise, listing the scene's objects)")
    parser.add_argument("--device", choices=("cpu", "cuda"), default="cpu")
    parser.add_argument("--out", type=output_file(".npz"), required=True, metavar="OUT.npz")
    parser.set_defaults(handler=run_generate)


def run_generate(args: argparse.Namespace) -> int:
    from humanise.model.generator import Generator
    from humanise.model.steps import generate_steps
    from humanise.scene.specs import load_scene_spec

    checkpoint = args.checkpoint
    if checkpoint is None:
        from humanise.model import shipped

        checkpoint = shipped.path()
    generator = Generator.from_checkpoint(checkpoint, device=args.device)
    scene = load_scene_spec(args.scene)
    start = None if args.start_from is None else load_start(args.start_from)
    result = generate_steps(generator, scene, args.text, k=args.k, frames=args.frames,
                            seed=args.seed, start=start, anyway=args.anyway,
                            refine=not args.no_refine)
    result.save(args.out)
    chosen = result.target_object
    print(json.dumps({"out": str(args.out), "checkpoint": str(checkpoint), "k": args.k,
                      "frames": args.frames, "refined": not args.no_refine,
                      "action": result.action,
                      "target_centre": [round(float(v), 3) for v in result.target_centre],
                      "target_object": None if chosen is None else
                      {"id": chosen.id, "label": chosen.label,
                       "probability": round(chosen.probability, 3)},
                      **({"steps": [{"text": s.text, "frames": [s.first_frame, s.last_frame],
                                     "action": s.action,
                                     "target": None if s.target_object is None
                                     else s.target_object.label} for s in result.steps]}
                         if result.steps else {})}))
    return 0


def load_start(spec: str):
    """``FILE[:FRAME]`` as the start state (``humanise.model.continuation``)."""
    from humanise.model.continuation import StartState, parse_start_spec
    from humanise.motion.io import load_motions

    path, frame = parse_start_spec(spec)
    return StartState.from_motions(load_motions(path), frame, where=path)
