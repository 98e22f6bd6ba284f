"""Resampling clips in time: slerp for rotations, linear interpolation for translation.

Real resampling (a 100 fps clip becomes 30 fps, not 33 fps as with an integer stride).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from jaxtyping import Float
from scipy.spatial.transform import Rotation

from humanise.motion.types import DEFAULT_FPS, Motion


def _slerp(q0: np.ndarray, q1: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit quaternions ``[..., 4]`` with weights ``[...]``."""
    dot = np.sum(q0 * q1, axis=-1)
    q1 = np.where(dot[..., None] < 0.0, -q1, q1)  # the short way round
    dot = np.abs(dot).clip(max=1.0)
    theta = np.arccos(dot)
    sin = np.sin(theta)
    near = sin < 1e-8
    safe = np.where(near, 1.0, sin)
    a = np.where(near, 1.0 - w, np.sin((1.0 - w) * theta) / safe)
    b = np.where(near, w, np.sin(w * theta) / safe)
    out = a[..., None] * q0 + b[..., None] * q1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def sample_times(frames: int, fps_in: float, fps_out: float) -> Float[np.ndarray, " K"]:
    """Output frame times ``k / fps_out`` that lie within the input clip."""
    duration = (frames - 1) / fps_in
    count = int(np.floor(duration * fps_out + 1e-9)) + 1
    return np.arange(count) / fps_out


def interpolate_rotvecs(rotvecs: Float[np.ndarray, "T *J 3"], fps_in: float,
                        times: Float[np.ndarray, " K"]) -> Float[np.ndarray, "K *J 3"]:
    """Slerp between the two input frames around each time in ``times``."""
    frames = rotvecs.shape[0]
    position = np.clip(np.asarray(times) * fps_in, 0.0, frames - 1)
    lo = np.minimum(np.floor(position).astype(int), frames - 1)
    hi = np.minimum(lo + 1, frames - 1)
    w = position - lo
    flat = rotvecs.reshape(frames, -1, 3).astype(np.float64)
    quats = Rotation.from_rotvec(flat.reshape(-1, 3)).as_quat().reshape(frames, -1, 4)
    out = _slerp(quats[lo], quats[hi], np.broadcast_to(w[:, None], quats[lo].shape[:2]))
    rot = Rotation.from_quat(out.reshape(-1, 4)).as_rotvec()
    return rot.reshape((len(times),) + rotvecs.shape[1:])


def interpolate_linear(values: Float[np.ndarray, "T D"], fps_in: float,
                       times: Float[np.ndarray, " K"]) -> Float[np.ndarray, "K D"]:
    frames = values.shape[0]
    position = np.clip(np.asarray(times) * fps_in, 0.0, frames - 1)
    lo = np.minimum(np.floor(position).astype(int), frames - 1)
    hi = np.minimum(lo + 1, frames - 1)
    w = (position - lo)[:, None]
    return (1.0 - w) * values[lo] + w * values[hi]


def resample(motion: Motion, fps: float = DEFAULT_FPS) -> Motion:
    """The clip at ``fps`` frames per second, covering the same time span."""
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"resample needs a positive, finite fps, got {fps}")
    if abs(motion.fps - fps) < 1e-9:
        return motion
    times = sample_times(motion.num_frames, motion.fps, fps)
    return dataclasses.replace(
        motion, fps=float(fps),
        trans=interpolate_linear(motion.trans.astype(np.float64), motion.fps, times),
        global_orient=interpolate_rotvecs(motion.global_orient, motion.fps, times),
        body_pose=interpolate_rotvecs(motion.body_pose, motion.fps, times),
        source={**motion.source, "resampled_from_fps": float(motion.fps)})
