"""Small synthetic BVH files: a y-up skeleton facing +z in either naming family."""

from __future__ import annotations

from pathlib import Path

import numpy as np

# (MotionBuilder name, 3dsMax name, parent index, offset in cm, y-up, facing +z)
SKELETON = [
    ("Hips", "Hips", -1, (0, 0, 0)),
    ("LHipJoint", "LHipJoint", 0, (0, 0, 0)),
    ("LeftUpLeg", "LeftHip", 1, (9, -8, 0)),
    ("LeftLeg", "LeftKnee", 2, (1, -40, 0)),
    ("LeftFoot", "LeftAnkle", 3, (0, -40, 0)),
    ("LeftToeBase", "LeftToe", 4, (0, -6, 12)),
    ("RHipJoint", "RHipJoint", 0, (0, 0, 0)),
    ("RightUpLeg", "RightHip", 6, (-9, -8, 0)),
    ("RightLeg", "RightKnee", 7, (-1, -40, 0)),
    ("RightFoot", "RightAnkle", 8, (0, -40, 0)),
    ("RightToeBase", "RightToe", 9, (0, -6, 12)),
    ("LowerBack", "lowerback", 0, (0, 10, 0)),
    ("Spine", "Chest", 11, (0, 12, 0)),
    ("Spine1", "Chest2", 12, (0, 13, 0)),
    ("Neck", "lowerneck", 13, (0, 18, 0)),
    ("Neck1", "Neck", 14, (0, 5, 0)),
    ("Head", "Head", 15, (0, 8, 2)),
    ("LeftShoulder", "LeftCollar", 13, (7, 12, 0)),
    ("LeftArm", "LeftShoulder", 17, (10, 2, 0)),
    ("LeftForeArm", "LeftElbow", 18, (26, 0, 0)),
    ("LeftHand", "LeftWrist", 19, (25, 0, 0)),
    ("RightShoulder", "RightCollar", 13, (-7, 12, 0)),
    ("RightArm", "RightShoulder", 21, (-10, 2, 0)),
    ("RightForeArm", "RightElbow", 22, (-26, 0, 0)),
    ("RightHand", "RightWrist", 23, (-25, 0, 0)),
]
LEG_LENGTH_CM = float(np.linalg.norm([1, -40, 0]) + 40.0)


def write_bvh(path: Path, frames: np.ndarray, *, style: str = "mb",
              orders: dict[int, str] | None = None, frame_time: float = 1 / 60,
              drop_joint: str | None = None, header_frames: int | None = None) -> Path:
    """``frames``: ``[F, 3 + 3 * J]`` root position then per-joint Euler angles (degrees)
    in each joint's channel order (default ZYX for every joint)."""
    orders = orders or {}
    names = [mb if style == "mb" else mx for mb, mx, _, _ in SKELETON]
    children: dict[int, list[int]] = {}
    for j, (_, _, parent, _) in enumerate(SKELETON):
        children.setdefault(parent, []).append(j)
    lines = ["HIERARCHY"]

    def emit(j: int, depth: int) -> None:
        pad = "  " * depth
        kind = "ROOT" if j == 0 else "JOINT"
        name = names[j] if names[j] != drop_joint else f"Unknown{j}"
        order = orders.get(j, "ZYX")
        channels = " ".join(f"{axis}rotation" for axis in order)
        lines.append(f"{pad}{kind} {name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {' '.join(str(float(v)) for v in SKELETON[j][3])}")
        if j == 0:
            lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {channels}")
        else:
            lines.append(f"{pad}  CHANNELS 3 {channels}")
        kids = children.get(j, [])
        for k in kids:
            emit(k, depth + 1)
        if not kids:
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET 0 1 0",
                          f"{pad}  }}"])
        lines.append(f"{pad}}}")

    emit(0, 0)
    lines += ["MOTION", f"Frames: {header_frames or len(frames)}",
              f"Frame Time: {frame_time:.7f}"]
    lines += [" ".join(f"{v:.5f}" for v in row) for row in frames]
    path.write_text("\n".join(lines) + "\n")
    return path


def standing_frames(count: int, walk_cm: float = 0.0) -> np.ndarray:
    """The rest pose with the root at hip height, moving ``walk_cm`` forward (+z) in all."""
    frames = np.zeros((count, 3 + 3 * len(SKELETON)))
    frames[:, 1] = 88.0
    frames[:, 2] = np.linspace(0.0, walk_cm, count)
    return frames
