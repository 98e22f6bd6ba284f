"""Synthesis throughput on the embedded default. Prints JSON.

- candidates evaluated per second and the share of the shard stage's wall time spent in
  k-d tree queries (target >= 50%), accepted samples per minute per core (1 worker);
- speed-up from 1 to 2 local workers on the same pairs (target >= 1.7x), for the shard
  stage (the inputs prepared once beforehand) and for the whole command;
- speed-up of the coarse-to-fine search over the exhaustive vectorised check on the same
  candidates, with the same accepted set (target >= 20x).

Run: ``python benchmarks/synthesis.py [--scenes 16] [--motions 4]``; the training-size
dataset: ``python benchmarks/synthesis.py --training-size 600 --motions 2 --per-pair 2``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from humanise.data import open_dataset
from humanise.data.format import motion_path, prepared_path, read_stats
from humanise.motion import load_motion
from humanise.synth.actions import names
from humanise.synth.align import AlignConfig, evaluate, prepare_scene
from humanise.synth.config import SynthConfig
from humanise.synth.pipeline import synthesize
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


def pruning(out: Path, per_action: int = 3) -> dict:
    """Pruned vs exhaustive on every candidate of a random target, ``per_action`` (scene,
    clip) cases per action, from the dataset's own inputs."""
    from humanise.synth.prepared import load_prepared

    config = AlignConfig()
    dataset = open_dataset(out)
    rng = np.random.default_rng(0)
    scenes = [dataset.scene(s) for s in dataset.manifest["scenes"]]
    prepared_scenes = [prepare_scene(scene) for scene in scenes]
    motions = dataset.manifest["motions"]
    result: dict = {}
    total_fast = total_full = 0.0
    same = True
    for action in names():
        fast_s = full_s = 0.0
        cases = 0
        clips = [m for m in motions if m.startswith(f"{action}_")]
        for k, (scene, ps) in enumerate(zip(scenes, prepared_scenes, strict=True)):
            targets = [o for o in scene.objects if usable(o, action)]
            if cases == per_action or not clips:
                break
            if not targets:
                continue
            motion_id = clips[k % len(clips)]
            motion = load_motion(motion_path(out, motion_id))
            pm = load_prepared(prepared_path(out, motion_id), motion)
            target = targets[int(rng.integers(len(targets)))]
            ps.tree_without(target)  # built once per scene and target in a run as well
            start = time.perf_counter()
            fast = evaluate(pm, ps, target, config)
            fast_s += time.perf_counter() - start
            start = time.perf_counter()
            full = evaluate(pm, ps, target, config, exhaustive=True)
            full_s += time.perf_counter() - start
            same &= bool(np.array_equal(fast.accepted, full.accepted))
            cases += 1
        if cases:
            result[action] = {"cases": cases, "pruned_s": round(fast_s, 3),
                              "exhaustive_s": round(full_s, 3),
                              "speedup": round(full_s / max(fast_s, 1e-9), 1)}
            total_fast += fast_s
            total_full += full_s
    result["all"] = {"same_accepted_set": same, "pruned_s": round(total_fast, 3),
                     "exhaustive_s": round(total_full, 3),
                     "speedup": round(total_full / max(total_fast, 1e-9), 1)}
    return result


def yield_figures(out: Path) -> dict:
    """Per action: the share of usable (target, action) pairs with a sample, and the share
    of the dataset."""
    from collections import Counter

    from humanise.data.report import dataset_yield, pair_stats

    dataset = open_dataset(out)
    yields = dataset_yield(dataset.manifest, pair_stats(dataset))
    counts = Counter(r.action for r in dataset.metadata())
    return {"usable_pairs_with_a_sample": {a: round(v["share"] or 0.0, 3)
                                           for a, v in yields.items()},
            "fitted_pairs_with_a_sample": {a: round(v["share_of_fitted"] or 0.0, 3)
                                           for a, v in yields.items()},
            "share_of_dataset": {a: round(n / max(len(dataset), 1), 3)
                                 for a, n in counts.items()}}


def training_size(scenes: int, per_action: int, per_pair: int, workers: int) -> dict:
    """The time for a training-size dataset (HUMANISE: about 20k sequences, 600+ scenes)."""
    from collections import Counter

    from humanise.scene import ROOM_TYPES

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "big"
        start = time.perf_counter()
        synthesize(SynthConfig(scenes=f"procedural:{scenes}", motions=f"procedural:{per_action}",
                               per_pair=per_pair), out, workers=workers, progress=True)
        seconds = time.perf_counter() - start
        dataset = open_dataset(out)
        meta = dataset.metadata()
        rooms: Counter[str] = Counter()
        furniture = []
        for scene_id in dataset.manifest["scenes"]:
            scene = dataset.scene(scene_id)
            rooms[ROOM_TYPES[int(scene_id[4:]) % len(ROOM_TYPES)]] += 1
            furniture.append(sum(o.label not in ("wall", "floor", "door", "window")
                                 for o in scene.objects))
        return {"scenes": scenes, "per_action": per_action, "per_pair": per_pair,
                "workers": workers,
                "seconds": round(seconds, 1), "samples": len(meta),
                "samples_per_min": round(60 * len(meta) / seconds, 1),
                "room_types": dict(rooms),
                "furniture_per_room": {"min": min(furniture), "max": max(furniture),
                                       "mean": round(float(np.mean(furniture)), 2)},
                "relations": dict(Counter(str(m.relation) for m in meta)),
                **yield_figures(out)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenes", type=int, default=16)
    parser.add_argument("--motions", type=int, default=6,
                        help="N of procedural:N (fitted clips per action and scene)")
    parser.add_argument("--per-pair", type=int, default=1, help="samples per fitted target")
    parser.add_argument("--training-size", type=int, metavar="SCENES",
                        help="only time one run of SCENES rooms with 2 workers")
    args = parser.parse_args()
    if args.training_size:
        print(json.dumps(training_size(args.training_size, args.motions, args.per_pair, 2),
                         indent=2))
        return
    config = SynthConfig(scenes=f"procedural:{args.scenes}",
                         motions=f"procedural:{args.motions}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        # one-time process costs (the body model, kernels) out of the timed runs
        synthesize(SynthConfig(scenes="procedural:1", motions="procedural:1"),
                   tmp_path / "warm", progress=False)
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
            "pruned_vs_exhaustive": pruning(tmp_path / "one"),
            **yield_figures(tmp_path / "one"),
        }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
