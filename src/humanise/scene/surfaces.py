"""Horizontal surfaces of objects: where one sits, lies or puts things."""

from __future__ import annotations

import numpy as np

from humanise.geometry.polygons import convex_overlap
from humanise.scene.types import Scene, SceneObject

_STRUCTURE = frozenset({"wall", "floor", "ceiling"})


def support_height(scene: Scene, obj: SceneObject, bin_size: float = 0.02) -> float | None:
    """The height of the object's largest upward-facing surface (a seat, a mattress, a
    table top): the most populated height bin among its points whose normal points up, or
    among all its points when the scene has no normals. None for an object with no points."""
    if len(obj.point_indices) == 0:
        return None
    points = scene.points[obj.point_indices].astype(np.float64)
    if scene.normals is not None:
        up = scene.normals[obj.point_indices, 2] > 0.9
        if up.sum() >= 10:
            points = points[up]
    z = points[:, 2]
    z = z[z > obj.bottom_z + 0.05] if (z > obj.bottom_z + 0.05).sum() >= 10 else z
    edges = np.arange(z.min(), z.max() + bin_size, bin_size)
    counts, edges = np.histogram(z, bins=edges) if len(edges) > 1 else (np.array([len(z)]),
                                                                         np.array([z.min()] * 2))
    k = int(np.argmax(counts))
    in_bin = z[(z >= edges[k]) & (z <= edges[k + 1])]
    return float(np.median(in_bin))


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
