"""The paper's metrics (section 5.2), batch first, as pure numpy functions.

Every function documents its units. Definitions, and how they differ from the official
code, are in docs/metrics.md.
"""

from __future__ import annotations

import numpy as np
from jaxtyping import Float, Int

from humanise.geometry.triangles import signed_distance, vertex_faces


def l1_x100(pred: Float[np.ndarray, "S T D"], true: Float[np.ndarray, "S T D"]
            ) -> Float[np.ndarray, " S"]:
    """100 x the mean absolute difference per sequence (the paper's reconstruction L1 of
    translation, orientation and pose, each in its stated representation)."""
    return 100.0 * np.abs(np.asarray(pred) - np.asarray(true)).reshape(len(pred), -1).mean(1)


def mean_point_error_mm(pred: Float[np.ndarray, "S T P 3"], true: Float[np.ndarray, "S T P 3"]
                        ) -> Float[np.ndarray, " S"]:
    """Mean Euclidean distance of corresponding points, millimetres, per sequence: MPJPE
    over joints, MPVPE over vertices."""
    error = np.linalg.norm(np.asarray(pred) - np.asarray(true), axis=-1)
    return 1000.0 * error.reshape(len(error), -1).mean(1)


def goal_distance(vertices: Float[np.ndarray, "V 3"], faces: Int[np.ndarray, "F 3"],
                  target_points: Float[np.ndarray, "P 3"],
                  around: Int[np.ndarray, "V D"] | None = None) -> float:
    """Shortest distance in metres from the target's points to the body surface (point to
    triangle), 0 when a target point touches the surface or lies inside the body.

    Exact, and fast for large targets: a point's distance to the surface is at least its
    distance to the nearest vertex minus the longest edge, so only the points within that
    margin of the best vertex distance, or inside the body's box, are tested exactly."""
    from scipy.spatial import cKDTree

    if not len(target_points):
        return float("nan")
    vertices = np.asarray(vertices, np.float64)
    points = np.asarray(target_points, np.float64)
    to_vertex, _ = cKDTree(vertices).query(points, k=1)
    edges = vertices[faces] - vertices[np.roll(faces, 1, axis=1)]
    longest = float(np.linalg.norm(edges, axis=-1).max())
    lo, hi = vertices.min(0), vertices.max(0)
    in_box = np.all((points >= lo) & (points <= hi), axis=1)
    candidates = (to_vertex <= to_vertex.min() + longest) | in_box
    around = vertex_faces(faces, len(vertices)) if around is None else around
    signed = signed_distance(points[candidates], vertices, faces, around)
    return float(max(signed.min(), 0.0))


def nearest_vertex_goal_distance(vertices: Float[np.ndarray, "V 3"],
                                 target_points: Float[np.ndarray, "P 3"]) -> float:
    """The official code's form, for comparison with papers: the distance from the target's
    points to the nearest body *vertex* (no triangles, no inside test), metres."""
    from scipy.spatial import cKDTree

    if not len(target_points):
        return float("nan")
    return float(cKDTree(np.asarray(vertices)).query(np.asarray(target_points), k=1)[0].min())


def average_pairwise_distance(markers: Float[np.ndarray, "K T M 3"]) -> float:
    """APD: the mean over sample pairs (i < j) and frames of the Euclidean distance between
    the flattened marker vectors (M x 3 metres) of samples i and j. 0 for one sample."""
    x = np.asarray(markers, np.float64)
    k = len(x)
    if k < 2:
        return 0.0
    flat = x.reshape(k, x.shape[1], -1)  # [K, T, 3M]
    total, pairs = 0.0, 0
    for i in range(k - 1):
        total += np.linalg.norm(flat[i + 1:] - flat[i], axis=-1).mean(axis=1).sum()
        pairs += k - 1 - i
    return float(total / pairs)
