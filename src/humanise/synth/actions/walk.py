"""Walk to an object: the anchor (last) frame's pelvis 0.1-0.5 m from its footprint,
facing it; any named object can be the target. Fitted clips: the approach length (4, 5 or
6 steps of about 0.6 m) that the open floor in front of the target allows. Success: the
body ends beside the target, facing it, standing (``success.SuccessScene.beside``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions.base import (
    ActionSpec,
    any_named_object,
    facing_from,
    ring_placements,
)

if TYPE_CHECKING:
    from humanise.motion.generators import Planner
    from humanise.synth.actions.success import Judged, SuccessScene
    from humanise.synth.placement import AlignConfig, Candidates, PreparedMotion, PreparedScene

STEPS = (4, 5, 6)  # (more would pass the 4 s clip limit for slow walks)


class Walk(ActionSpec):
    def planner(self) -> Planner:
        from humanise.motion.generators import plan_walk

        return plan_walk

    def usable(self, obj: SceneObject) -> bool:
        return any_named_object(obj)

    def placements(self, target: SceneObject, config: AlignConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
        # the anchor pelvis on rings around the footprint, facing the nearest point of it
        return ring_placements(target, np.linspace(config.ring[0] + 0.05,
                                                   config.ring[1] - 0.05, 3),
                               config.ring_angles, np.radians(config.facing_deg) * 0.8)

    def contact(self, pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
        return facing_from(pm, target, cand, config.ring, np.radians(config.facing_deg))

    def fit(self, scene: Scene, target: SceneObject, free_run: float) -> str | None:
        # each step covers about 0.6 m; the first and last steps are short
        steps = max((s for s in STEPS if 0.6 * (s - 1) <= free_run), default=None)
        return None if steps is None else f"s{steps}"

    def style(self, bin_: str) -> dict[str, float | int | str]:
        return {"steps": int(bin_[1:])}

    def succeeds(self, scene: SuccessScene, sample: Judged) -> bool:
        return scene.beside(sample, reach=self.reach)


WALK = Walk("walk", ("walk to", "go to", "walk over to", "approach", "head over to"), "none",
            phrasings=("move to", "make your way to", "walk up to", "go over to",
                       "step over to", "come to"),
            babel=("walk",), standoff=0.25, uses_free_run=True, camera="across_travel",
            demo_targets=("bookshelf", "television", "desk", "table", "cabinet"))
