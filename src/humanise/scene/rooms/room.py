"""Room shells: rectangular or L-shaped floor plans with walls, a door and windows."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

ROOM_SIZES = {  # (min side, max side) in metres
    "bedroom": (3.2, 5.5), "living room": (4.0, 8.0), "office": (3.5, 7.0),
    "dining room": (3.5, 6.5), "bathroom": (3.0, 4.0),
}


@dataclass(frozen=True)
class Opening:
    """A door or window in wall ``wall``: ``start``..``end`` metres along it, from
    ``bottom`` to ``top`` in height."""

    kind: str
    wall: int
    start: float
    end: float
    bottom: float
    top: float


@dataclass
class Room:
    polygon: np.ndarray  # [P, 2], counter-clockwise
    height: float
    openings: list[Opening] = field(default_factory=list)

    def walls(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Each wall as (start, end, inward unit normal)."""
        out = []
        for a, b in zip(self.polygon, np.roll(self.polygon, -1, axis=0), strict=True):
            direction = (b - a) / np.linalg.norm(b - a)
            out.append((a, b, np.array([-direction[1], direction[0]])))  # left of a->b (ccw)
        return out


def make_room(rng: np.random.Generator, room_type: str) -> Room:
    low, high = ROOM_SIZES[room_type]
    width, depth = rng.uniform(low, high, size=2)
    height = rng.uniform(2.5, 2.8)
    if room_type != "bathroom" and rng.random() < 0.35:
        # an L: the rectangle less one corner (the top right), keeping both arms >= 2.2 m wide
        cut_x = rng.uniform(0.3, 0.45) * width
        cut_y = rng.uniform(0.3, 0.45) * depth
        polygon = np.array([[0, 0], [width, 0], [width, depth - cut_y],
                            [width - cut_x, depth - cut_y], [width - cut_x, depth], [0, depth]])
    else:
        polygon = np.array([[0, 0], [width, 0], [width, depth], [0, depth]])
    polygon = polygon - polygon.mean(0)
    room = Room(polygon.astype(np.float64), float(height))
    walls = room.walls()
    lengths = [np.linalg.norm(b - a) for a, b, _ in walls]
    door_wall = int(rng.choice([i for i, n in enumerate(lengths) if n > 1.6]))
    door_width = rng.uniform(0.80, 0.92)
    start = rng.uniform(0.3, lengths[door_wall] - door_width - 0.3)
    room.openings.append(Opening("door", door_wall, start, start + door_width, 0.0,
                                 rng.uniform(2.0, 2.1)))
    for _ in range(int(rng.integers(1, 3))):
        wall = int(rng.integers(len(walls)))
        w = rng.uniform(0.8, 1.6)
        if lengths[wall] < w + 0.6:
            continue
        s = rng.uniform(0.3, lengths[wall] - w - 0.3)
        if any(o.wall == wall and s < o.end + 0.2 and o.start < s + w + 0.2
               for o in room.openings):
            continue
        room.openings.append(Opening("window", wall, s, s + w, rng.uniform(0.8, 1.0),
                                     rng.uniform(2.0, 2.2)))
    return room
