"""The body's volume as capsules along its bones, for fast 3D collision tests.

Each bone (a parent-child pair of the canonical skeleton, plus the head above the neck)
gets the radius that holds a given share of the rest mesh's vertices nearest to it (40% by
default: the capsules stay inside the flesh, so touching is not penetrating). A scene point
penetrates the body deeper than ``d`` when it lies within ``radius - d`` of a capsule's axis;
sampling each axis every few centimetres and asking a k-d tree over the scene for the point
nearest each sample finds such points with one query per sample instead of one per vertex.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from humanise.body.regions import regions
from humanise.body.skeleton import JOINT_NAMES, PARENTS, joint_index
from humanise.body.types import BodyModel

SPACING = 0.04  # metres between axis samples
# the bones that rest on a seat or lean on a backrest (exempt from the target's points)
SEATED_BONES = frozenset({"spine1", "spine2", "spine3", "left_hip", "right_hip", "left_knee",
                          "right_knee", "neck", "left_collar", "right_collar"})


@dataclasses.dataclass(frozen=True)
class Capsules:
    parent: np.ndarray  # [S] joint index the sample starts from
    child: np.ndarray  # [S] joint index it goes towards (-1: beyond the head)
    fraction: np.ndarray  # [S] position along the bone
    radius: np.ndarray  # [S]
    bone: np.ndarray  # [S] the child joint's name index (for exemptions)

    def samples(self, joints: np.ndarray) -> np.ndarray:
        """Axis samples ``[T, S, 3]`` for posed joints ``[T, 22, 3]``."""
        start = joints[:, self.parent]
        head = joint_index("head")
        end = np.where((self.child >= 0)[None, :, None], joints[:, np.maximum(self.child, 0)],
                       joints[:, [head]] + 0.8 * (joints[:, [head]]
                                                  - joints[:, [joint_index("neck")]]))
        return start + self.fraction[None, :, None] * (end - start)

    def exempt(self, bones: frozenset[str]) -> np.ndarray:
        return np.isin(self.bone, [JOINT_NAMES.index(b) for b in bones])


def _segments(joints: np.ndarray) -> list[tuple[int, int, np.ndarray, np.ndarray]]:
    segs = []
    for child, parent in enumerate(PARENTS):
        if parent >= 0 and np.linalg.norm(joints[child] - joints[parent]) > 0.03:
            segs.append((parent, child, joints[parent], joints[child]))
    head, neck = joint_index("head"), joint_index("neck")
    segs.append((head, -1, joints[head], joints[head] + 0.8 * (joints[head] - joints[neck])))
    return segs


def _along(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    return (points - a) @ ab / max(ab @ ab, 1e-12)


def _distance_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    t = np.clip(_along(points, a, b), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * (b - a)), axis=-1)


def build_capsules(model: BodyModel, share: float = 0.4) -> Capsules:
    reg = regions(model, "proxy")
    vertices = reg.rest_vertices
    import torch

    joints = model.rest_joints()[0].detach().cpu().double().numpy()
    del torch
    segs = _segments(joints)
    dist = np.stack([_distance_to_segment(vertices, a, b) for _, _, a, b in segs], axis=1)
    owner = dist.argmin(axis=1)
    parent, child, fraction, radius, bone = [], [], [], [], []
    for k, (p, c, a, b) in enumerate(segs):
        # the flesh around the middle of the bone (hands and feet beyond the joints would
        # inflate a forearm's or shin's radius)
        t = _along(vertices, a, b)
        mine = dist[(owner == k) & (t > 0.1) & (t < 0.9), k]
        r = float(np.quantile(mine, share)) if len(mine) >= 5 else 0.03
        count = int(np.ceil(np.linalg.norm(b - a) / SPACING)) + 1
        fractions = np.linspace(0.0, 1.0, count)
        parent += [p] * count
        child += [c] * count
        fraction += fractions.tolist()
        radius += [r] * count
        bone += [c if c >= 0 else joint_index("head")] * count
    return Capsules(parent=np.array(parent), child=np.array(child), fraction=np.array(fraction),
                    radius=np.array(radius), bone=np.array(bone))
