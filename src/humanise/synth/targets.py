"""Which scene objects an action can use as its target (the action's spec decides)."""

from __future__ import annotations

from humanise.scene.types import SceneObject


def usable(obj: SceneObject, action: str) -> bool:
    """Whether ``obj`` can be the target of ``action`` (``humanise.synth.actions``)."""
    from humanise.synth.actions import REGISTRY

    return action in REGISTRY and REGISTRY[action].usable(obj)
