"""``train(data, out, config)``: the training loop of ``humanise train``.

Model selection and early stopping use the val split only. The data order of epoch ``e``
and the augmentation of each step come from (seed, epoch, step), and torch's random state
(dropout, the posterior sample) is re-seeded from (seed, step, rank) before every step, so a
run resumed from its last checkpoint continues exactly as an uninterrupted one (CPU).
"""

from __future__ import annotations

import dataclasses
import json
import logging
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
from humanise.model.training_steps import MetricsLog, TrainingSteps
from humanise.train import distributed, optimizer_state, stages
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


@dataclass
class TrainSummary:
    """What ``train`` returns (``humanise train`` prints it as JSON)."""

    steps: int
    epochs: int
    best_val: float
    best_step: int
    stopped: str
    """Why it stopped: ``budget`` (the steps or epochs ran out) or the early stop."""
    seconds: float
    world_size: int
    rank: int
    replicas_equal: bool
    """Whether every process ended with the same weights (always true for one)."""

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def step_seed(seed: int, step: int, rank: int) -> int:
    return (seed * 1_000_003 + step * 7_919 + rank) % (2**63)


def build_model(config: TrainConfig, text_width: int, device: torch.device) -> HumaniseCVAE:
    torch.manual_seed(config.seed)
    model = HumaniseCVAE(config.model, text_width).to(device)
    scene = config.model.scene
    if scene.pretrained:
        from humanise.train.pretrain_scene import load_pretrained

        model.scene_encoder.load_state_dict(load_pretrained(Path(scene.pretrained), scene))
    elif scene.freeze and not config.init:
        log.warning("the scene encoder is frozen but not pre-trained (humanise "
                    "pretrain-scene writes one; --set model.scene.pretrained=ENC)")
    if scene.freeze:
        model.scene_encoder.requires_grad_(False)
    if config.init:
        stages.start_from_init(model, config)
    stages.freeze_for_stage(model, config)
    return model


def _optimizer(model: HumaniseCVAE, config: TrainConfig) -> torch.optim.Optimizer:
    encoder = [p for p in model.scene_encoder.parameters() if p.requires_grad]
    ids = {id(p) for p in model.scene_encoder.parameters()}
    rest = [p for p in model.parameters() if id(p) not in ids and p.requires_grad]
    groups = [{"params": rest, "lr": config.optim.lr}]
    if encoder:
        groups.append({"params": encoder, "lr": config.optim.lr * config.model.scene.lr_scale})
    return torch.optim.Adam(groups, lr=config.optim.lr, weight_decay=config.optim.weight_decay)


def train(data: Path, out: Path, config: TrainConfig, *, resume: bool = False,
          progress: bool = True) -> TrainSummary:
    """Train (or resume) a run into ``out``; returns a summary."""
    data, out = Path(data), Path(out)
    world = distributed.setup(config.device)
    run = _Run.open(data, out, _run_config(out, config, resume), world, resume)
    config = run.config
    steps = TrainingSteps(run.optimizer, run.total_steps, schedule=config.optim.schedule,
                          done=run.state.step, grad_clip=config.optim.grad_clip,
                          clip_params=run.model.parameters(), desc="train",
                          progress=progress and world.main)
    started = time.perf_counter()
    run.model.train()
    if config.model.scene.freeze:
        run.model.scene_encoder.eval()
    while not steps.finished and not run.state.stopped:
        _epoch(run, steps, started)
    if run.state.best_step < 0:  # stopped inside the first epoch: judge what we have
        run.validate()
    run.save_last()
    equal = distributed.replicas_equal(run.model, world)
    steps.close()
    if run.metrics is not None:
        run.metrics.close()
    distributed.shutdown(world)
    state = run.state
    return TrainSummary(steps=state.step, epochs=state.epoch, best_val=state.best_val,
                        best_step=state.best_step, stopped=state.stopped or "budget",
                        seconds=round(time.perf_counter() - started, 2),
                        world_size=world.size, rank=world.rank, replicas_equal=equal)


def _run_config(out: Path, config: TrainConfig, resume: bool) -> TrainConfig:
    """The config to train with: the run's own when resuming."""
    return checkpoint.resumable_config(out, config, resume, TrainConfig.from_json)


def _epoch(run: _Run, steps: TrainingSteps, started: float) -> None:
    """The rest of the current epoch (or as much of it as the step budget allows), then
    the epoch's validation and checkpoint."""
    state, config = run.state, run.config
    order = np.random.default_rng([config.seed, state.epoch]).permutation(
        len(run.train_data.clips))
    crash_at = int(os.environ.get(CRASH_ENV, "-1"))
    for b in range(state.next_batch, run.per_epoch):
        if steps.finished:
            return
        terms = run.batch_loss(order, b)
        steps.take(terms["loss"], {"loss": f"{terms['loss'].item():.3f}",
                                   "epoch": state.epoch})
        state.step, state.next_batch = steps.done, b + 1
        if run.metrics is not None and (state.step % config.data.log_every == 0
                                        or state.step == 1):
            run.metrics.write({"step": state.step, "epoch": state.epoch,
                               **{k: round(float(v.detach()), 6) for k, v in terms.items()},
                               "lr": steps.lr,
                               "seconds": round(time.perf_counter() - started, 2)})
        if state.step % config.data.checkpoint_every == 0:
            run.save_last()
        if state.step == crash_at:
            os._exit(3)
    state.epoch += 1
    state.next_batch = 0
    if state.epoch % config.data.val_every == 0:
        run.validate()
    run.save_last()


@dataclass
class _Run:
    """One training run's data, model, optimiser, state and output folder."""

    data: Path
    out: Path
    config: TrainConfig
    world: distributed.World
    text: TextEncoder
    texts: TextFeatureCache
    train_data: TrainingData
    val_data: TrainingData
    model: HumaniseCVAE
    net: nn.Module
    optimizer: torch.optim.Optimizer
    state: State
    train_tokens: TokenCache | None
    val_tokens: TokenCache | None
    markers: Any
    metrics: MetricsLog | None

    @classmethod
    def open(cls, data: Path, out: Path, config: TrainConfig, world: distributed.World,
             resume: bool) -> _Run:
        if config.optim.batch_size < world.size:
            raise UserError(f"batch size {config.optim.batch_size} is smaller than the "
                            f"{world.size} processes")
        stages.check_stage(config, world.size)
        stages.check_init(config)
        torch.set_num_threads(max(1, torch.get_num_threads()))
        train_data = TrainingData.load(data, "train", config.model, config.seed,
                                       paraphrases=config.data.paraphrases)
        val_data = TrainingData.load(data, "val", config.model, config.seed)
        if not train_data.clips:
            raise UserError("the dataset's train split has no samples of the model's "
                            f"actions ({', '.join(config.model.actions)})", data)
        text = TextEncoder(config.model.text.model, config.model.text.max_tokens,
                           world.device)
        texts = TextFeatureCache(text)
        texts.add(train_data.texts + val_data.texts)
        model = build_model(config, text.width, world.device)
        optimizer = _optimizer(model, config)
        state = State()
        metrics = MetricsLog(out / "metrics.jsonl", out / "tb") if world.main else None
        if resume:
            tensors, meta = checkpoint.load(out / "last", kind="resume")
            model.load_state_dict({k[6:]: v for k, v in tensors.items()
                                   if k.startswith("model.")})
            optimizer_state.restore_optimizer(optimizer, tensors, meta["param_groups"])
            state = State(**meta["state"])
            if metrics is not None:
                metrics.forget_after(state.step)
        elif world.main:
            write_text_atomic(out / "config.json", json.dumps(config.to_json(), indent=1))
        distributed.barrier(world)
        # the grounding stage never runs the scene encoder: no tokens to cache
        frozen = config.model.scene.freeze and config.stage != "grounding"
        bins = _yaw_bins(config)
        net: nn.Module = model
        if world.size > 1:
            net = nn.parallel.DistributedDataParallel(
                model, device_ids=[world.device.index] if world.device.type == "cuda"
                else None)
        return cls(data, out, config, world, text, texts, train_data, val_data, model, net,
                   optimizer, state,
                   TokenCache(model.scene_encoder, train_data.scenes, bins, world.device)
                   if frozen else None,
                   TokenCache(model.scene_encoder, val_data.scenes, bins, world.device)
                   if frozen else None,
                   markers_function(model.representation, world.device,
                                    train_data.body_backend), metrics)

    @property
    def per_epoch(self) -> int:
        return max(1, len(self.train_data.clips) // self.config.optim.batch_size)

    @property
    def total_steps(self) -> int:
        optim = self.config.optim
        total = self.per_epoch * optim.epochs
        return total if optim.max_steps is None else min(total, optim.max_steps)

    def batch_loss(self, order: np.ndarray, b: int) -> dict[str, torch.Tensor]:
        """The loss terms of batch ``b`` of an epoch's ``order`` (this rank's share),
        augmented and seeded from (seed, epoch, batch) and (seed, step, rank)."""
        config, world, state = self.config, self.world, self.state
        size = config.optim.batch_size
        chosen = order[b * size:(b + 1) * size]
        augments = draw_augments(np.random.default_rng([config.seed, state.epoch, b]),
                                 len(chosen), _yaw_bins(config), config.data.shift_augment,
                                 config.data.paraphrases)
        mine = list(range(world.rank, len(chosen), world.size))
        batch = make_batch(self.train_data, [int(chosen[i]) for i in mine],
                           [augments[i] for i in mine], _yaw_bins(config),
                           self.model.representation, self.texts, self.train_tokens,
                           world.device)
        torch.manual_seed(step_seed(config.seed, state.step, world.rank))
        amp = config.optim.amp and world.device.type == "cuda"
        with torch.autocast("cuda", dtype=torch.bfloat16, enabled=amp):
            return _loss(self.net, self.model, batch, config, self.markers)

    def validate(self) -> None:
        """Score the val split; keep the weights when they are the best so far, and stop
        early after ``patience`` epochs without improvement."""
        state, config = self.state, self.config
        if not self.val_data.clips:
            if self.world.main and state.best_step < 0:
                log.warning("the val split is empty: keeping the latest weights as the model")
            self.save_model({})
            return
        terms = validation_loss(self.model, self.val_data, self.val_tokens, self.texts,
                                config, self.markers, self.world)
        loss = terms.get("loss", float("inf"))
        if self.metrics is not None:
            self.metrics.write({"step": state.step, "epoch": state.epoch,
                                **{f"val_{k}": round(v, 6) for k, v in terms.items()}})
        if loss < state.best_val:
            state.best_val, state.best_step, state.bad_epochs = loss, state.step, 0
            self.save_model(terms)
        else:
            state.bad_epochs += 1
            if config.optim.patience and state.bad_epochs >= config.optim.patience:
                state.stopped = f"early stop: no val improvement in {state.bad_epochs} epochs"

    def meta(self, kind: str) -> dict[str, Any]:
        """What a checkpoint's JSON says besides its tensors; ``body_backend`` (the
        dataset's body model) tells the generator which body to pose its motions on."""
        from humanise.data.format import read_manifest

        backend = read_manifest(self.data).get("config", {}).get("backend", "anny")
        return {"kind": kind, "config": self.config.to_json(),
                "state": self.state.as_dict(),
                "text_encoder": {"name": self.text.name, "width": self.text.width},
                "dataset": str(self.data), "body_backend": backend}

    def save_model(self, val_terms: dict[str, float]) -> None:
        if self.world.main:
            checkpoint.save(self.out / "model", _model_tensors(self.model),
                            {**self.meta("model"), "val": val_terms})

    def save_last(self) -> None:
        if not self.world.main:
            return
        tensors, groups = optimizer_state.optimizer_tensors(self.optimizer)
        checkpoint.save(self.out / "last", {**_model_tensors(self.model), **tensors},
                        {**self.meta("resume"), "param_groups": groups})


def _yaw_bins(config: TrainConfig) -> int:
    return config.data.yaw_bins if config.data.yaw_augment else 1


def _model_tensors(model: HumaniseCVAE) -> dict[str, torch.Tensor]:
    return {f"model.{k}": v for k, v in model.state_dict().items()}


def _loss(net: nn.Module, model: HumaniseCVAE, batch: Batch, config: TrainConfig,
          markers, sample_posterior: bool = True) -> dict[str, torch.Tensor]:
    if config.stage == "grounding":
        return stages.grounding_loss(model, batch, config)
    out = net(batch.scene, batch.words, batch.word_mask, batch.betas,
              batch.motion, batch.mask, batch.target_id, batch.target_centre,
              sample_posterior=sample_posterior, action=batch.action)
    return cvae_loss(model, out, motion=batch.motion, mask=batch.mask,
                     betas=batch.betas, rest_pelvis=batch.rest_pelvis,
                     target_id=batch.target_id, target_centre=batch.target_centre,
                     action=batch.action, weights=config.loss, markers=markers,
                     objects=batch.scene.objects, anchor_ids=batch.anchor_ids)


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
