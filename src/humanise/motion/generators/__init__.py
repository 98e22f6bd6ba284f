"""The procedural motion library: the embedded default source of clips.

``procedural(action, seed, **style)`` builds a clip of ``walk``, ``sit``, ``stand_up`` or
``lie_down`` (30-120 frames at 30 fps) from a kinematic model of the gait and of the
transitions, varied by seed; any style value can be fixed by name (the names a clip used
are in ``motion.source["style"]``). New actions plug in through ``GENERATORS``.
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
GENERATORS: dict[str, Planner] = {"walk": plan_walk, "sit": plan_sit, "stand_up": plan_stand_up,
                                  "lie_down": plan_lie_down}


def procedural(action: str, seed: int, *, model: BodyModel | None = None,
               fps: float = DEFAULT_FPS, **style: Any) -> Motion:
    """A procedural clip of ``action``; the same (action, seed, style) gives the same clip."""
    if action not in GENERATORS:
        raise ValueError(f"unknown procedural action {action!r}; choose one of "
                         f"{', '.join(GENERATORS)}")
    if model is None:
        from humanise import body

        model = body.load("anny")
    rng = np.random.default_rng([int(seed), zlib.crc32(action.encode())])
    sampler = StyleSampler(rng, style)
    betas = sample_betas(model, sampler)
    rig = Rig.from_model(model, betas)
    plan, info = GENERATORS[action](rig, sampler, fps)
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


__all__ = ["GENERATORS", "procedural"]
