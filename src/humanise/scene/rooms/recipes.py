"""What goes in each type of room, and how it is arranged.

Each recipe places pieces through a ``Layout``; a piece that does not fit is skipped, so
rooms differ in what they hold. Groups are arranged the way people arrange them: chairs face
their table or desk, nightstands flank the bed's head, the coffee table stands in front of the
sofa with armchairs turned towards it, the television stands on its stand.
"""

from __future__ import annotations

import numpy as np

from humanise.scene.rooms.furniture import BUILDERS
from humanise.scene.rooms.layout import Layout


def _build(layout: Layout, label: str):
    return BUILDERS[label](layout.rng)


def _chair_at(layout: Layout, table: int, x: float, side: float, label: str = "chair") -> None:
    """A chair on side ``side`` (-1: the table's front, +1: its back), facing the table."""
    table_lo, table_hi = layout.placed[table].furniture.bounds()
    chair = _build(layout, label)
    lo, hi = chair.bounds()
    # the chair's front edge 5-15 cm outside the table's edge
    y_edge = table_lo[1] if side < 0 else table_hi[1]
    y = y_edge + side * (layout.rng.uniform(0.05, 0.15) - lo[1])
    yaw = 0.0 if side > 0 else np.pi  # facing the table: its front towards the table centre
    layout.relative(table, chair, (x, y), yaw)


def bedroom(layout: Layout) -> None:
    rng = layout.rng
    bed = layout.against_wall(_build(layout, "bed"))
    if bed is not None:
        lo, hi = layout.placed[bed].furniture.bounds()
        for side in (-1.0, 1.0):
            stand = _build(layout, "nightstand")
            s_lo, s_hi = stand.bounds()
            x = side * (hi[0] + 0.05 + (s_hi[0] - s_lo[0]) / 2)
            placed = layout.relative(bed, stand, (x, hi[1] - s_hi[1]), 0.0)
            if placed is not None and rng.random() < 0.6:
                layout.relative(placed, _build(layout, "table lamp"), (0.0, 0.0), 0.0,
                                support=True)
    for _ in range(int(rng.integers(1, 3))):
        layout.against_wall(_build(layout, "cabinet"))
    if rng.random() < 0.6:
        desk = layout.against_wall(_build(layout, "desk"))
        if desk is not None:
            _chair_at(layout, desk, 0.0, -1.0)
    if rng.random() < 0.4:
        layout.free(_build(layout, "armchair"))
    if rng.random() < 0.5:
        layout.against_wall(_build(layout, "bookshelf"))
    layout.against_wall(_build(layout, "trash can"))
    for _ in range(int(rng.integers(0, 3))):
        layout.free(_build(layout, "box"))


def living_room(layout: Layout) -> None:
    rng = layout.rng
    sofa = layout.against_wall(_build(layout, "sofa"))
    if sofa is not None:
        s_lo, s_hi = layout.placed[sofa].furniture.bounds()
        coffee = _build(layout, "coffee table")
        c_lo, c_hi = coffee.bounds()
        y = s_lo[1] - rng.uniform(0.40, 0.55) + c_lo[1]
        table = layout.relative(sofa, coffee, (0.0, y), 0.0)
        if table is not None:
            for side in rng.permutation([-1.0, 1.0])[: int(rng.integers(1, 3))]:
                chair = _build(layout, "armchair")
                a_lo, a_hi = chair.bounds()
                x = side * (c_hi[0] + rng.uniform(0.35, 0.55) + a_hi[1])
                # turned a quarter so that it faces the coffee table
                layout.relative(sofa, chair, (x, y), -side * np.pi / 2)
        for side in rng.permutation([-1.0, 1.0])[: int(rng.integers(1, 3))]:
            end = _build(layout, "end table")
            e_lo, e_hi = end.bounds()
            x = side * (s_hi[0] + 0.06 + e_hi[0])
            placed = layout.relative(sofa, end, (x, s_hi[1] - e_hi[1]), 0.0)
            if placed is not None and rng.random() < 0.5:
                layout.relative(placed, _build(layout, "table lamp"), (0.0, 0.0), 0.0,
                                support=True)
        # the television across the room, facing the sofa
        walls = layout.room.walls()
        front = layout.placed[sofa].to_world(np.array([0.0, -1.0])) - layout.placed[sofa].center
        opposite = int(np.argmin([float(n @ front) for _, _, n in walls]))
        stand = layout.against_wall(_build(layout, "tv stand"), wall=opposite)
        stand = stand if stand is not None else layout.against_wall(_build(layout, "tv stand"))
        if stand is not None:
            layout.relative(stand, _build(layout, "television"), (0.0, 0.0), 0.0, support=True)
    if rng.random() < 0.3:
        layout.against_wall(_build(layout, "sofa"))
    if rng.random() < 0.6:
        layout.against_wall(_build(layout, "bookshelf"))
    if rng.random() < 0.5:
        layout.against_wall(_build(layout, "cabinet"))
    if rng.random() < 0.5:
        layout.free(_build(layout, "lamp"))
    for _ in range(int(rng.integers(0, 2))):
        layout.free(_build(layout, "box"))


def office(layout: Layout) -> None:
    rng = layout.rng
    for _ in range(int(rng.integers(2, 5))):
        desk = layout.against_wall(_build(layout, "desk"))
        if desk is None:
            desk = layout.free(_build(layout, "desk"))
        if desk is not None:
            _chair_at(layout, desk, 0.0, -1.0)
    for _ in range(int(rng.integers(1, 3))):
        layout.against_wall(_build(layout, "bookshelf"))
    for _ in range(int(rng.integers(1, 3))):
        layout.against_wall(_build(layout, "cabinet"))
    for _ in range(int(rng.integers(1, 3))):
        layout.free(_build(layout, "trash can"))
    if rng.random() < 0.4:
        layout.against_wall(_build(layout, "sofa" if rng.random() < 0.5 else "armchair"))
    for _ in range(int(rng.integers(0, 3))):
        layout.free(_build(layout, "box"))


def dining_room(layout: Layout) -> None:
    rng = layout.rng
    table = layout.free(_build(layout, "table"), near=np.zeros(2), spread=0.4)
    if table is not None:
        lo, hi = layout.placed[table].furniture.bounds()
        per_side = 2 if hi[0] - lo[0] < 1.5 else 3
        xs = np.linspace(lo[0], hi[0], per_side + 2)[1:-1]
        for side in (-1.0, 1.0):
            for x in xs:
                _chair_at(layout, table, float(x), side)
    for _ in range(int(rng.integers(1, 3))):
        layout.against_wall(_build(layout, "cabinet"))
    if rng.random() < 0.5:
        layout.against_wall(_build(layout, "refrigerator"))
    if rng.random() < 0.3:
        layout.against_wall(_build(layout, "sink"))
    for _ in range(int(rng.integers(0, 3))):
        layout.against_wall(_build(layout, "stool"))
    layout.free(_build(layout, "trash can"))


def bathroom(layout: Layout) -> None:
    rng = layout.rng
    layout.against_wall(_build(layout, "toilet"))
    for _ in range(int(rng.integers(1, 3))):
        layout.against_wall(_build(layout, "sink"))
    if rng.random() < 0.6:
        layout.against_wall(_build(layout, "cabinet"))
    layout.free(_build(layout, "trash can"))
    if rng.random() < 0.5:
        layout.free(_build(layout, "stool"))
    for _ in range(int(rng.integers(1, 3))):
        layout.free(_build(layout, "box"))


RECIPES = {"bedroom": bedroom, "living room": living_room, "office": office,
           "dining room": dining_room, "bathroom": bathroom}
ROOM_TYPES = tuple(RECIPES)
