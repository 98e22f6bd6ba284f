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
  floor) the scene's floor lies under it within ``support`` of the placement's floor height,
  taken from the floor points nearby (a floor height map), so uneven scans work;
- **collision**: along the whole clip no scene point (floor excepted) lies more than
  ``collision_depth`` inside the body, in 3D: the body's volume is a chain of capsules
  fitted to the proxy mesh (``body_volume``), and a k-d tree over the scene gives the
  point nearest each sample of each capsule's axis. The target is exempt only for the body
  parts that must touch it (pelvis, spine and thighs on a seat; the whole body lying down).

Evaluation runs coarse to fine with early rejection: the cheap anchor-frame checks first,
then support, then collision on every other ``coarse_frame_step``-th frame for a quarter of
the capsule samples, then on every ``coarse_frame_step``-th frame for all of them, where a
candidate is also accepted outright when even the frames in between cannot penetrate (the
distance to the scene changes no faster than a sample moves), then, for the rest, on
every frame that such a bound could not clear. Each stage rejects only what fails the full
definition and accepts only what a bound proves passes it, so the accepted set equals that
of ``exhaustive=True`` (tested).
"""

from __future__ import annotations

import dataclasses
import time
from collections import Counter

import numpy as np
import scipy.sparse
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from humanise.body.regions import regions
from humanise.body.types import BodyModel
from humanise.motion.measures import CONTACT_HEIGHT, pose, rest_pelvis
from humanise.motion.types import Motion
from humanise.scene.normalise import floor_points
from humanise.scene.surfaces import support_height
from humanise.scene.types import Scene, SceneObject
from humanise.synth.body_volume import SEATED_BONES, Capsules, build_capsules
from humanise.synth.targets import contact_kind

REACH_LOOKAHEAD = 0.08  # metres the motion-bound pass looks beyond the capsules


@dataclasses.dataclass(frozen=True)
class AlignConfig:
    """Thresholds (metres, degrees) and search settings; see docs/synthesis.md."""

    collision_depth: float = 0.05
    seat_contact: float = 0.05
    facing_deg: float = 30.0
    support: float = 0.05
    ring: tuple[float, float] = (0.1, 0.5)
    inside_share: float = 0.9
    grid_step: float = 0.08
    ring_angles: int = 24
    yaws_free: int = 12
    yaws_facing: int = 7
    coarse_frame_step: int = 6


@dataclasses.dataclass
class PreparedMotion:
    """A clip posed once in its own frame, with what the checks need."""

    motion: Motion
    action: str
    anchor: int
    vertices: np.ndarray  # [T, V, 3] proxy vertices, float32
    pelvis: np.ndarray  # [T, 3]
    ref_xy: np.ndarray  # [2] the anchor frame's pelvis
    ref_angle: float  # the anchor frame's heading (radians from +x)
    patch: np.ndarray  # [P] vertex ids resting on the target at the anchor frame
    planted: tuple[np.ndarray, np.ndarray]  # (frames, vertex ids) of planted foot vertices
    capsule_axes: np.ndarray  # [T, S, 3] samples along the bones' axes
    capsule_radius: np.ndarray  # [S]
    capsule_exempt: np.ndarray  # [S] bool: may touch the target (sit, stand up, lie down)
    rest_pelvis: np.ndarray
    _reach: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = dataclasses.field(
        default_factory=dict)

    def coarse_reach(self, step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if step not in self._reach:
            self._reach[step] = _coarse_reach(self.capsule_axes.astype(np.float64),
                                              self.anchor, step)
        return self._reach[step]


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals ``[T, V, 3]`` of a mesh sequence."""
    frames, count = vertices.shape[:2]
    a, b, c = (vertices[:, faces[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)  # [T, F, 3], length = twice the area
    rows = faces.reshape(-1)
    cols = np.repeat(np.arange(len(faces)), 3)
    incidence = scipy.sparse.csr_matrix((np.ones(len(rows)), (rows, cols)),
                                        shape=(count, len(faces)))
    stacked = face_normals.transpose(1, 0, 2).reshape(len(faces), frames * 3)
    normals = (incidence @ stacked).reshape(count, frames, 3).transpose(1, 0, 2)
    return normals / np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-12)


def _heading(motion_rotvec: np.ndarray, pelvis: np.ndarray, neck: np.ndarray) -> float:
    forward = Rotation.from_rotvec(motion_rotvec).apply([0.0, -1.0, 0.0])
    if np.hypot(forward[0], forward[1]) < 0.5:  # lying: use the head's direction
        forward = neck - pelvis
    return float(np.arctan2(forward[1], forward[0]))


def prepare_motion(motion: Motion, model: BodyModel,
                   action: str | None = None) -> PreparedMotion:
    action = action or motion.action or "walk"
    posed = pose(motion, model, "proxy")
    vertices = posed.vertices.astype(np.float32)
    anchor = motion.anchor_frame if action == motion.action else (
        0 if action == "stand_up" else motion.num_frames - 1)
    reg = regions(model, "proxy")
    pelvis = posed.joints[:, 0]
    neck = posed.joints[anchor, 12]
    heading = _heading(motion.global_orient[anchor].astype(np.float64), pelvis[anchor], neck)
    kind = contact_kind(action)
    at_anchor = vertices[anchor]
    if kind == "none":
        patch = np.zeros(0, dtype=np.int64)
    else:  # the buttocks sit on a seat; buttocks and back lie on a surface
        resting = reg.seat if kind == "seat" else reg.seat | reg.back
        low = float(at_anchor[resting, 2].min())
        patch = np.flatnonzero(resting & (at_anchor[:, 2] < low + 0.02))
    foot = np.flatnonzero(reg.feet)
    frames, ids = np.nonzero(vertices[:, foot, 2] < CONTACT_HEIGHT)
    planted = (frames, foot[ids])
    if len(frames) > 4000:  # a spread subset is as good a probe of the floor
        keep = np.linspace(0, len(frames) - 1, 4000).astype(int)
        planted = (frames[keep], foot[ids[keep]])
    capsules = _capsules(model)
    exempt = (np.zeros(len(capsules.radius), dtype=bool) if kind == "none"
              else capsules.exempt(SEATED_BONES) if kind == "seat"
              else np.ones(len(capsules.radius), dtype=bool))
    return PreparedMotion(
        motion=motion, action=action, anchor=int(anchor), vertices=vertices,
        pelvis=pelvis, ref_xy=pelvis[anchor, :2].copy(), ref_angle=heading,
        patch=patch, planted=planted,
        capsule_axes=capsules.samples(posed.joints).astype(np.float32),
        capsule_radius=capsules.radius, capsule_exempt=exempt,
        rest_pelvis=rest_pelvis(model, motion.betas))


_CAPSULES: dict[int, tuple[BodyModel, Capsules]] = {}


def _capsules(model: BodyModel) -> Capsules:
    if id(model) not in _CAPSULES or _CAPSULES[id(model)][0] is not model:
        _CAPSULES[id(model)] = (model, build_capsules(model))
    return _CAPSULES[id(model)][1]


def _coarse_reach(axes: np.ndarray, anchor: int, step: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames every ``step`` (with the anchor and the last); per such frame and axis sample,
    the farthest the sample gets over the frames nearest to it ``[F, S]``; and which of
    those frames each clip frame is nearest to ``[T]``."""
    count = len(axes)
    frames = np.unique(np.concatenate([[anchor], np.arange(0, count, step), [count - 1]]))
    owner = np.abs(np.arange(count)[:, None] - frames[None]).argmin(axis=1)
    reach = np.zeros((len(frames), axes.shape[1]))
    for row, t in enumerate(frames):
        moved = np.linalg.norm(axes[owner == row] - axes[t][None], axis=-1)
        reach[row] = moved.max(axis=0)
    return frames, reach, owner


@dataclasses.dataclass
class FloorMap:
    """Floor heights on a grid (NaN where the scan has no floor)."""

    origin: np.ndarray
    cell: float
    heights: np.ndarray

    @classmethod
    def from_points(cls, points: np.ndarray, cell: float = 0.1) -> FloorMap:
        origin = points[:, :2].min(axis=0) - cell
        idx = np.floor((points[:, :2] - origin) / cell).astype(int)
        shape = idx.max(axis=0) + 2
        flat = idx[:, 0] * shape[1] + idx[:, 1]
        order = np.argsort(flat)
        flat, z = flat[order], points[order, 2]
        cells, starts = np.unique(flat, return_index=True)
        heights = np.full(shape[0] * shape[1], np.nan)
        heights[cells] = [np.median(chunk) for chunk in np.split(z, starts[1:])]
        grid = heights.reshape(shape)
        # fill one-cell holes (sparse scans) from the neighbours
        padded = np.pad(grid, 1, constant_values=np.nan)
        stack = np.stack([padded[1 + dx:padded.shape[0] - 1 + dx, 1 + dy:padded.shape[1] - 1 + dy]
                          for dx in (-1, 0, 1) for dy in (-1, 0, 1)])
        with np.errstate(all="ignore"):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                filled = np.nanmedian(stack, axis=0)
        grid = np.where(np.isnan(grid) & (np.sum(~np.isnan(stack), axis=0) >= 3), filled, grid)
        return cls(origin=origin, cell=cell, heights=grid)

    def at(self, xy: np.ndarray) -> np.ndarray:
        idx = np.floor((xy - self.origin) / self.cell).astype(int)
        inside = ((idx >= 0) & (idx < np.array(self.heights.shape))).all(axis=-1)
        out = np.full(xy.shape[:-1], np.nan)
        out[inside] = self.heights[idx[inside, 0], idx[inside, 1]]
        return out


@dataclasses.dataclass
class PreparedScene:
    scene: Scene
    floor: FloorMap
    solid: np.ndarray  # [N] bool: points that count for collisions (not the floor)
    tree: cKDTree  # over the solid points
    _target_trees: dict[int, tuple[cKDTree, np.ndarray]] = dataclasses.field(
        default_factory=dict)
    _footprint_trees: dict[int, tuple[np.ndarray, cKDTree]] = dataclasses.field(
        default_factory=dict)
    _surfaces: dict[int, float | None] = dataclasses.field(default_factory=dict)

    def tree_without(self, target: SceneObject) -> cKDTree:
        """The collision tree without the target's points (for the contact vertices)."""
        if target.id not in self._target_trees:
            keep = self.solid & (self.scene.instance_ids != target.id)
            self._target_trees[target.id] = (cKDTree(self.scene.points[keep]), keep)
        return self._target_trees[target.id][0]

    def surface_height(self, target: SceneObject) -> float | None:
        """Its seat / lying surface: the dominant upward level of its points."""
        if target.id not in self._surfaces:
            self._surfaces[target.id] = support_height(self.scene, target)
        return self._surfaces[target.id]

    def footprint_tree(self, target: SceneObject) -> tuple[np.ndarray, cKDTree]:
        """The target's points and a 2D tree over their xy."""
        if target.id not in self._footprint_trees:
            pts = self.scene.points[target.point_indices]
            self._footprint_trees[target.id] = (pts, cKDTree(pts[:, :2]))
        return self._footprint_trees[target.id]


def prepare_scene(scene: Scene) -> PreparedScene:
    floor = floor_points(scene)
    floor_map = FloorMap.from_points(floor)
    from humanise.scene.normalise import FLOOR

    labelled_floor = scene.semantic_ids == FLOOR
    if labelled_floor.any():
        solid = ~labelled_floor
    else:  # unlabelled scans: the floor is what lies on the fitted floor plane
        height = floor_map.at(scene.points[:, :2])
        solid = ~(np.abs(scene.points[:, 2] - np.nan_to_num(height, nan=-9.0)) < 0.02)
    return PreparedScene(scene=scene, floor=floor_map, solid=solid,
                         tree=cKDTree(scene.points[solid]))


@dataclasses.dataclass
class Candidates:
    theta: np.ndarray  # [C] yaw applied to the clip
    xy: np.ndarray  # [C, 2] where the anchor pelvis goes
    z: np.ndarray  # [C] floor height of the placement

    def __len__(self) -> int:
        return len(self.theta)

    def subset(self, mask: np.ndarray) -> Candidates:
        return Candidates(self.theta[mask], self.xy[mask], self.z[mask])

    def transforms(self, pm: PreparedMotion) -> np.ndarray:
        """``T_scene_motion`` per candidate, ``[C, 4, 4]``."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        out = np.zeros((len(self), 4, 4))
        out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = c, -s, s, c
        out[:, 2, 2] = out[:, 3, 3] = 1.0
        rotated_ref = np.stack([c * pm.ref_xy[0] - s * pm.ref_xy[1],
                                s * pm.ref_xy[0] + c * pm.ref_xy[1]], axis=-1)
        out[:, :2, 3] = self.xy - rotated_ref
        out[:, 2, 3] = self.z
        return out


def _place(points: np.ndarray, transforms: np.ndarray) -> np.ndarray:
    """Points ``[..., 3]`` (motion frame) under each transform: ``[C, ..., 3]``."""
    rot = transforms[:, :3, :3].astype(np.float32)
    shift = transforms[:, :3, 3].astype(np.float32)
    flat = points.reshape(-1, 3)
    out = np.einsum("cij,nj->cni", rot, flat) + shift[:, None]
    return out.reshape((len(transforms),) + points.shape)


def _footprint_distance(obj: SceneObject, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points to the object's footprint rectangle (0 inside) and the
    nearest footprint point."""
    c, s = np.cos(obj.yaw), np.sin(obj.yaw)
    local = (xy - obj.center[:2]) @ np.array([[c, -s], [s, c]])
    half = obj.size[:2] / 2.0
    nearest_local = np.clip(local, -half, half)
    nearest = nearest_local @ np.array([[c, s], [-s, c]]) + obj.center[:2]
    return np.linalg.norm(local - nearest_local, axis=-1), nearest


def _angle_diff(a: np.ndarray, b: np.ndarray | float) -> np.ndarray:
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - b))))


def candidates(pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
               config: AlignConfig) -> Candidates:
    """Positions x yaws for the anchor pelvis, by action (see the module doc)."""
    facing = np.radians(config.facing_deg)
    if pm.action == "walk":
        # the anchor pelvis on rings around the footprint, facing the nearest point of it
        c, s = np.cos(target.yaw), np.sin(target.yaw)
        half = np.maximum(target.size[:2] / 2.0, 0.02)  # doors and windows are flat
        rows = []
        for d in np.linspace(config.ring[0] + 0.05, config.ring[1] - 0.05, 3):
            angles = np.linspace(0, 2 * np.pi, config.ring_angles, endpoint=False)
            local = np.stack([np.cos(angles), np.sin(angles)], -1)
            # push rays out of the rectangle by d along their direction
            scale = 1.0 / np.max(np.abs(local) / half, axis=-1)
            rows.append(local * (scale + d / np.linalg.norm(local, axis=-1))[:, None])
        local = np.concatenate(rows)
        xy = local @ np.array([[c, s], [-s, c]]) + target.center[:2]
        _, nearest = _footprint_distance(target, xy)
        towards = np.arctan2(nearest[:, 1] - xy[:, 1], nearest[:, 0] - xy[:, 0])
        deltas = np.linspace(-facing, facing, 5) * 0.8
        headings = (towards[:, None] + deltas[None]).reshape(-1)
        xy = np.repeat(xy, len(deltas), axis=0)
    else:
        c, s = np.cos(target.yaw), np.sin(target.yaw)
        half = np.maximum(target.size[:2] / 2.0 - 0.05, 0.02)
        step = config.grid_step * (1.5 if pm.action == "lie_down" else 1.0)
        gx = np.arange(-half[0], half[0] + 1e-9, step)
        gy = np.arange(-half[1], half[1] + 1e-9, step)
        local = np.stack(np.meshgrid(gx - gx.mean(), gy - gy.mean(), indexing="ij"),
                         -1).reshape(-1, 2)
        grid = local @ np.array([[c, s], [-s, c]]) + target.center[:2]
        if pm.action == "lie_down":  # head towards either end of the long axis
            long_axis = target.yaw + (0.0 if target.size[0] >= target.size[1] else np.pi / 2)
            yaws = (long_axis + np.array([0.0, np.pi])[:, None]
                    + np.radians([-12.0, 0.0, 12.0])[None]).reshape(-1)
        elif target.front is not None:
            front = np.arctan2(target.front[1], target.front[0])
            yaws = front + np.linspace(-facing, facing, config.yaws_facing) * 0.9
        else:
            yaws = np.linspace(0, 2 * np.pi, config.yaws_free, endpoint=False)
        headings = np.tile(yaws, len(grid))
        xy = np.repeat(grid, len(yaws), axis=0)
    theta = np.angle(np.exp(1j * (headings - pm.ref_angle)))
    cand = Candidates(theta=theta, xy=xy, z=_placement_floor(pm, ps, theta, xy))
    # a placement with no floor under its feet is no candidate at all
    return cand.subset(np.isfinite(cand.z) & np.isfinite(cand.xy).all(axis=1))


def _placement_floor(pm: PreparedMotion, ps: PreparedScene, theta: np.ndarray,
                     xy: np.ndarray) -> np.ndarray:
    """The floor height of each placement: the median floor under the clip's planted feet
    (a spread subset of them), or under the anchor pelvis when no foot is planted."""
    frames, ids = pm.planted
    flat = Candidates(theta, xy, np.zeros(len(theta)))
    if len(frames) == 0:
        return ps.floor.at(xy)
    pick = np.linspace(0, len(frames) - 1, min(len(frames), 64)).astype(int)
    feet = _place(pm.vertices[frames[pick], ids[pick]], flat.transforms(pm))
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


def _seat_under(ps: PreparedScene, target: SceneObject, xy: np.ndarray,
                radius: float = 0.08, band: float = 0.03) -> tuple[float, np.ndarray]:
    """The target's seat (or lying surface) height, its dominant upward level, and per
    query whether that surface lies under ``xy`` (its points within ``radius``)."""
    height = ps.surface_height(target)
    if height is None:
        return float("nan"), np.zeros(len(xy), dtype=bool)
    pts, tree2d = ps.footprint_tree(target)
    under = np.array([int(np.sum(np.abs(pts[hits, 2] - height) < band)) >= 3 if hits else False
                      for hits in tree2d.query_ball_point(xy, radius)], dtype=bool)
    return height, under


def check_contact(pm: PreparedMotion, ps: PreparedScene, target: SceneObject,
                  cand: Candidates, config: AlignConfig) -> tuple[np.ndarray, np.ndarray]:
    """(contact ok, facing ok) per candidate, at the anchor frame."""
    count = len(cand)
    heading = pm.ref_angle + cand.theta
    facing_ok = np.ones(count, dtype=bool)
    if pm.action == "walk":
        dist, nearest = _footprint_distance(target, cand.xy)
        towards = np.arctan2(nearest[:, 1] - cand.xy[:, 1], nearest[:, 0] - cand.xy[:, 0])
        facing_ok = _angle_diff(heading, towards) <= np.radians(config.facing_deg)
        return (dist >= config.ring[0]) & (dist <= config.ring[1]), facing_ok
    if target.front is not None and pm.action != "lie_down":
        front = np.arctan2(target.front[1], target.front[0])
        facing_ok = _angle_diff(heading, front) <= np.radians(config.facing_deg)
    transforms = cand.transforms(pm)
    patch = _place(pm.vertices[pm.anchor, pm.patch], transforms)  # [C, P, 3]
    centre = patch[..., :2].mean(axis=1)
    low = patch[..., 2].min(axis=1)
    surface, under = _seat_under(ps, target, centre)
    contact = under & (np.abs(low - surface) <= config.seat_contact)
    if pm.action == "lie_down":
        body = _place(pm.vertices[pm.anchor], transforms)
        dist, _ = _footprint_distance(target, body[..., :2].reshape(-1, 2))
        inside = (dist.reshape(count, -1) <= 0.05).mean(axis=1)
        contact &= inside >= config.inside_share
    return contact, facing_ok


def check_support(pm: PreparedMotion, ps: PreparedScene, cand: Candidates,
                  config: AlignConfig) -> np.ndarray:
    frames, ids = pm.planted
    if len(frames) == 0:
        return np.isfinite(cand.z)
    feet = _place(pm.vertices[frames, ids], cand.transforms(pm))  # [C, M, 3]
    floor = ps.floor.at(feet[..., :2])
    ok = np.abs(floor - cand.z[:, None]) <= config.support  # NaN: no floor there
    return ok.all(axis=1) & np.isfinite(cand.z)


def collision_depth(pm: PreparedMotion, ps: PreparedScene, target: SceneObject | None,
                    cand: Candidates, frames: np.ndarray, sample_ids: np.ndarray,
                    config: AlignConfig, timing: Timing | None = None,
                    stop_at: float | None = None,
                    reach: np.ndarray | None = None) -> np.ndarray:
    """The deepest penetration of a scene point into the body's capsules, per candidate,
    over ``frames`` x capsule axis samples ``sample_ids`` (see ``body_volume``).

    With ``stop_at``, frames are visited in order and a candidate already deeper than it
    is not queried further (its value is then only known to exceed ``stop_at``).

    With ``reach`` (``[len(frames), len(sample_ids)]``: how far each sample moves between
    that frame and the frames it stands for), also returns ``[C, len(frames), len(samples)]``
    bounds on the deepest penetration each sample can have over the frames each frame
    stands for: the distance to the
    scene changes no faster than the point moves, so ``radius - distance + reach`` bounds
    it. (Candidates dropped by ``stop_at`` keep partial bounds; they are rejected anyway.)"""
    depth = np.zeros(len(cand))
    # per candidate, frame and sample: the bound on the frames that frame stands for
    bounded = np.zeros((len(cand), len(frames), len(sample_ids)) if reach is not None
                       else (0, 0, 0))
    transforms = cand.transforms(pm)
    radius = pm.capsule_radius[sample_ids]
    exempt = (pm.capsule_exempt[sample_ids] if target is not None
              else np.zeros(len(sample_ids), dtype=bool))
    groups = [(ps.tree, ~exempt)]
    if exempt.any() and target is not None:
        groups.append((ps.tree_without(target), exempt))
    alive = np.ones(len(cand), dtype=bool)
    bound = float(radius.max()) + 1e-6
    if reach is not None:  # look a little farther; beyond, assume the scene is just there
        bound += min(float(reach.max()), REACH_LOOKAHEAD)
    for row, t in enumerate(frames):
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
            if reach is not None:
                columns = np.flatnonzero(mask)
                # nothing within the look-ahead: the distance is at least ``bound``
                floor_gap = np.where(np.isfinite(gap), gap, radius[mask][None] - bound)
                bounded[idx[:, None], row, columns[None]] = np.maximum(
                    floor_gap + reach[row, mask][None], 0.0)
        if stop_at is not None:
            alive &= depth <= stop_at
    return (depth, bounded) if reach is not None else depth  # type: ignore[return-value]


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
        depth = collision_depth(pm, ps, target, cand, all_frames, all_samples, config, timing)
        accepted = contact & facing & support & (depth <= config.collision_depth)
        for ok, reason in ((contact, "no contact"), (facing, "facing"),
                           (support, "feet off the floor"),
                           (depth <= config.collision_depth, "collision")):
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
        def every(step: int) -> np.ndarray:
            return np.unique(np.concatenate([[pm.anchor], all_frames[::step],
                                             [all_frames[-1]]]))

        step = config.coarse_frame_step
        # 1: a sparse look rejects the clear collisions
        idx = np.flatnonzero(alive)
        if len(idx):
            depth = collision_depth(pm, ps, target, cand.subset(idx), every(2 * step),
                                    all_samples[::4], config, timing,
                                    stop_at=config.collision_depth)
            bad = depth > config.collision_depth
            reasons["collision"] += int(bad.sum())
            alive[idx[bad]] = False
        # 2: every step-th frame, all samples: reject, or accept when even the frames in
        # between cannot penetrate (a bound from how far each sample moves meanwhile)
        idx = np.flatnonzero(alive)
        if len(idx):
            frames, reach, owner = pm.coarse_reach(step)
            depth, bounded = collision_depth(  # type: ignore[misc]
                pm, ps, target, cand.subset(idx), frames, all_samples, config, timing,
                stop_at=config.collision_depth, reach=reach)
            bad = depth > config.collision_depth
            reasons["collision"] += int(bad.sum())
            alive[idx[bad]] = False
            # 3: the full check, only for the frames and samples no bound could clear
            unclear = bounded > config.collision_depth  # [c, rows, samples]
            for k in np.flatnonzero(~bad & unclear.any(axis=(1, 2))):
                one = cand.subset(idx[k:k + 1])
                for row in np.flatnonzero(unclear[k].any(axis=1)):
                    depth_k = collision_depth(pm, ps, target, one, np.flatnonzero(owner == row),
                                              np.flatnonzero(unclear[k, row]), config, timing)
                    if depth_k[0] > config.collision_depth:
                        reasons["collision"] += 1
                        alive[idx[k]] = False
                        break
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
