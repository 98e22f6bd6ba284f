"""Synthesis throughput on the embedded default. Prints JSON.

- candidates evaluated per second and the share of the shard stage's wall time spent in
  k-d tree queries (target >= 50%), accepted samples per minute per core (1 worker);
- speed-up from 1 to 2 local workers on the same pairs (target >= 1.7x), for the shard
  stage (the inputs prepared once beforehand) and for the whole command;
- speed-up of the coarse-to-fine search over the exhaustive vectorised check on the same
  candidates, with the same accepted set (target >= 20x).

Run: ``python benchmarks/synthesis.py [--scenes 8] [--motions 16]``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from humanise import body
from humanise.data import open_dataset
from humanise.motion import load_motion
from humanise.scene import load_scene
from humanise.synth.align import AlignConfig, evaluate, prepare_scene
from humanise.synth.pipeline import SynthConfig, synthesize
from humanise.synth.prepared import prepare_motion
from humanise.synth.shard import read_stats
from humanise.synth.targets import usable


def shard_stats(out: Path) -> list[dict]:
    return [read_stats(p) for p in sorted((out / "shards").rglob("*.npz"))]


def run(config: SynthConfig, out: Path, workers: int, inputs_from: Path | None) -> float:
    if inputs_from is not None:
        for sub in ("scenes", "motions", "prepared"):
            shutil.copytree(inputs_from / sub, out / sub)
    start = time.perf_counter()
    synthesize(config, out, workers=workers, progress=False)
    return time.perf_counter() - start


def pruning(out: Path, model, cases: int = 6) -> dict:
    config = AlignConfig()
    dataset = open_dataset(out)
    rng = np.random.default_rng(0)
    fast_s = full_s = 0.0
    checked = agree = 0
    scenes = dataset.manifest["scenes"]
    motions = dataset.manifest["motions"]
    for k in range(cases):
        scene = load_scene(out / "scenes" / f"{scenes[k % len(scenes)]}.npz")
        motion = load_motion(out / "motions" / f"{motions[(3 * k) % len(motions)]}.npz")
        ps, pm = prepare_scene(scene), prepare_motion(motion, model)
        targets = [o for o in scene.objects if usable(o, pm.action)]
        if not targets:
            continue
        target = targets[int(rng.integers(len(targets)))]
        start = time.perf_counter()
        fast = evaluate(pm, ps, target, config)
        fast_s += time.perf_counter() - start
        start = time.perf_counter()
        full = evaluate(pm, ps, target, config, exhaustive=True)
        full_s += time.perf_counter() - start
        checked += 1
        agree += bool(np.array_equal(fast.accepted, full.accepted))
    return {"cases": checked, "same_accepted_set": agree == checked,
            "pruned_s": round(fast_s, 3), "exhaustive_s": round(full_s, 3),
            "speedup": round(full_s / max(fast_s, 1e-9), 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenes", type=int, default=8)
    parser.add_argument("--motions", type=int, default=16)
    args = parser.parse_args()
    config = SynthConfig(scenes=f"procedural:{args.scenes}",
                         motions=f"procedural:{args.motions}")
    model = body.load("anny")
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        full_1 = run(config, tmp_path / "one", 1, None)
        stats = shard_stats(tmp_path / "one")
        shard_s = sum(s["seconds"] for s in stats)
        candidates = sum(s["candidates"] for s in stats)
        accepted = sum(s["accepted"] for s in stats)
        one = run(config, tmp_path / "one_again", 1, tmp_path / "one")
        two = run(config, tmp_path / "two", 2, tmp_path / "one")
        full_2 = run(config, tmp_path / "two_full", 2, None)
        result = {
            "pairs": len(stats),
            "accepted_samples": accepted,
            "candidates_per_s": round(candidates / shard_s, 1),
            "kdtree_share_of_shard_time": round(sum(s["tree_seconds"] for s in stats)
                                                / shard_s, 3),
            "accepted_per_min_per_core": round(60.0 * accepted / one, 1),
            "shard_stage_s": {"1_worker": round(one, 2), "2_workers": round(two, 2),
                              "speedup": round(one / two, 2)},
            "whole_command_s": {"1_worker": round(full_1, 2), "2_workers": round(full_2, 2),
                                "speedup": round(full_1 / full_2, 2)},
            "pruned_vs_exhaustive": pruning(tmp_path / "one", model),
        }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
