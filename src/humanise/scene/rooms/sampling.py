"""Surface points of boxes, floors and walls (area-weighted, seeded)."""

from __future__ import annotations

import numpy as np


def sample_box_surfaces(centers: np.ndarray, halves: np.ndarray, yaws: np.ndarray,
                        density: float, rng: np.random.Generator
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points on the six faces of boxes ``[K]`` turned by ``yaws`` about z.

    Returns points ``[N, 3]``, the box index of each and outward normals. Each box gets at
    least 8 points so that small parts are never lost. Points hidden inside or on another
    box (a leg's top under the seat, a bed frame under the mattress) are dropped, as a
    scanner would not see them.
    """
    faces = []  # (box, axis, sign, area)
    for box_index, half in enumerate(halves):
        for face_axis_index in range(3):
            others = [a for a in range(3) if a != face_axis_index]
            area = 4 * half[others[0]] * half[others[1]]
            faces += [(box_index, face_axis_index, sign, area) for sign in (-1.0, 1.0)]
    face_box = np.array([f[0] for f in faces])
    face_axis = np.array([f[1] for f in faces])
    face_sign = np.array([f[2] for f in faces])
    areas = np.array([f[3] for f in faces])
    counts = rng.poisson(areas * density)
    box_totals = np.bincount(face_box, weights=counts, minlength=len(halves))
    for sparse_box in np.flatnonzero(box_totals < 8):  # at least 8 points on each box
        mine = np.flatnonzero(face_box == sparse_box)
        counts[mine[np.argsort(-areas[mine])[:2]]] += 4
    face_of_point = np.repeat(np.arange(len(faces)), counts)
    uv = rng.uniform(-1.0, 1.0, size=(len(face_of_point), 3))
    box = face_box[face_of_point]
    axis = face_axis[face_of_point]
    rows = np.arange(len(face_of_point))
    uv[rows, axis] = face_sign[face_of_point]
    local = uv * halves[box]
    normal_local = np.zeros_like(local)
    normal_local[rows, axis] = face_sign[face_of_point]
    c, s = np.cos(yaws[box]), np.sin(yaws[box])
    points = np.stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1],
                       local[:, 2]], axis=1) + centers[box]
    normals = np.stack([c * normal_local[:, 0] - s * normal_local[:, 1],
                        s * normal_local[:, 0] + c * normal_local[:, 1], normal_local[:, 2]],
                       axis=1)
    visible = np.ones(len(points), dtype=bool)
    for k in range(len(halves)):
        d = points - centers[k]
        ck, sk = np.cos(yaws[k]), np.sin(yaws[k])
        local = np.stack([ck * d[:, 0] + sk * d[:, 1], -sk * d[:, 0] + ck * d[:, 1], d[:, 2]], 1)
        covered = np.all(np.abs(local) <= halves[k] + 1e-3, axis=1) & (box != k)
        visible &= ~covered
    return points[visible], box[visible], normals[visible]


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd rule for many points at once: ``[N]`` bool."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    for (x0, y0), (x1, y1) in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        crosses = (y0 > y) != (y1 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < x_cross)
    return inside


def sample_floor(polygon: np.ndarray, density: float,
                 rng: np.random.Generator) -> np.ndarray:
    low, high = polygon.min(0), polygon.max(0)
    box_area = float(np.prod(high - low))
    count = rng.poisson(density * box_area)
    xy = rng.uniform(low, high, size=(count, 2))
    xy = xy[points_in_polygon(xy, polygon)]
    return np.column_stack([xy, np.zeros(len(xy))])


def sample_wall(a: np.ndarray, b: np.ndarray, height: float, density: float,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Points on the wall a->b, and each point's (distance along, height)."""
    length = float(np.linalg.norm(b - a))
    count = rng.poisson(density * length * height)
    along = rng.uniform(0.0, length, size=count)
    z = rng.uniform(0.0, height, size=count)
    xy = a + np.outer(along / length, b - a)
    return np.column_stack([xy, z]), np.column_stack([along, z])
