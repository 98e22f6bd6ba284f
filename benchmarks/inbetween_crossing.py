"""In-betweening across a room: requests whose two bodies come from different clips of a
held-out real-room layout (a walk's first frame, another clip's last frame), so furniture
often stands between them. Non-target penetration, frames outside the room and foot
skating of the shipped nets' motions, with and without the route's avoidance
(humanise.inbetween.avoid). Prints JSON.

    python benchmarks/inbetween_crossing.py --data data/real_test [--checkpoint RUN] [--requests 40]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def main() -> None:
    from scipy.spatial import cKDTree

    from humanise.data.dataset import open_dataset
    from humanise.data.report import sample_quality
    from humanise.eval.runner import FRAME_STEP, foot_skating_ratio
    from humanise.inbetween import Inbetweener
    from humanise.inbetween.evaluate import _pose
    from humanise.model.continuation import StartState
    from humanise.scene.floor_map import FloorMap
    from humanise.scene.normalise import FLOOR, floor_height

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--requests", type=int, default=40)
    parser.add_argument("--frames", type=int, default=90)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    dataset = open_dataset(args.data)
    meta = dataset.metadata()
    rng = np.random.default_rng(args.seed)
    inbetweener = Inbetweener.from_checkpoint(args.checkpoint)
    walks = [i for i, m in enumerate(meta) if m.action == "walk"]
    rows: dict[str, list[dict[str, float]]] = {"avoid": [], "no_avoid": []}
    measured: dict[str, tuple] = {}
    started = time.perf_counter()
    for _ in range(args.requests):
        first = dataset[int(rng.choice(walks))]
        others = [i for i, m in enumerate(meta) if m.scene_id == first.scene_id
                  and m.sample_id != first.sample_id]
        last = dataset[int(rng.choice(others))]
        scene = dataset.scene(first.scene_id)
        start = StartState.from_motions([first.motion], 0)
        end = StartState.from_motions([last.motion], -1)
        if first.scene_id not in measured:  # once a room, not once a request
            measured[first.scene_id] = (cKDTree(scene.points[scene.semantic_ids != FLOOR]
                                                .astype(np.float64)),
                                        FloorMap.from_scene(scene), floor_height(scene))
        tree, floor, floor_z = measured[first.scene_id]
        for name, avoid in (("avoid", True), ("no_avoid", False)):
            motion = inbetweener.inbetween(scene, start, end, frames=args.frames, seed=1,
                                           avoid=avoid, check=False).motions[0]
            joints, vertices = _pose(inbetweener.body, motion)
            quality = sample_quality(motion, last.target_object_id, args.frames - 1, floor_z,
                                     scene, inbetweener.body, tree, vertices, FRAME_STEP,
                                     floor)
            rows[name].append({
                "nontarget_penetration_rate": quality["nontarget_penetration_rate"],
                "outside_room_rate": quality["outside_room_rate"],
                "foot_skating_ratio": foot_skating_ratio(joints[None], floor_z)})
    report = {"data": args.data, "checkpoint": args.checkpoint or "shipped",
              "requests": args.requests, "frames": args.frames, "seed": args.seed,
              "seconds": round(time.perf_counter() - started, 1)}
    for name, values in rows.items():
        report[name] = {key: round(float(np.mean([v[key] for v in values])), 4)
                        for key in values[0]}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
