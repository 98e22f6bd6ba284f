"""Grounding on objects: which of the scene's objects does the sentence name as its target?

    object token = label feature (frozen text encoder; a learned 'unknown' when unlabelled)
                 + box features (size, top and bottom height, front)
                 + PointNet over its own points (box frame, colour, height)
    layers x L:   cross-attention to the sentence's words
                  self-attention over objects, with pairwise geometry in the logits and values
                  feed-forward
    score head -> one logit per object (cross-entropy on the true target)
    [relations]   + the relation scorer's term (``humanise.model.relation_scorer``)

The pairwise geometry of a (query i, key j) pair is written in the query's box frame and in
the key's, and against the key's front where it has one, so "left of the desk" and "closest
to the door" are offsets and distances the attention can read directly. Label dropout in
training (``ObjectBatch.labelled``) teaches it to ground an unlabelled object by shape and
relations. This is the ReferIt3D setting with known instances (Achlioptas et al. 2020).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from jaxtyping import Bool, Float
from torch import Tensor, nn

from humanise.model.fusion import mlp
from humanise.model.objects import BOX_FEATURES, ObjectBatch
from humanise.model.relation_scorer import RelationScorer

PAIR_FEATURES = 13


def _in_frame(offset: Float[Tensor, "B I J 2"], yaw: Float[Tensor, "B I J"]
              ) -> Float[Tensor, "B I J 2"]:
    """Horizontal offsets turned into the frame of axes at ``yaw`` (broadcast)."""
    c, s = yaw.cos(), yaw.sin()
    return torch.stack([c * offset[..., 0] + s * offset[..., 1],
                        -s * offset[..., 0] + c * offset[..., 1]], -1)


def pair_geometry(objects: ObjectBatch) -> Float[Tensor, "B O O 13"]:
    """Features of every (i, j) pair: j's offset in i's box frame (dx, dy, dz), the
    horizontal distance and its log, i's offset in j's box frame, i's offset along and
    across j's front (zero when j has no front), the vertical gaps (j's bottom above i's
    top, i's bottom above j's top), and j's size relative to i's (log of the footprint
    ratio, height difference)."""
    c = objects.centre
    offset = c[:, None, :, :] - c[:, :, None, :]  # [B, i, j, 3]: c_j - c_i
    dist = offset[..., :2].norm(dim=-1, keepdim=True)
    j_in_i = _in_frame(offset[..., :2], objects.yaw[:, :, None])
    i_in_j = _in_frame(-offset[..., :2], objects.yaw[:, None, :])
    front = objects.front[:, None, :, :]  # j's front, box frame of j
    along = (i_in_j * front).sum(-1, keepdim=True)
    across = (front[..., 0:1] * i_in_j[..., 1:2] - front[..., 1:2] * i_in_j[..., 0:1])
    half = objects.size[..., 2] / 2
    top, bottom = c[..., 2] + half, c[..., 2] - half
    above = (bottom[:, None, :] - top[:, :, None])[..., None]
    below = (bottom[:, :, None] - top[:, None, :])[..., None]
    area = (objects.size[..., 0] * objects.size[..., 1]).clamp(min=1e-4).log()
    ratio = (area[:, None, :] - area[:, :, None])[..., None]
    height = (objects.size[:, None, :, 2] - objects.size[:, :, None, 2])[..., None]
    return torch.cat([j_in_i, offset[..., 2:3], dist, (1 + dist).log(), i_in_j, along,
                      across, above, below, ratio, height], -1)


class GeometryAttention(nn.Module):
    """Multi-head self-attention over objects whose logits get a bias, and whose values
    an offset, from each pair's geometry."""

    def __init__(self, width: int, heads: int) -> None:
        super().__init__()
        self.heads, self.head_width = heads, width // heads
        self.qkv = nn.Linear(width, 3 * width)
        self.pair = mlp(PAIR_FEATURES, width, heads + width)
        self.out = nn.Linear(width, width)

    def forward(self, x: Float[Tensor, "B O W"], pairs: Float[Tensor, "B O O F"],
                mask: Bool[Tensor, "B O"]) -> Float[Tensor, "B O W"]:
        b, o, w = x.shape
        h, d = self.heads, self.head_width
        q, k, v = self.qkv(x).view(b, o, 3, h, d).unbind(2)
        geometry = self.pair(pairs)
        bias, value_offset = geometry[..., :h], geometry[..., h:].view(b, o, o, h, d)
        logits = torch.einsum("bihd,bjhd->bhij", q, k) / math.sqrt(d)
        logits = logits + bias.permute(0, 3, 1, 2)
        logits = logits.masked_fill(~mask[:, None, None, :], float("-inf"))
        weights = logits.softmax(-1)
        mixed = (torch.einsum("bhij,bjhd->bihd", weights, v)
                 + torch.einsum("bhij,bijhd->bihd", weights, value_offset))
        return self.out(mixed.reshape(b, o, w))


class GroundingLayer(nn.Module):
    def __init__(self, width: int, heads: int) -> None:
        super().__init__()
        self.words = nn.MultiheadAttention(width, heads, batch_first=True)
        self.objects = GeometryAttention(width, heads)
        self.ff = mlp(width, 2 * width, width)
        self.norms = nn.ModuleList(nn.LayerNorm(width) for _ in range(3))

    def forward(self, x: Tensor, words: Tensor, word_mask: Tensor, pairs: Tensor,
                mask: Tensor) -> Tensor:
        n = self.norms
        x = x + self.words(n[0](x), words, words, key_padding_mask=~word_mask,
                           need_weights=False)[0]
        x = x + self.objects(n[1](x), pairs, mask)
        return x + self.ff(n[2](x))


@dataclass
class ObjectGrounding:
    """What the grounder says about a batch's objects."""

    tokens: Float[Tensor, "B O W"]
    logits: Float[Tensor, "B O"]
    """Target logits (-inf on padded rows), the relation scorer's term included."""
    category_logits: Float[Tensor, "B O"] | None = None
    """Relation scorer: is the object of the target's category? (None without one)"""
    anchor_logits: Float[Tensor, "B O"] | None = None
    """Relation scorer: is the object the sentence's anchor? (None without one)"""


class ObjectGrounder(nn.Module):
    """Object tokens and target logits for a batch of scenes' objects and sentences."""

    def __init__(self, width: int, heads: int, layers: int, text_width: int,
                 point_channels: int, relations: bool = False) -> None:
        super().__init__()
        self.word_proj = nn.Linear(text_width, width)
        self.unknown_label = nn.Parameter(torch.zeros(width))
        self.box = mlp(BOX_FEATURES, width, width)
        self.shape = mlp(point_channels, width, width)
        self.shape_out = nn.Linear(width, width)
        self.layers = nn.ModuleList(GroundingLayer(width, heads) for _ in range(layers))
        self.norm = nn.LayerNorm(width)
        self.score = mlp(width, width, 1)
        self.relations = RelationScorer(width) if relations else None

    def forward(self, objects: ObjectBatch, words: Float[Tensor, "B L H"],
                word_mask: Bool[Tensor, "B L"]) -> ObjectGrounding:
        labels = self.word_proj(objects.label_features)
        labels = torch.where(objects.labelled[..., None], labels, self.unknown_label)
        shape = self.shape_out(self.shape(objects.points).max(dim=2).values)
        x = labels + self.box(objects.box_features()) + shape
        text = self.word_proj(words)
        pairs = pair_geometry(objects)
        for layer in self.layers:
            x = layer(x, text, word_mask, pairs, objects.mask)
        x = self.norm(x)
        logits = self.score(x)[..., 0]
        if self.relations is None:
            return ObjectGrounding(x, logits.masked_fill(~objects.mask, float("-inf")))
        relation, category, anchor = self.relations(x, objects, text, word_mask, words)
        return ObjectGrounding(x, (logits + relation).masked_fill(~objects.mask, float("-inf")),
                               category, anchor)
