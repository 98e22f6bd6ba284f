"""Rigid transforms as homogeneous 4x4 float64 numpy arrays, named by frames.

``T_a_b`` maps coordinates in frame ``b`` into frame ``a``; so ``T_a_c = T_a_b @ T_b_c``.
"""

from __future__ import annotations

import numpy as np
from jaxtyping import Float


def make_transform(
    rotation: Float[np.ndarray, "*B 3 3"] | None = None,
    translation: Float[np.ndarray, "*B 3"] | None = None,
) -> Float[np.ndarray, "*B 4 4"]:
    """Homogeneous transform ``[R | t]``; a missing part is the identity / zero."""
    rotation = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
    translation = (
        np.zeros(rotation.shape[:-2] + (3,)) if translation is None
        else np.asarray(translation, dtype=np.float64)
    )
    batch = np.broadcast_shapes(rotation.shape[:-2], translation.shape[:-1])
    transform = np.zeros(batch + (4, 4))
    transform[..., :3, :3] = rotation
    transform[..., :3, 3] = translation
    transform[..., 3, 3] = 1.0
    return transform


def invert_transform(transform: Float[np.ndarray, "*B 4 4"]) -> Float[np.ndarray, "*B 4 4"]:
    """Exact inverse of a rigid transform: ``[R^T | -R^T t]``."""
    rotation_t = np.swapaxes(transform[..., :3, :3], -1, -2)
    return make_transform(rotation_t, -np.einsum("...ij,...j->...i", rotation_t,
                                                 transform[..., :3, 3]))


def compose(*transforms: Float[np.ndarray, "*B 4 4"]) -> Float[np.ndarray, "*B 4 4"]:
    """``compose(T_a_b, T_b_c, ...)`` is ``T_a_b @ T_b_c @ ...``."""
    result = transforms[0]
    for transform in transforms[1:]:
        result = result @ transform
    return result


def apply_transform(
    transform: Float[np.ndarray, "4 4"], points: Float[np.ndarray, "*N 3"]
) -> Float[np.ndarray, "*N 3"]:
    """Map points ``[..., 3]`` by one rigid transform."""
    points = np.asarray(points, dtype=np.float64)
    return points @ transform[:3, :3].T + transform[:3, 3]


def rotation_about_z(yaw: float | Float[np.ndarray, "*B"]) -> Float[np.ndarray, "*B 3 3"]:
    """Rotation by ``yaw`` radians about +z (counter-clockwise seen from above)."""
    yaw = np.asarray(yaw, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    zero, one = np.zeros_like(yaw), np.ones_like(yaw)
    return np.stack([c, -s, zero, s, c, zero, zero, zero, one], axis=-1).reshape(
        yaw.shape + (3, 3)
    )


def transform_from_yaw(
    yaw: float | Float[np.ndarray, "*B"], translation: Float[np.ndarray, "*B 3"]
) -> Float[np.ndarray, "*B 4 4"]:
    """The rigid transform ``[Rz(yaw) | t]`` used to place motions in scenes."""
    return make_transform(rotation_about_z(yaw), translation)
