"""RouteNet and PoseNet keep the given ends; untrained, they interpolate."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.inbetween.frames import slerp
from humanise.inbetween.network import InbetweenConfig, InbetweenNet, Request

SMALL = InbetweenConfig(hidden=32, layers=1, route_latent=4, pose_latent=4, scene_width=8,
                        local_width=8)


def request(rng, frames: int = 20) -> Request:
    def rotations(batch):
        return axis_angle_to_matrix(torch.as_tensor(0.4 * rng.normal(size=(batch, 22, 3)),
                                                    dtype=torch.float32))
    return Request(start_pelvis=torch.tensor([[0.0, 0.0, 0.95], [0.0, 0.0, 0.5]]),
                   start_rotations=rotations(2),
                   end_pelvis=torch.tensor([[2.0, 1.0, 0.95], [-1.0, 0.5, 0.9]]),
                   end_heading=torch.tensor([1.0, -2.5]), end_rotations=rotations(2),
                   grid=torch.as_tensor(rng.random((2, 5, 32, 32)), dtype=torch.float32),
                   grid_centre=torch.tensor([[1.0, 0.5], [-0.5, 0.25]]), frames=frames)


def test_the_untrained_nets_give_the_straight_line_the_even_turn_and_the_slerp(rng):
    net = InbetweenNet(SMALL)
    req = request(rng)
    with torch.no_grad():
        pelvis, yaw, rotations = net.decode(req, *net.codes(2, torch.Generator().manual_seed(0)))
    share = torch.linspace(0, 1, req.frames)
    line = req.start_pelvis[:, None] + share[None, :, None] * (req.end_pelvis
                                                               - req.start_pelvis)[:, None]
    assert torch.allclose(pelvis, line, atol=1e-6)
    assert torch.allclose(yaw, share[None] * req.end_heading[:, None], atol=1e-6)
    between = slerp(req.start_rotations[:, None].expand(-1, req.frames, -1, -1, -1),
                    req.end_rotations[:, None].expand(-1, req.frames, -1, -1, -1),
                    share[None, :, None].expand(2, -1, 22))
    assert torch.allclose(rotations, between, atol=1e-5)


def test_trained_or_not_the_first_and_last_frames_are_the_given_bodies(rng):
    torch.manual_seed(0)
    net = InbetweenNet(SMALL)
    for seq in (net.route_net, net.pose_net):  # as if trained: residuals far from zero
        torch.nn.init.normal_(seq.out.weight, std=0.5)
    req = request(rng)
    with torch.no_grad():
        pelvis, yaw, rotations = net.decode(req, *net.codes(2, torch.Generator().manual_seed(1)))
    middle = pelvis[:, req.frames // 2]
    assert (middle - (req.start_pelvis + req.end_pelvis) / 2).norm(dim=-1).min() > 0.01
    assert torch.allclose(pelvis[:, 0], req.start_pelvis, atol=1e-6)
    assert torch.allclose(pelvis[:, -1], req.end_pelvis, atol=1e-5)
    assert torch.allclose(yaw[:, 0], torch.zeros(2), atol=1e-6)
    assert torch.allclose(yaw[:, -1], req.end_heading, atol=1e-5)
    assert torch.allclose(rotations[:, 0], req.start_rotations, atol=1e-5)
    assert torch.allclose(rotations[:, -1], req.end_rotations, atol=1e-5)


def test_codes_are_seeded_and_the_mean_codes_are_zero():
    net = InbetweenNet(SMALL)
    a = net.codes(3, torch.Generator().manual_seed(5))
    b = net.codes(3, torch.Generator().manual_seed(5))
    assert all(torch.equal(x, y) for x, y in zip(a, b, strict=True))
    assert all(float(x.abs().sum()) == 0.0 for x in net.codes(3))
    assert [x.shape[1] for x in a] == [SMALL.route_latent, SMALL.pose_latent]


@pytest.mark.parametrize("frames", [2, 45])
def test_any_length_decodes(rng, frames):
    net = InbetweenNet(SMALL)
    with torch.no_grad():
        pelvis, _, rotations = net.decode(request(rng, frames), *net.codes(2))
    assert pelvis.shape == (2, frames, 3) and rotations.shape == (2, frames, 22, 3, 3)
    assert np.isfinite(rotations.numpy()).all()
