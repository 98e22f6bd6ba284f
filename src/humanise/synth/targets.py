"""Which scene objects an action can use as its target."""

from __future__ import annotations

from humanise.scene.labels import NYU40_IDS
from humanise.scene.types import SceneObject

# fine labels and NYU40 classes (for scans whose labels are only NYU40)
SEATS = frozenset({"chair", "armchair", "sofa", "couch", "bed", "toilet", "stool", "bench",
                   "office chair", "ottoman"})
BEDS = frozenset({"bed", "sofa", "couch"})
_SEAT_CLASSES = frozenset(NYU40_IDS[n] for n in ("chair", "sofa", "bed", "toilet"))
_BED_CLASSES = frozenset(NYU40_IDS[n] for n in ("sofa", "bed"))
# structure and clutter a person does not walk "to"
_NOT_TARGETS = frozenset({"wall", "floor", "ceiling", "object", "otherstructure",
                          "otherfurniture", "otherprop", "unlabelled", "unknown"})
_NOT_TARGET_CLASSES = frozenset(NYU40_IDS[n] for n in ("wall", "floor", "ceiling"))


def usable(obj: SceneObject, action: str) -> bool:
    """Whether ``obj`` can be the target of ``action``."""
    if action in ("sit", "stand_up"):
        return obj.label in SEATS or (obj.label not in _NOT_TARGETS
                                      and obj.nyu40 in _SEAT_CLASSES)
    if action == "lie_down":
        return obj.label in BEDS or (obj.label not in _NOT_TARGETS
                                     and obj.nyu40 in _BED_CLASSES)
    if action == "walk":
        return obj.label not in _NOT_TARGETS and obj.nyu40 not in _NOT_TARGET_CLASSES
    return False


def contact_kind(action: str) -> str:
    """What the anchor frame touches: a seat, a lying surface or nothing (a walk's end)."""
    return {"sit": "seat", "stand_up": "seat", "lie_down": "surface"}.get(action, "none")

