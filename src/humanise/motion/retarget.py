"""Retargeting by rotation transfer with a rest-pose correction.

A source clip arrives as world rotations ``G_s[t, j]`` of the 22 canonical joints (in the
canonical z-up frame, each mapping the source's rest-pose bone vectors to posed ones), its
pelvis positions in metres and its rest joint positions. For each joint ``j`` with a primary
child ``c`` we take the rotation ``Q_j`` that turns the target's rest bone ``j -> c`` onto
the source's, and pose the target with ``G_t = G_s Q``: every target bone then points where
the source's bone points. The pelvis follows the source's pelvis; a yaw applied first turns
the source's rest pose to face -y, like the canonical rest pose.
"""

from __future__ import annotations

import numpy as np
from jaxtyping import Float
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import JOINT_NAMES, PARENTS, joint_index
from humanise.motion.types import Motion

# The child whose bone a joint's rest correction aligns; None: inherit the parent's.
PRIMARY_CHILD: dict[str, str | None] = {
    "pelvis": None, "left_hip": "left_knee", "right_hip": "right_knee", "spine1": "spine2",
    "left_knee": "left_ankle", "right_knee": "right_ankle", "spine2": "spine3",
    "left_ankle": "left_foot", "right_ankle": "right_foot", "spine3": "neck",
    "left_foot": None, "right_foot": None, "neck": "head", "left_collar": "left_shoulder",
    "right_collar": "right_shoulder", "head": None, "left_shoulder": "left_elbow",
    "right_shoulder": "right_elbow", "left_elbow": "left_wrist", "right_elbow": "right_wrist",
    "left_wrist": None, "right_wrist": None,
}


def minimal_rotation(a: Float[np.ndarray, "*B 3"],
                     b: Float[np.ndarray, "*B 3"]) -> Float[np.ndarray, "*B 3 3"]:
    """The smallest rotation taking direction ``a`` onto direction ``b`` (identity when
    either is zero-length; a half turn about a perpendicular axis when they are opposite)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    shape = np.broadcast_shapes(a.shape, b.shape)
    a = np.broadcast_to(a, shape).reshape(-1, 3)
    b = np.broadcast_to(b, shape).reshape(-1, 3)
    na, nb = np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1)
    ok = (na > 1e-9) & (nb > 1e-9)
    ua = a / np.where(ok, na, 1.0)[:, None]
    ub = b / np.where(ok, nb, 1.0)[:, None]
    axis = np.cross(ua, ub)
    sin = np.linalg.norm(axis, axis=-1)
    cos = np.sum(ua * ub, axis=-1)
    angle = np.arctan2(sin, cos)
    # opposite directions: any axis perpendicular to a
    helper = np.where(np.abs(ua[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    perp = np.cross(ua, helper)
    axis = np.where((sin < 1e-9)[:, None] & (cos < 0)[:, None], perp, axis)
    norm = np.linalg.norm(axis, axis=-1)
    axis = axis / np.where(norm > 1e-12, norm, 1.0)[:, None]
    rotvec = np.where(ok[:, None] & (norm > 1e-12)[:, None], axis * angle[:, None], 0.0)
    return Rotation.from_rotvec(rotvec).as_matrix().reshape(shape[:-1] + (3, 3))


def facing_yaw(rest_joints: Float[np.ndarray, "22 3"]) -> Float[np.ndarray, "3 3"]:
    """The rotation about z that turns a rest pose so its left hip lies towards +x."""
    left = rest_joints[joint_index("left_hip")] - rest_joints[joint_index("right_hip")]
    angle = np.arctan2(left[1], left[0])
    return Rotation.from_rotvec([0.0, 0.0, -angle]).as_matrix()


def rest_corrections(source_rest: Float[np.ndarray, "22 3"],
                     target_rest: Float[np.ndarray, "22 3"]) -> Float[np.ndarray, "22 3 3"]:
    """``Q[j]`` turning the target's rest bone of each joint onto the source's."""
    corrections = np.zeros((len(JOINT_NAMES), 3, 3))
    for j, name in enumerate(JOINT_NAMES):
        child = PRIMARY_CHILD[name]
        if child is None:
            corrections[j] = np.eye(3) if PARENTS[j] < 0 else corrections[PARENTS[j]]
            continue
        c = joint_index(child)
        corrections[j] = minimal_rotation(target_rest[c] - target_rest[j],
                                          source_rest[c] - source_rest[j])
    return corrections


def local_from_global(world: Float[np.ndarray, "T 22 3 3"]) -> Float[np.ndarray, "T 22 3 3"]:
    local = world.copy()
    for j, p in enumerate(PARENTS):
        if p >= 0:
            local[:, j] = np.swapaxes(world[:, p], -1, -2) @ world[:, j]
    return local


def global_from_local(local: Float[np.ndarray, "T 22 3 3"]) -> Float[np.ndarray, "T 22 3 3"]:
    world = local.copy()
    for j, p in enumerate(PARENTS):
        if p >= 0:
            world[:, j] = world[:, p] @ local[:, j]
    return world


def retarget(source_world: Float[np.ndarray, "T 22 3 3"],
             source_pelvis: Float[np.ndarray, "T 3"],
             source_rest: Float[np.ndarray, "22 3"],
             target_rest: Float[np.ndarray, "22 3"],
             *, fps: float, betas: np.ndarray, body_backend: str,
             action: str | None = None, source: dict | None = None,
             turn_to_face: bool = True) -> Motion:
    """A Motion for the target body that follows the source clip (see the module doc).

    ``turn_to_face=False`` trusts the source rest pose to face -y already (SMPL-family
    rest poses do), so identical rest skeletons transfer exactly.
    """
    yaw = facing_yaw(source_rest) if turn_to_face else np.eye(3)
    # turning the rest pose by ``yaw`` keeps the posed world: G d = (G yaw^T)(yaw d)
    turned_rest = source_rest @ yaw.T
    world = source_world @ yaw.T
    world_target = world @ rest_corrections(turned_rest, target_rest)
    local = local_from_global(world_target)
    rotvecs = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_rotvec().reshape(-1, 22, 3)
    return Motion(fps=fps, trans=source_pelvis - target_rest[0], global_orient=rotvecs[:, 0],
                  body_pose=rotvecs[:, 1:], betas=betas, body_backend=body_backend,
                  action=action, source=dict(source or {}))
