"""Assembling the per-frame pose parts a procedural generator decides (``PosePlan``) into
a Motion: leg IK onto foot tracks, arms from directions, reach-safe pelvis heights."""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.ndimage import maximum_filter1d, uniform_filter1d
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import NUM_JOINTS, joint_index
from humanise.motion.generators.curves import rot_x, slerp_matrices
from humanise.motion.generators.feet import FootTrack
from humanise.motion.ik import REACH_MARGIN, Rig, leg_ik
from humanise.motion.retarget import minimal_rotation
from humanise.motion.types import Motion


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
