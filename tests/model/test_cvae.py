"""The cVAE's modules at tiny sizes: shapes, representations, losses, time codes and
over-fitting one batch."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.model.config import LossConfig
from humanise.model.losses import cvae_loss, kl_divergence, masked_l1
from humanise.model.motion_vae import MotionDecoder, time_codes
from humanise.model.network import HumaniseCVAE, SceneInput, Start
from humanise.model.representation import MotionRepresentation
from humanise.train import presets

TEXT_WIDTH = 12
LOSS_INPUTS = ("motion", "mask", "betas", "target_id", "target_centre")


def tiny(**fields):
    return dataclasses.replace(presets.get("tiny").model, **fields)


def random_inputs(config, batch=3, frames=10, seed=0):
    g = torch.Generator().manual_seed(seed)
    points = config.scene.num_points
    scene = SceneInput(xyz=torch.rand(batch, points, 3, generator=g) * 4 - 2,
                       features=torch.rand(batch, points, 4, generator=g),
                       instance=torch.randint(0, 5, (batch, points), generator=g))
    words = torch.randn(batch, 6, TEXT_WIDTH, generator=g)
    word_mask = torch.ones(batch, 6, dtype=torch.bool)
    word_mask[0, 4:] = False
    rep = MotionRepresentation(config.motion.representation)
    rotations = axis_angle_to_matrix(0.3 * torch.randn(batch, frames, 22, 3, generator=g))
    motion = rep.encode(torch.randn(batch, frames, 3, generator=g), rotations)
    mask = torch.ones(batch, frames, dtype=torch.bool)
    mask[1, frames // 2:] = False
    return dict(scene=scene, words=words, word_mask=word_mask,
                betas=torch.full((batch, 6), 0.5), motion=motion, mask=mask,
                target_id=torch.tensor([1, 2, 3][:batch]),
                target_centre=torch.randn(batch, 3, generator=g))


ROT6D_MOTION = dataclasses.replace(presets.get("tiny").model.motion, representation="rot6d")


@pytest.mark.parametrize("fields", [{}, {"grounded": True}, {"fusion": "concat"},
                                    {"motion": ROT6D_MOTION},
                                    {"grounded": True, "start_state": True}])
def test_shapes_through_the_network(fields):
    config = tiny(**fields)
    model = HumaniseCVAE(config, TEXT_WIDTH)
    inputs = random_inputs(config)
    out = model(**inputs)
    batch, frames, dim = inputs["motion"].shape
    assert out.motion.shape == (batch, frames, dim) == (3, 10, model.representation.dim)
    assert out.mu.shape == out.log_var.shape == (batch, config.latent)
    cond = out.condition
    tokens = config.scene.num_tokens
    assert cond.token_xyz.shape == (batch, tokens, 3)
    assert cond.target_centre.shape == (batch, 3)
    assert cond.action_logits.shape == (batch, len(config.actions))
    if config.fusion == "concat":
        assert cond.attention is None
    else:
        torch.testing.assert_close(cond.attention.sum(-1), torch.ones(batch))
    if config.grounded:
        assert cond.grounding_logits.shape == (batch, tokens)
        assert out.region_centre.shape == (batch, 3)
    else:
        assert cond.grounding_logits is None and out.region_centre is None


def test_heads_switch_off_and_one_action_has_no_action_head():
    model = HumaniseCVAE(tiny(target_head=False, action_head=False), TEXT_WIDTH)
    assert model.target_head is None and model.action_head is None
    assert HumaniseCVAE(tiny(actions=("sit",)), TEXT_WIDTH).action_head is None


@pytest.mark.parametrize("frames", [30, 120])
def test_the_decoder_generates_any_length(frames):
    config = tiny()
    model = HumaniseCVAE(config, TEXT_WIDTH).eval()
    inputs = random_inputs(config)
    sampled = model.sample(inputs["scene"], inputs["words"], inputs["word_mask"],
                           inputs["betas"], frames)
    assert sampled.motion.shape == (3, frames, model.representation.dim)
    assert torch.isfinite(sampled.motion).all() and sampled.region is None


def test_rows_without_a_start_decode_as_if_none_were_given():
    config = tiny(grounded=True, start_state=True)
    model = HumaniseCVAE(config, TEXT_WIDTH).eval()
    with torch.no_grad():
        model.no_start.normal_(generator=torch.Generator().manual_seed(1))
    inputs = random_inputs(config)
    condition = model.condition(inputs["scene"], inputs["words"], inputs["word_mask"],
                                inputs["betas"])
    first = inputs["motion"][:, 0]

    def sample(start):
        return model.sample_condition(condition, inputs["scene"], 12,
                                      torch.Generator().manual_seed(0), start=start).motion

    without = sample(None)
    torch.testing.assert_close(sample(Start(first, torch.zeros(3, dtype=torch.bool))),
                               without)
    some = sample(Start(first, torch.tensor([True, False, True])))
    torch.testing.assert_close(some[1], without[1])
    assert not torch.allclose(some[0], without[0], atol=1e-4)


@pytest.mark.parametrize("dropout", [0.0, 0.5, 1.0])
def test_training_gives_the_first_frame_to_all_but_the_dropout_share(dropout):
    model = HumaniseCVAE(tiny(start_state=True, start_dropout=dropout), TEXT_WIDTH)
    motion = torch.randn(2000, 4, model.representation.dim)
    torch.manual_seed(0)
    start = model.train()._training_start(motion)
    torch.testing.assert_close(start.frame, motion[:, 0])
    assert abs(start.given.float().mean().item() - (1 - dropout)) < 0.04
    assert not model.eval()._training_start(motion).given.any()  # validation: none
    assert HumaniseCVAE(tiny(), TEXT_WIDTH)._training_start(motion) is None


def test_time_codes_mark_the_last_frame_the_same_for_any_length():
    short, long = time_codes(30, 16)[0], time_codes(120, 16)[0]
    torch.testing.assert_close(short[-1, 8:], long[-1, 8:])  # the phase half
    torch.testing.assert_close(short[:, :8], long[:30, :8])  # the frame-index half
    assert not torch.allclose(short[-1, :8], long[-1, :8])


def test_a_padded_clip_gets_the_codes_of_its_own_length():
    # a 30-frame clip padded to 120 in a batch: the codes a 30-frame generation gets
    padded = time_codes(120, 16, lengths=torch.tensor([30, 120]))
    torch.testing.assert_close(padded[0, :30], time_codes(30, 16)[0])
    torch.testing.assert_close(padded[1], time_codes(120, 16)[0])
    torch.testing.assert_close(padded[0, 30:, 8:], padded[0, 29:30, 8:].expand(90, -1))


def test_padding_does_not_change_the_decoded_clip():
    # with length codes the real frames of a padded row are what the row alone decodes
    decoder = MotionDecoder(5, 16, 2, 1, 32, 0.0).eval()
    memory = torch.randn(2, 3, 16, generator=torch.Generator().manual_seed(0))
    together = decoder(memory, 50, clip_lengths=torch.tensor([20, 50]))
    alone = decoder(memory[:1], 20, clip_lengths=torch.tensor([20]))
    torch.testing.assert_close(together[:1, :20], alone, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(decoder(memory[:1], 20), alone, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("kind", ["paper", "rot6d"])
def test_representations_round_trip(kind):
    rep = MotionRepresentation(kind)
    g = torch.Generator().manual_seed(1)
    rotations = axis_angle_to_matrix(0.8 * torch.randn(2, 5, 22, 3, generator=g))
    pelvis = torch.randn(2, 5, 3, generator=g)
    x = rep.encode(pelvis, rotations)
    assert x.shape == (2, 5, {"paper": 3 + 6 + 63, "rot6d": 3 + 6 * 22}[kind])
    back_pelvis, back = rep.decode(x)
    torch.testing.assert_close(back_pelvis, pelvis)
    torch.testing.assert_close(back, rotations, atol=1e-5, rtol=0)


def test_masked_l1_ignores_padded_frames():
    a = torch.zeros(2, 4, 3)
    b = torch.ones(2, 4, 3)
    b[1, 2:] = 100.0  # padding of clip 1
    mask = torch.tensor([[True] * 4, [True, True, False, False]])
    assert masked_l1(a, b, mask).item() == pytest.approx(1.0)
    b[0, 0] = 7.0  # one frame of clip 0 off by 7 in every channel
    assert masked_l1(a, b, mask).item() == pytest.approx((5 * 1 + 7) / 6)


def test_kl_divergence_closed_form():
    zero = torch.zeros(4, 8)
    assert kl_divergence(zero, zero).item() == pytest.approx(0.0)
    # KL(N(1, 1) || N(0, 1)) = 0.5 per dimension; KL(N(0, e^2) || N(0, 1)) = (e^2 - 3) / 2
    assert kl_divergence(torch.ones(4, 8), zero).item() == pytest.approx(0.5)
    assert kl_divergence(zero, torch.full((4, 8), 2.0)).item() == pytest.approx(
        0.5 * (np.e**2 - 3))


def test_the_loss_is_the_weighted_sum_of_its_terms():
    config = tiny(grounded=True)
    model = HumaniseCVAE(config, TEXT_WIDTH)
    inputs = random_inputs(config)
    out = model(**inputs)
    weights = LossConfig(translation=2.0, orientation=0.0, pose=3.0, kl=0.5, target=0.25,
                         action=0.125, grounding=1.5)

    def markers(betas, trans, rotations):  # any differentiable function of the pose
        return trans[:, :, None] + rotations[:, :, :3, :, 0]

    terms = cvae_loss(model, out, rest_pelvis=torch.zeros(3, 3),
                      action=torch.tensor([0, 1, 3]), weights=weights, markers=markers,
                      **{k: inputs[k] for k in LOSS_INPUTS})
    assert set(terms) == {"loss", "translation", "orientation", "pose", "kl", "markers",
                          "target", "action", "grounding"}
    expected = sum(getattr(weights, k) * v for k, v in terms.items() if k != "loss")
    torch.testing.assert_close(terms["loss"], expected)
    by_hand = ((out.condition.target_centre - inputs["target_centre"]) ** 2).mean()
    torch.testing.assert_close(terms["target"], by_hand)
    rep = model.representation
    pelvis_l1 = (out.motion[..., :3] - inputs["motion"][..., :3]).abs().mean(-1)
    mask = inputs["mask"]
    torch.testing.assert_close(terms["translation"], pelvis_l1[mask].mean())
    assert rep.slices.pose.stop == rep.dim


def test_target_tokens_are_the_tokens_on_the_target_or_the_nearest():
    config = tiny(grounded=True)
    model = HumaniseCVAE(config, TEXT_WIDTH)
    inputs = random_inputs(config)
    cond = model(**inputs).condition
    cond.token_instance[0] = 0
    cond.token_instance[0, :2] = 1  # two tokens on target 1 of clip 0
    cond.token_instance[1] = 0  # no token on target 2 of clip 1
    weights = model.target_tokens(cond, inputs["target_id"], inputs["target_centre"])
    assert weights[0, :2].tolist() == [0.5, 0.5] and weights[0, 2:].sum() == 0
    nearest = (cond.token_xyz[1] - inputs["target_centre"][1]).norm(dim=-1).argmin()
    assert weights[1, nearest] == 1.0 and weights[1].sum() == 1.0
    torch.testing.assert_close(
        model.true_region(cond, inputs["target_id"], inputs["target_centre"])[0],
        cond.token_xyz[0, :2].mean(0))


def test_over_fits_one_batch():
    torch.manual_seed(0)
    config = tiny()
    model = HumaniseCVAE(config, TEXT_WIDTH)
    inputs = random_inputs(config, batch=2, frames=8)
    optimizer = torch.optim.Adam(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(150):
        out = model(**inputs)
        terms = cvae_loss(model, out, rest_pelvis=torch.zeros(2, 3),
                          action=torch.tensor([0, 1]), weights=LossConfig(), markers=None,
                          **{k: inputs[k] for k in LOSS_INPUTS})
        optimizer.zero_grad()
        terms["loss"].backward()
        optimizer.step()
        losses.append(terms["loss"].item())
    assert losses[-1] < 0.3 * losses[0]


def test_the_grounded_encoder_sees_the_motion_relative_to_the_target_region():
    """z then holds where the body is relative to the target (the paper model's z holds
    where it is in the room), so a sample from the prior ends near the target."""
    config = tiny(grounded=True)
    model = HumaniseCVAE(config, TEXT_WIDTH).eval()
    inputs = random_inputs(config)
    seen = []
    model.motion_encoder.register_forward_hook(lambda m, args, out: seen.append(args[0]))
    out = model(**inputs, sample_posterior=False)
    region = out.region_centre
    expected = inputs["motion"].clone()
    expected[..., :2] -= region[:, None, :2]
    torch.testing.assert_close(seen[0], expected)
    # the decoder adds the region back: shifting the region shifts the pelvis x, y only
    z = torch.zeros(3, config.latent)
    shift = torch.tensor([0.7, -0.4, 0.0])
    a = model.decoder(model.memory(z, out.condition, inputs["scene"], region), 5)
    b = model.decode(z, out.condition, inputs["scene"], region, 5)
    torch.testing.assert_close(b[..., :2], a[..., :2] + region[:, None, :2])
    torch.testing.assert_close(b[..., 2:], a[..., 2:])
    assert not torch.allclose(model.decode(z, out.condition, inputs["scene"], region + shift, 5),
                              b)
