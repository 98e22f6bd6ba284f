"""BVH export: the canonical 22-joint skeleton with the motion's own rest offsets, y-up.

Joint names follow MotionBuilder (Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase, Spine,
Spine1, Spine2, Neck, Head, LeftShoulder = collar, LeftArm, LeftForeArm, LeftHand), so
Blender, MotionBuilder and ``humanise motion import`` map them without a table. Units are
metres (Blender's importer takes them at scale 1). The root has six channels
(``Xposition Yposition Zposition Zrotation Xrotation Yrotation``), every other joint the
three rotations; Euler angles are intrinsic ZXY in degrees, as BVH tools read them.

The z-up canonical frame becomes BVH's y-up one through ``C = Y_UP_TO_Z_UP``: positions
``p_y = C^T p_z``, rotations ``R_y = C^T R_z C`` (offsets and local rotations alike), so
the file's forward kinematics give the motion's joints, turned by ``C^T``. Each leaf joint
(head, toes, wrists) ends in an End Site half its own bone further along.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import JOINT_NAMES, PARENTS, Y_UP_TO_Z_UP
from humanise.body.types import BodyModel
from humanise.io_utils import write_text_atomic
from humanise.motion.types import Motion

BVH_NAMES: dict[str, str] = {
    "pelvis": "Hips", "spine1": "Spine", "spine2": "Spine1", "spine3": "Spine2",
    "neck": "Neck", "head": "Head",
    **{f"{side}_{joint}": f"{Side}{name}"
       for side, Side in (("left", "Left"), ("right", "Right"))
       for joint, name in (("hip", "UpLeg"), ("knee", "Leg"), ("ankle", "Foot"),
                           ("foot", "ToeBase"), ("collar", "Shoulder"),
                           ("shoulder", "Arm"), ("elbow", "ForeArm"), ("wrist", "Hand"))},
}
"""Canonical joint name -> its BVH (MotionBuilder) name."""

_C = np.array(Y_UP_TO_Z_UP)
_ROOT_CHANNELS = "Xposition Yposition Zposition Zrotation Xrotation Yrotation"
_JOINT_CHANNELS = "Zrotation Xrotation Yrotation"


def rest_offsets(motion: Motion, model: BodyModel) -> np.ndarray:
    """``[22, 3]`` z-up rest offsets of each joint from its parent (the pelvis: its rest
    position) for the motion's body shape."""
    betas = torch.as_tensor(motion.betas, dtype=model.dtype, device=model.device)[None]
    rest = model.rest_joints(betas)[0].detach().cpu().double().numpy()
    return np.array([rest[j] - (rest[p] if p >= 0 else 0.0) for j, p in enumerate(PARENTS)])


def bvh_text(motion: Motion, model: BodyModel) -> str:
    """The BVH file of ``motion`` posed on ``model`` (whose backend made it)."""
    offsets = rest_offsets(motion, model) @ _C  # rows: C^T offset
    children: dict[int, list[int]] = {j: [] for j in range(len(JOINT_NAMES))}
    for j, p in enumerate(PARENTS):
        if p >= 0:
            children[p].append(j)
    lines = ["HIERARCHY"]

    def joint(j: int, depth: int) -> None:
        pad = "  " * depth
        head = "ROOT" if j == 0 else "JOINT"
        lines.append(f"{pad}{head} {BVH_NAMES[JOINT_NAMES[j]]}")
        lines.append(f"{pad}{{")
        offset = np.zeros(3) if j == 0 else offsets[j]
        lines.append(f"{pad}  OFFSET {_numbers(offset)}")
        channels = _ROOT_CHANNELS if j == 0 else _JOINT_CHANNELS
        lines.append(f"{pad}  CHANNELS {len(channels.split())} {channels}")
        for child in children[j]:
            joint(child, depth + 1)
        if not children[j]:
            lines.extend([f"{pad}  End Site", f"{pad}  {{",
                          f"{pad}    OFFSET {_numbers(0.5 * offsets[j])}", f"{pad}  }}"])
        lines.append(f"{pad}}}")

    joint(0, 0)
    lines += ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {1.0 / motion.fps:.8f}"]
    lines += [_numbers(row) for row in frame_values(motion, model)]
    return "\n".join(lines) + "\n"


def frame_values(motion: Motion, model: BodyModel) -> np.ndarray:
    """``[T, 3 + 22 * 3]``: per frame, the root position (y-up, metres) and each joint's
    ZXY Euler angles in degrees, in the hierarchy's depth-first order."""
    root = (rest_offsets(motion, model)[0] + motion.trans) @ _C
    local = np.concatenate([motion.global_orient[:, None], motion.body_pose], axis=1)
    matrices = Rotation.from_rotvec(local.reshape(-1, 3)).as_matrix()
    matrices = _C.T @ matrices @ _C
    euler = Rotation.from_matrix(matrices).as_euler("ZXY", degrees=True)
    euler = euler.reshape(motion.num_frames, len(JOINT_NAMES), 3)
    return np.concatenate([root, euler[:, depth_first_order()].reshape(
        motion.num_frames, -1)], axis=1)


def depth_first_order() -> list[int]:
    """The joints in the order the hierarchy lists them (children in index order)."""
    order: list[int] = []

    def visit(j: int) -> None:
        order.append(j)
        for child in (c for c, p in enumerate(PARENTS) if p == j):
            visit(child)

    visit(0)
    return order


def write_bvh(motion: Motion, model: BodyModel, path: str | Path) -> Path:
    """Write ``motion`` as a BVH file at ``path`` (atomically); returns the path."""
    path = Path(path)
    write_text_atomic(path, bvh_text(motion, model))
    return path


def _numbers(values: np.ndarray) -> str:
    return " ".join(f"{v:.6f}" for v in np.asarray(values, dtype=np.float64))
