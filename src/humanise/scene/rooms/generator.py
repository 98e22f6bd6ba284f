"""Procedural indoor scenes: the embedded default scene source."""

from __future__ import annotations

import numpy as np

from humanise.errors import UserError
from humanise.scene.labels import LabelMap
from humanise.scene.rooms.furniture import SITTABLE
from humanise.scene.rooms.layout import Layout, Placed
from humanise.scene.rooms.recipes import RECIPES, ROOM_TYPES
from humanise.scene.rooms.room import Room, make_room
from humanise.scene.rooms.sampling import sample_box_surfaces, sample_floor, sample_wall
from humanise.scene.types import Scene, SceneObject

GENERATOR_VERSION = 1
DEFAULT_POINTS_PER_M2 = 1500.0  # about 2.6 cm between neighbouring points
FLOOR_COLOR = (150, 130, 110)
WALL_COLOR = (225, 222, 215)
DOOR_COLOR = (120, 85, 55)
WINDOW_COLOR = (170, 200, 230)
_MAX_TRIES = 20


def procedural(seed: int, room_type: str | None = None,
               points_per_m2: float = DEFAULT_POINTS_PER_M2) -> Scene:
    """A furnished room, the same for the same arguments, bit for bit.

    ``room_type`` is one of ``ROOM_TYPES`` (bedroom, living room, office, dining room,
    bathroom); by default it is drawn from the seed. Every room has at least one object to
    sit on and at least two objects of some category (distractors for referring sentences).
    """
    rng = np.random.default_rng(seed)
    if room_type is None:
        room_type = ROOM_TYPES[int(rng.integers(len(ROOM_TYPES)))]
    if room_type not in RECIPES:
        raise UserError(f"unknown room type {room_type!r}; choose one of {', '.join(ROOM_TYPES)}")
    for _ in range(_MAX_TRIES):
        room = make_room(rng, room_type)
        layout = Layout(room, rng)
        RECIPES[room_type](layout)
        labels = [p.furniture.label for p in layout.placed]
        if any(label in SITTABLE for label in labels) and \
                max(labels.count(label) for label in set(labels)) >= 2:
            break
    else:  # pragma: no cover - the recipes always succeed well within the tries
        raise RuntimeError(f"could not furnish a {room_type} for seed {seed}")
    scene = _assemble(room, layout.placed, rng, points_per_m2)
    scene.scene_id = f"procedural_{seed:06d}"
    scene.source = f"procedural:{seed}"
    scene.meta = {"generator": "humanise.scene.rooms", "version": GENERATOR_VERSION,
                  "seed": int(seed), "room_type": room_type, "points_per_m2": points_per_m2,
                  "room_polygon": room.polygon.round(4).tolist(), "room_height": room.height}
    return scene


def _assemble(room: Room, placed: list[Placed], rng: np.random.Generator,
              density: float) -> Scene:
    labels = LabelMap()
    chunks: list[tuple[np.ndarray, np.ndarray, np.ndarray, int, int]] = []
    objects: list[SceneObject] = []

    def add_object(label: str, points: np.ndarray, normals: np.ndarray, colors: np.ndarray,
                   center: np.ndarray, size: np.ndarray, yaw: float,
                   front: np.ndarray | None) -> None:
        object_id = len(objects) + 1
        nyu40 = labels.nyu40(label)
        start = sum(len(c[0]) for c in chunks)
        chunks.append((points, normals, colors, object_id, nyu40))
        objects.append(SceneObject(object_id, label, nyu40, center, size, float(yaw),
                                   np.arange(start, start + len(points)), front))

    floor = sample_floor(room.polygon, density, rng)
    low, high = room.polygon.min(0), room.polygon.max(0)
    add_object("floor", floor, np.tile([0.0, 0.0, 1.0], (len(floor), 1)),
               _colors(FLOOR_COLOR, len(floor), rng),
               np.array([*(low + high) / 2, 0.0]), np.array([*(high - low), 0.0]), 0.0, None)

    openings = []
    for index, (a, b, n) in enumerate(room.walls()):
        points, coords = sample_wall(a, b, room.height, density, rng)
        taken = np.zeros(len(points), dtype=bool)
        for opening in (o for o in room.openings if o.wall == index):
            inside = ((coords[:, 0] >= opening.start) & (coords[:, 0] <= opening.end)
                      & (coords[:, 1] >= opening.bottom) & (coords[:, 1] <= opening.top))
            openings.append((opening, points[inside] + 0.01 * np.append(n, 0.0), n, a, b))
            taken |= inside
        length = float(np.linalg.norm(b - a))
        yaw = float(np.arctan2(*(b - a)[::-1]))
        wall_points = points[~taken]
        add_object("wall", wall_points, np.tile(np.append(n, 0.0), (len(wall_points), 1)),
                   _colors(WALL_COLOR, len(wall_points), rng),
                   np.array([*(a + b) / 2, room.height / 2]),
                   np.array([length, 0.0, room.height]), yaw, None)
    for opening, points, n, a, b in openings:
        d = (b - a) / np.linalg.norm(b - a)
        mid = a + d * (opening.start + opening.end) / 2 + 0.01 * n
        color = DOOR_COLOR if opening.kind == "door" else WINDOW_COLOR
        add_object(opening.kind, points, np.tile(np.append(n, 0.0), (len(points), 1)),
                   _colors(color, len(points), rng),
                   np.array([*mid, (opening.bottom + opening.top) / 2]),
                   np.array([opening.end - opening.start, 0.0, opening.top - opening.bottom]),
                   float(np.arctan2(d[1], d[0])), None)

    for piece in placed:
        furniture = piece.furniture
        c, s = np.cos(piece.yaw), np.sin(piece.yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        origin = np.array([*piece.center, piece.z])
        centers = np.array([p.center for p in furniture.parts]) @ rot.T + origin
        halves = np.array([p.half for p in furniture.parts])
        points, part, normals = sample_box_surfaces(
            centers, halves, np.full(len(halves), piece.yaw), density, rng)
        colors = np.array([p.color for p in furniture.parts], dtype=np.float64)[part]
        colors = _jitter(colors, rng)
        lo, hi = furniture.bounds()
        center = rot @ ((lo + hi) / 2) + origin
        front = rot @ np.array([0.0, -1.0, 0.0]) if furniture.has_front else None
        add_object(furniture.label, points, normals, colors, center, hi - lo, piece.yaw, front)

    points = np.concatenate([c[0] for c in chunks]).astype(np.float32)
    return Scene(
        points=points,
        colors=np.concatenate([c[2] for c in chunks]).astype(np.uint8),
        normals=np.concatenate([c[1] for c in chunks]).astype(np.float32),
        instance_ids=np.concatenate([np.full(len(c[0]), c[3]) for c in chunks]).astype(np.int32),
        semantic_ids=np.concatenate([np.full(len(c[0]), c[4]) for c in chunks]).astype(np.int16),
        objects=objects,
    )


def _colors(rgb: tuple[int, int, int], count: int, rng: np.random.Generator) -> np.ndarray:
    return _jitter(np.tile(np.array(rgb, dtype=np.float64), (count, 1)), rng)


def _jitter(colors: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.clip(colors + rng.normal(0.0, 6.0, size=colors.shape), 0, 255).astype(np.uint8)


__all__ = ["DEFAULT_POINTS_PER_M2", "ROOM_TYPES", "procedural"]
