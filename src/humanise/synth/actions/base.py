"""What an action is: one ``ActionSpec`` per action, behind one registry.

A spec owns everything about its action, and the rest of the code reads it instead of
testing action names: the verbs that name it, its anchor frame, which objects suit it as
a target, what the anchor frame touches (and so which body parts may touch the target),
where to try placing a clip around a target and the contact test there, how a procedural
clip is fitted to a target, its procedural generator and BABEL categories, its success
test (``humanise.synth.actions.success``), how the render looks at it and the objects the
demo tries it on. Adding an action is one module with one spec, registered in
``humanise.synth.actions``.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Literal

import numpy as np

from humanise.body.skeleton import hand_points
from humanise.scene.labels import NYU40_IDS
from humanise.scene.surfaces import support_height
from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions.footprint import angle_diff, footprint_distance
from humanise.synth.sweep import place

if TYPE_CHECKING:
    from humanise.motion.generators import Planner
    from humanise.motion.types import Motion
    from humanise.synth.actions.success import Judged, SuccessScene
    from humanise.synth.placement import AlignConfig, Candidates, PreparedMotion, PreparedScene

# what the anchor frame touches: a seat with the buttocks, a lying surface with the
# buttocks and back, the target with a hand (open, place), or nothing (walk, turn, jump)
Contact = Literal["seat", "surface", "hand", "none"]
# how the render's side view looks at a clip: at the body's front in the anchor pose,
# across the body lying in it, or across the main direction of travel
Camera = Literal["front", "across_body", "across_travel"]
# structure and clutter a person does not use or walk "to"
NOT_TARGETS = frozenset({"wall", "floor", "ceiling", "object", "otherstructure",
                         "otherfurniture", "otherprop", "unlabelled", "unknown"})
HEIGHT_BIN = 0.02  # metres: fitted heights are this close (contact allows 5 cm)


def classes(*names: str) -> frozenset[int]:
    return frozenset(NYU40_IDS[n] for n in names)


_STRUCTURE = classes("wall", "floor", "ceiling")


def any_named_object(obj: SceneObject) -> bool:
    """Whether ``obj`` is a named object, not the room's structure or clutter: what one can
    walk to, turn to or jump in front of."""
    return obj.label not in NOT_TARGETS and obj.nyu40 not in _STRUCTURE


def labelled(obj: SceneObject, labels: frozenset[str], nyu40: frozenset[int]) -> bool:
    """Whether ``obj`` is one of ``labels``, or of the ``nyu40`` classes when its own label
    is no name (scans labelled with NYU40 classes only)."""
    return obj.label in labels or (obj.label not in NOT_TARGETS and obj.nyu40 in nyu40)


def ring_placements(target: SceneObject, distances: np.ndarray, angles: int, spread: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Anchor pelvis positions on rings ``distances`` outside the target's footprint
    (``angles`` directions each), each facing the footprint's nearest point within five
    yaws over ``+-spread``: ``([C, 2], [C])``."""
    c, s = np.cos(target.yaw), np.sin(target.yaw)
    half = np.maximum(target.size[:2] / 2.0, 0.02)  # doors and windows are flat
    rows = []
    for d in distances:
        ray = np.linspace(0, 2 * np.pi, angles, endpoint=False)
        local = np.stack([np.cos(ray), np.sin(ray)], -1)
        # push rays out of the rectangle by d along their direction
        scale = 1.0 / np.max(np.abs(local) / half, axis=-1)
        rows.append(local * (scale + d / np.linalg.norm(local, axis=-1))[:, None])
    xy = np.concatenate(rows) @ np.array([[c, s], [-s, c]]) + target.center[:2]
    _, nearest = footprint_distance(target, xy)
    towards = np.arctan2(nearest[:, 1] - xy[:, 1], nearest[:, 0] - xy[:, 0])
    deltas = np.linspace(-spread, spread, 5)
    return np.repeat(xy, len(deltas), axis=0), (towards[:, None] + deltas[None]).reshape(-1)


def facing_from(pm: PreparedMotion, target: SceneObject, cand: Candidates,
                ring: tuple[float, float], facing: float) -> tuple[np.ndarray, np.ndarray]:
    """(within ``ring`` of the footprint, facing its nearest point within ``facing``
    radians) per candidate, at the anchor frame."""
    dist, nearest = footprint_distance(target, cand.xy)
    towards = np.arctan2(nearest[:, 1] - cand.xy[:, 1], nearest[:, 0] - cand.xy[:, 0])
    facing_ok = angle_diff(pm.ref_angle + cand.theta, towards) <= facing
    return (dist >= ring[0]) & (dist <= ring[1]), facing_ok


@dataclasses.dataclass(frozen=True)
class Face:
    """A vertical face of an object's box: its centre on the floor plan, outward normal and
    the direction along it (unit, xy), half its width and its bottom and top heights."""

    centre: np.ndarray
    normal: np.ndarray
    along: np.ndarray
    half_width: float
    bottom: float
    top: float

    def local(self, points: np.ndarray) -> np.ndarray:
        """``[..., 3]`` points as (outward distance, along, height)."""
        rel = points[..., :2] - self.centre
        return np.stack([rel @ self.normal, rel @ self.along, points[..., 2]], axis=-1)


def front_faces(target: SceneObject) -> list[Face]:
    """The faces one opens the target from: its front's (the box side nearest the front
    direction), or both sides of a flat object without a front (a door)."""
    c, s = np.cos(target.yaw), np.sin(target.yaw)
    axes = [np.array([c, s]), np.array([-s, c])]  # the box's local x and y
    half = target.size[:2] / 2.0
    bottom = float(target.center[2] - target.size[2] / 2.0)
    top = float(target.center[2] + target.size[2] / 2.0)
    if target.front is not None:
        front = np.asarray(target.front[:2], dtype=np.float64)
        k, sign = max(((k, sg) for k in (0, 1) for sg in (1.0, -1.0)),
                      key=lambda ks: ks[1] * float(axes[ks[0]] @ front))
        sides = [(k, sign)]
    else:
        k = int(np.argmin(half))
        sides = [(k, 1.0), (k, -1.0)]
    faces = []
    for k, sign in sides:
        normal = sign * axes[k]
        faces.append(Face(target.center[:2] + normal * half[k], normal,
                          np.array([-normal[1], normal[0]]), float(half[1 - k]), bottom, top))
    return faces


def face_placements(faces: list[Face], distances: np.ndarray, step: float,
                    beyond: float, spread: float) -> tuple[np.ndarray, np.ndarray]:
    """Anchor pelvis positions ``distances`` out from each face, ``step`` apart along it
    (``beyond`` past its ends), facing into it within three yaws over ``+-spread``."""
    xy, yaws = [], []
    for face in faces:
        width = face.half_width + beyond
        along = np.arange(-width, width + 1e-9, step)
        grid = (face.centre + distances[:, None, None] * face.normal
                + along[None, :, None] * face.along).reshape(-1, 2)
        facing = float(np.arctan2(-face.normal[1], -face.normal[0]))
        for delta in np.linspace(-spread, spread, 3):
            xy.append(grid)
            yaws.append(np.full(len(grid), facing + delta))
    return np.concatenate(xy), np.concatenate(yaws)


def placed_hands(pm: PreparedMotion, cand: Candidates) -> np.ndarray:
    """The anchor frame's palms (left, right) per candidate, scene frame: ``[C, 2, 3]``."""
    transforms = cand.transforms(pm)
    return place(pm.anchor_hands, transforms[:, :3, :3], transforms[:, :3, 3])


def footprint_grid(target: SceneObject, step: float) -> np.ndarray:
    """Points ``step`` apart over the target's footprint, 5 cm in from its edges."""
    c, s = np.cos(target.yaw), np.sin(target.yaw)
    half = np.maximum(target.size[:2] / 2.0 - 0.05, 0.02)
    gx = np.arange(-half[0], half[0] + 1e-9, step)
    gy = np.arange(-half[1], half[1] + 1e-9, step)
    local = np.stack(np.meshgrid(gx - gx.mean(), gy - gy.mean(), indexing="ij"),
                     -1).reshape(-1, 2)
    return local @ np.array([[c, s], [-s, c]]) + target.center[:2]


def height_bin(scene: Scene, target: SceneObject, low: float, high: float) -> str | None:
    """The target's top surface height as a fitting bin (``h046``: 0.46 m), or None when
    it has none or it lies outside ``[low, high]``."""
    height = support_height(scene, target)
    if height is None or not low <= height <= high:
        return None
    return f"h{int(round(height / HEIGHT_BIN)) * int(round(HEIGHT_BIN * 100)):03d}"


def resting_contact(pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                    cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
    """The anchor frame's contact patch (buttocks, or buttocks and back) over the target's
    top surface and within ``seat_contact`` of it; also the placed patch (for more tests)."""
    transforms = cand.transforms(pm)
    patch = place(pm.anchor_vertices[pm.patch], transforms[:, :3, :3], transforms[:, :3, 3])
    centre = patch[..., :2].mean(axis=1)
    low = patch[..., 2].min(axis=1)
    surface = ps.surface(target)
    if surface is None:
        return np.zeros(len(cand), dtype=bool), transforms
    height, tree2d = surface
    under = tree2d.query_ball_point(centre, 0.08, return_length=True) >= 3
    return under & (np.abs(low - height) <= config.seat_contact), transforms


@dataclasses.dataclass(frozen=True)
class ActionSpec:
    """One action's rules (see the module doc); subclasses fill in the methods."""

    name: str
    verbs: tuple[str, ...]  # the first is the canonical one
    contact_kind: Contact  # what the anchor frame touches
    anchor_first: bool = False  # the anchor is the first frame (stand up), else the last
    # body parts (canonical joint names) allowed to touch the target; None: the whole body
    touching: frozenset[str] | None = frozenset()
    # more ways to say it, beyond ``verbs``: training paraphrases draw from both
    # (``humanise.synth.language.paraphrase``); synthesis keeps to ``verbs``
    phrasings: tuple[str, ...] = ()
    babel: tuple[str, ...] = ()  # BABEL action categories that mean it
    weight: int = 1  # fitted clips per scene: this many times N (actions with rare targets)
    # every usable target gets a fitted clip (else N clips over a random few: actions that
    # suit nearly every object would crowd the others out)
    every_target: bool = True
    uses_free_run: bool = False  # ``fit`` needs the open floor in front of the target
    reach: float = 0.5  # metres from the footprint a body beside the target may stand
    # metres outside the footprint where generation puts a body decoded inside the target
    # (``humanise.model.standoff``); 0: the action rests on its target
    standoff: float = 0.0
    camera: Camera = "across_travel"
    demo_targets: tuple[str, ...] = ()  # labels the demo tries it on, best first

    @property
    def all_phrases(self) -> tuple[str, ...]:
        return self.verbs + self.phrasings

    def planner(self) -> Planner | None:
        """The procedural generator (``humanise.motion.generators``, imported when asked
        for: it needs torch), or None when the action's clips come from files only."""
        return None

    def anchor_frame(self, num_frames: int) -> int:
        """The anchor of a clip of ``num_frames`` frames: its first or its last."""
        return 0 if self.anchor_first else num_frames - 1

    def anchor_of(self, motion: Motion, joints: np.ndarray) -> int:
        """The anchor frame of a clip (``joints``: its posed ``[T, 22, 3]``): the first or
        the last frame, unless the action's anchor lies inside its clips."""
        return self.anchor_frame(motion.num_frames)

    def usable(self, obj: SceneObject) -> bool:
        """Whether ``obj`` can be this action's target."""
        raise NotImplementedError

    def placements(self, target: SceneObject, config: AlignConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Where to try the anchor pelvis (``[C, 2]``) and which way it faces (``[C]``)."""
        raise NotImplementedError

    def contact(self, pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
        """(contact ok, facing ok) per candidate, at the anchor frame."""
        raise NotImplementedError

    def fit(self, scene: Scene, target: SceneObject, free_run: float) -> str | None:
        """The bin of procedural clips fitted to ``target`` (``free_run``: the straight
        walk over open floor that ends beside it), or None when none can use it."""
        raise NotImplementedError

    def style(self, bin_: str) -> dict[str, float | int | str]:
        """The procedural style values a fitting bin fixes."""
        raise NotImplementedError

    def succeeds(self, scene: SuccessScene, sample: Judged) -> bool:
        """Whether a sample did it (``success.Judged``: its joints, its orientation and
        its body mesh at the anchor frame)."""
        raise NotImplementedError

    def judged_frame(self, scene: SuccessScene, joints: np.ndarray) -> int:
        """The frame of a sample (``joints``: ``[T, 22, 3]``, scene frame) its success
        test judges: the anchor, found in the motion where it lies inside the clip."""
        return self.anchor_frame(len(joints))

    def crop(self, frames: int, max_frames: int) -> slice:
        """The frames of a longer clip a model keeps: the ones next to the anchor."""
        if frames <= max_frames:
            return slice(0, frames)
        return slice(0, max_frames) if self.anchor_first else slice(frames - max_frames, frames)


@dataclasses.dataclass(frozen=True)
class StandingFacing(ActionSpec):
    """An action done on the spot that ends facing the target from ``ring`` metres of its
    footprint, within ``facing_deg`` (turn to, jump up): any named object suits it, its
    placements are on rings ``rings`` metres out, and nothing in a room fixes its clips
    (one fitting bin)."""

    rings: tuple[float, ...] = ()
    ring: tuple[float, float] = (0.0, 0.0)
    facing_deg: float = 15.0

    def usable(self, obj: SceneObject) -> bool:
        return any_named_object(obj)

    def placements(self, target: SceneObject, config: AlignConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
        return ring_placements(target, np.array(self.rings), config.ring_angles,
                               np.radians(self.facing_deg) * 0.8)

    def contact(self, pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
        return facing_from(pm, target, cand, self.ring, np.radians(self.facing_deg))

    def fit(self, scene: Scene, target: SceneObject, free_run: float) -> str | None:
        return "any"

    def style(self, bin_: str) -> dict[str, float | int | str]:
        return {}


@dataclasses.dataclass(frozen=True)
class PalmGoal:
    """Where a palm should be at a hand action's anchor: a box on the floor plan (its
    centre, its two unit axes) with bounds ``lo``, ``hi`` along them and in height."""

    centre: np.ndarray  # [2]
    axis_x: np.ndarray  # [2]
    axis_y: np.ndarray  # [2]
    lo: np.ndarray  # [3]: along x, along y, height
    hi: np.ndarray  # [3]


class HandAction(ActionSpec):
    """An action whose anchor lies inside its clips, where a hand touches the target
    (open, place): the frame the generator recorded, else (a BABEL clip) the one where a
    palm reaches farthest from the pelvis over the floor plan."""

    def palm_goals(self, target: SceneObject, surface: float | None) -> list[PalmGoal]:
        """Where its success test wants a palm (one box each way to do it; ``surface``:
        the target's support height): what the refinement pulls the reaching palm into.
        None given (the default), it pulls the palm onto the target's box."""
        return []

    def anchor_of(self, motion: Motion, joints: np.ndarray) -> int:
        if "anchor_frame" in motion.source:
            return int(motion.source["anchor_frame"])
        palms = hand_points(joints)
        return int(np.argmax(np.linalg.norm(palms[..., :2] - joints[:, None, 0, :2],
                                            axis=-1).max(axis=1)))
