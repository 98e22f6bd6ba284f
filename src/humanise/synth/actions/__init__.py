"""The action registry: every action the toolkit knows, one ``ActionSpec`` each
(``base``), by name, in a fixed order (a model's action head and the recogniser count in it).

It lives in ``synth``, the lowest layer that needs an action's rules: below it the motion
layer makes clips with the planner a spec hands it (``humanise.motion.generators.build``)
and reads BABEL with the categories a spec names, and nothing in geometry, body, scene,
motion or data asks what an action is. Everything above (model, train, eval, viz, demo,
cli) reads the specs here and never tests an action's name.

To add an action: write a module with a spec (its targets, anchor frame, placements and
contact test, fitting, generator, success test, verbs) and ``register`` it. To have it in
every process (synthesis and evaluation workers are spawned, and import this registry
afresh), publish it from an installed package as an entry point of the group
``humanise.actions``: an ``ActionSpec``, a list of them, or a callable returning either.
Plug-ins come after the built-in actions, in name order; one may not take a built-in
action's name. Plug-ins load on the registry's first use.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from humanise.errors import UserError
from humanise.synth.actions.base import ActionSpec
from humanise.synth.actions.jump_up import JUMP_UP
from humanise.synth.actions.lie_down import LIE_DOWN
from humanise.synth.actions.open import OPEN
from humanise.synth.actions.place import PLACE
from humanise.synth.actions.seated import SIT, STAND_UP
from humanise.synth.actions.turn_to import TURN_TO
from humanise.synth.actions.walk import WALK

if TYPE_CHECKING:
    from humanise.motion.types import Motion

class _Registry(dict[str, ActionSpec]):
    """The actions by name. Installed plug-ins are loaded on the registry's first use, not
    while this package is being imported, so a plug-in module may import names from it
    (``register``, ``names``) at its top."""

    _plugins_loaded = False

    def _load_plugins_once(self) -> None:
        if not self._plugins_loaded:
            self._plugins_loaded = True  # first: a plug-in reading the registry ends here
            load_plugins()

    def __getitem__(self, name: Any) -> ActionSpec:
        self._load_plugins_once()
        return super().__getitem__(name)

    def __contains__(self, name: object) -> bool:
        self._load_plugins_once()
        return super().__contains__(name)

    def __iter__(self) -> Iterator[str]:
        self._load_plugins_once()
        return super().__iter__()

    def __len__(self) -> int:
        self._load_plugins_once()
        return super().__len__()

    def get(self, name: str, default: Any = None) -> Any:
        self._load_plugins_once()
        return super().get(name, default)

    def keys(self) -> Any:
        self._load_plugins_once()
        return super().keys()

    def values(self) -> Any:
        self._load_plugins_once()
        return super().values()

    def items(self) -> Any:
        self._load_plugins_once()
        return super().items()


REGISTRY = _Registry()


def register(action: ActionSpec) -> None:
    """Add ``action`` after the others (a new name) or replace the spec of its name."""
    dict.__setitem__(REGISTRY, action.name, action)


# the first four are the seed paper's; the next four its App. C's (new ones go after)
for _spec in (WALK, SIT, STAND_UP, LIE_DOWN, JUMP_UP, TURN_TO, OPEN, PLACE):
    register(_spec)


PLUGIN_GROUP = "humanise.actions"
BUILT_IN = tuple(dict.keys(REGISTRY))


def load_plugins() -> list[str]:
    """Register the actions of installed plug-ins (entry points of ``PLUGIN_GROUP``);
    returns their names. A plug-in that fails to load, gives no ``ActionSpec`` or takes a
    built-in action's name is one ``UserError`` line."""
    from importlib.metadata import entry_points

    added = []
    for point in sorted(entry_points(group=PLUGIN_GROUP), key=lambda p: p.name):
        where = f"action plug-in {point.name!r} ({point.value})"
        try:
            value = point.load()
            if callable(value) and not isinstance(value, ActionSpec):
                value = value()
        except Exception as err:  # someone else's code: say which, in one line
            raise UserError(f"{where} failed to load: {type(err).__name__}: {err}") from None
        found = [value] if isinstance(value, ActionSpec) else value
        if not isinstance(found, list | tuple) or not found or not all(
                isinstance(v, ActionSpec) for v in found):
            raise UserError(f"{where} gives no ActionSpec (got {type(value).__name__})")
        for action in found:
            if action.name in BUILT_IN:
                raise UserError(f"{where} takes the name of the built-in action "
                                f"{action.name!r}")
            register(action)
            added.append(action.name)
    return added


def names() -> tuple[str, ...]:
    """The registered actions, in registry order."""
    return tuple(REGISTRY)


def spec(name: str | None) -> ActionSpec:
    """The spec of action ``name``; a one-line error for an unknown one."""
    if name not in REGISTRY:
        raise UserError(f"unknown action {name!r}; choose one of {', '.join(REGISTRY)}")
    return REGISTRY[name]


def anchor_frame(motion: Motion) -> int:
    """The frame of a clip that interacts with its target: the one its generator recorded
    (``source["anchor_frame"]``), else its action's first or last frame (the last for a
    clip of no known action)."""
    recorded = motion.source.get("anchor_frame")
    if isinstance(recorded, int) and 0 <= recorded < motion.num_frames:
        return recorded
    if motion.action in REGISTRY:
        return REGISTRY[motion.action].anchor_frame(motion.num_frames)
    return motion.num_frames - 1


def procedural(action: str, seed: int, **kwargs: Any) -> Motion:
    """A procedural clip of ``action`` (``humanise.motion.generators.build``: ``model``,
    ``fps`` and style values by name); the same (action, seed, style) gives the same clip."""
    from humanise.motion.generators import build

    planner = spec(action).planner()
    if planner is None:
        raise UserError(f"action {action!r} has no procedural generator; its clips come "
                        "from files")
    return build(planner, action, seed, **kwargs)


__all__ = ["PLUGIN_GROUP", "REGISTRY", "ActionSpec", "anchor_frame", "load_plugins", "names",
           "procedural", "register", "spec"]
