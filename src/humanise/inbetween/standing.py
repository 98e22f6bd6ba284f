"""Does a given body stand in this scene? The check on in-betweening's start and end.

A body taken from another scene (or placed by hand) lands off the floor or inside the
furniture. Scene point clouds are surfaces, so "inside" is read from the surfaces above
the body's parts: ``lowest`` holds, per 5 cm cell, the lowest furniture surface more than
8 cm above the floor (walls and floor left out). A part lies *under a low surface* when
every cell of the 25 cm square around it holds a surface 3 cm to ``LOW_M`` above it: the
interior of a bed, a sofa, a cabinet, not beside one (a side's cells hold points down to
the floor) and not under a desk top or a shelf higher than that.

- the pelvis under a low surface: the body is inside that piece of furniture;
- both feet under a low surface while the body is upright and its pelvis does not rest on
  a surface (seated or lying bodies' feet may tuck under a cushion or an armrest):
  standing in a bed or a sofa.

Bodies our synthesis accepted, seated, lying and touching their targets, pass (measured on
the real-room and unseen procedural test sets: docs/results.md).
"""

from __future__ import annotations

import numpy as np

from humanise.body.skeleton import joint_index
from humanise.model.objects import STRUCTURE
from humanise.scene.floor_map import FloorMap
from humanise.scene.labels import is_wall
from humanise.scene.normalise import FLOOR, floor_height
from humanise.scene.types import Scene, SceneObject

CELL_M = 0.05
AROUND_CELLS = 2
"""A part is in something's interior when the 5 x 5 cells (25 cm) around it are covered."""
LOW_M = 0.6
ABOVE_M = 0.03
FOOT_LEVEL_M = 0.08
RESTING_M = 0.4
"""A pelvis at most this far above the surface under it rests on it (sits or lies) ..."""
SINK_M = 0.15
"""... or at most this far below it (sunk into a cushion)."""
UPRIGHT_M = 0.35
"""A head this far above the pelvis: the body is not lying (a lying body's feet may rest
under a cushion's edge)."""
FEET = tuple(joint_index(name) for name in ("left_foot", "right_foot"))
HEAD = joint_index("head")


class StandingPlace:
    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.floor = FloorMap.from_scene(scene)
        self.floor_z = floor_height(scene)
        furniture = scene.semantic_ids != FLOOR
        for obj in scene.objects:
            if is_wall(obj.label, obj.nyu40):
                furniture[obj.point_indices] = False  # walls: the floor map's job
        points = scene.points[furniture].astype(np.float64)
        self.origin = scene.points[:, :2].min(0) - CELL_M
        shape = (np.floor((scene.points[:, :2].max(0) - self.origin) / CELL_M) + 2).astype(int)
        self.lowest = np.full(shape, np.inf)
        height = points[:, 2] - self.floor_z
        up = height > FOOT_LEVEL_M
        index = np.floor((points[up, :2] - self.origin) / CELL_M).astype(np.int64)
        np.minimum.at(self.lowest, (index[:, 0], index[:, 1]), height[up])

    def problem(self, joints: np.ndarray) -> str | None:
        """Why a body of joints ``[22, 3]`` does not stand here, or None."""
        pelvis = joints[0]
        if self.floor is not None and not self.floor.inside(pelvis[None, :2])[0]:
            return (f"the body stands outside the room at x, y = "
                    f"{np.round(pelvis[:2], 2).tolist()}")
        if self._under_low_surface(pelvis):
            return f"the body is inside the {self._name_at(pelvis)}"
        upright = joints[HEAD, 2] - pelvis[2] > UPRIGHT_M
        if upright and not self._resting(pelvis) and all(
                self._under_low_surface(joints[f]) for f in FEET):
            return f"the body's feet are inside the {self._name_at(joints[FEET[0]])}"
        return None

    def _cells(self, point: np.ndarray) -> np.ndarray | None:
        """Heights above ``point`` of the lowest surfaces in the cells around it."""
        i, j = np.floor((point[:2] - self.origin) / CELL_M).astype(int)
        r = AROUND_CELLS
        if not (r <= i < self.lowest.shape[0] - r and r <= j < self.lowest.shape[1] - r):
            return None
        return self.lowest[i - r:i + r + 1, j - r:j + r + 1] - (point[2] - self.floor_z)

    def _under_low_surface(self, point: np.ndarray) -> bool:
        above = self._cells(point)
        return above is not None and bool(((above > ABOVE_M) & (above < LOW_M)).all())

    def _resting(self, pelvis: np.ndarray) -> bool:
        above = self._cells(pelvis)
        return above is not None and bool(((above <= SINK_M) & (above >= -RESTING_M)).any())

    def _name_at(self, point: np.ndarray) -> str:
        """The furniture whose footprint holds ``point`` (the smallest), for the message."""
        holding = [o for o in self.scene.objects
                   if o.nyu40 not in STRUCTURE and _in_footprint(o, point)]
        if not holding:
            return "furniture"
        obj = min(holding, key=lambda o: o.size[0] * o.size[1])
        return f"{obj.label} (object {obj.id})"


def _in_footprint(obj: SceneObject, point: np.ndarray) -> bool:
    c, s = np.cos(obj.yaw), np.sin(obj.yaw)
    dx, dy = point[0] - obj.center[0], point[1] - obj.center[1]
    local = np.array([c * dx + s * dy, -s * dx + c * dy])
    return bool((np.abs(local) <= obj.size[:2] / 2).all())
