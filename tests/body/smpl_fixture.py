"""A small synthetic model file in the SMPL-X ``.npz`` layout (the real one is licence-gated).

A stick figure on SMPL's 22-joint tree, y-up and facing +z like SMPL-X: each joint carries a
small box of vertices skinned rigidly to it; the joint regressor averages the box corners,
shape and pose blend shapes are small random offsets. It exercises the whole SMPL-family
code path (file checks, frame conversion, blend shapes, skinning) without the real model.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from humanise.body.skeleton import PARENTS

# SMPL-like rest joints (metres, y-up, facing +z, the body's left towards +x)
_JOINTS = np.array([
    [0.0, 0.90, 0.0], [0.09, 0.82, 0.0], [-0.09, 0.82, 0.0], [0.0, 1.00, 0.0],
    [0.10, 0.45, 0.0], [-0.10, 0.45, 0.0], [0.0, 1.12, 0.0], [0.10, 0.08, 0.0],
    [-0.10, 0.08, 0.0], [0.0, 1.25, 0.0], [0.10, 0.02, 0.12], [-0.10, 0.02, 0.12],
    [0.0, 1.45, 0.0], [0.07, 1.38, 0.0], [-0.07, 1.38, 0.0], [0.0, 1.58, 0.02],
    [0.17, 1.40, 0.0], [-0.17, 1.40, 0.0], [0.43, 1.40, 0.0], [-0.43, 1.40, 0.0],
    [0.68, 1.40, 0.0], [-0.68, 1.40, 0.0],
])
_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
_BOX_FACES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                       [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def write_smplx_fixture(path: Path, num_betas: int = 10, seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    num_joints = len(PARENTS)
    vertices, faces, weights = [], [], []
    for j, joint in enumerate(_JOINTS):
        vertices.append(joint + 0.03 * _CORNERS)
        faces.append(_BOX_FACES + 8 * j)
        w = np.zeros((8, num_joints))
        w[:, j] = 1.0
        weights.append(w)
    v_template = np.concatenate(vertices)
    num_vertices = len(v_template)
    regressor = np.zeros((num_joints, num_vertices))
    for j in range(num_joints):
        regressor[j, 8 * j: 8 * j + 8] = 1.0 / 8
    kintree = np.stack([np.array(PARENTS), np.arange(num_joints)]).astype(np.int64)
    kintree[0, 0] = 2**32 - 1  # SMPL files store the root's parent as uint32 -1
    np.savez(
        path,
        v_template=v_template,
        f=np.concatenate(faces).astype(np.int64),
        shapedirs=0.01 * rng.normal(size=(num_vertices, 3, num_betas)),
        posedirs=0.001 * rng.normal(size=(num_vertices, 3, (num_joints - 1) * 9)),
        J_regressor=regressor,
        weights=np.concatenate(weights),
        kintree_table=kintree,
    )
    return path
