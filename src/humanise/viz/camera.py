"""Pinhole and orthographic cameras for the offline renders, and the two standard views.

Camera frame (OpenCV's): x to the right of the image, y down, z forward (into the scene).
``T_world_camera`` maps camera coordinates into the world frame (z-up, metres). A pixel
``(u, v)`` has its centre at ``(u + 0.5, v + 0.5)``; ``u`` counts columns, ``v`` rows.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from jaxtyping import Float

NEAR = 0.05  # metres: geometry closer to a perspective camera is dropped


@dataclasses.dataclass(frozen=True)
class Projection:
    """Points seen by a camera.

    Attributes:
        uv: ``[N, 2]`` image coordinates (column, row) in pixels, continuous.
        depth: ``[N]`` distance along the viewing axis (camera z), metres.
    """

    uv: Float[np.ndarray, "N 2"]
    depth: Float[np.ndarray, " N"]


@dataclasses.dataclass(frozen=True)
class Camera:
    """A camera looking along its z axis.

    Attributes:
        T_world_camera: ``[4, 4]`` pose of the camera in the world.
        width: image width in pixels.
        height: image height in pixels.
        focal: perspective: focal length in pixels; orthographic: pixels per metre.
        orthographic: parallel projection (the top view) instead of a pinhole.
    """

    T_world_camera: Float[np.ndarray, "4 4"]
    width: int
    height: int
    focal: float
    orthographic: bool = False

    @property
    def forward(self) -> Float[np.ndarray, " 3"]:
        """The viewing direction in the world."""
        return self.T_world_camera[:3, 2]

    @property
    def position(self) -> Float[np.ndarray, " 3"]:
        return self.T_world_camera[:3, 3]

    def to_camera(self, points: Float[np.ndarray, "N 3"]) -> Float[np.ndarray, "N 3"]:
        rotation, origin = self.T_world_camera[:3, :3], self.T_world_camera[:3, 3]
        return (np.asarray(points, dtype=np.float64) - origin) @ rotation

    def project(self, points: Float[np.ndarray, "N 3"]) -> Projection:
        p = self.to_camera(points)
        depth = p[:, 2]
        if self.orthographic:
            xy = p[:, :2] * self.focal
        else:
            xy = p[:, :2] * (self.focal / np.where(depth > 1e-9, depth, 1e-9))[:, None]
        uv = xy + np.array([self.width / 2.0, self.height / 2.0])
        return Projection(uv=uv, depth=depth)

    def pixel_scale(self, depth: Float[np.ndarray, " N"]) -> Float[np.ndarray, " N"]:
        """Pixels per metre at each depth (the size of a small object on screen)."""
        if self.orthographic:
            return np.full(np.shape(depth), self.focal)
        return self.focal / np.maximum(np.asarray(depth, dtype=np.float64), 1e-9)


def look_at(eye: Float[np.ndarray, " 3"], target: Float[np.ndarray, " 3"],
            up: Float[np.ndarray, " 3"] | None = None) -> Float[np.ndarray, "4 4"]:
    """``T_world_camera`` of a camera at ``eye`` looking at ``target``; ``up`` (default +z)
    points to the top of the image (it must not be parallel to the viewing direction)."""
    up = np.array([0.0, 0.0, 1.0]) if up is None else up
    eye, target, up = (np.asarray(a, dtype=np.float64) for a in (eye, target, up))
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    norm = np.linalg.norm(right)
    if norm < 1e-9:
        raise ValueError("look_at: up is parallel to the viewing direction")
    right /= norm
    down = np.cross(forward, right)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = right, down, forward, eye
    return T


def _corners(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    return np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                     for z in (low[2], high[2])], dtype=np.float64)


def side_view(low: Float[np.ndarray, " 3"], high: Float[np.ndarray, " 3"],
              direction: Float[np.ndarray, " 2"], width: int, height: int,
              elevation_deg: float = 25.0, fov_deg: float = 55.0,
              margin: float = 0.92) -> Camera:
    """A perspective camera that sees the box ``[low, high]`` whole.

    ``direction`` is the horizontal viewing direction; the camera looks down on the box's
    centre by ``elevation_deg``; ``fov_deg`` is the horizontal field of view and ``margin``
    the fraction of the image the box may fill.
    """
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)[:2]
    d = d / max(float(np.linalg.norm(d)), 1e-9)
    elevation = np.radians(elevation_deg)
    forward = np.array([d[0] * np.cos(elevation), d[1] * np.cos(elevation), -np.sin(elevation)])
    center = (low + high) / 2
    rotation = look_at(center - forward, center)[:3, :3]
    focal = width / 2 / np.tan(np.radians(fov_deg) / 2)
    # Distance so that every corner projects inside the margin: |x| / (z + dist) <= t.
    local = (_corners(low, high) - center) @ rotation
    tx = margin * (width / 2) / focal
    ty = margin * (height / 2) / focal
    dist = max(float(np.max(np.abs(local[:, 0]) / tx - local[:, 2])),
               float(np.max(np.abs(local[:, 1]) / ty - local[:, 2])), 0.5)
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = center - forward * dist
    return Camera(T, width, height, float(focal))


def top_view(low: Float[np.ndarray, " 3"], high: Float[np.ndarray, " 3"], width: int,
             height: int, margin: float = 0.95) -> Camera:
    """An orthographic camera looking straight down on the box ``[low, high]``, with world
    +x to the right of the image and +y to its top."""
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    center = (low + high) / 2
    extent = np.maximum(high - low, 1e-3)
    scale = margin * min(width / float(extent[0]), height / float(extent[1]))
    eye = np.array([center[0], center[1], high[2] + 10.0])
    T = look_at(eye, np.array([center[0], center[1], low[2]]), up=np.array([0.0, 1.0, 0.0]))
    return Camera(T, width, height, float(scale), orthographic=True)
