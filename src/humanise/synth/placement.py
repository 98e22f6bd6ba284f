"""The plain data of placement: the alignment thresholds, a prepared scene (floor map,
collision trees, target surfaces), a prepared clip and candidate placements.

A leaf module: the action plug-ins (``humanise.synth.actions``) and their users
(``align``, ``prepared``) both read these types, so neither imports the other for them.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from humanise.motion.types import Motion
from humanise.scene.surfaces import resting_on, support_height
from humanise.scene.types import Scene, SceneObject
from humanise.synth.body_volume import CollisionRule
from humanise.synth.sweep import SweepTree

SURFACE_BAND = 0.03  # metres: a seat's points lie this close to its level


def option(default: float, help: str, low: float, high: float) -> Any:
    """A config field that ``humanise synth`` offers as an option (``--name-with-dashes``,
    this help, values in ``[low, high]``): the default lives here only."""
    return dataclasses.field(default=default, metadata={"help": help, "range": (low, high)})


@dataclasses.dataclass(frozen=True)
class AlignConfig:
    """Thresholds (metres, degrees) and search settings; see docs/synthesis.md."""

    collision_depth: float = option(0.05, "deepest a scene point may sink into a thick body "
                                    "part, m", 0.0, 0.5)
    limb_depth_share: float = option(0.3, "deepest a scene point may sink into any body "
                                     "part, as a share of its radius", 0.0, 1.0)
    seat_contact: float = option(0.05, "buttocks-to-seat tolerance, m", 0.0, 0.5)
    facing_deg: float = option(30.0, "facing tolerance, degrees", 0.0, 180.0)
    support: float = option(0.05, "planted-foot-to-floor tolerance, m", 0.0, 0.5)
    ring: tuple[float, float] = (0.1, 0.5)
    inside_share: float = option(0.9, "share of a lying body over the surface", 0.0, 1.0)
    grid_step: float = 0.08
    ring_angles: int = 24
    yaws_free: int = 12
    yaws_facing: int = 7
    coarse_frame_step: int = 12  # the quick look's frame spacing

    @property
    def rule(self) -> CollisionRule:
        return CollisionRule(self.collision_depth, self.limb_depth_share)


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
        order = np.lexsort((points[:, 2], flat))  # by cell, then by height
        flat, z = flat[order], points[order, 2].astype(np.float64)
        cells, starts, counts = np.unique(flat, return_index=True, return_counts=True)
        heights = np.full(shape[0] * shape[1], np.nan)
        # each cell's median: the middle height, or the mean of the middle two
        heights[cells] = (z[starts + (counts - 1) // 2] + z[starts + counts // 2]) / 2.0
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

    def __post_init__(self) -> None:
        # a NaN border takes every point outside the grid
        self._padded = np.pad(self.heights, 1, constant_values=np.nan)

    def at(self, xy: np.ndarray) -> np.ndarray:
        idx = np.nan_to_num(np.floor((xy - self.origin) / self.cell), nan=-1.0)
        i = np.clip(idx[..., 0], -1, self.heights.shape[0]).astype(np.intp) + 1
        j = np.clip(idx[..., 1], -1, self.heights.shape[1]).astype(np.intp) + 1
        return self._padded[i, j]


@dataclasses.dataclass
class PreparedScene:
    scene: Scene
    floor: FloorMap
    solid: np.ndarray  # [N] bool: points that count for collisions (not the floor)
    tree: cKDTree  # over the solid points
    _target_trees: dict[int, tuple[cKDTree, np.ndarray]] = dataclasses.field(
        default_factory=dict)
    _surfaces: dict[int, tuple[float, cKDTree] | None] = dataclasses.field(
        default_factory=dict)

    def tree_without(self, target: SceneObject) -> cKDTree:
        """The collision tree without the target's points and those of the objects resting
        on it (pillows on a bed, cushions on a sofa), for the parts that touch it."""
        if target.id not in self._target_trees:
            group = [target.id, *resting_on(self.scene, target)]
            keep = self.solid & ~np.isin(self.scene.instance_ids, group)
            self._target_trees[target.id] = (cKDTree(self.scene.points[keep]), keep)
        return self._target_trees[target.id][0]

    def surface(self, target: SceneObject) -> tuple[float, cKDTree] | None:
        """Its seat / lying surface (the dominant upward level of its points) and a 2D tree
        over its points within ``SURFACE_BAND`` of that level."""
        if target.id not in self._surfaces:
            height = support_height(self.scene, target)
            if height is None:
                self._surfaces[target.id] = None
            else:
                pts = self.scene.points[target.point_indices]
                level = pts[np.abs(pts[:, 2] - height) < SURFACE_BAND]
                self._surfaces[target.id] = (height, cKDTree(level[:, :2]))
        return self._surfaces[target.id]


@dataclasses.dataclass
class PreparedMotion:
    """A clip's geometry for the alignment checks, in the clip's own frame."""

    motion: Motion
    action: str
    anchor: int
    ref_xy: np.ndarray  # [2] the anchor frame's pelvis
    ref_angle: float  # the anchor frame's heading (radians from +x)
    anchor_vertices: np.ndarray  # [V, 3] the proxy mesh at the anchor frame, float32
    anchor_hands: np.ndarray  # [2, 3] the palms (left, right) at the anchor frame
    patch: np.ndarray  # [P] its vertex ids resting on the target
    planted: np.ndarray  # [M, 3] planted foot points (one per SUPPORT_PROBE of ground)
    capsule_axes: np.ndarray  # [T, S, 3] samples along the bones' axes, float32
    capsule_radius: np.ndarray  # [S]
    capsule_core: np.ndarray  # [S] no scene point may come closer to the axis (CollisionRule)
    capsule_exempt: np.ndarray  # [S] bool: may touch the target (sit, stand up, lie down)
    rest_pelvis: np.ndarray
    rule: CollisionRule
    sweeps: tuple[SweepTree | None, SweepTree | None]  # (the others, the exempt samples)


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
