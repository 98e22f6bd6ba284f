"""Convex polygons in the plane: areas, half-plane clipping and overlaps (footprints)."""

from __future__ import annotations

import numpy as np
from jaxtyping import Float

_EPS = 1e-9


def polygon_area(polygon: Float[np.ndarray, "K 2"]) -> float:
    """Unsigned shoelace area of a simple polygon (0 for fewer than 3 vertices)."""
    if len(polygon) < 3:
        return 0.0
    x, y = polygon[:, 0], polygon[:, 1]
    return float(abs(x @ np.roll(y, -1) - y @ np.roll(x, -1)) / 2)


def clip_halfplane(polygon: Float[np.ndarray, "K 2"], normal: Float[np.ndarray, "2"],
                   offset: float) -> Float[np.ndarray, "M 2"]:
    """The part of a convex polygon where ``p . normal <= offset`` (Sutherland-Hodgman)."""
    out: list[np.ndarray] = []
    n = len(polygon)
    for k in range(n):
        p, q = polygon[k], polygon[(k + 1) % n]
        fp, fq = float(p @ normal) - offset, float(q @ normal) - offset
        if fp <= _EPS:
            out.append(p)
        if (fp < -_EPS < _EPS < fq) or (fq < -_EPS < _EPS < fp):
            out.append(p + (q - p) * (fp / (fp - fq)))
    return np.array(out).reshape(-1, 2)


def edges_outward(polygon: Float[np.ndarray, "K 2"]) -> list[tuple[np.ndarray, float]]:
    """The half-planes ``p . n <= c`` whose intersection is a counter-clockwise convex polygon
    (degenerate edges are skipped)."""
    planes = []
    for k in range(len(polygon)):
        p, q = polygon[k], polygon[(k + 1) % len(polygon)]
        edge = q - p
        length = float(np.hypot(*edge))
        if length < 1e-12:
            continue
        normal = np.array([edge[1], -edge[0]]) / length  # right of the edge = outside (CCW)
        planes.append((normal, float(normal @ p)))
    return planes


def convex_overlap(a: Float[np.ndarray, "K 2"], b: Float[np.ndarray, "M 2"]) -> float:
    """Area of the intersection of two counter-clockwise convex polygons."""
    polygon = a
    for normal, offset in edges_outward(b):
        polygon = clip_halfplane(polygon, normal, offset)
        if len(polygon) == 0:
            return 0.0
    return polygon_area(polygon)
