"""The per-frame motion parameters the network reads and writes.

Both representations start with the pelvis position (3, metres, in the model frame):
the pelvis is ``trans + rest_pelvis(betas)``, so a rigid motion of the scene acts on it as
on any point (``trans`` would not: the body rotates about the rest pelvis).

- ``paper``: pelvis (3) + global orientation in 6D (6) + body pose in axis-angle (21 x 3).
- ``rot6d``: pelvis (3) + 6D for all 22 joints (22 x 6).

6D is Zhou et al. 2019 (the first two columns of the rotation matrix).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from jaxtyping import Float
from torch import Tensor

from humanise.body.skeleton import NUM_BODY_JOINTS, NUM_JOINTS
from humanise.geometry.rotations import (
    axis_angle_to_matrix,
    matrix_to_axis_angle,
    matrix_to_rotation_6d,
    rotation_6d_to_matrix,
)


@dataclass(frozen=True)
class Slices:
    pelvis: slice
    orientation: slice
    pose: slice


class MotionRepresentation:
    def __init__(self, kind: str) -> None:
        if kind not in ("paper", "rot6d"):
            raise ValueError(f"unknown motion representation {kind!r}")
        self.kind = kind
        pose_width = NUM_BODY_JOINTS * (3 if kind == "paper" else 6)
        self.dim = 3 + 6 + pose_width
        self.slices = Slices(slice(0, 3), slice(3, 9), slice(9, self.dim))

    def encode(self, pelvis: Float[Tensor, "B T 3"],
               rotations: Float[Tensor, "B T 22 3 3"]) -> Float[Tensor, "B T D"]:
        orient = matrix_to_rotation_6d(rotations[:, :, 0])
        if self.kind == "paper":
            pose = matrix_to_axis_angle(rotations[:, :, 1:]).flatten(2)
        else:
            pose = matrix_to_rotation_6d(rotations[:, :, 1:]).flatten(2)
        return torch.cat([pelvis, orient, pose], dim=-1)

    def decode(self, x: Float[Tensor, "B T D"]
               ) -> tuple[Float[Tensor, "B T 3"], Float[Tensor, "B T 22 3 3"]]:
        """Pelvis and the 22 local rotation matrices (joint 0: global orientation)."""
        batch, frames = x.shape[:2]
        orient = rotation_6d_to_matrix(x[..., self.slices.orientation])
        pose = x[..., self.slices.pose].reshape(batch, frames, NUM_BODY_JOINTS, -1)
        pose_matrices = (axis_angle_to_matrix(pose) if self.kind == "paper"
                         else rotation_6d_to_matrix(pose))
        rotations = torch.cat([orient[:, :, None], pose_matrices], dim=2)
        return x[..., self.slices.pelvis], rotations

    @staticmethod
    def axis_angle(rotations: Float[Tensor, "B T 22 3 3"]) -> Float[Tensor, "B T 22 3"]:
        return matrix_to_axis_angle(rotations)


def rotations_from_axis_angle(global_orient: Float[Tensor, "B T 3"],
                              body_pose: Float[Tensor, "B T 21 3"]
                              ) -> Float[Tensor, "B T 22 3 3"]:
    return axis_angle_to_matrix(torch.cat([global_orient[:, :, None], body_pose], dim=2))


assert NUM_JOINTS == NUM_BODY_JOINTS + 1
