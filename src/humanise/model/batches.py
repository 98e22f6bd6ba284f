"""Training data: a dataset split as clips in their scenes' model frames, and batches.

``TrainingData.load`` reads a split once (motions, targets, sentences, and each scene's
fixed sample of points); ``make_batch`` pads clips to the longest, applies the joint yaw
and shift of scene and motion, and gathers cached scene tokens and text features.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor

from humanise.data.dataset import Record
from humanise.errors import UserError
from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.geometry.transforms import rotation_about_z
from humanise.model.config import ModelConfig
from humanise.model.inputs import ModelScene
from humanise.model.network import SceneInput
from humanise.model.objects import ObjectTable, label_features, object_batch
from humanise.model.representation import MotionRepresentation
from humanise.model.text_encoder import TextFeatureCache
from humanise.synth.actions import spec


def scene_seed(seed: int, scene_id: str) -> int:
    """The seed of a scene's point sample: from the run's seed and the scene's id only."""
    return (seed * 1_000_003 + zlib.crc32(scene_id.encode())) % (2**32)


@dataclass
class Clip:
    scene: int
    sample_id: str
    text: str
    action: int
    pelvis: Float[np.ndarray, "T 3"]
    rotvec: Float[np.ndarray, "T 22 3"]
    betas: Float[np.ndarray, " S"]
    rest_pelvis: Float[np.ndarray, " 3"]
    target_id: int
    target_centre: Float[np.ndarray, " 3"]
    variants: tuple[str, ...] = ()
    """Paraphrases of ``text`` that training may use in its place."""
    anchor_ids: tuple[int, ...] = ()
    """Instance ids of the objects the sentence's relation names (none without one)."""

    def sentence(self, variant: int) -> str:
        """The sentence (0) or one of its paraphrases (1, 2, ...)."""
        return self.text if variant == 0 else self.variants[variant - 1]


@dataclass
class TrainingData:
    scenes: list[ModelScene]
    clips: list[Clip]
    objects: list[ObjectTable] | None = None
    body_backend: str = "anny"
    """The body model the dataset's motions are posed on (its manifest says)."""
    """Each scene's groundable objects (object-grounded models only)."""

    @property
    def texts(self) -> list[str]:
        """Every sentence a batch may use (paraphrases included)."""
        return [t for c in self.clips for t in (c.text, *c.variants)]

    @classmethod
    def load(cls, root: Path, split: str, config: ModelConfig, seed: int,
             body_backend: str | None = None, paraphrases: int = 0) -> TrainingData:
        from humanise import body
        from humanise.data import open_dataset

        dataset = open_dataset(root)
        if body_backend is None:
            body_backend = str(dataset.manifest.get("config", {}).get("backend", "anny"))
        wanted = [i for i, r in enumerate(dataset.metadata())
                  if r.split == split and r.action in config.actions]
        scenes: list[ModelScene] = []
        tables: list[ObjectTable] = []
        scene_index: dict[str, int] = {}
        records = [dataset[i] for i in wanted]
        model = body.load(body_backend)
        betas = np.stack([r.motion.betas for r in records]) if records else np.zeros((0, 6))
        if records and betas.shape[1] != config.num_betas:
            raise UserError(f"the dataset's bodies have {betas.shape[1]} shape parameters; "
                            f"the model takes {config.num_betas}", root)
        rest = _rest_pelvis(model, betas)
        clips = []
        for record, rest_pelvis in zip(records, rest, strict=True):
            sid = record.scene_id
            if sid not in scene_index:
                scene_index[sid] = len(scenes)
                scenes.append(ModelScene.from_scene(
                    dataset.scene(sid), config.scene.num_points, scene_seed(seed, sid),
                    config.scene.use_color))
                if grounds_objects(config):
                    tables.append(ObjectTable.from_scene(
                        dataset.scene(sid), scenes[-1].T_scene_model[:3, 3],
                        config.object_points, scene_seed(seed, sid), config.scene.use_color))
            model_scene = scenes[scene_index[sid]]
            motion = record.motion
            keep = spec(record.action).crop(motion.num_frames, config.motion.max_frames)
            scene = dataset.scene(sid)
            target = scene.object(record.target_object_id)
            clips.append(Clip(
                scene=scene_index[sid], sample_id=record.sample_id, text=record.text,
                action=config.actions.index(record.action),
                pelvis=model_scene.to_model(motion.trans[keep] + rest_pelvis).astype(np.float32),
                rotvec=np.concatenate([motion.global_orient[keep, None],
                                       motion.body_pose[keep]], 1).astype(np.float32),
                betas=motion.betas.astype(np.float32), rest_pelvis=rest_pelvis,
                target_id=int(record.target_object_id),
                target_centre=model_scene.to_model(target.center).astype(np.float32),
                variants=_variants(record, [o.label for o in scene.objects], seed,
                                   paraphrases),
                anchor_ids=tuple(int(a) for a in record.anchor_object_ids)))
        return cls(scenes, clips, tables if grounds_objects(config) else None, body_backend)


def grounds_objects(config: ModelConfig) -> bool:
    return config.grounded and config.grounding == "objects"


def _variants(record: Record, labels: list[str], seed: int, count: int
              ) -> tuple[str, ...]:
    """``count`` paraphrases of a record's sentence, seeded by the run and the sample."""
    if count <= 0:
        return ()
    from humanise.synth.language import paraphrase

    rng = np.random.default_rng([seed, zlib.crc32(record.sample_id.encode())])
    return tuple(paraphrase(record.text, record.action, labels, rng)
                 for _ in range(count))


def _rest_pelvis(model, betas: np.ndarray) -> np.ndarray:
    if len(betas) == 0:
        return np.zeros((0, 3), np.float32)
    unique, inverse = np.unique(betas, axis=0, return_inverse=True)
    with torch.no_grad():
        rest = model.rest_joints(torch.as_tensor(unique, dtype=model.dtype))[:, 0]
    return rest.cpu().numpy().astype(np.float32)[inverse.reshape(-1)]


@dataclass(frozen=True)
class Augment:
    """One clip's joint transform of scene and motion: yaw bin and x, y shift."""

    yaw_bin: int = 0
    shift: tuple[float, float] = (0.0, 0.0)
    variant: int = 0
    """Which sentence: 0 the clip's own, k its k-th paraphrase."""


def draw_augments(rng: np.random.Generator, count: int, yaw_bins: int,
                  max_shift: float, variants: int = 0) -> list[Augment]:
    bins = rng.integers(0, yaw_bins, count) if yaw_bins > 1 else np.zeros(count, int)
    shifts = rng.uniform(-max_shift, max_shift, (count, 2)) if max_shift > 0 else \
        np.zeros((count, 2))
    # drawn last, and only with paraphrases, so runs without them keep their streams
    chosen = rng.integers(0, variants + 1, count) if variants > 0 else np.zeros(count, int)
    return [Augment(int(b), (float(s[0]), float(s[1])), int(v))
            for b, s, v in zip(bins, shifts, chosen, strict=True)]


class TokenCache:
    """A frozen scene encoder's tokens per (scene, yaw bin), computed once. The encoder
    sees relative positions only, so a shift moves token positions and nothing else."""

    def __init__(self, encoder: torch.nn.Module, scenes: list[ModelScene], yaw_bins: int,
                 device: torch.device) -> None:
        self.encoder, self.scenes, self.yaw_bins, self.device = encoder, scenes, yaw_bins, device
        self._tokens: dict[tuple[int, int], tuple[Tensor, Tensor, Tensor]] = {}

    @torch.no_grad()
    def get(self, scene: int, yaw_bin: int) -> tuple[Tensor, Tensor, Tensor]:
        """The tokens of ``scene`` turned by ``yaw_bin``; the first request of a scene
        encodes all its bins in one batch."""
        if (scene, yaw_bin) not in self._tokens:
            views = [scene_tensors(self.scenes[scene], b, self.yaw_bins, self.device)
                     for b in range(self.yaw_bins)]
            self.encoder.eval()
            out = self.encoder(torch.stack([v[0] for v in views]),
                               torch.stack([v[1] for v in views]))
            for b in range(self.yaw_bins):
                self._tokens[(scene, b)] = (out.tokens[b], out.xyz[b], out.index[b])
        return self._tokens[(scene, yaw_bin)]


def bin_yaw(yaw_bin: int | np.ndarray, yaw_bins: int) -> float | np.ndarray:
    """The yaw (radians) of a yaw bin."""
    return 2 * np.pi * np.asarray(yaw_bin) / max(yaw_bins, 1)


def scene_tensors(scene: ModelScene, yaw_bin: int, yaw_bins: int,
                  device: torch.device) -> tuple[Tensor, Tensor]:
    rotation = rotation_about_z(bin_yaw(yaw_bin, yaw_bins))
    xyz = torch.as_tensor((scene.xyz @ rotation.T).astype(np.float32), device=device)
    return xyz, torch.as_tensor(scene.features, device=device)


@dataclass
class Batch:
    """Clips padded to one length, in their (augmented) scenes' model frames: the inputs of
    ``HumaniseCVAE.forward`` and the targets of ``cvae_loss``."""

    scene: SceneInput
    words: Float[Tensor, "B W E"]
    word_mask: Tensor
    """``[B, W]`` bool: real words (not padding)."""
    betas: Float[Tensor, "B S"]
    motion: Float[Tensor, "B T D"]
    """The motion representation (``MotionRepresentation.encode``)."""
    mask: Tensor
    """``[B, T]`` bool: real frames (not padding)."""
    rest_pelvis: Float[Tensor, "B 3"]
    target_id: Tensor
    """``[B]`` int64: the target's instance id."""
    target_centre: Float[Tensor, "B 3"]
    action: Tensor
    """``[B]`` int64: the action's index in ``ModelConfig.actions``."""
    anchor_ids: Tensor | None = None
    """``[B, A]`` int64: the instance ids of each sentence's anchors, -1 padded."""

    def __len__(self) -> int:
        return len(self.betas)


def make_batch(data: TrainingData, indices: list[int], augments: list[Augment],
               yaw_bins: int, representation: MotionRepresentation, texts: TextFeatureCache,
               tokens: TokenCache | None, device: torch.device) -> Batch:
    """The ``Batch`` of clips ``indices`` with each one's augmentation."""
    clips = [data.clips[i] for i in indices]
    frames = max(len(c.pelvis) for c in clips)
    batch = len(clips)
    pelvis = np.zeros((batch, frames, 3), np.float32)
    rotvec = np.zeros((batch, frames, 22, 3), np.float32)
    mask = np.zeros((batch, frames), bool)
    for i, clip in enumerate(clips):
        n = len(clip.pelvis)
        pelvis[i, :n], rotvec[i, :n], mask[i, :n] = clip.pelvis, clip.rotvec, True
        pelvis[i, n:], rotvec[i, n:] = clip.pelvis[-1], clip.rotvec[-1]  # padding: held
    R = torch.as_tensor(rotation_about_z(bin_yaw(np.array([a.yaw_bin for a in augments]),
                                                 yaw_bins)), dtype=torch.float32)
    shift = torch.zeros(batch, 3)
    shift[:, :2] = torch.as_tensor([a.shift for a in augments], dtype=torch.float32)

    rotations = axis_angle_to_matrix(torch.as_tensor(rotvec))
    rotations[:, :, 0] = R[:, None] @ rotations[:, :, 0]
    pelvis_t = torch.einsum("bij,btj->bti", R, torch.as_tensor(pelvis)) + shift[:, None]
    centre = torch.einsum("bij,bj->bi", R, torch.as_tensor(
        np.stack([c.target_centre for c in clips]))) + shift

    xyz, features, instance = [], [], []
    cached: list[tuple[Tensor, Tensor, Tensor]] = []
    for clip, aug, s in zip(clips, augments, shift, strict=True):
        scene = data.scenes[clip.scene]
        points, feats = scene_tensors(scene, aug.yaw_bin, yaw_bins, torch.device("cpu"))
        xyz.append(points + s)
        features.append(feats)
        instance.append(torch.as_tensor(scene.instance))
        if tokens is not None:
            tok, tok_xyz, tok_index = tokens.get(clip.scene, aug.yaw_bin)
            cached.append((tok, tok_xyz + s.to(tok_xyz.device), tok_index))
    scene_input = SceneInput(xyz=torch.stack(xyz).to(device),
                             features=torch.stack(features).to(device),
                             instance=torch.stack(instance).to(device))
    if data.objects is not None:
        tables = [data.objects[c.scene] for c in clips]
        labels = label_features(texts, {lab for t in tables for lab in t.labels})
        scene_input.objects = object_batch(
            tables, np.asarray(bin_yaw(np.array([a.yaw_bin for a in augments]), yaw_bins)),
            shift[:, :2].numpy(), labels).to(device)
    if cached:
        scene_input.tokens = torch.stack([c[0] for c in cached]).to(device)
        scene_input.token_xyz = torch.stack([c[1] for c in cached]).to(device)
        scene_input.token_index = torch.stack([c[2] for c in cached]).to(device)
    words, word_mask = texts.batch([c.sentence(a.variant) for c, a in zip(clips, augments,
                                                                          strict=True)])
    return Batch(
        scene=scene_input,
        words=words.to(device), word_mask=word_mask.to(device),
        betas=torch.as_tensor(np.stack([c.betas for c in clips])).to(device),
        motion=representation.encode(pelvis_t, rotations).to(device),
        mask=torch.as_tensor(mask).to(device),
        rest_pelvis=torch.as_tensor(np.stack([c.rest_pelvis for c in clips])).to(device),
        target_id=torch.as_tensor([c.target_id for c in clips]).to(device),
        target_centre=centre.to(device),
        action=torch.as_tensor([c.action for c in clips]).to(device),
        anchor_ids=_anchor_ids(clips).to(device),
    )


def _anchor_ids(clips: list[Clip]) -> Tensor:
    width = max(1, max(len(c.anchor_ids) for c in clips))
    ids = torch.full((len(clips), width), -1, dtype=torch.long)
    for i, clip in enumerate(clips):
        ids[i, :len(clip.anchor_ids)] = torch.as_tensor(clip.anchor_ids, dtype=torch.long)
    return ids
