"""An independent evaluator of the relation semantics of docs/language.md.

It does not import ``humanise.synth.relations``: it re-reads the definitions (the numbers are
typed in again from the docs) and evaluates them another way, by brute force on points sampled
over each object's footprint rectangle (a 1 cm grid) instead of polygon algebra: distances are
the smallest distance between sampled boundary points, overlaps count grid cells, sectors and
corridors test every sampled point in a frame built by rotating the plane. Sampling errors are
about a centimetre, far below the margins, so the evaluator relaxes strict tests by ``TOL`` in
the target's favour.

``check(scene, reference)`` returns the problems it finds with a ``Reference`` (empty: fine):

(a) the stated relation holds between the target and its anchors (the strict definition);
(b) no other object of the target's label satisfies it, even relaxed 80 % of the way from the
    strict definition towards the documented loose one (for closest / farthest: the ratio and
    gap margins themselves); for the vertical and support families against every object of the
    anchor's label;
plus the structural rules: anchors nameable, of another label, unique where the family asks it.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.spatial.distance import cdist

from humanise.scene.types import Scene, SceneObject

STEP = 0.01  # sampling step on footprints (metres)
TOL = 0.02  # slack for sampling error (metres; area ratios use TOL too)
RELAX = 0.8  # (b): how far towards the loose definitions a distractor is still ruled out

UNNAMEABLE = {"", "wall", "walls", "floor", "ceiling", "object", "objects", "unknown",
              "unlabelled", "unlabeled", "otherstructure", "otherfurniture", "otherprop"}
UNNAMEABLE_NYU40 = {1, 2, 22}  # wall, floor, ceiling

# the documented numbers (docs/language.md), typed in again
RATIO, GAP, NEAR = 0.7, 0.3, 0.5
MIN_AREA = 0.0025
V_OVERLAP, V_TOL, V_OVERLAP_LOOSE, V_TOL_LOOSE = 0.3, 0.05, 0.1, 0.20
S_TOUCH, S_COVER, S_AREA, S_TOUCH_LOOSE, S_COVER_LOOSE = 0.05, 0.5, 1.5, 0.15, 0.2
B_ANCHOR_GAP, B_WIDTH_RATIO, B_WIDTH, B_ANCHOR_OVERLAP, B_MARGIN = 0.5, 0.2, 0.2, 0.1, 0.3
A_ANGLE, A_RANGE, A_ANGLE_LOOSE, A_GROW_LOOSE, A_RANGE_LOOSE = 30.0, 3.0, 45.0, 0.2, 4.0


def is_nameable(obj: SceneObject) -> bool:
    return obj.label.strip().lower() not in UNNAMEABLE and obj.nyu40 not in UNNAMEABLE_NYU40


# --- sampled footprints ---------------------------------------------------------------------

def _key(obj: SceneObject) -> tuple[float, float, float, float, float]:
    """Centre, yaw and half extents of a footprint (a hashable cache key)."""
    return (float(obj.center[0]), float(obj.center[1]), float(obj.yaw), float(obj.size[0] / 2),
            float(obj.size[1] / 2))


def _frame(key: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """Centre, the world directions of the box's own x and y axes, half extents."""
    cx, cy, yaw, hx, hy = key
    u = np.array([math.cos(yaw), math.sin(yaw)])
    v = np.array([-math.sin(yaw), math.cos(yaw)])
    return np.array([cx, cy]), u, v, hx, hy


def _ticks(half: float, cells: bool) -> np.ndarray:
    if half <= 0:
        return np.zeros(1)
    n = max(1, int(math.ceil(2 * half / STEP)))
    if cells:  # cell centres (area estimates)
        return -half + (np.arange(n) + 0.5) * (2 * half / n)
    return np.linspace(-half, half, n + 1)


@lru_cache(maxsize=4096)
def _samples(key: tuple, boundary: bool) -> np.ndarray:
    c, u, v, hx, hy = _frame(key)
    if boundary:
        xs, ys = _ticks(hx, False), _ticks(hy, False)
        local = np.concatenate([
            np.column_stack([xs, np.full(len(xs), -hy)]),
            np.column_stack([xs, np.full(len(xs), hy)]),
            np.column_stack([np.full(len(ys), -hx), ys]),
            np.column_stack([np.full(len(ys), hx), ys]),
        ])
    else:
        gx, gy = np.meshgrid(_ticks(hx, True), _ticks(hy, True), indexing="ij")
        local = np.column_stack([gx.ravel(), gy.ravel()])
    return c + local[:, :1] * u + local[:, 1:] * v


def boundary_points(obj: SceneObject) -> np.ndarray:
    return _samples(_key(obj), True)


def grid_points(obj: SceneObject) -> np.ndarray:
    return _samples(_key(obj), False)


def _inside(key: tuple, points: np.ndarray, grow: float = 1e-9) -> np.ndarray:
    c, u, v, hx, hy = _frame(key)
    rel = points - c
    return (np.abs(rel @ u) <= hx + grow) & (np.abs(rel @ v) <= hy + grow)


def inside(obj: SceneObject, points: np.ndarray, grow: float = 1e-9) -> np.ndarray:
    return _inside(_key(obj), points, grow)


def area(obj: SceneObject) -> float:
    return float(obj.size[0] * obj.size[1])


@lru_cache(maxsize=65536)
def _distance(ka: tuple, kb: tuple) -> float:
    pa, pb = _samples(ka, True), _samples(kb, True)
    if _inside(kb, pa, 1e-6).any() or _inside(ka, pb, 1e-6).any():
        return 0.0
    return float(cdist(pa, pb).min())


def distance(a: SceneObject, b: SceneObject) -> float:
    """Footprint-to-footprint distance, brute force over boundary samples."""
    return _distance(_key(a), _key(b))


def overlap(a: SceneObject, b: SceneObject) -> float:
    """Area of the footprints' intersection: a's grid cells inside b."""
    if area(a) <= 0 or area(b) <= 0:
        return 0.0
    return float(inside(b, grid_points(a)).mean()) * area(a)


# --- the definitions, evaluated on samples --------------------------------------------------

def _vertical(upper: SceneObject, lower: SceneObject, tol: float, ratio: float) -> bool:
    smaller = min(area(upper), area(lower))
    if smaller < MIN_AREA:
        return False
    small, large = (upper, lower) if area(upper) <= area(lower) else (lower, upper)
    return upper.bottom_z >= lower.top_z - tol and overlap(small, large) / smaller >= ratio


def _resting(top: SceneObject, base: SceneObject, touch: float, cover: float,
             area_ratio: float | None) -> bool:
    if area(top) < MIN_AREA:
        return False
    ok = abs(top.bottom_z - base.top_z) <= touch and overlap(top, base) >= cover * area(top)
    if area_ratio is not None:
        ok = ok and area(top) <= area_ratio * area(base) + TOL
    return ok


def _side_frame(anchor: SceneObject, side: str) -> tuple[np.ndarray, np.ndarray]:
    """Outward and across unit vectors of an anchor's side: front = anchor.front, left = front
    turned a quarter counter-clockwise (seen from above), behind / right their opposites."""
    f = np.asarray(anchor.front[:2], float)
    f = f / np.linalg.norm(f)
    quarter = np.array([[0.0, -1.0], [1.0, 0.0]])
    left = quarter @ f
    outward = {"front": f, "behind": -f, "left": left, "right": -left}[side]
    return outward, quarter @ outward


def _sector_mask(anchor: SceneObject, side: str, points: np.ndarray, angle: float,
                 grow: float) -> np.ndarray:
    n, t = _side_frame(anchor, side)
    corners = boundary_points(anchor) - anchor.center[:2]
    h_n, h_t = float((corners @ n).max()), float(np.abs(corners @ t).max())
    rel = points - anchor.center[:2]
    x_n, x_t = rel @ n, rel @ t
    start = h_n - grow
    return (x_n >= start) & (np.abs(x_t) <= h_t + grow + math.tan(math.radians(angle))
                             * np.maximum(x_n - start, 0.0))


def _corridor(target: SceneObject, a: SceneObject, b: SceneObject) -> tuple[float, float, float,
                                                                            float, float]:
    """The plane rotated so that a's centre is the origin and b's lies on +x: (L, h_a, h_b,
    x, y) with x, y the target centre."""
    d = b.center[:2] - a.center[:2]
    theta = math.atan2(d[1], d[0])
    rot = np.array([[math.cos(theta), math.sin(theta)], [-math.sin(theta), math.cos(theta)]])

    def local(p: np.ndarray) -> np.ndarray:
        return (p - a.center[:2]) @ rot.T

    length = float(np.hypot(*d))
    h_a = float(local(boundary_points(a))[:, 0].max())
    h_b = length - float(local(boundary_points(b))[:, 0].min())
    x, y = local(np.asarray(target.center[:2], float))
    return length, h_a, h_b, float(x), float(y)


def holds(relation: str, target: SceneObject, anchors: list[SceneObject],
          distractors: list[SceneObject]) -> bool:
    """(a): the strict definition, with ``TOL`` of slack in the target's favour."""
    if relation in ("closest", "farthest"):
        (anchor,) = anchors
        d_t = distance(target, anchor)
        if relation == "closest" and not distractors:
            return d_t <= NEAR + TOL
        if not distractors:
            return False
        ds = [distance(o, anchor) for o in distractors]
        if relation == "closest":
            return all(d_t <= RATIO * d + TOL and d - d_t >= GAP - TOL for d in ds)
        return all(d <= RATIO * d_t + TOL and d_t - d >= GAP - TOL for d in ds)
    if relation == "above":
        return _vertical(target, anchors[0], V_TOL + TOL, V_OVERLAP - TOL)
    if relation == "below":
        return _vertical(anchors[0], target, V_TOL + TOL, V_OVERLAP - TOL)
    if relation == "on":
        return _resting(target, anchors[0], S_TOUCH + TOL, S_COVER - TOL, S_AREA)
    if relation == "supporting":
        return _resting(anchors[0], target, S_TOUCH + TOL, S_COVER - TOL, S_AREA)
    if relation == "between":
        a, b = anchors
        if distance(a, b) < B_ANCHOR_GAP - TOL:
            return False
        length, h_a, h_b, x, y = _corridor(target, a, b)
        return (h_a - TOL <= x <= length - h_b + TOL
                and abs(y) <= B_WIDTH_RATIO * length + B_WIDTH + TOL
                and all(overlap(target, o) <= B_ANCHOR_OVERLAP * area(target) + TOL
                        for o in (a, b)))
    if relation in ("front", "behind", "left", "right"):
        (anchor,) = anchors
        if anchor.front is None:
            return False
        mask = _sector_mask(anchor, relation, grid_points(target) if area(target) > 0
                            else boundary_points(target), A_ANGLE + 1.0, TOL)
        return bool(mask.all()) and distance(target, anchor) <= A_RANGE + TOL
    raise ValueError(relation)


def ruled_out(relation: str, other: SceneObject, anchors: list[SceneObject]) -> bool:
    """(b) for one distractor (not the comparative families): it fails the definition relaxed
    ``RELAX`` of the way towards the loose one, with ``TOL`` of slack in its favour."""

    def lerp(strict: float, loose: float) -> float:
        return strict + RELAX * (loose - strict)

    if relation in ("above", "below"):
        upper, lower = (other, anchors[0]) if relation == "above" else (anchors[0], other)
        return not _vertical(upper, lower, lerp(V_TOL, V_TOL_LOOSE) + TOL,
                             lerp(V_OVERLAP, V_OVERLAP_LOOSE) - TOL)
    if relation in ("on", "supporting"):
        top, base = (other, anchors[0]) if relation == "on" else (anchors[0], other)
        return not _resting(top, base, lerp(S_TOUCH, S_TOUCH_LOOSE) + TOL,
                            lerp(S_COVER, S_COVER_LOOSE) - TOL, None)
    if relation == "between":
        a, b = anchors
        length, h_a, h_b, x, y = _corridor(other, a, b)
        grow = RELAX * B_MARGIN + TOL
        return not (h_a - grow <= x <= length - h_b + grow
                    and abs(y) <= B_WIDTH_RATIO * length + B_WIDTH + grow)
    if relation in ("front", "behind", "left", "right"):
        (anchor,) = anchors
        if distance(other, anchor) > lerp(A_RANGE, A_RANGE_LOOSE) + TOL:
            return True
        points = np.concatenate([boundary_points(other), grid_points(other)])
        mask = _sector_mask(anchor, relation, points, lerp(A_ANGLE, A_ANGLE_LOOSE),
                            lerp(0.0, A_GROW_LOOSE) + TOL)
        return not mask.any()
    raise ValueError(relation)


FAMILY = {"closest": "horizontal", "farthest": "horizontal", "above": "vertical",
          "below": "vertical", "on": "support", "supporting": "support", "between": "between",
          "front": "allocentric", "behind": "allocentric", "left": "allocentric",
          "right": "allocentric"}


def check(scene: Scene, relation: str | None, target_id: int,
          anchor_ids: tuple[int, ...]) -> list[str]:
    """Problems with a reference (empty: it holds and singles out the target)."""
    by_id = {o.id: o for o in scene.objects}
    target = by_id[target_id]
    same = [o for o in scene.objects if o.label == target.label and o.id != target.id]
    count = {}
    for o in scene.objects:
        count[o.label] = count.get(o.label, 0) + 1
    problems = []
    if not is_nameable(target):
        problems.append(f"target {target.label} is not nameable")
    if relation is None:
        if anchor_ids:
            problems.append("short form with anchors")
        if same:
            problems.append(f"short form for a repeated label ({len(same) + 1} {target.label})")
        return problems
    anchors = [by_id[i] for i in anchor_ids]
    if len(anchors) != (2 if relation == "between" else 1):
        return problems + [f"{relation} with {len(anchors)} anchors"]
    for anchor in anchors:
        if not is_nameable(anchor) or anchor.label == target.label:
            problems.append(f"bad anchor {anchor.label}")
        if FAMILY[relation] not in ("vertical", "support") and count[anchor.label] != 1:
            problems.append(f"anchor label {anchor.label} is not unique")
    if relation == "between" and anchors[0].label == anchors[1].label:
        problems.append("between two anchors of one label")
    if not holds(relation, target, anchors, same):
        problems.append(f"(a) {relation} does not hold")
    if FAMILY[relation] == "horizontal":
        return problems  # the margins over every distractor are part of (a)
    if FAMILY[relation] in ("vertical", "support"):
        pool = [o for o in scene.objects if o.label == anchors[0].label]
        for other in same:
            for anchor in pool:
                if not ruled_out(relation, other, [anchor]):
                    problems.append(f"(b) {other.label} {other.id} is also {relation} "
                                    f"{anchor.label} {anchor.id}")
    else:
        for other in same:
            if not ruled_out(relation, other, anchors):
                problems.append(f"(b) {other.label} {other.id} is also {relation}")
    return problems
