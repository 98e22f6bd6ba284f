"""Rotations (axis-angle, matrices, 6D) and rigid transforms.

Rotation conversions are torch functions (batched over any leading dims, differentiable);
rigid transforms are homogeneous 4x4 float64 numpy arrays named by frames,
``T_world_body`` mapping body coordinates into the world frame.
"""

from humanise.geometry.rotations import (
    axis_angle_to_matrix,
    axis_angle_to_rotation_6d,
    matrix_to_axis_angle,
    matrix_to_quaternion,
    matrix_to_rotation_6d,
    quaternion_to_matrix,
    rotation_6d_to_axis_angle,
    rotation_6d_to_matrix,
)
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
    "axis_angle_to_matrix",
    "axis_angle_to_rotation_6d",
    "compose",
    "invert_transform",
    "make_transform",
    "matrix_to_axis_angle",
    "matrix_to_quaternion",
    "matrix_to_rotation_6d",
    "quaternion_to_matrix",
    "rotation_6d_to_axis_angle",
    "rotation_6d_to_matrix",
    "rotation_about_z",
    "transform_from_yaw",
]
