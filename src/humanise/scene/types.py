"""The Scene type: a labelled point cloud with object instances, z-up, metres."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from jaxtyping import Float, Int

from humanise.io_utils import check_finite

# Any real scene lies well within this many metres of its origin: larger coordinates are
# damage (flipped bits, a wrong byte order) or units far from metres.
MAX_COORDINATE = 1e5

# Object frame: x to the object's right, y to its back, z up; an object "faces" local -y
# (a seated person faces the same way), so front = Rz(yaw) @ (0, -1, 0).
LOCAL_FRONT = np.array([0.0, -1.0, 0.0])


@dataclass(frozen=True)
class SceneObject:
    """One object instance, with an oriented bounding box.

    Attributes:
        id: instance id (the value in ``Scene.instance_ids`` of its points; ids are >= 1).
        label: fine category, lower case ("armchair", "coffee table").
        nyu40: NYU40 class id (``humanise.scene.labels``).
        center: ``[3]`` centre of the box.
        size: ``[3]`` extent along the object's own x, y and z axes.
        yaw: rotation of the object's axes about +z, radians.
        point_indices: ``[K]`` indices of its points in the scene.
        front: ``[3]`` unit horizontal vector the object faces, or None (tables, boxes...).
    """

    id: int
    label: str
    nyu40: int
    center: Float[np.ndarray, "3"]
    size: Float[np.ndarray, "3"]
    yaw: float
    point_indices: Int[np.ndarray, " K"]
    front: Float[np.ndarray, "3"] | None = None

    @property
    def bottom_z(self) -> float:
        return float(self.center[2] - self.size[2] / 2)

    @property
    def top_z(self) -> float:
        return float(self.center[2] + self.size[2] / 2)

    def footprint(self) -> Float[np.ndarray, "4 2"]:
        """The box's four corners on the floor plane, counter-clockwise."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        axes = np.array([[c, s], [-s, c]])  # rows: local x and y in the world
        hx, hy = self.size[0] / 2, self.size[1] / 2
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        return self.center[:2] + local @ axes


@dataclass
class Scene:
    """A labelled point cloud.

    Attributes:
        points: ``[N, 3]`` float32 positions (metres, z-up).
        colors: ``[N, 3]`` uint8 RGB.
        normals: ``[N, 3]`` float32 unit normals, or None.
        instance_ids: ``[N]`` int32 object id of each point (0: none).
        semantic_ids: ``[N]`` int16 NYU40 class of each point (0: unlabelled).
        objects: the object instances (walls and floor included when they are labelled).
        scene_id: a name.
        T_normalised_original: ``[4, 4]`` maps the source's frame to this one; the identity
            until ``normalise()`` moves the floor to z = 0.
        source: where the scene came from (a path or "procedural:<seed>").
        meta: free-form JSON-able provenance (generator parameters, loader options).
    """

    points: Float[np.ndarray, "N 3"]
    colors: Int[np.ndarray, "N 3"]
    instance_ids: Int[np.ndarray, " N"]
    semantic_ids: Int[np.ndarray, " N"]
    objects: list[SceneObject]
    normals: Float[np.ndarray, "N 3"] | None = None
    scene_id: str = "scene"
    T_normalised_original: Float[np.ndarray, "4 4"] = field(default_factory=lambda: np.eye(4))
    source: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.points)
        for name in ("colors", "instance_ids", "semantic_ids", "normals"):
            value = getattr(self, name)
            if value is not None and len(value) != n:
                raise ValueError(f"{name} has {len(value)} rows for {n} points")

    @property
    def num_points(self) -> int:
        return len(self.points)

    def object(self, object_id: int) -> SceneObject:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise KeyError(f"no object {object_id} in scene {self.scene_id}")

    def objects_of(self, label: str) -> list[SceneObject]:
        return [obj for obj in self.objects if obj.label == label]

    def select(self, indices: Int[np.ndarray, " K"]) -> Scene:
        """The scene restricted to some points; objects keep their boxes and get new
        point indices (objects left with no point are dropped)."""
        indices = np.asarray(indices, dtype=np.int64)
        instance_ids = self.instance_ids[indices]
        objects = []
        for obj in self.objects:
            kept = np.flatnonzero(instance_ids == obj.id)
            if len(kept):
                objects.append(replace(obj, point_indices=kept))
        return replace(
            self, points=self.points[indices], colors=self.colors[indices],
            normals=None if self.normals is None else self.normals[indices],
            instance_ids=instance_ids, semantic_ids=self.semantic_ids[indices], objects=objects,
        )


def check_coordinates(values: np.ndarray, what: str, path: str | Path | None) -> None:
    """``UserError`` unless every coordinate is finite and within ``MAX_COORDINATE`` m."""
    check_finite(values, f"{what} (metres)", path, MAX_COORDINATE)


def unit_normals(normals: Float[np.ndarray, "N 3"]) -> Float[np.ndarray, "N 3"]:
    """``normals`` scaled to unit length where they are not already (up to rounding, so
    unit normals keep their exact values); zero rows stay zero."""
    normals = np.asarray(normals, dtype=np.float64)
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    rescale = (np.abs(norms - 1.0) > 1e-3) & (norms > 0)
    return np.where(rescale, normals / np.where(norms > 0, norms, 1.0), normals)
