"""Fronts that face into the room.

``boxes.estimate_front`` reads an object's front from its shape: the back (of a chair, a
sofa, a bed) is where the upper points gather. An open piece has no such signal (a
bookshelf's shelves fill its box evenly), and the rule may then turn it to face the wall it
stands against. Furniture stands with its back to a wall, not its front: ``face_into_room``
turns an object round (yaw + pi) when the room's wall is right in front of it (wall points
within ``PROBE_RADIUS`` of the point ``WALL_GAP`` beyond its front face) and its back is
free. The walls are the points of class wall and of objects labelled as the room's shell
(``labels.is_wall``), between ``BAND`` metres above the scene's lowest point.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from jaxtyping import Float, Int
from scipy.spatial import cKDTree

from humanise.scene.labels import NYU40_IDS, is_wall
from humanise.scene.types import SceneObject

WALL_GAP = 0.05  # metres beyond the box's face
PROBE_RADIUS = 0.2
BAND = (0.3, 1.8)  # metres above the scene's lowest point: walls, not floor or ceiling


def face_into_room(objects: list[SceneObject], points: Float[np.ndarray, "N 3"],
                   semantic_ids: Int[np.ndarray, " N"], instance_ids: Int[np.ndarray, " N"]
                   ) -> list[SceneObject]:
    """``objects`` with every front that faces a wall its back does not turned round."""
    walls = [o.id for o in objects if is_wall(o.label, o.nyu40)]
    shell = (semantic_ids == NYU40_IDS["wall"]) | np.isin(instance_ids, walls)
    low = float(points[:, 2].min()) if len(points) else 0.0
    height = points[:, 2] - low
    shell &= (height >= BAND[0]) & (height <= BAND[1])
    if not shell.any():
        return objects
    tree = cKDTree(points[shell, :2].astype(np.float64))

    def blocked(xy: np.ndarray) -> bool:
        return bool(tree.query_ball_point(xy, PROBE_RADIUS, return_length=True) > 0)

    out = []
    for obj in objects:
        if obj.front is not None and not is_wall(obj.label, obj.nyu40):
            front = np.asarray(obj.front[:2], np.float64)
            reach = obj.size[1] / 2 + WALL_GAP  # the front is the box's local -y
            centre = np.asarray(obj.center[:2], np.float64)
            if blocked(centre + reach * front) and not blocked(centre - reach * front):
                obj = dataclasses.replace(obj, front=-np.asarray(obj.front),
                                          yaw=float(np.arctan2(np.sin(obj.yaw + np.pi),
                                                               np.cos(obj.yaw + np.pi))))
        out.append(obj)
    return out
