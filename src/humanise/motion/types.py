"""The Motion type: a clip on the canonical 22-joint skeleton of ``humanise.body``.

Per frame ``trans [T,3]`` (metres), ``global_orient [T,3]`` and ``body_pose [T,21,3]``
(axis-angle, SMPL convention: see ``humanise.body.skeleton``); one shape ``betas [S]`` for
the clip, in the parameters of the body backend named by ``body_backend``. The posed pelvis
joint is ``rest_pelvis(betas) + trans``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from jaxtyping import Float
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import NUM_BODY_JOINTS
from humanise.errors import UserError

if TYPE_CHECKING:
    from humanise.body.types import BodyModel

DEFAULT_FPS = 30.0
# Frame rates a clip file may have (mocap runs at up to a few hundred fps); a rate outside
# is damage, and resampling it to 30 fps would make absurd frame counts.
MIN_FPS, MAX_FPS = 1.0, 1000.0
MAX_POSE_VALUE = 1e5  # translations (metres), rotations (radians), shapes: beyond is damage


@dataclasses.dataclass
class Motion:
    fps: float
    trans: Float[np.ndarray, "T 3"]
    global_orient: Float[np.ndarray, "T 3"]
    body_pose: Float[np.ndarray, "T 21 3"]
    betas: Float[np.ndarray, " S"]
    body_backend: str = "anny"
    action: str | None = None
    source: dict[str, Any] = dataclasses.field(default_factory=dict)
    """Provenance and generator settings (JSON-serialisable): file, frames kept, seed, style."""

    def __post_init__(self) -> None:
        self.trans = np.asarray(self.trans, dtype=np.float32)
        self.global_orient = np.asarray(self.global_orient, dtype=np.float32)
        self.body_pose = np.asarray(self.body_pose, dtype=np.float32)
        self.betas = np.asarray(self.betas, dtype=np.float32).reshape(-1)
        frames = self.trans.shape[0]
        if (self.trans.shape != (frames, 3) or self.global_orient.shape != (frames, 3)
                or self.body_pose.shape != (frames, NUM_BODY_JOINTS, 3)):
            raise ValueError(
                "Motion needs trans [T,3], global_orient [T,3], body_pose [T,21,3]; got "
                f"{self.trans.shape}, {self.global_orient.shape}, {self.body_pose.shape}")
        if not (math.isfinite(self.fps) and self.fps > 0):
            raise ValueError(f"fps must be positive and finite, got {self.fps}")

    @property
    def num_frames(self) -> int:
        return int(self.trans.shape[0])

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return (self.num_frames - 1) / self.fps

    def slice(self, start: int, stop: int) -> Motion:
        return dataclasses.replace(
            self, trans=self.trans[start:stop].copy(),
            global_orient=self.global_orient[start:stop].copy(),
            body_pose=self.body_pose[start:stop].copy(),
            source={**self.source, "frames": [int(start), int(stop)]})

    def transformed(self, T_new_old: Float[np.ndarray, "4 4"],
                    rest_pelvis: Float[np.ndarray, " 3"]) -> Motion:
        """The clip moved rigidly by ``T_new_old``; local poses are unchanged.

        ``rest_pelvis`` is the body's rest pelvis joint for ``betas`` (the rotation acts
        about the posed pelvis, so ``trans`` changes by more than the translation).
        """
        rotation = np.asarray(T_new_old[:3, :3], dtype=np.float64)
        offset = np.asarray(T_new_old[:3, 3], dtype=np.float64)
        rest_pelvis = np.asarray(rest_pelvis, dtype=np.float64)
        pelvis = self.trans.astype(np.float64) + rest_pelvis
        trans = pelvis @ rotation.T + offset - rest_pelvis
        orient = Rotation.from_matrix(rotation) * Rotation.from_rotvec(
            self.global_orient.astype(np.float64))
        return dataclasses.replace(self, trans=trans, global_orient=orient.as_rotvec(),
                                   body_pose=self.body_pose.copy())

    def is_finite(self) -> bool:
        return bool(np.isfinite(self.trans).all() and np.isfinite(self.global_orient).all()
                    and np.isfinite(self.body_pose).all() and np.isfinite(self.betas).all())


def check_fps(fps: float, what: str, path: str | Path | None) -> float:
    """``fps`` if it is a frame rate from ``MIN_FPS`` to ``MAX_FPS``, else ``UserError``."""
    if not MIN_FPS <= fps <= MAX_FPS:  # False for NaN too
        raise UserError(f"{what} {fps:g} is not a frame rate from {MIN_FPS:g} to "
                        f"{MAX_FPS:g} fps", path)
    return float(fps)


def check_body(motion: Motion, model: BodyModel, path: str | Path | None) -> None:
    """``UserError`` unless the clip's shape parameters fit ``model`` (a clip read from a
    file may carry another number of them)."""
    if len(motion.betas) != model.num_betas:
        raise UserError(f"the clip has {len(motion.betas)} body shape parameters, the "
                        f"{model.backend} body takes {model.num_betas}", path)
