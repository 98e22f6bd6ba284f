"""The body's volume as capsules along its bones, for fast 3D collision tests.

Each bone (a parent-child pair of the canonical skeleton, plus the head above the neck and
the hands beyond the wrists) gets the radius that holds a given share of the rest mesh's
vertices nearest to it (40% by default: the capsules stay inside the flesh, so touching is
not penetrating). A scene point penetrates the body deeper than ``d`` when it lies within
``radius - d`` of a capsule's axis; sampling each axis every few centimetres and asking a
k-d tree over the scene for the point nearest each sample finds such points with one query
per sample instead of one per vertex.

How deep is too deep depends on the part (``CollisionRule``): a scene point collides when it
is deeper than ``min(depth, share * radius)`` inside a capsule, i.e. closer to its axis than
the capsule's *core* radius ``radius - min(depth, share * radius)``. A fixed depth alone
(5 cm) is more than a forearm's or a shin's radius, so nothing passing through them would
ever count; with the share (0.3) no scene point comes within 2 cm of any joint.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from humanise.body.skeleton import JOINT_NAMES, PARENTS, joint_index

if TYPE_CHECKING:
    from humanise.body.types import BodyModel

SPACING = 0.04  # metres between axis samples
# bones beyond the skeleton's last joints: (joint, the joint before it, length as a share of
# the bone between them): the head above the neck, the hands beyond the forearms
EXTENSIONS = (("head", "neck", 0.8), ("left_wrist", "left_elbow", 0.55),
              ("right_wrist", "right_elbow", 0.55))


@dataclasses.dataclass(frozen=True)
class CollisionRule:
    """How deep a scene point may lie inside a capsule: ``min(depth, share * radius)``."""

    depth: float = 0.05
    share: float = 0.3

    def core(self, radius: np.ndarray) -> np.ndarray:
        """The radius around the axis that no scene point may enter."""
        return radius - np.minimum(self.depth, self.share * radius)


@dataclasses.dataclass(frozen=True)
class Capsules:
    parent: np.ndarray  # [S] joint index the sample starts from
    child: np.ndarray  # [S] joint index it goes towards (-1: an extension, see EXTENSIONS)
    before: np.ndarray  # [S] for extensions: the joint before ``parent`` (else -1)
    extend: np.ndarray  # [S] for extensions: the length as a share of before -> parent
    fraction: np.ndarray  # [S] position along the bone
    radius: np.ndarray  # [S]
    bone: np.ndarray  # [S] the child joint's name index (for exemptions)

    def samples(self, joints: np.ndarray) -> np.ndarray:
        """Axis samples ``[T, S, 3]`` for posed joints ``[T, 22, 3]``."""
        start = joints[:, self.parent]
        beyond = start + self.extend[None, :, None] * (start - joints[:, np.maximum(self.before,
                                                                                  0)])
        end = np.where((self.child >= 0)[None, :, None], joints[:, np.maximum(self.child, 0)],
                       beyond)
        return start + self.fraction[None, :, None] * (end - start)

    def exempt(self, bones: frozenset[str] | None) -> np.ndarray:
        """``[S]`` the samples of the bones that may touch the target (``None``: all)."""
        if bones is None:
            return np.ones(len(self.radius), dtype=bool)
        return np.isin(self.bone, [JOINT_NAMES.index(b) for b in bones])


@dataclasses.dataclass(frozen=True)
class _Segment:
    parent: int
    child: int  # -1: an extension beyond ``parent``
    before: int
    extend: float
    a: np.ndarray
    b: np.ndarray


def _segments(joints: np.ndarray) -> list[_Segment]:
    segs = []
    for child, parent in enumerate(PARENTS):
        if parent >= 0 and np.linalg.norm(joints[child] - joints[parent]) > 0.03:
            segs.append(_Segment(parent, child, -1, 0.0, joints[parent], joints[child]))
    for name, before_name, share in EXTENSIONS:
        j, before = joint_index(name), joint_index(before_name)
        segs.append(_Segment(j, -1, before, share, joints[j],
                             joints[j] + share * (joints[j] - joints[before])))
    return segs


def _along(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    return (points - a) @ ab / max(ab @ ab, 1e-12)


def _distance_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    t = np.clip(_along(points, a, b), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * (b - a)), axis=-1)


def build_capsules(model: BodyModel, share: float = 0.4) -> Capsules:
    from humanise.body.regions import regions  # torch: only where a body is posed

    vertices = regions(model, "proxy").rest_vertices
    joints = model.rest_joints()[0].detach().cpu().double().numpy()
    segs = _segments(joints)
    dist = np.stack([_distance_to_segment(vertices, s.a, s.b) for s in segs], axis=1)
    owner = dist.argmin(axis=1)
    columns: dict[str, list] = {name: [] for name in ("parent", "child", "before", "extend",
                                                      "fraction", "radius", "bone")}
    for k, seg in enumerate(segs):
        # the flesh around the middle of the bone (hands and feet beyond the joints would
        # inflate a forearm's or shin's radius)
        t = _along(vertices, seg.a, seg.b)
        mine = dist[(owner == k) & (t > 0.1) & (t < 0.9), k]
        r = float(np.quantile(mine, share)) if len(mine) >= 5 else 0.03
        count = int(np.ceil(np.linalg.norm(seg.b - seg.a) / SPACING)) + 1
        for name, value in (("parent", seg.parent), ("child", seg.child),
                            ("before", seg.before), ("extend", seg.extend), ("radius", r),
                            ("bone", seg.child if seg.child >= 0 else seg.parent)):
            columns[name] += [value] * count
        columns["fraction"] += np.linspace(0.0, 1.0, count).tolist()
    return Capsules(**{name: np.array(values) for name, values in columns.items()})
