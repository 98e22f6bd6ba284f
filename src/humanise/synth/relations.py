"""Sr3D-style spatial relations between scene objects, as predicates on their boxes.

The five families of Sr3D (Achlioptas et al., ReferIt3D 2020), written down precisely so that a
sentence built from them can be checked (``docs/language.md`` gives the definitions in full):

- horizontal proximity: ``closest`` / ``farthest`` (footprint-to-footprint distances);
- vertical proximity: ``above`` / ``below`` (vertical order of boxes whose footprints overlap);
- ``between`` two anchors (the target's centre in the corridor joining them);
- allocentric: ``left`` / ``right`` / ``front`` / ``behind`` in the anchor's own frame;
- support: ``on`` (the target rests on the anchor) and ``supporting`` (the anchor rests on it).

Every relation has a *strict* form, which the target must satisfy, and a *loose* form, wider
by a margin, which no other object of the target's label ("distractor") may satisfy; a relation
*singles out* the target only then. ``closest`` and ``farthest`` compare distances directly
with a ratio and an absolute gap. Anchors are nameable objects of another label; for the
horizontal, between and allocentric families they must be the only object of their label in
the scene ("the door" must name one door). For the vertical and support families, as in
Sr3D, the anchor's label may repeat: the check then runs over every object of that label
("the lamp on a nightstand": no other lamp stands on any nightstand).

Geometry: an object's footprint ``F(o)`` is its oriented box projected on the floor
(``SceneObject.footprint()``); ``d(a, b)`` is the distance between two footprints as closed
sets (0 when they touch or overlap); ``ov(a, b)`` the area of their intersection; heights are
the boxes' ``bottom_z`` / ``top_z``. An object's own frame: ``front`` is ``SceneObject.front``,
its *left* is ``up x front`` (the left hand of a person sitting on a sofa, or standing in the
anchor's place and looking where it faces).
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from jaxtyping import Float

from humanise.geometry.polygons import clip_halfplane, convex_overlap
from humanise.scene.labels import NYU40_IDS
from humanise.scene.types import Scene, SceneObject

# --- which objects may be named ------------------------------------------------------------

# labels that do not name a thing a listener can pick out (structure, unlabelled clutter)
UNNAMEABLE_LABELS = frozenset({
    "", "wall", "walls", "floor", "ceiling", "object", "objects", "unknown", "unlabelled",
    "unlabeled", "otherstructure", "otherfurniture", "otherprop",
})
UNNAMEABLE_CLASSES = frozenset(NYU40_IDS[n] for n in ("wall", "floor", "ceiling"))

# Support semantics (after Sr3D's instances_that_can_support / _cannot_be_supported lists,
# extended with the procedural labels): what can carry objects on its top, and what stands
# only on the floor (so that a chair whose box touches a table top is not "on" it).
CAN_SUPPORT = frozenset({
    "table", "coffee table", "end table", "side table", "dining table", "desk", "nightstand",
    "night stand", "cabinet", "cabinets", "kitchen cabinet", "kitchen cabinets", "file cabinet",
    "bathroom cabinet", "dresser", "tv stand", "bookshelf", "bookcase", "shelf", "shelves",
    "counter", "kitchen counter", "bathroom counter", "bathroom vanity", "kitchen island",
    "bed", "mattress", "sofa", "couch", "armchair", "sofa chair", "ottoman", "bench", "stool",
    "box", "toilet", "refrigerator", "mini fridge", "microwave", "oven", "stove", "cart",
    "washing machine", "clothes dryer", "piano", "suitcase",
})
CANNOT_BE_SUPPORTED = frozenset({
    "bed", "sofa", "couch", "armchair", "sofa chair", "chair", "office chair", "table",
    "coffee table", "end table", "side table", "dining table", "desk", "nightstand",
    "night stand", "cabinet", "cabinets", "kitchen cabinet", "kitchen cabinets", "file cabinet",
    "bathroom cabinet", "dresser", "tv stand", "bookshelf", "bookcase", "shelf", "counter",
    "kitchen counter", "bathroom counter", "bathroom vanity", "kitchen island", "refrigerator",
    "mini fridge", "toilet", "sink", "bathtub", "stool", "trash can", "recycling bin", "door",
    "doors", "window", "radiator", "piano", "stove", "oven", "dishwasher", "wardrobe closet",
    "closet", "whiteboard", "blackboard", "mirror", "picture", "curtain", "curtains", "blinds",
    "column", "stairs", "staircase",
})

# --- margins (metres, ratios, degrees) ----------------------------------------------------

CLOSE_RATIO = 0.7  # closest: d(T, A) <= 0.7 d(D, A) for every distractor D (farthest: mirrored)
CLOSE_GAP = 0.3  # ... and d(D, A) - d(T, A) >= 0.3 m
NEAR_MAX = 0.5  # "near" / "next to" / "beside" (and "closest" for a unique label): d <= 0.5 m

MIN_AREA = 0.0025  # footprints smaller than 5 x 5 cm (doors, windows) have no vertical relation
VERTICAL_OVERLAP = 0.3  # above/below: ov >= 0.3 min(area T, area A) ...
VERTICAL_TOL = 0.05  # ... and T.bottom >= A.top - 0.05 m (below: T.top <= A.bottom + 0.05 m)
VERTICAL_OVERLAP_LOOSE = 0.1  # distractors: ov >= 0.1 min(areas) and 0.20 m of slack
VERTICAL_TOL_LOOSE = 0.20

SUPPORT_TOUCH = 0.05  # on: |T.bottom - A.top| <= 0.05 m ...
SUPPORT_COVER = 0.5  # ... ov >= 0.5 area(T) ...
SUPPORT_AREA_RATIO = 1.5  # ... and area(T) <= 1.5 area(A)  (supporting: the same, mirrored)
SUPPORT_TOUCH_LOOSE = 0.15  # distractors: |gap| <= 0.15 m and ov >= 0.2 of the carried area
SUPPORT_COVER_LOOSE = 0.2

BETWEEN_ANCHOR_GAP = 0.5  # the two anchors' footprints at least 0.5 m apart
BETWEEN_WIDTH_RATIO = 0.2  # corridor half-width: 0.2 L + 0.2 m (L: centre-to-centre distance)
BETWEEN_WIDTH = 0.2
BETWEEN_ANCHOR_OVERLAP = 0.1  # the target's footprint overlaps each anchor by <= 10 % of it
BETWEEN_MARGIN = 0.3  # distractors: the corridor grown by 0.3 m on every side

SECTOR_ANGLE = 30.0  # allocentric: the whole footprint inside a 30 degree widening sector ...
SECTOR_RANGE = 3.0  # ... at most 3 m from the anchor
SECTOR_ANGLE_LOOSE = 45.0  # distractors: no part in the 45 degree sector grown by 0.2 m ...
SECTOR_GROW_LOOSE = 0.2
SECTOR_RANGE_LOOSE = 4.0  # ... within 4 m

RELATIONS = ("closest", "farthest", "above", "below", "between", "left", "right", "front",
             "behind", "on", "supporting")
FAMILIES: dict[str, str] = {
    "closest": "horizontal", "farthest": "horizontal", "above": "vertical",
    "below": "vertical", "between": "between", "left": "allocentric", "right": "allocentric",
    "front": "allocentric", "behind": "allocentric", "on": "support", "supporting": "support",
}

_EPS = 1e-9


def nameable(obj: SceneObject) -> bool:
    """Whether a sentence may name this object (not structure, not unlabelled clutter)."""
    return obj.label.strip().lower() not in UNNAMEABLE_LABELS and \
        obj.nyu40 not in UNNAMEABLE_CLASSES


# --- polygon geometry -----------------------------------------------------------------------

def footprint_area(obj: SceneObject) -> float:
    return float(obj.size[0] * obj.size[1])


def overlap_area(a: SceneObject, b: SceneObject) -> float:
    """Area of ``F(a) & F(b)`` (square metres)."""
    if footprint_area(a) <= 0 or footprint_area(b) <= 0:
        return 0.0
    return convex_overlap(a.footprint(), b.footprint())


def footprint_distances(objects: list[SceneObject]) -> Float[np.ndarray, "N N"]:
    """``[N, N]`` distances between the footprints of the objects (0 where they meet).

    For convex polygons the distance is 0 when an edge of one properly crosses an edge of the
    other or a vertex of one lies in the other, and otherwise the smallest vertex-to-edge
    distance either way. Vectorised over all pairs.
    """
    n = len(objects)
    if n == 0:
        return np.zeros((0, 0))
    corners = np.stack([o.footprint() for o in objects])  # [N, 4, 2]
    starts, ends = corners, np.roll(corners, -1, axis=1)  # edge k: corner k -> k + 1
    seg = ends - starts  # [N, 4, 2]
    seg_len2 = np.einsum("nkc,nkc->nk", seg, seg)
    # vertex v of i against edge e of j: [i, j, v, e]
    rel = corners[:, None, :, None, :] - starts[None, :, None, :, :]
    t = np.einsum("ijvec,jec->ijve", rel, seg) / np.maximum(seg_len2, 1e-18)[None, :, None, :]
    t = np.clip(t, 0.0, 1.0)
    closest = starts[None, :, None, :, :] + t[..., None] * seg[None, :, None, :, :]
    vertex_edge = np.linalg.norm(corners[:, None, :, None, :] - closest, axis=-1).min(axis=(2, 3))
    dist = np.minimum(vertex_edge, vertex_edge.T)

    # proper crossings of edge k of i and edge l of j: [i, j, k, l]
    def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    si, ei, di = (x[:, None, :, None, :] for x in (starts, ends, seg))
    sj, ej, dj = (x[None, :, None, :, :] for x in (starts, ends, seg))
    o1, o2 = cross(di, sj - si), cross(di, ej - si)
    o3, o4 = cross(dj, si - sj), cross(dj, ei - sj)
    crossing = ((o1 * o2 < 0) & (o3 * o4 < 0)).any(axis=(2, 3))
    # a vertex of i inside box j (in j's own axes)
    centers = np.stack([o.center[:2] for o in objects])
    yaws = np.array([o.yaw for o in objects])
    half = np.stack([o.size[:2] / 2 for o in objects])
    c, s = np.cos(yaws), np.sin(yaws)
    rel_c = corners[:, None, :, :] - centers[None, :, None, :]  # [i, j, v, 2]
    local_x = rel_c[..., 0] * c[None, :, None] + rel_c[..., 1] * s[None, :, None]
    local_y = -rel_c[..., 0] * s[None, :, None] + rel_c[..., 1] * c[None, :, None]
    inside = ((np.abs(local_x) <= half[None, :, None, 0] + 1e-9)
              & (np.abs(local_y) <= half[None, :, None, 1] + 1e-9)).any(axis=2)
    meet = crossing | inside | inside.T
    dist[meet] = 0.0
    np.fill_diagonal(dist, 0.0)
    return dist


# --- the scene's geometry, computed once -----------------------------------------------------

@dataclass
class SceneRelations:
    """Footprint distances and label counts of a scene, shared by all the relation tests.

    Attributes:
        objects: the scene's objects.
        distances: ``[N, N]`` footprint distances, in the order of ``objects``.
        label_counts: how many objects carry each label.
    """

    objects: list[SceneObject]
    distances: Float[np.ndarray, "N N"]
    label_counts: Counter

    @classmethod
    def of(cls, scene: Scene) -> SceneRelations:
        objects = list(scene.objects)
        return cls(objects, footprint_distances(objects), Counter(o.label for o in objects))

    def __post_init__(self) -> None:
        self._index = {o.id: k for k, o in enumerate(self.objects)}
        self._overlaps: dict[tuple[int, int], float] = {}

    def get(self, object_id: int) -> SceneObject:
        return self.objects[self._index[object_id]]

    def distance(self, a: SceneObject, b: SceneObject) -> float:
        return float(self.distances[self._index[a.id], self._index[b.id]])

    def overlap(self, a: SceneObject, b: SceneObject) -> float:
        if self.distance(a, b) > 0:
            return 0.0
        key = (min(a.id, b.id), max(a.id, b.id))
        if key not in self._overlaps:
            self._overlaps[key] = overlap_area(a, b)
        return self._overlaps[key]

    def unique(self, obj: SceneObject) -> bool:
        return self.label_counts[obj.label] == 1

    def same_label(self, obj: SceneObject) -> list[SceneObject]:
        return [o for o in self.objects if o.label == obj.label]

    def distractors(self, obj: SceneObject) -> list[SceneObject]:
        return [o for o in self.objects if o.label == obj.label and o.id != obj.id]


# --- the predicates -------------------------------------------------------------------------

def closest(rel: SceneRelations, target: SceneObject, anchor: SceneObject) -> bool:
    """The target is the closest object of its label to the anchor, by the margins; an only
    object of its label is "closest" when it is near (``NEAR_MAX``)."""
    d_t = rel.distance(target, anchor)
    others = rel.distractors(target)
    if not others:
        return d_t <= NEAR_MAX
    return all(d_t <= CLOSE_RATIO * d and d - d_t >= CLOSE_GAP
               for d in (rel.distance(o, anchor) for o in others))


def farthest(rel: SceneRelations, target: SceneObject, anchor: SceneObject) -> bool:
    """The target is the farthest object of its label from the anchor, by the margins (needs a
    distractor)."""
    d_t = rel.distance(target, anchor)
    others = rel.distractors(target)
    return bool(others) and all(d <= CLOSE_RATIO * d_t and d_t - d >= CLOSE_GAP
                                for d in (rel.distance(o, anchor) for o in others))


def _overlap_ratio(rel: SceneRelations, a: SceneObject, b: SceneObject) -> float:
    smaller = min(footprint_area(a), footprint_area(b))
    return rel.overlap(a, b) / smaller if smaller >= MIN_AREA else 0.0


def above(rel: SceneRelations, target: SceneObject, anchor: SceneObject,
          loose: bool = False) -> bool:
    """``target`` above ``anchor``: footprints overlap by ``VERTICAL_OVERLAP`` of the smaller
    one and the target's bottom is no lower than the anchor's top less ``VERTICAL_TOL``
    (the loose form uses the ``*_LOOSE`` values)."""
    overlap, tol = ((VERTICAL_OVERLAP_LOOSE, VERTICAL_TOL_LOOSE) if loose
                    else (VERTICAL_OVERLAP, VERTICAL_TOL))
    return target.bottom_z >= anchor.top_z - tol and \
        _overlap_ratio(rel, target, anchor) >= overlap


def below(rel: SceneRelations, target: SceneObject, anchor: SceneObject,
          loose: bool = False) -> bool:
    """``target`` below ``anchor``: ``above(anchor, target)``."""
    return above(rel, anchor, target, loose)


def on(rel: SceneRelations, target: SceneObject, anchor: SceneObject,
       loose: bool = False) -> bool:
    """``target`` rests on ``anchor``: its bottom within ``SUPPORT_TOUCH`` of the anchor's top,
    at least ``SUPPORT_COVER`` of its footprint over the anchor's, not much larger than it,
    an anchor label that can carry things and a target label that can be carried. The loose
    form keeps only the touch (``SUPPORT_TOUCH_LOOSE``) and cover (``SUPPORT_COVER_LOOSE``)
    tests."""
    area = footprint_area(target)
    if area < MIN_AREA:
        return False
    if loose:
        return abs(target.bottom_z - anchor.top_z) <= SUPPORT_TOUCH_LOOSE and \
            rel.overlap(target, anchor) >= SUPPORT_COVER_LOOSE * area
    return (anchor.label in CAN_SUPPORT and target.label not in CANNOT_BE_SUPPORTED
            and abs(target.bottom_z - anchor.top_z) <= SUPPORT_TOUCH
            and rel.overlap(target, anchor) >= SUPPORT_COVER * area
            and area <= SUPPORT_AREA_RATIO * footprint_area(anchor))


def supporting(rel: SceneRelations, target: SceneObject, anchor: SceneObject,
               loose: bool = False) -> bool:
    """``anchor`` rests on ``target``: ``on(anchor, target)``."""
    return on(rel, anchor, target, loose)


def _corridor(a: SceneObject, b: SceneObject) -> tuple[np.ndarray, np.ndarray, float, float,
                                                        float]:
    """Frame of the segment from ``a``'s centre to ``b``'s: origin, unit direction, length L
    and how far each anchor's footprint reaches into it (``h_a``, ``h_b``)."""
    origin = a.center[:2]
    length = float(np.hypot(*(b.center[:2] - origin)))
    u = (b.center[:2] - origin) / max(length, 1e-12)
    h_a = float(((a.footprint() - origin) @ u).max())
    h_b = float(((b.center[:2] - b.footprint()) @ u).max())
    return origin, u, length, h_a, h_b


def between(rel: SceneRelations, target: SceneObject, a: SceneObject, b: SceneObject,
            loose: bool = False) -> bool:
    """``target`` between ``a`` and ``b``.

    With L the distance between the anchors' centres, s and e the target centre's coordinates
    along and across the segment joining them (from ``a``'s centre), and ``h_a``, ``h_b`` how
    far each anchor's footprint reaches along it: ``h_a <= s <= L - h_b`` (the centre projects
    onto the free stretch between the anchors) and ``|e| <= 0.2 L + 0.2 m``; the target's
    footprint overlaps neither anchor by more than ``BETWEEN_ANCHOR_OVERLAP`` of its area, and
    the anchors are ``BETWEEN_ANCHOR_GAP`` apart. The loose form grows the corridor by
    ``BETWEEN_MARGIN`` on every side.
    """
    if rel.distance(a, b) < BETWEEN_ANCHOR_GAP:
        return False
    origin, u, length, h_a, h_b = _corridor(a, b)
    offset = target.center[:2] - origin
    s = float(offset @ u)
    e = abs(float(offset[0] * u[1] - offset[1] * u[0]))
    grow = BETWEEN_MARGIN if loose else 0.0
    inside = (h_a - grow <= s <= length - h_b + grow
              and e <= BETWEEN_WIDTH_RATIO * length + BETWEEN_WIDTH + grow)
    if loose or not inside:
        return inside
    area = footprint_area(target)
    return all(rel.overlap(target, anchor) <= BETWEEN_ANCHOR_OVERLAP * area
               for anchor in (a, b))


SIDES = ("front", "behind", "left", "right")


def anchor_axes(anchor: SceneObject, side: str) -> tuple[np.ndarray, np.ndarray, float, float]:
    """For a side of an anchor with a front: the outward unit axis ``n`` of that side, the
    unit axis ``t`` across it, and how far the anchor's footprint reaches along them.

    front: n = front; behind: n = -front; left: n = up x front; right: n = -(up x front).
    """
    if anchor.front is None:
        raise ValueError(f"{anchor.label} {anchor.id} has no front")
    front = np.asarray(anchor.front[:2], dtype=np.float64)
    front = front / np.hypot(*front)
    left = np.array([-front[1], front[0]])  # up x front
    n = {"front": front, "behind": -front, "left": left, "right": -left}[side]
    t = np.array([-n[1], n[0]])
    corners = anchor.footprint() - anchor.center[:2]
    # the box's reach along each axis (its half depth and half width when the front is its -y)
    h_n, h_t = float(np.abs(corners @ n).max()), float(np.abs(corners @ t).max())
    return n, t, h_n, h_t


def _sector_planes(anchor: SceneObject, side: str, angle: float,
                   grow: float) -> list[tuple[np.ndarray, float]]:
    """The half-planes ``p . normal <= offset`` (world 2D) of a side's sector: beyond the
    anchor's face on that side, between two lines that start at the face's ends (grown by
    ``grow``) and open outwards by ``angle`` degrees."""
    n, t, h_n, h_t = anchor_axes(anchor, side)
    c = anchor.center[:2]
    k = float(np.tan(np.radians(angle)))
    base = h_n - grow
    width = h_t + grow
    # local coordinates: x_n = (p - c) . n, x_t = (p - c) . t
    # x_n >= base;  x_t - k (x_n - base) <= width;  -x_t - k (x_n - base) <= width
    planes = [(-n, -base - float(n @ c))]
    for sign in (1.0, -1.0):
        normal = sign * t - k * n
        planes.append((normal, width - k * base + float(normal @ c)))
    return planes


def in_sector(anchor: SceneObject, side: str, target: SceneObject, loose: bool = False) -> bool:
    """Strict: the target's whole footprint lies in the ``SECTOR_ANGLE`` sector of ``side``.
    Loose: some part of it lies in the ``SECTOR_ANGLE_LOOSE`` sector grown by
    ``SECTOR_GROW_LOOSE``."""
    corners = target.footprint()
    if loose:
        polygon = corners
        for normal, offset in _sector_planes(anchor, side, SECTOR_ANGLE_LOOSE, SECTOR_GROW_LOOSE):
            polygon = clip_halfplane(polygon, normal, offset)
            if len(polygon) == 0:
                return False
        return True
    planes = _sector_planes(anchor, side, SECTOR_ANGLE, 0.0)
    return all(float((corners @ normal).max()) <= offset + 1e-9 for normal, offset in planes)


def allocentric(rel: SceneRelations, target: SceneObject, anchor: SceneObject, side: str,
                loose: bool = False) -> bool:
    """``target`` on ``side`` (front, behind, left, right) of ``anchor`` in the anchor's own
    frame, within ``SECTOR_RANGE`` (loose: ``SECTOR_RANGE_LOOSE``) of it."""
    reach = SECTOR_RANGE_LOOSE if loose else SECTOR_RANGE
    return rel.distance(target, anchor) <= reach and in_sector(anchor, side, target, loose)


# --- which relations single out a target -----------------------------------------------------

def _vertical_or_support(relation: str) -> Callable[..., bool]:
    return {"above": above, "below": below, "on": on, "supporting": supporting}[relation]


def relation_candidates(scene: Scene | SceneRelations,
                        target_id: int) -> list[tuple[str, tuple[int, ...]]]:
    """Every ``(relation, anchor ids)`` that singles out the target among the objects of its
    label, in a fixed order (relation, then anchor ids); empty for an unnameable target.

    For the vertical and support families one candidate per anchor label (the lowest-id
    anchor the target relates to), since the check covers every anchor of that label.
    """
    rel = scene if isinstance(scene, SceneRelations) else SceneRelations.of(scene)
    target = rel.get(target_id)
    if not nameable(target):
        return []
    others = rel.distractors(target)
    anchors = sorted((o for o in rel.objects if nameable(o) and o.label != target.label),
                     key=lambda o: o.id)
    unique_anchors = [a for a in anchors if rel.unique(a)]
    found: list[tuple[str, tuple[int, ...]]] = []

    for anchor in unique_anchors:
        if closest(rel, target, anchor):
            found.append(("closest", (anchor.id,)))
        if farthest(rel, target, anchor):
            found.append(("farthest", (anchor.id,)))
        if anchor.front is not None:
            for side in SIDES:
                if allocentric(rel, target, anchor, side) and not any(
                        allocentric(rel, o, anchor, side, loose=True) for o in others):
                    found.append((side, (anchor.id,)))

    for relation in ("above", "below", "on", "supporting"):
        test = _vertical_or_support(relation)
        seen_labels: set[str] = set()
        for anchor in anchors:
            if anchor.label in seen_labels or not test(rel, target, anchor):
                continue
            seen_labels.add(anchor.label)
            same = [a for a in anchors if a.label == anchor.label]
            if not any(test(rel, o, a, loose=True) for o in others for a in same):
                found.append((relation, (anchor.id,)))

    for a, b in itertools.combinations(unique_anchors, 2):
        if between(rel, target, a, b) and not any(
                between(rel, o, a, b, loose=True) for o in others):
            found.append(("between", (a.id, b.id)))

    order = {name: k for k, name in enumerate(RELATIONS)}
    return sorted(found, key=lambda item: (order[item[0]], item[1]))


def holds(scene: Scene | SceneRelations, relation: str, target_id: int,
          anchor_ids: tuple[int, ...]) -> bool:
    """Whether the strict form of ``relation`` holds between the target and the anchors (not
    whether it singles the target out: see ``relation_candidates``)."""
    rel = scene if isinstance(scene, SceneRelations) else SceneRelations.of(scene)
    target = rel.get(target_id)
    anchors = [rel.get(i) for i in anchor_ids]
    if relation == "closest":
        return closest(rel, target, anchors[0])
    if relation == "farthest":
        return farthest(rel, target, anchors[0])
    if relation == "between":
        return between(rel, target, anchors[0], anchors[1])
    if relation in SIDES:
        return anchors[0].front is not None and allocentric(rel, target, anchors[0], relation)
    if relation in ("above", "below", "on", "supporting"):
        return _vertical_or_support(relation)(rel, target, anchors[0])
    raise ValueError(f"unknown relation {relation!r}; choose one of {', '.join(RELATIONS)}")


__all__ = [
    "CANNOT_BE_SUPPORTED", "CAN_SUPPORT", "FAMILIES", "RELATIONS", "SIDES", "SceneRelations",
    "above", "allocentric", "anchor_axes", "below", "between", "closest", "farthest",
    "footprint_distances", "holds", "nameable", "on", "overlap_area", "relation_candidates",
    "supporting",
]
