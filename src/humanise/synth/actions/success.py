"""The pieces success tests are made of (each action's spec combines them in ``succeeds``):
a user's question, did the body do what the sentence asked, with that object, without
walking through another one?

- ``beside``: the pelvis within ``WALK_REACH`` of the target's footprint and ``outside``
  it, the body facing its nearest point within ``facing_deg`` (synthesis' own tolerance),
  standing (its lowest foot point within ``STANDING`` of the floor) and clear of every
  object, the target included;
- ``outside``: the pelvis at least ``CLEAR_OF_FOOTPRINT`` outside the target's footprint
  (a body beside an object does not stand in it; the hand actions ask this too);
- ``resting``: the pelvis over the target's seat or lying surface (inside its footprint,
  ``FOOTPRINT_MARGIN`` allowed, and between the surface and ``PELVIS_ABOVE`` above it) and
  no other object inside the body (no point of it more than
  ``measures.PENETRATION_DEPTH`` deep).

The surface height is ``scene.surfaces.support_height``, as in synthesis.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from humanise.scene.normalise import FLOOR
from humanise.scene.surfaces import support_height
from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions.footprint import angle_diff, footprint_distance, footprint_sdf, heading

FOOTPRINT_MARGIN = 0.05  # metres outside the footprint still "over" it (cushion overhang)
PELVIS_ABOVE = (-0.05, 0.40)  # metres: the pelvis joint relative to the surface
WALK_REACH = 0.5  # metres from the footprint
FACING_DEG = 30.0
STANDING = 0.05  # metres between the lowest foot point and the floor (synthesis' support)
# metres the pelvis of a body beside the target stays outside its footprint (the data's
# anchor pelvis: walk >= 0.11, place >= 0.06, open, turn to, jump up >= 0.26)
CLEAR_OF_FOOTPRINT = 0.05


@dataclasses.dataclass(frozen=True)
class Judged:
    """One sample as a success test sees it (scene frame)."""

    joints: np.ndarray  # [T, 22, 3]
    global_orient: np.ndarray  # [T, 3]
    frame: int  # the judged frame: the action's anchor
    vertices: np.ndarray  # [V, 3] the body mesh at ``frame``
    faces: np.ndarray  # [F, 3]
    around: np.ndarray  # the scene points near the body (the inside test's candidates)

    @property
    def pelvis(self) -> np.ndarray:
        return self.joints[self.frame, 0]


class SuccessScene:
    """One case's scene, prepared once for the samples a success test judges."""

    def __init__(self, scene: Scene, target: SceneObject, target_group: list[int],
                 floor_z: float, feet: np.ndarray, tree: Any = None) -> None:
        """``target_group``: the target and what rests on it (touching them is contact);
        ``feet``: the mask of the foot vertices of the meshes it will judge; ``tree``: a
        ``cKDTree`` over the scene's non-floor points when the caller has one."""
        self.target = target
        self.floor_z = floor_z
        self.feet = feet
        self.surface = support_height(scene, target)
        solid = scene.semantic_ids != FLOOR
        self.points = scene.points[solid].astype(np.float64)
        self.nontarget = ~np.isin(scene.instance_ids[solid], target_group)
        self._tree = tree

    @property
    def tree(self) -> Any:
        if self._tree is None:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self.points)
        return self._tree

    def standing(self, sample: Judged) -> bool:
        """The lowest foot point within ``STANDING`` of the floor at the judged frame."""
        return abs(float(sample.vertices[self.feet, 2].min()) - self.floor_z) <= STANDING

    def outside(self, sample: Judged) -> bool:
        """The pelvis at least ``CLEAR_OF_FOOTPRINT`` outside the target's footprint."""
        return bool(footprint_sdf(self.target, sample.pelvis[:2]) >= CLEAR_OF_FOOTPRINT)

    def facing(self, sample: Judged, facing_deg: float = FACING_DEG) -> bool:
        """Facing the nearest point of the target's footprint within ``facing_deg`` (or
        standing over it)."""
        distance, nearest = footprint_distance(self.target, sample.pelvis[None, :2])
        gap = nearest[0] - sample.pelvis[:2]
        towards = float(np.arctan2(gap[1], gap[0]))
        return bool(distance[0] < 1e-6 or angle_diff(
            np.array(heading(sample.global_orient[sample.frame])), towards)
            <= np.radians(facing_deg))

    def within(self, sample: Judged, reach: float) -> bool:
        """The pelvis within ``reach`` of the target's footprint."""
        return bool(footprint_distance(self.target, sample.pelvis[None, :2])[0][0] <= reach)

    def beside(self, sample: Judged, reach: float = WALK_REACH,
               facing_deg: float = FACING_DEG) -> bool:
        """Standing within ``reach`` of the target and out of it, facing it, clear of
        everything (see the module doc)."""
        return (self.within(sample, reach) and self.outside(sample) and self.standing(sample)
                and self.facing(sample, facing_deg) and self.clear_of_others(sample, True))

    def resting(self, sample: Judged) -> bool:
        """Seated or lying on the target's surface, no other object in the body."""
        if self.surface is None:
            return False
        distance, _ = footprint_distance(self.target, sample.pelvis[None, :2])
        height = sample.pelvis[2] - self.surface
        if distance[0] > FOOTPRINT_MARGIN or not PELVIS_ABOVE[0] <= height <= PELVIS_ABOVE[1]:
            return False
        return self.clear_of_others(sample)

    def clear_of_others(self, sample: Judged, target_too: bool = False) -> bool:
        """No point of another object (``target_too``: of any) deeper than
        ``PENETRATION_DEPTH`` inside the body."""
        from humanise.motion import measures  # torch: only where a body is judged

        inside = measures.points_inside(sample.vertices, sample.faces, self.points, self.tree,
                                        sample.around)
        counted = None if target_too else self.nontarget
        return measures.penetration_rate([inside], counted) == 0.0
