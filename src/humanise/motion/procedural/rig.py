"""The body as the procedural generators see it: rest geometry for one shape, two-bone
leg IK and the assembly of per-frame pose parts into a Motion.

Rotations follow the canonical skeleton's convention (``humanise.body.kinematics``): a
joint's world rotation is ``G_c = G_p D_c`` with ``D_c`` its local rotation in the rest
(world-aligned) axes, so the rest pose has every ``G`` equal to the identity.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch
from scipy.ndimage import maximum_filter1d, uniform_filter1d
from scipy.spatial.transform import Rotation

from humanise.body.regions import regions
from humanise.body.skeleton import NUM_JOINTS, joint_index
from humanise.body.types import BodyModel
from humanise.motion.procedural.curves import rot_x, slerp_matrices
from humanise.motion.procedural.feet import FootGeometry, FootTrack
from humanise.motion.retarget import minimal_rotation
from humanise.motion.types import Motion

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


@dataclasses.dataclass
class LegPlan:
    """One leg: IK onto a foot track, blended (``ik_weight``) with direct local rotations."""

    track: FootTrack | None = None
    ik_weight: np.ndarray | None = None  # [T] in [0, 1]; None means 1
    direct: dict[str, np.ndarray] | None = None  # "hip", "knee", "ankle", "foot": [T,3,3]
    allow_lift: bool = False  # an unreachable target lifts the foot instead of the pelvis


@dataclasses.dataclass
class PosePlan:
    """Everything a generator decides per frame (T frames)."""

    pelvis: np.ndarray  # [T, 3] pelvis joint, world
    pelvis_rot: np.ndarray  # [T, 3, 3]
    spine: np.ndarray  # [T, 3, 3, 3] local rotations of spine1..3
    neck: np.ndarray  # [T, 3, 3]
    head: np.ndarray  # [T, 3, 3]
    arms: dict[str, tuple[np.ndarray, np.ndarray]]  # side -> upper arm, forearm directions
    # ([T, 3] each) in the chest's (spine3's) frame
    legs: dict[str, LegPlan]


def _eye(count: int) -> np.ndarray:
    return np.broadcast_to(np.eye(3), (count, 3, 3)).copy()


def _hip_world(rig: Rig, side: str, plan: PosePlan) -> np.ndarray:
    return plan.pelvis + (plan.pelvis_rot @ rig.offset(f"{side}_hip", "pelvis"))


def keep_in_reach(rig: Rig, plan: PosePlan) -> np.ndarray:
    """Pelvis heights lowered, smoothly, wherever a planted IK leg could not reach its
    ankle target. Smoothing is a maximum filter then a box mean over the same window, so
    the lowered height never exceeds the reachable one."""
    limit = np.full(len(plan.pelvis), np.inf)
    for side, leg in plan.legs.items():
        if leg.track is None or leg.allow_lift:
            continue
        weight = np.ones(len(plan.pelvis)) if leg.ik_weight is None else leg.ik_weight
        hip_offset = (plan.pelvis_rot @ rig.offset(f"{side}_hip", "pelvis"))
        hip_xy = plan.pelvis[:, :2] + hip_offset[:, :2]
        reach = rig.leg_reach(side)[1] - REACH_MARGIN
        horizontal = np.sum((leg.track.ankle[:, :2] - hip_xy) ** 2, axis=-1)
        vertical = np.sqrt(np.maximum(reach**2 - horizontal, 0.0))
        side_limit = leg.track.ankle[:, 2] + vertical - hip_offset[:, 2]
        limit = np.where(weight > 0, np.minimum(limit, side_limit), limit)
    deficit = np.maximum(plan.pelvis[:, 2] - limit, 0.0)
    if not deficit.any():
        return plan.pelvis
    window = 9
    smooth = uniform_filter1d(maximum_filter1d(deficit, window, mode="nearest"), window,
                              mode="nearest")
    pelvis = plan.pelvis.copy()
    pelvis[:, 2] -= np.maximum(smooth, deficit)
    return pelvis


def assemble(rig: Rig, plan: PosePlan, *, fps: float, action: str,
             source: dict) -> Motion:
    """The Motion that realises ``plan`` (see ``PosePlan``)."""
    count = len(plan.pelvis)
    plan = dataclasses.replace(plan, pelvis=keep_in_reach(rig, plan))
    local = np.zeros((count, NUM_JOINTS, 3, 3))
    local[:] = np.eye(3)
    local[:, 0] = plan.pelvis_rot
    for k, name in enumerate(("spine1", "spine2", "spine3")):
        local[:, joint_index(name)] = plan.spine[:, k]
    local[:, joint_index("neck")] = plan.neck
    local[:, joint_index("head")] = plan.head

    for side, (upper, fore) in plan.arms.items():
        rest_upper = rig.offset(f"{side}_elbow", f"{side}_shoulder")
        rest_fore = rig.offset(f"{side}_wrist", f"{side}_elbow")
        g_upper = minimal_rotation(rest_upper, upper)  # relative to the chest
        g_fore = minimal_rotation(rest_fore, fore)
        local[:, joint_index(f"{side}_shoulder")] = g_upper
        local[:, joint_index(f"{side}_elbow")] = np.swapaxes(g_upper, -1, -2) @ g_fore

    for side, leg in plan.legs.items():
        parts = {}
        if leg.track is not None:
            hip = _hip_world(rig, side, plan)
            pole = leg.track.rotation @ np.array([0.0, -1.0, 0.0])
            target = leg.track.ankle
            if leg.allow_lift:  # out of reach: the foot hangs towards its target
                reach = rig.leg_reach(side)[1] - REACH_MARGIN
                delta = target - hip
                dist = np.linalg.norm(delta, axis=-1, keepdims=True)
                target = hip + delta * np.minimum(1.0, reach / dist)
            d_hip, d_knee, d_ankle, _ = leg_ik(rig, side, hip, plan.pelvis_rot, target,
                                               leg.track.rotation, pole)
            parts = {"hip": d_hip, "knee": d_knee, "ankle": d_ankle,
                     "foot": rot_x(leg.track.toe_bend)}
        if leg.direct is not None:
            weight = (np.ones(count) if leg.ik_weight is None else leg.ik_weight)
            for key, rot in leg.direct.items():
                parts[key] = slerp_matrices(rot, parts[key], weight) if key in parts else rot
        for key, joint in (("hip", "hip"), ("knee", "knee"), ("ankle", "ankle"),
                           ("foot", "foot")):
            if key in parts:
                local[:, joint_index(f"{side}_{joint}")] = parts[key]

    rotvecs = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_rotvec().reshape(count, -1, 3)
    return Motion(fps=fps, trans=plan.pelvis - rig.rest[0], global_orient=rotvecs[:, 0],
                  body_pose=rotvecs[:, 1:], betas=rig.betas, body_backend=rig.backend,
                  action=action, source=source)
