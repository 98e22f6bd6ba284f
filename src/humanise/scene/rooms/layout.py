"""Placing furniture in a room: against walls, free-standing, or relative to another piece,
without overlap and keeping walkable clearance in front of what people use."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humanise.scene.rooms.furniture import Furniture
from humanise.scene.rooms.geometry2d import (
    convex_overlap,
    rectangle,
    rectangle_inside_polygon,
)
from humanise.scene.rooms.room import Room

GAP = 0.05  # minimum distance between two footprints
WALL_GAP = 0.03
DOOR_ZONE_DEPTH = 1.0
# free floor kept in front of an object, so a person can walk up to it and use it
FRONT_CLEARANCE = {
    "chair": 0.45, "armchair": 0.6, "sofa": 0.6, "bed": 0.5, "toilet": 0.6, "sink": 0.6,
    "cabinet": 0.5, "bookshelf": 0.5, "refrigerator": 0.6, "tv stand": 0.4, "nightstand": 0.0,
    "desk": 0.0,
}


@dataclass
class Placed:
    """A piece of furniture in the room: its local origin at ``center`` (xy), turned by
    ``yaw``, standing on the floor or on ``support`` (the index of another placed piece)."""

    furniture: Furniture
    center: np.ndarray
    yaw: float
    parent: int | None = None
    support: int | None = None
    z: float = 0.0

    def footprint(self, grow: float = 0.0) -> np.ndarray:
        lo, hi = self.furniture.bounds()
        half = (hi[:2] - lo[:2]) / 2 + grow
        return rectangle(self.center, half, self.yaw, offset=(lo[:2] + hi[:2]) / 2)

    def front_zone(self, depth: float) -> np.ndarray | None:
        if depth <= 0:
            return None
        lo, hi = self.furniture.bounds()
        half = np.array([(hi[0] - lo[0]) / 2, depth / 2])
        offset = np.array([(lo[0] + hi[0]) / 2, lo[1] - depth / 2])
        return rectangle(self.center, half, self.yaw, offset=offset)

    def to_world(self, local_xy: np.ndarray) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return self.center + np.array([[c, -s], [s, c]]) @ local_xy


class Layout:
    def __init__(self, room: Room, rng: np.random.Generator) -> None:
        self.room = room
        self.rng = rng
        self.placed: list[Placed] = []
        self.keep_free: list[np.ndarray] = []  # zones nothing may stand on (in front of doors)
        walls = room.walls()
        for opening in room.openings:
            if opening.kind == "door":
                a, b, n = walls[opening.wall]
                d = (b - a) / np.linalg.norm(b - a)
                p0, p1 = a + d * opening.start, a + d * opening.end
                self.keep_free.append(np.array([p0, p1, p1 + n * DOOR_ZONE_DEPTH,
                                                p0 + n * DOOR_ZONE_DEPTH]))

    # ------------------------------------------------------------------ checks
    def fits(self, candidate: Placed) -> bool:
        label = candidate.furniture.label
        footprint = candidate.footprint()
        if candidate.support is None:
            if not rectangle_inside_polygon(footprint, self.room.polygon, WALL_GAP - 1e-6):
                return False
            if any(convex_overlap(footprint, zone) for zone in self.keep_free):
                return False
        else:
            base = self.placed[candidate.support].footprint()
            if not all(_inside_convex(p, base) for p in footprint):
                return False
        zone = candidate.front_zone(FRONT_CLEARANCE.get(label, 0.0))
        if zone is not None and not rectangle_inside_polygon(zone, self.room.polygon, 0.0):
            return False
        for index, other in enumerate(self.placed):
            if index == candidate.support or other.support is not None:
                continue  # things standing on others do not take floor space
            related = candidate.parent == index or other.parent == len(self.placed)
            related = related or (candidate.parent is not None
                                  and candidate.parent == other.parent)
            if convex_overlap(footprint, other.footprint(), GAP):
                return False
            if related:
                continue
            if zone is not None and convex_overlap(zone, other.footprint()):
                return False
            other_zone = other.front_zone(FRONT_CLEARANCE.get(other.furniture.label, 0.0))
            if other_zone is not None and other.parent is None \
                    and convex_overlap(other_zone, footprint):
                return False
        return True

    def add(self, candidate: Placed) -> int | None:
        if not self.fits(candidate):
            return None
        if candidate.support is not None:
            support = self.placed[candidate.support].furniture
            candidate.z = self.placed[candidate.support].z + float(support.top_height or 0.0)
        self.placed.append(candidate)
        return len(self.placed) - 1

    # ------------------------------------------------------------------ strategies
    def against_wall(self, furniture: Furniture, attempts: int = 40,
                     wall: int | None = None, parent: int | None = None) -> int | None:
        """Back to a wall, facing into the room."""
        walls = self.room.walls()
        lengths = np.array([np.linalg.norm(b - a) for a, b, _ in walls])
        lo, hi = furniture.bounds()
        for _ in range(attempts):
            index = wall if wall is not None else int(self.rng.choice(len(walls),
                                                                      p=lengths / lengths.sum()))
            a, b, n = walls[index]
            direction = (b - a) / lengths[index]
            along = self.rng.uniform(0.0, lengths[index])
            yaw = float(np.arctan2(n[0], -n[1]))  # local -y (the front) along n
            center = a + direction * along + n * (hi[1] + WALL_GAP + 1e-3)
            placed = self.add(Placed(furniture, center, yaw, parent=parent))
            if placed is not None:
                return placed
        return None

    def free(self, furniture: Furniture, attempts: int = 40, near: np.ndarray | None = None,
             spread: float = 1.0) -> int | None:
        """Anywhere on the floor, turned to the room's axes (give or take 10 degrees)."""
        low, high = self.room.polygon.min(0), self.room.polygon.max(0)
        for _ in range(attempts):
            center = (self.rng.uniform(low, high) if near is None
                      else near + self.rng.normal(0.0, spread, size=2))
            yaw = float(self.rng.integers(4) * np.pi / 2 + self.rng.uniform(-0.17, 0.17))
            placed = self.add(Placed(furniture, center, yaw))
            if placed is not None:
                return placed
        return None

    def relative(self, parent: int, furniture: Furniture, local_xy: tuple[float, float],
                 local_yaw: float, support: bool = False) -> int | None:
        """At a position and turn given in another piece's frame (chairs at a table)."""
        base = self.placed[parent]
        center = base.to_world(np.asarray(local_xy, dtype=np.float64))
        return self.add(Placed(furniture, center, base.yaw + local_yaw, parent=parent,
                               support=parent if support else None))


def _inside_convex(point: np.ndarray, polygon: np.ndarray) -> bool:
    edges = np.roll(polygon, -1, axis=0) - polygon
    rel = point - polygon
    return bool(np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] >= -1e-9))
