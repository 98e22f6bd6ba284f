"""A hand put at a point: the chest's pose from the pelvis and spine a plan decides, and a
closed-form two-bone arm IK (shoulder, elbow, wrist) that gives the upper-arm and forearm
directions ``PosePlan.arms`` takes, for a hand contact point
(``humanise.body.skeleton.hand_points``: the palm, ``PALM`` beyond the wrist along the
forearm) at a world target."""

from __future__ import annotations

import numpy as np

from humanise.body.skeleton import PALM
from humanise.motion.generators.curves import heading_rotation, rot_x
from humanise.motion.generators.sit import FACING
from humanise.motion.generators.upper_body import arm_directions, spine_locals
from humanise.motion.ik import Rig

ELBOW_MARGIN = 0.01  # radians the elbow stays short of straight
COMFORT = 0.9  # a comfortable reach: this share of the straight arm's length
MIN_JERK_PEAK = 1.875  # a minimum-jerk move's peak speed over its mean speed


def bent_over(stand: float, lean: np.ndarray | float, drop: np.ndarray | float
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Standing over the origin facing -y, the trunk bent forward by ``lean`` radians (40
    percent of it at the hips) and the pelvis ``drop`` metres below ``stand``: the
    ``(pelvis [T, 3], pelvis_rot [T, 3, 3], spine [T, 3, 3, 3])`` of a reaching pose."""
    lean, drop = np.atleast_1d(lean), np.atleast_1d(drop)
    pelvis = np.stack([np.zeros_like(drop), np.zeros_like(drop), stand - drop], -1)
    pitch = 0.4 * lean
    return pelvis, heading_rotation(FACING) @ rot_x(pitch), spine_locals(flexion=lean - pitch)


def hanging_arm(side: str, frames: int, swing: float = 0.05, elbow: float = 0.25
                ) -> tuple[np.ndarray, np.ndarray]:
    """Arm directions of an arm hanging at rest (chest frame), ``[frames, 3]`` each."""
    return arm_directions(side, np.full(frames, swing), np.radians(8.0), elbow)


def reach_seconds(distance: float, peak_speed: float, shortest: float = 0.5,
                  longest: float = 1.2) -> float:
    """How long a bell-shaped (minimum-jerk) reach over ``distance`` metres takes for its
    hand speed to peak at ``peak_speed`` (MOTION_FACTS: about 1 m/s, 0.5-1 s a reach)."""
    return float(np.clip(MIN_JERK_PEAK * distance / peak_speed, shortest, longest))


def chest(rig: Rig, pelvis: np.ndarray, pelvis_rot: np.ndarray, spine: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray]:
    """The chest's (spine3's) world rotation ``[T, 3, 3]`` and position ``[T, 3]``."""
    rot, pos = pelvis_rot, pelvis
    parent = "pelvis"
    for k, joint in enumerate(("spine1", "spine2", "spine3")):
        pos = pos + rot @ rig.offset(joint, parent)
        rot = rot @ spine[:, k]
        parent = joint
    return rot, pos


def shoulder(rig: Rig, side: str, chest_rot: np.ndarray, chest_pos: np.ndarray
             ) -> np.ndarray:
    """The shoulder joint's world position ``[T, 3]`` (the collar keeps its rest pose)."""
    return chest_pos + chest_rot @ rig.offset(f"{side}_shoulder", "spine3")


def arm_lengths(rig: Rig, side: str) -> tuple[float, float]:
    return (float(np.linalg.norm(rig.offset(f"{side}_elbow", f"{side}_shoulder"))),
            float(np.linalg.norm(rig.offset(f"{side}_wrist", f"{side}_elbow"))))


def reach(rig: Rig, side: str, chest_rot: np.ndarray, chest_pos: np.ndarray,
          hand: np.ndarray, pole: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Upper-arm and forearm directions in the chest frame (``[T, 3]`` each) that put the
    hand's contact point at ``hand`` (world, ``[T, 3]``), the elbow bending towards
    ``pole`` (world directions, ``[T, 3]``: down and out for a reach). A target beyond
    reach gets the straight arm pointing at it."""
    upper_len, fore_len = arm_lengths(rig, side)
    fore_len_hand = fore_len + PALM  # the palm continues the forearm's line
    start = shoulder(rig, side, chest_rot, chest_pos)
    to_hand = np.einsum("tji,tj->ti", chest_rot, hand - start)  # chest frame
    pole_c = np.einsum("tji,tj->ti", chest_rot, pole)
    distance = np.linalg.norm(to_hand, axis=-1, keepdims=True)
    longest = np.sqrt(upper_len**2 + fore_len_hand**2
                      + 2 * upper_len * fore_len_hand * np.cos(ELBOW_MARGIN))
    d = np.clip(distance, abs(upper_len - fore_len_hand) + 1e-3, longest)
    axis = to_hand / np.maximum(distance, 1e-9)
    # the elbow's side: the pole's part across the shoulder-hand axis
    across = pole_c - np.sum(pole_c * axis, axis=-1, keepdims=True) * axis
    across = across / np.maximum(np.linalg.norm(across, axis=-1, keepdims=True), 1e-9)
    cos_a = np.clip((upper_len**2 + d**2 - fore_len_hand**2) / (2 * upper_len * d), -1.0, 1.0)
    sin_a = np.sqrt(1.0 - cos_a**2)
    upper = cos_a * axis + sin_a * across
    elbow = upper * upper_len
    fore = axis * d - elbow
    fore = fore / np.maximum(np.linalg.norm(fore, axis=-1, keepdims=True), 1e-9)
    return upper, fore


def one_hand_reaching(rig: Rig, side: str, chest_rot: np.ndarray, chest_pos: np.ndarray,
                      hand: np.ndarray, pole: np.ndarray) -> dict[str, tuple[np.ndarray,
                                                                            np.ndarray]]:
    """Both arms of a one-handed action: ``side``'s hand on ``hand`` (``reach``), the
    other arm hanging."""
    other = "left" if side == "right" else "right"
    return {side: reach(rig, side, chest_rot, chest_pos, hand, pole),
            other: hanging_arm(other, len(hand))}


def hand_from_directions(rig: Rig, side: str, chest_rot: np.ndarray, chest_pos: np.ndarray,
                         upper: np.ndarray, fore: np.ndarray) -> np.ndarray:
    """The hand contact point (world, ``[T, 3]``) of arm directions in the chest frame."""
    upper_len, fore_len = arm_lengths(rig, side)
    local = upper * upper_len + fore * (fore_len + PALM)
    return shoulder(rig, side, chest_rot, chest_pos) + np.einsum("tij,tj->ti", chest_rot, local)


def hand_at(rig: Rig, side: str, stand: float, lean: float,
            arm: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The palm ``[3]`` of the arm directions ``arm`` (one frame each) of a body standing
    bent over by ``lean`` (``bent_over``)."""
    return hand_from_directions(rig, side, *chest(rig, *bent_over(stand, lean, 0.0)),
                                *arm)[0]


def lean_to_reach(rig: Rig, side: str, target: np.ndarray, stand: float, drop: float,
                  most: float) -> float:
    """The least forward lean in ``[0, most]`` (in 2-degree steps; ``most`` when none
    will do) whose ``bent_over`` pose, the pelvis ``drop`` below ``stand``, brings
    ``target`` within a comfortable reach of the shoulder."""
    upper_len, fore_len = arm_lengths(rig, side)
    longest = COMFORT * (upper_len + fore_len + PALM)
    for lean in np.arange(0.0, most + 1e-9, np.radians(2.0)):
        rot, pos = chest(rig, *bent_over(stand, float(lean), drop))
        if np.linalg.norm(target - shoulder(rig, side, rot, pos)[0]) <= longest:
            return float(lean)
    return most
