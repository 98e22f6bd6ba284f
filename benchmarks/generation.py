"""Generation latency of a checkpoint (default: the shipped one), k = 10, T = 60, the scene
prepared: decoding alone, and decoding then refinement (``humanise.model.refine``).
Targets (issue 20, 2 cores): <= 0.5 s without refinement, <= 3 s with it. And a two-step
instruction (``humanise.model.steps``; a checkpoint that continues from a pose), refined,
against its second step alone (issue 21: under twice the time of one step).

    python benchmarks/generation.py [--checkpoint RUN] [--threads 2]

Prints JSON: the median of 5 seeded runs for each sentence and mode, in a procedural
bedroom the shipped model never trained on (procedural:1007) and, when ../shared is there,
the real living room.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import torch

LIVING_ROOM = Path(__file__).resolve().parents[2] / "shared/realdata/living_room/living_room.glb"
CASES = [("procedural:1007", "sit on the bed"), ("procedural:1007", "walk to the desk"),
         (str(LIVING_ROOM), "sit on the sofa"), (str(LIVING_ROOM), "walk to the bookshelf")]


TWO_STEPS = ("walk to the table, then sit on the sofa", "sit on the sofa")


def median_seconds(generator, scene, text: str, refine: bool) -> float:
    from humanise.model.steps import generate_steps

    generate_steps(generator, scene, text, k=10, frames=60, seed=0, refine=refine)  # warm
    times = []
    for seed in range(5):
        start = time.perf_counter()
        generate_steps(generator, scene, text, k=10, frames=60, seed=seed, refine=refine)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def two_steps(generator) -> dict | None:
    """The two-step instruction and its second step alone, refined, in the real room."""
    if not LIVING_ROOM.is_file() or not generator.config.model.start_state:
        return None
    from humanise.scene.specs import load_scene_spec

    scene = load_scene_spec(str(LIVING_ROOM))
    both, alone = (median_seconds(generator, scene, text, True) for text in TWO_STEPS)
    return {"text": TWO_STEPS[0], "refined_s": round(both, 3), "one_step": TWO_STEPS[1],
            "one_step_refined_s": round(alone, 3), "ratio": round(both / alone, 2),
            "under_twice_one_step": both < 2 * alone}


def main() -> None:
    from humanise.model.generator import Generator
    from humanise.scene.specs import load_scene_spec

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, help="run folder (default: shipped)")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    generator = Generator.from_checkpoint(args.checkpoint)
    rows = []
    for spec, text in CASES:
        if not spec.startswith("procedural:") and not Path(spec).is_file():
            continue
        scene = load_scene_spec(spec)
        rows.append({"scene": Path(spec).name, "text": text,
                     "decode_s": round(median_seconds(generator, scene, text, False), 3),
                     "refined_s": round(median_seconds(generator, scene, text, True), 3)})
    decode = float(np.median([r["decode_s"] for r in rows]))
    refined = float(np.median([r["refined_s"] for r in rows]))
    print(json.dumps({"machine": platform.processor() or platform.machine(),
                      "threads": torch.get_num_threads(),
                      "checkpoint": str(args.checkpoint or "shipped"), "k": 10, "frames": 60,
                      "cases": rows, "decode_median_s": round(decode, 3),
                      "refined_median_s": round(refined, 3),
                      "decode_under_0.5s": decode <= 0.5, "refined_under_3s": refined <= 3.0,
                      "two_steps": two_steps(generator)},
                     indent=1))


if __name__ == "__main__":
    main()
