"""Motion source timings. Prints JSON.

Import time of the real CMU walk (../shared/realdata/cmu/131_02.bvh, 1,247 frames at
120 fps; parse, retarget, resample, ground, lock feet) and generation time of 100
procedural clips per action. Run: ``python benchmarks/motion_sources.py [--clips N]``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from humanise import body
from humanise.motion.bvh import import_bvh
from humanise.synth.actions import procedural

REALDATA = Path(__file__).resolve().parents[2] / "shared" / "realdata"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--clips", type=int, default=100, help="clips per action")
    args = parser.parse_args()
    model = body.load("anny")
    procedural("walk", 0, model=model)  # warm-up: caches, first forward passes
    results: dict = {"threads": __import__("torch").get_num_threads()}
    bvh = REALDATA / "cmu" / "131_02.bvh"
    if bvh.exists():
        times = []
        for _ in range(3):
            start = time.perf_counter()
            motion = import_bvh(bvh, model, action="walk")
            times.append(time.perf_counter() - start)
        results["bvh_import_cmu_131_02"] = {"source_frames": motion.source["source_frames"],
                                            "frames_30fps": motion.num_frames,
                                            "best_s": round(min(times), 3)}
    for action in ("walk", "sit", "stand_up", "lie_down"):
        start = time.perf_counter()
        frames = sum(procedural(action, seed, model=model).num_frames
                     for seed in range(args.clips))
        elapsed = time.perf_counter() - start
        results[f"procedural_{action}"] = {"clips": args.clips, "total_s": round(elapsed, 2),
                                           "per_clip_ms": round(1000 * elapsed / args.clips, 1),
                                           "mean_frames": round(frames / args.clips, 1)}
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
