"""Oriented bounding boxes of point sets, and which way an object faces."""

from __future__ import annotations

import numpy as np
from jaxtyping import Float
from scipy.spatial import ConvexHull, QhullError

from humanise.scene.types import LOCAL_FRONT

# Categories that have a front (a side to sit or lie on from, or to face).
FRONTED = frozenset({"chair", "armchair", "office chair", "sofa chair", "sofa", "couch", "toilet",
                     "bed", "tv stand", "desk", "refrigerator", "cabinet", "bookshelf",
                     "nightstand", "sink"})


def fit_box(points: Float[np.ndarray, "N 3"]) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre, size and yaw of the smallest-area z-aligned box around the points.

    The yaw comes from the minimum-area rectangle of the footprint (rotating calipers over
    the convex hull's edges); it is folded into [-pi/4, pi/4) with x the longer side when
    x the longer side, in [-pi/2, pi/2) (a box has no preferred direction of its own).
    """
    points = np.asarray(points, dtype=np.float64)
    xy = points[:, :2]
    try:
        hull = xy[ConvexHull(xy).vertices]
    except (QhullError, ValueError):  # fewer than 3 points, or all on a line (a wall)
        hull = None
    if hull is None:
        centred = xy - xy.mean(0)
        direction = np.linalg.svd(centred, full_matrices=False)[2][0] if len(xy) > 1 \
            else np.array([1.0, 0.0])
        best = (0.0, float(np.arctan2(direction[1], direction[0])))
    else:
        best = (np.inf, 0.0)
        # the smallest rectangle has a side along a hull edge; the hull's extent is the set's
        for i in range(len(hull)):
            edge = hull[(i + 1) % len(hull)] - hull[i]
            if np.linalg.norm(edge) < 1e-9:
                continue
            angle = float(np.arctan2(edge[1], edge[0]))
            local = _rotate(hull, -angle)
            area = np.ptp(local[:, 0]) * np.ptp(local[:, 1])
            if area < best[0] - 1e-12:
                best = (area, angle)
    yaw = best[1]
    local = _rotate(xy, -yaw)
    size_xy = np.ptp(local, axis=0)
    if size_xy[1] > size_xy[0]:  # make x the longer side
        yaw += np.pi / 2
    yaw = (yaw + np.pi / 2) % np.pi - np.pi / 2
    local = _rotate(xy, -yaw)
    lo, hi = local.min(0), local.max(0)
    centre_xy = _rotate(((lo + hi) / 2)[None], yaw)[0]
    z_lo, z_hi = points[:, 2].min(), points[:, 2].max()
    centre = np.array([centre_xy[0], centre_xy[1], (z_lo + z_hi) / 2])
    return centre, np.array([hi[0] - lo[0], hi[1] - lo[1], z_hi - z_lo]), float(yaw)


def estimate_front(points: Float[np.ndarray, "N 3"], center: np.ndarray, size: np.ndarray,
                   yaw: float) -> tuple[float, np.ndarray]:
    """The side an object faces, from its shape: the back (of a chair, sofa, bed, toilet) is
    where the upper points gather, and the front is opposite it.

    Returns the yaw re-expressed so that the object faces its local -y, and the front vector.
    """
    local = _rotate(points[:, :2] - center[:2], -yaw)
    z = points[:, 2]
    upper = local[z > z.min() + 0.6 * (z.max() - z.min())]
    if len(upper) < 5:
        upper = local
    offset = upper.mean(0) / np.maximum(size[:2] / 2, 1e-6)
    axis = int(np.argmax(np.abs(offset)))
    back = np.zeros(2)
    back[axis] = np.sign(offset[axis]) or 1.0
    back_world = _rotate(back[None], yaw)[0]
    front = -np.array([back_world[0], back_world[1], 0.0])
    # the yaw whose local -y is the front: Rz(new_yaw) @ (0, -1) = (sin, -cos) = front
    new_yaw = float(np.arctan2(front[0], -front[1]))
    return new_yaw, front


def front_from_yaw(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = LOCAL_FRONT[0], LOCAL_FRONT[1]
    return np.array([c * x - s * y, s * x + c * y, 0.0])


def box_size_in_yaw(size: np.ndarray, old_yaw: float, new_yaw: float) -> np.ndarray:
    """The box's size when its axes turn by a multiple of 90 degrees."""
    quarter_turns = int(round((new_yaw - old_yaw) / (np.pi / 2))) % 2
    return size[[1, 0, 2]] if quarter_turns else size.copy()


def _rotate(xy: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return xy @ np.array([[c, s], [-s, c]])
