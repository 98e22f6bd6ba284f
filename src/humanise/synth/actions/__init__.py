"""The actions synthesis knows, one ``ActionSpec`` each (``base``), by name.

To add an action: write a module with a spec (usable targets, anchor frame, placements,
contact test, fitting, verbs) and ``register`` it here; its procedural generator goes into
``humanise.motion.generators.GENERATORS``.
"""

from __future__ import annotations

from humanise.errors import UserError
from humanise.synth.actions.base import ActionSpec
from humanise.synth.actions.lie_down import LIE_DOWN
from humanise.synth.actions.seated import SIT, STAND_UP
from humanise.synth.actions.walk import WALK

REGISTRY: dict[str, ActionSpec] = {}


def register(spec: ActionSpec) -> None:
    REGISTRY[spec.name] = spec


for _spec in (WALK, SIT, STAND_UP, LIE_DOWN):
    register(_spec)


def spec(name: str | None) -> ActionSpec:
    """The spec of action ``name``; a one-line error for an unknown one."""
    if name not in REGISTRY:
        raise UserError(f"unknown action {name!r}; choose one of {', '.join(REGISTRY)}")
    return REGISTRY[name]


__all__ = ["REGISTRY", "ActionSpec", "register", "spec"]
