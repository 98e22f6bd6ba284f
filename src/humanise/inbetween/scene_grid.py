"""What the in-betweening sees of the room: a height map around the start and the end.

``SceneRaster.of(scene)`` bins the scene's points once on a fine horizontal grid
(``RASTER_M``) into channels, heights above the floor:

0. anything between 5 and 50 cm (seats, low tables, the feet's level),
1. anything between 50 cm and 1 m (table tops, the hands' level),
2. anything between 1 m and 1.9 m (shelves, walls: the head's level),
3. the highest point, in units of 2 m (clipped to 1),
4. the floor (any point at all: inside the room).

``SceneRaster.grids`` then reads ``GRID`` x ``GRID`` cells of ``CELL_M`` (6.4 m square)
centred between the start and the end of each request, in its start frame
(``humanise.inbetween.frames``), a cell taking the maximum of the 2 x 2 positions it
holds: the networks' scene input ``[B, 5, GRID, GRID]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from jaxtyping import Float

from humanise.scene.normalise import floor_height
from humanise.scene.types import Scene

RASTER_M = 0.05
GRID = 32
CELL_M = 0.2
CHANNELS = 5
BANDS = ((0.05, 0.5), (0.5, 1.0), (1.0, 1.9))
TOP_SCALE_M = 2.0


@dataclass(frozen=True)
class SceneRaster:
    origin: Float[np.ndarray, " 2"]
    raster: Float[np.ndarray, "C X Y"]
    floor_z: float

    @classmethod
    def of(cls, scene: Scene) -> SceneRaster:
        floor_z = floor_height(scene)
        points = scene.points.astype(np.float64)
        origin = points[:, :2].min(0) - RASTER_M
        index = np.floor((points[:, :2] - origin) / RASTER_M).astype(np.int64)
        shape = index.max(0) + 2
        raster = np.zeros((CHANNELS, *shape), np.float32)
        height = points[:, 2] - floor_z
        for channel, (low, high) in enumerate(BANDS):
            inside = (height >= low) & (height < high)
            raster[channel, index[inside, 0], index[inside, 1]] = 1.0
        np.maximum.at(raster[3], (index[:, 0], index[:, 1]),
                      np.clip(height / TOP_SCALE_M, 0.0, 1.0).astype(np.float32))
        raster[4, index[:, 0], index[:, 1]] = 1.0
        return cls(origin, raster, floor_z)

    def grids(self, origin_xy: Float[np.ndarray, "B 2"], yaw: Float[np.ndarray, " B"],
              centre: Float[np.ndarray, "B 2"]) -> Float[np.ndarray, "B 5 G G"]:
        """Each request's grid: start frame at world ``origin_xy`` turned by ``yaw``, the
        grid centred on ``centre`` (start-frame x, y)."""
        half = GRID * CELL_M / 2
        fine = (np.arange(2 * GRID) + 0.5) * (CELL_M / 2) - half  # 2 x 2 per cell
        gx, gy = np.meshgrid(fine, fine, indexing="ij")
        local = np.stack([gx, gy], -1)[None] + centre[:, None, None]  # [B, 2G, 2G, 2]
        c, s = np.cos(yaw)[:, None, None], np.sin(yaw)[:, None, None]
        world_x = origin_xy[:, 0, None, None] + c * local[..., 0] - s * local[..., 1]
        world_y = origin_xy[:, 1, None, None] + s * local[..., 0] + c * local[..., 1]
        ix = np.floor((world_x - self.origin[0]) / RASTER_M).astype(np.int64)
        iy = np.floor((world_y - self.origin[1]) / RASTER_M).astype(np.int64)
        within = (ix >= 0) & (iy >= 0) & (ix < self.raster.shape[1]) & (iy < self.raster.shape[2])
        values = self.raster[:, np.where(within, ix, 0), np.where(within, iy, 0)]
        values = values * within[None]  # [C, B, 2G, 2G]; outside the raster: nothing
        batch = len(origin_xy)
        pooled = values.reshape(CHANNELS, batch, GRID, 2, GRID, 2).max(axis=(3, 5))
        return np.ascontiguousarray(pooled.transpose(1, 0, 2, 3))
