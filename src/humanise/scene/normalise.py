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


def floor_points(scene: Scene, seed: int = 0) -> Float[np.ndarray, "K 3"]:
    """The points of the floor: the floor-labelled ones, or else the inliers of the best
    near-horizontal plane with almost nothing below it (seeded RANSAC over the points that
    face up, or all points when there are no normals)."""
    labelled = scene.points[scene.semantic_ids == FLOOR]
    if len(labelled) >= 3:
        return labelled.astype(np.float64)
    points = scene.points.astype(np.float64)
    if scene.normals is not None and (np.abs(scene.normals[:, 2]) > 0.9).sum() >= 3:
        points = points[np.abs(scene.normals[:, 2]) > 0.9]
    rng = np.random.default_rng(seed)
    probe = points[rng.choice(len(points), min(len(points), 20000), replace=False)]
    low = probe[probe[:, 2] <= np.percentile(probe[:, 2], 40)]
    if len(low) < 3:
        raise UserError(f"scene {scene.scene_id}: too few points to find a floor in")
    best, best_score = None, -1.0
    for _ in range(300):
        a, b, c = low[rng.choice(len(low), 3, replace=False)]
        normal = np.cross(b - a, c - a)
        norm = np.linalg.norm(normal)
        if norm < 1e-9:
            continue
        normal = normal / norm * np.sign(normal[2] or 1.0)
        if normal[2] < np.cos(np.radians(20)):
            continue
        distance = probe @ normal - normal @ a
        inliers = np.abs(distance) < 0.02
        below = distance < -0.05
        score = inliers.sum() - 10.0 * below.sum()  # the floor has nothing under it
        if score > best_score:
            best, best_score = (normal, float(normal @ a)), score
    if best is None:
        raise UserError(f"scene {scene.scene_id}: no horizontal plane to take for the floor")
    normal, offset = best
    return points[np.abs(points @ normal - offset) < 0.02]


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
    labels, instance ids and objects follow.

    ``fps`` runs over a uniform pre-sample of ``8 * count`` points when the scene is larger
    (exact FPS over 200k points costs seconds; the pre-sample keeps the spread)."""
    if count >= scene.num_points:
        return scene
    if method == "uniform":
        indices = np.sort(np.random.default_rng(seed).choice(scene.num_points, count,
                                                             replace=False))
    elif method == "fps":
        rng = np.random.default_rng(seed)
        pool = np.arange(scene.num_points)
        if scene.num_points > 8 * count:
            pool = np.sort(rng.choice(scene.num_points, 8 * count, replace=False))
        start = int(rng.integers(len(pool)))
        indices = np.sort(pool[farthest_point_sampling(scene.points[pool], count, start)])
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
