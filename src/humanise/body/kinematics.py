"""Forward kinematics and linear blend skinning on body-aligned skeletons (torch).

Both backends describe a pose the SMPL way: each joint ``c`` has a local rotation ``D_c``
in its parent's body-aligned axes, so its world rotation is ``G_c = G_p D_c`` and its
position ``w_c = w_p + G_p (q_c - q_p)``, with ``q`` the joints in the rest pose.
A bone whose rest orientation is ``R_c`` (anny's bones are not world-aligned at rest)
skins with ``T_c = [G_c A_c | w_c - G_c A_c h_c]``, where ``A_c = U_c R_c^T`` turns the
rest orientation into the reference one and ``h_c`` is its rest head; for SMPL ``A = I``
and ``h = q``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from jaxtyping import Float, Int
from torch import Tensor


def depth_levels(parents: Sequence[int]) -> list[list[int]]:
    """Joints grouped by depth (root first); every parent lies in an earlier group."""
    depth = [0] * len(parents)
    for joint, parent in enumerate(parents):
        if parent >= 0:
            if parent >= joint:
                raise ValueError("parents must precede their children")
            depth[joint] = depth[parent] + 1
    levels: list[list[int]] = [[] for _ in range(max(depth) + 1)]
    for joint, d in enumerate(depth):
        levels[d].append(joint)
    return levels


def forward_kinematics(
    parents: Sequence[int],
    local_rotations: Float[Tensor, "B J 3 3"],
    root_position: Float[Tensor, "B 3"],
    rest_joints: Float[Tensor, "B J 3"],
) -> tuple[Float[Tensor, "B J 3 3"], Float[Tensor, "B J 3"]]:
    """World rotations ``G`` and positions ``w`` of every joint.

    ``local_rotations[:, 0]`` is the root's world rotation; ``rest_joints`` may have batch
    size 1. Joints are processed one depth level at a time (one batched product each).
    """
    batch = local_rotations.shape[0]
    rest_joints = rest_joints.expand(batch, -1, -1)
    num_joints = len(parents)
    rotations: list[Tensor | None] = [None] * num_joints
    positions: list[Tensor | None] = [None] * num_joints
    rotations[0] = local_rotations[:, 0]
    positions[0] = root_position
    for level in depth_levels(parents)[1:]:
        idx = torch.as_tensor(level)
        par = [parents[j] for j in level]
        parent_rot = torch.stack([rotations[p] for p in par], dim=1)  # type: ignore[misc]
        parent_pos = torch.stack([positions[p] for p in par], dim=1)  # type: ignore[misc]
        offsets = rest_joints[:, idx] - rest_joints[:, torch.as_tensor(par)]
        level_rot = parent_rot @ local_rotations[:, idx]
        level_pos = parent_pos + (parent_rot @ offsets[..., None])[..., 0]
        for k, joint in enumerate(level):
            rotations[joint] = level_rot[:, k]
            positions[joint] = level_pos[:, k]
    return torch.stack(rotations, dim=1), torch.stack(positions, dim=1)  # type: ignore[arg-type]


def skinning_transforms(
    world_rotations: Float[Tensor, "B J 3 3"],
    world_positions: Float[Tensor, "B J 3"],
    rest_to_reference: Float[Tensor, "B J 3 3"] | None,
    rest_heads: Float[Tensor, "B J 3"],
) -> Float[Tensor, "B J 4 4"]:
    """``T_c = [G_c A_c | w_c - G_c A_c h_c]`` as homogeneous matrices (see module doc)."""
    linear = world_rotations if rest_to_reference is None else world_rotations @ rest_to_reference
    translation = world_positions - (linear @ rest_heads[..., None])[..., 0]
    top = torch.cat([linear, translation[..., None]], dim=-1)
    bottom = torch.zeros_like(top[..., :1, :])
    bottom[..., 0, 3] = 1.0
    return torch.cat([top, bottom], dim=-2)


def linear_blend_skinning(
    rest_vertices: Float[Tensor, "B V 3"],
    transforms: Float[Tensor, "B J 4 4"],
    bone_indices: Int[Tensor, "V K"],
    bone_weights: Float[Tensor, "V K"],
) -> Float[Tensor, "B V 3"]:
    """``v' = sum_k w_k T_{b_k} v`` with K bone influences per vertex (sparse weights)."""
    batch = transforms.shape[0]
    rest_vertices = rest_vertices.expand(batch, -1, -1)
    blended = torch.einsum("vk,bvkij->bvij", bone_weights, transforms[:, bone_indices])
    return (blended[..., :3, :3] @ rest_vertices[..., None])[..., 0] + blended[..., :3, 3]
