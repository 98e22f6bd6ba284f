"""Hand-built rooms whose synthesis answers are known."""

from __future__ import annotations

import numpy as np

from humanise.scene.labels import LabelMap
from humanise.scene.rooms import furniture as kit
from humanise.scene.rooms.sampling import sample_box_surfaces
from humanise.scene.types import Scene, SceneObject


def room(pieces: list[tuple[kit.Furniture, tuple[float, float], float]],
         walls: list[tuple[tuple[float, float, float], tuple[float, float, float]]] = (),
         size: float = 5.0, density: float = 900.0, seed: int = 0) -> Scene:
    """A square room with a floor, furniture ``(piece, (x, y), yaw)`` and extra wall boxes
    ``(centre, half extents)``."""
    rng = np.random.default_rng(seed)
    labels = LabelMap()
    points, normals, ids, classes, objects = [], [], [], [], []

    def add(label: str, pts: np.ndarray, center, dims, yaw: float, front,
            nrm: np.ndarray | None = None) -> None:
        oid = len(objects) + 1
        start = sum(len(p) for p in points)
        points.append(pts)
        normals.append(np.tile([0.0, 0.0, 1.0], (len(pts), 1)) if nrm is None else nrm)
        ids.append(np.full(len(pts), oid))
        classes.append(np.full(len(pts), labels.nyu40(label)))
        objects.append(SceneObject(oid, label, labels.nyu40(label), np.asarray(center, float),
                                   np.asarray(dims, float), yaw,
                                   np.arange(start, start + len(pts)), front))

    half = size / 2
    xy = rng.uniform(-half, half, size=(int(density * size * size), 2))
    add("floor", np.c_[xy, np.zeros(len(xy))], (0, 0, 0), (size, size, 0), 0.0, None)
    for center, extent in walls:
        pts, _, nrm = sample_box_surfaces(np.array([center]), np.array([extent]), np.zeros(1),
                                          density, rng)
        add("wall", pts, center, 2 * np.asarray(extent), 0.0, None, nrm)
    for piece, (x, y), yaw in pieces:
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        centers = np.array([p.center for p in piece.parts]) @ rot.T + [x, y, 0.0]
        halves = np.array([p.half for p in piece.parts])
        pts, _, nrm = sample_box_surfaces(centers, halves, np.full(len(halves), yaw), density,
                                          rng)
        lo, hi = piece.bounds()
        front = rot @ np.array([0.0, -1.0, 0.0]) if piece.has_front else None
        add(piece.label, pts, rot @ ((lo + hi) / 2) + [x, y, 0.0], hi - lo, yaw, front, nrm)
    all_points = np.concatenate(points).astype(np.float32)
    return Scene(points=all_points, colors=np.full((len(all_points), 3), 128, np.uint8),
                 normals=np.concatenate(normals).astype(np.float32),
                 instance_ids=np.concatenate(ids).astype(np.int32),
                 semantic_ids=np.concatenate(classes).astype(np.int16), objects=objects,
                 scene_id="handmade")
