"""Procedural indoor scenes (the embedded default): rooms, parametric furniture, layouts."""

from humanise.scene.rooms.furniture import LIEABLE, SITTABLE
from humanise.scene.rooms.generator import DEFAULT_POINTS_PER_M2, procedural
from humanise.scene.rooms.recipes import ROOM_TYPES

__all__ = ["DEFAULT_POINTS_PER_M2", "LIEABLE", "ROOM_TYPES", "SITTABLE", "procedural"]
