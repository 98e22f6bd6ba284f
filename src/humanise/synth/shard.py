"""One unit of synthesis work: a (scene, motion) pair, written atomically as one file.

``DIR/shards/<scene_id>/<motion_id>.npz`` holds the pair's K accepted samples: arrays with
a leading ``[K]`` axis (``trans``, ``global_orient``, ``body_pose`` in the scene frame,
``betas``, ``T_scene_motion [K,4,4]``, ``anchor_frame``), ``records_json`` (the samples'
metadata) and ``stats_json`` (candidates evaluated, accepted, reject reasons, seconds). A
pair with no sample is written too, so a resumed run knows it is done.

The pair's randomness derives from (seed, scene id, motion id) only, so the output does not
depend on which worker ran it, or when.
"""

from __future__ import annotations

import os
import time
import zlib
from collections import Counter, OrderedDict
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from humanise.data.format import (
    Sample,
    motion_path,
    prepared_path,
    read_stats,
    scene_path,
    shard_path,
    write_shard,
)
from humanise.synth.align import AlignConfig, candidates, choose, evaluate, prepare_scene
from humanise.synth.prepared import load_prepared
from humanise.synth.targets import usable

if TYPE_CHECKING:
    from humanise.synth.config import SynthConfig

CRASH_ENV = "HUMANISE_SYNTH_CRASH_ONCE"


def crash_once(scene_id: str, motion_id: str) -> None:
    """Fault injection for the tests: with ``$HUMANISE_SYNTH_CRASH_ONCE`` set to
    ``<scene_id>/<motion_id>:<marker file>``, the first worker to reach that pair dies
    (a hard exit, as if killed) and leaves the marker, so the retry goes through."""
    spec = os.environ.get(CRASH_ENV)
    if not spec:
        return
    pair, _, marker = spec.partition(":")
    if pair == f"{scene_id}/{motion_id}" and not os.path.exists(marker):
        Path(marker).write_text("crashed")
        os._exit(17)


CHUNK = 48  # candidates evaluated at a time; the search stops once K are accepted


class _Recent:
    """The most recently used values, up to ``size`` (a worker goes scene by scene, over
    the same clips again and again)."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.values: OrderedDict[str, Any] = OrderedDict()

    def get(self, key: str, make: Callable[[], Any]) -> Any:
        if key in self.values:
            self.values.move_to_end(key)
        else:
            self.values[key] = make()
            if len(self.values) > self.size:
                self.values.popitem(last=False)
        return self.values[key]


_SCENES = _Recent(2)  # (scene, prepared scene, relations)
_MOTIONS = _Recent(4096)  # prepared motions (each holds its motion; a few hundred kB):
# fitted clips are shared by many rooms, and loading one costs more than aligning it


def pair_rng(seed: int, scene_id: str, motion_id: str) -> np.random.Generator:
    return np.random.default_rng([int(seed), zlib.crc32(scene_id.encode()),
                                  zlib.crc32(motion_id.encode())])


def _key(path: Path) -> str:
    return f"{path.resolve()}@{path.stat().st_mtime_ns}"


def _scene(path: Path) -> tuple[Any, Any, Any]:
    from humanise.scene import load_scene
    from humanise.synth.relations import SceneRelations

    scene = load_scene(path)
    return scene, prepare_scene(scene), SceneRelations.of(scene)


def _prepared(out: Path, motion_id: str, align: AlignConfig) -> Any:
    from humanise.motion import load_motion

    motion = load_motion(motion_path(out, motion_id))
    return load_prepared(prepared_path(out, motion_id), motion, align.rule)


def run_pair(out: Path, scene_id: str, motion_id: str, config: SynthConfig,
             target_ids: list[int] | None = None) -> dict:
    """Synthesise one pair and write its shard; returns its stats. ``target_ids``: the
    targets a fitted clip was made for (``per_pair`` samples for each), else any usable
    one (``per_pair`` samples in all)."""
    from humanise.synth.language import describe

    path = shard_path(out, scene_id, motion_id)
    if path.exists():  # (synthesize has verified it, or removed it when broken)
        return read_stats(path)
    crash_once(scene_id, motion_id)
    start = time.perf_counter()
    align = config.align
    scene_file = scene_path(out, scene_id)
    scene, prepared_scene, relations = _SCENES.get(_key(scene_file), lambda: _scene(scene_file))
    prepared = _MOTIONS.get(_key(prepared_path(out, motion_id)),
                            lambda: _prepared(out, motion_id, align))
    motion = prepared.motion
    rng = pair_rng(config.seed, scene_id, motion_id)
    per_pair = config.per_pair
    reasons: Counter[str] = Counter()
    evaluated = 0
    tree_s = 0.0
    samples: list[tuple[Any, Sample]] = []
    targets = [o for o in scene.objects if usable(o, prepared.action)
               and (target_ids is None or o.id in target_ids)]
    k = per_pair if target_ids is None else per_pair * len(targets)
    if not targets:
        reasons["no usable target"] += 1
    for index in rng.permutation(len(targets)):
        if len(samples) >= k:
            break
        target = targets[int(index)]
        k_target = len(samples) + per_pair if target_ids is not None else k
        if describe(relations, target.id, prepared.action, rng) is None:
            reasons["no unique description"] += 1  # no sentence would single it out
            continue
        cand = candidates(prepared, prepared_scene, target, align)
        order = rng.permutation(len(cand))
        for lo in range(0, len(order), CHUNK):
            if len(samples) >= k_target:
                break
            chunk = cand.subset(np.sort(order[lo:lo + CHUNK]))
            result = evaluate(prepared, prepared_scene, target, align, cand=chunk)
            evaluated += len(chunk)
            tree_s += result.timing.tree_s
            reasons.update(result.reasons)
            for placement in choose(prepared, result, target, k_target - len(samples), rng):
                reference = describe(relations, target.id, prepared.action, rng)
                assert reference is not None
                samples.append((placement, Sample(
                    sample_id=f"{scene_id}__{motion_id}__{len(samples)}",
                    scene_id=scene_id, action=prepared.action, text=reference.text,
                    target_object_id=int(target.id), target_label=target.label,
                    anchor_object_ids=tuple(int(a) for a in reference.anchor_ids),
                    relation=reference.relation, template=reference.template,
                    anchor_frame=int(placement.anchor_frame), source_motion_id=motion_id,
                    num_frames=motion.num_frames)))
    hit = sorted({r.target_object_id for _, r in samples})
    stats = {"scene_id": scene_id, "motion_id": motion_id, "action": prepared.action,
             "candidates": evaluated, "accepted": len(samples), "targets_hit": hit,
             "reasons": dict(reasons), "seconds": round(time.perf_counter() - start, 4),
             "tree_seconds": round(tree_s, 4)}
    write_shard(path, samples, stats)
    return stats
