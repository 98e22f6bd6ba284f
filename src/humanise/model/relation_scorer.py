"""Grounding's second pass: the candidate whose relation to the named anchor holds best.

"The stool closest to the bookshelf" is a comparison: among the stools, the one whose gap to
the bookshelf is the smallest. Self-attention with pairwise geometry (``object_grounder``)
can learn it only in two hops (find the anchor, then compare every stool's distance to it
with the other stools'); trained briefly it mostly picks a stool, not the stool. This module
writes the comparison down as features and lets small heads weigh them:

    category_k   is object k of the sentence's target category?   (object token -> logit)
    anchor_j     is object j the sentence's anchor?               (object token -> logit,
                 + how well its label matches the words in the anchor's role)
    relation_ij  does the sentence's relation hold for candidate i and anchor j, judged
                 against the other candidates of the category?    (pair features -> logit)
    score_i      = base_i + sum_j softmax_j(anchor_j) * relation_ij

The pair features (``contrast_features``) put each candidate's gap to the anchor, its offset
along the anchor's front and across it, next to the smallest and largest of the same over
every object the category head accepts, so "closest", "farthest", "left of", "in front of"
are differences the relation head reads off directly (Sr3D's definitions compare a target
with its distractors: ``humanise.synth.relations``). The heads read the grounder's object
tokens, which have attended to the words; the relation head also reads the sentence through
a learned attention pooling of its words. The anchor head also compares each object's label
with the sentence's words directly, in the frozen text encoder's space (cosine similarity,
weighted by a learned "this word names the anchor" attention over the words), so an anchor
whose label training never showed ("door", in a real room) is still found by its name.
The output layer starts at zero, so a scorer added to a trained grounder begins by
changing nothing.
"""

from __future__ import annotations

import torch
from jaxtyping import Bool, Float
from torch import Tensor, nn

from humanise.model.fusion import mlp
from humanise.model.objects import ObjectBatch

CONTRASTED = 3
"""Quantities compared across candidates: gap to the anchor, offset along the anchor's
front, offset across it (to its left)."""
CONTRAST_FEATURES = 2 * CONTRASTED + 1
"""Per quantity: its excess over the candidates' smallest and its shortfall from their
largest; then the log of the candidate count."""
_FAR = 1e4


def footprint_gaps(objects: ObjectBatch) -> Float[Tensor, "B O O"]:
    """Approximate distance between the footprints of every (i, j) pair: the centre
    distance less each box's half-extent along the line joining the centres (negative
    when the boxes overlap along it)."""
    xy = objects.centre[..., :2]
    offset = xy[:, None, :, :] - xy[:, :, None, :]  # [B, i, j, 2]: c_j - c_i
    dist = offset.norm(dim=-1)
    unit = offset / dist.clamp(min=1e-6)[..., None]

    def half_extent(rows: Tensor, yaw: Tensor, size: Tensor) -> Tensor:
        c, s = yaw.cos(), yaw.sin()
        along_x = (rows[..., 0] * c + rows[..., 1] * s).abs()
        along_y = (-rows[..., 0] * s + rows[..., 1] * c).abs()
        return along_x * size[..., 0] / 2 + along_y * size[..., 1] / 2

    yaw, size = objects.yaw, objects.size
    h_i = half_extent(unit, yaw[:, :, None], size[:, :, None])
    h_j = half_extent(unit, yaw[:, None, :], size[:, None, :])
    return dist - h_i - h_j


def anchor_frame_offsets(objects: ObjectBatch) -> tuple[Tensor, Tensor]:
    """i's offset from j along j's front and to j's left (zero where j has no front),
    each ``[B, i, j]``."""
    xy = objects.centre[..., :2]
    offset = xy[:, :, None, :] - xy[:, None, :, :]  # [B, i, j, 2]: c_i - c_j
    c, s = objects.yaw.cos(), objects.yaw.sin()
    f = objects.front  # box frame of j
    front = torch.stack([c * f[..., 0] - s * f[..., 1], s * f[..., 0] + c * f[..., 1]], -1)
    front = front[:, None, :, :]
    along = (offset * front).sum(-1)
    left = front[..., 0] * offset[..., 1] - front[..., 1] * offset[..., 0]
    return along, left


def contrast_features(objects: ObjectBatch, candidates: Bool[Tensor, "B O"]
                      ) -> Float[Tensor, "B O O 7"]:
    """For candidate i and anchor j: each quantity's excess over the smallest value among
    the candidates (i counted among them) and its shortfall from the largest, then the log
    of the candidate count (i counted)."""
    along, left = anchor_frame_offsets(objects)
    quantities = (footprint_gaps(objects), along, left)
    pool = (candidates & objects.mask)[:, :, None]  # [B, i', 1] over candidate rows
    parts = []
    for q in quantities:
        low = q.masked_fill(~pool, _FAR).min(dim=1, keepdim=True).values  # [B, 1, j]
        high = q.masked_fill(~pool, -_FAR).max(dim=1, keepdim=True).values
        parts += [q - torch.minimum(low, q), torch.maximum(high, q) - q]
    pooled = (candidates & objects.mask).sum(-1, keepdim=True).float()  # [B, 1]
    count = pooled + (~candidates).float()  # i joins the pool when it is not in it
    parts.append((1 + count).log()[:, :, None].expand_as(parts[0]))
    return torch.stack(parts, -1)


def name_match(objects: ObjectBatch, words: Float[Tensor, "B L H"],
               weights: Float[Tensor, "B L"]) -> Float[Tensor, "B O"]:
    """How well each object's label matches the words: the cosine similarity of its label
    feature with each word's feature, averaged with ``weights`` over the words; 0 for an
    object without a label."""
    labels = nn.functional.normalize(objects.label_features, dim=-1)
    similarity = torch.einsum("boh,blh->bol", labels, nn.functional.normalize(words, dim=-1))
    return (similarity * weights[:, None, :]).sum(-1) * objects.labelled


class RelationScorer(nn.Module):
    """Category, anchor and relation heads over a grounder's object tokens (module doc)."""

    def __init__(self, width: int) -> None:
        super().__init__()
        self.category = mlp(width, width, 1)
        self.anchor = mlp(width, width, 1)
        self.anchor_role = mlp(width, width, 1)
        self.name_scale = nn.Parameter(torch.tensor(5.0))
        self.word_key = nn.Linear(width, 1)
        self.pair_in = nn.Linear(CONTRAST_FEATURES, width)
        self.sentence_in = nn.Linear(width, width)
        self.anchor_in = nn.Linear(width, width)
        self.relation_out = nn.Sequential(nn.GELU(), nn.Linear(width, width), nn.GELU(),
                                          nn.Linear(width, 1))
        last = self.relation_out[-1]
        assert isinstance(last, nn.Linear)
        nn.init.zeros_(last.weight)
        nn.init.zeros_(last.bias)

    def forward(self, tokens: Float[Tensor, "B O W"], objects: ObjectBatch,
                words: Float[Tensor, "B L W"], word_mask: Bool[Tensor, "B L"],
                raw_words: Float[Tensor, "B L H"]) -> tuple[Tensor, Tensor, Tensor]:
        """(relation score per object ``[B, O]``, category logits ``[B, O]``, anchor
        logits ``[B, O]``); padded rows hold -inf in the anchor logits, 0 elsewhere.
        ``words`` are projected to the grounder's width, ``raw_words`` the text encoder's
        own features (what the labels' features are made of)."""
        category = self.category(tokens)[..., 0]
        role = self.anchor_role(words)[..., 0].masked_fill(~word_mask, float("-inf"))
        named = name_match(objects, raw_words, role.softmax(-1))
        anchor = self.anchor(tokens)[..., 0] + self.name_scale * named
        anchor = anchor.masked_fill(~objects.mask, float("-inf"))
        candidates = category.detach() > 0
        pairs = contrast_features(objects, candidates)
        weights = self.word_key(words)[..., 0].masked_fill(~word_mask, float("-inf"))
        sentence = (weights.softmax(-1)[..., None] * words).sum(1)
        hidden = (self.pair_in(pairs) + self.sentence_in(sentence)[:, None, None]
                  + self.anchor_in(tokens)[:, None, :, :])
        relation = self.relation_out(hidden)[..., 0]  # [B, i, j]
        o = tokens.shape[1]
        itself = torch.eye(o, dtype=torch.bool, device=tokens.device)[None]
        alpha = anchor[:, None, :].expand(-1, o, -1).masked_fill(itself, float("-inf"))
        alpha = torch.nan_to_num(alpha.softmax(-1), nan=0.0)  # one object: no anchor
        score = (alpha * relation).sum(-1)
        return score * objects.mask, category, anchor
