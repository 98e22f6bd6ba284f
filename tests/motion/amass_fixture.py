"""Small AMASS-format clips: SMPL-X ``*_stageii.npz`` and SMPL+H ``*_poses.npz`` layouts."""

from __future__ import annotations

from pathlib import Path

import numpy as np

UPRIGHT = np.array([np.pi / 2, 0.0, 0.0])  # AMASS root_orient of a y-up body standing in z-up


def stepping_pose(frames: int, fps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A body standing up in AMASS's z-up world, swinging its legs and arms a little and
    drifting forward (+y in the world) at 0.5 m/s."""
    t = np.arange(frames) / fps
    pose = np.zeros((frames, 21, 3))
    swing = 0.4 * np.sin(2 * np.pi * t)
    pose[:, 0, 0] = -swing  # left hip flexion about the model's x axis
    pose[:, 1, 0] = swing
    pose[:, 3, 0] = np.clip(swing, 0, None)  # left knee
    pose[:, 4, 0] = np.clip(-swing, 0, None)
    pose[:, 15, 2] = -1.2  # arms down from the T-pose
    pose[:, 16, 2] = 1.2
    trans = np.stack([np.zeros(frames), 0.5 * t, np.full(frames, 0.95)], axis=-1)
    root = np.broadcast_to(UPRIGHT, (frames, 3)).copy()
    return trans, root, pose.reshape(frames, 63)


def write_stageii(path: Path, frames: int = 121, fps: float = 60.0,
                  betas: np.ndarray | None = None, rng: np.random.Generator | None = None,
                  random_pose: bool = False) -> Path:
    trans, root, body = stepping_pose(frames, fps)
    if random_pose:
        rng = rng or np.random.default_rng(0)
        root = root + rng.normal(scale=0.3, size=root.shape)
        body = rng.normal(scale=0.4, size=body.shape)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, trans=trans, root_orient=root, pose_body=body,
             pose_hand=np.zeros((frames, 90)), pose_jaw=np.zeros((frames, 3)),
             betas=np.zeros(16) if betas is None else betas,
             mocap_frame_rate=np.array(fps), surface_model_type=np.array("smplx"),
             gender=np.array("neutral"))
    return path


def write_poses(path: Path, frames: int = 241, fps: float = 120.0) -> Path:
    trans, root, body = stepping_pose(frames, fps)
    poses = np.concatenate([root, body, np.zeros((frames, 90))], axis=1)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, trans=trans, poses=poses, betas=np.zeros(16),
             mocap_framerate=np.array(fps), gender=np.array("male"), dmpls=np.zeros((frames, 8)))
    return path
