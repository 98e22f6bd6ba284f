"""Open a door, cabinet, wardrobe, fridge or drawers: at the anchor frame (the grasp) a
palm lies on the target's front face (``FACE_GAP`` in front of it to ``FACE_INSIDE``
into the box), inside its outline by ``FACE_MARGIN``, and the body faces the face within 15
degrees; the forearms and hands may touch it. Fitted clips: the handle's height on the
front (``handle_height``) and whether it opens on a hinge or as a drawer. Success: at some
frame (the judged one: where a palm comes nearest the front) a palm is within
``SUCCESS_GAP`` of the face and inside its outline, the body standing, no other object in
it."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from humanise.body.skeleton import hand_points
from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions.base import (
    Face,
    HandAction,
    PalmGoal,
    angle_diff,
    classes,
    face_placements,
    front_faces,
    labelled,
    placed_hands,
)

if TYPE_CHECKING:
    from humanise.motion.generators import Planner
    from humanise.synth.actions.success import Judged, SuccessScene
    from humanise.synth.placement import AlignConfig, Candidates, PreparedMotion, PreparedScene

OPENABLE = frozenset({"door", "cabinet", "kitchen cabinet", "wardrobe", "closet",
                      "refrigerator", "fridge", "dresser", "nightstand", "night stand",
                      "drawer", "chest of drawers", "tv stand", "cupboard", "locker"})
DRAWERS = frozenset({"dresser", "nightstand", "night stand", "drawer", "chest of drawers"})
_OPENABLE_CLASSES = classes("door", "cabinet", "dresser", "refrigerator", "nightstand")
FACE_GAP, FACE_INSIDE, FACE_MARGIN = 0.04, 0.02, 0.03  # metres
SUCCESS_GAP = 0.06
FACING_DEG = 15.0
HANDS = frozenset({"left_wrist", "right_wrist"})  # the forearms and the hands beyond
HANDLE_RANGE = (0.2, 1.1)  # what the generator makes (MOTION_FACTS)


def handle_height(target: SceneObject) -> float:
    """Where its handle is: about 1 m up on tall fronts, 8-10 cm under the top of low
    ones (MOTION_FACTS: doors and fridges 0.9-1.1 m, cabinets 0.6-1.0 m)."""
    top = float(target.center[2] + target.size[2] / 2.0)
    return float(np.clip(min(1.0, top - 0.09), *HANDLE_RANGE))


def on_face(face: Face, palms: np.ndarray, gap: float, margin: float) -> np.ndarray:
    """``[...]`` whether palms ``[..., 3]`` lie on the face: ``gap`` out to ``FACE_INSIDE``
    in, ``margin`` inside its outline."""
    out, along, z = np.moveaxis(face.local(palms), -1, 0)
    return ((out <= gap) & (out >= -FACE_INSIDE) & (np.abs(along) <= face.half_width - margin)
            & (z >= face.bottom + margin) & (z <= face.top - margin))


class Open(HandAction):  # its anchor: the grasp
    def planner(self) -> Planner:
        from humanise.motion.generators.open import plan_open

        return plan_open

    def usable(self, obj: SceneObject) -> bool:
        return labelled(obj, OPENABLE, _OPENABLE_CLASSES) and obj.size[2] >= 0.3

    def placements(self, target: SceneObject, config: AlignConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
        return face_placements(front_faces(target), np.arange(0.35, 0.81, 0.05), 0.06, 0.3,
                               np.radians(8.0))

    def contact(self, pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
        palms = placed_hands(pm, cand)
        contact = np.zeros(len(cand), dtype=bool)
        facing = np.zeros(len(cand), dtype=bool)
        heading = pm.ref_angle + cand.theta
        for face in front_faces(target):
            touching = on_face(face, palms, FACE_GAP, FACE_MARGIN).any(axis=1)
            into = np.arctan2(-face.normal[1], -face.normal[0])
            faces_it = angle_diff(heading, into) <= np.radians(FACING_DEG)
            contact |= touching & faces_it
            facing |= faces_it
        return contact, facing

    def fit(self, scene: Scene, target: SceneObject, free_run: float) -> str | None:
        kind = "d" if target.label in DRAWERS else "h"
        return f"{kind}{int(round(handle_height(target) * 100)):03d}"

    def style(self, bin_: str) -> dict[str, float | int | str]:
        return {"opening": "drawer" if bin_[0] == "d" else "hinged",
                "handle_height_m": int(bin_[1:]) / 100.0}

    def judged_frame(self, scene: SuccessScene, joints: np.ndarray) -> int:
        palms = hand_points(joints)  # [T, 2, 3]
        gaps = np.stack([np.abs(face.local(palms)[..., 0]) for face in front_faces(
            scene.target)]).min(axis=(0, 2))
        return int(np.argmin(gaps))

    def palm_goals(self, target: SceneObject, surface: float | None) -> list[PalmGoal]:
        return [PalmGoal(face.centre, face.normal, face.along,
                         np.array([-FACE_INSIDE, -(face.half_width - FACE_MARGIN),
                                   face.bottom + FACE_MARGIN]),
                         np.array([FACE_GAP, face.half_width - FACE_MARGIN,
                                   face.top - FACE_MARGIN]))
                for face in front_faces(target)]

    def succeeds(self, scene: SuccessScene, sample: Judged) -> bool:
        palms = hand_points(sample.joints[sample.frame])
        touching = any(on_face(face, palms, SUCCESS_GAP, 0.0).any()
                       for face in front_faces(scene.target))
        return (touching and scene.outside(sample) and scene.standing(sample)
                and scene.clear_of_others(sample))


OPEN = Open("open", ("open", "pull open", "open up"), "hand", touching=HANDS,
            phrasings=("swing open", "pull on the handle of", "open the door of"),
            babel=("open", "open something"), standoff=0.4, camera="front",
            demo_targets=("cabinet", "refrigerator", "door", "nightstand"))
