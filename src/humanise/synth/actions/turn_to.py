"""Turn to an object: a step turn in place whose last frame faces the target's nearest
point within 15 degrees, from 0.4-2.2 m of its footprint; any named object can be the
target (a window or a door too). The clips are not fitted to a target: how far one turns
depends on where one faced before, which nothing in a scene fixes, so the variants of the
one bin spread the turn over 45-180 degrees either way. Success: at the last frame within
``REACH`` of the footprint, facing it within 30 degrees, standing, having turned at least
``TURNED`` degrees over the clip."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from humanise.synth.actions.base import StandingFacing
from humanise.synth.actions.footprint import angle_diff, heading

if TYPE_CHECKING:
    from humanise.motion.generators import Planner
    from humanise.synth.actions.success import Judged, SuccessScene

RING = (0.4, 2.2)  # metres from the footprint
FACING_DEG = 15.0
REACH = 2.5
TURNED = 30.0  # degrees the body turned between the first frame and the judged one


def turned(sample: Judged) -> float:
    """Degrees between the body's heading at the first frame and at the judged one."""
    return float(np.degrees(angle_diff(np.array(heading(sample.global_orient[0])),
                                       heading(sample.global_orient[sample.frame]))))


class TurnTo(StandingFacing):
    def planner(self) -> Planner:
        from humanise.motion.generators.turn import plan_turn_to

        return plan_turn_to

    def succeeds(self, scene: SuccessScene, sample: Judged) -> bool:
        return scene.beside(sample, reach=self.reach) and turned(sample) >= TURNED


TURN_TO = TurnTo("turn_to", ("turn to", "turn towards", "turn around to face"), "none",
                 phrasings=("turn to face", "face", "turn and look at", "turn round to"),
                 babel=("turn",), standoff=0.5, every_target=False, reach=REACH, camera="front",
                 rings=(0.5, 0.9, 1.4, 2.0), ring=RING, facing_deg=FACING_DEG,
                 demo_targets=("window", "television", "door", "bookshelf"))
