"""What an action is to synthesis: one ``ActionSpec`` per action, behind one registry.

A spec says which objects the action can use as its target, which frame of a clip is its
anchor, what the anchor frame touches (and so which body parts may touch the target), where
to try placing a clip around a target, the contact test, how a procedural clip is fitted to
a target, and the verbs that name it. Adding an action (jump up, turn to, open, place) is
one module with one spec, registered in ``humanise.synth.actions``.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Literal

import numpy as np

from humanise.scene.labels import NYU40_IDS
from humanise.scene.surfaces import support_height
from humanise.scene.types import Scene, SceneObject
from humanise.synth.sweep import place

if TYPE_CHECKING:
    from humanise.synth.placement import AlignConfig, Candidates, PreparedMotion, PreparedScene

Contact = Literal["seat", "surface", "none"]
# structure and clutter a person does not use or walk "to"
NOT_TARGETS = frozenset({"wall", "floor", "ceiling", "object", "otherstructure",
                         "otherfurniture", "otherprop", "unlabelled", "unknown"})
HEIGHT_BIN = 0.02  # metres: fitted heights are this close (contact allows 5 cm)


def classes(*names: str) -> frozenset[int]:
    return frozenset(NYU40_IDS[n] for n in names)


def labelled(obj: SceneObject, labels: frozenset[str], nyu40: frozenset[int]) -> bool:
    """Whether ``obj`` is one of ``labels``, or of the ``nyu40`` classes when its own label
    is no name (scans labelled with NYU40 classes only)."""
    return obj.label in labels or (obj.label not in NOT_TARGETS and obj.nyu40 in nyu40)


def footprint_distance(obj: SceneObject, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points to the object's footprint rectangle (0 inside) and the
    nearest footprint point."""
    c, s = np.cos(obj.yaw), np.sin(obj.yaw)
    local = (xy - obj.center[:2]) @ np.array([[c, -s], [s, c]])
    half = obj.size[:2] / 2.0
    nearest_local = np.clip(local, -half, half)
    nearest = nearest_local @ np.array([[c, s], [-s, c]]) + obj.center[:2]
    return np.linalg.norm(local - nearest_local, axis=-1), nearest


def angle_diff(a: np.ndarray, b: np.ndarray | float) -> np.ndarray:
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - b))))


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

    @property
    def all_phrases(self) -> tuple[str, ...]:
        return self.verbs + self.phrasings

    def anchor_frame(self, num_frames: int) -> int:
        return 0 if self.anchor_first else num_frames - 1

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

    def style(self, bin_: str) -> dict[str, float | int]:
        """The procedural style values a fitting bin fixes."""
        raise NotImplementedError
