"""AMASS import: exact onto the SMPL-X backend, retargeted onto anny, clear errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import PARENTS, Y_UP_TO_Z_UP, joint_index
from humanise.errors import UserError
from humanise.motion.amass import import_amass, read_amass
from humanise.motion.measures import measure, pose
from tests.motion.amass_fixture import write_poses, write_stageii

C = np.array(Y_UP_TO_Z_UP)


def amass_joints(path, model) -> np.ndarray:
    """World joints the way AMASS defines them: SMPL forward kinematics in model (y-up)
    coordinates, ``root_orient`` placing the body in the z-up world, pelvis at trans + J0."""
    clip = read_amass(path)
    betas = torch.zeros(1, model.num_betas, dtype=model.dtype)
    betas[0] = torch.as_tensor(clip["betas"][: model.num_betas])
    rest = model.rest_joints(betas)[0].numpy() @ C  # canonical -> model coordinates
    frames = len(clip["trans"])
    local = Rotation.from_rotvec(np.concatenate(
        [clip["root_orient"][:, None], clip["pose_body"].reshape(frames, 21, 3)], 1
    ).reshape(-1, 3)).as_matrix().reshape(frames, 22, 3, 3)
    world = local.copy()
    pos = np.zeros((frames, 22, 3))
    pos[:, 0] = clip["trans"] + rest[0]
    for j, p in enumerate(PARENTS):
        if p >= 0:
            world[:, j] = world[:, p] @ local[:, j]
            pos[:, j] = pos[:, p] + world[:, p] @ (rest[j] - rest[p])
    return pos


def test_exact_onto_the_smplx_backend(tmp_path, rng, smplx_fixture_model):
    betas = np.concatenate([rng.normal(size=10), np.zeros(6)])
    path = write_stageii(tmp_path / "clip_stageii.npz", frames=61, fps=30.0, betas=betas,
                         rng=rng, random_pose=True)
    motion = import_amass(path, smplx_fixture_model)
    assert motion.num_frames == 61 and motion.body_backend == "smplx"
    np.testing.assert_allclose(motion.betas, betas[:10], atol=1e-6)
    ours = pose(motion, smplx_fixture_model, "markers").joints
    np.testing.assert_allclose(ours, amass_joints(path, smplx_fixture_model), atol=1e-5)


def test_smplh_poses_files_read_the_same_fields(tmp_path):
    clip = read_amass(write_poses(tmp_path / "a_poses.npz"))
    assert clip["model"] == "smplh" and clip["fps"] == 120.0
    assert clip["pose_body"].shape == (241, 63) and clip["root_orient"].shape == (241, 3)


@pytest.mark.parametrize("writer, fps, frames", [(write_stageii, 60.0, 121),
                                                 (write_poses, 120.0, 241)])
def test_onto_anny_resampled_grounded_upright(tmp_path, anny_model, writer, fps, frames):
    path = writer(tmp_path / ("a_stageii.npz" if fps == 60 else "a_poses.npz"))
    motion = import_amass(path, anny_model, action="walk")
    assert motion.fps == 30.0 and motion.num_frames == 61 and motion.action == "walk"
    stats = measure(motion, anny_model)
    assert abs(stats["min_foot_height_m"]) < 0.01
    joints = pose(motion, anny_model, "markers").joints
    trunk = joints[:, joint_index("neck")] - joints[:, 0]
    assert (trunk[:, 2] / np.linalg.norm(trunk, axis=-1)).min() > 0.95  # upright
    # the clip drifts 0.5 m/s along world +y; the retargeted pelvis follows
    assert (joints[-1, 0] - joints[0, 0])[1] == pytest.approx(1.0, abs=0.02)
    assert motion.source["nominal_rest"] is True  # no SMPL-X model files here


def test_bad_files_are_one_clear_line(tmp_path):
    missing = tmp_path / "m.npz"
    np.savez(missing, trans=np.zeros((40, 3)))
    with pytest.raises(UserError, match="needs 'root_orient' and 'pose_body', or 'poses'"):
        read_amass(missing)
    nan = write_stageii(tmp_path / "nan_stageii.npz")
    data = dict(np.load(nan))
    data["trans"][5, 0] = np.inf
    np.savez(nan, **data)
    with pytest.raises(UserError, match="non-finite"):
        read_amass(nan)
    short = write_stageii(tmp_path / "short_stageii.npz", frames=30, fps=60.0)
    with pytest.raises(UserError, match="clip too short"):
        import_amass(short, None)  # type: ignore[arg-type]
    shapes = write_stageii(tmp_path / "shape_stageii.npz")
    data = dict(np.load(shapes))
    data["pose_body"] = data["pose_body"][:-1]
    np.savez(shapes, **data)
    with pytest.raises(UserError, match="pose_body.* has shape \\[120, 63\\]"):
        read_amass(shapes)
