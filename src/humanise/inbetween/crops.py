"""Training and test crops for the in-betweening: windows of synthesised clips, the first
frame the start, the last the end, in the start frame (``humanise.inbetween.frames``).

``ClipBank.open(dataset)`` reads a dataset's samples once (pelvis, rotations, body shape,
scene); ``batch`` draws random windows for training, ``fixed`` the seeded windows a test
set is judged on (one per clip, so the same cases for every model).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor
from tqdm import tqdm

from humanise.errors import UserError
from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.inbetween.frames import rotation_z, split_root
from humanise.inbetween.network import Request
from humanise.inbetween.scene_grid import CHANNELS, GRID, SceneRaster

if TYPE_CHECKING:
    from humanise.scene.types import Scene

MIN_WINDOW, MAX_WINDOW = 30, 90  # frames of a training window


@dataclass
class Clip:
    sample_id: str
    scene_id: str
    action: str
    target_id: int
    pelvis: Float[np.ndarray, "T 3"]
    """World pelvis joint per frame."""
    rotvec: Float[np.ndarray, "T 22 3"]
    """Global orientation and body pose (axis-angle)."""
    betas: Float[np.ndarray, " S"]
    rest_joints: Float[np.ndarray, "22 3"]

    @property
    def num_frames(self) -> int:
        return len(self.pelvis)


@dataclass
class Truth:
    """What a crop's true motion is, in its start frame, and where that frame is."""

    pelvis: Float[Tensor, "B T 3"]
    heading: Float[Tensor, "B T"]
    rotations: Float[Tensor, "B T 22 3 3"]
    """Root (heading taken out) and body rotations."""
    rest_joints: Float[Tensor, "B 22 3"]
    origin: Float[Tensor, "B 3"]
    """World position of the start frame's origin (floor under the start pelvis)."""
    yaw: Float[Tensor, " B"]
    """World heading of the start frame's x axis."""


class ClipBank:
    def __init__(self, clips: list[Clip], rasters: dict[str, SceneRaster],
                 dataset: Any = None) -> None:
        self.clips = clips
        self.rasters = rasters
        self.dataset = dataset
        self._measured: dict[str, tuple[Any, Any]] = {}

    def scene(self, scene_id: str) -> Scene:
        return self.dataset.scene(scene_id)

    def measured(self, scene_id: str) -> tuple[Any, Any]:
        """What the plausibility measures read of a room, built once: a k-d tree of its
        points off the floor and its floor map."""
        from scipy.spatial import cKDTree

        from humanise.scene.floor_map import FloorMap
        from humanise.scene.normalise import FLOOR

        if scene_id not in self._measured:
            scene = self.scene(scene_id)
            self._measured[scene_id] = (
                cKDTree(scene.points[scene.semantic_ids != FLOOR].astype(np.float64)),
                FloorMap.from_scene(scene))
        return self._measured[scene_id]

    @classmethod
    def open(cls, root: str | Path, splits: tuple[str, ...] | None = None,
             body_backend: str = "anny", progress: bool = True) -> ClipBank:
        """Every sample of the dataset ``root`` in ``splits`` (default: all)."""
        from humanise import body
        from humanise.data.dataset import open_dataset

        dataset = open_dataset(root)
        model = body.load(body_backend)
        chosen = [i for i, meta in enumerate(dataset.metadata())
                  if splits is None or meta.split in splits]
        if not chosen:
            raise UserError(f"holds no samples in the {'/'.join(splits or ())} split",
                            Path(root))
        rest: dict[bytes, np.ndarray] = {}
        clips, rasters = [], {}
        for i in tqdm(chosen, desc=f"reading {Path(root).name}", unit="clip",
                      disable=not progress):
            record = dataset[i]
            motion = record.motion
            key = motion.betas.tobytes()
            if key not in rest:
                with torch.no_grad():
                    rest[key] = model.rest_joints(torch.as_tensor(
                        motion.betas[None], dtype=model.dtype))[0].double().numpy()
            if record.scene_id not in rasters:
                rasters[record.scene_id] = SceneRaster.of(dataset.scene(record.scene_id))
            clips.append(Clip(record.sample_id, record.scene_id, record.action,
                              record.target_object_id,
                              (motion.trans + rest[key][0]).astype(np.float32),
                              np.concatenate([motion.global_orient[:, None],
                                              motion.body_pose], 1).astype(np.float32),
                              motion.betas, rest[key].astype(np.float32)))
        return cls(clips, rasters, dataset)

    def batch(self, rng: np.random.Generator, size: int, frames: int | None = None
              ) -> tuple[Request, Truth]:
        """``size`` random windows of ``frames`` (default: drawn from 30 to 90) frames."""
        if frames is None:
            frames = int(rng.integers(MIN_WINDOW, MAX_WINDOW + 1))
        long_enough = [i for i, c in enumerate(self.clips) if c.num_frames >= frames]
        if not long_enough:
            frames = min(c.num_frames for c in self.clips)
            long_enough = list(range(len(self.clips)))
        picks = rng.choice(long_enough, size=size)
        offsets = [int(rng.integers(0, self.clips[i].num_frames - frames + 1)) for i in picks]
        return self.crops(list(zip(picks.tolist(), offsets, strict=True)), frames)

    def fixed(self, frames: int, seed: int = 0) -> list[tuple[int, int]]:
        """One seeded window of ``frames`` frames per clip at least that long."""
        rng = np.random.default_rng(seed)
        return [(i, int(rng.integers(0, c.num_frames - frames + 1)))
                for i, c in enumerate(self.clips) if c.num_frames >= frames]

    def crops(self, items: list[tuple[int, int]], frames: int) -> tuple[Request, Truth]:
        """The windows ``(clip, first frame)`` of ``frames`` frames, as a batch."""
        clips = [self.clips[i] for i, _ in items]
        pelvis = torch.as_tensor(np.stack([c.pelvis[o:o + frames]
                                           for c, (_, o) in zip(clips, items, strict=True)]))
        rotvec = torch.as_tensor(np.stack([c.rotvec[o:o + frames]
                                           for c, (_, o) in zip(clips, items, strict=True)]))
        floor = torch.as_tensor([self.rasters[c.scene_id].floor_z for c in clips],
                                dtype=torch.float32)
        truth = to_start_frame(pelvis, axis_angle_to_matrix(rotvec), floor,
                               torch.as_tensor(np.stack([c.rest_joints for c in clips])))
        centre = grid_centre(truth.pelvis[:, 0], truth.pelvis[:, -1]).numpy()
        origin, yaw = truth.origin[:, :2].numpy(), truth.yaw.numpy()
        grids = np.empty((len(clips), CHANNELS, GRID, GRID), np.float32)
        for scene_id in {c.scene_id for c in clips}:  # one lookup per room
            rows = [b for b, c in enumerate(clips) if c.scene_id == scene_id]
            grids[rows] = self.rasters[scene_id].grids(origin[rows], yaw[rows], centre[rows])
        return request_of(truth, grids, frames), truth


def grid_centre(start: Tensor, end: Tensor) -> Tensor:
    """Where the height map is centred: halfway from the start pelvis to the end's."""
    return (start[..., :2] + end[..., :2]) / 2


def request_of(ends: Truth, grids: np.ndarray, frames: int) -> Request:
    """The request for the motion from the first to the last frame of ``ends`` (a crop's
    truth, or the two given bodies), ``grids`` its height maps (``grid_centre``)."""
    start, end = ends.pelvis[:, 0], ends.pelvis[:, -1]
    return Request(start, ends.rotations[:, 0], end, ends.heading[:, -1],
                   ends.rotations[:, -1], torch.as_tensor(grids), grid_centre(start, end),
                   frames)


def to_start_frame(pelvis: Float[Tensor, "B T 3"], rotations: Float[Tensor, "B T 22 3 3"],
                   floor_z: Float[Tensor, " B"], rest_joints: Float[Tensor, "B 22 3"]
                   ) -> Truth:
    """World pelvis and rotations (joint 0 global) -> the start frame's route and poses."""
    yaw0, _ = split_root(rotations[:, 0, 0])
    origin = torch.stack([pelvis[:, 0, 0], pelvis[:, 0, 1], floor_z], -1)
    turn = rotation_z(-yaw0)
    local_pelvis = ((pelvis - origin[:, None]) @ turn.transpose(-1, -2))
    root = turn[:, None] @ rotations[:, :, 0]
    heading, tilt = split_root(root)
    local = torch.cat([tilt[:, :, None], rotations[:, :, 1:]], 2)
    return Truth(local_pelvis, heading, local, rest_joints, origin, yaw0)


def to_world(pelvis: Float[Tensor, "B T 3"], heading: Float[Tensor, "B T"],
             rotations: Float[Tensor, "B T 22 3 3"], origin: Float[Tensor, "B 3"],
             yaw: Float[Tensor, " B"]) -> tuple[Tensor, Tensor]:
    """The start frame's route and poses back in the world: (pelvis, rotations with joint
    0 the global orientation)."""
    turn = rotation_z(yaw)
    world_pelvis = pelvis @ turn.transpose(-1, -2) + origin[:, None]
    root = turn[:, None] @ rotation_z(heading) @ rotations[:, :, 0]
    return world_pelvis, torch.cat([root[:, :, None], rotations[:, :, 1:]], 2)
