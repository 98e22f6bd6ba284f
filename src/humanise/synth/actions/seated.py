"""Sit down on and stand up from a seat: the buttocks on the target's seat (its dominant
upward surface) at the anchor frame (the last for sit, the first for stand up), facing
within ``facing_deg`` of its front. Fitted clips: the seat's height, 0.34-0.70 m.
Success: the pelvis rests on the seat at the anchor frame, no other object in the body
(``success.SuccessScene.resting``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions.base import (
    ActionSpec,
    angle_diff,
    classes,
    footprint_grid,
    height_bin,
    labelled,
    resting_contact,
)

if TYPE_CHECKING:
    from humanise.motion.generators import Planner
    from humanise.synth.actions.success import Judged, SuccessScene
    from humanise.synth.placement import AlignConfig, Candidates, PreparedMotion, PreparedScene

SEATS = frozenset({"chair", "armchair", "sofa", "couch", "bed", "toilet", "stool", "bench",
                   "office chair", "ottoman"})
_SEAT_CLASSES = classes("chair", "sofa", "bed", "toilet")
SEAT_RANGE = (0.34, 0.70)  # what the procedural generator makes (MOTION_FACTS)
# the bones that rest on a seat or lean on a backrest
SEATED_BONES = frozenset({"spine1", "spine2", "spine3", "left_hip", "right_hip", "left_knee",
                          "right_knee", "neck", "left_collar", "right_collar"})


class Seated(ActionSpec):
    def planner(self) -> Planner:
        from humanise.motion.generators import plan_sit, plan_stand_up

        return plan_stand_up if self.anchor_first else plan_sit

    def usable(self, obj: SceneObject) -> bool:
        return labelled(obj, SEATS, _SEAT_CLASSES)

    def placements(self, target: SceneObject, config: AlignConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
        grid = footprint_grid(target, config.grid_step)
        if target.front is not None:
            front = np.arctan2(target.front[1], target.front[0])
            facing = np.radians(config.facing_deg)
            yaws = front + np.linspace(-facing, facing, config.yaws_facing) * 0.9
        else:
            yaws = np.linspace(0, 2 * np.pi, config.yaws_free, endpoint=False)
        return np.repeat(grid, len(yaws), axis=0), np.tile(yaws, len(grid))

    def contact(self, pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
        facing = np.ones(len(cand), dtype=bool)
        if target.front is not None:
            front = np.arctan2(target.front[1], target.front[0])
            facing = angle_diff(pm.ref_angle + cand.theta, front) <= np.radians(
                config.facing_deg)
        return resting_contact(pm, ps, target, cand, config)[0], facing

    def fit(self, scene: Scene, target: SceneObject, free_run: float) -> str | None:
        return height_bin(scene, target, *SEAT_RANGE)

    def style(self, bin_: str) -> dict[str, float | int | str]:
        return {"seat_height_m": int(bin_[1:]) / 100.0}

    def succeeds(self, scene: SuccessScene, sample: Judged) -> bool:
        return scene.resting(sample)


SIT = Seated("sit", ("sit on", "sit down on", "take a seat on", "have a seat on"), "seat",
             touching=SEATED_BONES,
             phrasings=("sit down in", "be seated on", "perch on", "sit yourself down on",
                        "rest on"),
             babel=("sit",), camera="front",
             demo_targets=("sofa", "armchair", "chair", "stool", "bed"))
STAND_UP = Seated("stand_up", ("stand up from", "get up from", "rise from"), "seat",
                  anchor_first=True, touching=SEATED_BONES,
                  phrasings=("get off", "stand up off", "rise up from", "get out of",
                             "leave"),
                  babel=("stand up",), camera="front",
                  demo_targets=("stool", "armchair", "chair", "sofa", "bed"))
