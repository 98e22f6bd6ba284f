"""Floor normalisation and down-sampling."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from jaxtyping import Float

from humanise.errors import UserError
from humanise.geometry.sampling import farthest_point_sampling
from humanise.geometry.transforms import apply_transform, compose, make_transform
from humanise.scene.labels import NYU40_IDS
from humanise.scene.types import Scene

FLOOR = NYU40_IDS["floor"]


def fit_plane(points: Float[np.ndarray, "N 3"], iterations: int = 3,
              inlier_distance: float = 0.03) -> tuple[np.ndarray, float]:
    """Least-squares plane ``n . x = d`` (``n_z > 0``), refit on its inliers a few times so
    that clutter on the floor does not tilt it."""
    subset = np.asarray(points, dtype=np.float64)
    normal, offset = np.array([0.0, 0.0, 1.0]), float(np.median(subset[:, 2]))
    for _ in range(iterations):
        centroid = subset.mean(0)
        _, _, vt = np.linalg.svd(subset - centroid, full_matrices=False)
        normal = vt[2] if vt[2, 2] >= 0 else -vt[2]
        offset = float(normal @ centroid)
        distance = np.abs(points @ normal - offset)
        inliers = points[distance < inlier_distance]
        if len(inliers) < 3 or len(inliers) == len(subset):
            break
        subset = inliers
    return normal, offset


def floor_points(scene: Scene) -> Float[np.ndarray, "K 3"]:
    """The points of the floor: the floor-labelled ones, or else the lowest horizontal layer
    (the densest 4 cm slab among the lowest 30 cm of points with upward normals)."""
    labelled = scene.points[scene.semantic_ids == FLOOR]
    if len(labelled) >= 3:
        return labelled.astype(np.float64)
    points = scene.points.astype(np.float64)
    candidates = points
    if scene.normals is not None:
        upward = np.abs(scene.normals[:, 2]) > 0.9
        if upward.sum() >= 3:
            candidates = points[upward]
    z = candidates[:, 2]
    low = candidates[z < np.percentile(z, 1) + 0.30]
    edges = np.arange(low[:, 2].min(), low[:, 2].max() + 0.04, 0.02)
    counts = np.array([(np.abs(low[:, 2] - e) < 0.02).sum() for e in edges])
    level = edges[int(np.argmax(counts))]
    return low[np.abs(low[:, 2] - level) < 0.04]


def floor_height(scene: Scene) -> float:
    """The floor's height in the scene's frame (its median z)."""
    if scene.num_points == 0:
        raise UserError(f"scene {scene.scene_id} has no points")
    return float(np.median(floor_points(scene)[:, 2]))


def normalise(scene: Scene) -> Scene:
    """The scene with its floor on z = 0: level the floor plane, then lift it to zero.

    The applied transform is composed into ``T_normalised_original``.
    """
    if scene.num_points < 3:
        raise UserError(f"scene {scene.scene_id} has no points to find a floor in")
    normal, offset = fit_plane(floor_points(scene))
    rotation = _rotation_between(normal, np.array([0.0, 0.0, 1.0]))
    T = make_transform(rotation, np.array([0.0, 0.0, -offset]))
    # rotation maps the plane n.x = d to z = d; the translation then moves it to z = 0
    points = apply_transform(T, scene.points).astype(np.float32)
    normals = None if scene.normals is None else (scene.normals @ rotation.T).astype(np.float32)
    objects = []
    for obj in scene.objects:
        center = apply_transform(T, obj.center)
        yaw = obj.yaw + float(np.arctan2(rotation[1, 0], rotation[0, 0]))
        front = None if obj.front is None else _horizontal(rotation @ obj.front)
        objects.append(replace(obj, center=center, yaw=yaw, front=front))
    return replace(scene, points=points, normals=normals, objects=objects,
                   T_normalised_original=compose(T, scene.T_normalised_original))


def downsample(scene: Scene, count: int, method: str = "uniform", seed: int = 0) -> Scene:
    """``count`` points of the scene, uniformly at random or by farthest-point sampling;
    labels, instance ids and objects follow."""
    if count >= scene.num_points:
        return scene
    if method == "uniform":
        indices = np.sort(np.random.default_rng(seed).choice(scene.num_points, count,
                                                             replace=False))
    elif method == "fps":
        start = int(np.random.default_rng(seed).integers(scene.num_points))
        indices = np.sort(farthest_point_sampling(scene.points, count, start_index=start))
    else:
        raise UserError(f"unknown down-sampling method {method!r} (uniform or fps)")
    return scene.select(indices)


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b``."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    v, c = np.cross(a, b), float(a @ b)
    if c > 1 - 1e-12:
        return np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def _horizontal(v: np.ndarray) -> np.ndarray:
    v = np.array([v[0], v[1], 0.0])
    return v / max(np.linalg.norm(v), 1e-12)
