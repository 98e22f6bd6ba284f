"""Rotation conversions: closed-form cases and property tests (round trips, orthonormality)."""

from __future__ import annotations

import math

import numpy as np
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from humanise.geometry import rotations as rot

finite = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
vectors = st.tuples(finite, finite, finite)


def axis_angle_from(direction: tuple[float, float, float], angle: float) -> torch.Tensor:
    v = torch.tensor(direction, dtype=torch.float64)
    if v.norm() < 1e-3:
        v = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    return v / v.norm() * angle


@settings(max_examples=200, deadline=None)
@given(vectors, st.floats(min_value=0.0, max_value=math.pi - 1e-3))
def test_axis_angle_round_trip(direction, angle):
    aa = axis_angle_from(direction, angle)
    back = rot.matrix_to_axis_angle(rot.axis_angle_to_matrix(aa))
    torch.testing.assert_close(back, aa, atol=1e-7, rtol=0)


@settings(max_examples=200, deadline=None)
@given(vectors, st.floats(min_value=0.0, max_value=3 * math.pi))
def test_matrices_are_rotations_and_match_scipy(direction, angle):
    aa = axis_angle_from(direction, angle)
    matrix = rot.axis_angle_to_matrix(aa)
    torch.testing.assert_close(matrix @ matrix.T, torch.eye(3, dtype=torch.float64), atol=1e-12,
                               rtol=0)
    assert abs(torch.linalg.det(matrix).item() - 1.0) < 1e-12
    expected = Rotation.from_rotvec(aa.numpy()).as_matrix()
    np.testing.assert_allclose(matrix.numpy(), expected, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.tuples(finite, finite, finite, finite))
def test_quaternion_matrix_round_trip_covers_every_branch(q):
    quat = torch.tensor(q, dtype=torch.float64)
    if quat.norm() < 1e-3:
        quat = torch.tensor([1.0, 0.0, 0.0, 0.0], dtype=torch.float64)
    quat = quat / quat.norm()
    quat = quat if quat[0] >= 0 else -quat
    back = rot.matrix_to_quaternion(rot.quaternion_to_matrix(quat))
    # q and -q are one rotation; the sign is fixed by w >= 0 except when w == 0
    error = min((back - quat).abs().max().item(), (back + quat).abs().max().item())
    assert error < 1e-9
    assert back[0] >= 0


@settings(max_examples=200, deadline=None)
@given(vectors, st.floats(min_value=0.0, max_value=math.pi))
def test_6d_round_trip(direction, angle):
    matrix = rot.axis_angle_to_matrix(axis_angle_from(direction, angle))
    back = rot.rotation_6d_to_matrix(rot.matrix_to_rotation_6d(matrix))
    torch.testing.assert_close(back, matrix, atol=1e-12, rtol=0)


def test_6d_decoding_of_any_vector_is_orthonormal():
    raw = torch.randn(1000, 6, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    matrix = rot.rotation_6d_to_matrix(raw)
    eye = torch.eye(3, dtype=torch.float64).expand(1000, 3, 3)
    torch.testing.assert_close(matrix.transpose(-1, -2) @ matrix, eye, atol=1e-12, rtol=0)
    torch.testing.assert_close(torch.linalg.det(matrix), torch.ones(1000, dtype=torch.float64))
    # the first column keeps the direction of the first half
    torch.testing.assert_close(matrix[..., 0], torch.nn.functional.normalize(raw[:, :3], dim=-1))


def test_closed_form_quarter_turn_about_z():
    matrix = rot.axis_angle_to_matrix(torch.tensor([0.0, 0.0, math.pi / 2], dtype=torch.float64))
    expected = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
                            dtype=torch.float64)
    torch.testing.assert_close(matrix, expected, atol=1e-15, rtol=0)
    x_axis = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)
    torch.testing.assert_close(matrix @ x_axis, torch.tensor([0.0, 1.0, 0.0],
                                                             dtype=torch.float64), atol=1e-15,
                               rtol=0)


def test_half_turns_are_stable():
    for axis in torch.eye(3, dtype=torch.float64):
        aa = axis * math.pi
        back = rot.matrix_to_axis_angle(rot.axis_angle_to_matrix(aa))
        # +pi and -pi about an axis are the same rotation
        torch.testing.assert_close(rot.axis_angle_to_matrix(back), rot.axis_angle_to_matrix(aa),
                                   atol=1e-12, rtol=0)
        assert abs(back.norm().item() - math.pi) < 1e-9


def test_gradients_are_finite_at_the_identity():
    aa = torch.zeros(3, dtype=torch.float64, requires_grad=True)
    rot.axis_angle_to_matrix(aa).sum().backward()
    assert torch.isfinite(aa.grad).all()
    # d(R)/d(aa) at 0 is the cross-product generator: d R[1,0] / d aa_z = 1
    aa.grad = None
    rot.axis_angle_to_matrix(aa)[1, 0].backward()
    torch.testing.assert_close(aa.grad, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))
    m = torch.eye(3, dtype=torch.float64, requires_grad=True)
    rot.matrix_to_axis_angle(m).sum().backward()
    assert torch.isfinite(m.grad).all()


def test_batched_shapes():
    aa = torch.randn(4, 5, 3)
    assert rot.axis_angle_to_matrix(aa).shape == (4, 5, 3, 3)
    assert rot.axis_angle_to_rotation_6d(aa).shape == (4, 5, 6)
    torch.testing.assert_close(rot.rotation_6d_to_axis_angle(rot.axis_angle_to_rotation_6d(aa)),
                               rot.matrix_to_axis_angle(rot.axis_angle_to_matrix(aa)))
