"""Bounding spheres over a clip's capsule samples and frames, for exact collision pruning.

The collision rule (``align.collision_depth``) asks, for every frame and capsule axis sample
of a placed clip, whether the nearest scene point lies within ``radius - collision_depth``
of the sample. A placement moves the clip rigidly, so a set of samples over a span of
frames stays, in every placement, inside a sphere whose radius is known in advance (it is
measured once, in the clip's own frame). When the scene point nearest the sphere's centre
is at least ``sphere radius + largest capsule radius - collision_depth`` away, no sample of
the set can collide on any of those frames. Otherwise the set is split, its frames or its
samples, whichever spreads more, and each half is tested, down to one frame of a few
samples, which gets the exact test. A stretch of walk across open floor is cleared with a
handful of queries instead of one per frame and sample.

The hierarchy is the product of two binary trees: halving frame spans, and a bisection of
the samples by where they sit on the body. ``SweepTree.collides`` walks it breadth first
for a batch of placements at once: one k-d tree query per level for all of them.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.spatial import cKDTree

BUCKET = 6  # samples in a leaf of the sample tree (they get the exact test together)
MARGIN = 1e-4  # metres: covers float32 rounding of the placed centres


def place(points: np.ndarray, rot: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Points ``[..., 3]`` under per-placement rotations ``[C, 3, 3]`` and shifts ``[C, 3]``,
    ``[C, ..., 3]``, in float32. Elementwise, so a point's result does not depend on what
    else is placed with it (the pruned and exhaustive checks see the same numbers)."""
    flat = points.reshape(-1, 3).astype(np.float32)
    rot = rot.astype(np.float32)[:, None]
    shift = shift.astype(np.float32)[:, None]
    x, y, z = flat[None, :, 0], flat[None, :, 1], flat[None, :, 2]
    out = np.stack([rot[..., i, 0] * x + rot[..., i, 1] * y + rot[..., i, 2] * z + shift[..., i]
                    for i in range(3)], axis=-1)
    return out.reshape((len(rot),) + points.shape)


def place_pairs(points: np.ndarray, rot: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Point ``k`` ``[N, 3]`` under placement ``k`` (``[N, 3, 3]``, ``[N, 3]``): ``[N, 3]``,
    with the same arithmetic as ``place``."""
    p = points.astype(np.float32)
    rot, shift = rot.astype(np.float32), shift.astype(np.float32)
    return np.stack([rot[:, i, 0] * p[:, 0] + rot[:, i, 1] * p[:, 1] + rot[:, i, 2] * p[:, 2]
                     + shift[:, i] for i in range(3)], axis=-1)


def _time_tree(count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Frame spans halved down to single frames: start, stop, left, right (-1: a leaf)."""
    start, stop, left, right = [0], [count], [-1], [-1]
    node = 0
    while node < len(start):
        a, b = start[node], stop[node]
        if b - a > 1:
            mid = (a + b) // 2
            left[node], right[node] = len(start), len(start) + 1
            start += [a, mid]
            stop += [mid, b]
            left += [-1, -1]
            right += [-1, -1]
        node += 1
    return np.array(start), np.array(stop), np.array(left), np.array(right)


def _sample_tree(where: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples bisected at the median of their widest axis, down to ``BUCKET``: membership
    ``[N, S]`` bool, left, right."""
    members, left, right = [np.arange(len(where))], [-1], [-1]
    node = 0
    while node < len(members):
        ids = members[node]
        if len(ids) > BUCKET:
            axis = int(np.ptp(where[ids], axis=0).argmax())
            order = ids[np.argsort(where[ids, axis], kind="stable")]
            half = len(order) // 2
            left[node], right[node] = len(members), len(members) + 1
            members += [order[:half], order[half:]]
            left += [-1, -1]
            right += [-1, -1]
        node += 1
    mask = np.zeros((len(members), len(where)), dtype=bool)
    for node, ids in enumerate(members):
        mask[node, ids] = True
    return mask, np.array(left), np.array(right)


@dataclasses.dataclass(frozen=True)
class SweepTree:
    """Spheres over (frame span, sample set) pairs of one clip, in the clip's frame."""

    samples: np.ndarray  # [S] the capsule sample ids it covers
    radius: np.ndarray  # [S] their capsule radii
    t_start: np.ndarray  # [NT]
    t_left: np.ndarray  # [NT] (-1: one frame)
    t_right: np.ndarray
    s_members: np.ndarray  # [NS, S] bool
    s_left: np.ndarray  # [NS] (-1: a bucket)
    s_right: np.ndarray
    center: np.ndarray  # [NT, NS, 3]
    reach: np.ndarray  # [NT, NS] how far from the centre any of the set's capsules gets
    split_time: np.ndarray  # [NT, NS] bool: halve the frames (else the samples)
    bucket_offset: np.ndarray  # [T, S] each sample's distance from its bucket's centre

    @classmethod
    def build(cls, axes: np.ndarray, samples: np.ndarray, radius: np.ndarray) -> SweepTree:
        """``axes`` ``[T, S, 3]``: the clip's axis samples ``samples`` (in its own frame)."""
        axes = axes[:, samples].astype(np.float64)
        start, stop, t_left, t_right = _time_tree(len(axes))
        on_body = (axes - axes.mean(axis=1, keepdims=True)).mean(axis=0)
        s_members, s_left, s_right = _sample_tree(on_body)
        # per frame span and sample: the centre of its path and how far it gets from it
        mid = np.empty((len(start), len(samples), 3))
        moves = np.empty((len(start), len(samples)))
        for node, (a, b) in enumerate(zip(start, stop, strict=True)):
            span = axes[a:b]
            mid[node] = 0.5 * (span.min(axis=0) + span.max(axis=0))
            moves[node] = np.linalg.norm(span - mid[node][None], axis=-1).max(axis=0)
        rows, cols = np.nonzero(s_members)  # (set, sample) pairs, grouped by set
        firsts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
        counts = np.diff(np.r_[firsts, len(rows)])
        center = np.add.reduceat(mid[:, cols], firsts, axis=1) / counts[None, :, None]
        offset = np.linalg.norm(mid[:, cols] - center[:, rows], axis=-1)  # [NT, pairs]
        # the farthest any capsule of the set reaches from the centre over the span
        reach = np.maximum.reduceat(offset + moves[:, cols] + radius[samples][cols], firsts,
                                    axis=1)
        over_time = np.maximum.reduceat(moves[:, cols], firsts, axis=1)
        over_body = np.maximum.reduceat(offset, firsts, axis=1)
        split_time = (t_left[:, None] >= 0) & ((s_left[None] < 0) | (over_time >= over_body))
        frame_nodes = np.flatnonzero(t_left < 0)[np.argsort(start[t_left < 0])]
        in_bucket = s_left[rows] < 0  # each sample lies in exactly one bucket
        bucket_offset = np.empty((len(axes), len(samples)))
        bucket_offset[:, cols[in_bucket]] = offset[frame_nodes][:, in_bucket]
        return cls(samples=samples, radius=radius[samples], t_start=start, t_left=t_left,
                   t_right=t_right, s_members=s_members, s_left=s_left, s_right=s_right,
                   center=center, reach=reach, split_time=split_time,
                   bucket_offset=bucket_offset)

    def collides(self, axes: np.ndarray, tree: cKDTree, rot: np.ndarray, shift: np.ndarray,
                 depth: float, stats: dict[str, float] | None = None) -> np.ndarray:
        """Per placement (``rot [C,3,3]``, ``shift [C,3]``): does a scene point in ``tree``
        lie more than ``depth`` inside a capsule on some frame? Exactly
        ``align.collision_depth(...) > depth`` over all frames of ``axes [T, S_all, 3]``
        (float32, the clip's frame) and this tree's samples."""
        hit = np.zeros(len(rot), dtype=bool)
        cand = np.arange(len(rot))
        ti = np.zeros(len(rot), dtype=np.int64)
        sj = np.zeros(len(rot), dtype=np.int64)
        lower = np.full(len(rot), -np.inf)  # a lower bound on the centre's scene distance
        while len(cand):
            need = self.reach[ti, sj] - depth + MARGIN
            # a node is clear when even a scene point at its centre would not be deep
            # enough, or when its parent's distance already proves it
            live = (need > 0.0) & (lower < need)
            cand, ti, sj, need = cand[live], ti[live], sj[live], need[live]
            if not len(cand):
                break
            centers = place_pairs(self.center[ti, sj], rot[cand], shift[cand])
            dist = np.empty(len(cand))
            # nodes of like size together: a tight bound makes a query cheaper
            scale = np.minimum(np.floor(np.log2(need / 0.02)), 5).clip(0)
            for level in np.unique(scale):
                group = scale == level
                dist[group] = _query(tree, centers[group], float(need[group].max()), stats)
            near = dist < need
            cand, ti, sj, dist = cand[near], ti[near], sj[near], dist[near]
            leaf = (self.t_left[ti] < 0) & (self.s_left[sj] < 0)
            if leaf.any():
                hit |= self._exact(axes, tree, rot, shift, cand[leaf], ti[leaf], sj[leaf],
                                   dist[leaf], depth, stats)
            keep = ~leaf & ~hit[cand]
            cand, ti, sj, dist = cand[keep], ti[keep], sj[keep], dist[keep]
            by_time = self.split_time[ti, sj]
            child_t = np.concatenate([np.where(by_time, self.t_left[ti], ti),
                                      np.where(by_time, self.t_right[ti], ti)])
            child_s = np.concatenate([np.where(by_time, sj, self.s_left[sj]),
                                      np.where(by_time, sj, self.s_right[sj])])
            moved = np.linalg.norm(self.center[child_t, child_s]
                                   - np.tile(self.center[ti, sj], (2, 1)), axis=-1)
            lower = np.tile(dist, 2) - moved
            cand, ti, sj = np.tile(cand, 2), child_t, child_s
        return hit

    def _exact(self, axes: np.ndarray, tree: cKDTree, rot: np.ndarray, shift: np.ndarray,
               cand: np.ndarray, ti: np.ndarray, sj: np.ndarray, centre_dist: np.ndarray,
               depth: float, stats: dict[str, float] | None) -> np.ndarray:
        """The exhaustive check's own test on single-frame buckets, for the samples the
        bucket centre's distance does not already clear."""
        rows, cols = np.nonzero(self.s_members[sj])
        frame = self.t_start[ti[rows]]
        lower = centre_dist[rows] - self.bucket_offset[frame, cols]
        unclear = self.radius[cols] - lower + MARGIN > depth
        rows, cols, frame = rows[unclear], cols[unclear], frame[unclear]
        which = cand[rows]
        points = place_pairs(axes[frame, self.samples[cols]], rot[which], shift[which])
        dist = _query(tree, points, float(self.radius.max()) + 1e-6, stats)
        hit = np.zeros(len(rot), dtype=bool)
        hit[which[self.radius[cols] - dist > depth]] = True
        return hit


def _query(tree: cKDTree, points: np.ndarray, bound: float,
           stats: dict[str, float] | None) -> np.ndarray:
    """Nearest scene distance per point (inf beyond ``bound``), timed into ``stats``."""
    start = time.perf_counter()
    dist, _ = tree.query(points, k=1, distance_upper_bound=bound)
    if stats is not None:
        stats["tree_s"] = stats.get("tree_s", 0.0) + time.perf_counter() - start
        stats["queries"] = stats.get("queries", 0) + len(points)
    return dist
