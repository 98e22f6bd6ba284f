"""``train(data, out, config)``: the training loop of ``humanise train``.

Model selection and early stopping use the val split only. The data order of epoch ``e``
and the augmentation of each step come from (seed, epoch, step), and torch's random state
(dropout, the posterior sample) is re-seeded from (seed, step, rank) before every step, so a
run resumed from its last checkpoint continues exactly as an uninterrupted one (CPU).
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from humanise.data import checkpoint
from humanise.errors import UserError
from humanise.io_utils import write_text_atomic
from humanise.model.batches import (
    Augment,
    Batch,
    TokenCache,
    TrainingData,
    draw_augments,
    make_batch,
)
from humanise.model.losses import cvae_loss
from humanise.model.network import HumaniseCVAE
from humanise.model.run_config import TrainConfig
from humanise.model.text_encoder import TextEncoder, TextFeatureCache
from humanise.train import distributed, optimizer_state
from humanise.train.markers import markers_function

log = logging.getLogger(__name__)

CRASH_ENV = "HUMANISE_TRAIN_CRASH_AFTER_STEP"
"""Tests: exit abruptly after this optimiser step (its checkpoint, if due, is written)."""


@dataclass
class State:
    step: int = 0
    epoch: int = 0
    next_batch: int = 0
    best_val: float = float("inf")
    best_step: int = -1
    bad_epochs: int = 0
    stopped: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items()}


def step_seed(seed: int, step: int, rank: int) -> int:
    return (seed * 1_000_003 + step * 7_919 + rank) % (2**63)


def build_model(config: TrainConfig, text_width: int, device: torch.device) -> HumaniseCVAE:
    torch.manual_seed(config.seed)
    model = HumaniseCVAE(config.model, text_width).to(device)
    scene = config.model.scene
    if scene.pretrained:
        from humanise.train.pretrain_scene import load_pretrained

        model.scene_encoder.load_state_dict(load_pretrained(Path(scene.pretrained), scene))
    elif scene.freeze:
        log.warning("the scene encoder is frozen but not pre-trained (humanise "
                    "pretrain-scene writes one; --set model.scene.pretrained=ENC)")
    if scene.freeze:
        model.scene_encoder.requires_grad_(False)
    return model


def learning_rate_factor(config: TrainConfig, step: int, total: int) -> float:
    """The schedule's factor on the base learning rates at ``step`` (stateless, so a
    resumed run follows the same curve)."""
    if config.optim.schedule == "cosine":
        return 0.5 * (1.0 + math.cos(math.pi * min(step, total) / max(total, 1)))
    return 1.0


def _optimizer(model: HumaniseCVAE, config: TrainConfig) -> torch.optim.Optimizer:
    encoder = [p for p in model.scene_encoder.parameters() if p.requires_grad]
    ids = {id(p) for p in model.scene_encoder.parameters()}
    rest = [p for p in model.parameters() if id(p) not in ids]
    groups = [{"params": rest, "lr": config.optim.lr}]
    if encoder:
        groups.append({"params": encoder, "lr": config.optim.lr * config.model.scene.lr_scale})
    return torch.optim.Adam(groups, lr=config.optim.lr, weight_decay=config.optim.weight_decay)


def _run_meta(config: TrainConfig, text: TextEncoder, state: State, kind: str,
              data: Path) -> dict[str, Any]:
    """What a checkpoint's JSON says besides its tensors; ``body_backend`` (the dataset's
    body model) tells the generator which body to pose its motions on."""
    from humanise.data.format import read_manifest

    backend = read_manifest(data).get("config", {}).get("backend", "anny")
    return {"kind": kind, "config": config.to_json(), "state": state.as_dict(),
            "text_encoder": {"name": text.name, "width": text.width},
            "dataset": str(data), "body_backend": backend}


def _model_tensors(model: HumaniseCVAE) -> dict[str, torch.Tensor]:
    return {f"model.{k}": v for k, v in model.state_dict().items()}


def train(data: Path, out: Path, config: TrainConfig, *, resume: bool = False,
          progress: bool = True) -> dict[str, Any]:
    """Train (or resume) a run into ``out``; returns a summary."""
    data, out = Path(data), Path(out)
    world = distributed.setup(config.device)
    config_file = out / "config.json"
    if resume:
        if not (out / "last.json").is_file():
            raise UserError("nothing to resume: no last.json", out)
        try:
            config = TrainConfig.from_json(json.loads(config_file.read_text()))
        except (OSError, ValueError) as err:
            raise UserError(f"cannot read the run's config ({err})", config_file) from None
    elif (out / "last.json").exists():
        raise UserError("a run is already here: pass --resume to continue it, or choose "
                        "another --out", out)

    torch.set_num_threads(max(1, torch.get_num_threads()))
    train_data = TrainingData.load(data, "train", config.model, config.seed,
                                   paraphrases=config.data.paraphrases)
    val_data = TrainingData.load(data, "val", config.model, config.seed)
    if not train_data.clips:
        raise UserError("the dataset's train split has no samples of the model's actions "
                        f"({', '.join(config.model.actions)})", data)
    text = TextEncoder(config.model.text.model, config.model.text.max_tokens, world.device)
    texts = TextFeatureCache(text)
    texts.add(train_data.texts + val_data.texts)

    model = build_model(config, text.width, world.device)
    optimizer = _optimizer(model, config)
    base_lrs = [group["lr"] for group in optimizer.param_groups]
    state = State()
    if resume:
        tensors, meta = checkpoint.load(out / "last", kind="resume")
        model.load_state_dict({k[6:]: v for k, v in tensors.items() if k.startswith("model.")})
        optimizer_state.restore_optimizer(optimizer, tensors, meta["param_groups"])
        state = State(**meta["state"])
        if world.main:
            _forget_after(out / "metrics.jsonl", state.step)
    elif world.main:
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(config_file, json.dumps(config.to_json(), indent=1))
    distributed.barrier(world)

    frozen = config.model.scene.freeze
    bins = config.data.yaw_bins if config.data.yaw_augment else 1
    token_cache = (TokenCache(model.scene_encoder, train_data.scenes, bins, world.device)
                   if frozen else None)
    val_tokens = (TokenCache(model.scene_encoder, val_data.scenes, bins, world.device)
                  if frozen else None)
    markers = markers_function(model.representation, world.device,
                               train_data.body_backend)
    net: nn.Module = model
    if world.size > 1:
        net = nn.parallel.DistributedDataParallel(
            model, device_ids=[world.device.index] if world.device.type == "cuda" else None)

    batch_size = config.optim.batch_size
    if batch_size < world.size:
        raise UserError(f"batch size {batch_size} is smaller than the {world.size} processes")
    per_epoch = max(1, len(train_data.clips) // batch_size)
    total = per_epoch * config.optim.epochs
    if config.optim.max_steps is not None:
        total = min(total, config.optim.max_steps)
    amp = config.optim.amp and world.device.type == "cuda"

    metrics_file = out / "metrics.jsonl"
    writer = _tensorboard(out) if world.main else None
    bar = _progress(total, state.step, progress and world.main)
    crash_at = int(os.environ.get(CRASH_ENV, "-1"))
    started = time.perf_counter()
    model.train()
    if frozen:
        model.scene_encoder.eval()

    while state.step < total and not state.stopped:
        order = np.random.default_rng([config.seed, state.epoch]).permutation(
            len(train_data.clips))
        for b in range(state.next_batch, per_epoch):
            if state.step >= total:
                break
            chosen = order[b * batch_size:(b + 1) * batch_size]
            augments = draw_augments(np.random.default_rng([config.seed, state.epoch, b]),
                                     len(chosen), bins, config.data.shift_augment,
                                     config.data.paraphrases)
            mine = list(range(world.rank, len(chosen), world.size))
            batch = make_batch(train_data, [int(chosen[i]) for i in mine],
                               [augments[i] for i in mine], bins, model.representation,
                               texts, token_cache, world.device)
            torch.manual_seed(step_seed(config.seed, state.step, world.rank))
            with torch.autocast("cuda", dtype=torch.bfloat16, enabled=amp):
                terms = _loss(net, model, batch, config, markers)
            optimizer.zero_grad(set_to_none=True)
            terms["loss"].backward()
            factor = learning_rate_factor(config, state.step, total)
            for group, base in zip(optimizer.param_groups, base_lrs, strict=True):
                group["lr"] = base * factor
            if config.optim.grad_clip > 0:
                nn.utils.clip_grad_norm_(model.parameters(), config.optim.grad_clip)
            optimizer.step()
            state.step += 1
            state.next_batch = b + 1
            if bar is not None:
                bar.update(1)
                bar.set_postfix(loss=f"{terms['loss'].item():.3f}", epoch=state.epoch)
            if world.main and (state.step % config.data.log_every == 0 or state.step == 1):
                row = {"step": state.step, "epoch": state.epoch,
                       **{k: round(float(v.detach()), 6) for k, v in terms.items()},
                       "lr": optimizer.param_groups[0]["lr"],
                       "seconds": round(time.perf_counter() - started, 2)}
                _append(metrics_file, row, writer)
            if state.step % config.data.checkpoint_every == 0:
                _save_last(out, model, optimizer, config, text, state, data, world)
            if state.step == crash_at:
                os._exit(3)
        else:
            state.epoch += 1
            state.next_batch = 0
            if state.epoch % config.data.val_every == 0:
                _validate(out, model, val_data, val_tokens, texts, config, text, state, data,
                          markers, world, writer, metrics_file)
            _save_last(out, model, optimizer, config, text, state, data, world)

    if state.best_step < 0:  # stopped inside the first epoch: judge what we have
        _validate(out, model, val_data, val_tokens, texts, config, text, state, data,
                  markers, world, writer, metrics_file)
    _save_last(out, model, optimizer, config, text, state, data, world)
    equal = distributed.replicas_equal(model, world)
    if bar is not None:
        bar.close()
    if writer is not None:
        writer.close()
    distributed.shutdown(world)
    return {"steps": state.step, "epochs": state.epoch, "best_val": state.best_val,
            "best_step": state.best_step, "stopped": state.stopped or "budget",
            "seconds": round(time.perf_counter() - started, 2), "world_size": world.size,
            "rank": world.rank, "replicas_equal": equal}


def _loss(net: nn.Module, model: HumaniseCVAE, batch: Batch, config: TrainConfig,
          markers, sample_posterior: bool = True) -> dict[str, torch.Tensor]:
    out = net(batch.scene, batch.words, batch.word_mask, batch.betas,
              batch.motion, batch.mask, batch.target_id, batch.target_centre,
              sample_posterior=sample_posterior, action=batch.action)
    return cvae_loss(model, out, motion=batch.motion, mask=batch.mask,
                     betas=batch.betas, rest_pelvis=batch.rest_pelvis,
                     target_id=batch.target_id, target_centre=batch.target_centre,
                     action=batch.action, weights=config.loss, markers=markers)


@torch.no_grad()
def validation_loss(model: HumaniseCVAE, data: TrainingData, tokens: TokenCache | None,
                    texts: TextFeatureCache, config: TrainConfig, markers,
                    world: distributed.World) -> dict[str, float]:
    """Mean loss terms over the split (posterior mean, no augmentation, eval mode)."""
    was_training = model.training
    model.eval()
    sums: dict[str, float] = {}
    count = 0
    size = config.optim.batch_size
    starts = list(range(0, len(data.clips), size))
    for start in starts[world.rank::world.size]:
        chosen = list(range(start, min(start + size, len(data.clips))))
        batch = make_batch(data, chosen, [Augment()] * len(chosen), 1, model.representation,
                           texts, tokens, world.device)
        terms = _loss(model, model, batch, config, markers, sample_posterior=False)
        for k, v in terms.items():
            sums[k] = sums.get(k, 0.0) + float(v) * len(chosen)
        count += len(chosen)
    model.train(was_training)
    if config.model.scene.freeze:
        model.scene_encoder.eval()
    total = distributed.mean(float(count), world) * world.size
    return {k: distributed.mean(v, world) * world.size / max(total, 1) for k, v in
            sorted(sums.items())} if total else {}


def _validate(out, model, val_data, val_tokens, texts, config, text, state, data, markers,
              world, writer, metrics_file) -> None:
    if not val_data.clips:
        if world.main and state.best_step < 0:
            log.warning("the val split is empty: keeping the latest weights as the model")
        _save_model(out, model, config, text, state, data, world, {})
        return
    terms = validation_loss(model, val_data, val_tokens, texts, config, markers, world)
    loss = terms.get("loss", float("inf"))
    if world.main:
        _append(metrics_file, {"step": state.step, "epoch": state.epoch,
                               **{f"val_{k}": round(v, 6) for k, v in terms.items()}}, writer)
    if loss < state.best_val:
        state.best_val, state.best_step, state.bad_epochs = loss, state.step, 0
        _save_model(out, model, config, text, state, data, world, terms)
    else:
        state.bad_epochs += 1
        if config.optim.patience and state.bad_epochs >= config.optim.patience:
            state.stopped = f"early stop: no val improvement in {state.bad_epochs} epochs"


def _save_model(out, model, config, text, state, data, world, val_terms) -> None:
    if world.main:
        meta = _run_meta(config, text, state, "model", data)
        meta["val"] = val_terms
        checkpoint.save(out / "model", _model_tensors(model), meta)


def _save_last(out, model, optimizer, config, text, state, data, world) -> None:
    if not world.main:
        return
    tensors, groups = optimizer_state.optimizer_tensors(optimizer)
    meta = _run_meta(config, text, state, "resume", data)
    meta["param_groups"] = groups
    checkpoint.save(out / "last", {**_model_tensors(model), **tensors}, meta)


def _forget_after(path: Path, step: int) -> None:
    """Drop the metrics rows a killed run wrote after its last checkpoint (the resumed
    run writes them again)."""
    if path.is_file():
        rows = [line for line in path.read_text().splitlines()
                if line.strip() and json.loads(line)["step"] <= step]
        write_text_atomic(path, "".join(r + "\n" for r in rows))


def _append(path: Path, row: dict[str, Any], writer) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(row) + "\n")
    if writer is not None:
        for key, value in row.items():
            if key not in ("step", "epoch"):
                writer.add_scalar(key, value, row["step"])


def _tensorboard(out: Path):
    from torch.utils.tensorboard import SummaryWriter

    return SummaryWriter(str(out / "tb"))


def _progress(total: int, done: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=done, desc="train", unit="step", dynamic_ncols=True)
