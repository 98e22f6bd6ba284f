"""2D tests for placing furniture: rectangles, polygons, segments (separating axes)."""

from __future__ import annotations

import numpy as np


def rectangle(center: np.ndarray, half: np.ndarray, yaw: float,
              offset: np.ndarray | None = None) -> np.ndarray:
    """Corners ``[4, 2]`` (counter-clockwise) of a rectangle turned by ``yaw``, whose local
    centre ``offset`` sits at ``center``."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
    if offset is not None:
        local = local + offset
    return center + local @ rot.T


def _axes(polygon: np.ndarray) -> np.ndarray:
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals[lengths[:, 0] > 1e-12] / lengths[lengths[:, 0] > 1e-12]


def convex_overlap(a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> bool:
    """Whether two convex polygons (or a polygon and a segment) come closer than
    ``margin`` along every separating axis candidate (SAT)."""
    for axis in np.concatenate([_axes(a), _axes(b)]):
        pa, pb = a @ axis, b @ axis
        if pa.max() + margin <= pb.min() or pb.max() + margin <= pa.min():
            return False
    return True


def point_in_polygon(point: np.ndarray, polygon: np.ndarray) -> bool:
    """Even-odd rule, for any simple polygon."""
    x, y = point
    inside = False
    for (x0, y0), (x1, y1) in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


def rectangle_inside_polygon(rect: np.ndarray, polygon: np.ndarray, margin: float) -> bool:
    """Whether a convex rectangle lies inside a simple polygon, ``margin`` from its edges."""
    if not all(point_in_polygon(p, polygon) for p in rect):
        return False
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        if convex_overlap(rect, np.array([a, b]), margin):
            return False
    return True
