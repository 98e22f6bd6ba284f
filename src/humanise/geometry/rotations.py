"""Rotation conversions in torch, batched over any leading dimensions and differentiable.

Conventions:
- axis-angle ``[..., 3]``: the rotation axis scaled by the angle in radians (right hand).
- matrices ``[..., 3, 3]`` act on column vectors: ``x_world = R @ x_body``.
- quaternions ``[..., 4]`` are ``(w, x, y, z)``, returned with ``w >= 0``.
- 6D (Zhou et al. 2019) ``[..., 6]``: the first two *columns* of the matrix,
  ``(R[:, 0], R[:, 1])`` concatenated; decoded by Gram-Schmidt.
"""

from __future__ import annotations

import torch
from jaxtyping import Float
from torch import Tensor

_SMALL_ANGLE = 1e-4


def axis_angle_to_quaternion(axis_angle: Float[Tensor, "... 3"]) -> Float[Tensor, "... 4"]:
    angle = torch.linalg.vector_norm(axis_angle, dim=-1, keepdim=True)
    half = 0.5 * angle
    small = angle < _SMALL_ANGLE
    # sin(a/2)/a, with its Taylor series near 0 so that gradients stay finite at the identity
    safe_angle = torch.where(small, torch.ones_like(angle), angle)
    sin_half_over_angle = torch.where(
        small, 0.5 - angle * angle / 48.0, torch.sin(half) / safe_angle
    )
    return torch.cat([torch.cos(half), axis_angle * sin_half_over_angle], dim=-1)


def quaternion_to_matrix(quaternion: Float[Tensor, "... 4"]) -> Float[Tensor, "... 3 3"]:
    """Rotation matrix of a (not necessarily unit) quaternion ``(w, x, y, z)``."""
    w, x, y, z = torch.unbind(quaternion, dim=-1)
    two_s = 2.0 / (quaternion * quaternion).sum(dim=-1)
    m = torch.stack(
        [
            1 - two_s * (y * y + z * z), two_s * (x * y - z * w), two_s * (x * z + y * w),
            two_s * (x * y + z * w), 1 - two_s * (x * x + z * z), two_s * (y * z - x * w),
            two_s * (x * z - y * w), two_s * (y * z + x * w), 1 - two_s * (x * x + y * y),
        ],
        dim=-1,
    )
    return m.reshape(quaternion.shape[:-1] + (3, 3))


def axis_angle_to_matrix(axis_angle: Float[Tensor, "... 3"]) -> Float[Tensor, "... 3 3"]:
    return quaternion_to_matrix(axis_angle_to_quaternion(axis_angle))


def matrix_to_quaternion(matrix: Float[Tensor, "... 3 3"]) -> Float[Tensor, "... 4"]:
    """Unit quaternion ``(w, x, y, z)`` with ``w >= 0``; stable for every rotation.

    Computes the four candidates ``4 q_i q`` from the matrix and keeps, per rotation, the
    one with the largest ``|q_i|`` (Shepperd's method), avoiding divisions by small numbers.
    """
    m = matrix
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    squares = torch.stack(
        [1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22],
        dim=-1,
    )
    abs_q = 0.5 * torch.sqrt(torch.clamp(squares, min=1e-12))  # |w|, |x|, |y|, |z|
    candidates = torch.stack(
        [
            torch.stack([squares[..., 0], m21 - m12, m02 - m20, m10 - m01], dim=-1),
            torch.stack([m21 - m12, squares[..., 1], m10 + m01, m02 + m20], dim=-1),
            torch.stack([m02 - m20, m10 + m01, squares[..., 2], m12 + m21], dim=-1),
            torch.stack([m10 - m01, m20 + m02, m21 + m12, squares[..., 3]], dim=-1),
        ],
        dim=-2,
    )
    candidates = candidates / (4.0 * abs_q[..., :, None])
    best = abs_q.argmax(dim=-1)
    index = best[..., None, None].expand(best.shape + (1, 4))
    quaternion = torch.gather(candidates, -2, index).squeeze(-2)
    quaternion = quaternion / torch.linalg.vector_norm(quaternion, dim=-1, keepdim=True)
    return torch.where(quaternion[..., :1] < 0, -quaternion, quaternion)


def quaternion_to_axis_angle(quaternion: Float[Tensor, "... 4"]) -> Float[Tensor, "... 3"]:
    """Axis-angle with angle in ``[0, pi]`` of a unit quaternion."""
    q = torch.where(quaternion[..., :1] < 0, -quaternion, quaternion)
    sin_half = torch.linalg.vector_norm(q[..., 1:], dim=-1, keepdim=True)
    angle = 2.0 * torch.atan2(sin_half, q[..., :1])
    small = sin_half < _SMALL_ANGLE
    safe_sin = torch.where(small, torch.ones_like(sin_half), sin_half)
    # angle / sin(angle/2) -> 2 (1 + angle^2/24) as the angle goes to 0
    scale = torch.where(small, 2.0 + angle * angle / 12.0, angle / safe_sin)
    return q[..., 1:] * scale


def matrix_to_axis_angle(matrix: Float[Tensor, "... 3 3"]) -> Float[Tensor, "... 3"]:
    return quaternion_to_axis_angle(matrix_to_quaternion(matrix))


def matrix_to_rotation_6d(matrix: Float[Tensor, "... 3 3"]) -> Float[Tensor, "... 6"]:
    return torch.cat([matrix[..., :, 0], matrix[..., :, 1]], dim=-1)


def rotation_6d_to_matrix(rotation_6d: Float[Tensor, "... 6"]) -> Float[Tensor, "... 3 3"]:
    """Gram-Schmidt: any 6D vector whose halves are not parallel gives a rotation."""
    a1, a2 = rotation_6d[..., :3], rotation_6d[..., 3:]
    b1 = torch.nn.functional.normalize(a1, dim=-1)
    b2 = torch.nn.functional.normalize(a2 - (b1 * a2).sum(-1, keepdim=True) * b1, dim=-1)
    b3 = torch.linalg.cross(b1, b2, dim=-1)
    return torch.stack([b1, b2, b3], dim=-1)


def axis_angle_to_rotation_6d(axis_angle: Float[Tensor, "... 3"]) -> Float[Tensor, "... 6"]:
    return matrix_to_rotation_6d(axis_angle_to_matrix(axis_angle))


def rotation_6d_to_axis_angle(rotation_6d: Float[Tensor, "... 6"]) -> Float[Tensor, "... 3"]:
    return matrix_to_axis_angle(rotation_6d_to_matrix(rotation_6d))
