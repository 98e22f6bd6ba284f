"""Continue from a pose (issue #21): the start state a generation begins at, and the
blend that makes its first frame that state exactly.

A model trained with ``start_state`` takes the first frame as a condition and so decodes a
motion that starts near it; what is left (a few centimetres, a few degrees) is taken out
by ``blend_into_start``: the first frame's offset in translation and in every joint's
rotation, faded out over ``BLEND_FRAMES`` with a raised cosine, so the first frame is the
start and the motion from half a second on is the decoder's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor

from humanise.errors import UserError
from humanise.geometry.rotations import axis_angle_to_matrix, matrix_to_axis_angle
from humanise.motion.types import Motion

BLEND_FRAMES = 15
"""Frames (at 30 fps: half a second) over which the start's offset fades out."""


@dataclass(frozen=True)
class StartState:
    """The body a generation begins at, per sample (or one for all): scene frame."""

    trans: Float[np.ndarray, "S 3"]
    global_orient: Float[np.ndarray, "S 3"]
    body_pose: Float[np.ndarray, "S 21 3"]
    betas: Float[np.ndarray, " B"]
    body_backend: str

    @classmethod
    def from_motions(cls, motions: list[Motion], frame: int = -1,
                     where: str | Path = "start") -> StartState:
        """Frame ``frame`` (negative: from the end; default the last) of each motion;
        ``where`` names the source in the one-line error of a frame out of range."""
        if not motions:
            raise UserError("holds no motion to start from", where)
        rows = []
        for motion in motions:
            if motion.num_frames == 0:
                raise UserError("a motion to start from has no frames", where)
            if not -motion.num_frames <= frame < motion.num_frames:
                raise UserError(f"frame {frame} is out of range: its motion has "
                                f"{motion.num_frames} frames (0 to {motion.num_frames - 1},"
                                " or -1 for the last)", where)
            rows.append((motion.trans[frame], motion.global_orient[frame],
                         motion.body_pose[frame]))
        first = motions[0]
        return cls(trans=np.stack([r[0] for r in rows]),
                   global_orient=np.stack([r[1] for r in rows]),
                   body_pose=np.stack([r[2] for r in rows]), betas=first.betas.copy(),
                   body_backend=first.body_backend)

    def __len__(self) -> int:
        return len(self.trans)

    def for_samples(self, k: int, where: str | Path = "start") -> StartState:
        """One row per sample: a single start for all k, or the k starts given."""
        if len(self) == k:
            return self
        if len(self) != 1:
            raise UserError(f"holds {len(self)} motions to start from, but {k} samples are "
                            "asked for (give one motion, or as many as samples)", where)
        return StartState(np.repeat(self.trans, k, 0), np.repeat(self.global_orient, k, 0),
                          np.repeat(self.body_pose, k, 0), self.betas, self.body_backend)

    def rotations(self, device: torch.device | str = "cpu") -> Float[Tensor, "S 22 3 3"]:
        """The 22 local rotation matrices (joint 0: global orientation)."""
        rotvec = np.concatenate([self.global_orient[:, None], self.body_pose], 1)
        return axis_angle_to_matrix(torch.as_tensor(rotvec, dtype=torch.float32,
                                                    device=device))


def parse_start_spec(spec: str) -> tuple[Path, int]:
    """``FILE[:FRAME]`` as (file, frame); the frame defaults to -1 (the last)."""
    path, sep, frame = spec.rpartition(":")
    if sep and path and frame.lstrip("-").isdigit():
        return Path(path), int(frame)
    return Path(spec), -1


def blend_into_start(trans: Float[Tensor, "K T 3"], rotations: Float[Tensor, "K T 22 3 3"],
                     start_trans: Float[Tensor, "K 3"],
                     start_rotations: Float[Tensor, "K 22 3 3"],
                     frames: int = BLEND_FRAMES) -> tuple[Tensor, Tensor]:
    """``trans`` and ``rotations`` with their first frame moved onto the start: each
    offset (translation; each joint's rotation, taken on the left) applied in full at
    frame 0 and faded out by a raised cosine over ``frames`` frames."""
    steps = torch.arange(trans.shape[1], dtype=trans.dtype, device=trans.device)
    weight = torch.where(steps < frames, 0.5 * (1 + torch.cos(torch.pi * steps / frames)),
                         torch.zeros_like(steps))
    shift = start_trans - trans[:, 0]
    moved = trans + weight[None, :, None] * shift[:, None]
    turn = matrix_to_axis_angle(start_rotations @ rotations[:, 0].transpose(-1, -2))
    partial = axis_angle_to_matrix(weight[None, :, None, None] * turn[:, None])
    return moved, partial @ rotations
