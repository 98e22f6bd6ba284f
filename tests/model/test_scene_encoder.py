"""The scene encoders, their point ops and the scene point sampling, against naive oracles
and the invariants the model relies on."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from humanise.errors import UserError
from humanise.model.config import SceneEncoderConfig
from humanise.model.scene_encoder import SceneTokens, build_scene_encoder, ops
from humanise.model.scene_encoder.point_transformer import (
    PointTransformerBlock,
    PointTransformerLayer,
)
from humanise.model.scene_encoder.segmentation import NUM_CLASSES, SegmentationHead
from humanise.model.scene_points import feature_count, sample_scene_points
from humanise.scene.types import Scene
from humanise.train import presets

KINDS = ("point_transformer", "pointnet2")
TINY = presets.get("tiny").model.scene
# first stage downsamples, widths not multiples of 8, a stage without blocks, no colour
CUSTOM = SceneEncoderConfig(num_points=96, blocks=(0, 2), planes=(12, 20), strides=(2, 4),
                            neighbours=(4, 6), use_color=False)


@pytest.fixture(autouse=True)
def _seeded_single_thread():
    """Seeded, on one thread: on a shared 2-core machine, OpenMP's threads make small ops
    (training-mode BatchNorm) up to 500 times slower when the other core is busy."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    yield
    torch.set_num_threads(threads)


def room_points(rng: np.random.Generator, batch: int, n: int, channels: int):
    """Points spread like a room (metres, floor at 0) and features in [0, 1]."""
    xyz = rng.uniform([0.0, 0.0, 0.0], [5.0, 4.0, 2.5], size=(batch, n, 3))
    feats = rng.uniform(size=(batch, n, channels))
    return (torch.as_tensor(xyz, dtype=torch.float32),
            torch.as_tensor(feats, dtype=torch.float32))


def calibrated(encoder: torch.nn.Module, xyz: torch.Tensor, feats: torch.Tensor):
    """The encoder in eval mode with BatchNorm statistics of these points (as after
    training), so that its features are O(1) rather than the tiny ones of a fresh init."""
    for module in encoder.modules():
        if isinstance(module, torch.nn.BatchNorm1d):
            module.momentum = None  # a cumulative average: one batch sets the statistics
    with torch.no_grad():
        encoder.train()(xyz, feats)
    return encoder.eval()


# --------------------------------------------------------------------------------------
# ops against naive numpy


def naive_fps(points: np.ndarray, s: int) -> np.ndarray:
    chosen = [0]
    nearest = np.full(len(points), np.inf)
    for _ in range(s - 1):
        nearest = np.minimum(nearest, ((points - points[chosen[-1]]) ** 2).sum(1))
        chosen.append(int(np.argmax(nearest)))
    return np.array(chosen)


@pytest.mark.parametrize("fps", [ops.farthest_point_sample, ops.farthest_point_sample_torch])
def test_farthest_point_sampling_matches_a_naive_loop(rng, fps):
    xyz = rng.normal(size=(3, 300, 3)).astype(np.float32)
    got = fps(torch.as_tensor(xyz), 60)
    assert got.shape == (3, 60) and got.dtype == torch.int64
    for b in range(3):
        np.testing.assert_array_equal(got[b].numpy(), naive_fps(xyz[b].astype(np.float64), 60))
    assert len(set(got[0].tolist())) == 60 and (got[:, 0] == 0).all()


def naive_knn(query: np.ndarray, points: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    dist = np.sqrt(((query[:, None] - points[None]) ** 2).sum(-1))
    idx = np.argsort(dist, axis=1, kind="stable")[:, :k]
    return np.take_along_axis(dist, idx, 1), idx


@pytest.mark.parametrize("search", [ops.knn_search, ops.knn_search_torch])
def test_knn_matches_brute_force_in_numpy(rng, monkeypatch, search):
    monkeypatch.setattr(ops, "KNN_CHUNK_ELEMENTS", 2 * 257 * 10)  # several chunks
    points = rng.uniform(-3, 3, size=(2, 257, 3)).astype(np.float32) + [100.0, -50.0, 0.0]
    query = rng.uniform(-3, 3, size=(2, 71, 3)).astype(np.float32) + [100.0, -50.0, 0.0]
    got = search(torch.as_tensor(query), torch.as_tensor(points), 9)
    assert got.idx.shape == got.dists.shape == (2, 71, 9)
    for b in range(2):
        dist, idx = naive_knn(query[b].astype(np.float64), points[b].astype(np.float64), 9)
        np.testing.assert_array_equal(got.idx[b].numpy(), idx)
        np.testing.assert_allclose(got.dists[b].numpy(), dist, rtol=1e-5, atol=1e-5)
    self_hit = ops.knn(torch.as_tensor(points), torch.as_tensor(points), 1)[..., 0]
    assert (self_hit == torch.arange(257)).all()  # each point finds itself first


def test_gather_points_and_interpolation(rng):
    values = torch.as_tensor(rng.normal(size=(2, 40, 5)), dtype=torch.float32)
    idx = torch.as_tensor(rng.integers(0, 40, size=(2, 7, 3)))
    got = ops.gather_points(values, idx)
    for b in range(2):
        assert torch.equal(got[b], values[b][idx[b]])
    xyz = torch.as_tensor(rng.uniform(size=(2, 40, 3)), dtype=torch.float32)
    query = torch.as_tensor(rng.uniform(size=(2, 15, 3)), dtype=torch.float32)
    interpolated = ops.interpolate(query, xyz, values)
    for b in range(2):  # inverse-distance mean of the 3 nearest
        dist, near = naive_knn(query[b].double().numpy(), xyz[b].double().numpy(), 3)
        w = 1.0 / (dist + 1e-8)
        expected = (values[b].double().numpy()[near] * (w / w.sum(1, keepdims=True))[..., None]
                    ).sum(1)
        np.testing.assert_allclose(interpolated[b].numpy(), expected, rtol=1e-4, atol=1e-5)
    on_points = ops.interpolate(xyz, xyz, values)  # at a point: its own value
    torch.testing.assert_close(on_points, values, rtol=1e-5, atol=1e-5)


# --------------------------------------------------------------------------------------
# vector attention


@pytest.mark.parametrize("train", [False, True])
def test_vector_attention_ignores_the_order_of_neighbours(rng, train):
    layer = PointTransformerLayer(16).train(train)
    xyz, x = room_points(rng, 2, 50, 16)
    idx = ops.knn(xyz, xyz, 8)
    offsets = xyz.unsqueeze(2) - ops.gather_points(xyz, idx)
    perm = torch.randperm(8)
    with torch.no_grad():
        out = layer(x, idx, offsets)
        shuffled = layer(x, idx[..., perm], offsets[:, :, perm])
    assert out.shape == (2, 50, 16)
    torch.testing.assert_close(shuffled, out, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("train", [False, True])
def test_point_transformer_block_is_equivariant_to_point_order(rng, train):
    block = PointTransformerBlock(24).train(train)
    xyz, x = room_points(rng, 1, 80, 24)
    perm = torch.randperm(80)

    def run(points, feats):
        idx = ops.knn(points, points, 8)
        return block(feats, idx, points.unsqueeze(2) - ops.gather_points(points, idx))

    with torch.no_grad():
        out, permuted = run(xyz, x), run(xyz[:, perm], x[:, perm])
    torch.testing.assert_close(permuted, out[:, perm], rtol=1e-5, atol=1e-5)
    assert not torch.allclose(out, x)  # the block did something


# --------------------------------------------------------------------------------------
# encoders


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("base", [TINY, CUSTOM], ids=["tiny", "custom"])
def test_encoder_shapes_and_token_positions(rng, kind, base):
    cfg = dataclasses.replace(base, kind=kind)
    encoder = build_scene_encoder(cfg)
    xyz, feats = room_points(rng, 2, cfg.num_points, feature_count(cfg.use_color))
    out = encoder(xyz, feats)
    assert isinstance(out, SceneTokens)
    s, d = cfg.num_tokens, cfg.width
    assert out.tokens.shape == (2, s, d) and out.xyz.shape == (2, s, 3)
    assert out.index.shape == (2, s) and out.index.dtype == torch.int64
    torch.testing.assert_close(out.xyz, ops.gather_points(xyz, out.index), rtol=0, atol=0)
    assert out.index[0].unique().numel() == s  # distinct points
    n = cfg.num_points
    sizes = []
    for stride in cfg.strides:
        n //= stride
        sizes.append(n)
    assert [lv[0].shape for lv in out.levels] == [(2, m, 3) for m in sizes]
    widths = zip(sizes, cfg.planes, strict=True)
    assert [lv[1].shape for lv in out.levels] == [(2, m, c) for m, c in widths]
    assert out.levels[-1][1] is out.tokens
    out.tokens.square().mean().backward()  # trainable end to end
    assert all(p.grad is not None for p in encoder.parameters())


@pytest.mark.parametrize("kind", KINDS)
def test_tokens_are_invariant_to_an_xy_shift(rng, kind):
    cfg = dataclasses.replace(TINY, kind=kind)
    xyz, feats = room_points(rng, 2, cfg.num_points, 4)
    encoder = calibrated(build_scene_encoder(cfg), xyz, feats)
    shift = torch.tensor([3.25, -1.5, 0.0])
    with torch.no_grad():
        out, moved = encoder(xyz, feats), encoder(xyz + shift, feats)
        recoloured = encoder(xyz, feats.flip(1))
    assert torch.equal(moved.index, out.index)
    torch.testing.assert_close(moved.xyz, out.xyz + shift)
    torch.testing.assert_close(moved.tokens, out.tokens, rtol=1e-4, atol=1e-4)
    assert out.tokens.std() > 0.1  # not trivially constant...
    assert (recoloured.tokens - out.tokens).abs().max() > 0.1  # ...and features count


@pytest.mark.parametrize("kind", KINDS)
def test_encoder_is_deterministic_and_batch_items_are_independent(rng, kind):
    cfg = dataclasses.replace(TINY, kind=kind)
    torch.manual_seed(3)
    first = build_scene_encoder(cfg).eval()
    torch.manual_seed(3)
    second = build_scene_encoder(cfg).eval()
    xyz, feats = room_points(rng, 3, cfg.num_points, 4)
    with torch.no_grad():
        a, b = first(xyz, feats), second(xyz, feats)
        alone = first(xyz[1:2], feats[1:2])  # eval mode: a batch of one
    assert torch.equal(a.tokens, b.tokens) and torch.equal(a.index, b.index)
    torch.testing.assert_close(alone.tokens[0], a.tokens[1], rtol=1e-5, atol=1e-5)
    assert torch.equal(alone.index[0], a.index[1])


@pytest.mark.parametrize("kind", KINDS)
def test_pure_torch_ops_give_the_same_tokens(rng, monkeypatch, kind):
    """The path CUDA tensors take (pure-torch FPS and kNN) against the CPU's compiled one."""
    cfg = dataclasses.replace(CUSTOM, kind=kind)
    xyz, feats = room_points(rng, 2, cfg.num_points, 1)
    encoder = calibrated(build_scene_encoder(cfg), xyz, feats)
    with torch.no_grad():
        fast = encoder(xyz, feats)
        monkeypatch.setattr(ops, "CPU_FAST_PATHS", False)
        plain = encoder(xyz, feats)
    assert torch.equal(plain.index, fast.index)
    torch.testing.assert_close(plain.tokens, fast.tokens, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("preset", ["cpu", "paper"])
@pytest.mark.parametrize("kind", KINDS)
def test_presets_give_their_token_grid(rng, preset, kind):
    """A batch of one at full size (the paper's: 32,768 points -> 128 tokens x 512)."""
    cfg = dataclasses.replace(presets.get(preset).model.scene, kind=kind)
    xyz, feats = room_points(rng, 1, cfg.num_points, 4)
    with torch.no_grad():
        out = build_scene_encoder(cfg).eval()(xyz, feats)
    assert out.tokens.shape == (1, cfg.num_tokens, cfg.width)
    assert (preset != "paper") or out.tokens.shape == (1, 128, 512)
    assert torch.isfinite(out.tokens).all()


def test_bad_configs_and_inputs_are_refused(rng):
    with pytest.raises(ValueError, match="stages"):
        build_scene_encoder(dataclasses.replace(TINY, strides=(1, 4)))
    with pytest.raises(ValueError, match="kind"):
        build_scene_encoder(dataclasses.replace(TINY, kind="voxnet"))  # type: ignore[arg-type]
    xyz, feats = room_points(rng, 1, 256, 1)
    with pytest.raises(ValueError, match="features"):
        build_scene_encoder(TINY)(xyz, feats)  # colour expected


@pytest.mark.parametrize("base", [TINY, CUSTOM], ids=["tiny", "custom"])
def test_segmentation_head_gives_logits_per_input_point(rng, base):
    encoder, head = build_scene_encoder(base), SegmentationHead(base)
    xyz, feats = room_points(rng, 2, base.num_points, feature_count(base.use_color))
    logits = head(encoder(xyz, feats).levels, xyz)
    assert logits.shape == (2, base.num_points, NUM_CLASSES) == (2, base.num_points, 41)
    assert torch.isfinite(logits).all()


# --------------------------------------------------------------------------------------
# scene points


def make_scene(rng: np.random.Generator, n: int) -> Scene:
    points = rng.uniform([0, 0, 0], [4, 3, 2.5], size=(n, 3)).astype(np.float32)
    return Scene(points=points, colors=rng.integers(0, 256, size=(n, 3), dtype=np.uint8),
                 instance_ids=rng.integers(0, 5, size=n).astype(np.int32),
                 semantic_ids=rng.integers(0, 41, size=n).astype(np.int16), objects=[],
                 scene_id="room")


def test_scene_points_are_a_seeded_spread_subset(rng):
    scene = make_scene(rng, 3000)
    a = sample_scene_points(scene, 500, seed=7)
    assert len(a) == 500 and a.features.shape == (500, feature_count(True)) == (500, 4)
    assert a.xyz.dtype == a.features.dtype == np.float32
    assert a.semantic.dtype == a.instance.dtype == np.int64
    assert len(np.unique(a.source_index)) == 500
    np.testing.assert_array_equal(a.xyz, scene.points[a.source_index])
    np.testing.assert_allclose(a.features[:, :3], scene.colors[a.source_index] / 255.0)
    np.testing.assert_array_equal(a.features[:, 3], scene.points[a.source_index, 2])
    np.testing.assert_array_equal(a.semantic, scene.semantic_ids[a.source_index])
    np.testing.assert_array_equal(a.instance, scene.instance_ids[a.source_index])
    again, other = sample_scene_points(scene, 500, seed=7), sample_scene_points(scene, 500, 8)
    np.testing.assert_array_equal(again.source_index, a.source_index)
    assert not np.array_equal(other.source_index, a.source_index)
    # farthest point sampling spreads out: the largest gap to a sample is far below random's
    gap = ops.knn_search(torch.as_tensor(scene.points[None]), torch.as_tensor(a.xyz[None]),
                         1).dists.max()
    random_pick = scene.points[rng.choice(3000, 500, replace=False)]
    random_gap = ops.knn_search(torch.as_tensor(scene.points[None]),
                                torch.as_tensor(random_pick[None]), 1).dists.max()
    assert gap < 0.7 * random_gap
    plain = sample_scene_points(scene, 500, seed=7, use_color=False)
    assert plain.features.shape == (500, 1) == (500, feature_count(False))
    np.testing.assert_array_equal(plain.features[:, 0], plain.xyz[:, 2])


def test_small_scenes_are_padded_and_empty_ones_refused(rng):
    scene = make_scene(rng, 40)
    padded = sample_scene_points(scene, 100, seed=1)
    assert len(padded) == 100
    np.testing.assert_array_equal(padded.source_index[:40], np.arange(40))  # every point
    np.testing.assert_array_equal(padded.xyz, scene.points[padded.source_index])
    np.testing.assert_array_equal(sample_scene_points(scene, 100, seed=1).source_index,
                                  padded.source_index)
    assert not np.array_equal(sample_scene_points(scene, 100, seed=2).source_index,
                              padded.source_index)
    np.testing.assert_array_equal(sample_scene_points(scene, 40, 0).source_index, np.arange(40))
    with pytest.raises(UserError, match="no points"):
        sample_scene_points(make_scene(rng, 0), 100, seed=0)
