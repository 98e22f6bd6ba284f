"""A closed-form room for the standing check: a 10 m floor, a solid block (a bed, 45 cm
high) at the origin, a table (top at 75 cm on four legs) at x = 3 and a closed cabinet
(1.2 m high) at x = -3; bodies standing, lying and outside it."""

from __future__ import annotations

import numpy as np

from humanise.motion.types import Motion
from humanise.scene.labels import NYU40_IDS
from humanise.scene.types import Scene, SceneObject

STEP = 0.04


def _grid(a: tuple[float, float], b: tuple[float, float]) -> np.ndarray:
    u = np.arange(a[0], a[1] + 1e-9, STEP)
    v = np.arange(b[0], b[1] + 1e-9, STEP)
    return np.stack(np.meshgrid(u, v, indexing="ij"), -1).reshape(-1, 2)


def _box_faces(centre, size, top_only_legs: bool = False) -> np.ndarray:
    """Surface points of a box: its top and four sides (a table: its top and four legs)."""
    (cx, cy), (sx, sy, sz) = centre, size
    top = _grid((cx - sx / 2, cx + sx / 2), (cy - sy / 2, cy + sy / 2))
    faces = [np.c_[top, np.full(len(top), sz)]]
    if top_only_legs:
        for dx in (-1, 1):
            for dy in (-1, 1):
                z = np.arange(0.0, sz, STEP)
                faces.append(np.c_[np.full(len(z), cx + dx * (sx / 2 - 0.05)),
                                   np.full(len(z), cy + dy * (sy / 2 - 0.05)), z])
        return np.concatenate(faces)
    for axis, half, other in ((0, sx / 2, (cy - sy / 2, cy + sy / 2)),
                              (1, sy / 2, (cx - sx / 2, cx + sx / 2))):
        side = _grid(other, (0.0, sz))
        for sign in (-1, 1):
            fixed = (cx if axis == 0 else cy) + sign * half
            xyz = (np.c_[np.full(len(side), fixed), side] if axis == 0
                   else np.c_[side[:, 0], np.full(len(side), fixed), side[:, 1]])
            faces.append(xyz)
    return np.concatenate(faces)


PIECES = (("bed", (0.0, 0.0), (1.2, 1.2, 0.45), False),
          ("table", (3.0, 0.0), (1.2, 0.8, 0.75), True),
          ("cabinet", (-3.0, 0.0), (0.7, 0.6, 1.2), False))


def standing_room() -> Scene:
    floor = _grid((-5.0, 5.0), (-5.0, 5.0))
    parts = [np.c_[floor, np.zeros(len(floor))]]
    objects = [SceneObject(1, "floor", NYU40_IDS["floor"], np.zeros(3),
                           np.array([10.0, 10.0, 0.0]), 0.0, np.arange(len(floor)))]
    semantic = [np.full(len(floor), NYU40_IDS["floor"])]
    count = len(floor)
    for k, (label, centre, size, legs) in enumerate(PIECES):
        points = _box_faces(centre, size, legs)
        parts.append(points)
        semantic.append(np.full(len(points), NYU40_IDS[label]))
        objects.append(SceneObject(k + 2, label, NYU40_IDS[label],
                                   np.array([*centre, size[2] / 2]), np.array(size), 0.0,
                                   count + np.arange(len(points))))
        count += len(points)
    points = np.concatenate(parts).astype(np.float32)
    instance = np.concatenate([np.full(len(p), k + 1) for k, p in enumerate(parts)])
    return Scene(points=points, colors=np.zeros((len(points), 3), np.uint8),
                 instance_ids=instance.astype(np.int32),
                 semantic_ids=np.concatenate(semantic).astype(np.int16), objects=objects,
                 scene_id="standing_room")


def body_at(model, x: float, y: float, lying_on: float | None = None) -> Motion:
    """One frame of the rest pose standing on the floor at (x, y), or lying on its back at
    height ``lying_on`` (the body's length along x)."""
    import torch

    from humanise.geometry.rotations import matrix_to_axis_angle

    betas = model.default_betas(1)
    rest = model.rest_joints(betas)[0].detach().double().numpy()
    orient = np.zeros(3)
    if lying_on is None:
        trans = np.array([x, y, -rest[:, 2].min() + 0.03]) - np.r_[rest[0, :2], 0.0]
    else:  # head along +x, face up: body z (up) to world x, body -y (front) to world z
        turn = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        orient = matrix_to_axis_angle(torch.as_tensor(turn)).numpy()
        trans = np.array([x, y, lying_on + 0.12]) - rest[0]
    return Motion(fps=30.0, trans=trans[None], global_orient=orient[None],
                  body_pose=np.zeros((1, 21, 3)), betas=betas[0].detach().numpy())
