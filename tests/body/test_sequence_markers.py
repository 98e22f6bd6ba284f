"""``SequenceMarkers``: the per-clip markers-and-joints forward equals ``BodyModel.forward``
(lod="markers") on the flattened batch, values and gradients, for anny and the generic path."""

from __future__ import annotations

import pytest
import torch

from humanise.body.markers import SequenceMarkers, SequenceRig
from humanise.geometry.rotations import axis_angle_to_matrix

ATOL = 1e-5  # metres


def _poses(batch: int, frames: int, seed: int, scale: float = 0.6):
    g = torch.Generator().manual_seed(seed)
    trans = torch.randn(batch, frames, 3, generator=g)
    orient = 2.0 * torch.randn(batch, frames, 3, generator=g)
    pose = scale * torch.randn(batch, frames, 21, 3, generator=g)
    return trans, orient, pose


def _reference(model, trans, orient, pose, betas):
    """``model.forward`` on the flattened batch, each clip's betas repeated over its frames."""
    batch, frames = trans.shape[:2]
    flat_betas = None if betas is None else betas.expand(batch, -1).repeat_interleave(frames, 0)
    out = model.forward(trans.reshape(-1, 3), orient.reshape(-1, 3), pose.reshape(-1, 21, 3),
                        flat_betas, lod="markers")
    return (out.markers.reshape(batch, frames, -1, 3),
            out.joints.reshape(batch, frames, 22, 3))


def _random_betas(model, batch: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.rand(batch, model.num_betas, generator=g)


@pytest.fixture(scope="module")
def sequence_markers(anny_model) -> SequenceMarkers:
    return SequenceMarkers(anny_model)


def test_uses_the_exact_anny_path(sequence_markers):
    assert sequence_markers.exact_anny


@pytest.mark.parametrize(("batch", "frames"), [(3, 7), (1, 5), (4, 1), (1, 1)])
def test_equals_the_reference_for_different_shapes_per_clip(
        anny_model, sequence_markers, batch, frames):
    trans, orient, pose = _poses(batch, frames, seed=batch * 10 + frames)
    betas = _random_betas(anny_model, batch, seed=frames)
    rig = sequence_markers.prepare(betas)
    rotations = axis_angle_to_matrix(torch.cat([orient[:, :, None], pose], 2))
    markers, joints = sequence_markers(rig, trans, rotations)
    ref_markers, ref_joints = _reference(anny_model, trans, orient, pose, betas)
    assert markers.shape == (batch, frames, len(anny_model.marker_vertex_ids), 3)
    assert joints.shape == (batch, frames, 22, 3)
    assert markers.dtype == anny_model.dtype
    torch.testing.assert_close(markers, ref_markers, atol=ATOL, rtol=0)
    torch.testing.assert_close(joints, ref_joints, atol=ATOL, rtol=0)
    # the axis-angle convenience is the same computation
    again, _ = sequence_markers.from_axis_angle(rig, trans, orient, pose)
    torch.testing.assert_close(again, markers, atol=0, rtol=0)


def test_extreme_shapes_each_clip_its_own(anny_model, sequence_markers):
    # corners of the phenotype box, so a mix-up between clips could not go unnoticed
    betas = torch.stack([torch.zeros(anny_model.num_betas), torch.ones(anny_model.num_betas),
                         anny_model.default_betas(1)[0]])
    trans, orient, pose = _poses(3, 4, seed=5)
    markers, joints = sequence_markers.from_axis_angle(
        sequence_markers.prepare(betas), trans, orient, pose)
    ref_markers, ref_joints = _reference(anny_model, trans, orient, pose, betas)
    torch.testing.assert_close(markers, ref_markers, atol=ATOL, rtol=0)
    torch.testing.assert_close(joints, ref_joints, atol=ATOL, rtol=0)
    heights = joints[:, 0, 15, 2] - joints[:, 0, 0, 2]  # head above pelvis differs per clip
    assert len(set(heights.round(decimals=3).tolist())) == 3


def test_default_shape_shared_by_every_clip(anny_model, sequence_markers):
    trans, orient, pose = _poses(3, 4, seed=2)
    shared = sequence_markers.prepare()  # one clip of the default shape, broadcast
    assert shared.batch_size == 1
    markers, joints = sequence_markers.from_axis_angle(shared, trans, orient, pose)
    ref_markers, ref_joints = _reference(anny_model, trans, orient, pose, None)
    torch.testing.assert_close(markers, ref_markers, atol=ATOL, rtol=0)
    torch.testing.assert_close(joints, ref_joints, atol=ATOL, rtol=0)
    explicit, _ = sequence_markers.from_axis_angle(
        sequence_markers.prepare(anny_model.default_betas(3)), trans, orient, pose)
    torch.testing.assert_close(explicit, markers, atol=ATOL, rtol=0)


def test_rest_pose_joints_are_the_rest_joints(anny_model, sequence_markers):
    betas = _random_betas(anny_model, 2, seed=3)
    rotations = torch.eye(3).expand(2, 1, 22, 3, 3)
    _, joints = sequence_markers(sequence_markers.prepare(betas), torch.zeros(2, 1, 3),
                                 rotations)
    torch.testing.assert_close(joints[:, 0], anny_model.rest_joints(betas), atol=ATOL, rtol=0)


def test_gradients_agree_with_the_reference(anny_model, sequence_markers):
    batch, frames = 2, 3
    trans, orient, pose = _poses(batch, frames, seed=7)
    betas = _random_betas(anny_model, batch, seed=8)
    g = torch.Generator().manual_seed(9)
    weight_m = torch.randn(batch, frames, len(anny_model.marker_vertex_ids), 3, generator=g)
    weight_j = torch.randn(batch, frames, 22, 3, generator=g)

    def grads(fn):
        inputs = [t.clone().requires_grad_() for t in (trans, orient, pose, betas)]
        markers, joints = fn(*inputs)
        loss = (markers * weight_m).sum() + (joints * weight_j).sum()
        return torch.autograd.grad(loss, inputs)

    ours = grads(lambda t, o, p, b: sequence_markers.from_axis_angle(
        sequence_markers.prepare(b), t, o, p))
    ref = grads(lambda t, o, p, b: _reference(anny_model, t, o, p, b))
    for name, mine, theirs in zip(("trans", "global_orient", "body_pose", "betas"), ours, ref,
                                  strict=True):
        scale = theirs.abs().max().item()
        assert scale > 0, name
        error = (mine - theirs).abs().max().item()
        assert error <= 2e-5 * max(scale, 1.0), f"{name}: gradients differ by {error}"


def test_rotation_matrix_gradient_matches_finite_differences(anny_model, sequence_markers):
    # markers and joints are linear in each single matrix entry (every joint appears once on
    # a chain), so central differences are exact up to rounding
    trans, orient, pose = _poses(1, 2, seed=11)
    rig = sequence_markers.prepare(_random_betas(anny_model, 1, seed=12))
    rotations = axis_angle_to_matrix(torch.cat([orient[:, :, None], pose], 2)).requires_grad_()
    g = torch.Generator().manual_seed(13)
    weight_m = torch.randn(1, 2, len(anny_model.marker_vertex_ids), 3, generator=g)
    weight_j = torch.randn(1, 2, 22, 3, generator=g)

    def loss(rot):
        markers, joints = sequence_markers(rig, trans, rot)
        return (markers * weight_m).sum() + (joints * weight_j).sum()

    (grad,) = torch.autograd.grad(loss(rotations), rotations)
    eps = 0.05
    with torch.no_grad():
        for frame, joint, i, j in [(0, 0, 0, 1), (1, 0, 2, 2), (0, 4, 1, 0), (1, 9, 0, 2),
                                   (0, 13, 2, 1), (1, 18, 1, 1), (0, 20, 0, 0), (1, 10, 2, 0)]:
            step = torch.zeros_like(rotations)
            step[0, frame, joint, i, j] = eps
            numeric = (loss(rotations + step) - loss(rotations - step)) / (2 * eps)
            assert abs(numeric.item() - grad[0, frame, joint, i, j].item()) < 2e-3, (joint, i, j)
    # a toe rotation moves neither markers nor joints (the toes carry no markers)
    assert grad[0, :, 10].abs().max() == 0


def test_shape_errors(anny_model, sequence_markers):
    rig = sequence_markers.prepare(_random_betas(anny_model, 2, seed=0))
    eye = torch.eye(3).expand(2, 4, 22, 3, 3)
    with pytest.raises(ValueError, match="rotations"):
        sequence_markers(rig, torch.zeros(2, 4, 3), eye[:, :, :21])
    with pytest.raises(ValueError, match="trans"):
        sequence_markers(rig, torch.zeros(8, 3), eye)
    with pytest.raises(ValueError, match="clips"):
        sequence_markers(rig, torch.zeros(3, 4, 3), torch.eye(3).expand(3, 4, 22, 3, 3))
    with pytest.raises(ValueError, match="betas"):
        sequence_markers.prepare(torch.zeros(2, anny_model.num_betas + 1))


def test_generic_path_for_other_backends(smplx_fixture_model):
    model = smplx_fixture_model
    sequence = SequenceMarkers(model)
    assert not sequence.exact_anny
    batch, frames = 2, 3
    trans, orient, pose = _poses(batch, frames, seed=21, scale=0.4)
    g = torch.Generator().manual_seed(22)
    betas = torch.randn(batch, model.num_betas, generator=g)
    rig = sequence.prepare(betas)
    assert isinstance(rig, SequenceRig) and rig.skin is None
    trans.requires_grad_()
    markers, joints = sequence.from_axis_angle(rig, trans, orient, pose)
    ref_markers, ref_joints = _reference(model, trans, orient, pose, betas)
    torch.testing.assert_close(markers, ref_markers, atol=ATOL, rtol=0)
    torch.testing.assert_close(joints, ref_joints, atol=ATOL, rtol=0)
    (grad,) = torch.autograd.grad(markers.sum(), trans)
    torch.testing.assert_close(grad, torch.full_like(grad, float(markers.shape[2])))
