"""What a training run starts from and what it trains (``TrainConfig.init`` and ``stage``).

``stage = "all"`` trains every weight (from ``init``'s when given). ``stage = "grounding"``
trains the object grounder's relation scorer (``humanise.model.relation_scorer``) alone, on
the grounding terms only, from a trained object-grounded model (``init``): the object tokens
that the decoder reads stay exactly as that model made them, so the motions it decodes for
an object are unchanged and only the choice of the object improves. A step then runs the
object grounder alone (no scene encoder, no decoder), a small fraction of a full step.

    humanise train --data data/big --preset objects --out runs/objects
    humanise train --data data/big --preset objects-relations --set init=runs/objects \\
        --out runs/relations
"""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path
from typing import Any

import torch

from humanise.errors import UserError
from humanise.model.batches import Batch
from humanise.model.config import as_dict
from humanise.model.losses import object_terms
from humanise.model.network import HumaniseCVAE
from humanise.model.run_config import TrainConfig

log = logging.getLogger(__name__)

STAGES = ("all", "grounding")
TRAINED_IN_GROUNDING = "object_grounder.relations."
"""The parameters the grounding stage trains (by name prefix)."""
NEW_FROM_INIT = (TRAINED_IN_GROUNDING, "start_proj.", "no_start")
"""Parameters a model may have that its init lacks (by name prefix): the relation scorer
and the start-state slot start as this model's initialisation."""


def check_stage(config: TrainConfig, world_size: int) -> None:
    """One ``UserError`` line for a stage the run cannot train."""
    if config.stage not in STAGES:
        raise UserError(f"stage = {config.stage!r}: expected one of {', '.join(STAGES)}")
    if config.stage != "grounding":
        return
    model = config.model
    if not (model.grounded and model.grounding == "objects" and model.relations):
        raise UserError("the grounding stage trains the relation scorer: it needs "
                        "model.grounded, model.grounding=objects and model.relations "
                        "(--preset objects-relations)")
    if not config.init:
        raise UserError("the grounding stage starts from a trained object-grounded model: "
                        "--set init=RUN")
    if world_size > 1:
        raise UserError("the grounding stage runs in one process (it takes minutes): "
                        "start it without torchrun")


def check_init(config: TrainConfig) -> None:
    """One ``UserError`` line when ``config.init`` is no model of this run's shape: its
    model config must be the run's but for ``relations``, where the scene encoder was
    pre-trained (the init's weights replace it), actions added after its own (a model
    taught more actions: ``start_from_init`` grows its action head), the decoder's time
    codes (``motion.length_codes``) and the start-state slot (``start_state``), which
    the same weights take."""
    if not config.init:
        return
    path = Path(config.init) / "model.json"
    try:
        meta = json.loads(path.read_text())
        init_model = TrainConfig.from_json(meta["config"]).model
    except FileNotFoundError:
        raise UserError("init: no trained model here (missing model.json)", path) from None
    except (OSError, KeyError, ValueError, TypeError) as err:
        raise UserError(f"init: cannot read its model config ({err})", path) from None
    mine = config.model
    if tuple(mine.actions[:len(init_model.actions)]) != tuple(init_model.actions):
        raise UserError(f"init: its actions {list(init_model.actions)} are not the first of "
                        f"this run's {list(mine.actions)}", path)
    if "action" in mine.given and len(mine.actions) != len(init_model.actions):
        raise UserError("init: a model given the true action cannot learn new actions",
                        path)
    init_model = dataclasses.replace(
        init_model, relations=mine.relations, actions=mine.actions,
        start_state=mine.start_state, start_dropout=mine.start_dropout,
        scene=dataclasses.replace(init_model.scene, pretrained=mine.scene.pretrained),
        motion=dataclasses.replace(init_model.motion, length_codes=mine.motion.length_codes))
    differ = _differing(as_dict(init_model), as_dict(mine))
    if differ:
        raise UserError(f"init: its model differs from this run's in {', '.join(differ)}",
                        path)


def start_from_init(model: HumaniseCVAE, config: TrainConfig) -> None:
    """Load ``config.init``'s model weights into ``model`` (``check_init`` passed): only
    those of ``NEW_FROM_INIT`` may be missing, and the action head's output for actions the
    init did not know starts as this model's initialisation."""
    from humanise.data import checkpoint

    run = Path(config.init)
    tensors, _ = checkpoint.load(run / "model", kind="model")
    state = {k[6:]: v for k, v in tensors.items() if k.startswith("model.")}
    state = grown_action_head(state, model.state_dict())
    missing, unexpected = model.load_state_dict(state, strict=False)
    foreign = [k for k in missing if not k.startswith(NEW_FROM_INIT)]
    if foreign or unexpected:
        raise UserError(f"init: its weights do not fit this model ({len(foreign)} missing, "
                        f"{len(unexpected)} unexpected)", run / "model.safetensors")
    log.info("started from %s (%d tensors; %d new)", run, len(state), len(missing))


def grown_action_head(state: dict[str, torch.Tensor], fresh: dict[str, torch.Tensor]
                      ) -> dict[str, torch.Tensor]:
    """``state`` with the action head's last layer grown to ``fresh``'s rows: the init's
    rows first (its actions), the new actions' rows as freshly initialised."""
    out = dict(state)
    for key, value in state.items():
        mine = fresh.get(key)
        if (key.startswith("action_head.") and mine is not None and mine.shape != value.shape
                and mine.shape[1:] == value.shape[1:] and mine.shape[0] > value.shape[0]):
            grown = mine.clone()
            grown[:value.shape[0]] = value
            out[key] = grown
    return out


def _differing(a: dict[str, Any], b: dict[str, Any], prefix: str = "") -> list[str]:
    names = []
    for key in sorted(set(a) | set(b)):
        x, y = a.get(key), b.get(key)
        if isinstance(x, dict) and isinstance(y, dict):
            names += _differing(x, y, f"{prefix}{key}.")
        elif x != y:
            names.append(f"model.{prefix}{key}")
    return names


def freeze_for_stage(model: HumaniseCVAE, config: TrainConfig) -> None:
    """In the grounding stage, every weight but the relation scorer's stops training."""
    if config.stage == "grounding":
        for name, parameter in model.named_parameters():
            parameter.requires_grad_(name.startswith(TRAINED_IN_GROUNDING))


def grounding_loss(model: HumaniseCVAE, batch: Batch, config: TrainConfig
                   ) -> dict[str, torch.Tensor]:
    """The grounding stage's loss: the object grounder's terms, weighted, and their sum
    under ``loss`` (rows whose scene has no objects count for nothing)."""
    grounding = model.ground_objects(batch.scene, batch.words, batch.word_mask)
    if grounding is None:
        return {"loss": torch.zeros((), requires_grad=True)}
    target = model.true_object(batch.scene, batch.target_id)
    terms = object_terms(grounding.logits, grounding.category_logits, grounding.anchor_logits,
                         target, batch.scene.objects, batch.anchor_ids)
    total = sum(getattr(config.loss, name) * value for name, value in terms.items())
    found = target >= 0
    right = (grounding.logits.argmax(-1) == target)[found].float()
    return {"loss": total, **terms,  # type: ignore[dict-item]
            "object_accuracy": right.mean() if len(right) else torch.zeros(())}
