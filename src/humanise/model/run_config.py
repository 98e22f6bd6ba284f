"""The training configuration: the model's config, the loss weights and the optimiser and
data settings, saved with a version field as ``RUN/config.json``."""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

from humanise.errors import UserError
from humanise.model.config import LossConfig, ModelConfig, as_dict, from_dict
from humanise.versioned import check_versioned, versioned

CONFIG_FORMAT = "humanise.train_config"
CONFIG_VERSION = 1


@dataclasses.dataclass(frozen=True)
class OptimConfig:
    lr: float = 1e-4
    """Adam learning rate."""
    weight_decay: float = 0.0
    """Adam weight decay."""
    batch_size: int = 24
    """Clips per step (over all processes)."""
    epochs: int = 150
    """Passes over the train split (``--epochs``); ``max_steps`` stops earlier."""
    max_steps: int | None = None
    """Stop after this many optimiser steps (``--max-steps``)."""
    schedule: Literal["constant", "cosine"] = "constant"
    """Learning rate over the run: constant, or a cosine decay to 0 at the last step."""
    grad_clip: float = 1.0
    """Clip the gradient norm to this (0: no clipping)."""
    patience: int = 10
    """Stop when the val loss has not improved for this many epochs (0: never)."""
    amp: bool = True
    """bf16 autocast on CUDA (ignored on the CPU)."""


@dataclasses.dataclass(frozen=True)
class DataConfig:
    yaw_augment: bool = True
    """Rotate scene and motion jointly by a random yaw about z."""
    yaw_bins: int = 8
    """Yaws are drawn from this many bins, so a frozen encoder's tokens can be cached per
    scene and bin."""
    shift_augment: float = 0.5
    """Shift scene and motion jointly by up to this many metres in x and y."""
    paraphrases: int = 0
    """Paraphrased variants of each clip's sentence (other verbs, label synonyms:
    ``humanise.synth.language.paraphrase``), drawn once per clip; each step uses the
    sentence or one of them."""
    val_every: int = 1
    """Evaluate on the val split every this many epochs."""
    log_every: int = 10
    """Write a metrics.jsonl line every this many steps."""
    checkpoint_every: int = 200
    """Save a resumable checkpoint every this many steps (and at every epoch end)."""


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    model: ModelConfig = dataclasses.field(default_factory=ModelConfig)
    loss: LossConfig = dataclasses.field(default_factory=LossConfig)
    optim: OptimConfig = dataclasses.field(default_factory=OptimConfig)
    data: DataConfig = dataclasses.field(default_factory=DataConfig)
    seed: int = 0
    """Seed of every random choice of the run (initialisation, order, augmentation)."""
    stage: Literal["all", "grounding"] = "all"
    """What trains: the whole model, or (``grounding``) the object grounder's relation
    scorer alone on the grounding terms, every other weight frozen as ``init`` has it
    (``humanise.train.stages``)."""
    init: str = ""
    """A run folder whose model's weights the run starts from (modules it lacks keep their
    initialisation); the grounding stage needs one."""
    device: Literal["cpu", "cuda"] = "cpu"
    """Where to train."""

    def to_json(self) -> dict[str, Any]:
        return versioned(CONFIG_FORMAT, CONFIG_VERSION, as_dict(self))

    @classmethod
    def from_json(cls, values: dict[str, Any]) -> TrainConfig:
        """Raises ``ValueError`` for another format or version, or unknown fields."""
        try:
            check_versioned(values, CONFIG_FORMAT, CONFIG_VERSION, "humanise training config")
        except UserError as err:
            raise ValueError(err.message) from None
        body = {k: v for k, v in values.items() if k not in ("format", "version")}
        return from_dict(cls, body)
