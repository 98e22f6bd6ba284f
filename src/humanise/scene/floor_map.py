"""Where the room's floor is, seen from above: is a point inside the room?

``FloorMap.from_scene`` rasterises the floor's points (NYU40 ``floor``) on a horizontal
grid of ``cell`` metres, then closes the gaps a sparse sampling leaves (a dilation by
``close`` cells followed by an erosion by as many, so the map does not grow past the
walls). A horizontal position is inside the room when it falls in a floor cell. A body
whose centre is off the floor has walked through a wall, or started outside the room: the
evaluation's ``outside_room_rate`` counts such frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from jaxtyping import Bool, Float
from scipy import ndimage

from humanise.scene.normalise import FLOOR
from humanise.scene.types import Scene

CELL_M = 0.1
CLOSE_CELLS = 2


@dataclass(frozen=True)
class FloorMap:
    origin: Float[np.ndarray, " 2"]
    """x, y of the corner of cell (0, 0)."""
    cell: float
    floor: Bool[np.ndarray, "X Y"]
    """Cells that hold floor."""

    @classmethod
    def from_scene(cls, scene: Scene, cell: float = CELL_M,
                   close: int = CLOSE_CELLS) -> FloorMap | None:
        """The scene's floor map; None when it has no floor points."""
        xy = scene.points[scene.semantic_ids == FLOOR, :2].astype(np.float64)
        if not len(xy):
            return None
        pad = close + 1
        origin = xy.min(0) - pad * cell
        index = np.floor((xy - origin) / cell).astype(np.int64)
        floor = np.zeros(index.max(0) + pad + 1, dtype=bool)
        floor[index[:, 0], index[:, 1]] = True
        if close > 0:
            floor = ndimage.binary_closing(floor, np.ones((3, 3), bool), iterations=close)
        return cls(origin, cell, floor)

    def inside(self, xy: Float[np.ndarray, "N 2"]) -> Bool[np.ndarray, " N"]:
        """Whether each horizontal position stands on the floor."""
        index = np.floor((np.asarray(xy, np.float64) - self.origin) / self.cell)
        index = index.astype(np.int64)
        within = ((index >= 0) & (index < self.floor.shape)).all(-1)
        out = np.zeros(len(index), dtype=bool)
        out[within] = self.floor[index[within, 0], index[within, 1]]
        return out
