"""Scenes that hide the body unless the renders cut them away: a ceiling in one object with
the walls, a curtain round the body, the real living room's assets laid out anew."""

from __future__ import annotations

import dataclasses

import numpy as np

from humanise.scene import Scene, SceneObject, load
from humanise.scene.labels import NYU40_IDS
from tests.conftest import REALDATA

ASSETS = REALDATA / "living_room" / "assets"


def _append(scene: Scene, points: np.ndarray, normals: np.ndarray, color: int,
            obj: SceneObject) -> Scene:
    """``scene`` with ``points`` added to ``obj`` (one of its objects, or a new one)."""
    start = scene.num_points
    added = start + np.arange(len(points))
    grown = dataclasses.replace(obj, point_indices=np.r_[obj.point_indices, added])
    objects = [grown if o.id == obj.id else o for o in scene.objects]
    if all(o.id != obj.id for o in scene.objects):
        objects.append(grown)
    return dataclasses.replace(
        scene, points=np.r_[scene.points, points].astype(np.float32),
        colors=np.r_[scene.colors, np.full((len(points), 3), color, np.uint8)],
        normals=None if scene.normals is None else np.r_[scene.normals, normals].astype(
            np.float32),
        instance_ids=np.r_[scene.instance_ids, np.full(len(points), obj.id)].astype(np.int32),
        semantic_ids=np.r_[scene.semantic_ids, np.full(len(points), obj.nyu40)].astype(
            np.int16),
        objects=objects)


def with_ceiling(scene: Scene, points_per_m2: float = 300.0) -> Scene:
    """``scene`` with a flat ceiling on top of its walls, made part of its first wall, as in
    a mesh whose walls and ceiling are one object (labelled wall)."""
    low, high = scene.points.min(0), scene.points.max(0)
    area = float((high[0] - low[0]) * (high[1] - low[1]))
    xy = np.random.default_rng(0).uniform(low[:2], high[:2], size=(int(points_per_m2 * area), 2))
    ceiling = np.c_[xy, np.full(len(xy), high[2])]
    wall = next(o for o in scene.objects if o.label == "wall")
    return _append(scene, ceiling, np.tile([0.0, 0.0, -1.0], (len(xy), 1)), 200, wall)


def with_curtain_round(scene: Scene, center: np.ndarray, radius: float,
                       points_per_m2: float = 600.0) -> Scene:
    """``scene`` with a curtain hanging in a ring of ``radius`` round ``center`` (x, y),
    from 0.3 m to 2.3 m high, like a shower curtain all round the body."""
    rng = np.random.default_rng(1)
    count = int(points_per_m2 * 2 * np.pi * radius * 2.0)
    angle = rng.uniform(0, 2 * np.pi, count)
    ring = np.c_[center[0] + radius * np.cos(angle), center[1] + radius * np.sin(angle),
                 rng.uniform(0.3, 2.3, count)]
    normals = np.c_[np.cos(angle), np.sin(angle), np.zeros(count)]
    curtain = SceneObject(max(o.id for o in scene.objects) + 1, "curtain", NYU40_IDS["curtain"],
                          np.array([center[0], center[1], 1.3]),
                          np.array([2 * radius, 2 * radius, 2.0]), 0.0,
                          np.zeros(0, dtype=np.int64))
    return _append(scene, ring, normals, 90, curtain)


def _placed(scene: Scene, xy: tuple[float, float], yaw: float, first_id: int) -> Scene:
    """``scene`` turned by ``yaw`` about z and moved by ``xy``, object ids from
    ``first_id``."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    shift = np.array([xy[0], xy[1], 0.0])
    ids = {o.id: first_id + k for k, o in enumerate(scene.objects)}
    objects = [dataclasses.replace(o, id=ids[o.id], center=rot @ o.center + shift,
                                   yaw=o.yaw + yaw,
                                   front=None if o.front is None else rot @ o.front)
               for o in scene.objects]
    instance = np.array([ids.get(int(i), 0) for i in scene.instance_ids])
    return dataclasses.replace(
        scene, points=scene.points @ rot.T.astype(np.float32) + shift.astype(np.float32),
        normals=None if scene.normals is None else scene.normals @ rot.T.astype(np.float32),
        instance_ids=instance.astype(np.int32), objects=objects)


def _floor_labelled(shell: Scene) -> Scene:
    """The shell with its flat part at z = 0 labelled floor (synthesis stands on floors)."""
    floor = next(o for o in shell.objects if o.size[2] < 0.01 and abs(o.center[2]) < 0.01)
    semantic = shell.semantic_ids.copy()
    semantic[floor.point_indices] = NYU40_IDS["floor"]
    objects = [dataclasses.replace(o, label="floor", nyu40=NYU40_IDS["floor"]) if o is floor
               else o for o in shell.objects]
    return dataclasses.replace(shell, semantic_ids=semantic, objects=objects)


def relaid_living_room() -> Scene:
    """The living room's shell (walls and ceiling in objects labelled walls) with its sofa
    and table moved against the east wall, the bookshelf in the middle and the curtain
    hanging by the west wall."""
    return living_room_layout([("sofa_03_1k.gltf", (2.45, 0.3), -np.pi / 2),
                               ("wooden_table_02_1k.gltf", (1.2, 0.3), np.pi / 2),
                               ("wooden_bookshelf_worn_1k.gltf", (-0.5, -0.8), 0.3),
                               ("curtain_open.gltf", (0.0, 0.0), -np.pi / 2)],
                              "living_room_relaid")


def living_room_layout(pieces: list[tuple[str, tuple[float, float], float]],
                       scene_id: str) -> Scene:
    """The living room's shell with the named assets of ``ASSETS`` placed at ``(x, y)``
    and turned by ``yaw``: a real room in a layout of one's own (no model trained on it)."""
    parts = [(_floor_labelled(load(ASSETS / "living_room.gltf")), (0.0, 0.0), 0.0),
             *[(load(ASSETS / name), xy, yaw) for name, xy, yaw in pieces]]
    scenes, next_id = [], 1
    for part, xy, yaw in parts:
        scenes.append(_placed(part, xy, yaw, next_id))
        next_id += len(part.objects)
    offsets = np.cumsum([0] + [s.num_points for s in scenes[:-1]])
    objects = [dataclasses.replace(o, point_indices=o.point_indices + offset)
               for s, offset in zip(scenes, offsets, strict=True) for o in s.objects]
    return Scene(points=np.concatenate([s.points for s in scenes]),
                 colors=np.concatenate([s.colors for s in scenes]),
                 normals=np.concatenate([s.normals for s in scenes]),
                 instance_ids=np.concatenate([s.instance_ids for s in scenes]),
                 semantic_ids=np.concatenate([s.semantic_ids for s in scenes]),
                 objects=objects, scene_id=scene_id, meta=dict(scenes[0].meta))
