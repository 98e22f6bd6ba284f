"""The scene points the scene encoder sees: a fixed-size, seeded subset of a Scene.

``sample_scene_points(scene, num_points, seed)`` picks ``num_points`` of the scene's points
by farthest point sampling (the ``fpsample`` package's bucket FPS, started at a seeded
index), or takes them all and pads with a seeded choice when the scene has fewer. Each point
carries its features (RGB in [0, 1] when colour is used, then its height above the floor,
which is z: scenes are normalised to a floor at z = 0), its NYU40 class and its instance.
The absolute x and y are never features: the encoder sees them only as offsets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from jaxtyping import Float, Int

from humanise.errors import UserError
from humanise.scene.types import Scene

_MAX_BUCKET_HEIGHT = 7  # fpsample's k-d tree height: 7 is its advice for medium workloads


@dataclass(frozen=True)
class ScenePoints:
    """Points of one scene, in the scene frame (metres, z-up, floor at z = 0).

    Attributes:
        xyz: ``[N, 3]`` float32 positions.
        features: ``[N, C]`` float32 per-point features: RGB in [0, 1] (with colour) then
            the height above the floor; ``C = feature_count(use_color)``.
        semantic: ``[N]`` int64 NYU40 class, 0..40 (0: unlabelled).
        instance: ``[N]`` int64 object instance id (``Scene.objects[...].id``; 0: none).
        source_index: ``[N]`` int64 index of each point in the scene's points (padding
            repeats indices).
    """

    xyz: Float[np.ndarray, "N 3"]
    features: Float[np.ndarray, "N C"]
    semantic: Int[np.ndarray, " N"]
    instance: Int[np.ndarray, " N"]
    source_index: Int[np.ndarray, " N"]

    def __len__(self) -> int:
        return len(self.xyz)


def feature_count(use_color: bool) -> int:
    """Channels of ``ScenePoints.features``: RGB and height (4), or height alone (1)."""
    return 4 if use_color else 1


def sample_scene_points(scene: Scene, num_points: int, seed: int,
                        use_color: bool = True) -> ScenePoints:
    """``num_points`` points of ``scene``, the same ones for the same seed.

    With more points than ``num_points``, farthest point sampling from a seeded start
    (the result is in the scene's point order); with fewer (or as many), every point in
    order, then a seeded choice with replacement to pad to ``num_points``.

    Raises:
        UserError: the scene has no points.
        ValueError: ``num_points`` < 1 (a programming error).
    """
    if num_points < 1:
        raise ValueError(f"num_points must be at least 1, got {num_points}")
    n = scene.num_points
    if n == 0:
        raise UserError(f"scene {scene.scene_id!r} has no points to encode",
                        scene.source or None)
    rng = np.random.default_rng(seed)
    if n > num_points:
        import fpsample

        height = min(_MAX_BUCKET_HEIGHT, int(math.log2(n)))
        start = int(rng.integers(n))
        index = np.asarray(fpsample.bucket_fps_kdline_sampling(
            np.ascontiguousarray(scene.points, dtype=np.float32), num_points, height,
            start_idx=start), dtype=np.int64)
    else:
        index = np.arange(n, dtype=np.int64)
        if n < num_points:
            index = np.concatenate([index, rng.choice(n, size=num_points - n, replace=True)])
    xyz = np.asarray(scene.points[index], dtype=np.float32)
    height_above_floor = xyz[:, 2:3]
    if use_color:
        rgb = np.asarray(scene.colors[index], dtype=np.float32) / 255.0
        features = np.concatenate([rgb, height_above_floor], axis=1)
    else:
        features = height_above_floor.copy()
    return ScenePoints(
        xyz=xyz, features=np.ascontiguousarray(features, dtype=np.float32),
        semantic=np.asarray(scene.semantic_ids[index], dtype=np.int64),
        instance=np.asarray(scene.instance_ids[index], dtype=np.int64),
        source_index=index,
    )
