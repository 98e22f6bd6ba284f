"""Rest geometry of one body shape and closed-form two-bone leg IK (numpy).

Rotations follow the canonical skeleton's convention (``humanise.body.kinematics``): a
joint's world rotation is ``G_c = G_p D_c`` with ``D_c`` its local rotation in the rest
(world-aligned) axes, so the rest pose has every ``G`` equal to the identity.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from humanise.body.regions import regions
from humanise.body.skeleton import PARENTS, joint_index
from humanise.body.types import BodyModel
from humanise.motion.types import Motion


def rot_x(angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices about x, ``[..., 3, 3]``."""
    angle = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    return np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c, -s], -1),
                     np.stack([zero, s, c], -1)], -2)


@dataclasses.dataclass(frozen=True)
class FootGeometry:
    """A foot relative to its origin (under the ankle, at sole level) in the rest frame:
    the ankle joint, the heel pivot (back of the sole) and the toe joint (ball pivot)."""

    ankle: np.ndarray  # [3] ankle joint - origin, rest frame
    heel: np.ndarray  # [3] heel pivot - origin
    toe: np.ndarray  # [3] toe joint - origin
    origin_rest: np.ndarray  # [3] the origin in the rest frame



SIDES = ("left", "right")
KNEE_MIN = np.radians(3.0)  # a standing knee is never locked straight
KNEE_MAX = np.radians(150.0)
REACH_MARGIN = 0.004  # metres the pelvis stays below full leg reach


@dataclasses.dataclass
class Rig:
    rest: np.ndarray  # [22, 3] rest joints for ``betas``
    betas: np.ndarray
    backend: str
    feet: dict[str, FootGeometry]
    sole_z: float  # rest-frame height of the soles

    @classmethod
    def from_model(cls, model: BodyModel, betas: np.ndarray) -> Rig:
        b = torch.as_tensor(betas, dtype=model.dtype, device=model.device)[None]
        zeros = torch.zeros(1, 3, dtype=model.dtype, device=model.device)
        with torch.no_grad():
            out = model.forward(zeros, zeros, torch.zeros(1, 21, 3, dtype=model.dtype,
                                                          device=model.device), b, lod="proxy")
        vertices = out.vertices[0].double().cpu().numpy()
        rest = out.joints[0].double().cpu().numpy()
        reg = regions(model, "proxy")
        feet = {}
        sole_z = float(vertices[reg.feet, 2].min())
        for side, mask in (("left", reg.left_foot), ("right", reg.right_foot)):
            ankle = rest[joint_index(f"{side}_ankle")]
            toe = rest[joint_index(f"{side}_foot")]
            v = vertices[mask]
            sole = v[v[:, 2] < sole_z + 0.01]
            origin = np.array([ankle[0], ankle[1], sole_z])
            heel = np.array([ankle[0], sole[:, 1].max(), sole_z])
            feet[side] = FootGeometry(ankle=ankle - origin, heel=heel - origin,
                                      toe=toe - origin, origin_rest=origin)
        return cls(rest=rest, betas=np.asarray(betas, dtype=np.float64),
                   backend=model.backend, feet=feet, sole_z=sole_z)

    def offset(self, joint: str, parent: str) -> np.ndarray:
        return self.rest[joint_index(joint)] - self.rest[joint_index(parent)]

    @property
    def standing_pelvis_height(self) -> float:
        return float(self.rest[0, 2] - self.sole_z)

    def leg_reach(self, side: str) -> tuple[float, float]:
        """Shortest and longest hip-to-ankle distance the IK allows."""
        u, v = self.offset(f"{side}_knee", f"{side}_hip"), self.offset(f"{side}_ankle",
                                                                       f"{side}_knee")
        return (float(np.linalg.norm(u + rot_x(KNEE_MAX) @ v)),
                float(np.linalg.norm(u + rot_x(KNEE_MIN) @ v)))


def leg_ik(rig: Rig, side: str, hip: np.ndarray, pelvis_rot: np.ndarray, ankle: np.ndarray,
           foot_rot: np.ndarray, pole: np.ndarray) -> tuple[np.ndarray, ...]:
    """Local rotations of hip, knee and ankle putting the ankle joint at ``ankle`` with the
    foot at world rotation ``foot_rot`` and the knee bending towards ``pole``.

    The knee is a hinge about the rest frame's x axis (flexion > 0); its angle comes in
    closed form from the law of cosines on the rest bones. Targets out of reach are met
    as closely as the clamped knee angle allows. Returns ``(D_hip, D_knee, D_ankle,
    reached_ankle)``.
    """
    u = rig.offset(f"{side}_knee", f"{side}_hip")
    v = rig.offset(f"{side}_ankle", f"{side}_knee")
    d_min, d_max = rig.leg_reach(side)
    to_target = ankle - hip
    dist = np.clip(np.linalg.norm(to_target, axis=-1), d_min, d_max)
    k = (dist**2 - u @ u - v @ v - 2 * u[0] * v[0]) / 2.0
    p = u[1] * v[1] + u[2] * v[2]
    q = u[2] * v[1] - u[1] * v[2]
    r, phi = np.hypot(p, q), np.arctan2(q, p)
    theta = np.clip(phi + np.arccos(np.clip(k / r, -1.0, 1.0)), KNEE_MIN, KNEE_MAX)
    knee = rot_x(theta)
    w = u + (knee @ v)  # hip -> ankle in the hip's rest frame, [T, 3]
    e1 = w / np.linalg.norm(w, axis=-1, keepdims=True)
    kk = u - np.sum(u * e1, axis=-1, keepdims=True) * e1
    e2 = kk / np.linalg.norm(kk, axis=-1, keepdims=True)
    f1 = to_target / np.linalg.norm(to_target, axis=-1, keepdims=True)
    pp = pole - np.sum(pole * f1, axis=-1, keepdims=True) * f1
    f2 = pp / np.linalg.norm(pp, axis=-1, keepdims=True)
    rest_frame = np.stack([e1, e2, np.cross(e1, e2)], axis=-1)
    target_frame = np.stack([f1, f2, np.cross(f1, f2)], axis=-1)
    g_hip = target_frame @ np.swapaxes(rest_frame, -1, -2)
    g_knee = g_hip @ knee
    reached = hip + (g_hip @ w[..., None])[..., 0]
    return (np.swapaxes(pelvis_rot, -1, -2) @ g_hip, knee,
            np.swapaxes(g_knee, -1, -2) @ foot_rot, reached)


def world_pose(rig: Rig, motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """World rotations ``[T, 22, 3, 3]`` and joint positions ``[T, 22, 3]`` of a clip."""
    local = Rotation.from_rotvec(np.concatenate(
        [motion.global_orient[:, None], motion.body_pose], axis=1).reshape(-1, 3).astype(
            np.float64)).as_matrix().reshape(motion.num_frames, -1, 3, 3)
    rot = np.zeros_like(local)
    pos = np.zeros((motion.num_frames, len(PARENTS), 3))
    rot[:, 0] = local[:, 0]
    pos[:, 0] = motion.trans + rig.rest[0]
    for j, p in enumerate(PARENTS):
        if p >= 0:
            rot[:, j] = rot[:, p] @ local[:, j]
            pos[:, j] = pos[:, p] + rot[:, p] @ (rig.rest[j] - rig.rest[p])
    return rot, pos
