"""Point-cloud operations on torch tensors (CPU or CUDA), batch first.

Farthest point sampling, k nearest neighbours, gathering per-point values by index, and 3-NN
inverse-distance interpolation. Indices are int64 positions along the point dimension ``N``
of their batch item. Every op depends on positions only through differences, so it commutes
with a shift of the points (up to float rounding).

The sampling and the neighbour search have a pure-torch form (``*_torch``: any device; the
kNN chunked so that memory stays bounded for tens of thousands of points) and, for CPU
tensors, a compiled one that gives the same result many times faster: exact FPS from the
``fpsample`` package and a SciPy k-d tree. ``farthest_point_sample`` and ``knn_search`` pick
by the tensor's device. Neither is differentiable (indices only).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch
from jaxtyping import Float, Int
from torch import Tensor

CPU_FAST_PATHS = True
"""Use the compiled FPS and k-d tree for CPU tensors (False: the pure-torch forms
everywhere, as on CUDA; the tests compare the two)."""

KNN_CHUNK_ELEMENTS = 1 << 24
"""Pairwise distances computed at once by ``knn_search_torch`` (per chunk of queries, all
batch items together): 64 MiB of float32."""


def farthest_point_sample(xyz: Float[Tensor, "B N 3"], num_samples: int) -> Int[Tensor, "B S"]:
    """Exact farthest point sampling, started at index 0 of every batch item.

    Sample ``i + 1`` is the point farthest (Euclidean) from samples ``0..i``; ties go to the
    lowest index. O(N S) time, O(N) memory per batch item.

    Returns:
        ``[B, S]`` indices into ``N``, ``S = num_samples``, in sampling order (first 0).
    """
    _check_count(num_samples, xyz.shape[1], "samples")
    if xyz.device.type != "cpu" or not CPU_FAST_PATHS:
        return farthest_point_sample_torch(xyz, num_samples)
    import fpsample

    points = xyz.detach().to(torch.float32).numpy()
    chosen = [np.asarray(fpsample.fps_sampling(np.ascontiguousarray(p), num_samples,
                                               start_idx=0), dtype=np.int64) for p in points]
    return torch.from_numpy(np.stack(chosen))


def farthest_point_sample_torch(xyz: Float[Tensor, "B N 3"], num_samples: int
                                ) -> Int[Tensor, "B S"]:
    """``farthest_point_sample`` as a loop over the samples in torch (any device)."""
    b, n, _ = xyz.shape
    _check_count(num_samples, n, "samples")
    xyz = xyz.detach()
    chosen = torch.zeros(b, num_samples, dtype=torch.long, device=xyz.device)
    nearest = torch.full((b, n), float("inf"), dtype=xyz.dtype, device=xyz.device)
    farthest = torch.zeros(b, dtype=torch.long, device=xyz.device)
    rows = torch.arange(b, device=xyz.device)
    for i in range(num_samples):
        chosen[:, i] = farthest
        centre = xyz[rows, farthest].unsqueeze(1)  # [B, 1, 3]
        dist = (xyz - centre).square().sum(-1)
        torch.minimum(nearest, dist, out=nearest)
        farthest = nearest.argmax(-1)
    return chosen


def gather_points(values: Float[Tensor, "B N C"], index: Int[Tensor, "B ..."]
                  ) -> Float[Tensor, "B ... C"]:
    """``values[b, index[b, ...]]`` for every batch item: ``[B, ..., C]`` for an index of
    shape ``[B, ...]``."""
    b, n, c = values.shape
    offset = (torch.arange(b, device=index.device) * n).view(b, *([1] * (index.dim() - 1)))
    flat = (index + offset).reshape(-1)
    return values.reshape(b * n, c).index_select(0, flat).view(*index.shape, c)


class KNN(NamedTuple):
    """Nearest neighbours of each query, nearest first."""

    dists: Float[Tensor, "B M K"]
    """Euclidean distances to the neighbours."""
    idx: Int[Tensor, "B M K"]
    """Their indices into the points."""


def knn_search(query: Float[Tensor, "B M 3"], points: Float[Tensor, "B N 3"], k: int) -> KNN:
    """The ``k`` nearest of ``points`` to each query, nearest first (a query that is one of
    the points finds itself); a k-d tree for CPU tensors, else ``knn_search_torch``."""
    idx = knn(query, points, k)
    return KNN(dists=_distances(query, points, idx), idx=idx)


def knn(query: Float[Tensor, "B M 3"], points: Float[Tensor, "B N 3"], k: int
        ) -> Int[Tensor, "B M K"]:
    """Indices of the ``k`` nearest of ``points`` to each query, nearest first."""
    _check_count(k, points.shape[1], "neighbours")
    if query.device.type != "cpu" or not CPU_FAST_PATHS:
        return _knn_torch(query, points, k)
    from scipy.spatial import cKDTree

    pairs = zip(points.detach().numpy(), query.detach().numpy(), strict=True)
    idx = np.stack([cKDTree(p).query(q, k)[1].reshape(len(q), k) for p, q in pairs])
    return torch.from_numpy(idx.astype(np.int64, copy=False))


def knn_search_torch(query: Float[Tensor, "B M 3"], points: Float[Tensor, "B N 3"], k: int
                     ) -> KNN:
    """``knn_search`` by brute force in torch (any device), over chunks of queries of at
    most ``KNN_CHUNK_ELEMENTS`` pairwise distances.

    Each chunk is centred on its queries' mean before the distances are computed, so that
    the matrix-product form of ``cdist`` loses no precision to the scene's offset from the
    origin; the returned distances are then recomputed from the differences.
    """
    _check_count(k, points.shape[1], "neighbours")
    idx = _knn_torch(query, points, k)
    return KNN(dists=_distances(query, points, idx), idx=idx)


def _knn_torch(query: Tensor, points: Tensor, k: int) -> Tensor:
    b, m, _ = query.shape
    n = points.shape[1]
    query, points = query.detach(), points.detach()
    rows = max(1, KNN_CHUNK_ELEMENTS // max(1, b * n))
    parts = []
    for start in range(0, m, rows):
        chunk = query[:, start:start + rows]
        centre = chunk.mean(dim=1, keepdim=True)
        dist = torch.cdist(chunk - centre, points - centre)
        parts.append(dist.topk(k, dim=-1, largest=False, sorted=True).indices)
    return torch.cat(parts, dim=1) if len(parts) > 1 else parts[0]


def _distances(query: Tensor, points: Tensor, idx: Tensor) -> Tensor:
    """``|points[idx] - query|``, differentiable in both."""
    return (gather_points(points, idx) - query.unsqueeze(2)).norm(dim=-1)


def _check_count(count: int, n: int, what: str) -> None:
    if not 1 <= count <= n:
        raise ValueError(f"cannot take {count} {what} of {n} points")


def interpolate(query: Float[Tensor, "B M 3"], xyz: Float[Tensor, "B N 3"],
                values: Float[Tensor, "B N C"], k: int = 3, eps: float = 1e-8
                ) -> Float[Tensor, "B M C"]:
    """Inverse-distance weighted mean of the values at each query's ``k`` (3) nearest
    points (PointNet++'s feature propagation); fewer when there are fewer points. A query
    on a point takes that point's value (up to ``eps``)."""
    k = min(k, xyz.shape[1])
    near = knn_search(query, xyz, k)
    weight = 1.0 / (near.dists + eps)
    weight = weight / weight.sum(dim=-1, keepdim=True)
    return (gather_points(values, near.idx) * weight.unsqueeze(-1)).sum(dim=2)
