"""Oriented boxes and fronts fitted to point sets whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.scene.boxes import estimate_front, fit_box, front_from_yaw


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, 1.5])
def test_box_of_a_rotated_cuboid(rng, yaw):
    local = rng.uniform(-1, 1, size=(3000, 3)) * [1.0, 0.4, 0.25]
    c, s = np.cos(yaw), np.sin(yaw)
    points = local @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T + [2.0, -1.0, 0.5]
    center, size, fitted = fit_box(points)
    np.testing.assert_allclose(center, [2.0, -1.0, 0.5], atol=0.02)
    np.testing.assert_allclose(size, [2.0, 0.8, 0.5], atol=0.02)
    assert abs(np.sin(fitted - yaw)) < 0.01  # the same axis, up to a half turn


def test_box_of_a_wall_whose_points_are_collinear_in_plan(rng):
    along = rng.uniform(0, 4, 500)
    points = np.column_stack([along * 0.6, along * 0.8, rng.uniform(0, 2.5, 500)])
    center, size, yaw = fit_box(points)
    assert size[0] == pytest.approx(np.ptp(along), abs=1e-6) and size[1] < 1e-6
    assert abs(np.sin(yaw - np.arctan2(0.8, 0.6))) < 1e-6


def test_front_of_a_chair_is_away_from_its_back(rng):
    seat = np.column_stack([rng.uniform(-0.25, 0.25, 800), rng.uniform(-0.25, 0.25, 800),
                            np.full(800, 0.45)])
    back = np.column_stack([rng.uniform(-0.25, 0.25, 600), np.full(600, 0.24),
                            rng.uniform(0.45, 0.9, 600)])
    for turn in (0.0, 0.7, 2.5):
        c, s = np.cos(turn), np.sin(turn)
        rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        points = np.concatenate([seat, back]) @ rot.T
        center, size, yaw = fit_box(points)
        new_yaw, front = estimate_front(points, center, size, yaw)
        expected = rot @ np.array([0.0, -1.0, 0.0])  # the back is at local +y
        assert front @ expected > 0.99
        np.testing.assert_allclose(front_from_yaw(new_yaw), front, atol=1e-9)
