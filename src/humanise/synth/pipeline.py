"""The synthesis run: inputs, shards over (scene, motion) pairs, local processes or Ray.

``synthesize`` writes ``DIR/manifest.json`` (format, version, the full config, scene and
motion ids, the split of every scene, bad inputs), the inputs (``DIR/scenes``,
``DIR/motions``) and one shard per pair (``humanise.synth.shard``). Finished shards are
skipped, so a killed run resumes where it stopped; every pair's randomness derives from
(seed, scene id, motion id), so the dataset is the same for any worker count and backend.
"""

from __future__ import annotations

import json
import logging
import shutil
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from humanise.data.format import (
    FORMAT,
    VERSION,
    checksum,
    manifest_path,
    read_stats,
    shard_ok,
    shard_path,
)
from humanise.errors import UserError
from humanise.io_utils import write_text_atomic
from humanise.synth.config import SynthConfig
from humanise.synth.executors import executor
from humanise.synth.shard import run_pair
from humanise.synth.sources import fitted_per_action, motion_items, prepare_inputs, scene_items

log = logging.getLogger(__name__)

BACKENDS = ("local", "ray")


def split_scenes(scene_ids: list[str], seed: int) -> dict[str, str]:
    """Train / val / test by scene: about 80/10/10, each non-empty from three scenes."""
    order = [scene_ids[i] for i in np.random.default_rng(seed).permutation(len(scene_ids))]
    count = len(order)
    held = max(1, round(0.1 * count)) if count >= 3 else 0
    splits = {}
    for k, scene_id in enumerate(order):
        splits[scene_id] = "test" if k < held else "val" if k < 2 * held else "train"
    return splits


def tasks(jobs: list[tuple[str, str]], workers: int, smallest: int
          ) -> list[tuple[str, list[str]]]:
    """Consecutive pairs of one scene per task (a worker prepares the scene once for
    them), guided: big tasks first, then smaller ones down to ``smallest``, so the workers
    share out the work's end evenly and mostly keep to scenes of their own."""
    groups: list[tuple[str, list[str]]] = []
    for k, (scene_id, motion_id) in enumerate(jobs):
        size = 1 if workers <= 1 else max(smallest, -(-(len(jobs) - k) // (2 * workers)))
        if groups and groups[-1][0] == scene_id and len(groups[-1][1]) < size:
            groups[-1][1].append(motion_id)
        else:
            groups.append((scene_id, [motion_id]))
    return groups


def run_pairs(out: Path, scene_id: str, motion_ids: list[str], config: SynthConfig,
              targets: dict[str, list[int] | None]) -> list[dict]:
    return [run_pair(out, scene_id, m, config, targets[m]) for m in motion_ids]


def synthesize(config: SynthConfig, out: Path, *, workers: int = 1, backend: str = "local",
               ray_address: str | None = None, progress: bool = True,
               on_result: Callable[[dict], None] | None = None) -> dict:
    """Run (or resume) a synthesis into ``out``; returns a summary."""
    if backend not in BACKENDS:
        raise UserError(f"unknown backend {backend!r}; choose local or ray")
    if config.per_pair < 1:
        raise UserError("--per-pair needs at least 1 sample per pair")
    out = Path(out)
    manifest_file = manifest_path(out)
    config_dict = config.as_dict()
    previous: dict = {}
    if manifest_file.exists():
        try:
            previous = json.loads(manifest_file.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            previous = {}  # a broken manifest is rewritten from the inputs
        if not isinstance(previous, dict):
            previous = {}
        if previous and previous.get("config") != config_dict:
            raise UserError("the folder holds a dataset made with another config; use a "
                            "new --out or the same options to resume", manifest_file)
    from humanise.body import check_backend

    check_backend(config.body_backend)  # before any work: the workers load the model
    import torch

    # the clips are posed on one torch thread, in the workers or (one worker) here: the
    # same floats whatever the worker count or machine
    threads = torch.get_num_threads()
    fresh = not out.exists()
    try:
        run = executor(backend, workers, ray_address)
        try:
            return _synthesize(config, config_dict, out, run, progress, on_result,
                               previous.get("checksums") or {})
        finally:
            run.close()
    except UserError:
        if fresh and not (out / "shards").exists():  # nothing to resume: leave nothing
            shutil.rmtree(out, ignore_errors=True)
        raise
    finally:
        torch.set_num_threads(threads)


def _synthesize(config: SynthConfig, config_dict: dict, out: Path, run: Any, progress: bool,
                on_result: Callable[[dict], None] | None, checksums: dict[str, str]) -> dict:
    per_action = fitted_per_action(config.motions)
    inputs = prepare_inputs(scene_items(config.scenes), motion_items(config.motions), out,
                            config.body_backend, config.points_per_m2, config.align.rule, run,
                            None if per_action is None else (config.seed, per_action),
                            progress, config.actions)
    scenes, motions, bad = inputs.scenes, inputs.motions, inputs.bad
    if not scenes or not motions:
        raise UserError(f"nothing to synthesise: {len(scenes)} usable scenes, {len(motions)} "
                        f"usable motions ({len(bad)} bad inputs: "
                        f"{bad[0]['reason'] if bad else 'none'})")
    manifest = {"format": FORMAT, "version": VERSION, "config": config_dict,
                "scenes": scenes, "motions": motions, "splits": split_scenes(scenes, config.seed),
                "pairs": inputs.pairs, "usable_pairs": inputs.usable,
                "fitted_pairs": inputs.fitted, "bad_inputs": bad, "complete": False}
    write_text_atomic(manifest_path(out), json.dumps(manifest, indent=1))

    jobs = [(s, m) for s in scenes for m in inputs.pairs[s]]
    for job in jobs:  # a shard cut short or damaged since it was written is made again
        path = shard_path(out, *job)
        if path.exists() and not shard_ok(path, checksums.get("/".join(job))):
            log.warning("%s: broken shard, writing it again", path)
            path.unlink()
    todo = [job for job in jobs if not shard_path(out, *job).exists()]
    accepted: Counter[str] = Counter()
    reasons: Counter[str] = Counter()
    for job in jobs:
        if job not in todo:
            stats = read_stats(shard_path(out, *job))
            accepted[stats["action"]] += stats["accepted"]
            reasons.update(stats["reasons"])
    bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc="synth", unit="pair",
               disable=not progress)
    handles = [run.submit(run_pairs, out, s, ms, config,
                          {m: inputs.pairs[s][m] for m in ms})
               for s, ms in tasks(todo, run.workers, run.min_pairs_per_task)]
    for stats in (stats for batch in run.completed(handles) for stats in batch):
        accepted[stats["action"]] += stats["accepted"]
        reasons.update(stats["reasons"])
        bar.update(1)
        top = ", ".join(f"{r} {n}" for r, n in reasons.most_common(2))
        bar.set_postfix_str(f"accepted {sum(accepted.values())} | rejected: {top}")
        if on_result is not None:
            on_result(stats)
    bar.close()
    manifest["complete"] = True
    manifest["accepted"] = dict(accepted)
    manifest["checksums"] = {f"{s}/{m}": checksum(shard_path(out, s, m)) for s, m in jobs}
    write_text_atomic(manifest_path(out), json.dumps(manifest, indent=1))
    return {"pairs": len(jobs), "accepted": dict(accepted), "reasons": dict(reasons),
            "bad_inputs": len(bad)}
