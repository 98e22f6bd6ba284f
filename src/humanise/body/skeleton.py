"""The canonical 22-joint body skeleton shared by every body backend.

The joints and their order are SMPL's body joints, so AMASS poses map onto it one to one.
``body_pose[:, j - 1]`` is the rotation of joint ``j`` (1..21) relative to its parent, in
the parent's body-aligned axes; ``global_orient`` is the pelvis rotation in the world.
In the rest pose (all rotations zero) the body stands upright, z-up, facing -y, its left
side towards +x (the same canonical frame as anny and as SMPL-X rotated to z-up).
"""

from __future__ import annotations

from typing import Any

import numpy as np

JOINT_NAMES: tuple[str, ...] = (
    "pelvis",
    "left_hip",
    "right_hip",
    "spine1",
    "left_knee",
    "right_knee",
    "spine2",
    "left_ankle",
    "right_ankle",
    "spine3",
    "left_foot",
    "right_foot",
    "neck",
    "left_collar",
    "right_collar",
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
)

PARENTS: tuple[int, ...] = (
    -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19,
)

NUM_JOINTS = len(JOINT_NAMES)
NUM_BODY_JOINTS = NUM_JOINTS - 1  # the joints that body_pose rotates (all but the pelvis)

# y-up frames (SMPL/SMPL-X model files, BVH files) to the canonical z-up frame: a quarter
# turn about x, so x -> x, y -> z, z -> -y (a y-up body facing +z ends up facing -y).
Y_UP_TO_Z_UP = ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))

# The facing direction of the rest pose in the body frame (see the module docstring).
FORWARD_AXIS = (0.0, -1.0, 0.0)
UP_AXIS = (0.0, 0.0, 1.0)


def joint_index(name: str) -> int:
    return JOINT_NAMES.index(name)


# The hand's contact point (the palm) lies this far beyond the wrist joint along the
# forearm: the skeleton ends at the wrist, and a reaching hand touches with its palm.
PALM = 0.08
HANDS = ("left", "right")


def hand_points(joints: Any) -> Any:
    """The palms ``[..., 2, 3]`` (left, right) of joints ``[..., 22, 3]`` (a numpy array
    or a torch tensor): ``PALM`` beyond each wrist along its forearm."""
    out = []
    for side in HANDS:
        wrist = joints[..., joint_index(f"{side}_wrist"), :]
        fore = wrist - joints[..., joint_index(f"{side}_elbow"), :]
        length = (fore * fore).sum(-1, keepdims=True) ** 0.5
        out.append(wrist + PALM * fore / (length + 1e-9))
    if isinstance(joints, np.ndarray):
        return np.stack(out, axis=-2)
    import torch

    return torch.stack(out, dim=-2)
