"""Rotation transfer with rest-pose correction: bones point where the source's point."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import PARENTS, joint_index
from humanise.motion.retarget import (
    PRIMARY_CHILD,
    facing_yaw,
    global_from_local,
    minimal_rotation,
    retarget,
)

# a T-pose-like rest skeleton (canonical frame), and an A-pose variant of it
T_POSE = np.array([
    [0.0, 0.0, 0.9], [0.09, 0.0, 0.82], [-0.09, 0.0, 0.82], [0.0, 0.0, 1.0],
    [0.1, 0.0, 0.45], [-0.1, 0.0, 0.45], [0.0, 0.0, 1.12], [0.1, 0.0, 0.08],
    [-0.1, 0.0, 0.08], [0.0, 0.0, 1.25], [0.1, -0.12, 0.02], [-0.1, -0.12, 0.02],
    [0.0, 0.0, 1.45], [0.07, 0.0, 1.38], [-0.07, 0.0, 1.38], [0.0, -0.02, 1.58],
    [0.17, 0.0, 1.4], [-0.17, 0.0, 1.4], [0.43, 0.0, 1.4], [-0.43, 0.0, 1.4],
    [0.68, 0.0, 1.4], [-0.68, 0.0, 1.4],
])


def a_pose() -> np.ndarray:
    rest = T_POSE.copy()
    for side, sign in (("left", 1.0), ("right", -1.0)):
        shoulder = rest[joint_index(f"{side}_shoulder")]
        drop = Rotation.from_rotvec([0.0, sign * np.radians(45.0), 0.0]).as_matrix()
        for name in ("elbow", "wrist"):
            j = joint_index(f"{side}_{name}")
            rest[j] = shoulder + drop @ (T_POSE[j] - shoulder)
    return rest * 0.9  # a smaller body too


def fk(world: np.ndarray, rest: np.ndarray, pelvis: np.ndarray) -> np.ndarray:
    pos = np.zeros(world.shape[:2] + (3,))
    pos[:, 0] = pelvis
    for j, p in enumerate(PARENTS):
        if p >= 0:
            pos[:, j] = pos[:, p] + world[:, p] @ (rest[j] - rest[p])
    return pos


def random_world(rng: np.random.Generator, frames: int = 6) -> np.ndarray:
    local = Rotation.from_rotvec(rng.normal(scale=0.6, size=(frames * 22, 3))).as_matrix()
    return global_from_local(local.reshape(frames, 22, 3, 3))


unit = st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=60, deadline=None)
@given(unit, unit)
def test_minimal_rotation_maps_a_onto_b(a, b):
    a, b = np.array(a), np.array(b)
    rot = minimal_rotation(a, b)
    np.testing.assert_allclose(rot @ (a / np.linalg.norm(a)), b / np.linalg.norm(b), atol=1e-9)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-9)
    # minimal: the axis is perpendicular to both
    axis = Rotation.from_matrix(rot).as_rotvec()
    assert abs(axis @ a) < 1e-6 and abs(axis @ b) < 1e-6


def test_minimal_rotation_of_opposite_and_zero_vectors():
    rot = minimal_rotation(np.array([0.0, 0, 1]), np.array([0.0, 0, -2]))
    np.testing.assert_allclose(rot @ [0, 0, 1], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(minimal_rotation(np.zeros(3), np.ones(3)), np.eye(3))


def test_self_retarget_is_the_identity(rng):
    world = random_world(rng)
    pelvis = rng.normal(size=(len(world), 3))
    motion = retarget(world, pelvis, T_POSE, T_POSE, fps=30.0, betas=np.zeros(6),
                      body_backend="anny")
    local = Rotation.from_rotvec(np.concatenate([motion.global_orient[:, None],
                                                 motion.body_pose], 1).reshape(-1, 3))
    back = global_from_local(local.as_matrix().reshape(world.shape))
    np.testing.assert_allclose(back, world, atol=1e-5)
    np.testing.assert_allclose(motion.trans + T_POSE[0], pelvis, atol=1e-5)


def test_bones_follow_the_source_across_rest_poses(rng):
    world = random_world(rng)
    source_pos = fk(world, T_POSE, T_POSE[0] + np.zeros((len(world), 3)))
    target_rest = a_pose()
    motion = retarget(world, source_pos[:, 0], T_POSE, target_rest, fps=30.0,
                      betas=np.zeros(6), body_backend="anny")
    local = Rotation.from_rotvec(np.concatenate([motion.global_orient[:, None],
                                                 motion.body_pose], 1).reshape(-1, 3))
    target_world = global_from_local(local.as_matrix().reshape(world.shape))
    target_pos = fk(target_world, target_rest, motion.trans + target_rest[0])
    for name, child in PRIMARY_CHILD.items():
        if child is None:
            continue
        j, c = joint_index(name), joint_index(child)
        a = target_pos[:, c] - target_pos[:, j]
        b = source_pos[:, c] - source_pos[:, j]
        cos = np.sum(a * b, -1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
        assert cos.min() > 1 - 1e-9, name


def test_a_source_facing_elsewhere_is_turned_to_face_minus_y():
    quarter = Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix()
    rest = T_POSE @ quarter.T  # this skeleton faces +x at rest
    yaw = facing_yaw(rest)
    left = (rest[joint_index("left_hip")] - rest[joint_index("right_hip")]) @ yaw.T
    np.testing.assert_allclose(left / np.linalg.norm(left), [1, 0, 0], atol=1e-9)
    # standing still in its rest pose, the retargeted body faces where the source faced
    world = np.broadcast_to(np.eye(3), (1, 22, 3, 3)).copy()
    motion = retarget(world, rest[:1, :], rest, T_POSE, fps=30.0, betas=np.zeros(6),
                      body_backend="anny")
    turn = Rotation.from_rotvec(motion.global_orient[0]).as_matrix()
    np.testing.assert_allclose(turn @ [0, -1, 0], quarter @ [0, -1, 0], atol=1e-6)
