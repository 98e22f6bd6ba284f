"""The relation scorer (``humanise.model.relation_scorer``): its geometry in closed form,
its contrast with the other candidates, that a fresh scorer changes nothing, and the loss
terms of its heads."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from humanise.model.losses import object_terms
from humanise.model.object_grounder import ObjectGrounder, ObjectGrounding
from humanise.model.objects import ObjectTable, object_batch
from humanise.model.relation_scorer import (
    anchor_frame_offsets,
    contrast_features,
    footprint_gaps,
    name_match,
)

TEXT_WIDTH = 12
FEATS = {"stool": torch.zeros(TEXT_WIDTH), "bookshelf": torch.ones(TEXT_WIDTH),
         "table": torch.full((TEXT_WIDTH,), 2.0)}


def row_of_three(yaw_shelf: float = 0.0):
    """A bookshelf (0.8 x 0.4 m) at the origin facing +y, stools (0.4 m square) at x = 1
    and x = 3 m, a table (1 x 1 m) at y = 2 m."""
    table = ObjectTable(
        ids=np.array([10, 11, 12, 13]), labels=("bookshelf", "stool", "stool", "table"),
        centre=np.array([[0, 0, 1], [1, 0, 0.25], [3, 0, 0.25], [0, 2, 0.4]], np.float32),
        size=np.array([[0.8, 0.4, 2], [0.4, 0.4, 0.5], [0.4, 0.4, 0.5], [1, 1, 0.8]],
                      np.float32),
        yaw=np.array([yaw_shelf, 0, 0, 0], np.float32), surface=np.array([2, .5, .5, .8]),
        front=np.array([[0, 1], [0, 0], [0, 0], [0, 0]], np.float32),
        points=np.zeros((4, 4, 7), np.float32))
    return object_batch([table], np.zeros(1), np.zeros((1, 2)), FEATS)


def test_footprint_gaps_in_closed_form():
    gaps = footprint_gaps(row_of_three())[0]
    # shelf half-width along x 0.4, stool 0.2: 1 - 0.4 - 0.2 and 3 - 0.4 - 0.2
    assert gaps[0, 1].item() == pytest.approx(0.4, abs=1e-6)
    assert gaps[0, 2].item() == pytest.approx(2.4, abs=1e-6)
    assert gaps[1, 2].item() == pytest.approx(1.6, abs=1e-6)  # stool to stool
    assert gaps[0, 3].item() == pytest.approx(2 - 0.2 - 0.5, abs=1e-6)  # shelf's depth 0.4
    assert torch.allclose(gaps, gaps.transpose(0, 1))
    # the shelf turned a quarter: its 0.8 m now lies along y, 0.4 along x
    turned = footprint_gaps(row_of_three(np.pi / 2))[0]
    assert turned[0, 1].item() == pytest.approx(1 - 0.2 - 0.2, abs=1e-6)
    assert turned[0, 3].item() == pytest.approx(2 - 0.4 - 0.5, abs=1e-6)


def test_offsets_in_the_anchors_frame():
    along, left = anchor_frame_offsets(row_of_three())
    # the shelf faces +y: the table (y = 2) is 2 m in front of it; the stool at x = 1 is
    # on its right (left = up x front = -x)
    assert along[0, 3, 0].item() == pytest.approx(2.0, abs=1e-6)
    assert left[0, 1, 0].item() == pytest.approx(-1.0, abs=1e-6)
    assert along[0, 1, 0].item() == pytest.approx(0.0, abs=1e-6)
    assert float(along[0, :, 1].abs().max()) == 0.0  # a stool has no front


def test_contrast_features_compare_each_candidate_with_the_others():
    objects = row_of_three()
    stools = torch.tensor([[False, True, True, False]])
    f = contrast_features(objects, stools)[0]  # [i, j, 7]
    # anchor j = the shelf: the near stool's gap is the smallest (excess 0) and 2 m short
    # of the largest; the far stool the other way round
    np.testing.assert_allclose(f[1, 0, :2], [0.0, 2.0], atol=1e-6)
    np.testing.assert_allclose(f[2, 0, :2], [2.0, 0.0], atol=1e-6)
    # across the shelf's front: the far stool is the most to its right (-3 vs -1)
    np.testing.assert_allclose(f[2, 0, 4:6], [0.0, 2.0], atol=1e-6)
    # the table is no candidate: its 1.3 m gap is compared with the stools' 0.4 and 2.4
    assert f[3, 0, 0].item() == pytest.approx(1.3 - 0.4, abs=1e-6)
    assert f[3, 0, 1].item() == pytest.approx(2.4 - 1.3, abs=1e-6)
    # two candidates: log(1 + 2) for each stool; the shelf and the table join them
    np.testing.assert_allclose(f[:, 0, 6], np.log([1 + 3, 1 + 2, 1 + 2, 1 + 3]), atol=1e-6)


def test_names_match_by_cosine_over_the_weighted_words():
    objects = row_of_three()  # labels: bookshelf (ones), stool, stool (zeros), table (twos)
    words = torch.stack([torch.ones(TEXT_WIDTH), -torch.ones(TEXT_WIDTH),
                         torch.eye(TEXT_WIDTH)[0]])[None]
    match = name_match(objects, words, torch.tensor([[1.0, 0.0, 0.0]]))[0]
    # bookshelf and table labels point along the word (cos 1); zero stool features: 0
    np.testing.assert_allclose(match, [1.0, 0.0, 0.0, 1.0], atol=1e-6)
    opposite = name_match(objects, words, torch.tensor([[0.0, 1.0, 0.0]]))[0]
    np.testing.assert_allclose(opposite, [-1.0, 0.0, 0.0, -1.0], atol=1e-6)
    one_axis = name_match(objects, words, torch.tensor([[0.0, 0.0, 1.0]]))[0]
    np.testing.assert_allclose(one_axis[0], 1 / np.sqrt(TEXT_WIDTH), atol=1e-6)
    unlabelled = dataclasses.replace(objects, labelled=torch.zeros_like(objects.labelled))
    assert name_match(unlabelled, words, torch.tensor([[1.0, 0.0, 0.0]])).abs().max() == 0


def test_a_fresh_scorer_changes_no_choice():
    torch.manual_seed(0)
    plain = ObjectGrounder(32, 2, 2, TEXT_WIDTH, 7).eval()
    with_relations = ObjectGrounder(32, 2, 2, TEXT_WIDTH, 7, relations=True).eval()
    missing, unexpected = with_relations.load_state_dict(plain.state_dict(), strict=False)
    assert not unexpected and missing and all(k.startswith("relations.") for k in missing)
    objects = row_of_three()
    words, mask = torch.randn(1, 6, TEXT_WIDTH), torch.ones(1, 6, dtype=torch.bool)
    before, after = plain(objects, words, mask), with_relations(objects, words, mask)
    torch.testing.assert_close(after.logits, before.logits)
    assert after.category_logits is not None and after.anchor_logits is not None
    assert before.category_logits is None


def test_the_heads_losses_know_the_category_and_the_anchor():
    objects = row_of_three()
    target = torch.tensor([1])  # the near stool; the shelf (id 10) is the anchor
    logits = torch.tensor([[-5.0, 5.0, 0.0, -5.0]])
    good = ObjectGrounding(torch.zeros(1, 4, 8), logits,
                           category_logits=torch.tensor([[-9.0, 9.0, 9.0, -9.0]]),
                           anchor_logits=torch.tensor([[9.0, -9.0, -9.0, -9.0]]))
    bad = ObjectGrounding(torch.zeros(1, 4, 8), logits, -good.category_logits,
                          torch.tensor([[-9.0, -9.0, -9.0, 9.0]]))
    anchors = torch.tensor([[10, -1]])

    def terms(g: ObjectGrounding, target, anchors):
        return object_terms(g.logits, g.category_logits, g.anchor_logits, target, objects,
                            anchors)

    low, high = (terms(g, target, anchors) for g in (good, bad))
    assert low["object_category"] < 1e-3 and high["object_category"] > 8
    assert low["object_anchor"] < 1e-3 and high["object_anchor"] > 17
    # without anchors (a sentence without a relation) there is no anchor term
    assert "object_anchor" not in terms(good, target, torch.tensor([[-1]]))
    # a target that is not among the objects: no terms at all
    assert terms(good, torch.tensor([-1]), anchors) == {}
