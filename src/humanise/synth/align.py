"""Placing a motion clip in a scene with an object, under 3D collision and contact rules.

A placement turns the clip about z by ``theta`` and moves it so its anchor frame's pelvis
lies at ``xy`` on a floor ``z`` high: ``T_scene_motion`` (local poses unchanged). For a
target object, candidate placements (positions x yaws, all at once) are accepted only when:

- **contact** (anchor frame; the first frame for stand up, the last otherwise): sit / stand
  up: the buttocks rest on the target's seat (its dominant upward surface lies under them
  and within ``seat_contact`` of the lowest buttock vertex) and the body faces within
  ``facing_deg`` of the target's front, when it has one; lie down: the buttocks and back
  rest on the target's top surface the same way and ``inside_share`` of the body lies over
  its footprint; walk:
  the pelvis ends ``ring`` metres from the target's footprint, facing it within
  ``facing_deg``;
- **support**: wherever a foot is planted in the clip (foot vertices within 2 cm of its
  floor, one probe per 2 cm square of ground they cover) the scene's floor lies under it
  within ``support`` of the placement's floor height, taken from the floor points nearby
  (a floor height map), so uneven scans work;
- **collision**: along the whole clip no scene point (floor excepted) lies more than
  ``collision_depth`` inside the body, in 3D: the body's volume is a chain of capsules
  fitted to the proxy mesh (``body_volume``), and a k-d tree over the scene gives the
  point nearest each sample of each capsule's axis. The target is exempt only for the body
  parts that must touch it (pelvis, spine and thighs on a seat; the whole body lying down).

Evaluation runs coarse to fine with early rejection: the cheap anchor-frame checks first,
then support, then collision on every ``coarse_frame_step``-th frame for a quarter of
the capsule samples (a quick look that rejects the clear collisions), then the whole clip
through ``sweep``: spheres over spans of frames and sets of samples, known in the clip's
own frame, are cleared with one k-d tree query each where the scene is far enough away,
and only what no sphere clears gets the exact per-sample test. Each stage rejects only what
fails the full definition and accepts only what a bound proves passes it, so the accepted
set equals that of ``exhaustive=True`` (tested).
"""

from __future__ import annotations

import dataclasses
import time
from collections import Counter

import numpy as np
from scipy.spatial import cKDTree

from humanise.motion.types import Motion
from humanise.scene.normalise import FLOOR, floor_points
from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions import spec
from humanise.synth.placement import (
    AlignConfig,
    Candidates,
    FloorMap,
    PreparedMotion,
    PreparedScene,
)
from humanise.synth.sweep import place


def floor_and_solid(scene: Scene) -> tuple[FloorMap, np.ndarray]:
    """The scene's floor height map and which of its points are not floor (``[N]`` bool)."""
    floor_map = FloorMap.from_points(floor_points(scene))
    labelled_floor = scene.semantic_ids == FLOOR
    if labelled_floor.any():
        return floor_map, ~labelled_floor
    # unlabelled scans: the floor is what lies on the fitted floor plane
    height = floor_map.at(scene.points[:, :2])
    return floor_map, ~(np.abs(scene.points[:, 2] - np.nan_to_num(height, nan=-9.0)) < 0.02)


def prepare_scene(scene: Scene) -> PreparedScene:
    floor_map, solid = floor_and_solid(scene)
    return PreparedScene(scene=scene, floor=floor_map, solid=solid,
                         tree=cKDTree(scene.points[solid]))


def _place(points: np.ndarray, transforms: np.ndarray) -> np.ndarray:
    """Points ``[..., 3]`` (motion frame) under each transform: ``[C, ..., 3]``."""
    return place(points, transforms[:, :3, :3], transforms[:, :3, 3])


def candidates(pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
               config: AlignConfig) -> Candidates:
    """Positions x yaws for the anchor pelvis (the action's ``placements``), each with
    the floor height under the clip's planted feet."""
    xy, headings = spec(pm.action).placements(target, config)
    theta = np.angle(np.exp(1j * (headings - pm.ref_angle)))
    cand = Candidates(theta=theta, xy=xy, z=_placement_floor(pm, ps, theta, xy))
    # a placement with no floor under its feet is no candidate at all
    return cand.subset(np.isfinite(cand.z) & np.isfinite(cand.xy).all(axis=1))


def _placement_floor(pm: PreparedMotion, ps: PreparedScene, theta: np.ndarray,
                     xy: np.ndarray) -> np.ndarray:
    """The floor height of each placement: the median floor under the clip's planted feet
    (a spread subset of them), or under the anchor pelvis when no foot is planted."""
    flat = Candidates(theta, xy, np.zeros(len(theta)))
    if len(pm.planted) == 0:
        return ps.floor.at(xy)
    pick = np.linspace(0, len(pm.planted) - 1, min(len(pm.planted), 64)).astype(int)
    feet = _place(pm.planted[pick], flat.transforms(pm))
    heights = ps.floor.at(feet[..., :2])
    with np.errstate(all="ignore"):
        known = np.isfinite(heights).sum(axis=1)
        z = np.where(known > 0, np.nanmedian(np.where(known[:, None] > 0, heights, 0.0),
                                             axis=1), np.nan)
    return z


@dataclasses.dataclass
class Timing:
    tree_s: float = 0.0
    total_s: float = 0.0
    evaluated: int = 0


def check_contact(pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                  cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
    """(contact ok, facing ok) per candidate, at the anchor frame (the action's test)."""
    return spec(pm.action).contact(pm, ps, target, cand, config)


def check_support(pm: PreparedMotion, ps: PreparedScene, cand: Candidates,
                  config: AlignConfig) -> np.ndarray:
    if len(pm.planted) == 0:
        return np.isfinite(cand.z)
    feet = _place(pm.planted, cand.transforms(pm))  # [C, M, 3]
    floor = ps.floor.at(feet[..., :2])
    ok = np.abs(floor - cand.z[:, None]) <= config.support  # NaN: no floor there
    return ok.all(axis=1) & np.isfinite(cand.z)


def collision_excess(pm: PreparedMotion, ps: PreparedScene, target: SceneObject | None,
                     cand: Candidates, frames: np.ndarray, sample_ids: np.ndarray,
                     timing: Timing | None = None, stop_early: bool = False) -> np.ndarray:
    """How far the deepest scene point passes beyond what the collision rule allows
    (``body_volume.CollisionRule``: into a capsule's core), per candidate, over ``frames``
    x capsule axis samples ``sample_ids``; 0 where no point does (no collision).

    With ``stop_early``, frames are visited in order and a candidate that already collides
    is not queried further (its value is then only known to be positive)."""
    depth = np.zeros(len(cand))
    transforms = cand.transforms(pm)
    radius = pm.capsule_core[sample_ids]
    exempt = (pm.capsule_exempt[sample_ids] if target is not None
              else np.zeros(len(sample_ids), dtype=bool))
    groups = [(ps.tree, ~exempt)]
    if exempt.any() and target is not None:
        groups.append((ps.tree_without(target), exempt))
    alive = np.ones(len(cand), dtype=bool)
    bound = float(radius.max()) + 1e-6
    for t in frames:
        idx = np.flatnonzero(alive)
        if not len(idx):
            break
        for tree, mask in groups:
            if not mask.any():
                continue
            axes = _place(pm.capsule_axes[t, sample_ids[mask]], transforms[idx])  # [c, s, 3]
            start = time.perf_counter()
            dist, _ = tree.query(axes.reshape(-1, 3), k=1, distance_upper_bound=bound)
            if timing is not None:
                timing.tree_s += time.perf_counter() - start
            gap = radius[mask][None] - dist.reshape(len(idx), -1)
            depth[idx] = np.maximum(depth[idx], np.maximum(gap, 0.0).max(axis=1))
        if stop_early:
            alive &= depth <= 0.0
    return depth


@dataclasses.dataclass
class AlignResult:
    candidates: Candidates
    accepted: np.ndarray  # [C] bool
    reasons: Counter[str]
    timing: Timing


def evaluate(pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
             config: AlignConfig, *, exhaustive: bool = False,
             cand: Candidates | None = None) -> AlignResult:
    """Accept or reject every candidate placement for ``target`` (see the module doc)."""
    if pm.rule != config.rule:
        raise ValueError(f"motion prepared under {pm.rule}, aligned under {config.rule}")
    start = time.perf_counter()
    timing = Timing()
    cand = candidates(pm, ps, target, config) if cand is None else cand
    count = len(cand)
    reasons: Counter[str] = Counter()
    all_frames = np.arange(pm.motion.num_frames)
    all_samples = np.arange(len(pm.capsule_radius))
    if exhaustive:
        contact, facing = check_contact(pm, ps, target, cand, config)
        support = check_support(pm, ps, cand, config)
        clear = collision_excess(pm, ps, target, cand, all_frames, all_samples, timing) <= 0
        accepted = contact & facing & support & clear
        for ok, reason in ((contact, "no contact"), (facing, "facing"),
                           (support, "feet off the floor"), (clear, "collision")):
            reasons[reason] += int((~ok).sum())
    else:
        alive = np.ones(count, dtype=bool)
        contact, facing = check_contact(pm, ps, target, cand, config)
        for ok, reason in ((contact, "no contact"), (facing, "facing")):
            reasons[reason] += int((alive & ~ok).sum())
            alive &= ok
        if alive.any():
            idx = np.flatnonzero(alive)
            ok = check_support(pm, ps, cand.subset(idx), config)
            reasons["feet off the floor"] += int((~ok).sum())
            alive[idx[~ok]] = False
        # 1: a quick look rejects the clear collisions
        idx = np.flatnonzero(alive)
        if len(idx) and config.coarse_frame_step > 0:
            frames = np.unique(np.concatenate([[pm.anchor],
                                               all_frames[::config.coarse_frame_step],
                                               [all_frames[-1]]]))
            bad = collision_excess(pm, ps, target, cand.subset(idx), frames,
                                   all_samples[::4], timing, stop_early=True) > 0
            reasons["collision"] += int(bad.sum())
            alive[idx[bad]] = False
        # 2: the whole clip, every sample, where spheres over spans of frames and sets of
        # samples cannot clear it (``sweep``): exact, the same test as the exhaustive one
        trees = (ps.tree, ps.tree_without(target) if pm.sweeps[1] is not None else None)
        for sweep, tree in zip(pm.sweeps, trees, strict=True):
            idx = np.flatnonzero(alive)
            if sweep is None or tree is None or not len(idx):
                continue
            transforms = cand.subset(idx).transforms(pm)
            stats: dict[str, float] = {}
            bad = sweep.collides(pm.capsule_axes, tree, transforms[:, :3, :3],
                                 transforms[:, :3, 3], 0.0, stats)
            timing.tree_s += stats.get("tree_s", 0.0)
            reasons["collision"] += int(bad.sum())
            alive[idx[bad]] = False
        accepted = alive
    timing.total_s = time.perf_counter() - start
    timing.evaluated = count
    return AlignResult(cand, accepted, reasons, timing)


@dataclasses.dataclass
class Placement:
    T_scene_motion: np.ndarray
    target_id: int
    anchor_frame: int
    motion: Motion  # in the scene frame


def choose(pm: PreparedMotion, result: AlignResult, target: SceneObject, k: int,
           rng: np.random.Generator) -> list[Placement]:
    """Up to ``k`` accepted placements, drawn without replacement."""
    idx = np.flatnonzero(result.accepted)
    if not len(idx):
        return []
    picked = rng.choice(idx, size=min(k, len(idx)), replace=False)
    transforms = result.candidates.subset(np.sort(picked)).transforms(pm)
    return [Placement(T_scene_motion=t, target_id=target.id, anchor_frame=pm.anchor,
                      motion=pm.motion.transformed(t, pm.rest_pelvis)) for t in transforms]
