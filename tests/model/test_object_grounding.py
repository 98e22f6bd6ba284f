"""Object grounding: object tables, their augmentation, pairwise geometry in closed form,
the grounder's invariance to moving the whole scene, the network's object path, and how
samples split between near-tied objects."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from humanise.model.generator import split_samples
from humanise.model.network import HumaniseCVAE, SceneInput
from humanise.model.object_grounder import ObjectGrounder, pair_geometry
from humanise.model.objects import (
    STRUCTURE,
    ObjectBatch,
    ObjectTable,
    groundable,
    object_batch,
)
from humanise.scene import procedural
from humanise.train import presets

TEXT_WIDTH = 12


FEATS = {"stool": torch.zeros(TEXT_WIDTH), "bookshelf": torch.ones(TEXT_WIDTH)}


def two_box_table(yaw_i: float = 0.0) -> ObjectTable:
    """Object i at the origin, object j 1 m along +x; j faces -x (towards i)."""
    return ObjectTable(
        ids=np.array([1, 2]), labels=("stool", "bookshelf"),
        centre=np.array([[0, 0, 0.25], [1, 0, 1.0]], np.float32),
        size=np.array([[0.4, 0.4, 0.5], [0.8, 0.3, 2.0]], np.float32),
        yaw=np.array([yaw_i, 0.0], np.float32), surface=np.array([0.5, 2.0], np.float32),
        front=np.array([[0, 0], [-1, 0]], np.float32), points=np.zeros((2, 4, 7), np.float32))


def two_boxes(yaw_i: float) -> ObjectBatch:
    return object_batch([two_box_table(yaw_i)], np.zeros(1), np.zeros((1, 2)), FEATS)


def test_pair_geometry_in_closed_form():
    g = pair_geometry(two_boxes(0.0))[0]
    np.testing.assert_allclose(g[0, 1, :5], [1, 0, 0.75, 1, np.log(2)], atol=1e-6)
    np.testing.assert_allclose(g[1, 0, :2], [-1, 0], atol=1e-6)
    # i seen from j: 1 m along j's front (j faces -x, i is at -x), nothing across
    np.testing.assert_allclose(g[0, 1, 7:9], [1, 0], atol=1e-6)
    # vertical gaps: j's bottom (0) above i's top (0.5) = -0.5; i's bottom above j's top = -2
    np.testing.assert_allclose(g[0, 1, 9:11], [-0.5, -2.0], atol=1e-6)
    turned = pair_geometry(two_boxes(np.pi / 2))[0]
    np.testing.assert_allclose(turned[0, 1, :2], [0, -1], atol=1e-6)  # i's axes turned


@pytest.mark.parametrize("relations", [False, True])
def test_grounder_is_invariant_to_turning_and_moving_the_whole_scene(relations):
    scene = procedural(3)
    table = ObjectTable.from_scene(scene, np.zeros(3), 16, seed=0)
    feats = {lab: torch.randn(TEXT_WIDTH, generator=torch.Generator().manual_seed(len(lab)))
             for lab in table.labels}
    torch.manual_seed(0)
    grounder = ObjectGrounder(32, 2, 2, TEXT_WIDTH, 7, relations=relations).eval()
    if grounder.relations is not None:  # its output layer starts at zero: make it count
        torch.nn.init.normal_(grounder.relations.relation_out[-1].weight)
    words = torch.randn(1, 5, TEXT_WIDTH)
    mask = torch.ones(1, 5, dtype=torch.bool)
    still = object_batch([table], np.zeros(1), np.zeros((1, 2)), feats)
    moved = object_batch([table], np.array([1.1]), np.array([[0.7, -0.4]]), feats)
    assert not torch.allclose(still.centre, moved.centre)
    np.testing.assert_allclose(pair_geometry(still), pair_geometry(moved), atol=1e-5)
    with torch.no_grad():
        np.testing.assert_allclose(grounder(still, words, mask).logits,
                                   grounder(moved, words, mask).logits, atol=1e-4)


def test_the_rooms_shell_is_never_an_object_whatever_its_class():
    scene = procedural(5)
    chair = next(o for o in scene.objects if o.nyu40 not in STRUCTURE)
    assert groundable(chair)
    # the real living room's glTF names: "walls" and "base board" map to NYU40 otherprop
    for label in ("walls", "base board", "Wall", "ceiling"):
        assert not groundable(dataclasses.replace(chair, label=label)), label
    assert not groundable(dataclasses.replace(chair, point_indices=np.zeros(0, np.int64)))


def test_object_table_lists_furniture_with_points_inside_their_boxes():
    scene = procedural(5)
    table = ObjectTable.from_scene(scene, np.array([1.0, 2.0, 0.0]), 32, seed=1)
    furniture = [o for o in scene.objects if o.nyu40 not in STRUCTURE]
    assert list(table.ids) == [o.id for o in furniture] and len(table) > 3
    for row, obj in enumerate(furniture):
        local = table.points[row, :, :3]
        assert (np.abs(local) <= obj.size / 2 + 0.02).all(), obj.label
        assert obj.bottom_z - 1e-6 <= table.surface[row] <= obj.top_z + 1e-6
        np.testing.assert_allclose(table.centre[row], obj.center - [1.0, 2.0, 0.0], atol=1e-5)
    again = ObjectTable.from_scene(scene, np.array([1.0, 2.0, 0.0]), 32, seed=1)
    np.testing.assert_array_equal(table.points, again.points)  # seeded


@pytest.mark.parametrize("relations", [False, True])
def test_padding_rows_never_win(relations):
    scene = procedural(1)
    big = ObjectTable.from_scene(scene, np.zeros(3), 4, 0, use_color=True)
    feats = {**FEATS, **{lab: torch.zeros(TEXT_WIDTH) for lab in big.labels}}
    batch = object_batch([two_box_table(), big], np.zeros(2), np.zeros((2, 2)), feats)
    assert batch.mask[0].sum() == 2 and batch.mask.shape[1] == len(big) > 2
    grounder = ObjectGrounder(16, 2, 1, TEXT_WIDTH, 7, relations=relations)
    if grounder.relations is not None:
        torch.nn.init.normal_(grounder.relations.relation_out[-1].weight)
    logits = grounder(batch, torch.randn(2, 3, TEXT_WIDTH),
                      torch.ones(2, 3, dtype=bool)).logits
    assert torch.isfinite(logits[0, :2]).all() and torch.isinf(logits[0, 2:]).all()
    assert torch.isfinite(logits[1]).all()
    assert logits[0].softmax(-1)[2:].sum() == 0


def object_inputs(config, batch=2, frames=8):
    scene = procedural(3)
    tables = [ObjectTable.from_scene(scene, np.zeros(3), 8, 0)] * batch
    feats = {lab: torch.randn(TEXT_WIDTH) for lab in tables[0].labels}
    g = torch.Generator().manual_seed(0)
    n = config.scene.num_points
    rows = np.random.default_rng(0).choice(scene.num_points, n)
    xyz = torch.as_tensor(scene.points[rows], dtype=torch.float32)[None].expand(batch, -1, -1)
    inputs = SceneInput(xyz=xyz.contiguous(), features=torch.rand(batch, n, 4, generator=g),
                        instance=torch.as_tensor(scene.instance_ids[rows].astype(np.int64)
                                                 )[None].expand(batch, -1).contiguous(),
                        objects=object_batch(tables, np.zeros(batch), np.zeros((batch, 2)),
                                             feats))
    model = HumaniseCVAE(config, TEXT_WIDTH)
    dim = model.representation.dim
    target_ids = torch.as_tensor(tables[0].ids[[1, 3]][:batch])
    return model, dict(scene=inputs, words=torch.randn(batch, 5, TEXT_WIDTH, generator=g),
                       word_mask=torch.ones(batch, 5, dtype=torch.bool),
                       betas=torch.zeros(batch, 6),
                       motion=torch.randn(batch, frames, dim, generator=g),
                       mask=torch.ones(batch, frames, dtype=torch.bool), target_id=target_ids,
                       target_centre=torch.zeros(batch, 3))


def test_the_network_grounds_on_objects_and_decodes_from_the_chosen_one():
    config = dataclasses.replace(presets.get("tiny").model, grounded=True,
                                 grounding="objects", object_dropout=0.0)
    model, inputs = object_inputs(config)
    out = model(**inputs)
    assert out.target_object is not None
    assert out.target_object.tolist() == [1, 3]  # rows of the target ids
    np.testing.assert_allclose(out.region_centre[:, :2],
                               inputs["scene"].objects.centre[[0, 1], [1, 3], :2])
    model.eval()
    sampled = model.sample(inputs["scene"], inputs["words"], inputs["word_mask"],
                           inputs["betas"], 6)
    best = sampled.condition.object_logits.argmax(-1)
    np.testing.assert_allclose(sampled.region, model.object_region(inputs["scene"], best))
    assert sampled.motion.shape == (2, 6, model.representation.dim)


def test_scenes_without_objects_fall_back_to_token_grounding():
    config = dataclasses.replace(presets.get("tiny").model, grounded=True,
                                 grounding="objects")
    model, inputs = object_inputs(config)
    inputs["scene"].objects = None
    out = model.eval()(**inputs)
    assert out.condition.object_logits is None and out.target_object is None
    assert out.condition.grounding_logits is not None


@pytest.mark.parametrize(("probs", "k", "expected"), [
    ([0.9, 0.1], 4, [0, 0, 0, 0]),           # a clear winner takes every sample
    ([0.4, 0.35, 0.25], 10, [0, 0, 0, 0, 1, 1, 1, 1, 2, 2]),
    ([0.3, 0.6, 0.1], 3, [1, 1, 0]),         # best first; 0.3 >= half of 0.6 shares
    ([0.5, 0.5], 1, [0]),
])
def test_samples_split_between_near_tied_objects(probs, k, expected):
    assert split_samples(np.array(probs), k).tolist() == expected
