"""Body regions picked from the rest pose, for any backend: feet, seat (buttocks and the
backs of the thighs) and back. Contact checks and motion measures use them.

Regions are boolean masks over the vertices of one level of detail, found from the rest
pose's geometry (heights relative to the joints), so they need no per-backend vertex lists.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

from humanise.body.skeleton import joint_index
from humanise.body.types import BodyModel, LevelOfDetail


@dataclasses.dataclass(frozen=True)
class BodyRegions:
    left_foot: np.ndarray
    right_foot: np.ndarray
    seat: np.ndarray
    back: np.ndarray
    rest_vertices: np.ndarray

    @property
    def feet(self) -> np.ndarray:
        return self.left_foot | self.right_foot


_CACHE: dict[tuple[int, str], tuple[BodyModel, BodyRegions]] = {}


def regions(model: BodyModel, lod: LevelOfDetail = "proxy") -> BodyRegions:
    """Region masks over ``lod``'s vertices for the model's default shape (cached)."""
    key = (id(model), lod)
    if key not in _CACHE or _CACHE[key][0] is not model:
        _CACHE[key] = (model, _find_regions(model, lod))
    return _CACHE[key][1]


def _find_regions(model: BodyModel, lod: LevelOfDetail) -> BodyRegions:
    zeros = torch.zeros(1, 3, dtype=model.dtype, device=model.device)
    with torch.no_grad():
        out = model.forward(zeros, zeros, torch.zeros(1, 21, 3, dtype=model.dtype,
                                                      device=model.device), None, lod=lod)
    v = out.vertices[0].cpu().double().numpy()
    j = out.joints[0].cpu().double().numpy()
    ankle_z = j[joint_index("left_ankle"), 2]
    hip = j[joint_index("left_hip")]
    pelvis = j[joint_index("pelvis")]
    spine3 = j[joint_index("spine3")]
    # feet: everything below a little above the ankle joints
    feet = v[:, 2] < ankle_z + 0.03
    left = feet & (v[:, 0] > 0)
    right = feet & (v[:, 0] <= 0)
    hip_half_width = abs(hip[0]) + 0.08
    torso = np.abs(v[:, 0]) < hip_half_width
    # seat: the buttocks and the tops of the backs of the thighs, behind the hip joints
    seat = (torso & (v[:, 2] > hip[2] - 0.12) & (v[:, 2] < pelvis[2] + 0.05)
            & (v[:, 1] > hip[1]))
    # back: behind the spine from the pelvis up to the shoulders
    back = (torso & (v[:, 2] > pelvis[2] - 0.05) & (v[:, 2] < spine3[2] + 0.15)
            & (v[:, 1] > spine3[1] + 0.02))
    return BodyRegions(left_foot=left, right_foot=right, seat=seat, back=back, rest_vertices=v)
