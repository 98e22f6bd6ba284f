"""Rigid transforms: inverse, composition and application, checked as properties."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from humanise.geometry import transforms as tf
from humanise.geometry.sampling import farthest_point_sampling

coord = st.floats(min_value=-10, max_value=10, allow_nan=False)
angles = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)


def random_transform(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return tf.make_transform(Rotation.random(random_state=seed).as_matrix(), rng.normal(size=3))


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_inverse_is_exact(seed):
    T = random_transform(seed)
    np.testing.assert_allclose(tf.compose(T, tf.invert_transform(T)), np.eye(4), atol=1e-12)
    np.testing.assert_allclose(tf.compose(tf.invert_transform(T), T), np.eye(4), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(0, 2**31 - 1))
def test_composition_applies_right_to_left(seed_a, seed_b):
    T_a_b, T_b_c = random_transform(seed_a), random_transform(seed_b)
    points = np.random.default_rng(seed_a ^ seed_b).normal(size=(20, 3))
    np.testing.assert_allclose(
        tf.apply_transform(tf.compose(T_a_b, T_b_c), points),
        tf.apply_transform(T_a_b, tf.apply_transform(T_b_c, points)), atol=1e-10)


@settings(max_examples=100, deadline=None)
@given(angles, coord, coord, coord)
def test_yaw_transform_preserves_height_and_distances(yaw, x, y, z):
    T = tf.transform_from_yaw(yaw, np.array([x, y, z]))
    points = np.random.default_rng(0).normal(size=(10, 3))
    moved = tf.apply_transform(T, points)
    np.testing.assert_allclose(moved[:, 2], points[:, 2] + z, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(moved[1:] - moved[:-1], axis=1),
                               np.linalg.norm(points[1:] - points[:-1], axis=1), atol=1e-9)


def test_rotation_about_z_closed_form():
    R = tf.rotation_about_z(math.pi / 2)
    np.testing.assert_allclose(R @ np.array([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)
    batch = tf.rotation_about_z(np.array([0.0, math.pi]))
    np.testing.assert_allclose(batch[1] @ np.array([1.0, 2.0, 3.0]), [-1.0, -2.0, 3.0],
                               atol=1e-12)


def test_farthest_point_sampling_against_a_naive_loop(rng):
    points = rng.normal(size=(300, 3))
    chosen = farthest_point_sampling(points, 25, start_index=7)
    naive = [7]
    for _ in range(24):
        d = np.min(np.linalg.norm(points[:, None] - points[naive][None], axis=2), axis=1)
        naive.append(int(np.argmax(d)))
    assert chosen.tolist() == naive
    assert len(set(chosen.tolist())) == 25
