"""Parametric furniture built from boxes, with realistic dimensions.

Each builder takes a generator and returns a ``Furniture`` in its own frame: origin at the
centre of its footprint on the floor, x to its right, y to its back, z up; it faces -y (a
seated person faces the same way). Dimensions are sampled from the ranges furniture makers
and the HUMANISE motion ranges use (seat heights 0.40-0.50 m, beds 0.45-0.65 m, tables
0.70-0.78 m ...).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

WOOD = [(140, 100, 60), (110, 75, 45), (180, 140, 95), (90, 60, 40), (200, 170, 130)]
FABRIC = [(70, 90, 130), (120, 60, 60), (90, 110, 80), (150, 150, 150), (60, 60, 60)]
WHITE = [(235, 235, 230), (220, 225, 230), (245, 240, 230)]
METAL = [(160, 160, 165), (90, 90, 95), (200, 200, 205)]


@dataclass(frozen=True)
class Part:
    """An axis-aligned box in the furniture frame: centre and half extents (metres)."""

    center: tuple[float, float, float]
    half: tuple[float, float, float]
    color: tuple[int, int, int]


@dataclass
class Furniture:
    """A piece of furniture before placement.

    Attributes:
        label: fine category.
        parts: its boxes.
        seat_height: the sitting or lying surface height, if it has one (metres).
        top_height: the height of a supporting top (tables, cabinets...), if it has one.
        has_front: whether it has a side to use it from (``SceneObject.front``).
    """

    label: str
    parts: list[Part]
    seat_height: float | None = None
    top_height: float | None = None
    has_front: bool = True

    @property
    def size(self) -> np.ndarray:
        lo, hi = self.bounds()
        return hi - lo

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        centers = np.array([p.center for p in self.parts])
        halves = np.array([p.half for p in self.parts])
        return (centers - halves).min(0), (centers + halves).max(0)


def _pick(rng: np.random.Generator, palette: list[tuple[int, int, int]]) -> tuple[int, int, int]:
    return palette[int(rng.integers(len(palette)))]


def _box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float,
         color: tuple[int, int, int]) -> Part:
    return Part(((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2),
                ((x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2), color)


def _legs(w: float, d: float, height: float, thick: float, color: tuple[int, int, int],
          inset: float = 0.02) -> list[Part]:
    xs = (-w / 2 + inset, w / 2 - inset - thick)
    ys = (-d / 2 + inset, d / 2 - inset - thick)
    return [_box(x, x + thick, y, y + thick, 0.0, height, color) for x in xs for y in ys]


def chair(rng: np.random.Generator) -> Furniture:
    seat = rng.uniform(0.42, 0.48)
    w, d = rng.uniform(0.42, 0.50), rng.uniform(0.42, 0.50)
    back = rng.uniform(0.35, 0.50)
    wood = _pick(rng, WOOD)
    parts = _legs(w, d, seat - 0.04, 0.035, wood)
    parts.append(_box(-w / 2, w / 2, -d / 2, d / 2, seat - 0.04, seat, _pick(rng, FABRIC)))
    parts.append(_box(-w / 2, w / 2, d / 2 - 0.035, d / 2, seat, seat + back, wood))
    return Furniture("chair", parts, seat_height=seat)


@dataclass(frozen=True)
class _Upholstered:
    """Ranges (metres) of a seat with arms and a back, sitting on short legs."""

    seat: tuple[float, float]
    width: tuple[float, float]
    depth: tuple[float, float]
    arm: tuple[float, float]
    back: tuple[float, float]
    back_rise: tuple[float, float]  # top of the back above the seat
    cushion: float  # seat cushion thickness
    arm_rise: float  # arm tops above the seat
    foot: float  # leg height
    leg: float
    leg_inset: float


def _upholstered(label: str, spec: _Upholstered, rng: np.random.Generator) -> Furniture:
    seat = rng.uniform(*spec.seat)
    w, d = rng.uniform(*spec.width), rng.uniform(*spec.depth)
    arm_w, back_d = rng.uniform(*spec.arm), rng.uniform(*spec.back)
    fabric = _pick(rng, FABRIC)
    top = seat + rng.uniform(*spec.back_rise)
    base = seat - spec.cushion
    parts = [
        _box(-w / 2, w / 2, -d / 2, d / 2, spec.foot, base, fabric),
        _box(-w / 2 + arm_w, w / 2 - arm_w, -d / 2, d / 2 - back_d, base, seat, fabric),
        _box(-w / 2, -w / 2 + arm_w, -d / 2, d / 2, base, seat + spec.arm_rise, fabric),
        _box(w / 2 - arm_w, w / 2, -d / 2, d / 2, base, seat + spec.arm_rise, fabric),
        _box(-w / 2, w / 2, d / 2 - back_d, d / 2, base, top, fabric),
    ]
    parts += _legs(w, d, spec.foot, spec.leg, _pick(rng, WOOD), inset=spec.leg_inset)
    return Furniture(label, parts, seat_height=seat)


_ARMCHAIR = _Upholstered(seat=(0.40, 0.46), width=(0.72, 0.90), depth=(0.72, 0.85),
                         arm=(0.10, 0.16), back=(0.14, 0.20), back_rise=(0.38, 0.48),
                         cushion=0.12, arm_rise=0.20, foot=0.05, leg=0.04, leg_inset=0.03)
_SOFA = _Upholstered(seat=(0.40, 0.45), width=(1.6, 2.3), depth=(0.82, 0.95),
                     arm=(0.12, 0.20), back=(0.16, 0.22), back_rise=(0.35, 0.45),
                     cushion=0.14, arm_rise=0.22, foot=0.06, leg=0.05, leg_inset=0.04)


def armchair(rng: np.random.Generator) -> Furniture:
    return _upholstered("armchair", _ARMCHAIR, rng)


def sofa(rng: np.random.Generator) -> Furniture:
    return _upholstered("sofa", _SOFA, rng)


def bed(rng: np.random.Generator) -> Furniture:
    top = rng.uniform(0.45, 0.62)
    w = rng.choice([rng.uniform(0.9, 1.1), rng.uniform(1.35, 1.8)])
    length = rng.uniform(1.95, 2.15)
    wood, sheet = _pick(rng, WOOD), _pick(rng, WHITE + FABRIC)
    mattress = rng.uniform(0.18, 0.25)
    head = top + rng.uniform(0.35, 0.55)
    parts = [
        _box(-w / 2, w / 2, -length / 2, length / 2 - 0.05, 0.10, top - mattress, wood),
        _box(-w / 2 + 0.02, w / 2 - 0.02, -length / 2 + 0.02, length / 2 - 0.07,
             top - mattress, top, sheet),
        _box(-w / 2, w / 2, length / 2 - 0.05, length / 2, 0.0, head, wood),  # headboard
    ]
    parts += _legs(w, length - 0.05, 0.10, 0.06, wood)
    return Furniture("bed", parts, seat_height=top, top_height=top)


def _table_like(label: str, rng: np.random.Generator, height: tuple[float, float],
                width: tuple[float, float], depth: tuple[float, float],
                has_front: bool = False) -> Furniture:
    h, w, d = rng.uniform(*height), rng.uniform(*width), rng.uniform(*depth)
    wood = _pick(rng, WOOD)
    thick = rng.uniform(0.03, 0.05)
    parts = [_box(-w / 2, w / 2, -d / 2, d / 2, h - thick, h, wood)]
    parts += _legs(w, d, h - thick, rng.uniform(0.04, 0.06), wood, inset=0.03)
    return Furniture(label, parts, top_height=h, has_front=has_front)


def table(rng: np.random.Generator) -> Furniture:
    return _table_like("table", rng, (0.72, 0.78), (1.2, 1.8), (0.8, 1.0))


def coffee_table(rng: np.random.Generator) -> Furniture:
    return _table_like("coffee table", rng, (0.40, 0.48), (0.9, 1.3), (0.5, 0.7))


def end_table(rng: np.random.Generator) -> Furniture:
    return _table_like("end table", rng, (0.50, 0.62), (0.40, 0.55), (0.40, 0.55))


def desk(rng: np.random.Generator) -> Furniture:
    h, w, d = rng.uniform(0.72, 0.76), rng.uniform(1.1, 1.6), rng.uniform(0.60, 0.75)
    wood = _pick(rng, WOOD + WHITE)
    parts = [
        _box(-w / 2, w / 2, -d / 2, d / 2, h - 0.03, h, wood),
        _box(-w / 2, -w / 2 + 0.03, -d / 2, d / 2, 0.0, h - 0.03, wood),
        _box(w / 2 - 0.03, w / 2, -d / 2, d / 2, 0.0, h - 0.03, wood),
        _box(-w / 2 + 0.03, w / 2 - 0.03, d / 2 - 0.02, d / 2, 0.35, h - 0.03, wood),
    ]
    return Furniture("desk", parts, top_height=h)


def toilet(rng: np.random.Generator) -> Furniture:
    seat = rng.uniform(0.40, 0.44)
    w, d = rng.uniform(0.36, 0.42), rng.uniform(0.62, 0.72)
    white = _pick(rng, WHITE)
    tank_d, tank_top = rng.uniform(0.16, 0.22), rng.uniform(0.74, 0.82)
    parts = [
        _box(-0.12, 0.12, -d / 2 + 0.08, d / 2 - tank_d, 0.0, seat - 0.05, white),  # pedestal
        _box(-w / 2, w / 2, -d / 2, d / 2 - tank_d, seat - 0.05, seat, white),  # bowl + seat
        _box(-w / 2 - 0.02, w / 2 + 0.02, d / 2 - tank_d, d / 2, 0.0, tank_top, white),  # tank
    ]
    return Furniture("toilet", parts, seat_height=seat)


def stool(rng: np.random.Generator) -> Furniture:
    seat = rng.uniform(0.45, 0.75)
    w = rng.uniform(0.32, 0.40)
    wood = _pick(rng, WOOD + METAL)
    parts = _legs(w, w, seat - 0.04, 0.03, wood, inset=0.03)
    parts.append(_box(-w / 2, w / 2, -w / 2, w / 2, seat - 0.04, seat, wood))
    return Furniture("stool", parts, seat_height=seat, has_front=False)


def _cabinet_like(label: str, rng: np.random.Generator, w: tuple[float, float],
                  d: tuple[float, float], h: tuple[float, float],
                  palette: list[tuple[int, int, int]]) -> Furniture:
    width, depth, height = rng.uniform(*w), rng.uniform(*d), rng.uniform(*h)
    color = _pick(rng, palette)
    parts = [_box(-width / 2, width / 2, -depth / 2, depth / 2, 0.0, height, color)]
    return Furniture(label, parts, top_height=height)


def cabinet(rng: np.random.Generator) -> Furniture:
    return _cabinet_like("cabinet", rng, (0.6, 1.2), (0.4, 0.6), (0.8, 1.9), WOOD + WHITE)


def nightstand(rng: np.random.Generator) -> Furniture:
    return _cabinet_like("nightstand", rng, (0.40, 0.55), (0.35, 0.45), (0.50, 0.65), WOOD)


def refrigerator(rng: np.random.Generator) -> Furniture:
    return _cabinet_like("refrigerator", rng, (0.60, 0.80), (0.60, 0.75), (1.70, 1.90),
                         WHITE + METAL)


def tv_stand(rng: np.random.Generator) -> Furniture:
    return _cabinet_like("tv stand", rng, (1.2, 1.8), (0.40, 0.50), (0.45, 0.60), WOOD)


def bookshelf(rng: np.random.Generator) -> Furniture:
    w, d, h = rng.uniform(0.8, 1.2), rng.uniform(0.30, 0.40), rng.uniform(1.6, 2.0)
    wood = _pick(rng, WOOD)
    t = 0.02
    parts = [
        _box(-w / 2, -w / 2 + t, -d / 2, d / 2, 0.0, h, wood),
        _box(w / 2 - t, w / 2, -d / 2, d / 2, 0.0, h, wood),
        _box(-w / 2, w / 2, d / 2 - t, d / 2, 0.0, h, wood),
    ]
    shelves = int(rng.integers(4, 7))
    for k in range(shelves + 1):
        z = k * (h - t) / shelves
        parts.append(_box(-w / 2 + t, w / 2 - t, -d / 2, d / 2 - t, z, z + t, wood))
    return Furniture("bookshelf", parts, top_height=h)


def sink(rng: np.random.Generator) -> Furniture:
    w, d, h = rng.uniform(0.5, 0.9), rng.uniform(0.45, 0.55), rng.uniform(0.82, 0.90)
    white = _pick(rng, WHITE)
    parts = [
        _box(-w / 2, w / 2, -d / 2 + 0.03, d / 2, 0.0, h - 0.15, _pick(rng, WOOD + WHITE)),
        _box(-w / 2, w / 2, -d / 2, d / 2, h - 0.15, h, white),  # basin
        _box(-0.02, 0.02, d / 2 - 0.10, d / 2 - 0.05, h, h + 0.18, _pick(rng, METAL)),  # tap
    ]
    return Furniture("sink", parts, top_height=h)


def trash_can(rng: np.random.Generator) -> Furniture:
    w, h = rng.uniform(0.25, 0.35), rng.uniform(0.35, 0.60)
    return Furniture("trash can", [_box(-w / 2, w / 2, -w / 2, w / 2, 0.0, h,
                                        _pick(rng, METAL + FABRIC))], has_front=False)


def box(rng: np.random.Generator) -> Furniture:
    w, d, h = rng.uniform(0.3, 0.6), rng.uniform(0.3, 0.6), rng.uniform(0.25, 0.55)
    return Furniture("box", [_box(-w / 2, w / 2, -d / 2, d / 2, 0.0, h, (170, 130, 80))],
                     top_height=h, has_front=False)


def _lamp(rng: np.random.Generator, height: tuple[float, float],
          shade_width: tuple[float, float], base: float, pole: float, base_thick: float,
          shade_height: float) -> Furniture:
    """A base, a pole and a shade: floor and table lamps differ only in size."""
    h, shade = rng.uniform(*height), rng.uniform(*shade_width)
    metal = _pick(rng, METAL)
    parts = [
        _box(-base, base, -base, base, 0.0, base_thick, metal),
        _box(-pole, pole, -pole, pole, base_thick, h - shade_height, metal),
        _box(-shade / 2, shade / 2, -shade / 2, shade / 2, h - shade_height, h,
             _pick(rng, WHITE)),
    ]
    return Furniture("lamp", parts, has_front=False)


def lamp(rng: np.random.Generator) -> Furniture:
    return _lamp(rng, (1.4, 1.7), (0.30, 0.40), base=0.14, pole=0.015, base_thick=0.03,
                 shade_height=0.25)


def table_lamp(rng: np.random.Generator) -> Furniture:
    return _lamp(rng, (0.35, 0.55), (0.20, 0.28), base=0.07, pole=0.01, base_thick=0.02,
                 shade_height=0.15)


def television(rng: np.random.Generator) -> Furniture:
    w = rng.uniform(0.9, 1.4)
    h = w * 9 / 16
    parts = [
        _box(-0.15, 0.15, -0.10, 0.10, 0.0, 0.03, (30, 30, 30)),
        _box(-w / 2, w / 2, -0.03, 0.03, 0.08, 0.08 + h, (20, 20, 25)),
    ]
    return Furniture("television", parts)


BUILDERS: dict[str, Callable[[np.random.Generator], Furniture]] = {
    "chair": chair, "armchair": armchair, "sofa": sofa, "bed": bed, "table": table,
    "coffee table": coffee_table, "end table": end_table, "desk": desk, "toilet": toilet,
    "stool": stool, "cabinet": cabinet, "bookshelf": bookshelf, "nightstand": nightstand,
    "refrigerator": refrigerator, "sink": sink, "trash can": trash_can, "box": box,
    "lamp": lamp, "table lamp": table_lamp, "tv stand": tv_stand, "television": television,
}

SITTABLE = frozenset({"chair", "armchair", "sofa", "bed", "toilet", "stool"})
LIEABLE = frozenset({"bed", "sofa"})
