"""Scene loading and generation times. Prints JSON.

Targets (issue #3): load and normalise a ScanNet-size scene (300k points) in under 1 s;
generate a procedural scene in under 0.5 s. Run: ``python benchmarks/scene_io.py``.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from humanise.scene import load, normalise, procedural
from humanise.scene.scannet import export_scannet


def main() -> None:
    results: dict = {}
    # a ScanNet-size scan: a large living room sampled densely, written in ScanNet's format
    big = procedural(3, room_type="living room", points_per_m2=1500.0)
    density = 1500.0 * 300_000 / big.num_points
    big = procedural(3, room_type="living room", points_per_m2=density)
    with tempfile.TemporaryDirectory() as tmp:
        folder = export_scannet(big, Path(tmp))
        times = []
        for _ in range(3):
            start = time.perf_counter()
            scene = normalise(load(folder))
            times.append(time.perf_counter() - start)
        results["scannet_load_normalise"] = {"points": scene.num_points,
                                             "objects": len(scene.objects),
                                             "best_s": round(min(times), 3),
                                             "under_1s": min(times) < 1.0}
    gen = []
    for seed in range(20):
        start = time.perf_counter()
        scene = procedural(seed)
        gen.append(time.perf_counter() - start)
    results["procedural_generate"] = {"scenes": len(gen), "mean_s": round(sum(gen) / len(gen), 4),
                                      "max_s": round(max(gen), 4), "under_0.5s": max(gen) < 0.5}
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
