"""Horizontal surfaces of objects: where one sits, lies or puts things."""

from __future__ import annotations

import numpy as np

from humanise.geometry.polygons import convex_overlap
from humanise.scene.types import Scene, SceneObject

_STRUCTURE = frozenset({"wall", "floor", "ceiling"})


TOP_CELL = 0.03  # metres: the grid on which an object's top is seen from above


def support_height(scene: Scene, obj: SceneObject, bin_size: float = 0.02) -> float | None:
    """The height of the object's largest exposed upward surface (a seat, a mattress, a
    table top): seen from above on a ``TOP_CELL`` grid, each cell's topmost point (among
    the points whose normal points up, when the scene has normals), then the most covered
    height over three neighbouring bins (a cushion's top is curved). A surface under
    cushions or a mattress, however large, is covered and does not count. None for an
    object with no points."""
    if len(obj.point_indices) == 0:
        return None
    points = scene.points[obj.point_indices].astype(np.float64)
    if scene.normals is not None:
        up = scene.normals[obj.point_indices, 2] > 0.9
        if up.sum() >= 10:
            points = points[up]
    above_base = points[:, 2] > obj.bottom_z + 0.05
    if above_base.sum() >= 10:
        points = points[above_base]
    cells = np.floor(points[:, :2] / TOP_CELL).astype(np.int64)
    order = np.lexsort((-points[:, 2], cells[:, 1], cells[:, 0]))  # by cell, highest first
    first = np.r_[True, (np.diff(cells[order], axis=0) != 0).any(axis=1)]
    z = points[order[first], 2]  # the top of each cell
    edges = np.arange(z.min(), z.max() + 2 * bin_size, bin_size)
    counts, edges = np.histogram(z, bins=edges)
    window = np.convolve(counts, np.ones(3), mode="same")
    k = int(np.argmax(window))
    lo, hi = edges[max(k - 1, 0)], edges[min(k + 2, len(edges) - 1)]
    return float(np.median(z[(z >= lo) & (z <= hi)]))


RESTING_GAP = 0.05  # metres: a resting object's bottom is this close to the surface under it
RESTING_COVER = 0.5  # ... and this share of its footprint lies over the target's


def resting_on(scene: Scene, target: SceneObject) -> list[int]:
    """Ids of the objects that rest on ``target`` (pillows and blankets on a bed, cushions
    on a sofa): they count with it, so touching them while sitting or lying is contact,
    not collision. An object rests on the target when its bottom lies between the target's
    top surface (less ``RESTING_GAP``) and the target's top, most of its footprint lies over
    the target's and it is not larger than the target."""
    surface = support_height(scene, target)
    if surface is None:
        return []
    area = float(target.size[0] * target.size[1])
    ids = []
    for obj in scene.objects:
        if obj.id == target.id or obj.label in _STRUCTURE:
            continue
        own = float(obj.size[0] * obj.size[1])
        if (surface - RESTING_GAP <= obj.bottom_z <= target.top_z and 0 < own <= area
                and convex_overlap(obj.footprint(), target.footprint()) >= RESTING_COVER * own):
            ids.append(int(obj.id))
    return ids
