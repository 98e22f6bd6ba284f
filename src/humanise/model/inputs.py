"""A scene as the model sees it: a fixed number of points in the *model frame*, the scene
frame moved so that the middle of the points' x, y extent is the origin (the floor stays
at z = 0). Motions, targets and generated bodies use the same frame inside the model;
``T_scene_model`` takes them back."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from jaxtyping import Float, Int

from humanise.model.scene_points import sample_scene_points
from humanise.scene.types import Scene


@dataclass(frozen=True)
class ModelScene:
    scene_id: str
    xyz: Float[np.ndarray, "N 3"]
    features: Float[np.ndarray, "N C"]
    instance: Int[np.ndarray, " N"]
    semantic: Int[np.ndarray, " N"]
    T_scene_model: Float[np.ndarray, "4 4"]

    @classmethod
    def from_scene(cls, scene: Scene, num_points: int, seed: int,
                   use_color: bool = True) -> ModelScene:
        points = sample_scene_points(scene, num_points, seed, use_color)
        lo, hi = scene.points[:, :2].min(0), scene.points[:, :2].max(0)
        offset = np.zeros(3)
        offset[:2] = (lo + hi) / 2
        T = np.eye(4)
        T[:3, 3] = offset
        return cls(scene.scene_id, (points.xyz - offset).astype(np.float32),
                   points.features, points.instance, points.semantic, T)

    def to_model(self, xyz: Float[np.ndarray, "... 3"]) -> Float[np.ndarray, "... 3"]:
        return np.asarray(xyz) - self.T_scene_model[:3, 3]

