"""Procedural indoor scenes (the embedded default): rooms, parametric furniture, layouts."""

from humanise.scene.procedural.furniture import LIEABLE, SITTABLE
from humanise.scene.procedural.generator import DEFAULT_POINTS_PER_M2, procedural
from humanise.scene.procedural.recipes import ROOM_TYPES

__all__ = ["DEFAULT_POINTS_PER_M2", "LIEABLE", "ROOM_TYPES", "SITTABLE", "procedural"]
