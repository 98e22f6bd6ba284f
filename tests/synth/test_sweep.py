"""The bounding-sphere sweep: exactly the brute-force collision test, on random clips."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from humanise.synth.align import FloorMap
from humanise.synth.sweep import SweepTree, place, place_pairs


def _clip(rng: np.random.Generator, frames: int, samples: int) -> np.ndarray:
    """A body-sized cloud of samples drifting and wobbling along a path."""
    body = rng.normal(scale=[0.15, 0.1, 0.4], size=(samples, 3)) + [0.0, 0.0, 0.9]
    path = np.cumsum(rng.normal(scale=0.03, size=(frames, 3)) * [1.0, 1.0, 0.1], axis=0)
    wobble = rng.normal(scale=0.02, size=(frames, samples, 3))
    return (body[None] + path[:, None] + wobble).astype(np.float32)


def _brute_force(axes, samples, radius, points, rot, shift, depth):
    tree = cKDTree(points)
    placed = place(axes[:, samples], rot, shift)  # [C, T, S, 3]
    dist, _ = tree.query(placed.reshape(-1, 3), k=1)
    gap = radius[samples] - dist.reshape(placed.shape[:-1])
    return (gap > depth).any(axis=(1, 2))


@pytest.mark.parametrize("seed", range(6))
def test_collides_equals_the_brute_force_test(seed):
    rng = np.random.default_rng(seed)
    frames, count = int(rng.integers(20, 70)), int(rng.integers(10, 40))
    axes = _clip(rng, frames, count)
    radius = rng.uniform(0.03, 0.12, size=count)
    samples = np.sort(rng.choice(count, size=count - 3, replace=False))
    sweep = SweepTree.build(axes, samples, radius)
    # furniture-like clusters around where the clip goes, some of it close to the body
    centres = axes.reshape(-1, 3)[rng.integers(0, frames * count, size=8)]
    centres += rng.normal(size=(8, 3)) * [0.5, 0.5, 0.1]
    points = (centres[:, None] + rng.normal(scale=0.1, size=(8, 300, 3))).reshape(-1, 3)
    placements = 200
    rot = Rotation.from_euler("z", rng.uniform(-0.3, 0.3, (placements, 1))).as_matrix()
    shift = rng.normal(scale=[0.4, 0.4, 0.0], size=(placements, 3))
    depth = 0.05
    expected = _brute_force(axes, samples, radius, points, rot, shift, depth)
    got = sweep.collides(axes, cKDTree(points), rot, shift, depth)
    np.testing.assert_array_equal(got, expected)
    assert 0 < expected.sum() < placements  # both outcomes occur


def test_a_far_away_scene_is_cleared_with_few_queries():
    rng = np.random.default_rng(1)
    axes = _clip(rng, 90, 40)
    radius = np.full(40, 0.08)
    sweep = SweepTree.build(axes, np.arange(40), radius)
    points = rng.uniform(-1, 1, size=(500, 3)) + [30.0, 0.0, 0.0]
    stats: dict[str, float] = {}
    hit = sweep.collides(axes, cKDTree(points), np.eye(3)[None], np.zeros((1, 3)), 0.05, stats)
    assert not hit[0]
    assert stats["queries"] <= 3  # the whole clip's sphere clears it: 1 of 3,600 checks


def test_place_and_place_pairs_give_the_same_bits():
    rng = np.random.default_rng(2)
    points = rng.normal(size=(50, 3)).astype(np.float32)
    rot = Rotation.random(4, random_state=3).as_matrix()
    shift = rng.normal(size=(4, 3))
    together = place(points, rot, shift)  # [4, 50, 3]
    one_by_one = place_pairs(np.tile(points, (4, 1)), np.repeat(rot, 50, axis=0),
                             np.repeat(shift, 50, axis=0)).reshape(4, 50, 3)
    np.testing.assert_array_equal(together, one_by_one)
    np.testing.assert_allclose(together[1], points @ rot[1].T + shift[1], atol=1e-5)


def test_floor_map_holds_each_cells_median_height():
    rng = np.random.default_rng(4)
    points = np.column_stack([rng.uniform(0, 1, 2000), rng.uniform(0, 1, 2000),
                              rng.normal(0, 0.01, 2000)])
    floor = FloorMap.from_points(points, cell=0.25)
    cells = np.floor((points[:, :2] - floor.origin) / 0.25).astype(int)
    for i, j in {tuple(c) for c in cells[:40]}:
        inside = (cells == [i, j]).all(axis=1)
        assert floor.heights[i, j] == pytest.approx(np.median(points[inside, 2]), abs=1e-12)
    assert np.isnan(floor.at(np.array([[5.0, 5.0], [-3.0, 0.5]]))).all()  # off the map
