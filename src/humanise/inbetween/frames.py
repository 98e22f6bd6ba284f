"""The in-betweening's frame and body state (torch, batched).

Everything the networks see is in the **start frame**: origin on the floor under the start
pelvis, x along the start body's facing, z up. A body state there is its pelvis joint
``[3]``, its heading (yaw of its facing about z, radians; ``heading``) and 22 local
rotations whose first, the root's, has the heading taken out (``Rz(-heading) @
R_global``: the root's tilt and lean), so a route (pelvis and heading per frame) and poses
are separate parts.
The body faces -y in its own frame (``humanise.body.skeleton``).
"""

from __future__ import annotations

import math

import torch
from jaxtyping import Float
from torch import Tensor

from humanise.geometry.rotations import axis_angle_to_matrix, matrix_to_axis_angle


def rotation_z(angle: Float[Tensor, "*B"]) -> Float[Tensor, "*B 3 3"]:
    c, s = torch.cos(angle), torch.sin(angle)
    zero, one = torch.zeros_like(angle), torch.ones_like(angle)
    return torch.stack([torch.stack([c, -s, zero], -1), torch.stack([s, c, zero], -1),
                        torch.stack([zero, zero, one], -1)], -2)


def heading(global_rotation: Float[Tensor, "*B 3 3"]) -> Float[Tensor, "*B"]:
    """Yaw of the body's facing on the floor: the horizontal direction at right angles to
    its left-right (x) axis, ``x x z``. Upright, that is its -y axis projected; unlike that
    projection it stays defined for a body lying on its back or front (its -y then points
    up or down), which is where lie-down clips end."""
    across = global_rotation[..., :, 0]
    return torch.atan2(-across[..., 0], across[..., 1])


def wrap(angle: Tensor) -> Tensor:
    """Angles in [-pi, pi)."""
    return torch.remainder(angle + math.pi, 2 * math.pi) - math.pi


def split_root(global_rotation: Float[Tensor, "*B 3 3"]
               ) -> tuple[Float[Tensor, "*B"], Float[Tensor, "*B 3 3"]]:
    """(heading, root rotation with the heading taken out)."""
    yaw = heading(global_rotation)
    return yaw, rotation_z(-yaw) @ global_rotation


def slerp(first: Float[Tensor, "*B 3 3"], last: Float[Tensor, "*B 3 3"],
          share: Float[Tensor, "*B"]) -> Float[Tensor, "*B 3 3"]:
    """Rotations ``share`` of the way from ``first`` to ``last`` (shortest arc)."""
    turn = matrix_to_axis_angle(first.transpose(-1, -2) @ last)
    return first @ axis_angle_to_matrix(share[..., None] * turn)


def window(frames: int, device: torch.device | str = "cpu") -> Float[Tensor, " T"]:
    """``sin(pi s)`` over the clip's phase s in [0, 1]: 0 at both ends, so a residual
    scaled by it leaves the first and last frames exactly as given."""
    phase = torch.linspace(0.0, 1.0, frames, device=device)
    return torch.sin(math.pi * phase)


def phase_features(frames: int, device: torch.device | str = "cpu") -> Float[Tensor, "T 6"]:
    """Per frame: the phase s, sin and cos of pi s and 2 pi s, and the clip's length in
    units of 100 frames (the nets know how long they have)."""
    phase = torch.linspace(0.0, 1.0, frames, device=device)
    return torch.stack([phase, torch.sin(math.pi * phase), torch.cos(math.pi * phase),
                        torch.sin(2 * math.pi * phase), torch.cos(2 * math.pi * phase),
                        torch.full_like(phase, frames / 100.0)], -1)
