"""Procedural clips placed in scenes the way synthesis places them (``humanise.synth.align``),
for the render tests: an accepted placement of every action at a target of a given label."""

from __future__ import annotations

import numpy as np

from humanise.motion import Motion
from humanise.scene.surfaces import support_height
from humanise.scene.types import Scene
from humanise.synth.actions import procedural
from humanise.synth.align import AlignConfig, choose, evaluate, prepare_scene
from humanise.synth.prepared import prepare_motion
from humanise.synth.targets import usable

# The style value that fits a clip to its target's surface.
_HEIGHT_STYLE = {"sit": "seat_height_m", "stand_up": "seat_height_m",
                 "lie_down": "surface_height_m"}


def place(scene: Scene, action: str, model, labels: tuple[str, ...] = (),
          seeds: range = range(4)) -> Motion:
    """An accepted placement of ``procedural(action, seed)`` at the first usable target
    (of one of ``labels``, when given) that accepts one, trying ``seeds`` in turn."""
    prepared_scene = prepare_scene(scene)
    targets = [o for o in scene.objects
               if usable(o, action) and (not labels or o.label in labels)]
    for seed in seeds:
        for target in targets:
            style = {}
            if action in _HEIGHT_STYLE:
                style[_HEIGHT_STYLE[action]] = support_height(scene, target)
            clip = procedural(action, seed, model=model, **style)
            prepared = prepare_motion(clip, model)
            result = evaluate(prepared, prepared_scene, target, AlignConfig())
            placements = choose(prepared, result, target, 1, np.random.default_rng(seed))
            if placements:
                return placements[0].motion
    raise LookupError(f"no accepted {action} at {labels or 'any target'} in {scene.scene_id}")
