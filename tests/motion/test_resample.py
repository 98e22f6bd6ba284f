"""Resampling is real resampling: slerp for rotations, linear for translation."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from humanise.motion import Motion, resample
from humanise.motion.resample import sample_times


def analytic(times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A clip with constant angular velocity about fixed axes and constant velocity: slerp
    and linear interpolation reproduce it exactly between samples."""
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    start = Rotation.from_rotvec([0.3, -0.2, 0.1])
    orient = (Rotation.from_rotvec(np.outer(1.7 * times, axis)) * start).as_rotvec()
    pose = np.stack([Rotation.from_rotvec(np.outer((0.2 + 0.05 * j) * times,
                                                   np.roll(axis, j % 3))).as_rotvec()
                     for j in range(21)], axis=1)
    trans = np.outer(times, [1.2, -0.4, 0.05]) + [0.1, 0.2, 0.9]
    return trans, orient, pose


def test_120_fps_to_30_fps_matches_the_analytic_motion():
    times = np.arange(241) / 120.0  # 2 s
    trans, orient, pose = analytic(times)
    motion = Motion(fps=120.0, trans=trans, global_orient=orient, body_pose=pose,
                    betas=np.zeros(6))
    out = resample(motion, 30.0)
    assert out.fps == 30.0 and out.num_frames == 61
    t_trans, t_orient, t_pose = analytic(np.arange(61) / 30.0)
    np.testing.assert_allclose(out.trans, t_trans, atol=1e-5)
    angle = (Rotation.from_rotvec(out.global_orient).inv() * Rotation.from_rotvec(t_orient))
    assert np.abs(angle.magnitude()).max() < 1e-5


def test_off_grid_rates_are_interpolated_not_strided():
    # 100 fps: samples at 1/30 s fall between input frames; a stride would give 33.3 fps
    times = np.arange(101) / 100.0
    trans, orient, pose = analytic(times)
    motion = Motion(fps=100.0, trans=trans, global_orient=orient, body_pose=pose,
                    betas=np.zeros(6))
    out = resample(motion)
    assert out.num_frames == 31  # 1 s at 30 fps, both ends included
    t_trans, t_orient, t_pose = analytic(np.arange(31) / 30.0)
    np.testing.assert_allclose(out.trans, t_trans, atol=1e-5)
    rel = Rotation.from_rotvec(out.body_pose.reshape(-1, 3)).inv() * Rotation.from_rotvec(
        t_pose.reshape(-1, 3))
    assert rel.magnitude().max() < 1e-5
    assert out.source["resampled_from_fps"] == 100.0


def test_slerp_takes_the_short_way():
    # 350 deg about z then 10 deg: the short way passes 0, not 180
    orient = np.array([[0, 0, np.radians(-10.0)], [0, 0, np.radians(10.0)]])
    motion = Motion(fps=10.0, trans=np.zeros((2, 3)), global_orient=orient,
                    body_pose=np.zeros((2, 21, 3)), betas=np.zeros(6))
    mid = resample(motion, 20.0).global_orient[1]
    assert np.abs(mid).max() < 1e-6


def test_sample_times_stay_inside_the_clip():
    times = sample_times(frames=50, fps_in=24.0, fps_out=30.0)
    assert times[-1] <= 49 / 24.0 + 1e-9 and np.allclose(np.diff(times), 1 / 30.0)
