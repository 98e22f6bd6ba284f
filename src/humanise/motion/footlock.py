"""Foot locking for imported clips.

Rotation transfer keeps joint angles, not contacts: a body with other proportions than
the captured subject slides its feet and dips them into the floor. Here each foot is
found planted where its heel (ankle joint) or ball (toe joint) is low and slow; during a
plant that point is held at one place (blended in and out over a few frames), any frame's
foot is lifted out of the floor, and the leg is re-solved by two-bone IK keeping the
clip's knee direction and foot orientation.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import joint_index
from humanise.body.types import BodyModel
from humanise.motion.ik import Rig, leg_ik, world_pose
from humanise.motion.measures import stances
from humanise.motion.types import Motion

PLANT_HEIGHT = 0.03  # metres above the flat-foot ankle height
PLANT_SPEED = 0.3  # metres per second, horizontal
BLEND_FRAMES = 3


def _lowest_sole_point(rig: Rig, side: str, ankle: np.ndarray,
                       foot_rot: np.ndarray) -> np.ndarray:
    """Height of the lower of heel and ball of the foot, per frame."""
    geom = rig.feet[side]
    heel = ankle + (foot_rot @ (geom.heel - geom.ankle))
    ball = ankle + (foot_rot @ (geom.toe - geom.ankle - np.array([0.0, 0.0, geom.toe[2]])))
    return np.minimum(heel[:, 2], ball[:, 2])


def _hold(points: np.ndarray, planted: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Where each planted stretch holds its point (the median over the stretch) and a
    weight that is 1 on the stretch and fades out over ``BLEND_FRAMES`` either side.
    Stretches split by a gap of one or two frames count as one."""
    merged = planted.copy()
    for a, b in stances(~planted):
        if b - a <= 2 and a > 0 and b < len(planted):
            merged[a:b] = True
    weight = np.zeros(len(points))
    held = np.zeros((len(points), 2))
    runs = [(a, b) for a, b in stances(merged) if b - a >= 2]
    for a, b in runs:
        spot = np.median(points[a:b, :2], axis=0)
        for t in range(max(a - BLEND_FRAMES, 0), min(b + BLEND_FRAMES, len(points))):
            gap = a - t if t < a else (t - b + 1 if t >= b else 0)
            w = 1.0 - gap / (BLEND_FRAMES + 1)
            if w > weight[t]:
                weight[t], held[t] = w, spot
    return held, weight, len(runs)


def _planted(point: np.ndarray, flat_height: float, fps: float) -> np.ndarray:
    speed = np.linalg.norm(np.gradient(point[:, :2], axis=0), axis=-1) * fps
    return (point[:, 2] < flat_height + PLANT_HEIGHT) & (speed < PLANT_SPEED)


def plant_targets(rig: Rig, side: str, ankle: np.ndarray, toe: np.ndarray,
                  foot_rot: np.ndarray, fps: float) -> tuple[np.ndarray, int]:
    """Ankle targets that hold the heel (ankle joint) where it is planted, else the ball
    of the foot (toe joint) where that is planted, with no sole below z = 0."""
    geom = rig.feet[side]
    heel_spot, heel_w, heel_runs = _hold(ankle, _planted(ankle, geom.ankle[2], fps))
    toe_spot, toe_w, toe_runs = _hold(toe, _planted(toe, geom.toe[2], fps))
    # a held ball of the foot moves the whole foot: ankle = toe spot + (ankle - toe)
    toe_w = toe_w * (1.0 - heel_w)
    target = ankle.copy()
    target[:, :2] = (ankle[:, :2] * (1.0 - heel_w - toe_w)[:, None]
                     + heel_spot * heel_w[:, None]
                     + (toe_spot + ankle[:, :2] - toe[:, :2]) * toe_w[:, None])
    below = _lowest_sole_point(rig, side, target, foot_rot)
    target[:, 2] += np.maximum(-below, 0.0)
    return target, heel_runs + toe_runs


def lock_feet(motion: Motion, model: BodyModel) -> Motion:
    """The clip with planted feet held still and out of the floor (see module doc)."""
    rig = Rig.from_model(model, motion.betas)
    rot, pos = world_pose(rig, motion)
    body_pose = motion.body_pose.astype(np.float64).copy()
    plants = {}
    for side in ("left", "right"):
        hip, knee, ankle, toe = (joint_index(f"{side}_{j}")
                                 for j in ("hip", "knee", "ankle", "foot"))
        target, plants[side] = plant_targets(rig, side, pos[:, ankle], pos[:, toe],
                                             rot[:, ankle], motion.fps)
        line = target - pos[:, hip]
        line /= np.linalg.norm(line, axis=-1, keepdims=True)
        bend = pos[:, knee] - pos[:, hip]
        pole = bend - np.sum(bend * line, axis=-1, keepdims=True) * line
        forward = rot[:, ankle] @ np.array([0.0, -1.0, 0.0])
        pole = pole + 1e-3 * forward  # a straight leg keeps the foot's facing
        parent_rot = rot[:, 0]
        d_hip, d_knee, d_ankle, _ = leg_ik(rig, side, pos[:, hip], parent_rot, target,
                                           rot[:, ankle], pole)
        for joint, local in ((hip, d_hip), (knee, d_knee), (ankle, d_ankle)):
            body_pose[:, joint - 1] = Rotation.from_matrix(local).as_rotvec()
    return dataclasses.replace(motion, body_pose=body_pose,
                               source={**motion.source, "foot_plants": plants})
