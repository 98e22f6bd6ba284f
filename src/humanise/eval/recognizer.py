"""The evaluation's action recogniser: a small classifier of the four actions trained on a
dataset's motions, whose penultimate layer is the feature space of FID and Diversity.

Features (``motion_features``), one ``[FEATURE_FRAMES, FEATURE_CHANNELS]`` array per clip,
so that the recogniser sees the action and not the place:

1. the anny body's 67 markers and 22 joints are posed on every frame (``SequenceMarkers``,
   the clip's own shape);
2. canonical frame: z minus the floor height (height above the floor is kept); x, y minus the
   first frame's pelvis joint; then a rotation about z that turns the first frame's facing
   direction to +y. Facing is the horizontal part of ``(left_hip - right_hip) x up`` (the
   rest body faces -y with its left towards +x, so this is its front); where the hips are
   nearly vertical (a body on its side), the horizontal part of the global orientation's
   forward axis, and +y where that vanishes too;
3. resampling over the clip's phase to ``FEATURE_FRAMES`` frames: output frame ``k`` sits
   at frame ``k (T - 1) / (FEATURE_FRAMES - 1)`` of the clip, linearly interpolated, so
   clips of any length (2 frames or more) compare; their duration shows in the velocity;
4. per output frame: the 67 markers (x, y, z in metres, canonical frame; 201 channels) then
   the pelvis velocity (3 channels, m/s: the forward difference of the resampled pelvis,
   the last frame repeating the one before).

A rigid yaw rotation and horizontal shift of a clip leave its features unchanged (up to
float32 rounding of the body forward); so does any floor height given as ``floor_z``.

Network (``RecognizerNet``, 237k parameters at the defaults): per-channel standardisation
(train-split mean and std, stored with the weights), three 1D temporal convolutions of 128
channels at stride 2 (kernel 4, then 3 and 3: 60 -> 30 -> 15 -> 8 frames, GELU), mean and
max pooling over time, a linear layer to the ``embedding`` (128, the FID / diversity
feature: no activation) and a linear classifier over GELU(embedding) to one logit per
action it was trained on (``Recognizer.actions``, in the registry's order:
``humanise.synth.actions``).

Training (``train_recognizer``) uses the dataset's train split with a class-balanced
cross-entropy, AdamW, a cosine learning rate and a random turn of each clip's canonical
frame by up to +-30 degrees (``yaw_jitter_deg``), keeps the epoch with the best val accuracy
(ties: the lower val loss), and writes ``recognizer.safetensors`` + ``recognizer.json``
(``humanise.data.checkpoint``, kind ``recognizer``) into a run folder beside whatever is
there. Seeded and deterministic on the CPU for a given torch thread count.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor, nn

from humanise.errors import UserError
from humanise.model.training_steps import TrainingSteps
from humanise.motion.types import Motion

if TYPE_CHECKING:
    from humanise.body.markers import SequenceMarkers
    from humanise.body.types import BodyModel

log = logging.getLogger(__name__)

FEATURE_FRAMES = 60
"""Frames of a clip's features (resampled over the clip's phase)."""
FEATURE_VERSION = 1
"""Bumped when the feature definition changes: a recogniser of another version is refused."""
NUM_MARKERS = 67
FEATURE_CHANNELS = NUM_MARKERS * 3 + 3
"""Per frame: 67 markers (x, y, z) and the pelvis velocity."""
BODY_BACKEND = "anny"
STEM = "recognizer"
KIND = "recognizer"
FRAMES_PER_BATCH = 16384
"""Body frames posed in one batched forward (clips are grouped by length)."""


# ------------------------------------------------------------------------------- features
_POSED: dict[int, tuple[BodyModel, SequenceMarkers]] = {}


def _sequence_markers(model: BodyModel) -> SequenceMarkers:
    """One ``SequenceMarkers`` per body model (``body.load`` caches the models)."""
    from humanise.body.markers import SequenceMarkers

    cached = _POSED.get(id(model))
    if cached is None or cached[0] is not model:
        if len(_POSED) >= 4:
            _POSED.clear()
        cached = _POSED[id(model)] = (model, SequenceMarkers(model))
    return cached[1]


def _floors(floor_z: float | Sequence[float] | np.ndarray | None, count: int) -> np.ndarray:
    if floor_z is None:
        return np.zeros(count)
    values = np.asarray(floor_z, dtype=np.float64)
    if values.ndim == 0:
        values = np.full(count, float(values))
    if values.shape != (count,):
        raise ValueError(f"floor_z: expected a number or {count} numbers, got {values.shape}")
    return values


def _check_clip(motion: Motion, model: BodyModel, index: int) -> None:
    if motion.num_frames < 2:
        raise UserError(f"clip {index} has {motion.num_frames} frame(s); the recogniser "
                        "needs 2 or more")
    if motion.body_backend != model.backend:
        raise UserError(f"clip {index} is on the {motion.body_backend} body; the recogniser "
                        f"reads {model.backend} clips")
    if len(motion.betas) != model.num_betas:
        raise UserError(f"clip {index} has {len(motion.betas)} body shape parameters, the "
                        f"{model.backend} body takes {model.num_betas}")
    if not motion.is_finite():
        raise UserError(f"clip {index} has non-finite values")


def motion_features(
    motions: Sequence[Motion],
    floor_z: float | Sequence[float] | np.ndarray | None = None,
    *,
    model: BodyModel | None = None,
    frames_per_batch: int = FRAMES_PER_BATCH,
) -> Float[np.ndarray, "N F C"]:
    """The canonical features of the module doc, ``[N, FEATURE_FRAMES, FEATURE_CHANNELS]``
    float32, for clips of any lengths (2 frames or more) on the anny body. ``floor_z``: the
    floor height, one for all clips or one per clip (default 0)."""
    if model is None:
        from humanise import body

        model = body.load(BODY_BACKEND)
    floors = _floors(floor_z, len(motions))
    for i, motion in enumerate(motions):
        _check_clip(motion, model, i)
    out = np.empty((len(motions), FEATURE_FRAMES, FEATURE_CHANNELS), np.float32)
    posed = _sequence_markers(model)
    order = sorted(range(len(motions)), key=lambda i: motions[i].num_frames)
    chunk: list[int] = []
    with torch.no_grad():
        for i in order:
            if chunk and (len(chunk) + 1) * motions[i].num_frames > frames_per_batch:
                out[chunk] = _chunk_features([motions[k] for k in chunk], floors[chunk],
                                             model, posed)
                chunk = []
            chunk.append(i)
        if chunk:
            out[chunk] = _chunk_features([motions[k] for k in chunk], floors[chunk], model,
                                         posed)
    return out


def _padded(arrays: list[np.ndarray], frames: int) -> np.ndarray:
    """Clips' per-frame arrays stacked ``[B, frames, ...]``, each padded with its last frame."""
    return np.stack([np.concatenate([a, np.repeat(a[-1:], frames - len(a), axis=0)])
                     for a in arrays])


def _chunk_features(motions: list[Motion], floors: np.ndarray, model: BodyModel,
                    posed: SequenceMarkers) -> np.ndarray:
    from humanise.body.skeleton import FORWARD_AXIS, joint_index
    from humanise.geometry.rotations import axis_angle_to_matrix

    lengths = np.array([m.num_frames for m in motions])
    frames = int(lengths.max())

    def tensor(arrays: list[np.ndarray]) -> Tensor:
        return torch.as_tensor(_padded(arrays, frames), dtype=model.dtype, device=model.device)

    orient = tensor([m.global_orient for m in motions])
    betas = torch.as_tensor(np.stack([m.betas for m in motions]), dtype=model.dtype,
                            device=model.device)
    markers, joints = posed.from_axis_angle(posed.prepare(betas),
                                            tensor([m.trans for m in motions]), orient,
                                            tensor([m.body_pose for m in motions]))
    markers, joints = markers.double(), joints.double()
    batch = len(motions)

    # canonical frame from the first frame: pelvis at x = y = 0, floor at z = 0, facing +y
    hips = joints[:, 0, joint_index("left_hip")] - joints[:, 0, joint_index("right_hip")]
    facing = torch.stack([hips[:, 1], -hips[:, 0]], dim=1)  # (hips x up), horizontal
    forward = axis_angle_to_matrix(orient[:, 0].double()) @ torch.tensor(
        FORWARD_AXIS, dtype=torch.float64, device=orient.device)
    weak = facing.norm(dim=1) < 1e-3 * hips.norm(dim=1).clamp_min(1e-9)
    facing = torch.where(weak[:, None], forward[:, :2], facing)
    heading = torch.atan2(facing[:, 1], facing[:, 0])
    heading = torch.where(facing.norm(dim=1) < 1e-9, torch.full_like(heading, math.pi / 2),
                          heading)
    angle = math.pi / 2 - heading
    cos, sin = torch.cos(angle), torch.sin(angle)
    rotation = torch.zeros((batch, 3, 3), dtype=torch.float64, device=markers.device)
    rotation[:, 0, 0], rotation[:, 0, 1] = cos, -sin
    rotation[:, 1, 0], rotation[:, 1, 1] = sin, cos
    rotation[:, 2, 2] = 1.0
    origin = joints[:, 0, 0].clone()
    origin[:, 2] = torch.as_tensor(floors, dtype=torch.float64, device=markers.device)
    points = torch.cat([markers, joints[:, :, :1]], dim=2) - origin[:, None, None]
    points = points @ rotation[:, None].transpose(-1, -2)  # [B, T, M + 1, 3]

    # resampled over the clip's phase, linearly
    last = torch.as_tensor(lengths - 1, dtype=torch.float64, device=markers.device)
    phase = torch.linspace(0.0, 1.0, FEATURE_FRAMES, dtype=torch.float64,
                           device=markers.device)
    where = phase[None] * last[:, None]  # [B, F]
    below = torch.minimum(where.floor(), (last - 1)[:, None]).long()
    weight = (where - below)[:, :, None, None]
    index = below[:, :, None, None].expand(-1, -1, points.shape[2], 3)
    resampled = ((1 - weight) * points.gather(1, index)
                 + weight * points.gather(1, index + 1))  # [B, F, M + 1, 3]

    fps = torch.as_tensor([m.fps for m in motions], dtype=torch.float64,
                          device=markers.device)
    step = last / fps / (FEATURE_FRAMES - 1)  # seconds between resampled frames
    pelvis = resampled[:, :, -1]
    velocity = (pelvis[:, 1:] - pelvis[:, :-1]) / step[:, None, None]
    velocity = torch.cat([velocity, velocity[:, -1:]], dim=1)
    features = torch.cat([resampled[:, :, :-1].reshape(batch, FEATURE_FRAMES, -1), velocity],
                         dim=2)
    return features.float().cpu().numpy()


def feature_settings() -> dict[str, Any]:
    """The feature definition saved with a recogniser (checked when it is loaded)."""
    return {"version": FEATURE_VERSION, "frames": FEATURE_FRAMES,
            "channels": FEATURE_CHANNELS, "markers": NUM_MARKERS,
            "body_backend": BODY_BACKEND,
            "definition": "canonical first frame (pelvis at x=y=0, floor z=0, facing +y), "
                          "phase-resampled; per frame 67 markers xyz (m) + pelvis velocity "
                          "(m/s)"}


# ------------------------------------------------------------------------------- network
@dataclasses.dataclass(frozen=True)
class RecognizerConfig:
    """The recogniser's network and training settings (saved in ``recognizer.json``)."""

    channels: int = 128
    """Channels of the temporal convolutions."""
    embedding: int = 128
    """Size of the embedding: the feature of FID, Diversity and MultiModality."""
    dropout: float = 0.2
    """Dropout before the classifier, in training."""
    lr: float = 2e-3
    """Peak learning rate of AdamW (cosine decay to 0 over the run)."""
    weight_decay: float = 1e-2
    """AdamW's decoupled weight decay."""
    batch_size: int = 128
    """Clips per optimiser step."""
    epochs: int = 8
    """Passes over the train split."""
    yaw_jitter_deg: float = 30.0
    """Training augmentation: each clip's canonical frame turned about z by a uniform
    angle in +-this (the first frame's facing is a noisy cue of where a motion goes)."""

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RecognizerConfig:
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"unknown recogniser settings: {', '.join(sorted(unknown))}")
        return cls(**data)


class RecognizerNet(nn.Module):
    """``[B, F, C]`` features to the ``[B, E]`` embedding and ``[B, A]`` logits over
    ``actions`` actions (see the module doc)."""

    feature_mean: Tensor
    feature_std: Tensor
    embedding_mean: Tensor
    embedding_std: Tensor

    def __init__(self, config: RecognizerConfig, actions: int) -> None:
        super().__init__()
        width = config.channels
        self.register_buffer("feature_mean", torch.zeros(FEATURE_CHANNELS))
        self.register_buffer("feature_std", torch.ones(FEATURE_CHANNELS))
        # the train split's embedding statistics: ``Recognition.embeddings`` are
        # standardised by them, so FID and diversity come in units of the data's spread
        self.register_buffer("embedding_mean", torch.zeros(config.embedding))
        self.register_buffer("embedding_std", torch.ones(config.embedding))
        self.convs = nn.Sequential(
            nn.Conv1d(FEATURE_CHANNELS, width, 4, stride=2, padding=1), nn.GELU(),  # 30
            nn.Conv1d(width, width, 3, stride=2, padding=1), nn.GELU(),  # 15 frames
            nn.Conv1d(width, width, 3, stride=2, padding=1), nn.GELU())  # 8 frames
        self.embed = nn.Linear(2 * width, config.embedding)
        self.dropout = nn.Dropout(config.dropout)
        self.classify = nn.Linear(config.embedding, actions)

    def forward(self, x: Float[Tensor, "B F C"]
                ) -> tuple[Float[Tensor, "B E"], Float[Tensor, "B A"]]:
        x = (x - self.feature_mean) / self.feature_std
        h = self.convs(x.transpose(1, 2))
        embedding = self.embed(torch.cat([h.mean(-1), h.amax(-1)], dim=1))
        logits = self.classify(self.dropout(nn.functional.gelu(embedding)))
        return embedding, logits


@dataclasses.dataclass(frozen=True)
class Recognition:
    """What the recogniser makes of ``N`` clips."""

    embeddings: Float[np.ndarray, "N E"]
    """The penultimate layer (float64), standardised per dimension by the train split's
    mean and spread: the feature of FID and Diversity."""
    probabilities: Float[np.ndarray, "N A"]
    """Softmax over the actions, in the order of ``actions``."""
    labels: list[str]
    """The most probable action of each clip."""
    actions: tuple[str, ...]


class Recognizer:
    """A trained recogniser: ``Recognizer.load(RUN)``, then ``embed`` / ``predict``."""

    def __init__(self, net: nn.Module, meta: dict[str, Any]) -> None:
        self.net = net.eval()
        self.meta = meta
        self.actions: tuple[str, ...] = tuple(meta["actions"])

    @property
    def config(self) -> RecognizerConfig:
        return RecognizerConfig.from_dict(self.meta["config"])

    @classmethod
    def load(cls, path: str | Path) -> Recognizer:
        """The recogniser in a run folder (``RUN/recognizer.*``) or at a stem / file path."""
        from humanise.data.checkpoint import load

        path = Path(path)
        if path.is_dir():
            stem = path / STEM
            if not stem.with_suffix(".json").is_file():
                raise UserError(f"{path} has no recogniser: run humanise train-recognizer "
                                f"--data DIR --out {path}")
        else:
            stem = path.with_suffix("") if path.suffix in (".json", ".safetensors") else path
            if not stem.with_suffix(".json").is_file():
                raise UserError("no recogniser here (missing JSON); run humanise "
                                "train-recognizer --data DIR --out RUN", stem.with_suffix(".json"))
        tensors, meta = load(stem, kind=KIND)
        meta_path = stem.with_suffix(".json")
        features = meta.get("features")
        features = features if isinstance(features, dict) else {}
        if (features.get("version"), features.get("frames")) != (FEATURE_VERSION, FEATURE_FRAMES):
            raise UserError(f"a recogniser of feature version {features.get('version')!r}; "
                            f"this humanise computes version {FEATURE_VERSION}: train it "
                            "again", meta_path)
        actions = meta.get("actions")
        if (not isinstance(actions, list) or not actions
                or not all(isinstance(a, str) for a in actions)):
            raise UserError(f"the recogniser's actions {actions!r} are not a list of names",
                            meta_path)
        try:
            net = RecognizerNet(RecognizerConfig.from_dict(meta["config"]), len(actions))
            defaults = {k: v for k, v in net.state_dict().items() if k.startswith("embedding_")}
            net.load_state_dict({**defaults, **tensors}, strict=True)  # older: unscaled
        except (KeyError, TypeError, ValueError, RuntimeError) as err:
            message = " ".join(str(err).split())[:200]
            raise UserError(f"the recogniser's weights do not fit its config ({message})",
                            meta_path) from None
        return cls(net, meta)

    def tensors(self) -> dict[str, Tensor]:
        return dict(self.net.state_dict())

    def save(self, out_dir: str | Path) -> Path:
        """Write ``out_dir/recognizer.safetensors`` + ``.json`` (atomically; nothing else in
        ``out_dir`` is touched). Returns the JSON's path."""
        from humanise.data.checkpoint import save

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        meta = {k: v for k, v in self.meta.items()
                if k not in ("format", "version", "weights_crc32")}  # save() writes these
        save(out / STEM, self.tensors(), {**meta, "kind": KIND})
        return (out / STEM).with_suffix(".json")

    def recognize_features(self, features: Float[np.ndarray, "N F C"],
                           batch_size: int = 1024) -> Recognition:
        embeddings, probabilities = [], []
        with torch.no_grad():
            for start in range(0, len(features), batch_size):
                x = torch.as_tensor(features[start:start + batch_size], dtype=torch.float32)
                embedding, logits = self.net(x)
                embedding = (embedding - self.net.embedding_mean) / self.net.embedding_std
                embeddings.append(embedding.double().numpy())
                probabilities.append(torch.softmax(logits.double(), dim=1).numpy())
        size = self.config.embedding
        emb = np.concatenate(embeddings) if embeddings else np.zeros((0, size))
        prob = (np.concatenate(probabilities) if probabilities
                else np.zeros((0, len(self.actions))))
        labels = [self.actions[int(i)] for i in prob.argmax(1)] if len(prob) else []
        return Recognition(emb, prob, labels, self.actions)

    def recognize(self, motions: Sequence[Motion],
                  floor_z: float | Sequence[float] | np.ndarray | None = None) -> Recognition:
        """Embeddings, action probabilities and labels of clips (``floor_z``: the floor
        height, one for all or one per clip; default 0)."""
        return self.recognize_features(motion_features(motions, floor_z))

    def embed(self, motions: Sequence[Motion],
              floor_z: float | Sequence[float] | np.ndarray | None = None
              ) -> Float[np.ndarray, "N E"]:
        """The ``[N, 128]`` embeddings (FID / diversity features) of clips."""
        return self.recognize(motions, floor_z).embeddings

    def predict(self, motions: Sequence[Motion],
                floor_z: float | Sequence[float] | np.ndarray | None = None
                ) -> tuple[list[str], Float[np.ndarray, "N A"]]:
        """The most probable action of each clip and the ``[N, A]`` probabilities."""
        result = self.recognize(motions, floor_z)
        return result.labels, result.probabilities


# ------------------------------------------------------------------------------- training
def known_actions(labels: Sequence[str | None], where: str, path: Path | None
                  ) -> tuple[str, ...]:
    """The registered actions among ``labels``, in registry order; a one-line error for a
    label that is none of them."""
    from humanise.synth.actions import names

    registered, seen = names(), set(labels)
    unknown = sorted(str(a) for a in seen if a not in registered)
    if unknown:
        raise UserError(f"{where} has clips of unknown actions ({', '.join(unknown)}); "
                        f"the actions are {', '.join(registered)}", path)
    return tuple(a for a in registered if a in seen)


def _labels(labels: Sequence[str | None], actions: tuple[str, ...], where: str,
            path: Path | None) -> np.ndarray:
    """Indices into ``actions``; a one-line error for a label outside them."""
    index = {a: i for i, a in enumerate(actions)}
    unknown = sorted({str(a) for a in labels if a not in index})
    if unknown:
        raise UserError(f"{where} has clips of actions the train clips lack "
                        f"({', '.join(unknown)}); the recogniser learns "
                        f"{', '.join(actions)}", path)
    return np.array([index[str(a)] for a in labels], dtype=np.int64)


def _accuracy(net: nn.Module, x: Tensor, y: Tensor, actions: tuple[str, ...],
              batch_size: int = 1024) -> dict[str, Any]:
    net.eval()
    losses, predictions = [], []
    with torch.no_grad():
        for start in range(0, len(x), batch_size):
            _, logits = net(x[start:start + batch_size])
            target = y[start:start + batch_size]
            losses.append(torch.nn.functional.cross_entropy(logits, target, reduction="sum"))
            predictions.append(logits.argmax(1))
    if not len(x):
        return {"accuracy": None, "loss": None, "per_action": {}, "clips": 0}
    predicted = torch.cat(predictions)
    correct = predicted == y
    per_action = {a: round(float(correct[y == i].float().mean()), 4)
                  for i, a in enumerate(actions) if bool((y == i).any())}
    return {"accuracy": round(float(correct.float().mean()), 4),
            "loss": float(torch.stack(losses).sum()) / len(x),
            "per_action": per_action, "clips": len(x)}


def _turned(x: Float[Tensor, "B F C"], jitter_deg: float, generator: torch.Generator
            ) -> Float[Tensor, "B F C"]:
    """Features of clips whose canonical frames are turned about z by random angles in
    ``+-jitter_deg`` (markers and pelvis velocity are 68 xyz triples per frame)."""
    if jitter_deg <= 0:
        return x
    angle = (torch.rand(len(x), generator=generator) * 2 - 1) * math.radians(jitter_deg)
    cos, sin = torch.cos(angle)[:, None, None], torch.sin(angle)[:, None, None]
    xyz = x.reshape(len(x), x.shape[1], -1, 3)
    turned = torch.stack([cos * xyz[..., 0] - sin * xyz[..., 1],
                          sin * xyz[..., 0] + cos * xyz[..., 1], xyz[..., 2]], dim=-1)
    return turned.reshape(x.shape)


def fit(
    train_features: Float[np.ndarray, "N F C"],
    train_labels: np.ndarray,
    val_features: Float[np.ndarray, "V F C"] | None = None,
    val_labels: np.ndarray | None = None,
    *,
    actions: tuple[str, ...],
    config: RecognizerConfig | None = None,
    seed: int = 0,
    progress: bool = False,
) -> Recognizer:
    """Train on features (``motion_features``) and action indices (into ``actions``);
    keep the epoch with the best val accuracy (ties: lower val loss; no val set: the last
    epoch). ``meta`` holds the config, seed, history and accuracies."""
    config = config or RecognizerConfig()
    if not len(train_features):
        raise ValueError("no train clips")
    x = torch.as_tensor(train_features, dtype=torch.float32)
    y = torch.as_tensor(train_labels, dtype=torch.int64)
    have_val = val_features is not None and val_labels is not None and len(val_features) > 0
    vx = torch.as_tensor(val_features if have_val else np.zeros((0, *x.shape[1:])),
                         dtype=torch.float32)
    vy = torch.as_tensor(val_labels if have_val else np.zeros(0), dtype=torch.int64)
    counts = torch.bincount(y, minlength=len(actions)).double()
    class_weight = torch.where(counts > 0, len(y) / (len(actions) * counts.clamp_min(1)),
                               torch.zeros_like(counts)).float()
    history: list[dict[str, Any]] = []
    started = time.perf_counter()
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        generator = torch.Generator().manual_seed(seed)
        net = _new_net(config, x, len(actions))
        optimizer = torch.optim.AdamW(net.parameters(), lr=config.lr,
                                      weight_decay=config.weight_decay)
        steps = TrainingSteps(optimizer, config.epochs * math.ceil(len(x) / config.batch_size),
                              schedule="cosine", desc="train-recognizer", progress=progress)
        best: tuple[tuple[float, float], int, dict[str, Tensor]] | None = None
        for epoch in range(1, config.epochs + 1):
            net.train()
            order = torch.randperm(len(x), generator=generator)
            total = 0.0
            for start in range(0, len(x), config.batch_size):
                batch = order[start:start + config.batch_size]
                _, logits = net(_turned(x[batch], config.yaw_jitter_deg, generator))
                loss = torch.nn.functional.cross_entropy(logits, y[batch], weight=class_weight)
                total += steps.take(loss) * len(batch)
            row: dict[str, Any] = {"epoch": epoch, "loss": total / len(x)}
            key = (float(epoch), 0.0)
            if have_val:
                val = _accuracy(net, vx, vy, actions)
                row.update(val_accuracy=val["accuracy"], val_loss=val["loss"])
                key = (float(val["accuracy"]), -float(val["loss"]))
                steps.bar.set_postfix(val_acc=val["accuracy"])
            history.append(row)
            if best is None or key > best[0]:
                best = (key, epoch, {k: v.clone() for k, v in net.state_dict().items()})
        steps.close()
    assert best is not None
    net.load_state_dict(best[2])
    set_embedding_scale(net, x)
    train_stats, val_stats = _accuracy(net, x, y, actions), _accuracy(net, vx, vy, actions)
    meta = {"kind": KIND, "config": dataclasses.asdict(config), "actions": list(actions),
            "features": feature_settings(), "seed": int(seed), "epochs": config.epochs,
            "best_epoch": best[1], "history": history,
            "train": {"accuracy": train_stats["accuracy"], "clips": len(x),
                      "per_action": train_stats["per_action"]},
            "val": {"accuracy": val_stats["accuracy"], "clips": len(vx),
                    "per_action": val_stats["per_action"]},
            "parameters": sum(p.numel() for p in net.parameters()),
            "fit_seconds": round(time.perf_counter() - started, 2)}
    return Recognizer(net, meta)


def _new_net(config: RecognizerConfig, features: Tensor, actions: int) -> RecognizerNet:
    """A fresh network whose input standardisation is that of ``features``."""
    net = RecognizerNet(config, actions)
    flat = features.reshape(-1, FEATURE_CHANNELS).double()
    net.feature_mean.copy_(flat.mean(0).float())
    net.feature_std.copy_(flat.std(0).clamp_min(1e-3).float())
    return net


@torch.no_grad()
def set_embedding_scale(net: RecognizerNet, features: Tensor, batch_size: int = 1024) -> None:
    """Store the mean and spread of ``net``'s embeddings of ``features`` (the train split)
    as the standardisation of ``Recognition.embeddings``."""
    was_training = net.training
    net.eval()
    raw = torch.cat([net(features[i:i + batch_size])[0].double()
                     for i in range(0, len(features), batch_size)])
    net.embedding_mean.copy_(raw.mean(0).float())
    net.embedding_std.copy_(raw.std(0).clamp_min(1e-6).float())
    net.train(was_training)


def fit_motions(motions: Sequence[Motion], actions: Sequence[str],
                floor_z: float | Sequence[float] | np.ndarray | None = None, *,
                val: tuple[Sequence[Motion], Sequence[str]] | None = None,
                config: RecognizerConfig | None = None, seed: int = 0,
                progress: bool = False) -> Recognizer:
    """``fit`` on clips (labelled by action names: it learns those of them) instead of
    features; ``val`` clips stand on the floor z = 0."""
    learned = known_actions(actions, "the train clips", None)
    train_x = motion_features(motions, floor_z)
    train_y = _labels(actions, learned, "the train clips", None)
    val_x = val_y = None
    if val is not None:
        val_x = motion_features(val[0])
        val_y = _labels(val[1], learned, "the val clips", None)
    return fit(train_x, train_y, val_x, val_y, actions=learned, config=config, seed=seed,
               progress=progress)


def _split_features(dataset: Any, indices: list[int], progress: bool, split: str,
                    chunk: int = 2048) -> np.ndarray:
    """The features of dataset records ``indices``, read ``chunk`` records at a time (a
    dataset's motions need not fit in memory at once)."""
    from tqdm import tqdm

    out = np.empty((len(indices), FEATURE_FRAMES, FEATURE_CHANNELS), np.float32)
    with tqdm(total=len(indices), desc=f"features ({split})", unit="clip",
              disable=not progress, dynamic_ncols=True) as bar:
        for start in range(0, len(indices), chunk):
            records = [dataset[i] for i in indices[start:start + chunk]]
            out[start:start + len(records)] = motion_features(
                [r.motion for r in records],
                [float(r.T_scene_motion[2, 3]) for r in records])
            bar.update(len(records))
    return out


def train_recognizer(
    data_root: str | Path,
    out_dir: str | Path,
    epochs: int | None = None,
    seed: int = 0,
    progress: bool = True,
    batch_size: int | None = None,
    config: RecognizerConfig | None = None,
) -> dict[str, Any]:
    """Train the recogniser on ``data_root``'s train split (model selection on val; the
    test split is only scored), save ``out_dir/recognizer.{safetensors,json}`` and return a
    summary (accuracies, seconds, paths). ``UserError`` for a train split that is empty or
    misses an action."""
    from humanise.data import open_dataset

    started = time.perf_counter()
    root = Path(data_root)
    config = config or RecognizerConfig()
    if epochs is not None:
        config = dataclasses.replace(config, epochs=int(epochs))
    if batch_size is not None:
        config = dataclasses.replace(config, batch_size=int(batch_size))
    if config.epochs < 1 or config.batch_size < 1:
        raise UserError(f"epochs and batch size must be positive, got {config.epochs} and "
                        f"{config.batch_size}")
    dataset = open_dataset(root)
    records = dataset.metadata()
    splits: dict[str, list[int]] = {"train": [], "val": [], "test": []}
    for i, record in enumerate(records):
        if record.split in splits:
            splits[record.split].append(i)
    if not splits["train"]:
        raise UserError("the dataset's train split is empty: no clips to train the "
                        "recogniser on", root)
    present = known_actions([r.action for r in records], "the dataset", root)
    learned = known_actions([records[i].action for i in splits["train"]], "the train split",
                            root)
    missing = [a for a in present if a not in learned]
    if missing:
        raise UserError(f"the dataset's train split has no {', '.join(missing)} clips; the "
                        f"recogniser needs every action the dataset has "
                        f"({', '.join(present)})", root)
    labels = {split: _labels([records[i].action for i in indices], learned,
                             f"the {split} split", root)
              for split, indices in splits.items()}
    features = {split: _split_features(dataset, indices, progress, split)
                for split, indices in splits.items()}
    feature_seconds = time.perf_counter() - started
    recognizer = fit(features["train"], labels["train"], features["val"], labels["val"],
                     actions=learned, config=config, seed=seed, progress=progress)
    test = _accuracy(recognizer.net, torch.as_tensor(features["test"]),
                     torch.as_tensor(labels["test"]), learned)
    recognizer.meta.update(
        dataset=str(root.resolve()),
        test={"accuracy": test["accuracy"], "clips": test["clips"],
              "per_action": test["per_action"]},
        feature_seconds=round(feature_seconds, 2))
    out = Path(out_dir)
    meta_path = recognizer.save(out)
    meta = recognizer.meta
    seconds = round(time.perf_counter() - started, 2)
    log.info("recogniser: val accuracy %s, test accuracy %s (%s s)",
             meta["val"]["accuracy"], meta["test"]["accuracy"], seconds)
    return {"recognizer": str(meta_path), "weights": str(meta_path.with_suffix(".safetensors")),
            "train_accuracy": meta["train"]["accuracy"],
            "val_accuracy": meta["val"]["accuracy"],
            "val_per_action": meta["val"]["per_action"],
            "test_accuracy": meta["test"]["accuracy"],
            "clips": {s: len(i) for s, i in splits.items()},
            "epochs": config.epochs, "best_epoch": meta["best_epoch"],
            "parameters": meta["parameters"], "seconds": seconds}


__all__ = ["FEATURE_CHANNELS", "FEATURE_FRAMES", "Recognition", "Recognizer",
           "RecognizerConfig", "RecognizerNet", "feature_settings", "fit", "fit_motions",
           "known_actions", "motion_features", "train_recognizer"]
