"""Named training presets, from ``tiny`` (seconds, for tests) to ``paper`` (the paper's
sizes, for GPUs), the ``grounded`` variant, every ablation of paper Table 2 and the
true-action (and -target) baselines of its Table A3 (``cpu-gt-action``, ...).

``get(name)`` returns a ``TrainConfig``; ``override(config, ["model.width=128", ...])``
applies ``--set key=value`` pairs (dotted paths into the config, values parsed as JSON
where they parse, else kept as strings).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Sequence
from typing import Any

from humanise.model.config import (
    ModelConfig,
    MotionConfig,
    SceneEncoderConfig,
    from_dict,
)
from humanise.model.run_config import DataConfig, OptimConfig, TrainConfig

replace = dataclasses.replace


def paper() -> TrainConfig:
    """Paper section 4 and appendix: 32,768 points, PT [2,3,4,6,3] -> 128 tokens x 512,
    width 512, z of 256, batch 24, Adam 1e-4, 150 epochs; its motion representation."""
    return TrainConfig(
        model=ModelConfig(motion=MotionConfig(representation="paper")),
        optim=OptimConfig(lr=1e-4, batch_size=24, epochs=150),
    )


def cpu() -> TrainConfig:
    """The embedded default's preset: trains on 2 CPU cores in under half an hour."""
    return TrainConfig(
        model=ModelConfig(
            width=256, heads=4, condition_width=256, latent=64, gru_hidden=128,
            decoder_layers=2, decoder_ff=512,
            dropout=0.0,  # 25k clips for a few epochs do not over-fit; dropout's masks
            # cost 15% of a CPU step
            scene=SceneEncoderConfig(num_points=4096, blocks=(1, 2, 2, 2),
                                     planes=(32, 64, 128, 256), strides=(1, 4, 4, 4),
                                     neighbours=(8, 16, 16, 16)),
            motion=MotionConfig(length_codes=True),
        ),
        optim=OptimConfig(lr=5e-4, batch_size=32, epochs=3, schedule="cosine", patience=0),
        data=DataConfig(yaw_bins=4),  # the token cache: 4 encodings per scene
    )


def tiny() -> TrainConfig:
    """Seconds on a CPU: for tests and smoke runs."""
    return TrainConfig(
        model=ModelConfig(
            width=32, heads=2, condition_width=32, latent=8, gru_hidden=16,
            decoder_layers=1, decoder_ff=64, dropout=0.0, local_points=32,
            scene=SceneEncoderConfig(num_points=256, blocks=(1, 1, 1), planes=(16, 24, 32),
                                     strides=(1, 4, 4), neighbours=(8, 8, 8)),
            motion=MotionConfig(max_frames=64, length_codes=True),
        ),
        optim=OptimConfig(lr=1e-3, batch_size=4, epochs=2, patience=0),
        data=DataConfig(log_every=1, checkpoint_every=5),
    )


def grounded() -> TrainConfig:
    """``cpu`` with the grounded decoder (beyond the paper)."""
    base = cpu()
    return replace(base, model=replace(base.model, grounded=True))


def objects() -> TrainConfig:
    """``cpu`` grounded on object instances (``humanise.model.object_grounder``), and
    able to continue from a given first frame (``start_state``): the shipped model."""
    base = cpu()
    return replace(base, model=replace(base.model, grounded=True, grounding="objects",
                                       start_state=True),
                   data=replace(base.data, paraphrases=2))


def objects_relations() -> TrainConfig:
    """``objects`` with the relation scorer, trained alone on the grounding terms from a
    trained ``objects`` run (``--set init=RUN``; ``humanise.train.stages``)."""
    base = objects()
    return replace(base, model=replace(base.model, relations=True), stage="grounding",
                   optim=replace(base.optim, lr=1e-3, batch_size=64, epochs=2,
                                 schedule="cosine", patience=0))


def _loss(base: Callable[[], TrainConfig], **weights: float) -> Callable[[], TrainConfig]:
    def make() -> TrainConfig:
        config = base()
        return replace(config, loss=replace(config.loss, **weights))
    make.__doc__ = f"{base.__name__} with loss weights {weights}"
    return make


def _model(base: Callable[[], TrainConfig], what: str, **fields: Any) -> Callable[[], TrainConfig]:
    def make() -> TrainConfig:
        config = base()
        return replace(config, model=replace(config.model, **fields))
    make.__doc__ = f"{base.__name__} {what}"
    return make


def _scene_kind(base: Callable[[], TrainConfig], kind: str) -> Callable[[], TrainConfig]:
    def make() -> TrainConfig:
        config = base()
        model = replace(config.model, scene=replace(config.model.scene, kind=kind))
        return replace(config, model=model)
    make.__doc__ = f"{base.__name__} with the {kind} scene encoder"
    return make


PRESETS: dict[str, Callable[[], TrainConfig]] = {"tiny": tiny, "cpu": cpu, "paper": paper,
                                                 "grounded": grounded, "objects": objects,
                                                 "objects-relations": objects_relations}
# Paper Table 2's ablations, on the cpu and paper sizes
for _name, _base in (("cpu", cpu), ("paper", paper)):
    PRESETS[f"{_name}-no-orientation-loss"] = _loss(_base, orientation=0.0)
    PRESETS[f"{_name}-no-action-loss"] = _model(_base, "without the action head",
                                                action_head=False)
    PRESETS[f"{_name}-no-aux-heads"] = _model(_base, "without the auxiliary heads",
                                              action_head=False, target_head=False)
    PRESETS[f"{_name}-concat-fusion"] = _model(_base, "with concatenation instead of "
                                               "self-attention", fusion="concat")
    PRESETS[f"{_name}-pointnet2"] = _scene_kind(_base, "pointnet2")
    # Paper Table A3's baselines: the condition also takes the true action (and target)
    PRESETS[f"{_name}-gt-action"] = _model(_base, "given the true action", given=("action",))
    PRESETS[f"{_name}-gt-action-target"] = _model(
        _base, "given the true action and target centre", given=("action", "target"))


def names() -> list[str]:
    return list(PRESETS)


def get(name: str) -> TrainConfig:
    """The named preset; ``KeyError`` names the known ones."""
    if name not in PRESETS:
        raise KeyError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[name]()


def override(config: TrainConfig, assignments: Sequence[str]) -> TrainConfig:
    """Apply ``key=value`` pairs (``model.scene.freeze=false``); ``ValueError`` names a bad
    key or value."""
    values = config.to_json()
    for assignment in assignments:
        key, sep, raw = assignment.partition("=")
        if not sep or not key:
            raise ValueError(f"--set {assignment!r}: expected key=value")
        node: Any = values
        parts = key.split(".")
        for part in parts[:-1]:
            if not isinstance(node, dict) or not isinstance(node.get(part), dict):
                raise ValueError(f"--set {key}: no such config section {part!r}")
            node = node[part]
        if parts[-1] not in node or isinstance(node[parts[-1]], dict):
            raise ValueError(f"--set {key}: no such config field")
        try:
            node[parts[-1]] = json.loads(raw)
        except json.JSONDecodeError:
            node[parts[-1]] = raw
    try:
        body = {k: v for k, v in values.items() if k not in ("format", "version")}
        return from_dict(TrainConfig, body)
    except (TypeError, ValueError) as err:
        raise ValueError(f"--set: {err}") from None
