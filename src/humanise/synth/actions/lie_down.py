"""Lie down on a bed or a sofa: at the last frame the buttocks and back rest on its top
surface and ``inside_share`` of the body lies over its footprint, along its long axis.
The whole body may touch it. Fitted clips: the surface's height, 0.30-0.80 m. Success:
the pelvis rests on the surface, no other object in the body
(``success.SuccessScene.resting``). Beds and sofas are in two of the five procedural
room types, so rooms that have them get twice the clips (``weight``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions.base import (
    ActionSpec,
    classes,
    footprint_distance,
    footprint_grid,
    height_bin,
    labelled,
    resting_contact,
)
from humanise.synth.sweep import place

if TYPE_CHECKING:
    from humanise.motion.generators import Planner
    from humanise.synth.actions.success import Judged, SuccessScene
    from humanise.synth.placement import AlignConfig, Candidates, PreparedMotion, PreparedScene

BEDS = frozenset({"bed", "sofa", "couch"})
_BED_CLASSES = classes("sofa", "bed")
SURFACE_RANGE = (0.30, 0.80)


class LieDown(ActionSpec):
    def planner(self) -> Planner:
        from humanise.motion.generators import plan_lie_down

        return plan_lie_down

    def usable(self, obj: SceneObject) -> bool:
        return labelled(obj, BEDS, _BED_CLASSES)

    def placements(self, target: SceneObject, config: AlignConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
        grid = footprint_grid(target, 1.5 * config.grid_step)
        # the head towards either end of the long axis
        long_axis = target.yaw + (0.0 if target.size[0] >= target.size[1] else np.pi / 2)
        yaws = (long_axis + np.array([0.0, np.pi])[:, None]
                + np.radians([-12.0, 0.0, 12.0])[None]).reshape(-1)
        return np.repeat(grid, len(yaws), axis=0), np.tile(yaws, len(grid))

    def contact(self, pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
        contact, transforms = resting_contact(pm, ps, target, cand, config)
        if contact.any():  # the whole body over the footprint, where the back rests
            idx = np.flatnonzero(contact)
            body = place(pm.anchor_vertices, transforms[idx, :3, :3], transforms[idx, :3, 3])
            dist, _ = footprint_distance(target, body[..., :2].reshape(-1, 2))
            inside = (dist.reshape(len(idx), -1) <= 0.05).mean(axis=1)
            contact[idx] = inside >= config.inside_share
        return contact, np.ones(len(cand), dtype=bool)

    def fit(self, scene: Scene, target: SceneObject, free_run: float) -> str | None:
        return height_bin(scene, target, *SURFACE_RANGE)

    def style(self, bin_: str) -> dict[str, float | int | str]:
        return {"surface_height_m": int(bin_[1:]) / 100.0}

    def succeeds(self, scene: SuccessScene, sample: Judged) -> bool:
        return scene.resting(sample)


LIE_DOWN = LieDown("lie_down", ("lie down on", "lie on", "stretch out on"), "surface",
                   touching=None,
                   phrasings=("lay down on", "lie flat on", "recline on", "have a lie down on",
                              "go to bed on"),
                   babel=("lie", "lie down"), weight=2, camera="across_body",
                   demo_targets=("bed", "sofa"))
