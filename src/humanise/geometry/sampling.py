"""Point sampling."""

from __future__ import annotations

import numpy as np
from jaxtyping import Float, Int


def farthest_point_sampling(
    points: Float[np.ndarray, "N D"], count: int, start_index: int = 0
) -> Int[np.ndarray, " K"]:
    """Indices of ``count`` points, each the farthest from those chosen before it.

    Deterministic: starts at ``start_index`` and breaks ties by the lowest index.
    """
    points = np.asarray(points, dtype=np.float64)
    if not 0 < count <= len(points):
        raise ValueError(f"cannot choose {count} of {len(points)} points")
    chosen = np.empty(count, dtype=np.int64)
    chosen[0] = start_index
    # squared distances: same argmax, no square roots
    distance = ((points - points[start_index]) ** 2).sum(axis=1)
    scratch = np.empty_like(points)
    step = np.empty(len(points))
    for i in range(1, count):
        chosen[i] = int(np.argmax(distance))
        np.subtract(points, points[chosen[i]], out=scratch)
        np.square(scratch, out=scratch)
        scratch.sum(axis=1, out=step)
        np.minimum(distance, step, out=distance)
    return chosen
