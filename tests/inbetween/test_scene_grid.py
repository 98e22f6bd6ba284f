"""The height map the in-betweening sees, on a closed-form room: a floor and one box."""

from __future__ import annotations

import numpy as np

from humanise.inbetween.scene_grid import CELL_M, GRID, SceneRaster
from humanise.scene.labels import NYU40_IDS
from humanise.scene.types import Scene, SceneObject


def box_room() -> Scene:
    """A 6 m floor, and a 40 cm cube (top at 0.45 m) centred at x = 2, y = 0."""
    g = np.arange(-3.0, 3.0, 0.05)
    fx, fy = np.meshgrid(g, g, indexing="ij")
    floor = np.c_[fx.ravel(), fy.ravel(), np.zeros(fx.size)]
    c = np.arange(-0.2, 0.2001, 0.02)
    bx, by, bz = np.meshgrid(c, c, c, indexing="ij")
    cube = np.c_[bx.ravel() + 2.0, by.ravel(), bz.ravel() + 0.25]
    points = np.r_[floor, cube].astype(np.float32)
    instance = np.r_[np.full(len(floor), 1), np.full(len(cube), 2)]
    semantic = np.r_[np.full(len(floor), NYU40_IDS["floor"]),
                     np.full(len(cube), NYU40_IDS["table"])]
    objects = [SceneObject(1, "floor", NYU40_IDS["floor"], np.zeros(3), np.array([6, 6, 0.0]),
                           0.0, np.arange(len(floor))),
               SceneObject(2, "table", NYU40_IDS["table"], np.array([2.0, 0, 0.25]),
                           np.array([0.4, 0.4, 0.4]), 0.0, len(floor) + np.arange(len(cube)))]
    return Scene(points=points, colors=np.zeros((len(points), 3), np.uint8),
                 instance_ids=instance.astype(np.int32), semantic_ids=semantic.astype(np.int16),
                 objects=objects, scene_id="box_room")


def cell_of(local_xy, centre):
    half = GRID * CELL_M / 2
    return tuple(np.floor((np.asarray(local_xy) - centre + half) / CELL_M).astype(int))


def test_the_box_is_where_the_start_frame_puts_it():
    raster = SceneRaster.of(box_room())
    # start at the origin facing +y: the box (world x = 2) lies 2 m to the start's right
    grid = raster.grids(np.zeros((1, 2)), np.array([np.pi / 2]), np.zeros((1, 2)))[0]
    assert grid.shape == (5, GRID, GRID)
    i, j = cell_of((0.0, -2.0), np.zeros(2))
    assert grid[0, i, j] == 1.0  # 5 to 50 cm: the box
    assert grid[1, i, j] == 0.0  # nothing from 50 cm up there
    assert np.isclose(grid[3, i, j], 0.45 / 2.0, atol=0.02)  # its top, in units of 2 m
    ei, ej = cell_of((0.0, 2.0), np.zeros(2))  # the other side: bare floor
    assert grid[0, ei, ej] == 0.0 and grid[4, ei, ej] == 1.0
    assert grid[0].sum() <= 9  # a 40 cm box covers at most 3 x 3 cells of 20 cm


def test_outside_the_room_is_empty():
    raster = SceneRaster.of(box_room())
    grid = raster.grids(np.array([[2.9, 0.0]]), np.array([0.0]), np.array([[3.0, 0.0]]))[0]
    i, _ = cell_of((5.0, 0.0), np.array([3.0, 0.0]))  # world x = 7.9: beyond the floor
    assert grid[4, i].sum() == 0.0
    assert grid[4, cell_of((0.0, 0.0), np.array([3.0, 0.0]))[0]].sum() > 0
