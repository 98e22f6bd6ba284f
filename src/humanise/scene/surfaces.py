"""Horizontal surfaces of objects: where one sits, lies or puts things."""

from __future__ import annotations

import numpy as np

from humanise.scene.types import Scene, SceneObject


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
