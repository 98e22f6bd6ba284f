"""The procedural motion library: the embedded default source of clips.

A planner (``plan_walk``, ``plan_sit``, ...) is a kinematic model of one action's gait and
transitions; ``build(planner, action, seed, **style)`` makes a clip with it (30-120 frames
at 30 fps), varied by seed; any style value can be fixed by name (the names a clip used
are in ``motion.source["style"]``). Which planner makes which action is the action's spec's
business: ``humanise.synth.actions.procedural(action, seed)`` is the entry point.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from typing import Any

import numpy as np

from humanise.body.types import BodyModel
from humanise.motion.generators.contact import settle
from humanise.motion.generators.lie import plan_lie_down
from humanise.motion.generators.rig import PosePlan, assemble
from humanise.motion.generators.sit import plan_sit, plan_stand_up
from humanise.motion.generators.style import StyleSampler, sample_betas
from humanise.motion.generators.walk import plan_walk
from humanise.motion.ik import Rig
from humanise.motion.types import DEFAULT_FPS, Motion

Planner = Callable[[Rig, StyleSampler, float], tuple[PosePlan, dict[str, Any]]]


def build(planner: Planner, action: str, seed: int, *, model: BodyModel | None = None,
          fps: float = DEFAULT_FPS, **style: Any) -> Motion:
    """A clip of ``action`` made by ``planner``; the same (action, seed, style) gives the
    same clip."""
    if model is None:
        from humanise import body

        model = body.load("anny")
    rng = np.random.default_rng([int(seed), zlib.crc32(action.encode())])
    sampler = StyleSampler(rng, style)
    betas = sample_betas(model, sampler)
    rig = Rig.from_model(model, betas)
    plan, info = planner(rig, sampler, fps)
    sampler.check_used()
    contacts = info.pop("contacts", [])
    source = {"generator": "procedural", "action": action, "seed": int(seed),
              "style": sampler.values, **info}

    def build(p: PosePlan) -> Motion:
        return assemble(rig, p, fps=fps, action=action, source=source)

    motion, records = settle(plan, contacts, model, build)
    if records:
        motion.source["contacts"] = records
    return motion


__all__ = ["Planner", "build", "plan_lie_down", "plan_sit", "plan_stand_up", "plan_walk"]
