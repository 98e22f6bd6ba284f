"""How high a generated "jump up" lifts both feet, at several clip lengths.

The diagnostic behind the decoder's length codes (docs/model.md, "Decoder queries"): a
model whose training decoded every clip with the phases of its padded batch (about 120
frames) lifted both ankles a few centimetres at 60 frames and far more at 120. The lift of
a sample is the highest frame of its lower ankle over the ankles' height at its last
frame (issue #22's jump: both feet leave the floor by at least 15 cm).

Prints JSON: per length, each sample's lift (cm), the pelvis's vertical range (cm) and how
many samples lift both feet 15 cm or more. Run:
``python benchmarks/jump_lift.py [--checkpoint RUN] [--frames 60 120] [-k 6]``.
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

os.environ.setdefault("HF_HUB_OFFLINE", "1")

ROOM = "../shared/realdata/living_room/living_room.glb"
JUMP_CM = 15.0


def lifts(checkpoint: str | None, scene_spec: str, text: str, frames: list[int], k: int,
          seed: int, refine: bool) -> dict:
    from humanise.body.skeleton import joint_index
    from humanise.eval.runner import Bodies
    from humanise.model import shipped
    from humanise.model.generator import Generator
    from humanise.scene.specs import load_scene_spec

    run = checkpoint or shipped.path()
    generator = Generator.from_checkpoint(run)
    scene = load_scene_spec(scene_spec)
    bodies = Bodies(backend=generator.body_backend)
    ankles = [joint_index("left_ankle"), joint_index("right_ankle")]
    out: dict = {"checkpoint": str(run), "scene": scene_spec, "text": text, "k": k,
                 "seed": seed, "refine": refine, "lengths": {}}
    for length in frames:
        result = generator.generate(scene, text, k=k, frames=length, seed=seed, refine=refine)
        _, joints = bodies.markers_and_joints(result.motions)
        heights = joints[:, :, ankles, 2]  # [K, T, 2]
        lower = heights.min(-1)
        lift = (lower.max(1) - heights[:, -1].max(-1)) * 100
        pelvis = joints[:, :, 0, 2]
        out["lengths"][str(length)] = {
            "lift_cm": [round(float(v), 1) for v in lift],
            "pelvis_range_cm": [round(float(v), 1) for v in (pelvis.max(1) - pelvis.min(1))
                                * 100],
            f"samples_lifting_{JUMP_CM:g}cm": int((lift >= JUMP_CM).sum()),
            "predicted_action": result.action}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkpoint", default=None, help="run folder (default: shipped)")
    parser.add_argument("--scene", default=ROOM)
    parser.add_argument("--text", default="jump up in front of the sofa")
    parser.add_argument("--frames", type=int, nargs="+", default=[60, 120])
    parser.add_argument("-k", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--refine", action="store_true", help="refine the samples (off: "
                        "the decoder's motions, as the diagnostic measured them)")
    args = parser.parse_args()
    print(json.dumps(lifts(args.checkpoint, args.scene, args.text, args.frames, args.k,
                           args.seed, args.refine), indent=1))


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
