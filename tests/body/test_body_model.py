"""Facts every body backend must satisfy (anny, and SMPL-X on a synthetic model file)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy.spatial import cKDTree

from humanise import body
from humanise.geometry.rotations import axis_angle_to_matrix


def random_pose(batch: int, seed: int, scale: float = 0.4):
    g = torch.Generator().manual_seed(seed)
    trans = torch.randn(batch, 3, generator=g)
    orient = torch.randn(batch, 3, generator=g) * scale
    pose = torch.randn(batch, 21, 3, generator=g) * scale
    return trans, orient, pose


def test_protocol_and_skeleton(any_model):
    assert isinstance(any_model, body.BodyModel)
    assert any_model.joint_names == body.JOINT_NAMES and len(body.JOINT_NAMES) == 22
    assert any_model.parents[0] == -1
    assert all(0 <= p < j for j, p in enumerate(any_model.parents) if j > 0)
    assert any_model.faces.max() < any_model.num_vertices
    assert len(any_model.marker_vertex_ids) == len(set(any_model.marker_vertex_ids.tolist()))


def test_shapes_and_float32(any_model):
    trans, orient, pose = random_pose(3, 0)
    for lod, count in (("full", any_model.num_vertices), ("proxy", any_model.num_proxy_vertices),
                       ("markers", 0)):
        out = any_model.forward(trans, orient, pose, lod=lod)
        assert out.vertices.shape == (3, count, 3) and out.lod == lod
        assert out.joints.shape == (3, 22, 3)
        assert out.markers.shape == (3, len(any_model.marker_vertex_ids), 3)
        assert out.joints.dtype == torch.float32


def test_rest_pose_is_upright_and_joints_inside_the_mesh_box(any_model):
    zeros = torch.zeros(1, 3)
    out = any_model.forward(zeros, zeros, torch.zeros(1, 21, 3))
    vertices, joints = out.vertices[0], out.joints[0]
    low, high = vertices.min(0).values, vertices.max(0).values
    assert ((joints >= low) & (joints <= high)).all()
    names = body.JOINT_NAMES
    z = {n: joints[names.index(n), 2].item() for n in ("head", "pelvis", "left_ankle")}
    assert z["head"] > z["pelvis"] > z["left_ankle"]
    # left is +x, and the toes point forward (-y)
    assert joints[names.index("left_hip"), 0] > joints[names.index("right_hip"), 0]
    assert joints[names.index("left_foot"), 1] < joints[names.index("left_ankle"), 1]
    torch.testing.assert_close(joints, any_model.rest_joints()[0], atol=1e-5, rtol=0)


def test_joints_inside_the_mesh_box_in_random_poses(any_model):
    out = any_model.forward(*random_pose(16, 1, scale=0.6))
    low, high = out.vertices.min(1).values, out.vertices.max(1).values
    assert ((out.joints >= low[:, None] - 1e-6) & (out.joints <= high[:, None] + 1e-6)).all()


def test_quarter_turn_about_z_rotates_about_the_pelvis_exactly(any_model):
    _, _, pose = random_pose(1, 2)
    zeros = torch.zeros(1, 3)
    turn = torch.tensor([[0.0, 0.0, math.pi / 2]])
    base = any_model.forward(zeros, zeros, pose)
    turned = any_model.forward(zeros, turn, pose)
    pelvis = any_model.rest_joints()[0, 0]
    R = axis_angle_to_matrix(turn)[0]
    for field in ("vertices", "joints", "markers"):
        expected = (getattr(base, field)[0] - pelvis) @ R.T + pelvis
        torch.testing.assert_close(getattr(turned, field)[0], expected, atol=2e-5, rtol=0)


def test_trans_translates_exactly(any_model):
    _, orient, pose = random_pose(2, 3)
    shift = torch.tensor([[1.5, -2.0, 0.25], [0.0, 3.0, -1.0]])
    base = any_model.forward(torch.zeros(2, 3), orient, pose, lod="proxy")
    moved = any_model.forward(shift, orient, pose, lod="proxy")
    for field in ("vertices", "joints", "markers"):
        torch.testing.assert_close(getattr(moved, field),
                                   getattr(base, field) + shift[:, None], atol=2e-5, rtol=0)
    torch.testing.assert_close(moved.joints[:, 0], any_model.rest_joints()[:, 0] + shift,
                               atol=2e-5, rtol=0)


@pytest.mark.parametrize("lod", ["full", "proxy", "markers"])
def test_gradients_flow_to_every_input(any_model, lod):
    trans, orient, pose = random_pose(2, 4)
    betas = any_model.default_betas(2) + 0.05
    inputs = [t.clone().requires_grad_(True) for t in (trans, orient, pose, betas)]
    out = any_model.forward(*inputs, lod=lod)
    loss = out.joints.square().sum() + out.markers.square().sum() + out.vertices.square().sum()
    loss.backward()
    for tensor in inputs:
        assert tensor.grad is not None and torch.isfinite(tensor.grad).all()
        assert tensor.grad.abs().sum() > 0


def test_batch_of_one_equals_batch_of_eight(any_model):
    trans, orient, pose = random_pose(8, 5)
    betas = any_model.default_betas(8) + torch.linspace(-0.2, 0.2, 8)[:, None]
    batched = any_model.forward(trans, orient, pose, betas)
    for i in (0, 3, 7):
        single = any_model.forward(trans[i:i + 1], orient[i:i + 1], pose[i:i + 1],
                                   betas[i:i + 1])
        for field in ("vertices", "joints", "markers"):
            torch.testing.assert_close(getattr(single, field)[0], getattr(batched, field)[i],
                                       atol=1e-5, rtol=0)


def test_markers_and_joints_agree_across_levels_of_detail(any_model):
    args = random_pose(4, 6)
    full = any_model.forward(*args, lod="full")
    markers = any_model.forward(*args, lod="markers")
    proxy = any_model.forward(*args, lod="proxy")
    torch.testing.assert_close(full.vertices[:, any_model.marker_vertex_ids], full.markers,
                               atol=1e-5, rtol=0)
    for other in (markers, proxy):
        torch.testing.assert_close(other.joints, full.joints, atol=1e-5, rtol=0)
        torch.testing.assert_close(other.markers, full.markers, atol=1e-5, rtol=0)


def test_shared_shape_equals_repeated_shape(any_model):
    args = random_pose(4, 7)
    betas = any_model.default_betas(1) + 0.1
    shared = any_model.forward(*args, betas=betas)
    repeated = any_model.forward(*args, betas=betas.expand(4, -1).clone())
    torch.testing.assert_close(shared.vertices, repeated.vertices, atol=1e-5, rtol=0)


def test_markers_spread_over_the_whole_body(any_model):
    zeros = torch.zeros(1, 3)
    out = any_model.forward(zeros, zeros, torch.zeros(1, 21, 3))
    markers, vertices = out.markers[0].numpy(), out.vertices[0].numpy()
    # every vertex of the body is near some marker: no region is left out
    nearest, _ = cKDTree(markers).query(vertices)
    height = vertices[:, 2].max() - vertices[:, 2].min()
    assert nearest.max() < 0.25 * height
    assert np.ptp(markers[:, 2]) > 0.8 * height
