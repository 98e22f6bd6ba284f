"""Walk to an object: the anchor (last) frame's pelvis 0.1-0.5 m from its footprint,
facing it; any named object can be the target. Fitted clips: the approach length (4, 5 or
6 steps of about 0.6 m) that the open floor in front of the target allows."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions.base import (
    NOT_TARGETS,
    ActionSpec,
    angle_diff,
    classes,
    footprint_distance,
)

if TYPE_CHECKING:
    from humanise.synth.placement import AlignConfig, Candidates, PreparedMotion, PreparedScene

_STRUCTURE = classes("wall", "floor", "ceiling")
STEPS = (4, 5, 6)  # (more would pass the 4 s clip limit for slow walks)


class Walk(ActionSpec):
    def usable(self, obj: SceneObject) -> bool:
        return obj.label not in NOT_TARGETS and obj.nyu40 not in _STRUCTURE

    def placements(self, target: SceneObject, config: AlignConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
        # the anchor pelvis on rings around the footprint, facing the nearest point of it
        facing = np.radians(config.facing_deg)
        c, s = np.cos(target.yaw), np.sin(target.yaw)
        half = np.maximum(target.size[:2] / 2.0, 0.02)  # doors and windows are flat
        rows = []
        for d in np.linspace(config.ring[0] + 0.05, config.ring[1] - 0.05, 3):
            angles = np.linspace(0, 2 * np.pi, config.ring_angles, endpoint=False)
            local = np.stack([np.cos(angles), np.sin(angles)], -1)
            # push rays out of the rectangle by d along their direction
            scale = 1.0 / np.max(np.abs(local) / half, axis=-1)
            rows.append(local * (scale + d / np.linalg.norm(local, axis=-1))[:, None])
        xy = np.concatenate(rows) @ np.array([[c, s], [-s, c]]) + target.center[:2]
        _, nearest = footprint_distance(target, xy)
        towards = np.arctan2(nearest[:, 1] - xy[:, 1], nearest[:, 0] - xy[:, 0])
        deltas = np.linspace(-facing, facing, 5) * 0.8
        return np.repeat(xy, len(deltas), axis=0), (towards[:, None] + deltas[None]).reshape(-1)

    def contact(self, pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
        dist, nearest = footprint_distance(target, cand.xy)
        towards = np.arctan2(nearest[:, 1] - cand.xy[:, 1], nearest[:, 0] - cand.xy[:, 0])
        facing = angle_diff(pm.ref_angle + cand.theta, towards) <= np.radians(config.facing_deg)
        return (dist >= config.ring[0]) & (dist <= config.ring[1]), facing

    def fit(self, scene: Scene, target: SceneObject, free_run: float) -> str | None:
        # each step covers about 0.6 m; the first and last steps are short
        steps = max((s for s in STEPS if 0.6 * (s - 1) <= free_run), default=None)
        return None if steps is None else f"s{steps}"

    def style(self, bin_: str) -> dict[str, float | int]:
        return {"steps": int(bin_[1:])}


WALK = Walk("walk", ("walk to", "go to", "walk over to", "approach", "head over to"), "none",
            phrasings=("move to", "make your way to", "walk up to", "go over to",
                       "step over to", "come to"))
