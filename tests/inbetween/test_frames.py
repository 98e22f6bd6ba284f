"""The in-betweening's start frame, its interpolation and its ends, in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.inbetween.crops import to_start_frame, to_world
from humanise.inbetween.frames import heading, rotation_z, slerp, split_root, window, wrap


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.0, 3.0])
def test_a_body_turned_about_z_heads_its_minus_y_that_way(yaw):
    # the body faces -y; turned by yaw it faces (sin yaw, -cos yaw): heading yaw - pi/2
    got = heading(rotation_z(torch.tensor(yaw)))
    assert float(wrap(got - (yaw - math.pi / 2))) == pytest.approx(0.0, abs=1e-6)


def test_split_root_takes_the_heading_out_and_keeps_the_tilt():
    tilt = axis_angle_to_matrix(torch.tensor([0.2, 0.0, 0.0]))  # lean about x
    yaw, rest = split_root(rotation_z(torch.tensor(1.1)) @ tilt)
    assert float(heading(rest)) == pytest.approx(0.0, abs=1e-5)  # what is left faces +x
    assert torch.allclose(rotation_z(yaw) @ rest, rotation_z(torch.tensor(1.1)) @ tilt,
                          atol=1e-6)


def test_slerp_ends_at_its_ends_and_halves_an_angle():
    first = torch.eye(3)
    last = axis_angle_to_matrix(torch.tensor([0.0, 0.0, 1.2]))
    assert torch.allclose(slerp(first, last, torch.tensor(0.0)), first, atol=1e-6)
    assert torch.allclose(slerp(first, last, torch.tensor(1.0)), last, atol=1e-6)
    half = slerp(first, last, torch.tensor(0.5))
    assert torch.allclose(half, axis_angle_to_matrix(torch.tensor([0.0, 0.0, 0.6])), atol=1e-6)


def test_the_window_vanishes_at_both_ends_only():
    w = window(9)
    assert float(w[0]) == 0.0 and float(w[-1]) == pytest.approx(0.0, abs=1e-6)
    assert (w[1:-1] > 0).all() and float(w[4]) == pytest.approx(1.0)


def test_the_start_frame_is_under_the_start_pelvis_facing_x_and_goes_back(rng):
    frames = 7
    pelvis = torch.as_tensor(rng.normal(size=(2, frames, 3)), dtype=torch.float32)
    rotations = axis_angle_to_matrix(torch.as_tensor(rng.normal(size=(2, frames, 22, 3)),
                                                     dtype=torch.float32))
    floor = torch.tensor([0.0, -0.3])
    truth = to_start_frame(pelvis, rotations, floor, torch.zeros(2, 22, 3))
    assert torch.allclose(truth.pelvis[:, 0, :2], torch.zeros(2, 2), atol=1e-6)
    assert torch.allclose(truth.pelvis[:, 0, 2], pelvis[:, 0, 2] - floor, atol=1e-6)
    assert torch.allclose(truth.heading[:, 0], torch.zeros(2), atol=1e-5)
    # the root's rotation left once its heading is out faces +x
    assert torch.allclose(heading(truth.rotations[:, :, 0]), torch.zeros(2, frames),
                          atol=1e-4)
    back_pelvis, back_rotations = to_world(truth.pelvis, truth.heading, truth.rotations,
                                           truth.origin, truth.yaw)
    assert torch.allclose(back_pelvis, pelvis, atol=1e-5)
    assert torch.allclose(back_rotations, rotations, atol=1e-5)
    # distances and turns do not change in the start frame
    steps = np.linalg.norm(np.diff(pelvis.numpy(), axis=1), axis=-1)
    assert np.allclose(np.linalg.norm(np.diff(truth.pelvis.numpy(), axis=1), axis=-1), steps,
                       atol=1e-5)


@pytest.mark.parametrize("lean", [0.0, 0.8, math.pi / 2, 2.0])
def test_the_heading_holds_while_the_body_leans_back_to_lying(lean):
    # leaning back about its left-right axis (lying down on the back) does not turn it,
    # though its -y axis ends pointing up
    standing = rotation_z(torch.tensor(0.6))
    leaned = standing @ axis_angle_to_matrix(torch.tensor([lean, 0.0, 0.0]))
    assert float(wrap(heading(leaned) - heading(standing))) == pytest.approx(0.0, abs=1e-5)
