"""Place something on a table, desk, shelf, counter or the top of a cabinet: at the anchor
frame (the release) a palm is over the target's top surface (at least three of its
surface points within ``OVER`` of it on the floor plan) and 0-5 cm above it, the body
facing the footprint's nearest point within 30 degrees; the forearms and hands may touch
it. Fitted clips: the top surface's height, 0.40-1.10 m. Success: at the judged frame
(where a palm comes nearest the surface) a palm is over the surface and within
``SUCCESS_ABOVE`` of it, the body standing, no other object in it."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from humanise.body.skeleton import hand_points
from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions.base import (
    HandAction,
    PalmGoal,
    angle_diff,
    classes,
    footprint_distance,
    height_bin,
    labelled,
    placed_hands,
    ring_placements,
)
from humanise.synth.actions.open import HANDS

if TYPE_CHECKING:
    from humanise.motion.generators import Planner
    from humanise.synth.actions.success import Judged, SuccessScene
    from humanise.synth.placement import AlignConfig, Candidates, PreparedMotion, PreparedScene

SURFACES = frozenset({"table", "coffee table", "end table", "side table", "desk", "counter",
                      "kitchen counter", "shelf", "nightstand", "night stand", "dresser",
                      "cabinet", "tv stand", "sideboard", "dining table"})
_SURFACE_CLASSES = classes("table", "desk", "counter", "shelves", "nightstand", "dresser",
                           "cabinet")
SURFACE_RANGE = (0.40, 1.10)  # what the generator makes (MOTION_FACTS)
ABOVE = (0.0, 0.05)  # metres: the palm over the surface at the release
SUCCESS_ABOVE = (-0.02, 0.08)
OVER = 0.06  # metres: surface points this close to the palm on the floor plan
FACING_DEG = 30.0


class Place(HandAction):  # its anchor: the release
    def planner(self) -> Planner:
        from humanise.motion.generators.place import plan_place

        return plan_place

    def usable(self, obj: SceneObject) -> bool:
        return labelled(obj, SURFACES, _SURFACE_CLASSES)

    def placements(self, target: SceneObject, config: AlignConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
        return ring_placements(target, np.array([0.12, 0.2, 0.28, 0.36]), config.ring_angles,
                               np.radians(20.0))

    def contact(self, pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
        dist, nearest = footprint_distance(target, cand.xy)
        towards = np.arctan2(nearest[:, 1] - cand.xy[:, 1], nearest[:, 0] - cand.xy[:, 0])
        facing = angle_diff(pm.ref_angle + cand.theta, towards) <= np.radians(FACING_DEG)
        surface = ps.surface(target)
        if surface is None:
            return np.zeros(len(cand), dtype=bool), facing
        height, tree2d = surface
        palms = placed_hands(pm, cand)  # [C, 2, 3]
        over = tree2d.query_ball_point(palms[..., :2].reshape(-1, 2), OVER,
                                       return_length=True).reshape(len(cand), 2) >= 3
        above = palms[..., 2] - height
        return (over & (above >= ABOVE[0]) & (above <= ABOVE[1])).any(axis=1), facing

    def fit(self, scene: Scene, target: SceneObject, free_run: float) -> str | None:
        return height_bin(scene, target, *SURFACE_RANGE)

    def style(self, bin_: str) -> dict[str, float | int | str]:
        return {"surface_height_m": int(bin_[1:]) / 100.0}

    def judged_frame(self, scene: SuccessScene, joints: np.ndarray) -> int:
        if scene.surface is None:
            return self.anchor_frame(len(joints))
        palms = hand_points(joints)  # [T, 2, 3]
        dist, _ = footprint_distance(scene.target, palms[..., :2].reshape(-1, 2))
        gap = np.abs(palms[..., 2] - scene.surface).reshape(-1) + dist
        return int(np.argmin(gap.reshape(len(joints), 2).min(axis=1)))

    def palm_goals(self, target: SceneObject, surface: float | None) -> list[PalmGoal]:
        if surface is None:
            return []
        c, s = np.cos(target.yaw), np.sin(target.yaw)
        inside = np.maximum(target.size[:2] / 2.0 - OVER, 0.0)  # over the top, off its edge
        return [PalmGoal(target.center[:2], np.array([c, s]), np.array([-s, c]),
                         np.array([-inside[0], -inside[1], surface + 0.01]),
                         np.array([inside[0], inside[1], surface + ABOVE[1]]))]

    def succeeds(self, scene: SuccessScene, sample: Judged) -> bool:
        if scene.surface is None:
            return False
        palms = hand_points(sample.joints[sample.frame])
        dist, _ = footprint_distance(scene.target, palms[:, :2])
        above = palms[:, 2] - scene.surface
        over = (dist <= 0.0) & (above >= SUCCESS_ABOVE[0]) & (above <= SUCCESS_ABOVE[1])
        return (bool(over.any()) and scene.outside(sample) and scene.standing(sample)
                and scene.clear_of_others(sample))


PLACE = Place("place", ("place something on", "put something on", "set something down on"),
              "hand", touching=HANDS,
              phrasings=("put an object on", "lay something on", "leave something on",
                         "put something down on"),
              babel=("place something",), standoff=0.2, camera="front",
              demo_targets=("table", "desk", "coffee table", "nightstand"))
