"""The motion file format: round trips, K-sample files and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.errors import UserError
from humanise.motion import load, load_motion, load_motions, save_motion, save_motions
from tests.motion.conftest import random_motion


def test_round_trip_keeps_every_field(tmp_path, rng):
    motion = random_motion(rng)
    back = load_motion(save_motion(motion, tmp_path / "m.npz"))
    np.testing.assert_array_equal(back.trans, motion.trans)
    np.testing.assert_array_equal(back.global_orient, motion.global_orient)
    np.testing.assert_array_equal(back.body_pose, motion.body_pose)
    np.testing.assert_array_equal(back.betas, motion.betas)
    assert (back.fps, back.action, back.body_backend, back.source) == (
        motion.fps, motion.action, motion.body_backend, motion.source)


def test_files_are_plain_arrays(tmp_path, rng):
    path = save_motion(random_motion(rng), tmp_path / "m.npz")
    with np.load(path, allow_pickle=False) as data:
        assert {"trans", "global_orient", "body_pose", "betas", "fps"} <= set(data.files)
        assert all(data[k].dtype != object for k in data.files)


def test_k_sample_files(tmp_path, rng):
    motions = [random_motion(rng, action=a) for a in ("walk", "sit", "lie_down")]
    path = save_motions(motions, tmp_path / "k.npz")
    back = load_motions(path)
    assert [m.action for m in back] == ["walk", "sit", "lie_down"]
    np.testing.assert_array_equal(back[2].body_pose, motions[2].body_pose)
    np.testing.assert_array_equal(load_motion(path, 1).trans, motions[1].trans)
    with pytest.raises(UserError, match="out of range"):
        load_motion(path, 3)
    assert len(load_motions(save_motion(motions[0], tmp_path / "one.npz"))) == 1


def test_samples_of_different_lengths_are_refused(tmp_path, rng):
    with pytest.raises(ValueError, match="one length"):
        save_motions([random_motion(rng, 40), random_motion(rng, 41)], tmp_path / "k.npz")


def test_missing_keys_and_bad_values_are_clear_errors(tmp_path, rng):
    partial = tmp_path / "partial.npz"
    np.savez(partial, format_version=1, fps=30.0, trans=np.zeros((5, 3)))
    with pytest.raises(UserError, match="missing global_orient, body_pose, betas"):
        load_motion(partial)
    motion = random_motion(rng)
    motion.trans[3, 1] = np.nan
    with pytest.raises(UserError, match="non-finite"):
        load_motion(save_motion(motion, tmp_path / "nan.npz"))
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(UserError, match="junk.npz: cannot read motion file: not an .npz archive"):
        load_motion(tmp_path / "junk.npz")
    with pytest.raises(UserError, match="no such file"):
        load_motion(tmp_path / "absent.npz")


def test_load_dispatches_on_the_format(tmp_path, rng):
    path = save_motion(random_motion(rng), tmp_path / "m.npz")
    assert load(path, action="sit").action == "sit"
    (tmp_path / "clip.fbx").write_text("x")
    with pytest.raises(UserError, match="unknown motion format"):
        load(tmp_path / "clip.fbx")


def test_rigid_transform_moves_the_pelvis_and_keeps_local_poses(rng):
    motion = random_motion(rng)
    rest_pelvis = np.array([0.0, -0.01, 0.05])
    turn = np.array([[0.0, -1.0, 0.0, 0.5], [1.0, 0.0, 0.0, -2.0], [0.0, 0.0, 1.0, 0.1],
                     [0.0, 0.0, 0.0, 1.0]])
    moved = motion.transformed(turn, rest_pelvis)
    pelvis = motion.trans + rest_pelvis
    expected = pelvis @ turn[:3, :3].T + turn[:3, 3]
    np.testing.assert_allclose(moved.trans + rest_pelvis, expected, atol=1e-5)
    np.testing.assert_array_equal(moved.body_pose, motion.body_pose)
    from scipy.spatial.transform import Rotation

    before = Rotation.from_rotvec(motion.global_orient).as_matrix()
    after = Rotation.from_rotvec(moved.global_orient).as_matrix()
    np.testing.assert_allclose(after, turn[:3, :3] @ before, atol=1e-5)
