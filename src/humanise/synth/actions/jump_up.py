"""Jump up in front of an object: a jump in place whose last frame stands 0.25-0.8 m from
the target's footprint, facing it within 15 degrees; any named object can be the target.
The clips are not fitted to a target (one bin, its variants differ in height, depth and
timing). Success: at the last frame within ``REACH`` of the footprint, facing it, standing,
and both ankles rose at least ``LIFT`` above their landed height at one moment."""

from __future__ import annotations

from typing import TYPE_CHECKING

from humanise.body.skeleton import joint_index
from humanise.synth.actions.base import StandingFacing

if TYPE_CHECKING:
    from humanise.motion.generators import Planner
    from humanise.synth.actions.success import Judged, SuccessScene

RING = (0.25, 0.8)  # metres from the footprint at the last frame
FACING_DEG = 15.0
REACH = 0.8
LIFT = 0.10  # metres: both ankles off the floor by this much in the flight
_ANKLES = [joint_index("left_ankle"), joint_index("right_ankle")]


def flew(sample: Judged, lift: float = LIFT) -> bool:
    """Whether both ankles were ``lift`` above their height at the judged frame at once."""
    ankles = sample.joints[:, _ANKLES, 2]
    return bool((ankles.min(axis=1) - ankles[sample.frame].max() >= lift).any())


class JumpUp(StandingFacing):
    def planner(self) -> Planner:
        from humanise.motion.generators.jump import plan_jump_up

        return plan_jump_up

    def succeeds(self, scene: SuccessScene, sample: Judged) -> bool:
        return scene.beside(sample, reach=self.reach) and flew(sample)


JUMP_UP = JumpUp("jump_up", ("jump up in front of", "jump in front of", "hop up in front of"),
                 "none", phrasings=("do a jump in front of", "leap up in front of",
                                    "jump up and down in front of"),
                 babel=("jump",), standoff=0.45, every_target=False, reach=REACH, camera="front",
                 rings=(0.3, 0.5, 0.7), ring=RING, facing_deg=FACING_DEG,
                 demo_targets=("bed", "sofa", "table", "bookshelf"))
