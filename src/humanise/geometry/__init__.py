"""Rotations (axis-angle, matrices, 6D), rigid transforms and point sampling.

Rigid transforms are homogeneous 4x4 float64 numpy arrays named by frames, ``T_world_body``
mapping body coordinates into the world frame (``humanise.geometry.transforms``). Rotation
conversions are torch functions, batched and differentiable, in
``humanise.geometry.rotations`` (not imported here, so that numpy-only users do not load torch).
"""

from humanise.geometry.transforms import (
    apply_transform,
    compose,
    invert_transform,
    make_transform,
    rotation_about_z,
    transform_from_yaw,
)

__all__ = [
    "apply_transform",
    "compose",
    "invert_transform",
    "make_transform",
    "rotation_about_z",
    "transform_from_yaw",
]
