"""Where a point is relative to an object's footprint, a body's heading and angles between
headings: the geometry the placements, contact tests and success tests share."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from humanise.scene.types import SceneObject


def footprint_distance(obj: SceneObject, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points to the object's footprint rectangle (0 inside) and the
    nearest footprint point."""
    c, s = np.cos(obj.yaw), np.sin(obj.yaw)
    local = (xy - obj.center[:2]) @ np.array([[c, -s], [s, c]])
    half = obj.size[:2] / 2.0
    nearest_local = np.clip(local, -half, half)
    nearest = nearest_local @ np.array([[c, s], [-s, c]]) + obj.center[:2]
    return np.linalg.norm(local - nearest_local, axis=-1), nearest


def footprint_sdf(obj: SceneObject, xy: np.ndarray) -> np.ndarray:
    """Signed distance from points ``[..., 2]`` to the object's footprint rectangle
    (negative inside: how deep)."""
    c, s = np.cos(obj.yaw), np.sin(obj.yaw)
    local = (xy - obj.center[:2]) @ np.array([[c, -s], [s, c]])
    q = np.abs(local) - obj.size[:2] / 2.0
    return np.linalg.norm(np.maximum(q, 0), axis=-1) + np.minimum(q.max(axis=-1), 0)


def angle_diff(a: np.ndarray, b: np.ndarray | float) -> np.ndarray:
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - b))))


def heading(global_orient: np.ndarray) -> float:
    """The body's facing direction (radians from +x) from its global orientation: anny's
    front is its -y axis."""
    forward = Rotation.from_rotvec(np.asarray(global_orient, np.float64)).apply([0, -1.0, 0])
    return float(np.arctan2(forward[1], forward[0]))
