"""Scene-encoder pre-training on per-point NYU40 segmentation (``humanise pretrain-scene``).

The paper initialises its Point Transformer from a ScanNet segmentation model; this trains
one on a dataset's own scenes: the encoder of a ``SceneEncoderConfig`` plus the U-Net
``SegmentationHead``, cross-entropy over the labelled points (class 0, unlabelled, is
ignored), on the train split's scenes, each step seeing every scene of a batch re-sampled
(``sample_scene_points``, a seed per scene and epoch) and rotated by a seeded random yaw
about the vertical through its centre. The val split is evaluated after every epoch, on
points sampled once, unrotated.

Output folder ``OUT`` (the weights and their JSON written atomically, the JSON last):

- ``encoder.safetensors``: the encoder's state dict (float32 weights and BatchNorm
  statistics; the head is not kept);
- ``encoder.json``: ``{"format": "humanise.scene_encoder", "version": 1, "scene":
  as_dict(config), "metrics": {"epochs": [...], "steps": n}, "seed", "sha256" (of the
  safetensors file), "command" (when given)}``, written last;
- ``metrics.jsonl``: one line per step (``event: "step"``, with the step's learning
  rate) and per epoch (``event: "epoch"``), appended as they happen.

Metrics (labelled val points only): accuracy = correct / labelled points; IoU of class c =
TP / (TP + FP + FN); mIoU = the mean IoU over the classes present in the val ground truth.
A prediction is the arg-max over classes 1..40. ``load_pretrained`` reads the folder back
for the training loop, refusing an encoder of another architecture.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import time
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from jaxtyping import Float, Int
from torch import Tensor, nn

from humanise.errors import UserError
from humanise.io_utils import atomic_path, write_text_atomic
from humanise.model.config import SceneEncoderConfig, as_dict
from humanise.model.scene_encoder import build_scene_encoder, check_config
from humanise.model.scene_encoder.segmentation import NUM_CLASSES, SegmentationHead
from humanise.model.scene_points import ScenePoints, sample_scene_points
from humanise.model.training_steps import MetricsLog, TrainingSteps
from humanise.scene.types import Scene
from humanise.versioned import read_versioned

log = logging.getLogger(__name__)

FORMAT = "humanise.scene_encoder"
VERSION = 1
WEIGHTS_FILE = "encoder.safetensors"
META_FILE = "encoder.json"
METRICS_FILE = "metrics.jsonl"
ARCHITECTURE_FIELDS = ("kind", "num_points", "blocks", "planes", "strides", "neighbours",
                       "use_color")
"""The fields of a ``SceneEncoderConfig`` that fix the encoder's weights."""


class SceneSegmenter(nn.Module):
    """A scene encoder and its segmentation head: points to per-point class logits."""

    def __init__(self, cfg: SceneEncoderConfig, num_classes: int = NUM_CLASSES):
        super().__init__()
        self.encoder = build_scene_encoder(cfg)
        self.head = SegmentationHead(cfg, num_classes)

    def forward(self, xyz: Float[Tensor, "B N 3"], features: Float[Tensor, "B N C"]
                ) -> Float[Tensor, "B N K"]:
        return self.head(self.encoder(xyz, features).levels, xyz)


def segmentation_loss(logits: Float[Tensor, "B N K"], labels: Int[Tensor, "B N"]) -> Tensor:
    """Cross-entropy averaged over the labelled points (label > 0) of the whole batch; 0
    (with a gradient) when no point is labelled."""
    labelled = labels > 0
    if not bool(labelled.any()):
        return logits.sum() * 0.0
    return nn.functional.cross_entropy(logits[labelled], labels[labelled])


def predict(logits: Float[Tensor, "B N K"]) -> Int[Tensor, "B N"]:
    """The most likely labelled class (1..K-1) of each point."""
    return logits[..., 1:].argmax(dim=-1) + 1


def confusion_matrix(pred: Int[Tensor, "..."], labels: Int[Tensor, "..."],
                     num_classes: int = NUM_CLASSES) -> Int[Tensor, "K K"]:
    """``[K, K]`` counts of (true class, predicted class) over the labelled points."""
    labelled = labels > 0
    pairs = labels[labelled].long() * num_classes + pred[labelled].long()
    return torch.bincount(pairs.cpu(), minlength=num_classes ** 2).view(num_classes,
                                                                          num_classes)


def segmentation_scores(confusion: Int[Tensor, "K K"]) -> dict[str, float | None]:
    """``accuracy`` and ``miou`` (see the module docstring) of a confusion matrix; None
    where there is no labelled point."""
    conf = confusion.double()
    total = conf.sum()
    if total == 0:
        return {"accuracy": None, "miou": None}
    tp = conf.diag()
    present = conf.sum(dim=1) > 0
    union = conf.sum(dim=1) + conf.sum(dim=0) - tp
    iou = tp[present] / union[present]
    return {"accuracy": float(tp.sum() / total), "miou": float(iou.mean())}


def yaw_rotate(xyz: Float[np.ndarray, "N 3"], yaw: float) -> Float[np.ndarray, "N 3"]:
    """``xyz`` rotated by ``yaw`` about the vertical line through its x, y centroid."""
    c, s = math.cos(yaw), math.sin(yaw)
    centre = xyz[:, :2].mean(axis=0)
    xy = xyz[:, :2] - centre
    out = xyz.copy()
    out[:, 0] = c * xy[:, 0] - s * xy[:, 1] + centre[0]
    out[:, 1] = s * xy[:, 0] + c * xy[:, 1] + centre[1]
    return out


def item_rng(seed: int, scene_id: str, epoch: int | None) -> np.random.Generator:
    """The generator of one scene's sampling and yaw in one epoch (None: the fixed val
    sample), from (seed, scene id, epoch) alone."""
    entropy = [seed, zlib.crc32(scene_id.encode()), 0 if epoch is None else epoch + 1]
    return np.random.default_rng(np.random.SeedSequence(entropy))


def scene_batch(points: Sequence[ScenePoints], device: torch.device,
                yaws: Sequence[float] | None = None) -> dict[str, Tensor]:
    """Stack sampled scenes (of one size) into ``xyz [B, N, 3]``, ``features [B, N, C]``
    and ``labels [B, N]`` (NYU40), rotated by ``yaws`` when given."""
    xyz = ([p.xyz for p in points] if yaws is None else
           [yaw_rotate(p.xyz, yaw) for p, yaw in zip(points, yaws, strict=True)])
    return {
        "xyz": torch.as_tensor(np.stack(xyz), dtype=torch.float32, device=device),
        "features": torch.as_tensor(np.stack([p.features for p in points]), device=device),
        "labels": torch.as_tensor(np.stack([p.semantic for p in points]), device=device),
    }


def pretrain_scene(data: Path, out: Path, scene_cfg: SceneEncoderConfig, *, epochs: int = 20,
                   max_steps: int | None = None, lr: float = 1e-3, batch_size: int = 8,
                   seed: int = 0, device: str = "cpu", progress: bool = False,
                   command: str | None = None) -> dict[str, Any]:
    """Train ``scene_cfg``'s encoder on the segmentation of ``data``'s train scenes and
    write ``out`` (see the module docstring). ``epochs`` passes over the train scenes,
    stopping after ``max_steps`` optimiser steps when given; AdamW at ``lr`` with a cosine
    decay to zero; ``device`` is ``cpu``, ``cuda`` or ``auto``.

    Returns:
        A summary: the output folder, steps, epochs and the last epoch's metrics.

    Raises:
        UserError: ``data`` is not a dataset or has no train scene; CUDA is asked for but
            missing; ``out`` cannot be written.
    """
    from humanise.data import open_dataset

    check_config(scene_cfg)
    if epochs < 1 or batch_size < 1 or (max_steps is not None and max_steps < 1):
        raise ValueError("epochs, batch_size and max_steps must be positive")
    dev = resolve_device(device)
    data, out = Path(data), Path(out)
    dataset = open_dataset(data)
    splits = dataset.splits
    train_ids = sorted(s for s, split in splits.items() if split == "train")
    val_ids = sorted(s for s, split in splits.items() if split == "val")
    if not train_ids:
        raise UserError("the dataset has no scene in its train split", data)
    val_points = [sample_scene_points(dataset.scene(s), scene_cfg.num_points,
                                      _seed_of(item_rng(seed, s, None)), scene_cfg.use_color)
                  for s in val_ids]

    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        model = SceneSegmenter(scene_cfg).to(dev)
    budget = epochs * math.ceil(len(train_ids) / batch_size)
    steps = TrainingSteps(torch.optim.AdamW(model.parameters(), lr=lr),
                          budget if max_steps is None else min(max_steps, budget),
                          schedule="cosine", desc="pretrain-scene", progress=progress)
    metrics = MetricsLog(out / METRICS_FILE, fresh=True)
    epoch_metrics: list[dict[str, Any]] = []
    started = time.perf_counter()
    try:
        for epoch in range(epochs):
            losses = []
            model.train()
            order = np.random.default_rng([seed, epoch]).permutation(len(train_ids))
            for first in range(0, len(order), batch_size):
                if steps.finished:
                    break
                ids = [train_ids[i] for i in order[first:first + batch_size]]
                batch = _train_batch(dataset.scene, ids, scene_cfg, seed, epoch, dev)
                loss = segmentation_loss(model(batch["xyz"], batch["features"]),
                                         batch["labels"])
                losses.append(steps.take(loss, {"loss": f"{loss.item():.3f}"}))
                metrics.write({"event": "step", "step": steps.done, "epoch": epoch,
                               "loss": losses[-1], "lr": steps.lr})
            if not losses:
                break
            epoch_metrics.append(_end_epoch(model, val_points, batch_size, dev, epoch,
                                            steps.done, losses, metrics))
            if steps.finished:
                break
    finally:
        steps.close()

    digest = save_encoder(out, model.encoder)
    meta: dict[str, Any] = {"format": FORMAT, "version": VERSION, "scene": as_dict(scene_cfg),
                            "metrics": {"epochs": epoch_metrics, "steps": steps.done},
                            "seed": seed, "sha256": digest}
    if command is not None:
        meta["command"] = command
    write_text_atomic(out / META_FILE, json.dumps(meta, indent=2) + "\n")
    last = epoch_metrics[-1]
    return {"out": str(out), "steps": steps.done, "epochs": len(epoch_metrics),
            "train_loss": last["train_loss"], "val_accuracy": last["val_accuracy"],
            "val_miou": last["val_miou"], "seconds": round(time.perf_counter() - started, 2)}


def _end_epoch(model: SceneSegmenter, val_points: Sequence[ScenePoints], batch_size: int,
               device: torch.device, epoch: int, steps: int, losses: list[float],
               metrics: MetricsLog) -> dict[str, Any]:
    """The epoch's record: its mean train loss and the val scores, logged."""
    scores = evaluate(model, val_points, batch_size, device)
    record = {"epoch": epoch, "steps": steps, "train_loss": float(np.mean(losses)),
              "val_accuracy": scores["accuracy"], "val_miou": scores["miou"]}
    metrics.write({"event": "epoch", **record})
    log.info("pretrain-scene epoch %d: loss %.4f, val accuracy %s, val mIoU %s",
             epoch, record["train_loss"], _fmt(scores["accuracy"]), _fmt(scores["miou"]))
    return record


def _train_batch(load: Callable[[str], Scene], ids: list[str], cfg: SceneEncoderConfig,
                 seed: int, epoch: int, device: torch.device) -> dict[str, Tensor]:
    points, yaws = [], []
    for scene_id in ids:
        rng = item_rng(seed, scene_id, epoch)
        points.append(sample_scene_points(load(scene_id), cfg.num_points, _seed_of(rng),
                                          cfg.use_color))
        yaws.append(float(rng.uniform(0.0, 2.0 * math.pi)))
    return scene_batch(points, device, yaws)


@torch.no_grad()
def evaluate(model: SceneSegmenter, points: Sequence[ScenePoints], batch_size: int,
             device: torch.device) -> dict[str, float | None]:
    """Accuracy and mIoU of ``model`` (in eval mode) on sampled scenes."""
    model.eval()
    confusion = torch.zeros(NUM_CLASSES, NUM_CLASSES, dtype=torch.long)
    for first in range(0, len(points), batch_size):
        batch = scene_batch(points[first:first + batch_size], device)
        pred = predict(model(batch["xyz"], batch["features"]))
        confusion += confusion_matrix(pred, batch["labels"])
    return segmentation_scores(confusion)


def save_encoder(out: Path, encoder: nn.Module) -> str:
    """Write the encoder's state dict (floats as float32) to ``out/encoder.safetensors``
    atomically; returns the file's SHA-256."""
    from safetensors.torch import save_file

    state = {name: (value.detach().to("cpu", torch.float32) if value.is_floating_point()
                    else value.detach().cpu()).contiguous()
             for name, value in encoder.state_dict().items()}
    path = out / WEIGHTS_FILE
    with atomic_path(path) as tmp:
        # one metadata entry: safetensors writes several in a random order, and the file's
        # checksum (in encoder.json, and a cache key) must depend on the weights alone
        save_file(state, str(tmp), metadata={"format": f"{FORMAT}/{VERSION}"})
        digest = _sha256(tmp)
    return digest


def load_pretrained(path: Path, cfg: SceneEncoderConfig) -> dict[str, Tensor]:
    """The encoder state dict in the folder ``path`` written by ``pretrain_scene`` (or
    ``path`` its encoder.json or encoder.safetensors), for an encoder built from ``cfg``.

    Raises:
        UserError: a missing or unreadable file, another format or version, a stored
            architecture (``ARCHITECTURE_FIELDS``) other than ``cfg``'s, a checksum or
            tensor that does not match.
    """
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    folder = Path(path)
    if folder.is_file():
        folder = folder.parent
    meta_path, weights_path = folder / META_FILE, folder / WEIGHTS_FILE
    if not meta_path.is_file():
        raise UserError(f"no {META_FILE}: not a scene encoder written by humanise "
                        "pretrain-scene", folder)
    meta = read_versioned(meta_path, FORMAT, VERSION, "scene encoder description")
    stored = meta.get("scene")
    if not isinstance(stored, dict):
        raise UserError("no 'scene' config", meta_path)
    wanted = as_dict(cfg)
    mismatches = [f"{name} {json.dumps(stored.get(name))} (config: "
                  f"{json.dumps(wanted[name])})"
                  for name in ARCHITECTURE_FIELDS if stored.get(name) != wanted[name]]
    if mismatches:
        raise UserError("the pre-trained scene encoder does not fit the config: it has "
                        + ", ".join(mismatches), meta_path)
    if not weights_path.is_file():
        raise UserError("no such file (the weights beside encoder.json)", weights_path)
    if "sha256" in meta and _sha256(weights_path) != meta["sha256"]:
        raise UserError(f"checksum differs from the one in {META_FILE} (a damaged or "
                        "overwritten file)", weights_path)
    try:
        state = load_file(str(weights_path))
    except (SafetensorError, OSError, ValueError) as error:
        raise UserError(f"unreadable safetensors file ({error})", weights_path) from None
    expected = build_scene_encoder(cfg).state_dict()
    missing = sorted(set(expected) - set(state))
    extra = sorted(set(state) - set(expected))
    wrong = sorted(k for k in set(expected) & set(state) if state[k].shape != expected[k].shape)
    if missing or extra or wrong:
        problems = [f"{what} {', '.join(keys[:3])}{' ...' if len(keys) > 3 else ''}"
                    for what, keys in (("missing", missing), ("unexpected", extra),
                                       ("wrong shape of", wrong)) if keys]
        raise UserError("tensors do not fit the encoder: " + "; ".join(problems), weights_path)
    return state


def resolve_device(device: str) -> torch.device:
    """``cpu``, ``cuda`` (``UserError`` when CUDA is missing) or ``auto`` (CUDA if any)."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device == "cuda" and not torch.cuda.is_available():
        raise UserError("--device cuda: no CUDA device is available (use --device cpu)")
    if device not in ("cpu", "cuda"):
        raise UserError(f"--device {device}: expected cpu, cuda or auto")
    return torch.device(device)


def _seed_of(rng: np.random.Generator) -> int:
    return int(rng.integers(2**63 - 1))


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _fmt(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.4f}"
